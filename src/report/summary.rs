//! `summary.json`: the run's numbers in one struct, assembled (never
//! patched) from the run's metrics, contacts, avoidance counters and the
//! expectation verdicts. Field names and order are the file's contract.

use crate::avoidance::strategy::AvoidanceSummary;
use crate::checks::Verdict;
use crate::contacts::Contacts;
use crate::metrics::tracker::{Connectivity, FitWindow, Inequality21, RotationSummary};
use crate::record::{Trajectory, ViewEvent};
use crate::scenario::{DynamicsModel, Scenario};
use crate::sim::outcome::Outcome;
use crate::sim::run::RunResult;
use crate::theory::{self, Theory};
use nalgebra::Vector3;
use serde::Serialize;

/// `summary.json`: everything a run measured and the models it is compared with (docs/outputs-reference.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The world's `name`.
    pub name: String,
    /// `integrator` or `rigid`.
    pub dynamics: &'static str,
    /// Number of robots (N − 1 in the paper).
    pub robots: usize,
    /// "completed", "non_finite", "collided" or "crashed".
    pub outcome: String,
    /// Simulated time reached (s).
    pub simulated_time: f64,
    /// Physics steps taken.
    pub steps: usize,
    /// γ at t = 0 (m²), the paper's cost (2).
    pub gamma_initial: f64,
    /// γ at the end of the run (m²).
    pub gamma_final: f64,
    /// Time from which γ stayed below 1e-6 γ₀ until the end of the run
    /// (s); `None`: not converged (never settled, or the run ended
    /// non-finite).
    pub time_to_converge: Option<f64>,
    /// −slope of a least-squares fit of ln γ over the recorded rows (1/s).
    pub fitted_gamma_rate: Option<f64>,
    /// `theory.gamma_rate`: the decay rate of γ the model of this run
    /// predicts (1/s); `None` when no model gives one (see `theory`).
    pub theoretical_gamma_rate: Option<f64>,
    /// Smallest robot–robot centre distance over the recorded rows (m); `None` with one robot.
    pub min_inter_robot_distance: Option<f64>,
    /// The pair (robot indices) at that distance.
    pub min_inter_robot_pair: Option<(usize, usize)>,
    /// Smallest robot–target centre distance (m); `None` without a target.
    pub min_robot_target_distance: Option<f64>,
    /// Largest robot speed seen (m/s).
    pub peak_speed: f64,
    /// R(0), the Kabsch rotation at the start, as an angle and axis.
    pub rotation_initial: RotationSummary,
    /// Proximity-graph connectivity (§V-B), with `comm_radius`.
    pub connectivity: Option<Connectivity>,
    /// Counted contacts per pair (engine contacts for rigid bodies, overlaps for the integrator with `robot_radius`).
    pub contacts: Option<Contacts>,
    /// FNV-1a (64-bit, hex) over the bits of every recorded row (t, target,
    /// robots, γ, and attitude columns when recorded): equal hashes mean
    /// bit-identical trajectories.
    pub trajectory_hash: String,
    /// Scenario assertions and their verdicts (empty when none are set).
    pub expectations: Vec<Verdict>,
    /// Encounters predicted by (20) at control updates (see `avoidance`);
    /// `None` when nothing was predicted (no strategy, no
    /// `count_predictions`, or no robot radius).
    pub predicted_collisions: Option<usize>,
    /// What collision prediction and avoidance did, when the world has avoidance.
    pub avoidance: Option<AvoidanceSummary>,
    /// Largest γ from `time_to_converge` to the end (how close to the
    /// threshold it stayed); `None` when not converged.
    pub gamma_max_after_converge: Option<f64>,
    /// The rows `fitted_gamma_rate` was fitted over.
    pub fit_window: Option<FitWindow>,
    /// Largest angle between R(t) and R(0) (degrees); Prop. 1: 0 for the
    /// single integrator with equal gains and a static target. For a
    /// collinear layout, of R applied to the line's direction (the rest of
    /// R is not unique there, Remark 1).
    pub rotation_drift_deg: f64,
    /// The worst violation of inequality (21) over all robot pairs.
    pub inequality_21: Inequality21,
    /// The model the run is compared with, its predictions, or why none.
    pub theory: Theory,
    /// Accepted-with-a-caveat findings of validation (also printed at load).
    pub warnings: Vec<String>,
    /// Mean γ over the recorded rows of the last third of the (planned)
    /// run: what `theory.gamma_floor_mean_last_third` is compared with.
    pub gamma_mean_last_third: Option<f64>,
    /// What downwash and wind did, with the models named; `None` when the
    /// world has no `aero` section (still air).
    pub aero: Option<crate::aero::field::AeroSummary>,
    /// The `--set KEY=VALUE` overrides of the world file, as given (empty
    /// when none).
    pub overrides: Vec<String>,
    /// γ's tail rate: fitted over the last decades before the floor (through
    /// the peaks when γ oscillates), what `theory.gamma_rate` (a slowest
    /// eigenvalue) is compared with; `None` when γ did not decay 100-fold.
    pub tail_gamma_rate: Option<crate::metrics::tail::TailFit>,
    /// Measured: R stayed constant, i.e. `rotation_drift_deg` ≤
    /// [`ROTATION_CONSTANT_DEG`] (round-off), as Prop. 1 says it does for
    /// the integrator with K·h ≤ 1.
    pub rotation_stayed_constant: bool,
    /// The crash that ended the run (`outcome: "crashed"`): when, which
    /// pair, at what relative speed; `None` otherwise.
    pub crash: Option<crate::sim::outcome::Crash>,
    /// What `time_to_converge` means: γ below this times γ₀ from then to
    /// the end (`metrics::convergence::CONVERGED_RATIO`; the bench uses its
    /// own, looser threshold and says so in its outputs).
    pub converged_gamma_ratio: f64,
    /// What each robot knew and exchanged; absent (not null) for worlds
    /// without `comms`, whose summary is unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comms: Option<crate::comms::stats::CommsSummary>,
    /// The rapier settings a rigid run used (`Rigid(solver_iterations, ccd,
    /// prediction_distance)`, resolved to rapier's defaults) and the
    /// engine's precision; absent (not null) for a world that sets none of
    /// them in the default f64 build, whose summary is unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub engine: Option<crate::physics::rigid_world::EngineSummary>,
    /// Why the run failed (`outcome` other than "completed"), with what to
    /// do; `None` for a completed run.
    pub outcome_detail: Option<String>,
    /// Which law flew the robots: its name, who chose it, its gain and its
    /// parameters (added after the golden references were made: `golden
    /// check` ignores fields a reference lacks).
    pub law: crate::control::law::LawSummary,
}

