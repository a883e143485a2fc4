//! A steppable run: [`Simulation`] holds everything `sim::run` used to keep
//! in one function's locals, so a caller can advance a world one physics
//! step ([`Simulation::step`]) or one control update
//! ([`Simulation::step_control`]) at a time, read its state in between, fly
//! it with its own [`ControlLaw`] or with commands it supplies itself
//! ([`Simulation::set_commands`]), and still get the same safety filter,
//! dynamics, metrics, recording and report as `dronesim WORLD.ron`.
//!
//! Per step k (t = k·dt): read states → (at control ticks) measure → the
//! snapshot's R → predict and schedule gains → commands (the law, or the
//! caller's) → safety filter → (when observed) metrics and recording →
//! advance the dynamics → count contacts.

use super::dynamics::{Dynamics, Observation as ObserveAt, Step};
use super::models;
use super::outcome::Outcome;
use super::result::RunResult;
use crate::avoidance::path_model::PathModel;
use crate::avoidance::strategy::{Avoidance, AvoidanceSummary, Motion, Strategy};
use crate::contacts::{ContactEvent, Contacts, EncounterCounter};
use crate::control::classical::{ConsensusLaw, DistanceLaw, Extras, LawChoice};
use crate::control::cost::{FormationCost, Law};
use crate::control::enclosing::{random_rotations, Controller, Frames};
use crate::control::kabsch::Kabsch;
use crate::control::law::{ControlLaw, GainSchedule, LawSummary, Observation, Snapshot};
use crate::error::InputError;
use crate::metrics::tracker::{Instant, Tracker};
use crate::record::{Recorder, Row, RowView, ViewEvent, MAX_VIEW_EVENTS};
use crate::scenario::DynamicsModel;
use crate::scenario::Scenario;
use crate::sensing::SensorNoise;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::cell::OnceCell;

/// Who decides the velocity commands at a control update.
enum Commander {
    /// A control law, on the robots' observation.
    Law(Box<dyn ControlLaw>),
    /// The caller ([`Simulation::set_commands`]): world-frame commands held
    /// until replaced.
    External(Vec<Vector3<f64>>),
}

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

/// A world being simulated, one step at a time.
///
/// ```
/// use dronesim::{Scenario, Simulation};
/// # fn main() -> Result<(), dronesim::Error> {
/// let world = "(name: \"doc\", duration: 1.0, dt: 0.01, formation: Tetrahedron(radius: 1.0),
///               target: Static((0.0, 0.0, 0.0)),
///               robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.0)]))";
/// let scenario = Scenario::from_source("doc.ron".as_ref(), world)?;
/// let mut sim = Simulation::new(&scenario);
/// while sim.step_control() {
///     assert!(sim.time() <= 1.0);
/// }
/// let report = sim.finish();
/// assert_eq!(report.outcome.label(), "completed");
/// # Ok(())
/// # }
/// ```
pub struct Simulation {
    scenario: Scenario,
    cost: FormationCost,
    commander: Commander,
    /// Which law flies (for the summary).
    law: LawSummary,
    gains: GainSchedule,
    /// P_i per robot (`frames: Local`); empty in a common frame.
    frames: Vec<Matrix3<f64>>,
    dynamics: Box<dyn Dynamics + Send>,
    every_step: bool,
    view: bool,
    events: Vec<ViewEvent>,
    encounters: Option<EncounterCounter>,
    avoidance: Option<Avoidance>,
    rigid_paths: bool,
    tick_velocities: Vec<Vector3<f64>>,
    tick_accelerations: Vec<Vector3<f64>>,
    tracker: Option<Tracker>,
    noise: Option<SensorNoise>,
    /// What each robot knows (worlds with `comms`).
    comms: Option<crate::comms::run::CommsRun>,
    /// The R of a tick is the metrics' R too when it was solved from the
    /// true positions (no sensing noise).
    tick_rotation_is_truth: bool,
    recorder: Recorder,
    last_row_t: f64,
    pos: Vec<Vector3<f64>>,
    measured: Vec<Vector3<f64>>,
    cmds: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    outcome: Outcome,
    k: usize,
    steps: usize,
    finished: bool,
}

// A simulation moves between threads (sweeps, bindings).
const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<Simulation>();
};

/// The law a world file chose (`controller.law`).
fn world_law(s: &Scenario) -> Box<dyn ControlLaw> {
    if let Some(law) = crate::comms::run::CommsRun::world_law(s) {
        return Box::new(law);
    }
    let extras = Extras {
        max_speed: s.controller.max_speed,
        target_feedforward: s.controller.target_feedforward,
    };
    let gain = s.controller.gain;
    match &s.control_law {
        LawChoice::Aranda => Box::new(Controller::new(s.controller.clone(), s.law, s.offsets.clone())),
        LawChoice::Distance { edges } => Box::new(DistanceLaw::new(
            gain,
            extras,
            &s.offsets,
            s.law == Law::Enclosing,
            edges,
        )),
        LawChoice::Consensus => Box::new(ConsensusLaw::new(gain, extras).assuming_common_frame(s.assume_common_frame)),
    }
}

