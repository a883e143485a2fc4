//! The strategy dispatcher: which collision-avoidance strategy a world
//! chose (`avoidance:`), and the per-update runtime the loop calls:
//! predict → schedule gains → (the controller computes commands) → safety
//! filter.
//!
//! * [`Strategy::None`]: nothing acts; with `count_predictions: true` in
//!   the world (every bench trial sets it) predictions are still made and
//!   counted.
//! * [`Strategy::GainModulation`]: the paper's suggestion (§V-A), with an
//!   improved `sidestep` variant; see [`super::gain_modulation`].
//! * [`Strategy::Cbf`]: the safety-barrier baseline of [`super::cbf`].
//!
//! All strategies act only on velocity commands, so they work unchanged
//! with Integrator and Rigid dynamics; the radius is `robot_radius`
//! (Integrator) or the vehicle's `radius` (Rigid).

use super::audit::{Audit, AuditStats};
use super::cbf::{self, CbfParams};
use super::gain_modulation::{GainModulation, Modulator};
use super::path_model::PathModel;
use super::predict::{predict_all, PredictInput, Prediction};
use crate::agent::Agent;
use crate::control::cost::{FormationCost, Law};
use crate::control::kabsch::Kabsch;
use crate::control::law::GainSchedule;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeSet;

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
    /// Predicted vs flown closest approach of every predicted collision,
    /// per predictor (with `count_predictions`; `None` otherwise). With a
    /// strategy acting, the flown path includes its reaction, so the
    /// errors are the predictor's own only with `avoidance: None`.
    pub prediction_audit: Option<Vec<AuditStats>>,
}

/// What the rigid path model reads besides positions (empty slices for
/// the straight model).
#[derive(Debug, Clone, Copy, Default)]
pub struct Motion<'a> {
    pub velocities: &'a [Vector3<f64>],
    pub accelerations: &'a [Vector3<f64>],
    pub target_velocity: Option<Vector3<f64>>,
}

/// Per-run avoidance state.
pub struct Avoidance {
    strategy: Strategy,
    model: PathModel,
    robot_radius: f64,
    target_radius: f64,
    preds: Vec<Prediction>,
    /// Pairs predicted at the previous update.
    active: BTreeSet<(Agent, Agent)>,
    now: BTreeSet<(Agent, Agent)>,
    modulator: Option<Modulator>,
    cbf_scratch: Vec<(Vector3<f64>, f64)>,
    audit: Option<Audit>,
    /// (20)'s predictions when the acting model is the rigid one (audit).
    straight_preds: Vec<Prediction>,
    /// Pairs that became predicted at the latest update (for the replay).
    fresh: Vec<PredictedContact>,
    summary: AvoidanceSummary,
}

impl Avoidance {
    /// `nominal_gain` is the controller's K, the gain a yielding robot returns to.
    /// `model` predicts the paths: (20) for the integrator, the linearised
    /// rigid loop for rigid bodies.
    pub fn new(
        strategy: Strategy,
        model: PathModel,
        robots: usize,
        nominal_gain: f64,
        robot_radius: f64,
        target_radius: f64,
    ) -> Self {
        Self {
            strategy,
            model,
            robot_radius,
            target_radius,
            preds: Vec::new(),
            active: BTreeSet::new(),
            now: BTreeSet::new(),
            modulator: match strategy {
                Strategy::GainModulation(g) => Some(Modulator::new(g, robots, nominal_gain)),
                _ => None,
            },
            cbf_scratch: Vec::new(),
            audit: None,
            straight_preds: Vec::new(),
            fresh: Vec::new(),
            summary: AvoidanceSummary {
                strategy: strategy.label(),
                margin: strategy.margin(),
                predicted_collisions: 0,
                updates_with_prediction: 0,
                first_prediction: None,
                modulated_robot_updates: 0,
                filtered_robot_updates: 0,
                infeasible_robot_updates: 0,
                prediction_audit: None,
            },
        }
    }

    /// Audit the predictions: the acting model's, and (20)'s too when the
    /// acting one is the rigid model.
    pub fn with_audit(mut self) -> Self {
        self.audit = Some(Audit::new(match self.model {
            PathModel::Straight => &["straight"],
            PathModel::Rigid { .. } => &["rigid", "straight"],
        }));
        self
    }

