//! Collision-avoidance strategies, chosen per world (`avoidance:`), and the
//! per-update runtime the loop calls: predict → modulate gains → (the
//! controller computes commands) → safety filter.
//!
//! * [`Strategy::None`]: nothing acts; with `count_predictions: true` in
//!   the world (every bench trial sets it) predictions are still made and
//!   counted.
//! * [`Strategy::GainModulation`]: the paper's suggestion (§V-A). A robot
//!   that predicts a collision (by (20), see [`super::predict`]) multiplies
//!   its gain by `factor` for `hold` seconds after the last update at which
//!   it predicted one. Which robot of a pair changes its gain is the
//!   [`YieldPolicy`]: the paper's reading is `Both` ("the robots that
//!   predict a future collision"; both robots of a pair predict it). The
//!   gain imbalance changes the Kabsch rotation R through the robots'
//!   positions (R is recomputed at every update) and with it the paths.
//!
//!   **Where it cannot work.** The path (20) is a straight segment whatever
//!   the gains: scalar gains change only *when* a robot gets somewhere. A
//!   pair that is exactly head-on stays on its line unless R turns, and R is
//!   set by the whole formation, so with other robots anchoring it the turn
//!   is tiny (a few centimetres of miss distance in the 6-robot swap world
//!   of the tests). With `Both`, a symmetric pair gets symmetric gains and R
//!   does not turn at all.
//!
//!   **Improved variant: `sidestep` λ > 0.** The yielding robot's gain
//!   becomes the matrix K_i (I + λ[n]×) instead of the scalar: its error
//!   e_i = q_i − q_N − R c_i still decays as e^{−K_i t} (the symmetric part
//!   of the gain is K_i I), but turns about the unit axis n while it
//!   shrinks, so the relative vector spirals around its goal R c_ij instead
//!   of running through zero. n = (R c_ab × q_ab)/‖·‖ for the pair (a < b),
//!   which turns the pair further the way it already passes; for an exactly
//!   head-on pair (cross product zero) n is the fixed perpendicular
//!   q_ab × e_k with e_k the axis of q_ab's smallest component. Both robots
//!   of a pair compute the same n from the same (a, b) ordering, so with
//!   `Both` the pair turns together (like two walkers both keeping right).
//!   λ = 1 turns the error by one radian per e-fold of decay; sidestep 0 is
//!   the paper's plain strategy.
//! * [`Strategy::Cbf`]: the safety-barrier baseline of [`super::cbf`].
//!
//! All strategies act only on velocity commands, so they work unchanged
//! with Integrator and Rigid dynamics; the radius is `robot_radius`
//! (Integrator) or the vehicle's `radius` (Rigid).

use super::cbf::{self, CbfParams};
use super::predict::{predict_all, PredictInput, Prediction};
use crate::control::enclosing::{Controller, Law};
use crate::metrics::Agent;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeSet;

/// Default gain factor of [`GainModulation`] (the yielding robot slows to a quarter).
pub const DEFAULT_FACTOR: f64 = 0.25;
/// Default hold time (s) after the last prediction.
pub const DEFAULT_HOLD: f64 = 0.5;
/// Default prediction margin (m) added to 2r (robot–target: r + r_target).
pub const DEFAULT_MARGIN: f64 = 0.05;
/// Default sidestep λ: 0, the paper's plain scalar modulation.
pub const DEFAULT_SIDESTEP: f64 = 0.0;

/// Which robot of a predicted pair changes its gain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YieldPolicy {
    /// Every robot that predicts a collision (both robots of a pair; the
    /// robot of a robot–target pair). The paper's reading; the default.
    #[default]
    Both,
    /// Only the higher-indexed robot of a pair (the robot of a robot–target
    /// pair): breaks the symmetry of identical pairs.
    HigherIndex,
}

/// The paper's gain modulation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainModulation {
    /// Multiplies the yielding robot's nominal gain (> 0; < 1 slows it).
    pub factor: f64,
    /// s the modulation lasts after the last update that predicted a collision.
    pub hold: f64,
    /// m added to the contact distance when predicting.
    pub margin: f64,
    pub yield_policy: YieldPolicy,
    /// λ ≥ 0 of the skew gain K_i (I + λ[n]×); 0 = plain scalar modulation.
    pub sidestep: f64,
}

impl Default for GainModulation {
    fn default() -> Self {
        Self {
            factor: DEFAULT_FACTOR,
            hold: DEFAULT_HOLD,
            margin: DEFAULT_MARGIN,
            yield_policy: YieldPolicy::Both,
            sidestep: DEFAULT_SIDESTEP,
        }
    }
}

/// A world's collision-avoidance strategy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Strategy {
    #[default]
    None,
    GainModulation(GainModulation),
    Cbf(CbfParams),
}

