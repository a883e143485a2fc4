//! Per-trial rows → per-cell statistics, and the files and table of a
//! bench run. Everything is computed from the rows alone, so a merge of
//! shard outputs (which hold their rows) reproduces a single run exactly.

use super::trial::{AuditCells, TrialRow};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// z for a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;

/// What a bench output is of.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Meta {
    pub suite: String,
    /// FNV-1a of the suite file, hex.
    pub suite_hash: String,
    pub seed: u64,
    /// Trials in the whole suite (all shards).
    pub total_trials: usize,
    /// "K/M" for a shard's output; `None` for a full run or a merge.
    pub shard: Option<String>,
    /// The suite's cells in trial order, so `bench merge` can recompute
    /// which trial each index is (absent in outputs of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_layout: Option<Vec<CellLayout>>,
}

/// One cell of the suite: its labels and trial count.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CellLayout {
    pub family: String,
    pub dynamics: String,
    pub strategy: String,
    pub trials: usize,
}

/// Statistics of one family × dynamics × strategy cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellStats {
    pub family: String,
    pub dynamics: String,
    pub strategy: String,
    pub trials: usize,
    /// Trials with at least one counted contact (`contacts`).
    pub collided: usize,
    pub collision_rate: f64,
    /// Wilson score interval, 95 %.
    pub collision_rate_ci95: [f64; 2],
    /// Mean predicted encounters per trial.
    pub predicted_mean: f64,
    /// Trials that reached γ < 1e-3 γ₀.
    pub converged: usize,
    pub success: usize,
    /// Nearest-rank percentiles over all trials, a non-converged trial
    /// counting as +∞; `None` when the percentile falls on one.
    pub converge_time_median: Option<f64>,
    pub converge_time_p95: Option<f64>,
    pub min_separation_median: Option<f64>,
    /// Trials that touched (or collided) and never converged, with the
    /// Wilson interval.
    pub stuck: usize,
    pub stuck_rate_ci95: [f64; 2],
    /// Medians over the trials that have them: the fitted decay rate of γ
    /// and the theory's over the same window (1/s; `None` if no trial has one).
    pub fitted_rate_median: Option<f64>,
    pub theory_rate_median: Option<f64>,
    /// The largest (21) violation of any trial (m), the median turn of R
    /// (deg), the mean rotor-saturation fraction (rigid only).
    pub inequality_21_violation_max: Option<f64>,
    pub rotation_drift_median_deg: Option<f64>,
    pub rotor_saturation_mean: Option<f64>,
    /// The prediction audit pooled over the cell's trials: [(20), rigid].
    pub audit: [PooledAudit; 2],
}

/// Pooled predicted − flown errors of one predictor (trial-weighted by the
/// number of predictions; the sd pools within- and between-trial spread).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PooledAudit {
    pub predictions: usize,
    pub distance_bias: Option<f64>,
    pub distance_sd: Option<f64>,
    pub time_bias: Option<f64>,
    pub time_sd: Option<f64>,
}

/// Pools (n, mean, sd) groups into one mean and sd.
fn pool(groups: &[(usize, Option<f64>, Option<f64>)]) -> (Option<f64>, Option<f64>) {
    let g: Vec<(f64, f64, f64)> = groups
        .iter()
        .filter_map(|&(n, m, s)| Some((n as f64, m?, s.unwrap_or(0.0))))
        .filter(|x| x.0 > 0.0)
        .collect();
    let n: f64 = g.iter().map(|x| x.0).sum();
    if n == 0.0 {
        return (None, None);
    }
    let mean = g.iter().map(|x| x.0 * x.1).sum::<f64>() / n;
    let ss: f64 = g
        .iter()
        .map(|x| (x.0 - 1.0) * x.2 * x.2 + x.0 * (x.1 - mean).powi(2))
        .sum();
    (Some(mean), (n > 1.0).then(|| (ss / (n - 1.0)).sqrt()))
}