    /// The flown positions at an observation instant (for the audit).
    pub fn observe(&mut self, t: f64, robots: &[Vector3<f64>], target: Option<Vector3<f64>>) {
        if let Some(a) = &mut self.audit {
            a.observe(t, robots, target);
        }
    }

    pub fn summary(&self) -> &AvoidanceSummary {
        &self.summary
    }

    /// The pairs that became predicted at the latest update, in the order
    /// predicted (what the replay highlights).
    pub fn fresh_predictions(&self) -> &[PredictedContact] {
        &self.fresh
    }

    pub fn into_summary(mut self) -> AvoidanceSummary {
        self.summary.prediction_audit = self.audit.take().map(Audit::finish);
        self.summary
    }

    /// The path model in use.
    pub fn model(&self) -> PathModel {
        self.model
    }

    /// At a control update, before the commands: predict every pair from
    /// the measured positions (and, for the rigid model, `motion`: the
    /// robots' velocities and accelerations and the target's velocity) and
    /// the update's rotation R₀ (the controller's own solve), count, and
    /// schedule the gains (predictions use the gains in force until now).
    #[allow(clippy::too_many_arguments)]
    pub fn before_commands(
        &mut self,
        t: f64,
        cost: &FormationCost,
        rotation: &Kabsch,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
        motion: Motion,
        gains: &mut GainSchedule,
    ) {
        let target = match cost.law() {
            Law::Enclosing => target,
            Law::FormationOnly => None,
        };
        let rotation = rotation.rotation;
        let rate_factor = match cost.law() {
            Law::Enclosing => 1.0,
            Law::FormationOnly => robots.len() as f64,
        };
        let input = PredictInput {
            t0: t,
            robots,
            target,
            rotation: &rotation,
            offsets: cost.offsets(),
            gains: &gains.gains,
            rate_factor,
            robot_radius: self.robot_radius,
            target_radius: self.target_radius,
            margin: self.strategy.margin(),
            model: self.model,
            velocities: motion.velocities,
            accelerations: motion.accelerations,
            target_velocity: motion.target_velocity,
        };
        predict_all(&input, &mut self.preds);
        if let Some(audit) = &mut self.audit {
            audit.open(0, &self.preds);
            if self.model != PathModel::Straight {
                let straight = PredictInput {
                    model: PathModel::Straight,
                    ..input
                };
                predict_all(&straight, &mut self.straight_preds);
                audit.open(1, &self.straight_preds);
            }
        }
        self.now.clear();
        self.fresh.clear();
        for p in self.preds.iter().filter(|p| p.collision()) {
            self.now.insert((p.a, p.b));
            let contact = PredictedContact {
                t,
                a: p.a,
                b: p.b,
                time_of_contact: p.time_of_contact,
                min_distance: p.path.min_distance,
            };
            if !self.active.contains(&(p.a, p.b)) {
                self.summary.predicted_collisions += 1;
                self.fresh.push(contact);
            }
            self.summary.first_prediction.get_or_insert(contact);
        }
        if !self.now.is_empty() {
            self.summary.updates_with_prediction += 1;
        }
        std::mem::swap(&mut self.active, &mut self.now);
        if let Some(m) = &mut self.modulator {
            self.summary.modulated_robot_updates += m.schedule(t, &self.preds, gains);
        }
    }