impl Strategy {
    pub fn label(&self) -> &'static str {
        match self {
            Strategy::None => "none",
            Strategy::GainModulation(_) => "gain_modulation",
            Strategy::Cbf(_) => "cbf",
        }
    }

    /// Prediction margin (m): the strategy's own, 0 for `None`.
    pub fn margin(&self) -> f64 {
        match self {
            Strategy::None => 0.0,
            Strategy::GainModulation(g) => g.margin,
            Strategy::Cbf(c) => c.margin,
        }
    }
}

/// The first collision predicted in a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PredictedContact {
    /// Update time t₀ (s).
    pub t: f64,
    pub a: Agent,
    pub b: Agent,
    /// Predicted first contact t* (s); `None` if only asymptotic.
    pub time_of_contact: Option<f64>,
    /// Minimum predicted distance (m).
    pub min_distance: f64,
}

/// Avoidance counters for `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AvoidanceSummary {
    pub strategy: &'static str,
    /// m added to contact distances when predicting.
    pub margin: f64,
    /// Predicted encounters: a pair counts when it becomes predicted at an
    /// update after not being predicted at the previous one.
    pub predicted_collisions: usize,
    /// Control updates at which at least one collision was predicted.
    pub updates_with_prediction: usize,
    pub first_prediction: Option<PredictedContact>,
    /// Σ over updates of robots running a modulated gain.
    pub modulated_robot_updates: usize,
    /// Σ over updates of robots whose command the CBF changed.
    pub filtered_robot_updates: usize,
    /// Σ over updates of robots whose CBF QP was infeasible.
    pub infeasible_robot_updates: usize,
}

/// Per-run avoidance state.
pub struct Avoidance {
    strategy: Strategy,
    robot_radius: f64,
    target_radius: f64,
    preds: Vec<Prediction>,
    /// Pairs predicted at the previous update.
    active: BTreeSet<(Agent, Agent)>,
    now: BTreeSet<(Agent, Agent)>,
    /// Modulation lasts while t ≤ until[i].
    until: Vec<f64>,
    axes: Vec<Vector3<f64>>,
    order: Vec<usize>,
    cbf_scratch: Vec<(Vector3<f64>, f64)>,
    summary: AvoidanceSummary,
}

impl Avoidance {
    pub fn new(strategy: Strategy, robots: usize, robot_radius: f64, target_radius: f64) -> Self {
        Self {
            strategy,
            robot_radius,
            target_radius,
            preds: Vec::new(),
            active: BTreeSet::new(),
            now: BTreeSet::new(),
            until: vec![f64::NEG_INFINITY; robots],
            axes: vec![Vector3::zeros(); robots],
            order: Vec::new(),
            cbf_scratch: Vec::new(),
            summary: AvoidanceSummary {
                strategy: strategy.label(),
                margin: strategy.margin(),
                predicted_collisions: 0,
                updates_with_prediction: 0,
                first_prediction: None,
                modulated_robot_updates: 0,
                filtered_robot_updates: 0,
                infeasible_robot_updates: 0,
            },
        }
    }

    /// The predictions of the last update.
    pub fn predictions(&self) -> &[Prediction] {
        &self.preds
    }

    pub fn summary(&self) -> &AvoidanceSummary {
        &self.summary
    }

    /// At a control update, before the commands: predict every pair from
    /// the measured positions, count, and set the controller's gains.
    pub fn before_commands(
        &mut self,
        t: f64,
        ctl: &mut Controller,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
    ) {
        let target = match ctl.law() {
            Law::Enclosing => target,
            Law::FormationOnly => None,
        };
        let rotation = ctl.rotation(robots, target).rotation;
        let rate_factor = match ctl.law() {
            Law::Enclosing => 1.0,
            Law::FormationOnly => robots.len() as f64,
        };
        predict_all(
            &PredictInput {
                t0: t,
                robots,
                target,
                rotation: &rotation,
                offsets: ctl.offsets(),
                gains: ctl.gains(),
                rate_factor,
                robot_radius: self.robot_radius,
                target_radius: self.target_radius,
                margin: self.strategy.margin(),
            },
            &mut self.preds,
        );
        self.now.clear();
        for p in self.preds.iter().filter(|p| p.collision()) {
            self.now.insert((p.a, p.b));
            if !self.active.contains(&(p.a, p.b)) {
                self.summary.predicted_collisions += 1;
            }
            self.summary.first_prediction.get_or_insert(PredictedContact {
                t,
                a: p.a,
                b: p.b,
                time_of_contact: p.time_of_contact,
                min_distance: p.path.min_distance,
            });
        }
        if !self.now.is_empty() {
            self.summary.updates_with_prediction += 1;
        }
        std::mem::swap(&mut self.active, &mut self.now);
        if let Strategy::GainModulation(g) = self.strategy {
            self.modulate(t, &g, ctl);
        }
    }

