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
//! becomes the matrix K_i (I + λ\[n\]×) instead of the scalar: its error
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
    /// λ ≥ 0 of the skew gain K_i (I + λ\[n\]×); 0 = plain scalar modulation.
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
/// R c_ab = `end` (see the module docs). (`scale > 0` and the strict `>`
/// of the collinearity test are boundary choices: `>=` there gives the
/// same axis for every input except exact ties, which mutation testing
/// reports as equivalent.)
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

    /// Hand-computed axes: n = (R c_ab × q_ab)/‖·‖ off the line, and for
    /// an exactly head-on pair q_ab × e_k with e_k the axis of q_ab's
    /// smallest component (the first of equal ones).
    #[test]
    fn sidestep_axis_is_the_documented_perpendicular() {
        // (2,0,0) × (−2,−0.1,0) = (0, 0, −0.2).
        let n = sidestep_axis(&Vector3::new(-2.0, -0.1, 0.0), &Vector3::new(2.0, 0.0, 0.0));
        assert_relative_eq!(n, Vector3::new(0.0, 0.0, -1.0), epsilon = 1e-15);
        // Head-on along x: e_k = y, (−2,0,0) × (0,1,0) = (0, 0, −2).
        let n = sidestep_axis(&Vector3::new(-2.0, 0.0, 0.0), &Vector3::new(2.0, 0.0, 0.0));
        assert_eq!(n, Vector3::new(0.0, 0.0, -1.0));
        // Head-on along (1, 1, 0.1): smallest component z.
        let q = Vector3::new(1.0, 1.0, 0.1);
        let n = sidestep_axis(&q, &(-2.0 * q));
        assert_relative_eq!(n, q.cross(&Vector3::z()).normalize(), epsilon = 1e-15);
        assert_relative_eq!(n.dot(&q), 0.0, epsilon = 1e-15);
        // "Head-on" is relative: ‖R c × q‖ ≤ 1e-9 ‖R c‖‖q‖. A pair 2 km
        // apart with a 0.1 µm offset (‖n‖ = 1e-4 against 1e-3) is head-on
        // and takes the fallback axis (0, 0, −1), not the cross product's
        // direction (0, 0, +1).
        let n = sidestep_axis(&Vector3::new(-1000.0, 0.0, 0.0), &Vector3::new(1000.0, 1e-7, 0.0));
        assert_eq!(n, Vector3::new(0.0, 0.0, -1.0));
        // Already at the contact point (q_ab = 0): the axis comes from R c_ab,
        // (0, 0, 2) × e_x = (0, 2, 0); both zero: z.
        assert_eq!(
            sidestep_axis(&Vector3::zeros(), &Vector3::new(0.0, 0.0, 2.0)),
            Vector3::y()
        );
        assert_eq!(sidestep_axis(&Vector3::zeros(), &Vector3::zeros()), Vector3::z());
    }

    fn prediction(a: Agent, b: Agent, t: Option<f64>, start: Vector3<f64>, end: Vector3<f64>) -> Prediction {
        Prediction {
            a,
            b,
            path: crate::avoidance::predict::PathPrediction {
                collision: true,
                s_contact: Some(0.5),
                min_distance: 0.0,
                s_min: 0.5,
            },
            time_of_contact: t,
            time_of_closest: t.unwrap_or(0.0),
            horizon_end: t.unwrap_or(0.0),
            start,
            end,
        }
    }

    /// The schedule: who yields (policy), by how much (factor), about which
    /// axis (λ n), for how long (hold after the last prediction).
    #[test]
    fn the_schedule_slows_and_turns_the_yielding_robots_for_the_hold() {
        let g = GainModulation {
            factor: 0.25,
            hold: 0.5,
            margin: 0.0,
            yield_policy: YieldPolicy::HigherIndex,
            sidestep: 2.0,
        };
        let mut m = Modulator::new(g, 4, 1.6);
        let mut gains = GainSchedule::nominal(4, 1.6);
        let (q, rc) = (Vector3::new(-2.0, -0.1, 0.0), Vector3::new(2.0, 0.0, 0.0));
        let preds = [
            prediction(Agent::Robot(0), Agent::Robot(2), Some(1.0), q, rc),
            prediction(Agent::Robot(1), Agent::Target, Some(0.5), q, rc),
        ];
        assert_eq!(m.schedule(0.0, &preds, &mut gains), 2);
        assert_eq!(gains.gains, vec![1.6, 0.4, 0.4, 1.6]);
        let axis = Vector3::new(0.0, 0.0, -2.0);
        assert_eq!(gains.skews, vec![Vector3::zeros(), axis, axis, Vector3::zeros()]);
        // Within the hold without a new prediction: still modulated; after it: nominal.
        assert_eq!(m.schedule(0.5, &[], &mut gains), 2);
        assert_eq!(m.schedule(0.51, &[], &mut gains), 0);
        assert_eq!(gains, GainSchedule::nominal(4, 1.6));
        // Both: the two robots of the pair yield.
        let mut both = Modulator::new(
            GainModulation {
                yield_policy: YieldPolicy::Both,
                ..g
            },
            4,
            1.6,
        );
        both.schedule(0.0, &preds[..1], &mut gains);
        assert_eq!(gains.gains, vec![0.4, 1.6, 0.4, 1.6]);
    }

    /// The controller applies the scheduled skew as K_i (I + [ω_i]×) on the
    /// law term, and the turn moves the pair's relative vector off its
    /// collision line, the way it already passes (away from the origin).
    #[test]
    fn the_controller_turns_a_sidestepping_robot_off_the_line() {
        use crate::control::enclosing::{Controller, ControllerParams, Law, Measurement};
        let offsets = crate::formation::Shape::Octahedron { radius: 1.0 }.offsets();
        let params = ControllerParams::law_only(1.0);
        let mut ctl = Controller::new(params, Law::Enclosing, offsets.clone());
        // Robots 0 and 1 (offsets ±x) start swapped, slightly off the x axis.
        let mut robots = offsets.clone();
        robots[0] = Vector3::new(-1.0, -0.05, 0.0);
        robots[1] = Vector3::new(1.0, 0.0, 0.0);
        let m = Measurement {
            robots: &robots,
            target: Some(Vector3::zeros()),
            target_velocity: None,
        };
        let mut plain = vec![Vector3::zeros(); 6];
        let solve = ctl.solve(&m);
        ctl.commands(&m, &solve, &ctl.nominal_gains(), &mut plain);
        let (q, rc) = (
            robots[0] - robots[1],
            solve.rotation.rotation * (offsets[0] - offsets[1]),
        );
        let omega = sidestep_axis(&q, &rc) * 1.0;
        let mut gains = ctl.nominal_gains();
        gains.skews[0] = omega;
        let mut turned = vec![Vector3::zeros(); 6];
        ctl.commands(&m, &solve, &gains, &mut turned);
        assert_relative_eq!(turned[0], plain[0] + omega.cross(&plain[0]), epsilon = 1e-12);
        assert_eq!(turned[1..], plain[1..]);
        // q passes the origin at negative y; the turn pushes q further to −y.
        let dq = turned[0] - plain[0];
        assert!(dq.y < 0.0 && q.y < 0.0, "{dq}");
    }
}
