//! Gain modulation, the paper's suggestion (§V-A). A robot
//! that predicts a collision (by (20), see [`super::predict`]) multiplies
//! its gain by `factor` for `hold` seconds after the last update at which
//! it predicted one. Which robot of a pair changes its gain is the
//! [`YieldPolicy`]: the paper's reading is `Both` ("the robots that
//! predict a future collision"; both robots of a pair predict it). The
//! gain imbalance changes the Kabsch rotation R through the robots'
//! positions (R is recomputed at every update) and with it the paths.
//!
//! **Where it cannot work.** The path (20) is a straight segment whatever
//! the gains: scalar gains change only *when* a robot gets somewhere. A
//! pair that is exactly head-on stays on its line unless R turns, and R is
//! set by the whole formation, so with other robots anchoring it the turn
//! is tiny (a few centimetres of miss distance in the 6-robot swap world
//! of the tests). With `Both`, a symmetric pair gets symmetric gains and R
//! does not turn at all.
//!
//! **Improved variant: `sidestep` λ > 0.** The yielding robot's gain
//! becomes the matrix K_i (I + λ[n]×) instead of the scalar: its error
//! e_i = q_i − q_N − R c_i still decays as e^{−K_i t} (the symmetric part
//! of the gain is K_i I), but turns about the unit axis n while it
//! shrinks, so the relative vector spirals around its goal R c_ij instead
//! of running through zero. n = (R c_ab × q_ab)/‖·‖ for the pair (a < b),
//! which turns the pair further the way it already passes; for an exactly
//! head-on pair (cross product zero) n is the fixed perpendicular
//! q_ab × e_k with e_k the axis of q_ab's smallest component. Both robots
//! of a pair compute the same n from the same (a, b) ordering, so with
//! `Both` the pair turns together (like two walkers both keeping right).
//! λ = 1 turns the error by one radian per e-fold of decay; sidestep 0 is
//! the paper's plain strategy.

use super::predict::Prediction;
use crate::agent::Agent;
use crate::config::defaults;
use crate::control::enclosing::GainSchedule;
use nalgebra::Vector3;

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
            factor: defaults::GM_FACTOR,
            hold: defaults::GM_HOLD,
            margin: defaults::GM_MARGIN,
            yield_policy: YieldPolicy::Both,
            sidestep: defaults::GM_SIDESTEP,
        }
    }
}

/// Per-run modulation state: until when each robot yields, and about which axis.
#[derive(Debug, Clone)]
pub struct Modulator {
    params: GainModulation,
    nominal: f64,
    /// Modulation lasts while t ≤ until[i].
    until: Vec<f64>,
    axes: Vec<Vector3<f64>>,
    order: Vec<usize>,
    assigned: Vec<bool>,
}

impl Modulator {
    pub fn new(params: GainModulation, robots: usize, nominal_gain: f64) -> Self {
        Self {
            params,
            nominal: nominal_gain,
            until: vec![f64::NEG_INFINITY; robots],
            axes: vec![Vector3::zeros(); robots],
            order: Vec::new(),
            assigned: vec![false; robots],
        }
    }

    /// Schedules the gains for the update at time t from its predictions;
    /// returns how many robots run a modulated gain.
    pub fn schedule(&mut self, t: f64, preds: &[Prediction], gains: &mut GainSchedule) -> usize {
        let g = self.params;
        let n = self.until.len();
        // Earliest predicted contact first; a robot follows its most urgent pair.
        self.order.clear();
        self.order.extend((0..preds.len()).filter(|&k| preds[k].collision()));
        self.order.sort_by(|&x, &y| {
            let tx = preds[x].time_of_contact.unwrap_or(f64::INFINITY);
            let ty = preds[y].time_of_contact.unwrap_or(f64::INFINITY);
            tx.total_cmp(&ty).then(x.cmp(&y))
        });
        self.assigned.iter_mut().for_each(|a| *a = false);
        for &k in &self.order {
            let p = &preds[k];
            let yielders: [Option<usize>; 2] = match (p.a, p.b, g.yield_policy) {
                (Agent::Robot(i), Agent::Robot(j), YieldPolicy::Both) => [Some(i), Some(j)],
                (Agent::Robot(_), Agent::Robot(j), YieldPolicy::HigherIndex) => [Some(j), None],
                (Agent::Robot(i), Agent::Target, _) => [Some(i), None],
                _ => [None, None],
            };
            let axis = sidestep_axis(&p.start, &p.end) * g.sidestep;
            for i in yielders.into_iter().flatten() {
                if !self.assigned[i] {
                    self.assigned[i] = true;
                    self.until[i] = t + g.hold;
                    self.axes[i] = axis;
                }
            }
        }
        let mut modulated = 0;
        for i in 0..n {
            let on = t <= self.until[i];
            modulated += usize::from(on);
            gains.gains[i] = if on { self.nominal * g.factor } else { self.nominal };
            gains.skews[i] = if on { self.axes[i] } else { Vector3::zeros() };
        }
        modulated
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