fn keep_event(events: &mut Vec<ViewEvent>, view: bool, e: ViewEvent) {
    if view && events.len() < MAX_VIEW_EVENTS {
        events.push(e);
    }
}

fn contact_event(e: &ContactEvent) -> ViewEvent {
    ViewEvent {
        t: e.t,
        a: e.a,
        b: e.b,
        predicted: None,
    }
}

impl Simulation {
    /// The world flown by its own law (the paper's, as configured in the
    /// world file), robots at their starts, every row kept in memory.
    pub fn new(scenario: &Scenario) -> Self {
        Self::build(
            scenario,
            Commander::Law(world_law(scenario)),
            scenario.controller.gain,
            "world",
        )
    }

    /// The world flown by `law` instead of its own. Errors when the world's
    /// avoidance modulates a gain (`GainModulation`) and `law` exposes none.
    ///
    /// ```
    /// use dronesim::{ControlLaw, Observation, Scenario, Simulation};
    /// use nalgebra::Vector3;
    /// struct Hover;
    /// impl ControlLaw for Hover {
    ///     fn name(&self) -> &str { "hover" }
    ///     fn commands(&mut self, _: &Observation, out: &mut [Vector3<f64>]) { out.fill(Vector3::zeros()) }
    /// }
    /// # fn main() -> Result<(), dronesim::Error> {
    /// let world = "(name: \"doc\", duration: 0.5, dt: 0.01, formation: Tetrahedron(radius: 1.0),
    ///               target: Static((0.0, 0.0, 0.0)),
    ///               robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.0)]))";
    /// let scenario = Scenario::from_source("doc.ron".as_ref(), world)?;
    /// let mut sim = Simulation::with_law(&scenario, Box::new(Hover))?;
    /// while sim.step() {}
    /// assert_eq!(sim.positions()[0], Vector3::new(2.0, 0.0, 0.0));
    /// # Ok(())
    /// # }
    /// ```
    pub fn with_law(scenario: &Scenario, law: Box<dyn ControlLaw>) -> Result<Self, InputError> {
        // The paper's `Controller` reads every robot's view; on a world with
        // `comms` a robot may not know another (`Observation::view` returns
        // false), and the world's own law is the limited-knowledge one.
        if scenario.comms.is_some() && law.name() == "aranda" {
            return Err(InputError::new(format!(
                "{}: the paper's Controller assumes every robot knows every other, but this world has `comms` (a robot may not)",
                scenario.name
            ))
            .hint("use Simulation::new (the world's own law runs the paper's law on what each robot knows), or a law that handles Observation::relative returning None"));
        }
        let gain = law.nominal_gain();
        Self::check_gain(scenario, gain.is_some(), law.name())?;
        Ok(Self::build(
            scenario,
            Commander::Law(law),
            gain.unwrap_or(scenario.controller.gain),
            "code",
        ))
    }

    /// The world flown by the caller: at each control update the commands
    /// last given to [`Simulation::set_commands`] (world frame, m/s; zero
    /// until set) go through the world's safety filter and dynamics. Errors
    /// when the world's avoidance modulates a gain (`GainModulation`).
    ///
    /// ```
    /// use dronesim::{Scenario, Simulation};
    /// use nalgebra::Vector3;
    /// # fn main() -> Result<(), dronesim::Error> {
    /// let world = "(name: \"doc\", duration: 1.0, dt: 0.01, formation: Tetrahedron(radius: 1.0),
    ///               target: Static((0.0, 0.0, 0.0)),
    ///               robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.0)]))";
    /// let scenario = Scenario::from_source("doc.ron".as_ref(), world)?;
    /// let mut sim = Simulation::external(&scenario)?;
    /// sim.set_commands(&[Vector3::x(); 4])?;
    /// while sim.step_control() {}
    /// assert!((sim.positions()[0].x - 3.0).abs() < 1e-9);
    /// # Ok(())
    /// # }
    /// ```
    pub fn external(scenario: &Scenario) -> Result<Self, InputError> {
        Self::check_gain(scenario, false, "external commands")?;
        let n = scenario.robot_count();
        Ok(Self::build(
            scenario,
            Commander::External(vec![Vector3::zeros(); n]),
            scenario.controller.gain,
            "external",
        ))
    }

    fn check_gain(scenario: &Scenario, has_gain: bool, law: &str) -> Result<(), InputError> {
        if matches!(scenario.avoidance, Strategy::GainModulation(_)) && !has_gain {
            return Err(InputError::new(format!(
                "{}: avoidance GainModulation modulates the law's gain, but `{law}` exposes none",
                scenario.name
            ))
            .hint("use avoidance: Cbf(..) (it filters any law's commands), or implement ControlLaw::nominal_gain"));
        }
        Ok(())
    }

