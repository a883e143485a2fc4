//! The simulation loop: one readable function with a fixed step, step
//! counter k and t = k·dt. Per step: read states → (at control ticks)
//! measure and compute commands → record and observe metrics → advance
//! the dynamics. A run always ends with a value ([`Outcome`]), never a panic.

use crate::avoidance::modulate::{Avoidance, Strategy};
use crate::control::enclosing::{Controller, Measurement};
use crate::metrics::{record_contact, Agent, Contacts, Instant, Summary, Tracker};
use crate::record::{RobotAttitude, Row, Trajectory};
use crate::scenario::{DynamicsSpec, Scenario};
use crate::sim::integrator::{hold_step, Rk4};
use crate::sim::rigid::{RigidConfig, RigidWorld};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Completed,
    /// A state became NaN/inf (the run stops before recording it).
    NonFinite {
        t: f64,
        robot: usize,
    },
    /// `stop_on_collision` and a contact happened.
    Collided {
        t: f64,
        a: Agent,
        b: Agent,
    },
}

impl Outcome {
    pub fn label(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::NonFinite { .. } => "non_finite",
            Outcome::Collided { .. } => "collided",
        }
    }

    /// A one-line explanation for failed runs.
    pub fn message(&self) -> Option<String> {
        match self {
            Outcome::Completed => None,
            Outcome::NonFinite { t, robot } => Some(format!(
                "robot r{robot}'s state became non-finite at t = {t} s; try a smaller dt or a lower gain"
            )),
            Outcome::Collided { t, a, b } => Some(format!(
                "{a} and {b} collided at t = {t} s and the world sets stop_on_collision: true"
            )),
        }
    }
}

#[derive(Debug, Clone)]
pub struct RunResult {
    pub outcome: Outcome,
    pub summary: Summary,
    pub trajectory: Trajectory,
}

/// Gaussian sensing noise on every position the controller reads.
struct SensorNoise {
    dist: Normal<f64>,
    rng: ChaCha8Rng,
}

impl SensorNoise {
    fn perturb(&mut self, p: &mut Vector3<f64>) {
        for x in p.iter_mut() {
            *x += self.dist.sample(&mut self.rng);
        }
    }
}

/// The dynamics behind the loop: an enum, so a new model is one more arm.
enum Dynamics {
    Integrator { q: Vec<Vector3<f64>>, rk4: Rk4 },
    Rigid(Box<RigidWorld>),
}

impl Dynamics {
    fn new(scenario: &Scenario) -> Self {
        match &scenario.dynamics {
            DynamicsSpec::Integrator => Dynamics::Integrator {
                q: scenario.robots.clone(),
                rk4: Rk4::default(),
            },
            DynamicsSpec::Rigid { vehicle, .. } => {
                let cfg = RigidConfig {
                    dt: scenario.dt,
                    target_radius: scenario.target_radius,
                    prediction_distance: None,
                };
                let target = scenario.target.position(0.0);
                Dynamics::Rigid(Box::new(RigidWorld::new(vehicle, &scenario.robots, target, &cfg)))
            }
        }
    }

    fn label(&self) -> &'static str {
        match self {
            Dynamics::Integrator { .. } => "integrator",
            Dynamics::Rigid(_) => "rigid",
        }
    }

    fn positions(&self, out: &mut [Vector3<f64>]) {
        match self {
            Dynamics::Integrator { q, .. } => out.copy_from_slice(q),
            Dynamics::Rigid(w) => w.robot_positions(out),
        }
    }

    /// Largest robot speed now: the commanded one for the integrator (it
    /// moves exactly as commanded), the body's for rigid robots.
    fn peak_speed(&self, cmds: &[Vector3<f64>], scratch: &mut [Vector3<f64>]) -> f64 {
        let v: &[Vector3<f64>] = match self {
            Dynamics::Integrator { .. } => cmds,
            Dynamics::Rigid(w) => {
                w.robot_velocities(scratch);
                scratch
            }
        };
        v.iter().map(|u| u.norm()).fold(0.0, f64::max)
    }
}