fn pooled_audit(cells: &[&AuditCells]) -> PooledAudit {
    let (distance_bias, distance_sd) = pool(
        &cells
            .iter()
            .map(|a| (a.n, a.distance_bias, a.distance_sd))
            .collect::<Vec<_>>(),
    );
    let (time_bias, time_sd) = pool(&cells.iter().map(|a| (a.n, a.time_bias, a.time_sd)).collect::<Vec<_>>());
    PooledAudit {
        predictions: cells.iter().map(|a| a.n).sum(),
        distance_bias,
        distance_sd,
        time_bias,
        time_sd,
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    #[serde(flatten)]
    pub meta: Meta,
    /// Trials in this output.
    pub trials: usize,
    pub cells: Vec<CellStats>,
    /// What `converged` means in this output: γ below this times γ₀ at a
    /// recorded row (the bench's threshold, `trial::BENCH_CONVERGED_RATIO`).
    pub converged_gamma_ratio: f64,
    /// FNV-1a (hex) of the `trials.csv` written beside this summary, so
    /// `bench merge` can tell a trials.csv from another run (another
    /// `--seed`, `--trials` or suite) put beside it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trials_csv_fnv1a: Option<String>,
}

/// Wilson score interval for k successes in n trials.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Sample median: the middle value, or the mean of the two middle ones
/// (NaN if empty). Not the nearest-rank `percentile(_, 0.5)` the bench
/// report uses, which never averages; the aero bench and example print this one.
pub fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => values[n / 2],
        _ => 0.5 * (values[n / 2 - 1] + values[n / 2]),
    }
}

/// Nearest-rank percentile (p in (0, 1]) of sorted values; `None` if it is
/// not finite.
fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1]).filter(|x| x.is_finite())
}

/// Aggregates rows (any order) into cells, in trial-index order of their
/// first trial.
pub fn aggregate(meta: Meta, rows: &[TrialRow]) -> Report {
    let mut sorted: Vec<&TrialRow> = rows.iter().collect();
    sorted.sort_by_key(|r| r.index);
    let mut keys: Vec<(&str, &str, &str)> = Vec::new();
    for r in &sorted {
        let key = (r.family.as_str(), r.dynamics.as_str(), r.strategy.as_str());
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    let cells = keys
        .into_iter()
        .map(|(f, d, s)| {
            let cell: Vec<&TrialRow> = sorted
                .iter()
                .copied()
                .filter(|r| r.family == f && r.dynamics == d && r.strategy == s)
                .collect();
            let n = cell.len();
            let collided = cell.iter().filter(|r| r.collided()).count();
            let mut times: Vec<f64> = cell
                .iter()
                .map(|r| r.time_to_converge.unwrap_or(f64::INFINITY))
                .collect();
            times.sort_by(f64::total_cmp);
            let mut seps: Vec<f64> = cell.iter().map(|r| r.min_separation).collect();
            seps.sort_by(f64::total_cmp);
            let median_of = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                percentile(v, 0.5)
            };
            let stuck = cell.iter().filter(|r| r.stuck).count();
            let sat: Vec<f64> = cell.iter().filter_map(|r| r.rotor_saturation_fraction).collect();
            CellStats {
                family: f.to_string(),
                dynamics: d.to_string(),
                strategy: s.to_string(),
                trials: n,
                collided,
                collision_rate: collided as f64 / n as f64,
                collision_rate_ci95: wilson(collided, n),
                predicted_mean: cell.iter().map(|r| r.predicted as f64).sum::<f64>() / n as f64,
                converged: cell.iter().filter(|r| r.time_to_converge.is_some()).count(),
                success: cell.iter().filter(|r| r.success).count(),
                converge_time_median: percentile(&times, 0.5),
                converge_time_p95: percentile(&times, 0.95),
                min_separation_median: percentile(&seps, 0.5),
                stuck,
                stuck_rate_ci95: wilson(stuck, n),
                fitted_rate_median: median_of(&mut cell.iter().filter_map(|r| r.fitted_rate).collect()),
                theory_rate_median: median_of(&mut cell.iter().filter_map(|r| r.theory_rate).collect()),
                inequality_21_violation_max: cell.iter().filter_map(|r| r.inequality_21_violation).reduce(f64::max),
                rotation_drift_median_deg: median_of(&mut cell.iter().map(|r| r.rotation_drift_deg).collect()),
                rotor_saturation_mean: (!sat.is_empty()).then(|| sat.iter().sum::<f64>() / sat.len() as f64),
                audit: [0, 1].map(|k| pooled_audit(&cell.iter().map(|r| &r.audit[k]).collect::<Vec<_>>())),
            }
        })
        .collect();
    Report {
        meta,
        trials: rows.len(),
        cells,
        converged_gamma_ratio: super::trial::BENCH_CONVERGED_RATIO,
        trials_csv_fnv1a: None,
    }
}