    /// `source`: who chose the law (`summary.json`'s `law.source`).
    fn build(scenario: &Scenario, commander: Commander, nominal_gain: f64, source: &'static str) -> Self {
        let law = match &commander {
            Commander::Law(l) => LawSummary::of(l.as_ref(), source),
            Commander::External(_) => LawSummary::external(),
        };
        let n = scenario.robot_count();
        let steps = scenario.step_count();
        let dynamics = models::build(scenario);
        let every_step = dynamics.observation() == ObserveAt::EveryStep;
        let mut events = Vec::new();
        let encounters = dynamics.contact_source().map(|src| {
            let mut c = EncounterCounter::new(src.contact_label());
            for e in c.update(0.0, src) {
                keep_event(&mut events, true, contact_event(e));
            }
            c
        });
        // Prediction runs when a strategy is set or the world asks to count
        // predictions (it needs the robots' radius); the strategy decides
        // whether anything acts on it.
        let predict = scenario.avoidance != Strategy::None || scenario.count_predictions;
        let avoidance = scenario
            .robot_radius
            .filter(|_| predict)
            .map(|r| {
                Avoidance::new(
                    scenario.avoidance,
                    path_model(&scenario.dynamics),
                    n,
                    nominal_gain,
                    r,
                    scenario.target_radius,
                )
            })
            .map(|a| if scenario.count_predictions { a.with_audit() } else { a });
        let rigid_paths = avoidance
            .as_ref()
            .is_some_and(|a| matches!(a.model(), PathModel::Rigid { .. }));
        let tick_velocities = vec![Vector3::zeros(); if rigid_paths { n } else { 0 }];
        let tracker = Tracker::new(&scenario.offsets, scenario.target.exists(), scenario.comm_radius)
            .with_row_checks(scenario.expect.target_inside_hull_after, steps as f64 * scenario.dt);
        let noise = scenario.sensing_noise.map(|(std, seed)| SensorNoise::new(std, seed));
        let comms = crate::comms::run::CommsRun::for_scenario(scenario);
        let frames = match scenario.controller.frames {
            Frames::Global => Vec::new(),
            Frames::Local { seed } => random_rotations(n, seed),
        };
        Self {
            cost: FormationCost::new(scenario.law, scenario.offsets.clone()),
            commander,
            law,
            gains: GainSchedule::nominal(n, nominal_gain),
            frames,
            dynamics,
            every_step,
            view: Recorder::keep_all().wants_view(),
            events,
            encounters,
            avoidance,
            rigid_paths,
            tick_accelerations: tick_velocities.clone(),
            tick_velocities,
            tracker: Some(tracker),
            tick_rotation_is_truth: noise.is_none() && comms.is_none(),
            noise,
            comms,
            recorder: Recorder::keep_all(),
            last_row_t: 0.0,
            pos: vec![Vector3::zeros(); n],
            measured: vec![Vector3::zeros(); n],
            cmds: vec![Vector3::zeros(); n],
            velocities: vec![Vector3::zeros(); n],
            outcome: Outcome::Completed,
            k: 0,
            steps,
            finished: false,
            scenario: scenario.clone(),
        }
    }

    /// Sends the recorded rows to `recorder` (a builder step: before the
    /// first step). `Recorder::keep_all_with_view()` keeps what the figures
    /// and replay need to write the CLI's files from memory (the Python
    /// binding's `write_outputs`).
    pub fn with_recorder(mut self, recorder: Recorder) -> Self {
        self.view = recorder.wants_view();
        self.recorder = recorder;
        self
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Simulated time (s) of the state the next step starts from: k·dt.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.scenario.dt
    }

    /// Physics steps taken.
    pub fn steps_taken(&self) -> usize {
        self.k
    }

    /// Whether the run has ended (its duration reached, a collision with
    /// `stop_on_collision`, or a non-finite state or command).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// How the run ended (`Completed` while it is still going).
    pub fn outcome(&self) -> &Outcome {
        &self.outcome
    }

    /// Whether the next step starts with a control update (where
    /// [`Simulation::set_commands`] takes effect).
    pub fn at_control_tick(&self) -> bool {
        self.scenario.control_stride.is_none_or(|s| self.k % s == 0)
    }

    /// Robot positions (m, world frame) now.
    pub fn positions(&self) -> Vec<Vector3<f64>> {
        let mut out = vec![Vector3::zeros(); self.scenario.robot_count()];
        self.dynamics.positions(&mut out);
        out
    }