/// Runs a scenario to the end (or to its first failure).
pub fn run(scenario: &Scenario) -> RunResult {
    let n = scenario.robot_count();
    let dt = scenario.dt;
    let steps = scenario.step_count();
    let target = &scenario.target;
    let mut ctl = Controller::new(scenario.controller.clone(), scenario.law, scenario.offsets.clone());
    let mut dynamics = Dynamics::new(scenario);
    let rigid = matches!(dynamics, Dynamics::Rigid(_));
    // Integrator "contacts" are sphere overlaps; rigid ones come from the engine.
    let overlap_radii = scenario
        .robot_radius
        .filter(|_| !rigid)
        .map(|r| (r, scenario.target_radius));
    let mut engine_contacts = rigid.then(|| Contacts {
        source: "engine",
        ..Default::default()
    });
    let mut new_contact: Option<(f64, Agent, Agent)> = None;
    // Prediction runs when a strategy is set or the world asks to count
    // predictions (it needs the robots' radius); the strategy decides
    // whether anything acts on it.
    let predict = scenario.avoidance != Strategy::None || scenario.count_predictions;
    let mut avoidance = scenario
        .robot_radius
        .filter(|_| predict)
        .map(|r| Avoidance::new(scenario.avoidance, n, r, scenario.target_radius));
    let mut tracker = Tracker::new(&scenario.offsets, scenario.comm_radius, overlap_radii);
    let mut noise = scenario.sensing_noise.map(|(std, seed)| SensorNoise {
        dist: Normal::new(0.0, std).expect("validated: std is finite and ≥ 0"),
        rng: ChaCha8Rng::seed_from_u64(seed),
    });

    let mut trajectory = Trajectory::default();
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
        let stopping = k == steps || (scenario.stop_on_collision && new_contact.is_some());
        // The integrator is observed every step. Rigid runs are observed at
        // control ticks, recorded rows and the end (metrics sampled at the
        // control rate), while the engine counts contacts every step: the
        // per-step path stays inner loops + rapier.
        let sample = !rigid || control_tick || k % scenario.record_stride == 0 || stopping;
        if sample {
            dynamics.positions(&mut pos);
            if let Some(robot) = pos.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
                outcome = Outcome::NonFinite { t, robot };
                break;
            }
        }

        // Control: continuously (every step; RK4 evaluates the stages
        // itself) or at control ticks, on possibly noisy measurements:
        // predict → modulate gains → commands → safety filter.
        if control_tick && k < steps {
            measured.copy_from_slice(&pos);
            let mut target_meas = target_now;
            if let Some(noise) = &mut noise {
                measured.iter_mut().for_each(|p| noise.perturb(p));
                if let Some(p) = &mut target_meas {
                    noise.perturb(p);
                }
            }
            if let Some(a) = &mut avoidance {
                a.before_commands(t, &mut ctl, &measured, target_meas);
            }
            let m = Measurement {
                robots: &measured,
                target: target_meas,
                target_velocity: target.velocity(t),
            };
            ctl.commands(&m, &mut cmds);
            if let Some(a) = &mut avoidance {
                a.after_commands(&measured, target_meas, target.velocity(t), &mut cmds);
            }
        }

        if !sample {
            if let Dynamics::Rigid(w) = &mut dynamics {
                step_rigid(
                    w,
                    &cmds,
                    target.position(t + dt),
                    &mut engine_contacts,
                    &mut new_contact,
                );
            }
            k += 1;
            continue;
        }

        // Observe and record the state at t.
        let (gamma, kabsch) = ctl.min_cost(&pos, target_now);
        if !gamma.is_finite() {
            // Finite but astronomically large positions overflow γ: the run
            // has diverged; stop before recording it.
            let robot = (0..n)
                .max_by(|&a, &b| pos[a].norm().total_cmp(&pos[b].norm()))
                .unwrap_or(0);
            outcome = Outcome::NonFinite { t, robot };
            break;
        }
        let speed = dynamics.peak_speed(&cmds, &mut velocities);
        let overlaps = tracker.observe(&Instant {
            t,
            robots: &pos,
            target: target_now,
            gamma,
            rotation: &kabsch,
            speed_max: speed,
            pairwise: true,
        });
        if overlaps > 0 && new_contact.is_none() {
            let (a, b) = first_overlap(&pos, target_now, scenario);
            new_contact = Some((t, a, b));
        }
        let collided = new_contact.filter(|_| scenario.stop_on_collision);
        let last = k == steps || collided.is_some();
        if k % scenario.record_stride == 0 || last {
            tracker.sample_for_fit(t, gamma);
            let attitude = match (&dynamics, scenario.record_attitude) {
                (Dynamics::Rigid(w), true) => Some(
                    (0..n)
                        .map(|i| {
                            let a = w.attitude(i);
                            RobotAttitude {
                                quaternion: a.quat_wxyz,
                                omega_b: a.omega_b,
                                rotor_thrusts: a.rotor_thrusts,
                                vel_cmd: cmds[i],
                            }
                        })
                        .collect(),
                ),
                _ => None,
            };
            let robots = pos.clone();
            trajectory.rows.push(Row {
                t,
                target: target_now,
                robots,
                gamma,
                rotation: kabsch.rotation,
                attitude,
            });
        }
        if let Some((t, a, b)) = collided {
            outcome = Outcome::Collided { t, a, b };
        }
        if last {
            break;
        }

        // Advance the dynamics from t to t + dt.
        match &mut dynamics {
            Dynamics::Integrator { q, rk4 } => match scenario.control_stride {
                None => rk4.step(&mut ctl, target, t, dt, q, &cmds),
                Some(_) => hold_step(q, &cmds, dt),
            },
            Dynamics::Rigid(w) => step_rigid(
                w,
                &cmds,
                target.position(t + dt),
                &mut engine_contacts,
                &mut new_contact,
            ),
        }
        k += 1;
    }

    let simulated_time = trajectory.rows.last().map_or(0.0, |r| r.t);
    let mut summary = tracker.finish(
        &scenario.name,
        dynamics.label(),
        n,
        outcome.label(),
        simulated_time,
        k,
        2.0 * ctl.relative_rate(),
        engine_contacts,
    );
    summary.trajectory_hash = format!("{:016x}", trajectory.state_hash());
    if let Some(a) = &avoidance {
        summary.predicted_collisions = Some(a.summary().predicted_collisions);
        summary.avoidance = Some(a.summary().clone());
    }
    RunResult {
        outcome,
        summary,
        trajectory,
    }
}