/// The first 17 columns are the original format (still read, with the
/// later columns empty); columns are only ever appended.
const TRIALS_HEADER_V1: &str = "index,family,dynamics,strategy,k,robots,outcome,collisions_robot_robot,collisions_robot_target,predicted,touched,min_separation,min_target_distance,time_to_converge,final_gamma_ratio,success,trajectory_hash";
const TRIALS_HEADER: &str = "index,family,dynamics,strategy,k,robots,outcome,collisions_robot_robot,collisions_robot_target,predicted,touched,min_separation,min_target_distance,time_to_converge,final_gamma_ratio,success,trajectory_hash,fitted_rate,theory_rate,predicted_overshoot,inequality_21_violation,rotation_drift_deg,stuck,rotor_saturation_fraction,audit_straight_n,audit_straight_distance_bias,audit_straight_distance_sd,audit_straight_time_bias,audit_straight_time_sd,audit_rigid_n,audit_rigid_distance_bias,audit_rigid_distance_sd,audit_rigid_time_bias,audit_rigid_time_sd";

/// Appended after [`TRIALS_HEADER`] when some trial has `comms`.
const TRIALS_COMMS_COLUMNS: &str = ",comms_known_fraction,comms_age_mean,comms_age_max,comms_messages_sent,comms_messages_dropped,comms_sensing_lambda2_min,comms_radio_lambda2_min,comms_sensing_connected_fraction";