    /// Robot velocities (m/s, world frame) now: the commands in force for
    /// the integrator, the bodies' for rigid dynamics.
    pub fn velocities(&self) -> Vec<Vector3<f64>> {
        let mut out = vec![Vector3::zeros(); self.scenario.robot_count()];
        self.dynamics.velocities(&self.cmds, &mut out);
        out
    }

    /// Robot attitudes (body → world) now; the identity for the integrator,
    /// which has none.
    pub fn attitudes(&self) -> Vec<UnitQuaternion<f64>> {
        (0..self.scenario.robot_count())
            .map(|i| {
                self.dynamics
                    .attitude(i, self.cmds[i])
                    .map_or(UnitQuaternion::identity(), |a| {
                        let [w, x, y, z] = a.quaternion;
                        UnitQuaternion::new_normalize(nalgebra::Quaternion::new(w, x, y, z))
                    })
            })
            .collect()
    }

    /// The target's position (m, world) now, when the world has one.
    pub fn target(&self) -> Option<Vector3<f64>> {
        self.scenario.target.position(self.time())
    }

    /// The velocity commands in force (m/s, world frame, after the safety
    /// filter), one per robot.
    pub fn commands(&self) -> &[Vector3<f64>] {
        &self.cmds
    }

    /// Encounters counted so far; `None` when the robots have no size.
    pub fn contacts(&self) -> Option<&Contacts> {
        self.encounters.as_ref().map(EncounterCounter::log)
    }

    /// Predicted collisions and avoidance counters so far; `None` when the
    /// world predicts nothing.
    pub fn predictions(&self) -> Option<&AvoidanceSummary> {
        self.avoidance.as_ref().map(Avoidance::summary)
    }

    /// External mode: the world-frame velocity commands (m/s, one per robot)
    /// to use from the next control update on. Errors for a simulation
    /// flown by a law, or a wrong count; non-finite commands end the run
    /// with outcome `non_finite` at that update.
    pub fn set_commands(&mut self, commands: &[Vector3<f64>]) -> Result<(), InputError> {
        let n = self.scenario.robot_count();
        match &mut self.commander {
            Commander::External(c) if commands.len() == n => {
                c.copy_from_slice(commands);
                Ok(())
            }
            Commander::External(_) => Err(InputError::new(format!(
                "set_commands: {} commands for {n} robots",
                commands.len()
            ))
            .hint("give one velocity command per robot, in robot order")),
            Commander::Law(law) => Err(InputError::new(format!(
                "set_commands: this simulation is flown by the law `{}`",
                law.name()
            ))
            .hint("build it with Simulation::external to supply the commands yourself")),
        }
    }

    /// Advances up to the next control update (or the end): one physics
    /// step, then more until the next step starts with a control update.
    /// Returns `false` once the run has finished.
    pub fn step_control(&mut self) -> bool {
        loop {
            if !self.step() {
                return false;
            }
            if self.at_control_tick() {
                return true;
            }
        }
    }

    /// Runs to the end and returns the raw result (what the report is
    /// assembled from; [`Simulation::finish`] gives the report).
    pub fn finish_run(mut self) -> RunResult {
        while self.step() {}
        let ended_finite = !matches!(self.outcome, Outcome::NonFinite { .. });
        let recorded = self.recorder.finish();
        let tracker = self.tracker.take().expect("the tracker is taken only here");
        let mut metrics = tracker.finish(ended_finite);
        if self.k < self.steps {
            // Stopped early: the last third of the run that happened, from the
            // rows kept (all of them unless streamed and thinned).
            let from = self.last_row_t * 2.0 / 3.0;
            let tail: Vec<f64> = recorded
                .trajectory
                .rows
                .iter()
                .filter(|r| r.t >= from)
                .map(|r| r.gamma)
                .collect();
            metrics.gamma_mean_last_third = (!tail.is_empty()).then(|| tail.iter().sum::<f64>() / tail.len() as f64);
        }
        let comms = self.comms.map(|c| c.finish(metrics.time_to_converge));
        RunResult {
            comms,
            law: self.law,
            outcome: self.outcome,
            dynamics: self.dynamics.label(),
            steps: self.k,
            simulated_time: if recorded.rows > 0 { self.last_row_t } else { 0.0 },
            metrics,
            contacts: self.encounters.map(EncounterCounter::into_log),
            avoidance: self.avoidance.map(Avoidance::into_summary),
            saturation: self.dynamics.saturation(),
            aero: self.dynamics.aero_summary(),
            trajectory_hash: recorded.hash,
            rows_recorded: recorded.rows,
            thinned: recorded.thinned,
            write_error: recorded.error,
            trajectory: recorded.trajectory,
            events: if self.view { self.events } else { Vec::new() },
        }
    }

    /// One physics step: step k's control update, observation and
    /// recording at t = k·dt, then the dynamics from t to t + dt. The last
    /// step (k = the step count, or a stop) records the final state and
    /// finishes the run without advancing. Returns `false` once finished.
    pub fn step(&mut self) -> bool {
        if self.finished {
            return false;
        }
        let more = self.iterate();
        self.finished = !more;
        more
    }

