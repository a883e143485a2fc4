//! Serde mirror of suite files (`benches/suites/*.ron`); the format is
//! documented in `docs/avoidance.md`. A suite reuses the world file's
//! `formation` and `avoidance` syntax; `bench::suite` validates it through
//! the same scenario path as a world.

use super::defaults;
use super::world::{AvoidanceFile, FormationFile, Vec3File};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    pub name: String,
    /// Default master seed (`--seed` overrides).
    #[serde(default)]
    pub seed: u64,
    /// Default trials per (family, dynamics, strategy) cell (`--trials` overrides).
    pub trials: usize,
    pub families: Vec<FamilyFile>,
    pub dynamics: Vec<DynamicsEntryFile>,
    pub strategies: Vec<StrategyFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyFile {
    pub name: String,
    pub formation: FormationFile,
    /// Robot count, needed only for `Line`.
    #[serde(default)]
    pub count: Option<usize>,
    pub start: StartFile,
    #[serde(default)]
    pub target: BenchTargetFile,
    /// 1/s (default 1.0).
    #[serde(default = "defaults::gain")]
    pub gain: f64,
    /// m (default 0.05).
    #[serde(default = "defaults::target_radius")]
    pub target_radius: f64,
}

/// How a trial's starts are drawn (target at the origin at t = 0).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum StartFile {
    /// Uniform in the box ±half_extent around the target, redrawn until
    /// every pair of agents (target included) is `min_distance` apart.
    Box {
        half_extent: Vec3File,
        #[serde(default = "defaults::start_min_distance")]
        min_distance: f64,
    },
    /// Uniform on the plane z = 0 through the target, in ±half_extent.
    Plane {
        half_extent: [f64; 2],
        #[serde(default = "defaults::start_min_distance")]
        min_distance: f64,
    },
    /// Every robot at its own offset, except `pairs` random disjoint pairs
    /// that start at each other's offsets: q_ij(0) = −c_ij, the antipode of
    /// the desired relative vector, so with R₀ = I they cross head-on.
    /// Gaussian `jitter` (m, per axis) on every start.
    Swap {
        #[serde(default = "defaults::swap_pairs")]
        pairs: usize,
        #[serde(default)]
        jitter: f64,
    },
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BenchTargetFile {
    #[default]
    Static,
    /// Constant velocity (m/s) from the origin; `feedforward` adds it to the
    /// robots' commands (a friendly target that broadcasts it).
    Moving {
        velocity: Vec3File,
        #[serde(default)]
        feedforward: bool,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DynamicsEntryFile {
    Integrator {
        /// m; or give `radius_of` instead.
        #[serde(default)]
        robot_radius: Option<f64>,
        /// A vehicle file (relative to the suite) whose `radius` the
        /// integrator robots take, so an Integrator/Rigid comparison differs
        /// in dynamics only.
        #[serde(default)]
        radius_of: Option<String>,
        /// Row label (default "integrator").
        #[serde(default)]
        label: Option<String>,
        /// Sensing noise σ (m) per axis on every measured position (default 0).
        #[serde(default)]
        noise_std: f64,
        /// s
        dt: f64,
        /// Hz (a whole number of steps per update)
        control_rate: f64,
        /// s
        duration: f64,
        /// Overrides the suite's trials for this dynamics.
        #[serde(default)]
        trials: Option<usize>,
    },
    Rigid {
        /// Vehicle file, relative to the suite file.
        vehicle: String,
        /// Row label (default "rigid").
        #[serde(default)]
        label: Option<String>,
        /// Sensing noise σ (m) per axis (default 0).
        #[serde(default)]
        noise_std: f64,
        dt: f64,
        control_rate: f64,
        duration: f64,
        #[serde(default)]
        trials: Option<usize>,
        /// Aerodynamics of every cell of this dynamics, as a world's `aero`.
        #[serde(default)]
        aero: Option<super::world::AeroFile>,
        /// rapier settings of every cell, as a world's `Rigid(...)` fields.
        #[serde(default)]
        solver_iterations: Option<u64>,
        #[serde(default)]
        ccd: Option<bool>,
        /// m
        #[serde(default)]
        prediction_distance: Option<f64>,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategyFile {
    /// Row label (letters, digits, '_' or '-').
    pub label: String,
    pub avoidance: AvoidanceFile,
    /// What the robots of this row can know, as a world's `comms`.
    #[serde(default)]
    pub comms: Option<super::comms::CommsFile>,
    /// The control law of this row (default the paper's), as a world's
    /// `controller.law`.
    #[serde(default)]
    pub law: super::world::LawFile,
}