fn comms_cells(c: &Option<super::trial::CommsCells>) -> String {
    match c {
        // One empty cell per comms column (the columns' leading commas).
        None => ",".repeat(TRIALS_COMMS_COLUMNS.matches(',').count()),
        Some(c) => format!(
            ",{},{},{},{},{},{},{},{}",
            c.known_fraction,
            opt(c.age_mean),
            opt(c.age_max),
            c.messages_sent,
            c.messages_dropped,
            opt(c.sensing_lambda2_min),
            opt(c.radio_lambda2_min),
            c.sensing_connected_fraction
        ),
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

fn audit_cells(a: &AuditCells) -> String {
    format!(
        "{},{},{},{},{}",
        a.n,
        opt(a.distance_bias),
        opt(a.distance_sd),
        opt(a.time_bias),
        opt(a.time_sd)
    )
}

/// `trials.csv`: one row per trial, floats in Rust's shortest round-trip
/// form (so reading them back is exact).
pub fn trials_csv(rows: &[TrialRow]) -> String {
    let mut o = String::from(TRIALS_HEADER);
    let with_comms = rows.iter().any(|r| r.comms.is_some());
    if with_comms {
        o.push_str(TRIALS_COMMS_COLUMNS);
    }
    o.push('\n');
    for r in rows {
        let _ = write!(
            o,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.index,
            r.family,
            r.dynamics,
            r.strategy,
            r.k,
            r.robots,
            r.outcome,
            r.collisions_robot_robot,
            r.collisions_robot_target,
            r.predicted,
            r.touched,
            r.min_separation,
            r.min_target_distance,
            opt(r.time_to_converge),
            r.final_gamma_ratio,
            r.success,
            r.trajectory_hash,
            opt(r.fitted_rate),
            opt(r.theory_rate),
            opt(r.predicted_overshoot),
            opt(r.inequality_21_violation),
            r.rotation_drift_deg,
            r.stuck,
            opt(r.rotor_saturation_fraction),
            audit_cells(&r.audit[0]),
            audit_cells(&r.audit[1])
        );
        if with_comms {
            o.push_str(&comms_cells(&r.comms));
        }
        o.push('\n');
    }
    o
}

/// Parses `trials.csv` back.
pub fn parse_trials_csv(text: &str) -> Result<Vec<TrialRow>, String> {
    let mut lines = text.lines();
    let comms_header = format!("{TRIALS_HEADER}{TRIALS_COMMS_COLUMNS}");
    let header = lines.next();
    let with_comms = header == Some(comms_header.as_str());
    let fields = match header {
        _ if with_comms => 42,
        Some(TRIALS_HEADER) => 34,
        Some(TRIALS_HEADER_V1) => 17,
        _ => return Err("not a dronesim trials.csv (unexpected header)".into()),
    };
    lines
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .map(|(n, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let bad = |what: &str| format!("line {}: bad {what}", n + 2);
            if f.len() != fields {
                return Err(bad("field count"));
            }
            let us = |i: usize, w: &str| f[i].parse::<usize>().map_err(|_| bad(w));
            let fl = |i: usize, w: &str| f[i].parse::<f64>().map_err(|_| bad(w));
            let of = |i: usize, w: &str| match f.get(i) {
                None | Some(&"") => Ok(None),
                Some(x) => x.parse::<f64>().map(Some).map_err(|_| bad(w)),
            };
            Ok(TrialRow {
                index: us(0, "index")?,
                family: f[1].to_string(),
                dynamics: f[2].to_string(),
                strategy: f[3].to_string(),
                k: us(4, "k")?,
                robots: us(5, "robots")?,
                outcome: f[6].to_string(),
                collisions_robot_robot: us(7, "collisions_robot_robot")?,
                collisions_robot_target: us(8, "collisions_robot_target")?,
                predicted: us(9, "predicted")?,
                touched: f[10].parse::<bool>().map_err(|_| bad("touched"))?,
                min_separation: fl(11, "min_separation")?,
                min_target_distance: fl(12, "min_target_distance")?,
                time_to_converge: if f[13].is_empty() {
                    None
                } else {
                    Some(fl(13, "time_to_converge")?)
                },
                final_gamma_ratio: fl(14, "final_gamma_ratio")?,
                success: f[15].parse::<bool>().map_err(|_| bad("success"))?,
                trajectory_hash: f[16].to_string(),
                fitted_rate: of(17, "fitted_rate")?,
                theory_rate: of(18, "theory_rate")?,
                predicted_overshoot: of(19, "predicted_overshoot")?,
                inequality_21_violation: of(20, "inequality_21_violation")?,
                rotation_drift_deg: of(21, "rotation_drift_deg")?.unwrap_or(0.0),
                stuck: match f.get(22) {
                    None => false,
                    Some(x) => x.parse::<bool>().map_err(|_| bad("stuck"))?,
                },
                rotor_saturation_fraction: of(23, "rotor_saturation_fraction")?,
                audit: {
                    let cells = |at: usize| -> Result<AuditCells, String> {
                        Ok(AuditCells {
                            n: match f.get(at) {
                                None => 0,
                                Some(x) => x.parse::<usize>().map_err(|_| bad("audit count"))?,
                            },
                            distance_bias: of(at + 1, "audit distance bias")?,
                            distance_sd: of(at + 2, "audit distance sd")?,
                            time_bias: of(at + 3, "audit time bias")?,
                            time_sd: of(at + 4, "audit time sd")?,
                        })
                    };
                    [cells(24)?, cells(29)?]
                },
                comms: if with_comms && !f[34].is_empty() {
                    let u = |i: usize, w: &str| f[i].parse::<u64>().map_err(|_| bad(w));
                    Some(super::trial::CommsCells {
                        known_fraction: fl(34, "comms_known_fraction")?,
                        age_mean: of(35, "comms_age_mean")?,
                        age_max: of(36, "comms_age_max")?,
                        messages_sent: u(37, "comms_messages_sent")?,
                        messages_dropped: u(38, "comms_messages_dropped")?,
                        sensing_lambda2_min: of(39, "comms_sensing_lambda2_min")?,
                        radio_lambda2_min: of(40, "comms_radio_lambda2_min")?,
                        sensing_connected_fraction: fl(41, "comms_sensing_connected_fraction")?,
                    })
                } else {
                    None
                },
            })
        })
        .collect()
}

/// `summary.csv`: one row per cell.
pub fn summary_csv(rep: &Report) -> String {
    let mut o = String::from(
        "family,dynamics,strategy,trials,collided,collision_rate,ci95_low,ci95_high,predicted_mean,converged,success,converge_time_median,converge_time_p95,min_separation_median,stuck,stuck_ci95_low,stuck_ci95_high,fitted_rate_median,theory_rate_median,inequality_21_violation_max,rotation_drift_median_deg,rotor_saturation_mean,audit_straight_n,audit_straight_distance_bias,audit_straight_distance_sd,audit_straight_time_bias,audit_straight_time_sd,audit_rigid_n,audit_rigid_distance_bias,audit_rigid_distance_sd,audit_rigid_time_bias,audit_rigid_time_sd\n",
    );
    for c in &rep.cells {
        let _ = writeln!(
            o,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.family,
            c.dynamics,
            c.strategy,
            c.trials,
            c.collided,
            c.collision_rate,
            c.collision_rate_ci95[0],
            c.collision_rate_ci95[1],
            c.predicted_mean,
            c.converged,
            c.success,
            opt(c.converge_time_median),
            opt(c.converge_time_p95),
            opt(c.min_separation_median),
            c.stuck,
            c.stuck_rate_ci95[0],
            c.stuck_rate_ci95[1],
            opt(c.fitted_rate_median),
            opt(c.theory_rate_median),
            opt(c.inequality_21_violation_max),
            opt(c.rotation_drift_median_deg),
            opt(c.rotor_saturation_mean),
            pooled_cells(&c.audit[0]),
            pooled_cells(&c.audit[1])
        );
    }
    o
}

fn pooled_cells(a: &PooledAudit) -> String {
    format!(
        "{},{},{},{},{}",
        a.predictions,
        opt(a.distance_bias),
        opt(a.distance_sd),
        opt(a.time_bias),
        opt(a.time_sd)
    )
}

pub fn summary_json(rep: &Report) -> String {
    let mut s = serde_json::to_string_pretty(rep).expect("report serialises");
    s.push('\n');
    s
}

/// The printed table (Markdown, so it pastes into docs).
pub fn table(rep: &Report) -> String {
    let t = |v: Option<f64>| v.map_or("—".into(), |x| format!("{x:.2}"));
    let mut o = String::new();
    let _ = writeln!(
        o,
        "| family | dynamics | strategy | trials | collision rate [95 % CI] | predicted/trial | converged (γ < 1e-3 γ₀) | t_conv median (s) | t_conv p95 (s) | min sep. median (m) |"
    );
    let _ = writeln!(o, "|---|---|---|---:|---|---:|---:|---:|---:|---:|");
    for c in &rep.cells {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {:.3} [{:.3}, {:.3}] | {:.2} | {}/{} | {} | {} | {} |",
            c.family,
            c.dynamics,
            c.strategy,
            c.trials,
            c.collision_rate,
            c.collision_rate_ci95[0],
            c.collision_rate_ci95[1],
            c.predicted_mean,
            c.converged,
            c.trials,
            t(c.converge_time_median),
            t(c.converge_time_p95),
            c.min_separation_median.map_or("—".into(), |x| format!("{x:.3}")),
        );
    }
    o
}

/// The median of sorted values with its distribution-free 95 % interval
/// (order statistics: ranks ⌊n/2 − z√n/2⌋ and ⌈1 + n/2 + z√n/2⌉, 1-based;
/// n = 100 gives ranks 40 and 61). `None` when empty; no interval for
/// fewer than 8 values (the ranks would fall off the sample).
pub fn median_ci(sorted: &[f64]) -> Option<(f64, Option<[f64; 2]>)> {
    if sorted.is_empty() {
        return None;
    }
    let n = sorted.len() as f64;
    let med = median(sorted.to_vec());
    let half = Z95 * n.sqrt() / 2.0;
    let lo = (n / 2.0 - half).floor();
    let hi = (1.0 + n / 2.0 + half).ceil();
    let ci = (lo >= 1.0 && hi <= n).then(|| [sorted[lo as usize - 1], sorted[hi as usize - 1]]);
    Some((med, ci))
}

/// The table printed at the end of every bench run: every trial of a
/// dynamics × strategy pair pooled over the families (what the per-cell
/// table splits), each rate with its 95 % Wilson interval. "Converged" is
/// the bench's threshold, γ < 1e-3 γ₀ (`trial::BENCH_CONVERGED_RATIO`),
/// not a run's 1e-6 γ₀.
pub fn pooled_table(rows: &[TrialRow]) -> String {
    let mut keys: Vec<(&str, &str)> = Vec::new();
    let mut sorted: Vec<&TrialRow> = rows.iter().collect();
    sorted.sort_by_key(|r| r.index);
    for r in &sorted {
        let k = (r.dynamics.as_str(), r.strategy.as_str());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.sort_by_key(|k| k.0);
    let rate = |k: usize, n: usize| {
        let [lo, hi] = wilson(k, n);
        format!("{k} ({:.3} [{lo:.3}, {hi:.3}])", k as f64 / n.max(1) as f64)
    };
    let mut o = String::new();
    let _ = writeln!(
        o,
        "pooled over families (95 % CIs: Wilson for rates, order statistics for the median; converged = γ < {:e} γ₀, the bench threshold, at recorded rows):",
        super::trial::BENCH_CONVERGED_RATIO
    );
    let _ = writeln!(
        o,
        "| dynamics | strategy | trials | collided (rate [CI]) | stuck (rate [CI]) | converged, γ < 1e-3 γ₀ (rate [CI]) | median t_conv of converged (s) [CI] |"
    );
    let _ = writeln!(o, "|---|---|---:|---|---|---|---|");
    for (d, st) in keys {
        let cell: Vec<&&TrialRow> = sorted.iter().filter(|r| r.dynamics == d && r.strategy == st).collect();
        let n = cell.len();
        let collided = cell.iter().filter(|r| r.collided()).count();
        let stuck = cell.iter().filter(|r| r.stuck).count();
        let mut times: Vec<f64> = cell.iter().filter_map(|r| r.time_to_converge).collect();
        times.sort_by(f64::total_cmp);
        let med = match median_ci(&times) {
            None => "— (none converged)".to_string(),
            Some((m, Some([lo, hi]))) => format!("{m:.2} [{lo:.2}, {hi:.2}]"),
            Some((m, None)) => format!("{m:.2} [too few for a CI]"),
        };
        let _ = writeln!(
            o,
            "| {d} | {st} | {n} | {} | {} | {} | {med} |",
            rate(collided, n),
            rate(stuck, n),
            rate(times.len(), n)
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A suite mixing a row without `comms` and one with it (the shipped
    /// comms suite's `all` row beside `delay_0p1`) writes one field per
    /// header column on every line and reads back the same rows: the
    /// comms-less row once had one field too few, which `bench merge`
    /// refused as "bad field count".
    #[test]
    fn trials_csv_round_trips_rows_with_and_without_comms() {
        let v1 =
            format!("{TRIALS_HEADER_V1}\n0,f,integrator,none,6,6,completed,0,0,0,false,0.5,0.4,1.25,1e-7,true,abc\n");
        let plain = parse_trials_csv(&v1).expect("a v1 row parses").remove(0);
        let mut with = plain.clone();
        with.index = 1;
        with.comms = Some(super::super::trial::CommsCells {
            known_fraction: 0.75,
            age_mean: Some(0.02),
            age_max: None,
            messages_sent: 10,
            messages_dropped: 3,
            sensing_lambda2_min: Some(1.5),
            radio_lambda2_min: None,
            sensing_connected_fraction: 1.0,
        });
        let rows = vec![plain, with];
        let text = trials_csv(&rows);
        let columns = text.lines().next().unwrap().split(',').count();
        assert_eq!(columns, 42);
        for line in text.lines() {
            assert_eq!(line.split(',').count(), columns, "{line}");
        }
        assert_eq!(parse_trials_csv(&text).expect("reads back"), rows);
    }

    #[test]
    fn median_interval_uses_the_textbook_ranks() {
        // n = 100: the 95 % interval of the median is (x_(40), x_(61)).
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let (m, ci) = median_ci(&v).unwrap();
        assert_eq!(m, 50.5);
        assert_eq!(ci, Some([40.0, 61.0]));
        // n = 5: no interval (ranks 0 and 6 fall off the sample); n = 8: ranks 1 and 8.
        assert_eq!(median_ci(&[1.0, 2.0, 3.0, 4.0, 5.0]), Some((3.0, None)));
        assert_eq!(median_ci(&[]), None);
        let eight: Vec<f64> = (1..=8).map(f64::from).collect();
        assert_eq!(median_ci(&eight), Some((4.5, Some([1.0, 8.0]))));
    }

    #[test]
    fn wilson_matches_known_values() {
        // 0 of 10: [0, 0.2775]; 5 of 10: [0.2366, 0.7634].
        let [lo, hi] = wilson(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-4, "{hi}");
        let [lo, hi] = wilson(5, 10);
        assert!((lo - 0.2366).abs() < 1e-4 && (hi - 0.7634).abs() < 1e-4);
    }

    #[test]
    fn the_median_averages_the_two_middle_values() {
        // Unsorted input; an even count averages, where nearest rank would not.
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 0.5), Some(2.0));
        assert!(median(Vec::new()).is_nan());
    }

    #[test]
    fn nearest_rank_percentiles() {
        let v = [1.0, 2.0, 3.0, 4.0, f64::INFINITY];
        assert_eq!(percentile(&v, 0.5), Some(3.0));
        assert_eq!(percentile(&v, 0.95), None);
    }
    /// A trial row from the v1 columns, then the fields these tests vary.
    #[allow(clippy::too_many_arguments)]
    fn row(
        index: usize,
        (family, dynamics, strategy): (&str, &str, &str),
        collisions: usize,
        predicted: usize,
        min_separation: f64,
        time_to_converge: Option<f64>,
        audit: [AuditCells; 2],
    ) -> TrialRow {
        let v1 = format!("{TRIALS_HEADER_V1}\n0,f,integrator,none,6,6,completed,0,0,0,false,0.5,0.4,,1e-7,true,abc\n");
        let mut r = parse_trials_csv(&v1).unwrap().remove(0);
        r.index = index;
        r.family = family.into();
        r.dynamics = dynamics.into();
        r.strategy = strategy.into();
        r.collisions_robot_robot = collisions;
        r.predicted = predicted;
        r.min_separation = min_separation;
        r.time_to_converge = time_to_converge;
        r.audit = audit;
        r
    }

    fn audit(n: usize, d: (Option<f64>, Option<f64>), t: (Option<f64>, Option<f64>)) -> AuditCells {
        AuditCells {
            n,
            distance_bias: d.0,
            distance_sd: d.1,
            time_bias: t.0,
            time_sd: t.1,
        }
    }

    /// Two cells: A = (f, integrator, none) with four trials, B = (g,
    /// rigid, cbf) with one, rows given out of index order.
    fn two_cells() -> Report {
        let a = ("f", "integrator", "none");
        let none = AuditCells::default();
        // A's (20) audits: (n, mean, sd) = (2, 0.25, 0.5) and (2, 0.75, 0.5)
        // in distance, (2, 1, 1) and (2, 3, 1) in time, and a trial with
        // no predictions whose stale mean and sd must not count.
        let rows = vec![
            row(3, a, 0, 2, 0.25, Some(3.5), [none, none]),
            row(
                0,
                a,
                1,
                2,
                0.5,
                Some(1.25),
                [audit(2, (Some(0.25), Some(0.5)), (Some(1.0), Some(1.0))), none],
            ),
            row(
                1,
                a,
                0,
                4,
                0.75,
                Some(2.0),
                [audit(2, (Some(0.75), Some(0.5)), (Some(3.0), Some(1.0))), none],
            ),
            row(
                2,
                a,
                0,
                0,
                1.0,
                None,
                [audit(0, (Some(9.0), Some(4.0)), (Some(9.0), Some(4.0))), none],
            ),
            row(
                4,
                ("g", "rigid", "cbf"),
                0,
                1,
                2.0,
                Some(4.0),
                [none, audit(1, (Some(-0.5), None), (None, None))],
            ),
        ];
        let meta = Meta {
            suite: "s".into(),
            suite_hash: "0".into(),
            seed: 1,
            total_trials: 5,
            shard: None,
            cell_layout: None,
        };
        aggregate(meta, &rows)
    }

    /// Round 6: pooling ignores groups of no observations (even with a
    /// mean and sd) and pools the rest by hand: groups (2, 1, 1) and
    /// (2, 3, 1) have mean 2 and Σ(n−1)s² + n(m − 2)² = 1 + 2 + 1 + 2 = 6,
    /// sd √(6/3) = √2; a lone observation has no sd.
    #[test]
    fn pooling_skips_empty_groups() {
        let (m, sd) = pool(&[
            (0, Some(9.0), Some(4.0)),
            (2, Some(1.0), Some(1.0)),
            (2, Some(3.0), Some(1.0)),
        ]);
        assert_eq!(m, Some(2.0));
        assert!((sd.unwrap() - 2f64.sqrt()).abs() < 1e-15, "{sd:?}");
        assert_eq!(pool(&[(0, Some(1.0), Some(1.0))]), (None, None));
        assert_eq!(
            pool(&[(1, Some(-0.5), None), (0, Some(3.0), Some(2.0))]),
            (Some(-0.5), None)
        );
    }

    /// Round 6: summary.csv's audit columns per cell. A's (20) audit by
    /// hand: 4 predictions; distance mean (2·0.25 + 2·0.75)/4 = 0.5, ss =
    /// 0.25 + 2·0.0625 + 0.25 + 2·0.0625 = 0.75, sd √(0.75/3) = 0.5; time
    /// mean 2, sd √2 (as in `pooling_skips_empty_groups`); its rigid audit
    /// has no predictions: "0" and four empty cells. B's rigid audit: one
    /// prediction, bias −0.5, no sd, no time.
    #[test]
    fn summary_csv_writes_the_pooled_audits() {
        let csv = summary_csv(&two_cells());
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3, "{csv}");
        let header: Vec<&str> = lines[0].split(',').collect();
        assert_eq!(header.len(), 32);
        assert_eq!(
            &header[22..],
            [
                "audit_straight_n",
                "audit_straight_distance_bias",
                "audit_straight_distance_sd",
                "audit_straight_time_bias",
                "audit_straight_time_sd",
                "audit_rigid_n",
                "audit_rigid_distance_bias",
                "audit_rigid_distance_sd",
                "audit_rigid_time_bias",
                "audit_rigid_time_sd"
            ]
        );
        let a: Vec<&str> = lines[1].split(',').collect();
        let b: Vec<&str> = lines[2].split(',').collect();
        assert_eq!((a.len(), b.len()), (32, 32), "{csv}");
        assert_eq!(&a[..5], ["f", "integrator", "none", "4", "1"]);
        let sqrt2 = 2f64.sqrt().to_string();
        assert_eq!(&a[22..], ["4", "0.5", "0.5", "2", sqrt2.as_str(), "0", "", "", "", ""]);
        assert_eq!(&b[..5], ["g", "rigid", "cbf", "1", "0"]);
        assert_eq!(&b[22..], ["0", "", "", "", "", "1", "-0.5", "", "", ""]);
    }

    /// Round 6: the Markdown table, one row per cell in first-trial order,
    /// the numbers by hand. A: 1 of 4 collided, 0.250 with Wilson [0.046,
    /// 0.699] (p = 1/4, z² = 3.8415: centre 0.7302/1.9604 = 0.3725, half
    /// 0.9998·√(0.046875 + 0.060023) = 0.3269); 8/4 = 2.00 predicted per
    /// trial; 3/4 converged; nearest-rank median of (1.25, 2, 3.5, ∞) is
    /// the 2nd, 2.00, the p95 the 4th, ∞ → "—"; separations (0.25, 0.5,
    /// 0.75, 1): 0.500. B: 0 of 1, Wilson [0, 0.793] (centre = half =
    /// 1.9207/4.8415 = 0.3967), 1.00, 1/1, 4.00, 4.00, 2.000.
    fn cols(l: &str) -> Vec<&str> {
        l.split('|').map(str::trim).collect()
    }

    #[test]
    fn the_table_has_a_row_per_cell_with_the_hand_numbers() {
        let t = table(&two_cells());
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4, "{t}");
        let head = cols(lines[0]);
        assert_eq!(head.len(), 12, "{t}");
        assert_eq!(&head[1..5], ["family", "dynamics", "strategy", "trials"]);
        assert!(
            head[5].starts_with("collision rate") && head[10].starts_with("min sep"),
            "{t}"
        );
        assert_eq!(lines[1], "|---|---|---|---:|---|---:|---:|---:|---:|---:|");
        assert_eq!(
            cols(lines[2]),
            [
                "",
                "f",
                "integrator",
                "none",
                "4",
                "0.250 [0.046, 0.699]",
                "2.00",
                "3/4",
                "2.00",
                "—",
                "0.500",
                ""
            ]
        );
        assert_eq!(
            cols(lines[3]),
            [
                "",
                "g",
                "rigid",
                "cbf",
                "1",
                "0.000 [0.000, 0.793]",
                "1.00",
                "1/1",
                "4.00",
                "4.00",
                "2.000",
                ""
            ]
        );
    }
}
