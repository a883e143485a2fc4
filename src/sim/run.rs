//! The simulation loop: one readable function with a fixed step, step
//! counter k and t = k·dt. Per step: read states → (at control ticks)
//! measure → solve R → predict and schedule gains → commands → safety
//! filter → (when observed) metrics and recording → advance the dynamics →
//! count contacts. A run always ends with a value ([`Outcome`]), never a
//! panic.

use super::dynamics::{Observation, Step};
use super::models;
use super::outcome::Outcome;
use crate::avoidance::path_model::PathModel;
use crate::avoidance::strategy::{Avoidance, AvoidanceSummary, Motion, Strategy};
use crate::contacts::{Contacts, EncounterCounter};
use crate::control::enclosing::{Controller, Measurement};
use crate::metrics::tracker::{Instant, Metrics, Tracker};
use crate::record::{Recorder, Row, RowView, Trajectory, ViewEvent, MAX_VIEW_EVENTS};
use crate::scenario::{DynamicsModel, Scenario};
use crate::sensing::SensorNoise;
use crate::theory::Saturation;
use nalgebra::Vector3;

/// Everything a run produced; the report layer turns it into the summary.
#[derive(Debug)]
pub struct RunResult {
    pub outcome: Outcome,
    /// "integrator" or "rigid".
    pub dynamics: &'static str,
    /// Steps taken.
    pub steps: usize,
    /// Time of the last recorded row (s).
    pub simulated_time: f64,
    pub metrics: Metrics,
    /// Counted encounters; `None` when the robots have no size.
    pub contacts: Option<Contacts>,
    /// Prediction and avoidance counters; `None` when nothing was predicted.
    pub avoidance: Option<AvoidanceSummary>,
    /// FNV-1a over the bits of every recorded row (`RowHasher`).
    pub trajectory_hash: u64,
    /// Rows recorded (all of them; `trajectory` may hold fewer).
    pub rows_recorded: usize,
    /// A streamed run keeps only the figures' rows in `trajectory`.
    pub thinned: bool,
    /// The first error writing a streamed `trajectory.csv`.
    pub write_error: Option<std::io::Error>,
    /// How long actuators were at a limit (Rigid).
    pub saturation: Option<Saturation>,
    /// What downwash and wind did (worlds with `aero`).
    pub aero: Option<crate::aero::field::AeroSummary>,
    pub trajectory: Trajectory,
    /// Contacts and new predictions in time order, at most
    /// [`MAX_VIEW_EVENTS`], kept when the recorder wants row views.
    pub events: Vec<ViewEvent>,
}

/// Runs a scenario to the end (or to its first failure), keeping every row.
pub fn run(scenario: &Scenario) -> RunResult {
    run_into(scenario, Recorder::keep_all())
}

/// Rows a run of `scenario` to its end records.
/// The path model collision prediction uses for these dynamics: (20) for
/// the integrator; for rigid bodies the linearised loop of the summary's
/// rigid theory (velocity gain K_v, attitude lag τ = K_d/K_p).
pub fn path_model(dynamics: &DynamicsModel) -> PathModel {
    match dynamics {
        DynamicsModel::Integrator => PathModel::Straight,
        DynamicsModel::Rigid { vehicle, .. } => PathModel::Rigid {
            velocity_gain: vehicle.velocity_gain,
            lag: vehicle.rate_gain / vehicle.attitude_gain,
        },
    }
}

pub fn expected_rows(scenario: &Scenario) -> usize {
    let steps = scenario.step_count();
    steps / scenario.record_stride + 1 + usize::from(steps % scenario.record_stride != 0)
}