/// Largest R drift (degrees) still counted as constant: round-off of the
/// Kabsch solve is ~1e-12°.
pub const ROTATION_CONSTANT_DEG: f64 = 1e-6;

/// A finished run as the user sees it.
#[derive(Debug)]
pub struct RunReport {
    /// How the run ended.
    pub outcome: Outcome,
    /// The summary (`summary.json`).
    pub summary: Summary,
    /// Every recorded row, or for a streamed run only the figures' rows
    /// (`thinned`; the CSV on disk has them all).
    pub trajectory: Trajectory,
    /// Whether `trajectory` holds only the thinned rows of a streamed run.
    pub thinned: bool,
    /// The first error writing a streamed `trajectory.csv`.
    pub write_error: Option<std::io::Error>,
    /// What the replay page and the figures need besides the rows.
    pub scene: Scene,
}

/// The scenario's geometry and the run's events, as the replay and the
/// figures draw them.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Robot sphere radius (m), if the robots have a size.
    pub robot_radius: Option<f64>,
    /// m
    pub target_radius: f64,
    /// Desired offsets c_i (the ghost formation is R(t) c_i around the target).
    pub offsets: Vec<Vector3<f64>>,
    /// Rigid: centre to rotor axis (m), for the rotor cross.
    pub arm_length: Option<f64>,
    /// Rigid: per-rotor thrust limits (N).
    pub rotor_limits: Option<(f64, f64)>,
    /// Rigid: the velocity loop's tilt limit (rad).
    pub max_tilt: Option<f64>,
    /// The nominal gain K (1/s).
    pub nominal_gain: f64,
    /// Downwash on: (b₀, k, range) of every drone's wake — Gaussian width
    /// b(s) = b₀ + k s down the thrust axis to `range` (m, –, m) — for the
    /// replay's wake cones.
    pub wake: Option<[f64; 3]>,
    /// Write `replay.html`.
    pub replay: bool,
    /// Contacts and predicted collisions to show on the replay page.
    pub events: Vec<ViewEvent>,
}