    fn modulate(&mut self, t: f64, g: &GainModulation, ctl: &mut Controller) {
        let n = self.until.len();
        // Earliest predicted contact first; a robot follows its most urgent pair.
        self.order.clear();
        self.order
            .extend((0..self.preds.len()).filter(|&k| self.preds[k].collision()));
        let preds = &self.preds;
        self.order.sort_by(|&x, &y| {
            let tx = preds[x].time_of_contact.unwrap_or(f64::INFINITY);
            let ty = preds[y].time_of_contact.unwrap_or(f64::INFINITY);
            tx.total_cmp(&ty).then(x.cmp(&y))
        });
        let mut assigned = vec![false; n];
        for &k in &self.order {
            let p = &self.preds[k];
            let yielders: [Option<usize>; 2] = match (p.a, p.b, g.yield_policy) {
                (Agent::Robot(i), Agent::Robot(j), YieldPolicy::Both) => [Some(i), Some(j)],
                (Agent::Robot(_), Agent::Robot(j), YieldPolicy::HigherIndex) => [Some(j), None],
                (Agent::Robot(i), Agent::Target, _) => [Some(i), None],
                _ => [None, None],
            };
            let axis = sidestep_axis(&p.start, &p.end) * g.sidestep;
            for i in yielders.into_iter().flatten() {
                if !assigned[i] {
                    assigned[i] = true;
                    self.until[i] = t + g.hold;
                    self.axes[i] = axis;
                }
            }
        }
        let nominal = ctl.params().gain;
        let mut modulated = 0;
        for i in 0..n {
            let on = t <= self.until[i];
            modulated += usize::from(on);
            ctl.gains_mut()[i] = if on { nominal * g.factor } else { nominal };
            ctl.skews_mut()[i] = if on { self.axes[i] } else { Vector3::zeros() };
        }
        self.summary.modulated_robot_updates += modulated;
    }

    /// After the commands: the CBF filter (other strategies leave them).
    pub fn after_commands(
        &mut self,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
        target_velocity: Option<Vector3<f64>>,
        cmds: &mut [Vector3<f64>],
    ) {
        if let Strategy::Cbf(p) = self.strategy {
            let s = cbf::filter(
                &p,
                robots,
                target,
                target_velocity,
                self.robot_radius,
                self.target_radius,
                cmds,
                &mut self.cbf_scratch,
            );
            self.summary.filtered_robot_updates += s.modified;
            self.summary.infeasible_robot_updates += s.infeasible;
        }
    }
}

/// The unit sidestep axis n for a pair with q_ab(t₀) = `start` and
/// R c_ab = `end` (see the module docs).
pub fn sidestep_axis(start: &Vector3<f64>, end: &Vector3<f64>) -> Vector3<f64> {
    let n = end.cross(start);
    let scale = start.norm() * end.norm();
    if scale > 0.0 && n.norm() > 1e-9 * scale {
        return n / n.norm();
    }
    let d = if start.norm() > 0.0 { start } else { end };
    if d.norm() == 0.0 {
        return Vector3::z();
    }
    let k = (0..3).min_by(|&x, &y| d[x].abs().total_cmp(&d[y].abs())).unwrap_or(2);
    let n = d.cross(&Vector3::ith(k, 1.0));
    n / n.norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn sidestep_axis_is_perpendicular_and_shared_by_the_pair() {
        let (q, rc) = (Vector3::new(-2.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0));
        let n = sidestep_axis(&q, &rc);
        assert_relative_eq!(n.norm(), 1.0);
        assert_relative_eq!(n.dot(&q), 0.0);
        // Robot j sees (−q, −Rc) for the same pair but the runtime always
        // passes (a < b); the non-degenerate axis is sign-invariant anyway.
        let (q2, rc2) = (Vector3::new(-2.0, -0.1, 0.0), Vector3::new(2.0, 0.0, 0.0));
        assert_relative_eq!(sidestep_axis(&q2, &rc2), sidestep_axis(&-q2, &-rc2));
    }

    /// The axis turns the relative error δ = q − Rc the way the pair already
    /// passes: the rotation part −Kλ n × δ of δ̇ moves q away from the origin.
    #[test]
    fn sidestep_turns_away_from_the_origin() {
        let (q, rc) = (Vector3::new(-1.0, -0.05, 0.0), Vector3::new(1.0, 0.0, 0.0));
        let n = sidestep_axis(&q, &rc);
        let delta = q - rc;
        let turn = -n.cross(&delta);
        // q passes the origin at negative y; the turn pushes it further to −y.
        assert!(turn.y < 0.0, "{turn}");
    }
}