/// One rapier step; new engine contacts go into the log and the first one
/// is remembered (for `stop_on_collision`).
fn step_rigid(
    w: &mut RigidWorld,
    cmds: &[Vector3<f64>],
    target_next: Option<Vector3<f64>>,
    log: &mut Option<Contacts>,
    first: &mut Option<(f64, Agent, Agent)>,
) {
    for ev in w.step(cmds, target_next) {
        if let Some(log) = log {
            record_contact(log, ev.t, ev.a, ev.b);
        }
        first.get_or_insert((ev.t, ev.a, ev.b));
    }
}

/// The closest overlapping pair (for the stop-on-collision message).
fn first_overlap(pos: &[Vector3<f64>], target: Option<Vector3<f64>>, s: &Scenario) -> (Agent, Agent) {
    let r = s.robot_radius.unwrap_or(0.0);
    let mut best = (f64::INFINITY, Agent::Robot(0), Agent::Robot(0));
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let gap = (pos[i] - pos[j]).norm() - 2.0 * r;
            if gap < best.0 {
                best = (gap, Agent::Robot(i), Agent::Robot(j));
            }
        }
        if let Some(p) = target {
            let gap = (pos[i] - p).norm() - r - s.target_radius;
            if gap < best.0 {
                best = (gap, Agent::Robot(i), Agent::Target);
            }
        }
    }
    (best.1, best.2)
}