    fn iterate(&mut self) -> bool {
        let dt = self.scenario.dt;
        let k = self.k;
        let t = k as f64 * dt;
        let target = &self.scenario.target;
        let target_now = target.position(t);
        let control_tick = self.at_control_tick();
        let first_contact = self.encounters.as_ref().and_then(|c| c.first());
        let collided = first_contact.filter(|_| self.scenario.stop_on_collision);
        let last = k == self.steps || collided.is_some();
        let observe = self.every_step || control_tick || k % self.scenario.record_stride == 0 || last;
        if observe {
            self.dynamics.positions(&mut self.pos);
            if let Some(diverged) = super::outcome::diverged(&*self.dynamics, &self.pos, t) {
                self.outcome = diverged;
                return false;
            }
        }

        // Control: continuously (every step; RK4 evaluates the stages
        // itself) or at control ticks, on possibly noisy measurements.
        let mut tick_rotation = None;
        if control_tick && k < self.steps {
            self.measured.copy_from_slice(&self.pos);
            let mut target_meas = target_now;
            if let Some(noise) = &mut self.noise {
                self.measured.iter_mut().for_each(|p| noise.perturb(p));
                if let Some(p) = &mut target_meas {
                    noise.perturb(p);
                }
            }
            let target_velocity = target.velocity(t);
            let rotation = OnceCell::new();
            if let Some(a) = &mut self.avoidance {
                if self.rigid_paths {
                    self.dynamics.velocities(&self.cmds, &mut self.tick_velocities);
                    self.dynamics.accelerations(&mut self.tick_accelerations);
                }
                let motion = Motion {
                    velocities: &self.tick_velocities,
                    accelerations: &self.tick_accelerations,
                    target_velocity,
                };
                let r0 = rotation.get_or_init(|| self.cost.rotation(&self.measured, target_meas));
                a.before_commands(t, &self.cost, r0, &self.measured, target_meas, motion, &mut self.gains);
                for p in a.fresh_predictions() {
                    let e = ViewEvent {
                        t: p.t,
                        a: p.a,
                        b: p.b,
                        predicted: Some(p.time_of_contact),
                    };
                    keep_event(&mut self.events, self.view, e);
                }
            }
            if let Some(c) = &mut self.comms {
                c.sense(t, &self.pos, target_now);
            }
            match &mut self.commander {
                Commander::Law(law) => {
                    let mut obs = Observation::snapshot(Snapshot {
                        t,
                        robots: &self.measured,
                        target: target_meas,
                        target_velocity,
                        frames: &self.frames,
                        gains: &self.gains,
                        cost: &self.cost,
                        rotation: &rotation,
                    });
                    if let Some(c) = &self.comms {
                        obs = obs.with_knowledge(c.known());
                    }
                    law.commands(&obs, &mut self.cmds);
                    to_world(&self.frames, &mut self.cmds);
                }
                Commander::External(c) => self.cmds.copy_from_slice(c),
            }
            if let Some(robot) = self.cmds.iter().position(|u| !u.iter().all(|x| x.is_finite())) {
                self.outcome = Outcome::NonFinite {
                    t,
                    robot,
                    what: super::dynamics::Diverged::Velocity,
                };
                return false;
            }
            if let Some(a) = &mut self.avoidance {
                let motion = Motion {
                    velocities: &self.tick_velocities,
                    accelerations: &self.tick_accelerations,
                    target_velocity,
                };
                a.after_commands(&self.measured, target_meas, motion, &mut self.cmds);
            }
            if self.tick_rotation_is_truth {
                tick_rotation = Some(*rotation.get_or_init(|| self.cost.rotation(&self.measured, target_meas)));
            }
        }

        if observe {
            if !self.observe(t, target_now, tick_rotation, last) {
                return false;
            }
            if let Some(c) = collided {
                self.outcome = Outcome::at_contact(
                    &c,
                    self.scenario.on_contact,
                    self.dynamics.contact_source(),
                    &self.velocities,
                    self.scenario.target.velocity(t),
                );
            }
            if last {
                return false;
            }
        }

        // Advance the dynamics from t to t + dt, then count contacts there.
        let law_in_step = self.scenario.control_stride.is_none() && matches!(self.commander, Commander::Law(_));
        let target = &self.scenario.target;
        let (frames, gains, cost) = (&self.frames, &self.gains, &self.cost);
        let commander = &mut self.commander;
        let mut field = |t: f64, q: &[Vector3<f64>], out: &mut [Vector3<f64>]| match commander {
            Commander::Law(law) => {
                let rotation = OnceCell::new();
                let obs = Observation::snapshot(Snapshot {
                    t,
                    robots: q,
                    target: target.position(t),
                    target_velocity: target.velocity(t),
                    frames,
                    gains,
                    cost,
                    rotation: &rotation,
                });
                law.commands(&obs, out);
                to_world(frames, out);
            }
            Commander::External(c) => out.copy_from_slice(c),
        };
        self.dynamics.advance(Step {
            t,
            dt,
            commands: &self.cmds,
            target_next: target.position(t + dt),
            law: if law_in_step { Some(&mut field) } else { None },
        });
        self.k += 1;
        if let (Some(c), Some(src)) = (&mut self.encounters, self.dynamics.contact_source()) {
            for e in c.update(self.k as f64 * dt, src) {
                keep_event(&mut self.events, self.view, contact_event(e));
            }
        }
        true
    }