    /// After the commands: the CBF filter (other strategies leave them);
    /// for rigid robots its second-order form, on the measured velocities
    /// of `motion`.
    pub fn after_commands(
        &mut self,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
        motion: Motion,
        cmds: &mut [Vector3<f64>],
    ) {
        if let Strategy::Cbf(p) = self.strategy {
            let model = match p.order {
                cbf::CbfOrder::Auto => self.model,
                cbf::CbfOrder::First => PathModel::Straight,
            };
            let s = match model {
                PathModel::Straight => cbf::filter(
                    &p,
                    robots,
                    target,
                    motion.target_velocity,
                    self.robot_radius,
                    self.target_radius,
                    cmds,
                    &mut self.cbf_scratch,
                ),
                PathModel::Rigid { velocity_gain, .. } => cbf::filter_second_order(
                    &p,
                    velocity_gain,
                    robots,
                    motion.velocities,
                    target,
                    motion.target_velocity,
                    self.robot_radius,
                    self.target_radius,
                    cmds,
                    &mut self.cbf_scratch,
                ),
            };
            self.summary.filtered_robot_updates += s.modified;
            self.summary.infeasible_robot_updates += s.infeasible;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::enclosing::{Controller, ControllerParams};
    use nalgebra::Matrix3;

    const R: f64 = 0.1;

    fn controller(law: Law) -> Controller {
        let params = ControllerParams::law_only(1.0);
        Controller::new(params, law, vec![Vector3::x(), -Vector3::x()])
    }

    fn identity() -> Kabsch {
        Kabsch {
            rotation: Matrix3::identity(),
            singular_values: Vector3::zeros(),
            d: 1.0,
        }
    }

    /// Robots 2 m apart on x, each with its offset on the other side: (20)
    /// runs the pair head-on through zero.
    const HEAD_ON: [Vector3<f64>; 2] = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
    /// Already at the offsets: nothing to predict.
    const PLACED: [Vector3<f64>; 2] = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
    /// A target well off the robots' paths.
    const AWAY: Option<Vector3<f64>> = Some(Vector3::new(0.0, 5.0, 0.0));

    fn update(
        av: &mut Avoidance,
        ctl: &Controller,
        t: f64,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
    ) -> GainSchedule {
        let mut gains = ctl.nominal_gains();
        av.before_commands(
            t,
            ctl.formation_cost(),
            &identity(),
            robots,
            target,
            Motion::default(),
            &mut gains,
        );
        gains
    }

    /// The head-on pair's first contact: |q(s)| = |−2 + 4s| = D at
    /// s* = (2 − D)/4, t* = t₀ − ln(1 − s*)/(K·rate) with D = 2r + margin.
    fn head_on_contact(margin: f64, rate: f64) -> f64 {
        -(1.0 - (2.0 - (2.0 * R + margin)) / 4.0).ln() / rate
    }

    /// An encounter counts once while it stays predicted, again after a
    /// gap; the updates with a prediction are counted each time; the first
    /// prediction is kept, with the pair's t* from (20).
    #[test]
    fn encounters_count_once_per_predicted_stretch() {
        let ctl = controller(Law::Enclosing);
        let mut av = Avoidance::new(Strategy::None, PathModel::Straight, 2, 1.0, R, 0.05);
        update(&mut av, &ctl, 0.0, &HEAD_ON, AWAY);
        assert_eq!(av.fresh_predictions().len(), 1);
        update(&mut av, &ctl, 0.1, &HEAD_ON, AWAY);
        assert!(av.fresh_predictions().is_empty());
        update(&mut av, &ctl, 0.2, &PLACED, AWAY);
        update(&mut av, &ctl, 0.3, &HEAD_ON, AWAY);
        let fresh = av.fresh_predictions();
        assert_eq!(fresh.len(), 1);
        assert_eq!(
            (fresh[0].t, fresh[0].a, fresh[0].b),
            (0.3, Agent::Robot(0), Agent::Robot(1))
        );
        let s = av.summary();
        assert_eq!((s.predicted_collisions, s.updates_with_prediction), (2, 3));
        assert_eq!((s.strategy, s.margin), ("none", 0.0));
        let first = s.first_prediction.unwrap();
        assert_eq!(first.t, 0.0);
        assert!(first.min_distance.abs() < 1e-12);
        assert!((first.time_of_contact.unwrap() - head_on_contact(0.0, 1.0)).abs() < 1e-12);
        assert_eq!(av.model(), PathModel::Straight);
        assert_eq!(s.modulated_robot_updates + s.filtered_robot_updates, 0);
    }

    /// Law (23) has no target agent: a target between the robots (which
    /// law (6) would predict both robots to hit) is ignored, and the pair's
    /// relative rate is K (N − 1), here 2K for the N − 1 = 2 robots.
    #[test]
    fn formation_only_ignores_the_target_and_scales_the_rate() {
        let between = Some(Vector3::zeros());
        let mut enclosing = Avoidance::new(Strategy::None, PathModel::Straight, 2, 1.0, R, 0.05);
        update(&mut enclosing, &controller(Law::Enclosing), 0.0, &HEAD_ON, between);
        assert_eq!(enclosing.fresh_predictions().len(), 3);
        let mut av = Avoidance::new(Strategy::None, PathModel::Straight, 2, 1.0, R, 0.05);
        update(&mut av, &controller(Law::FormationOnly), 0.0, &HEAD_ON, between);
        let fresh = av.fresh_predictions();
        assert_eq!(fresh.len(), 1);
        assert_eq!(fresh[0].b, Agent::Robot(1));
        assert!((fresh[0].time_of_contact.unwrap() - head_on_contact(0.0, 2.0)).abs() < 1e-12);
    }

    /// Each strategy predicts with its own margin (a larger contact
    /// distance, an earlier t*) and reports its label.
    #[test]
    fn strategies_predict_with_their_margin() {
        let ctl = controller(Law::Enclosing);
        let gm = GainModulation::default();
        let cbf = CbfParams::default();
        for (strategy, label, margin) in [
            (Strategy::GainModulation(gm), "gain_modulation", gm.margin),
            (Strategy::Cbf(cbf), "cbf", cbf.margin),
        ] {
            assert!(margin > 0.0);
            let mut av = Avoidance::new(strategy, PathModel::Straight, 2, 1.0, R, 0.05);
            update(&mut av, &ctl, 0.0, &HEAD_ON, AWAY);
            let s = av.summary();
            assert_eq!((s.strategy, s.margin), (label, margin));
            let t = s.first_prediction.unwrap().time_of_contact.unwrap();
            assert!((t - head_on_contact(margin, 1.0)).abs() < 1e-12, "{label}: {t}");
        }
    }

    /// Gain modulation schedules the predicted pair's gains and counts the
    /// robots running a modulated gain; with nothing predicted the gains
    /// stay nominal.
    #[test]
    fn gain_modulation_schedules_and_counts() {
        let ctl = controller(Law::Enclosing);
        let gm = GainModulation::default();
        let mut av = Avoidance::new(Strategy::GainModulation(gm), PathModel::Straight, 2, 1.0, R, 0.05);
        let gains = update(&mut av, &ctl, 0.0, &HEAD_ON, AWAY);
        let modulated = gains.gains.iter().filter(|&&k| k != 1.0).count();
        assert!(modulated >= 1);
        assert!(gains.gains.iter().all(|&k| k == 1.0 || (k - gm.factor).abs() < 1e-12));
        assert_eq!(av.summary().modulated_robot_updates, modulated);
        let mut quiet = Avoidance::new(Strategy::GainModulation(gm), PathModel::Straight, 2, 1.0, R, 0.05);
        let gains = update(&mut quiet, &ctl, 0.0, &PLACED, AWAY);
        assert_eq!(gains, ctl.nominal_gains());
        assert_eq!(quiet.summary().modulated_robot_updates, 0);
    }

    /// The CBF runs after the commands: its first-order form unless the
    /// order is `Auto` on rigid robots (then through the velocity loop),
    /// and the summary adds up what each call changed.
    #[test]
    fn the_cbf_filter_follows_its_order_and_is_counted() {
        let closing = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        let near = [Vector3::new(-0.3, 0.0, 0.0), Vector3::new(0.3, 0.0, 0.0)];
        let v = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(-0.5, 0.0, 0.0)];
        let motion = Motion {
            velocities: &v,
            accelerations: &[],
            target_velocity: None,
        };
        let rigid = PathModel::Rigid {
            velocity_gain: 4.0,
            lag: 0.05,
        };
        let first = CbfParams::default();
        let auto = CbfParams {
            order: cbf::CbfOrder::Auto,
            ..first
        };
        let mut expect_first = closing;
        cbf::filter(&first, &near, None, None, R, 0.05, &mut expect_first, &mut Vec::new());
        let mut expect_second = closing;
        cbf::filter_second_order(
            &auto,
            4.0,
            &near,
            &v,
            None,
            None,
            R,
            0.05,
            &mut expect_second,
            &mut Vec::new(),
        );
        assert!((expect_first[0] - expect_second[0]).norm() > 1e-3);
        for (p, model, expect) in [
            (first, rigid, expect_first),
            (auto, rigid, expect_second),
            (auto, PathModel::Straight, expect_first),
        ] {
            let mut av = Avoidance::new(Strategy::Cbf(p), model, 2, 1.0, R, 0.05);
            for _ in 0..2 {
                let mut cmds = closing;
                av.after_commands(&near, None, motion, &mut cmds);
                assert_eq!(cmds, expect, "{p:?} {model:?}");
            }
            let changed = expect.iter().zip(&closing).filter(|(a, b)| a != b).count();
            assert!(changed >= 1);
            assert_eq!(av.summary().filtered_robot_updates, 2 * changed);
            assert_eq!(av.summary().infeasible_robot_updates, 0);
        }
        // Overlapping robots: the infeasible QPs are counted.
        let squeezed = [
            Vector3::new(-0.05, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::new(0.05, 0.0, 0.0),
        ];
        let mut cmds = [Vector3::zeros(); 3];
        let stats = cbf::filter(
            &first,
            &squeezed,
            None,
            None,
            R,
            0.05,
            &mut cmds.clone(),
            &mut Vec::new(),
        );
        assert!(stats.infeasible >= 1);
        let mut av = Avoidance::new(Strategy::Cbf(first), PathModel::Straight, 3, 1.0, R, 0.05);
        av.after_commands(&squeezed, None, Motion::default(), &mut cmds);
        assert_eq!(av.summary().infeasible_robot_updates, stats.infeasible);
        // Other strategies leave the commands alone.
        let mut av = Avoidance::new(Strategy::None, PathModel::Straight, 2, 1.0, R, 0.05);
        let mut cmds = closing;
        av.after_commands(&near, None, motion, &mut cmds);
        assert_eq!(cmds, closing);
    }

    /// With the audit on, each predicted collision is followed: predicted
    /// closest approach 0 m at ln 2 / K (s_min = ½ of the head-on segment)
    /// against the flown 2 m at t = 0 gives errors −2 m and ln 2 s; rigid
    /// robots audit both predictors; without the audit there is none.
    #[test]
    fn the_audit_follows_the_predictions() {
        let ctl = controller(Law::Enclosing);
        let mut av = Avoidance::new(Strategy::None, PathModel::Straight, 2, 1.0, R, 0.05).with_audit();
        update(&mut av, &ctl, 0.0, &HEAD_ON, AWAY);
        av.observe(0.0, &HEAD_ON, AWAY);
        let audit = av.into_summary().prediction_audit.unwrap();
        assert_eq!(audit.len(), 1);
        assert_eq!((audit[0].predictor, audit[0].predictions), ("straight", 1));
        assert!((audit[0].distance_bias.unwrap() + 2.0).abs() < 1e-12);
        assert!((audit[0].time_bias.unwrap() - 2f64.ln()).abs() < 1e-12);
        let rigid = PathModel::Rigid {
            velocity_gain: 4.0,
            lag: 0.05,
        };
        let mut av = Avoidance::new(Strategy::None, rigid, 2, 1.0, R, 0.05).with_audit();
        update(&mut av, &ctl, 0.0, &HEAD_ON, AWAY);
        av.observe(0.0, &HEAD_ON, AWAY);
        let audit = av.into_summary().prediction_audit.unwrap();
        let labels: Vec<_> = audit.iter().map(|a| (a.predictor, a.predictions)).collect();
        assert_eq!(labels, vec![("rigid", 1), ("straight", 1)]);
        // The second is (20)'s own prediction (closest at ln 2 / K), not the rigid one again.
        assert!((audit[1].time_bias.unwrap() - 2f64.ln()).abs() < 1e-12);
        assert!((audit[0].time_bias.unwrap() - 2f64.ln()).abs() > 1e-3);
        let plain = Avoidance::new(Strategy::None, PathModel::Straight, 2, 1.0, R, 0.05);
        assert_eq!(plain.into_summary().prediction_audit, None);
    }
}
