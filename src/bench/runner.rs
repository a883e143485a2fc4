//! Running a suite (in parallel, optionally one shard of it) and merging
//! shard outputs.

use super::report::{
    aggregate, parse_trials_csv, summary_csv, summary_json, table, trials_csv, CellLayout, Meta, Report,
};
use super::study_figures;
use super::suite::Suite;
use super::trial::{enumerate, run_trial, TrialRow};
use crate::error::InputError;
use crate::report::output_set::OutputSet;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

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
    let (d, s) = (suite.dynamics.len(), suite.strategies.len());
    let cell_of = |spec: &super::trial::TrialSpec| (spec.family * d + spec.dynamics) * s + spec.strategy;
    let mut cell_total = vec![0usize; suite.families.len() * d * s];
    for spec in &mine {
        cell_total[cell_of(spec)] += 1;
    }
    let progress = Progress::new(cell_total);
    let lines = opts.progress && !std::io::stderr().is_terminal();
    let rows: Vec<TrialRow> = std::thread::scope(|scope| {
        if lines {
            scope.spawn(|| progress.report_lines(opts.jobs, progress_interval()));
        }
        let rows: Result<Vec<TrialRow>, InputError> = pool.install(|| {
            mine.par_iter()
                .map(|spec| {
                    let row = run_trial(suite, spec, seed);
                    bar.inc(1);
                    progress.done(cell_of(spec));
                    row
                })
                .collect::<Result<_, _>>()
        });
        progress.finish();
        rows
    })?;
    bar.finish_and_clear();
    let mut cell_layout = Vec::new();
    for f in &suite.families {
        for (d, dynm) in suite.dynamics.iter().enumerate() {
            for st in &suite.strategies {
                cell_layout.push(CellLayout {
                    family: f.name.clone(),
                    dynamics: dynm.label.to_string(),
                    strategy: st.label.clone(),
                    trials: super::trial::cell_trials(suite, d, opts.trials),
                });
            }
        }
    }
    let meta = Meta {
        suite: suite.name.clone(),
        suite_hash: format!("{:016x}", suite.source_hash),
        seed,
        total_trials: total,
        shard: opts.shard.map(|s| s.to_string()),
        cell_layout: Some(cell_layout),
    };
    Ok((meta, rows))
}

