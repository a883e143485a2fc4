//! One trial: a deterministic function of (suite, seed, trial index).
//!
//! Trials are numbered cell by cell — families, then dynamics, then
//! strategies, in suite order — and within a cell k = 0, 1, …. The starts
//! are drawn from (seed, family, k) only, so every strategy and every
//! dynamics of a family meets the same starts (paired comparison).

use super::suite::{Start, Suite};
use crate::contacts::TOUCH_GAP;
use crate::error::InputError;
use crate::metrics::convergence::{Convergence, CONVERGED_RATIO};
use crate::scenario::Scenario;
use crate::sim::outcome::Outcome;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The bench's convergence threshold: γ < 1e-3 γ₀, observed at the
/// recorded rows (one per control update), by the run's own definition
/// ([`Convergence`]).
pub const BENCH_CONVERGED_RATIO: f64 = 1e-3;

// The run summary's own threshold is stricter; keep them distinct.
const _: () = assert!(CONVERGED_RATIO < BENCH_CONVERGED_RATIO);

/// Which trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialSpec {
    /// Global index (what `--shard` slices).
    pub index: usize,
    pub family: usize,
    pub dynamics: usize,
    pub strategy: usize,
    /// Index within its cell.
    pub k: usize,
}

/// One row of `trials.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRow {
    pub index: usize,
    pub family: String,
    pub dynamics: String,
    pub strategy: String,
    pub k: usize,
    pub robots: usize,
    pub outcome: String,
    /// Counted encounters, by the run's one criterion (`contacts`).
    pub collisions_robot_robot: usize,
    pub collisions_robot_target: usize,
    pub predicted: usize,
    /// Diagnostic, kept in `trials.csv` for scripts that read it: the
    /// sampled minimum centre distance came within r_i + r_j +
    /// [`TOUCH_GAP`]. It does not decide `collided` (the counted contacts
    /// do): an Integrator pair passing 0–1 mm apart is touched but is a
    /// near miss, not a contact (there is no solver to push it).
    pub touched: bool,
    /// Minimum robot–robot centre distance (m).
    pub min_separation: f64,
    /// Minimum robot–target centre distance (m).
    pub min_target_distance: f64,
    /// First recorded time with γ < 1e-3 γ₀ (s).
    pub time_to_converge: Option<f64>,
    /// γ_final / γ₀.
    pub final_gamma_ratio: f64,
    pub success: bool,
    /// The run's full-precision state hash (`summary.json`'s
    /// `trajectory_hash`): equal hashes mean bit-identical trials.
    pub trajectory_hash: String,
    /// The run summary's measured decay rate of γ (1/s) and the theory's
    /// to compare it with (`None` where no model applies, e.g. with
    /// avoidance acting): for the integrator the whole-run fit and the
    /// model fitted over the same window; for rigid vehicles the tail rate
    /// (`tail_gamma_rate`) and the slowest eigenvalue (`theory.gamma_rate`),
    /// since a whole-run fit of a rigid run mixes in the transient.
    pub fitted_rate: Option<f64>,
    pub theory_rate: Option<f64>,
    /// The rigid theory's predicted overshoot (fraction; `None` otherwise).
    pub predicted_overshoot: Option<f64>,
    /// Worst violation of inequality (21) (m; `None` when not evaluated).
    pub inequality_21_violation: Option<f64>,
    /// Largest turn of R from R(0) (degrees).
    pub rotation_drift_deg: f64,
    /// Touched and never converged: robots that met and stayed stuck (only
    /// with `on_contact: Continue`; a crash ends the trial instead).
    pub stuck: bool,
    /// Fraction of physics steps with a rotor clamped (`None`: no rotors).
    pub rotor_saturation_fraction: Option<f64>,
    /// Prediction audit (`summary.json` `avoidance.prediction_audit`):
    /// [(20), rigid path model], each (predictions followed, mean and sd of
    /// predicted − flown closest distance (m), mean and sd of its time (s)).
    pub audit: [AuditCells; 2],
}