    /// Observes (metrics) and, on recorded steps, records the state at t.
    /// `false`: γ overflowed (the run diverged; outcome set, nothing recorded).
    fn observe(&mut self, t: f64, target_now: Option<Vector3<f64>>, tick_rotation: Option<Kabsch>, last: bool) -> bool {
        let n = self.scenario.robot_count();
        let pos = &self.pos;
        let kabsch = tick_rotation.unwrap_or_else(|| self.cost.rotation(pos, target_now));
        let gamma = self.cost.cost(pos, target_now, &kabsch.rotation);
        if !gamma.is_finite() {
            // Finite but astronomically large positions overflow γ: the
            // run has diverged; stop before recording it.
            let robot = (0..n)
                .max_by(|&a, &b| pos[a].norm().total_cmp(&pos[b].norm()))
                .unwrap_or(0);
            self.outcome = Outcome::NonFinite {
                t,
                robot,
                what: super::dynamics::Diverged::Cost,
            };
            return false;
        }
        self.dynamics.velocities(&self.cmds, &mut self.velocities);
        if let Some(a) = &mut self.avoidance {
            a.observe(t, pos, target_now);
        }
        let tracker = self.tracker.as_mut().expect("the tracker lives until finish");
        tracker.observe(&Instant {
            t,
            robots: pos,
            target: target_now,
            gamma,
            rotation: &kabsch,
            speed_max: self.velocities.iter().map(|u| u.norm()).fold(0.0, f64::max),
        });
        if self.k % self.scenario.record_stride == 0 || last {
            tracker.sample_for_fit(t, gamma);
            tracker.observe_row(t, pos, target_now, gamma);
            let dynamics = &self.dynamics;
            let cmds = &self.cmds;
            let attitude = self
                .scenario
                .record_attitude
                .then(|| (0..n).filter_map(|i| dynamics.attitude(i, cmds[i])).collect());
            let view = if self.view {
                RowView {
                    attitude: (0..n).map(|i| dynamics.attitude(i, cmds[i])).collect(),
                    // Only a strategy changes gains (counting predictions does not).
                    gains: (self.scenario.avoidance != Strategy::None).then(|| self.gains.gains.clone()),
                }
            } else {
                RowView::default()
            };
            self.recorder.push(Row {
                t,
                target: target_now,
                robots: pos.clone(),
                gamma,
                rotation: kabsch.rotation,
                attitude,
                view,
                aero: self
                    .scenario
                    .record_aero
                    .then(|| (0..n).filter_map(|i| dynamics.aero(i)).collect()),
            });
            self.last_row_t = t;
        }
        true
    }
}