/// The report of a run of `scenario`.
pub fn assemble(scenario: &Scenario, mut run: RunResult, expectations: Vec<Verdict>) -> RunReport {
    let mut theory = theory::predict(scenario, &run.metrics, run.saturation, run.simulated_time);
    if let Some(c) = &run.comms {
        let rigid = matches!(scenario.dynamics, DynamicsModel::Rigid { .. });
        theory = crate::comms::stats::adjust_theory(theory, rigid, c);
    }
    // The models are the world law's: a law given in code or commands
    // given from outside fly something else (a NumPy law that happens to
    // be the paper's included: nothing here can tell).
    if run.law.source != "world" {
        if let Some(c) = run.comms.as_mut() {
            c.delay_theory = None;
        }
        theory = theory::Theory {
            saturation: theory.saturation,
            ..theory::Theory::none(format!(
                "flown by `{}` ({}): the world law's model does not apply",
                run.law.name,
                if run.law.source == "external" {
                    "commands set from outside"
                } else {
                    "a law given in code"
                }
            ))
        };
    }
    let theory = theory::compare(theory, scenario, &run.metrics);
    let vehicle = match &scenario.dynamics {
        DynamicsModel::Rigid { vehicle, .. } => Some(vehicle),
        DynamicsModel::Integrator => None,
    };
    let scene = Scene {
        robot_radius: scenario.robot_radius,
        target_radius: scenario.target_radius,
        offsets: scenario.offsets.clone(),
        arm_length: vehicle.map(|v| v.arm_length),
        rotor_limits: vehicle.map(|v| (v.rotor_thrust_min, v.rotor_thrust_max)),
        max_tilt: vehicle.map(|v| v.max_tilt),
        nominal_gain: scenario.controller.gain,
        wake: scenario
            .aero
            .as_ref()
            .and_then(|a| a.downwash.as_ref())
            .map(|d| [d.source_width(), d.spread, d.range]),
        replay: scenario.replay,
        events: run.events,
    };
    let m = run.metrics;
    let summary = Summary {
        name: scenario.name.clone(),
        dynamics: run.dynamics,
        robots: scenario.robot_count(),
        outcome: run.outcome.label().to_string(),
        simulated_time: run.simulated_time,
        steps: run.steps,
        gamma_initial: m.gamma_initial,
        gamma_final: m.gamma_final,
        time_to_converge: m.time_to_converge,
        fitted_gamma_rate: m.fitted_gamma_rate,
        theoretical_gamma_rate: theory.gamma_rate,
        min_inter_robot_distance: m.min_inter_robot_distance,
        min_inter_robot_pair: m.min_inter_robot_pair,
        min_robot_target_distance: m.min_robot_target_distance,
        peak_speed: m.peak_speed,
        rotation_initial: m.rotation_initial,
        connectivity: m.connectivity,
        contacts: run.contacts,
        trajectory_hash: format!("{:016x}", run.trajectory_hash),
        expectations,
        predicted_collisions: run.avoidance.as_ref().map(|a| a.predicted_collisions),
        avoidance: run.avoidance,
        gamma_max_after_converge: m.gamma_max_after_converge,
        fit_window: m.fit_window,
        rotation_drift_deg: m.rotation_drift_deg,
        inequality_21: m.inequality_21,
        theory,
        warnings: scenario.warnings.clone(),
        gamma_mean_last_third: m.gamma_mean_last_third,
        aero: run.aero,
        overrides: scenario.overrides.clone(),
        tail_gamma_rate: m.tail_fit,
        rotation_stayed_constant: m.rotation_drift_deg <= ROTATION_CONSTANT_DEG,
        crash: run.outcome.crash(),
        converged_gamma_ratio: crate::metrics::convergence::CONVERGED_RATIO,
        comms: run.comms,
        engine: matches!(scenario.dynamics, DynamicsModel::Rigid { .. })
            .then(|| scenario.engine.summary())
            .flatten(),
        outcome_detail: run.outcome.message(),
        law: run.law,
    };
    RunReport {
        outcome: run.outcome,
        summary,
        trajectory: run.trajectory,
        thinned: run.thinned,
        write_error: run.write_error,
        scene,
    }
}