/// One predictor's audit in a trial row (empty cells where it did not run).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AuditCells {
    pub n: usize,
    pub distance_bias: Option<f64>,
    pub distance_sd: Option<f64>,
    pub time_bias: Option<f64>,
    pub time_sd: Option<f64>,
}

impl TrialRow {
    pub fn collisions(&self) -> usize {
        self.collisions_robot_robot + self.collisions_robot_target
    }

    /// The trial counts as collided: at least one counted contact.
    pub fn collided(&self) -> bool {
        self.collisions() > 0
    }
}

/// Trials in one cell.
pub fn cell_trials(suite: &Suite, dynamics: usize, trials_override: Option<usize>) -> usize {
    suite.dynamics[dynamics]
        .trials
        .unwrap_or(trials_override.unwrap_or(suite.trials))
}

/// Every trial of the suite, in index order.
pub fn enumerate(suite: &Suite, trials_override: Option<usize>) -> Vec<TrialSpec> {
    let mut out = Vec::new();
    for family in 0..suite.families.len() {
        for dynamics in 0..suite.dynamics.len() {
            for strategy in 0..suite.strategies.len() {
                for k in 0..cell_trials(suite, dynamics, trials_override) {
                    out.push(TrialSpec {
                        index: out.len(),
                        family,
                        dynamics,
                        strategy,
                        k,
                    });
                }
            }
        }
    }
    out
}

/// splitmix64: decorrelates consecutive seeds.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of a family's k-th start.
pub fn start_seed(seed: u64, family: usize, k: usize) -> u64 {
    mix(mix(mix(seed) ^ family as u64) ^ k as u64)
}

/// Draws the starts for a family (target at the origin).
pub fn starts(start: &Start, offsets: &[Vector3<f64>], rng: &mut ChaCha8Rng) -> Vec<Vector3<f64>> {
    let n = offsets.len();
    let spread = |rng: &mut ChaCha8Rng, h: Vector3<f64>, min_d: f64| -> Vec<Vector3<f64>> {
        let mut pts: Vec<Vector3<f64>> = Vec::with_capacity(n);
        let mut tries = 0usize;
        while pts.len() < n {
            let p = Vector3::from_fn(|k, _| {
                if h[k] > 0.0 {
                    h[k] * rng.random_range(-1.0..=1.0)
                } else {
                    0.0
                }
            });
            tries += 1;
            // After many rejections accept anyway, so a crowded box still ends.
            let clear = p.norm() >= min_d && pts.iter().all(|q| (p - q).norm() >= min_d);
            if clear || tries > 10_000 {
                pts.push(p);
                tries = 0;
            }
        }
        pts
    };
    match start {
        Start::Box {
            half_extent,
            min_distance,
        } => spread(rng, *half_extent, *min_distance),
        Start::Plane {
            half_extent,
            min_distance,
        } => spread(rng, Vector3::new(half_extent[0], half_extent[1], 0.0), *min_distance),
        Start::Swap { pairs, jitter } => {
            let mut idx: Vec<usize> = (0..n).collect();
            // Fisher–Yates on the first 2·pairs slots.
            for a in 0..(2 * pairs).min(n) {
                let b = rng.random_range(a..n);
                idx.swap(a, b);
            }
            let mut q: Vec<Vector3<f64>> = offsets.to_vec();
            for p in 0..*pairs {
                let (i, j) = (idx[2 * p], idx[2 * p + 1]);
                q[i] = offsets[j];
                q[j] = offsets[i];
            }
            if *jitter > 0.0 {
                let d = Normal::new(0.0, *jitter).expect("validated jitter");
                for p in &mut q {
                    for x in p.iter_mut() {
                        *x += d.sample(rng);
                    }
                }
            }
            q
        }
    }
}