/// Seconds between progress lines when stderr is not a terminal (5;
/// `DRONESIM_PROGRESS_SECS` changes it).
fn progress_interval() -> std::time::Duration {
    let secs = std::env::var("DRONESIM_PROGRESS_SECS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0)
        .unwrap_or(5.0);
    std::time::Duration::from_secs_f64(secs.min(3600.0))
}

/// Trials and cells done, shared by the workers and the line printer.
struct Progress {
    cell_total: Vec<usize>,
    cell_done: Vec<AtomicUsize>,
    done: AtomicUsize,
    cells_done: AtomicUsize,
    finished: std::sync::Mutex<bool>,
    wake: std::sync::Condvar,
}

impl Progress {
    fn new(cell_total: Vec<usize>) -> Self {
        Self {
            cell_done: cell_total.iter().map(|_| AtomicUsize::new(0)).collect(),
            cell_total,
            done: AtomicUsize::new(0),
            cells_done: AtomicUsize::new(0),
            finished: std::sync::Mutex::new(false),
            wake: std::sync::Condvar::new(),
        }
    }

    fn done(&self, cell: usize) {
        self.done.fetch_add(1, Ordering::Relaxed);
        if self.cell_done[cell].fetch_add(1, Ordering::Relaxed) + 1 == self.cell_total[cell] {
            self.cells_done.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn finish(&self) {
        if let Ok(mut f) = self.finished.lock() {
            *f = true;
        }
        self.wake.notify_all();
    }

    /// One line now, then one every `every` until finished (for logs and
    /// CI, where a bar would not show).
    fn report_lines(&self, jobs: usize, every: std::time::Duration) {
        let start = std::time::Instant::now();
        let total: usize = self.cell_total.iter().sum();
        let cells = self.cell_total.iter().filter(|n| **n > 0).count();
        eprintln!(
            "bench: {total} trials in {cells} cells on {jobs} worker thread{}; a progress line every {} s",
            if jobs == 1 { "" } else { "s" },
            crate::error::compact(every.as_secs_f64())
        );
        let Ok(mut finished) = self.finished.lock() else { return };
        loop {
            let Ok((f, _)) = self.wake.wait_timeout(finished, every) else {
                return;
            };
            finished = f;
            // A last line when the trials are done, so every log ends with
            // the totals however short the run.
            let last = *finished;
            let done = self.done.load(Ordering::Relaxed);
            let secs = start.elapsed().as_secs_f64();
            let rate = done as f64 / secs.max(1e-9);
            let eta = if done > 0 {
                format!("ETA {}", clock((total - done) as f64 / rate))
            } else {
                "ETA unknown (no trial finished yet)".into()
            };
            eprintln!(
                "bench: {done}/{total} trials, {}/{cells} cells done, {rate:.1} trials/s, {} elapsed, {eta}",
                self.cells_done.load(Ordering::Relaxed),
                clock(secs)
            );
            if last {
                return;
            }
        }
    }
}

/// Seconds as `1h02m03s`, `2m05s` or `7s`.
fn clock(secs: f64) -> String {
    let s = secs.round().max(0.0) as u64;
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, x) => format!("{x}s"),
        (0, m, x) => format!("{m}m{x:02}s"),
        (h, m, x) => format!("{h}h{m:02}m{x:02}s"),
    }
}

/// Writes `trials.csv`, `summary.csv` and `summary.json` into `dir`.
pub fn write_outputs(dir: &Path, meta: Meta, rows: &[TrialRow]) -> std::io::Result<(Report, Vec<PathBuf>)> {
    write_set(OutputSet::begin(dir)?, meta, rows)
}

/// Writes `trials.csv`, `summary.csv`, `summary.json` and the figures
/// (`summary.svg`: the table as a figure; `outcomes.svg`; `rates.svg` when
/// a cell has a theory rate) as one set (see `report::output_set`).
pub fn write_set(mut set: OutputSet, meta: Meta, rows: &[TrialRow]) -> std::io::Result<(Report, Vec<PathBuf>)> {
    let rep = aggregate(meta, rows);
    let figure = super::figure::render(&rep, rows).map_err(std::io::Error::other)?;
    for (name, text) in [
        ("trials.csv", trials_csv(rows)),
        ("summary.csv", summary_csv(&rep)),
        ("summary.json", summary_json(&rep)),
        ("summary.svg", figure),
    ] {
        set.write(name, text.as_bytes())?;
    }
    let title = rep.meta.suite.clone();
    let fig_err = |e: String| std::io::Error::other(e);
    set.write(
        "outcomes.svg",
        study_figures::outcomes(&title, rows).map_err(fig_err)?.as_bytes(),
    )?;
    if let Some(svg) = study_figures::rates(&title, &rep).map_err(fig_err)? {
        set.write("rates.svg", svg.as_bytes())?;
    }
    Ok((rep, set.commit()?))
}

/// (family, dynamics, strategy, k) of every trial index, from the layout.
fn expected_trials(layout: &[CellLayout]) -> Vec<(&CellLayout, usize)> {
    layout.iter().flat_map(|c| (0..c.trials).map(move |k| (c, k))).collect()
}

/// Checks one shard's rows against what its index says the trial is.
fn verify_rows(
    dir: &Path,
    shard: Option<&str>,
    layout: &[CellLayout],
    total: usize,
    rows: &[TrialRow],
) -> Result<(), String> {
    let expected = expected_trials(layout);
    if expected.len() != total {
        return Err(format!(
            "{}: its summary.json lists cells of {} trials but says {total}",
            dir.display(),
            expected.len()
        ));
    }
    let residue = match shard {
        Some(s) => Some(
            s.parse::<Shard>()
                .map_err(|e| format!("{}: summary.json shard {s:?}: {e}", dir.display()))?,
        ),
        None => None,
    };
    for (line, r) in rows.iter().enumerate() {
        let at = format!(
            "{} row {} (index {})",
            dir.join("trials.csv").display(),
            line + 2,
            r.index
        );
        let Some((cell, k)) = expected.get(r.index) else {
            return Err(format!("{at}: the suite has only {total} trials"));
        };
        if let Some(sh) = residue {
            if r.index % sh.m != sh.k {
                return Err(format!("{at}: not a trial of shard {sh}"));
            }
        }
        if (r.family.as_str(), r.dynamics.as_str(), r.strategy.as_str(), r.k)
            != (cell.family.as_str(), cell.dynamics.as_str(), cell.strategy.as_str(), *k)
        {
            return Err(format!(
                "{at}: is {}/{}/{} #{}, but the suite's trial {} is {}/{}/{} #{k}",
                r.family, r.dynamics, r.strategy, r.k, r.index, cell.family, cell.dynamics, cell.strategy
            ));
        }
    }
    Ok(())
}

/// Reads shard outputs and combines them: same suite, seed and size; every
/// row the trial its index says (cells, labels, shard residue); no trial
/// twice, none missing.
pub fn merge(dirs: &[PathBuf]) -> Result<(Meta, Vec<TrialRow>), String> {
    let mut meta: Option<Meta> = None;
    let mut rows: Vec<TrialRow> = Vec::new();
    for d in dirs {
        let read = |name: &str| crate::error::read_data(&d.join(name)).map_err(|e| e.message);
        let m: Meta = serde_json::from_str(&read("summary.json")?)
            .map_err(|e| format!("{}: not a bench summary.json: {e}", d.join("summary.json").display()))?;
        let shard = m.shard.clone();
        let m = Meta { shard: None, ..m };
        let layout = m.cell_layout.clone();
        let total = m.total_trials;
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
        let mine =
            parse_trials_csv(&read("trials.csv")?).map_err(|e| format!("{}: {e}", d.join("trials.csv").display()))?;
        if let Some(layout) = &layout {
            verify_rows(d, shard.as_deref(), layout, total, &mine)?;
        }
        rows.extend(mine);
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

#[cfg(test)]
mod tests {
    use super::clock;

    #[test]
    fn clock_reads_like_a_duration() {
        assert_eq!(clock(7.4), "7s");
        assert_eq!(clock(125.0), "2m05s");
        assert_eq!(clock(3723.0), "1h02m03s");
    }
}
