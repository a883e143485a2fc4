//! World file → validated [`Scenario`]: SI units, every default resolved,
//! random starts drawn. There is one way to build a scenario — a
//! `WorldFile` value through [`world::validate`] — used by world files and
//! by every benchmark trial, so a suite can never accept what a world
//! rejects. Every rejection points at the offending field of the file it
//! came from ([`validate::Locate`]).

pub mod comms;
pub mod overrides;
pub mod validate;
mod vehicle_stability;
pub mod world;

use crate::aero::field::AeroConfig;
use crate::avoidance::strategy::Strategy;
use crate::control::classical::LawChoice;
use crate::control::enclosing::{ControllerParams, Law};
use crate::error::{parse_ron, InputError};
use crate::target::TargetMotion;
use crate::vehicle::params::VehicleParams;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use validate::InFile;

/// Largest number of steps a world may ask for (guards against typos such
/// as `dt: 1e-12` that would run for days).
pub const MAX_STEPS: f64 = 1e9;

/// Largest number of robots a world may have (checked before anything is
/// allocated for them).
pub const MAX_ROBOTS: usize = 100_000;

/// Largest number of recorded values (rows × (3 per robot + 4)) a run that
/// keeps every row in memory may record: 2.5e8 f64, 2 GB. `dronesim
/// WORLD.ron` streams its rows to disk and is not bound by it; golden
/// checks and benchmark trials keep their rows and are.
pub const MAX_RECORDED_VALUES: f64 = 2.5e8;

/// How the robots move.
// One per scenario: the size difference costs nothing worth a Box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum DynamicsModel {
    /// Single integrator (1): the robots move exactly as commanded.
    Integrator,
    /// rapier rigid bodies flying the vehicle loaded from `vehicle_path`.
    Rigid {
        /// Where the vehicle file is.
        vehicle_path: PathBuf,
        /// The vehicle it holds.
        vehicle: VehicleParams,
    },
}

/// What a robot–robot or robot–target contact does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnContact {
    /// The run ends with outcome `crashed` at the first contact.
    Crash,
    /// The bodies touch and the run goes on (`stuck` is reported).
    Continue,
}

/// Validated expectations; `None`/`false` fields are not checked.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Expectations {
    /// γ must have converged (stayed below 1e-6 γ₀) by this time (s).
    pub converged_by: Option<f64>,
    /// γ_final / γ₀ must be below this.
    pub final_gamma_ratio_below: Option<f64>,
    /// The closest robot pair must stay farther apart than this (m).
    pub min_separation_above: Option<f64>,
    /// Every robot must stay farther from the target than this (m).
    pub min_target_distance_above: Option<f64>,
    /// No contact may be counted.
    pub no_contacts: bool,
    /// From this time (s) on the target must stay inside the robots' convex hull.
    pub target_inside_hull_after: Option<f64>,
    /// No robot may fly faster than this (m/s).
    pub max_peak_speed: Option<f64>,
}

impl Expectations {
    /// Whether nothing is checked.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// A validated, ready-to-run world.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The world's name (names `out/<name>/`).
    pub name: String,
    /// s
    pub duration: f64,
    /// s
    pub dt: f64,
    /// Controller update period in physics steps; `None` = continuous (law
    /// evaluated at every RK4 stage; Integrator only).
    pub control_stride: Option<usize>,
    /// How the robots move.
    pub dynamics: DynamicsModel,
    /// The paper's law settings (gain, pursuit, feed-forward, speed limit, frames).
    pub controller: ControllerParams,
    /// Whether the formation includes the target (law (6)) or not (law (23)).
    pub law: Law,
    /// Which control law flies the robots (`controller.law`).
    pub control_law: LawChoice,
    /// `Consensus(assume_common_frame)` as written (false for the other
    /// laws): recorded in `summary.json`'s `law.parameters`.
    pub assume_common_frame: bool,
    /// c_i per robot (desired position relative to the target).
    pub offsets: Vec<Vector3<f64>>,
    /// How the target moves.
    pub target: TargetMotion,
    /// m
    pub target_radius: f64,
    /// Robot sphere radius r (m), if known.
    pub robot_radius: Option<f64>,
    /// Initial robot positions.
    pub robots: Vec<Vector3<f64>>,
    /// Trajectory rows every this many steps.
    pub record_stride: usize,
    /// Record attitude columns (rigid only).
    pub record_attitude: bool,
    /// Write `replay.html` with the outputs (`record.replay`, `--no-replay`).
    pub replay: bool,
    /// Communication radius (m) for the connectivity metrics, if set.
    pub comm_radius: Option<f64>,
    /// (std in m, seed) of sensing noise, when on.
    pub sensing_noise: Option<(f64, u64)>,
    /// End the run at the first counted contact: `stop_on_collision`, or
    /// `on_contact: Crash`.
    pub stop_on_collision: bool,
    /// What a contact does (the outcome it gives when it ends the run).
    pub on_contact: OnContact,
    /// Expectations checked after the run.
    pub expect: Expectations,
    /// Collision avoidance; anything but `None` implies `robot_radius` is set.
    pub avoidance: Strategy,
    /// Predict and count collisions even with `avoidance: None`.
    pub count_predictions: bool,
    /// Accepted but worth knowing (e.g. a sampled gain whose errors
    /// alternate in sign), each located; printed at load and kept in
    /// `summary.json`.
    pub warnings: Vec<String>,
    /// `golden.tolerance`: how `dronesim golden check` compares this world.
    pub golden_tolerance: Option<f64>,
    /// Downwash and wind (Rigid only); `None`: still air.
    pub aero: Option<AeroConfig>,
    /// rapier's solver iterations, CCD and prediction distance (Rigid
    /// only; each `None`: rapier's default).
    pub engine: crate::physics::rigid_world::EngineSettings,
    /// Record each robot's downwash and wind forces.
    pub record_aero: bool,
    /// The `--set KEY=VALUE` overrides this scenario was built with, as
    /// written (kept in `summary.json`).
    pub overrides: Vec<String>,
    /// What each robot can know (`None`: everything, exactly, at once).
    pub comms: Option<crate::comms::params::CommsParams>,
}