/// The trial's scenario: its cell's validated scenario from the trial's
/// starts.
pub fn scenario(suite: &Suite, spec: &TrialSpec, seed: u64) -> Result<Scenario, InputError> {
    let fam = &suite.families[spec.family];
    let mut rng = ChaCha8Rng::seed_from_u64(start_seed(seed, spec.family, spec.k));
    let robots = starts(&fam.start, &fam.offsets, &mut rng);
    let name = format!(
        "{}-{}-{}-{}",
        fam.name, suite.dynamics[spec.dynamics].label, suite.strategies[spec.strategy].label, spec.k
    );
    let mut s = suite
        .cell(spec.family, spec.dynamics, spec.strategy)
        .clone()
        .with_starts(name, robots)?;
    // Sensing noise: its own stream per start, shared by the strategies
    // and dynamics of a family like the starts are.
    if let Some((std, _)) = s.sensing_noise {
        s.sensing_noise = Some((std, mix(start_seed(seed, spec.family, spec.k))));
    }
    Ok(s)
}

/// Runs one trial.
pub fn run_trial(suite: &Suite, spec: &TrialSpec, seed: u64) -> Result<TrialRow, InputError> {
    let s = scenario(suite, spec, seed)?;
    let r = crate::simulate(&s);
    let rows = &r.trajectory.rows;
    let gamma0 = rows.first().map_or(0.0, |row| row.gamma);
    let time_to_converge = Convergence::of_samples(BENCH_CONVERGED_RATIO, rows.iter().map(|row| (row.t, row.gamma)));
    let sum = &r.summary;
    let (rr, rt) = sum
        .contacts
        .as_ref()
        .map_or((0, 0), |c| (c.robot_robot, c.robot_target));
    let completed = r.outcome == Outcome::Completed;
    let r_robot = s.robot_radius.unwrap_or(0.0);
    let touched = sum
        .min_inter_robot_distance
        .is_some_and(|d| d < 2.0 * r_robot + TOUCH_GAP)
        || sum
            .min_robot_target_distance
            .is_some_and(|d| d < r_robot + s.target_radius + TOUCH_GAP);
    Ok(TrialRow {
        index: spec.index,
        family: suite.families[spec.family].name.clone(),
        dynamics: suite.dynamics[spec.dynamics].label.to_string(),
        strategy: suite.strategies[spec.strategy].label.clone(),
        k: spec.k,
        robots: s.robot_count(),
        outcome: r.outcome.label().to_string(),
        collisions_robot_robot: rr,
        collisions_robot_target: rt,
        predicted: sum.predicted_collisions.unwrap_or(0),
        touched,
        min_separation: sum.min_inter_robot_distance.unwrap_or(f64::INFINITY),
        min_target_distance: sum.min_robot_target_distance.unwrap_or(f64::INFINITY),
        time_to_converge,
        final_gamma_ratio: if gamma0 > 0.0 { sum.gamma_final / gamma0 } else { 0.0 },
        success: completed && rr + rt == 0 && time_to_converge.is_some(),
        trajectory_hash: sum.trajectory_hash.clone(),
        fitted_rate: match sum.theory.axes {
            Some(_) => sum.tail_gamma_rate.map(|t| t.rate),
            None => sum.fitted_gamma_rate,
        },
        theory_rate: sum
            .theory
            .gamma_rate_over_fit_window
            .or(sum.theory.axes.as_ref().and(sum.theory.gamma_rate)),
        predicted_overshoot: sum.theory.overshoot,
        inequality_21_violation: sum.inequality_21.max_violation,
        rotation_drift_deg: sum.rotation_drift_deg,
        // Only where contacts do not end the run (on_contact: Continue).
        stuck: s.on_contact == crate::scenario::OnContact::Continue
            && (touched || rr + rt > 0)
            && time_to_converge.is_none(),
        rotor_saturation_fraction: sum.theory.saturation.map(|s| s.rotor_fraction),
        audit: ["straight", "rigid"].map(|label| {
            sum.avoidance
                .as_ref()
                .and_then(|a| a.prediction_audit.as_ref())
                .and_then(|v| v.iter().find(|x| x.predictor == label))
                .map_or_else(AuditCells::default, |x| AuditCells {
                    n: x.predictions,
                    distance_bias: x.distance_bias,
                    distance_sd: x.distance_sd,
                    time_bias: x.time_bias,
                    time_sd: x.time_sd,
                })
        }),
    })
}