/// Runs a scenario, sending every recorded row to `recorder`.
pub fn run_into(scenario: &Scenario, mut recorder: Recorder) -> RunResult {
    let n = scenario.robot_count();
    let dt = scenario.dt;
    let steps = scenario.step_count();
    let target = &scenario.target;
    let mut ctl = Controller::new(scenario.controller.clone(), scenario.law, scenario.offsets.clone());
    let mut gains = ctl.nominal_gains();
    let mut dynamics = models::build(scenario);
    let every_step = dynamics.observation() == Observation::EveryStep;
    let view = recorder.wants_view();
    let mut events = Vec::new();
    let mut keep_event = |e: ViewEvent| {
        if view && events.len() < MAX_VIEW_EVENTS {
            events.push(e);
        }
    };
    let contact_event = |e: &crate::contacts::ContactEvent| ViewEvent {
        t: e.t,
        a: e.a,
        b: e.b,
        predicted: None,
    };
    let mut encounters = dynamics.contact_source().map(|src| {
        let mut c = EncounterCounter::new(src.contact_label());
        c.update(0.0, src).iter().for_each(|e| keep_event(contact_event(e)));
        c
    });
    // Prediction runs when a strategy is set or the world asks to count
    // predictions (it needs the robots' radius); the strategy decides
    // whether anything acts on it.
    let predict = scenario.avoidance != Strategy::None || scenario.count_predictions;
    let mut avoidance = scenario
        .robot_radius
        .filter(|_| predict)
        .map(|r| {
            Avoidance::new(
                scenario.avoidance,
                path_model(&scenario.dynamics),
                n,
                ctl.params().gain,
                r,
                scenario.target_radius,
            )
        })
        .map(|a| if scenario.count_predictions { a.with_audit() } else { a });
    let rigid_paths = avoidance
        .as_ref()
        .is_some_and(|a| matches!(a.model(), PathModel::Rigid { .. }));
    let mut tick_velocities = vec![Vector3::zeros(); if rigid_paths { n } else { 0 }];
    let mut tick_accelerations = tick_velocities.clone();
    let mut tracker = Tracker::new(&scenario.offsets, scenario.target.exists(), scenario.comm_radius)
        .with_row_checks(scenario.expect.target_inside_hull_after, steps as f64 * dt);
    let mut noise = scenario.sensing_noise.map(|(std, seed)| SensorNoise::new(std, seed));
    // The controller's R at a tick is the metrics' R too when it was solved
    // from the true positions (no sensing noise).
    let tick_rotation_is_truth = noise.is_none();

    let mut last_row_t = 0.0;
    let mut pos = vec![Vector3::zeros(); n];
    let mut measured = vec![Vector3::zeros(); n];
    let mut cmds = vec![Vector3::zeros(); n];
    let mut velocities = vec![Vector3::zeros(); n];
    let mut outcome = Outcome::Completed;
    let mut k = 0usize;
    loop {
        let t = k as f64 * dt;
        let target_now = target.position(t);
        let control_tick = scenario.control_stride.is_none_or(|s| k % s == 0);
        let first_contact = encounters.as_ref().and_then(|c| c.first());
        let collided = first_contact.filter(|_| scenario.stop_on_collision);
        let last = k == steps || collided.is_some();
        let observe = every_step || control_tick || k % scenario.record_stride == 0 || last;
        if observe {
            dynamics.positions(&mut pos);
            if let Some(diverged) = super::outcome::diverged(&*dynamics, &pos, t) {
                outcome = diverged;
                break;
            }
        }

        // Control: continuously (every step; RK4 evaluates the stages
        // itself) or at control ticks, on possibly noisy measurements.
        let mut tick_rotation = None;
        if control_tick && k < steps {
            measured.copy_from_slice(&pos);
            let mut target_meas = target_now;
            if let Some(noise) = &mut noise {
                measured.iter_mut().for_each(|p| noise.perturb(p));
                if let Some(p) = &mut target_meas {
                    noise.perturb(p);
                }
            }
            let m = Measurement {
                robots: &measured,
                target: target_meas,
                target_velocity: target.velocity(t),
            };
            let solve = ctl.solve(&m);
            if let Some(a) = &mut avoidance {
                if rigid_paths {
                    dynamics.velocities(&cmds, &mut tick_velocities);
                    dynamics.accelerations(&mut tick_accelerations);
                }
                let motion = Motion {
                    velocities: &tick_velocities,
                    accelerations: &tick_accelerations,
                    target_velocity: target.velocity(t),
                };
                a.before_commands(t, &ctl, &solve.rotation, &measured, target_meas, motion, &mut gains);
                for p in a.fresh_predictions() {
                    keep_event(ViewEvent {
                        t: p.t,
                        a: p.a,
                        b: p.b,
                        predicted: Some(p.time_of_contact),
                    });
                }
            }
            ctl.commands(&m, &solve, &gains, &mut cmds);
            if let Some(a) = &mut avoidance {
                let motion = Motion {
                    velocities: &tick_velocities,
                    accelerations: &tick_accelerations,
                    target_velocity: target.velocity(t),
                };
                a.after_commands(&measured, target_meas, motion, &mut cmds);
            }
            tick_rotation = tick_rotation_is_truth.then_some(solve.rotation);
        }

        if observe {
            // Observe and record the state at t.
            let kabsch = tick_rotation.unwrap_or_else(|| ctl.rotation(&pos, target_now));
            let gamma = ctl.cost(&pos, target_now, &kabsch.rotation);
            if !gamma.is_finite() {
                // Finite but astronomically large positions overflow γ: the
                // run has diverged; stop before recording it.
                let robot = (0..n)
                    .max_by(|&a, &b| pos[a].norm().total_cmp(&pos[b].norm()))
                    .unwrap_or(0);
                outcome = Outcome::NonFinite {
                    t,
                    robot,
                    what: super::dynamics::Diverged::Cost,
                };
                break;
            }
            dynamics.velocities(&cmds, &mut velocities);
            if let Some(a) = &mut avoidance {
                a.observe(t, &pos, target_now);
            }
            tracker.observe(&Instant {
                t,
                robots: &pos,
                target: target_now,
                gamma,
                rotation: &kabsch,
                speed_max: velocities.iter().map(|u| u.norm()).fold(0.0, f64::max),
            });
            if k % scenario.record_stride == 0 || last {
                tracker.sample_for_fit(t, gamma);
                tracker.observe_row(t, &pos, target_now, gamma);
                let attitude = scenario
                    .record_attitude
                    .then(|| (0..n).filter_map(|i| dynamics.attitude(i, cmds[i])).collect());
                let view = if view {
                    RowView {
                        attitude: (0..n).map(|i| dynamics.attitude(i, cmds[i])).collect(),
                        // Only a strategy changes gains (counting predictions does not).
                        gains: (scenario.avoidance != Strategy::None).then(|| gains.gains.clone()),
                    }
                } else {
                    RowView::default()
                };
                recorder.push(Row {
                    t,
                    target: target_now,
                    robots: pos.clone(),
                    gamma,
                    rotation: kabsch.rotation,
                    attitude,
                    view,
                    aero: scenario
                        .record_aero
                        .then(|| (0..n).filter_map(|i| dynamics.aero(i)).collect()),
                });
                last_row_t = t;
            }
            if let Some(c) = collided {
                outcome = Outcome::Collided { t: c.t, a: c.a, b: c.b };
            }
            if last {
                break;
            }
        }

        // Advance the dynamics from t to t + dt, then count contacts there.
        let mut field = |t: f64, q: &[Vector3<f64>], out: &mut [Vector3<f64>]| {
            let m = Measurement {
                robots: q,
                target: target.position(t),
                target_velocity: target.velocity(t),
            };
            ctl.solve_and_command(&m, &gains, out);
        };
        let continuous = scenario.control_stride.is_none();
        dynamics.advance(Step {
            t,
            dt,
            commands: &cmds,
            target_next: target.position(t + dt),
            law: if continuous { Some(&mut field) } else { None },
        });
        k += 1;
        if let (Some(c), Some(src)) = (&mut encounters, dynamics.contact_source()) {
            c.update(k as f64 * dt, src)
                .iter()
                .for_each(|e| keep_event(contact_event(e)));
        }
    }

    let ended_finite = !matches!(outcome, Outcome::NonFinite { .. });
    let recorded = recorder.finish();
    let mut metrics = tracker.finish(ended_finite);
    if k < steps {
        // Stopped early: the last third of the run that happened, from the
        // rows kept (all of them unless streamed and thinned).
        let from = last_row_t * 2.0 / 3.0;
        let tail: Vec<f64> = recorded
            .trajectory
            .rows
            .iter()
            .filter(|r| r.t >= from)
            .map(|r| r.gamma)
            .collect();
        metrics.gamma_mean_last_third = (!tail.is_empty()).then(|| tail.iter().sum::<f64>() / tail.len() as f64);
    }
    RunResult {
        outcome,
        dynamics: dynamics.label(),
        steps: k,
        simulated_time: if recorded.rows > 0 { last_row_t } else { 0.0 },
        metrics,
        contacts: encounters.map(EncounterCounter::into_log),
        avoidance: avoidance.map(Avoidance::into_summary),
        saturation: dynamics.saturation(),
        aero: dynamics.aero_summary(),
        trajectory_hash: recorded.hash,
        rows_recorded: recorded.rows,
        thinned: recorded.thinned,
        write_error: recorded.error,
        trajectory: recorded.trajectory,
        events,
    }
}