/// Commands from each robot's own frame back to the world's (P_iᵀ u_i).
fn to_world(frames: &[Matrix3<f64>], cmds: &mut [Vector3<f64>]) {
    for (u, p) in cmds.iter_mut().zip(frames) {
        *u = p.transpose() * *u;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(body: &str) -> Scenario {
        let src = format!("(name: \"t\", {body})");
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        Scenario::from_source(&root.join("t.ron"), &src).expect("valid test world")
    }

    /// Two robots 4 m apart on x, a static target between them.
    fn pair(extra: &str) -> Scenario {
        world(&format!(
            "dt: 0.01, {extra} formation: Offsets([(0.5, 0.0, 0.0), (-0.5, 0.0, 0.0)]),
             target: Static((0.0, 0.0, 0.0)), robots: Positions([(2.0, 0.0, 0.0), (-2.0, 0.0, 0.0)])"
        ))
    }

    /// The mean of `rows[from..]`'s γ, by hand.
    fn mean_from(rows: &[Row], from: usize) -> f64 {
        let tail = &rows[from..];
        tail.iter().map(|r| r.gamma).sum::<f64>() / tail.len() as f64
    }

    /// The documented path models: straight for the integrator; for the
    /// Crazyflie K_v = 4 /s and τ = K_d/K_p = 28/400 = 0.07 s.
    #[test]
    fn path_models_are_straight_or_the_vehicles_gain_and_lag() {
        assert!(matches!(path_model(&DynamicsModel::Integrator), PathModel::Straight));
        let s = world(
            "duration: 0.1, dt: 0.001, dynamics: Rigid(vehicle: \"vehicles/crazyflie.ron\"),
             formation: Tetrahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
             robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.0)])",
        );
        match path_model(&s.dynamics) {
            PathModel::Rigid { velocity_gain, lag } => {
                assert_eq!(velocity_gain, 4.0);
                assert!((lag - 0.07).abs() < 1e-15, "{lag}");
            }
            m => panic!("{m:?}"),
        }
    }

    /// Events are kept only with a view, and at most MAX_VIEW_EVENTS.
    #[test]
    fn events_are_kept_with_a_view_up_to_the_cap() {
        let e = ViewEvent {
            t: 0.0,
            a: crate::agent::Agent::Robot(0),
            b: crate::agent::Agent::Robot(1),
            predicted: None,
        };
        let mut none = Vec::new();
        for _ in 0..5 {
            keep_event(&mut none, false, e);
        }
        assert!(none.is_empty());
        let mut kept = Vec::new();
        for _ in 0..MAX_VIEW_EVENTS + 3 {
            keep_event(&mut kept, true, e);
        }
        assert_eq!(kept.len(), MAX_VIEW_EVENTS);
    }

    /// The paper's Controller is refused only on a world with `comms`.
    #[test]
    fn the_paper_controller_flies_a_world_without_comms() {
        let s = pair("duration: 0.05,");
        let law = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
        let mut sim = Simulation::with_law(&s, Box::new(law)).expect("no comms: the Controller is fine");
        assert!(sim.step());
    }

    /// The state accessors of an external integrator run: after 3 steps of
    /// u = (1, 0.5, 0) at dt = 0.01, t = 0.03, the robots moved by 0.03·u,
    /// move at u (the integrator obeys), have no attitude (identity), and
    /// the overlap counter and prediction audit are there.
    #[test]
    fn accessors_report_the_state_after_k_steps() {
        let s = pair("duration: 0.2, robot_radius: 0.1, count_predictions: true,");
        let mut sim = Simulation::external(&s).unwrap();
        let u = Vector3::new(1.0, 0.5, 0.0);
        sim.set_commands(&[u, -u]).unwrap();
        assert_eq!((sim.time(), sim.steps_taken()), (0.0, 0));
        for _ in 0..3 {
            assert!(sim.step());
        }
        assert!((sim.time() - 0.03).abs() < 1e-15, "{}", sim.time());
        assert_eq!(sim.steps_taken(), 3);
        assert_eq!(sim.commands(), &[u, -u]);
        assert_eq!(sim.velocities(), vec![u, -u]);
        assert_eq!(sim.attitudes(), vec![UnitQuaternion::identity(); 2]);
        let p = sim.positions();
        assert!((p[0] - Vector3::new(2.0, 0.0, 0.0) - 0.03 * u).norm() < 1e-12);
        assert_eq!(sim.contacts().expect("robots with a radius").source, "overlap");
        assert!(sim.predictions().is_some());
    }

    /// A run stopped at t = 0.30 (non-finite commands at step 30) recorded
    /// rows t = 0, 0.01, …, 0.29; the last third of what happened is
    /// t ≥ 0.29·2/3 = 0.1933: rows 20..29, and its γ mean is theirs.
    #[test]
    fn an_early_stop_averages_the_last_third_of_its_rows() {
        let s = pair("duration: 1.0, record: (every: 0.01),");
        let mut sim = Simulation::external(&s).unwrap();
        let u = Vector3::new(1.0, 0.3, 0.0);
        sim.set_commands(&[u, -u]).unwrap();
        for _ in 0..30 {
            assert!(sim.step());
        }
        sim.set_commands(&[Vector3::new(f64::NAN, 0.0, 0.0), u]).unwrap();
        assert!(!sim.step());
        let r = sim.finish_run();
        assert!(
            matches!(r.outcome, Outcome::NonFinite { robot: 0, .. }),
            "{:?}",
            r.outcome
        );
        let rows = &r.trajectory.rows;
        assert_eq!(rows.len(), 30);
        assert!((r.simulated_time - 0.29).abs() < 1e-12);
        assert!(rows[0].gamma != rows[29].gamma);
        let got = r.metrics.gamma_mean_last_third.expect("rows in the last third");
        assert!(
            (got - mean_from(rows, 20)).abs() < 1e-12,
            "{got} vs {}",
            mean_from(rows, 20)
        );
    }

    /// A complete 0.25 s run (rows t = 0, …, 0.25) averages γ over
    /// t ≥ 0.25·2/3 = 0.1667: rows 17..25. A streamed recorder that keeps
    /// only the first and the last row gives the same mean (the tracker
    /// saw every row).
    #[test]
    fn a_complete_run_averages_the_last_third_of_every_row() {
        let s = pair("duration: 0.25, record: (every: 0.01),");
        let u = Vector3::new(1.0, 0.3, 0.0);
        let run = |sim: Simulation| {
            let mut sim = sim;
            sim.set_commands(&[u, -u]).unwrap();
            sim.finish_run()
        };
        let all = run(Simulation::external(&s).unwrap());
        let rows = &all.trajectory.rows;
        assert_eq!(rows.len(), 26);
        let want = mean_from(rows, 17);
        let got = all.metrics.gamma_mean_last_third.unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        let path = std::env::temp_dir().join(format!("dronesim-sim-test-{}.csv", std::process::id()));
        let file = std::fs::File::create(&path).unwrap();
        let streamed = run(Simulation::external(&s)
            .unwrap()
            .with_recorder(Recorder::streaming(file, 1 << 30, 2)));
        std::fs::remove_file(&path).ok();
        assert!(streamed.thinned);
        assert_eq!((streamed.rows_recorded, streamed.trajectory.rows.len()), (26, 2));
        let got = streamed.metrics.gamma_mean_last_third.unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    /// Rigid dynamics observe at control ticks (100 Hz: every 10th 1 ms
    /// step) but record every `record.every` = 2 ms: 0.02 s gives the 11
    /// rows t = 0, 0.002, …, 0.02.
    #[test]
    fn rigid_rows_come_at_the_record_rate_between_control_ticks() {
        let s = world(
            "duration: 0.02, dt: 0.001, control_rate: 100.0, record: (every: 0.002),
             dynamics: Rigid(vehicle: \"vehicles/crazyflie.ron\"),
             formation: Tetrahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
             robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.0)])",
        );
        let r = Simulation::new(&s).finish_run();
        let t: Vec<f64> = r.trajectory.rows.iter().map(|r| r.t).collect();
        assert_eq!(t.len(), 11, "{t:?}");
        for (i, t) in t.iter().enumerate() {
            assert!((t - 0.002 * i as f64).abs() < 1e-12, "{i}: {t}");
        }
    }

    /// The last step records the final state without a control update:
    /// commands given before it are never in force.
    #[test]
    fn the_last_step_makes_no_control_update() {
        let s = pair("duration: 0.05,");
        let mut sim = Simulation::external(&s).unwrap();
        let u = Vector3::new(1.0, 0.0, 0.0);
        sim.set_commands(&[u, -u]).unwrap();
        for _ in 0..5 {
            assert!(sim.step());
        }
        assert_eq!(sim.steps_taken(), 5);
        sim.set_commands(&[-u, u]).unwrap();
        assert!(!sim.step());
        assert_eq!(sim.commands(), &[u, -u]);
        assert_eq!(sim.velocities(), vec![u, -u]);
    }

    /// Contacts are counted with the target where it is after the step: a
    /// target moving at 1 m/s along x from the origin meets a robot held
    /// at x = 1.005 (radii 0.1 + 0.1) once t > 0.805, so first at the step
    /// ending at t = 0.81.
    #[test]
    fn contacts_use_the_target_at_the_end_of_the_step() {
        let s = world(
            "duration: 1.0, dt: 0.01, robot_radius: 0.1, target_radius: 0.1,
             formation: Offsets([(0.5, 0.0, 0.0), (-0.5, 0.0, 0.0)]),
             target: Waypoints(points: [(0.0, 0.0, 0.0), (10.0, 0.0, 0.0)], speed: 1.0),
             robots: Positions([(1.005, 0.0, 0.0), (-5.0, 0.0, 0.0)])",
        );
        let r = Simulation::external(&s).unwrap().finish_run();
        let c = r.contacts.unwrap();
        assert_eq!((c.robot_robot, c.robot_target), (0, 1));
        let t = c.first_contact_time.unwrap();
        assert!((t - 0.81).abs() < 1e-9, "{t}");
    }

    /// With sensing noise the robots are controlled on noisy measurements,
    /// but every recorded row's R and γ are those of the true positions.
    #[test]
    fn noisy_sensing_leaves_the_metrics_on_the_true_positions() {
        let s = world(
            "duration: 0.1, dt: 0.01, control_rate: 100.0, sensing: (noise_std: 0.05, seed: 7),
             formation: Tetrahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
             robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.0)])",
        );
        let r = Simulation::new(&s).finish_run();
        let cost = FormationCost::new(s.law, s.offsets.clone());
        assert_eq!(r.trajectory.rows.len(), 11);
        for row in &r.trajectory.rows {
            let truth = cost.rotation(&row.robots, row.target).rotation;
            assert!((row.rotation - truth).norm() < 1e-12, "R at t = {}", row.t);
            let g = cost.cost(&row.robots, row.target, &truth);
            assert!((row.gamma - g).abs() <= 1e-12 * g.max(1.0), "γ at t = {}", row.t);
        }
    }
}