impl Scenario {
    /// Reads, parses and validates a world file.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let source = crate::error::read_input(path)?;
        Self::from_source(path, &source)
    }

    /// Parses and validates world text; `path` is used for locations and to
    /// resolve relative paths.
    pub fn from_source(path: &Path, source: &str) -> Result<Self, InputError> {
        let file = parse_ron(path, source)?;
        world::validate(&file, &InFile { path, source })
    }

    /// Reads a world file, applies `--set` overrides to its text, then
    /// parses and validates it: an override is checked like the file, and
    /// an error in it names the `--set`.
    pub fn from_file_with(path: &Path, sets: &[overrides::SetArg]) -> Result<Self, InputError> {
        let source = crate::error::read_input(path)?;
        if sets.is_empty() {
            return Self::from_source(path, &source);
        }
        let o = overrides::Overridden::apply(path, &source, sets)?;
        let file = parse_ron(path, &o.edited).map_err(|e| o.relocate(e))?;
        let mut s = world::validate(&file, &o)?;
        s.overrides = sets.iter().map(overrides::SetArg::text).collect();
        Ok(s)
    }

    /// The world file a scenario comes from, with `--set` overrides
    /// applied and every default filled in, as RON (`dronesim check`).
    pub fn resolved_world(path: &Path, sets: &[overrides::SetArg]) -> Result<String, InputError> {
        let source = crate::error::read_input(path)?;
        let o = overrides::Overridden::apply(path, &source, sets)?;
        let file: crate::config::world::WorldFile = parse_ron(path, &o.edited).map_err(|e| o.relocate(e))?;
        let pretty = ron::ser::PrettyConfig::new()
            .depth_limit(3)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        ron::ser::to_string_pretty(&file, pretty).map_err(|e| InputError::new(format!("cannot print the world: {e}")))
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Values a run of this scenario records (rows × (3 per robot + 4)).
    pub fn recorded_values(&self) -> f64 {
        let rows = (self.duration / self.dt / self.record_stride as f64).ceil() + 2.0;
        rows * (3.0 * self.robot_count() as f64 + 4.0)
    }

    /// Refuses a run whose rows would not fit in memory (for callers that
    /// keep them all).
    pub fn check_fits_in_memory(&self) -> Result<(), InputError> {
        let values = self.recorded_values();
        if values > MAX_RECORDED_VALUES {
            return Err(InputError::new(format!(
                "{}: the run would keep {values:.3e} recorded values in memory, more than {MAX_RECORDED_VALUES:e}",
                self.name
            ))
            .hint("record less often (a larger record.every) or shorten the run"));
        }
        Ok(())
    }

    /// Number of physics steps in the run.
    pub fn step_count(&self) -> usize {
        (self.duration / self.dt - 1e-9).ceil().max(0.0) as usize
    }

    /// The same scenario from other starts (a benchmark trial): `robots`
    /// must hold one finite position per robot.
    pub fn with_starts(mut self, name: String, robots: Vec<Vector3<f64>>) -> Result<Self, InputError> {
        if robots.len() != self.robots.len() || !robots.iter().all(|p| p.iter().all(|x| x.is_finite())) {
            return Err(InputError::new(format!(
                "{name}: {} starts for {} robots, or a non-finite start",
                robots.len(),
                self.robots.len()
            )));
        }
        self.name = name;
        self.robots = robots;
        Ok(self)
    }

    /// Replaces the duration (e.g. from `--duration`), keeping it valid.
    pub fn with_duration(mut self, duration: f64) -> Result<Self, InputError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(InputError::new(format!(
                "--duration must be a finite number > 0 s, got {}",
                crate::error::num(duration)
            ))
            .hint("give a duration in seconds, e.g. --duration 10"));
        }
        if duration < self.dt || duration / self.dt > MAX_STEPS {
            return Err(InputError::new(format!(
                "--duration {} s must be between one step (dt = {} s) and {MAX_STEPS:e} steps",
                crate::error::num(duration),
                crate::error::num(self.dt)
            ))
            .hint("give a duration in seconds, e.g. --duration 10"));
        }
        self.duration = duration;
        Ok(self)
    }

    /// Turns on the aero force columns (e.g. from `--record aero`).
    pub fn with_aero_recording(mut self) -> Result<Self, InputError> {
        if self.aero.is_none() {
            return Err(InputError::new(
                "--record aero needs a world with an `aero` section (rigid dynamics with downwash or wind)",
            )
            .hint("add e.g. `aero: (downwash: true)` to a *_rigid.ron world"));
        }
        self.record_aero = true;
        Ok(self)
    }

    /// Turns on attitude columns (e.g. from `--record attitude`).
    pub fn with_attitude_recording(mut self) -> Result<Self, InputError> {
        if matches!(self.dynamics, DynamicsModel::Integrator) {
            return Err(
                InputError::new("--record attitude needs rigid dynamics: a point integrator has no attitude")
                    .hint("run a *_rigid.ron world"),
            );
        }
        self.record_attitude = true;
        Ok(self)
    }
}
