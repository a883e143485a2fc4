//! Running a suite (in parallel, optionally one shard of it) and merging
//! shard outputs.

use super::report::{aggregate, parse_trials_csv, summary_csv, summary_json, table, trials_csv, Meta, Report};
use super::suite::Suite;
use super::trial::{enumerate, run_trial, TrialRow};
use crate::error::InputError;
use crate::report::output_set::OutputSet;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// `--shard K/M`: trials whose index ≡ K (mod M), K in 0..M. Interleaving
/// spreads the expensive (Rigid) cells evenly over the shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub m: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (k, m) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard wants K/M, got {s:?}"))?;
        let k: usize = k.trim().parse().map_err(|_| format!("--shard: bad K in {s:?}"))?;
        let m: usize = m.trim().parse().map_err(|_| format!("--shard: bad M in {s:?}"))?;
        if m == 0 || k >= m {
            return Err(format!("--shard K/M needs 0 ≤ K < M (K is 0-based), got {s:?}"));
        }
        Ok(Shard { k, m })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.m)
    }
}

#[derive(Debug, Clone)]
pub struct BenchOptions {
    pub trials: Option<usize>,
    pub seed: Option<u64>,
    /// Worker threads (≥ 1).
    pub jobs: usize,
    pub shard: Option<Shard>,
    /// Show a progress bar (only if stderr is a terminal too).
    pub progress: bool,
}

/// Runs the suite (or a shard of it); rows in index order.
pub fn run_suite(suite: &Suite, opts: &BenchOptions) -> Result<(Meta, Vec<TrialRow>), InputError> {
    let seed = opts.seed.unwrap_or(suite.seed);
    let all = enumerate(suite, opts.trials);
    let total = all.len();
    let mine: Vec<_> = all
        .into_iter()
        .filter(|s| opts.shard.is_none_or(|sh| s.index % sh.m == sh.k))
        .collect();
    let bar = if opts.progress && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(mine.len() as u64);
        if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} elapsed, eta {eta}") {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| InputError::new(format!("cannot start {} worker threads: {e}", opts.jobs)))?;
    let rows: Vec<TrialRow> = pool.install(|| {
        mine.par_iter()
            .map(|spec| {
                let row = run_trial(suite, spec, seed);
                bar.inc(1);
                row
            })
            .collect::<Result<_, _>>()
    })?;
    bar.finish_and_clear();
    let meta = Meta {
        suite: suite.name.clone(),
        suite_hash: format!("{:016x}", suite.source_hash),
        seed,
        total_trials: total,
        shard: opts.shard.map(|s| s.to_string()),
    };
    Ok((meta, rows))
}

/// Writes `trials.csv`, `summary.csv` and `summary.json` into `dir`.
pub fn write_outputs(dir: &Path, meta: Meta, rows: &[TrialRow]) -> std::io::Result<(Report, Vec<PathBuf>)> {
    write_set(OutputSet::begin(dir)?, meta, rows)
}

/// Writes `trials.csv`, `summary.csv` and `summary.json` as one set (see
/// `report::output_set`).
pub fn write_set(mut set: OutputSet, meta: Meta, rows: &[TrialRow]) -> std::io::Result<(Report, Vec<PathBuf>)> {
    let rep = aggregate(meta, rows);
    for (name, text) in [
        ("trials.csv", trials_csv(rows)),
        ("summary.csv", summary_csv(&rep)),
        ("summary.json", summary_json(&rep)),
    ] {
        set.write(name, text.as_bytes())?;
    }
    Ok((rep, set.commit()?))
}

/// Reads shard outputs and combines them: same suite, seed and size, no
/// trial twice, none missing.
pub fn merge(dirs: &[PathBuf]) -> Result<(Meta, Vec<TrialRow>), String> {
    let mut meta: Option<Meta> = None;
    let mut rows: Vec<TrialRow> = Vec::new();
    for d in dirs {
        let read = |name: &str| {
            std::fs::read_to_string(d.join(name)).map_err(|e| format!("cannot read {}: {e}", d.join(name).display()))
        };
        let m: Meta = serde_json::from_str(&read("summary.json")?)
            .map_err(|e| format!("{}: not a bench summary.json: {e}", d.join("summary.json").display()))?;
        let m = Meta { shard: None, ..m };
        match &meta {
            None => meta = Some(m),
            Some(first) if *first != m => {
                return Err(format!(
                    "{} is from another run (suite {} hash {} seed {} of {} trials; expected suite {} hash {} seed {} of {})",
                    d.display(),
                    m.suite,
                    m.suite_hash,
                    m.seed,
                    m.total_trials,
                    first.suite,
                    first.suite_hash,
                    first.seed,
                    first.total_trials
                ))
            }
            Some(_) => {}
        }
        rows.extend(
            parse_trials_csv(&read("trials.csv")?).map_err(|e| format!("{}: {e}", d.join("trials.csv").display()))?,
        );
    }
    let meta = meta.ok_or("bench merge needs at least one directory")?;
    rows.sort_by_key(|r| r.index);
    if let Some(w) = rows.windows(2).find(|w| w[0].index == w[1].index) {
        return Err(format!("trial {} appears in more than one input", w[0].index));
    }
    if rows.len() != meta.total_trials {
        let missing = (0..meta.total_trials).find(|i| rows.binary_search_by_key(i, |r| r.index).is_err());
        return Err(format!(
            "the inputs hold {} of {} trials (first missing: {}); merge all shards",
            rows.len(),
            meta.total_trials,
            missing.map_or("?".into(), |i| i.to_string())
        ));
    }
    Ok((meta, rows))
}

/// The printed table and a one-line header.
pub fn format_report(rep: &Report) -> String {
    let mut o = format!(
        "suite {} (seed {}, {} of {} trials{})\n",
        rep.meta.suite,
        rep.meta.seed,
        rep.trials,
        rep.meta.total_trials,
        rep.meta
            .shard
            .as_ref()
            .map_or(String::new(), |s| format!(", shard {s}"))
    );
    o.push_str(&table(rep));
    o
}
