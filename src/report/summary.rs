//! `summary.json`: the run's numbers in one struct, assembled (never
//! patched) from the run's metrics, contacts, avoidance counters and the
//! expectation verdicts. Field names and order are the file's contract.

use crate::avoidance::strategy::AvoidanceSummary;
use crate::checks::Verdict;
use crate::contacts::Contacts;
use crate::metrics::tracker::{Connectivity, RotationSummary};
use crate::record::Trajectory;
use crate::sim::outcome::Outcome;
use crate::sim::run::RunResult;
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub name: String,
    pub dynamics: &'static str,
    pub robots: usize,
    /// "completed", "non_finite" or "collided".
    pub outcome: String,
    /// Simulated time reached (s).
    pub simulated_time: f64,
    pub steps: usize,
    pub gamma_initial: f64,
    pub gamma_final: f64,
    /// First time γ < 1e-6 γ₀ (s); `None`: not converged.
    pub time_to_converge: Option<f64>,
    /// −slope of a least-squares fit of ln γ over the recorded rows (1/s).
    pub fitted_gamma_rate: Option<f64>,
    /// What Prop. 1 predicts for equal gains and a static target: 2K for
    /// law (6), 2K(N−1) for law (23).
    pub theoretical_gamma_rate: f64,
    pub min_inter_robot_distance: Option<f64>,
    pub min_inter_robot_pair: Option<(usize, usize)>,
    pub min_robot_target_distance: Option<f64>,
    /// Largest robot speed seen (m/s).
    pub peak_speed: f64,
    pub rotation_initial: RotationSummary,
    pub connectivity: Option<Connectivity>,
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
    pub avoidance: Option<AvoidanceSummary>,
}

/// A finished run as the user sees it.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub outcome: Outcome,
    pub summary: Summary,
    pub trajectory: Trajectory,
}

/// The report of a run of the world `name` with `robots` robots.
pub fn assemble(name: &str, robots: usize, run: RunResult, expectations: Vec<Verdict>) -> RunReport {
    let m = run.metrics;
    let summary = Summary {
        name: name.to_string(),
        dynamics: run.dynamics,
        robots,
        outcome: run.outcome.label().to_string(),
        simulated_time: run.simulated_time,
        steps: run.steps,
        gamma_initial: m.gamma_initial,
        gamma_final: m.gamma_final,
        time_to_converge: m.time_to_converge,
        fitted_gamma_rate: m.fitted_gamma_rate,
        theoretical_gamma_rate: 2.0 * run.relative_rate,
        min_inter_robot_distance: m.min_inter_robot_distance,
        min_inter_robot_pair: m.min_inter_robot_pair,
        min_robot_target_distance: m.min_robot_target_distance,
        peak_speed: m.peak_speed,
        rotation_initial: m.rotation_initial,
        connectivity: m.connectivity,
        contacts: run.contacts,
        trajectory_hash: format!("{:016x}", run.trajectory.state_hash()),
        expectations,
        predicted_collisions: run.avoidance.as_ref().map(|a| a.predicted_collisions),
        avoidance: run.avoidance,
    };
    RunReport {
        outcome: run.outcome,
        summary,
        trajectory: run.trajectory,
    }
}
