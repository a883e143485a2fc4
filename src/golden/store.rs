//! Golden directories: per world `<stem>.csv` (the trajectory thinned to
//! every 0.1 s plus the final row) and `<stem>.summary.json`, and one
//! `manifest.json` saying which dronesim, dynamics, tolerance and input
//! files (by hash) each reference was blessed from.

use super::compare::{self, thin, Tolerance};
use crate::error::InputError;
use crate::fingerprint::fnv1a;
use crate::scenario::{DynamicsModel, Scenario};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const MANIFEST: &str = "manifest.json";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub dronesim_version: String,
    /// By world file stem.
    pub worlds: BTreeMap<String, Entry>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The world file as given to `bless`.
    pub world_file: String,
    /// FNV-1a of the world file's text, hex.
    pub world_hash: String,
    pub dynamics: String,
    /// The tolerance in force when blessed (the one a check uses unless
    /// overridden).
    pub tolerance: Tolerance,
    pub vehicle_file: Option<String>,
    pub vehicle_hash: Option<String>,
}

/// Per-run choices (flags).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Overrides every world's tolerance.
    pub tolerance: Option<f64>,
    /// Bit identity (overrides `tolerance`).
    pub exact: bool,
    /// Worlds run in parallel (≥ 1).
    pub jobs: usize,
}

/// A world's result.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    Pass,
    /// Differs from its reference (exit 1).
    Fail(String),
    /// Cannot be checked: unreadable world, missing reference (exit 2).
    Error(String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct WorldResult {
    /// The world file's stem (the reference's name).
    pub name: String,
    pub world: PathBuf,
    /// Wall time of the run (s).
    pub seconds: f64,
    pub verdict: Verdict,
}

/// World arguments → world files: a directory stands for every `*.ron` in
/// it (sorted). Two worlds may not share a stem (their references would).
pub fn expand(args: &[PathBuf]) -> Result<Vec<PathBuf>, InputError> {
    let mut out = Vec::new();
    for a in args {
        if a.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(a)
                .map_err(|e| InputError::unreadable(a, &e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "ron") && p.is_file())
                .collect();
            found.sort();
            out.extend(found);
        } else {
            out.push(a.clone());
        }
    }
    if out.is_empty() {
        return Err(InputError::new("no world files given").hint("name world files or a directory of *.ron"));
    }
    let mut seen = BTreeMap::new();
    for p in &out {
        if let Some(prev) = seen.insert(stem(p), p.clone()) {
            return Err(InputError::new(format!(
                "{} and {} would share the reference `{}`",
                prev.display(),
                p.display(),
                stem(p)
            ))
            .hint("check them into separate golden directories"));
        }
    }
    Ok(out)
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
}

fn hex(x: u64) -> String {
    format!("{x:016x}")
}

fn file_hash(p: &Path) -> Option<String> {
    std::fs::read(p).ok().map(|b| hex(fnv1a(&b)))
}

/// The tolerance for a scenario: --exact, then --tolerance, then the world's
/// `golden.tolerance`, then the default for its dynamics.
pub fn tolerance_for(s: &Scenario, dynamics: &str, opts: &Options) -> Tolerance {
    if opts.exact {
        return Tolerance::exact();
    }
    let value = opts.tolerance.or(s.golden_tolerance);
    value.map_or_else(
        || Tolerance::default_for(dynamics),
        |value| Tolerance { value, exact: false },
    )
}

/// One world's run, as the reference files would hold it.
struct Recorded {
    scenario: Scenario,
    csv: String,
    summary: serde_json::Value,
    dynamics: String,
    seconds: f64,
}

fn record(world: &Path) -> Result<Recorded, String> {
    let scenario = Scenario::from_file(world).map_err(|e| e.to_string())?;
    scenario.check_fits_in_memory().map_err(|e| e.to_string())?;
    let start = std::time::Instant::now();
    let r = crate::simulate(&scenario);
    let seconds = start.elapsed().as_secs_f64();
    let summary = serde_json::to_value(&r.summary).map_err(|e| e.to_string())?;
    Ok(Recorded {
        csv: thin(&r.trajectory).to_csv(),
        dynamics: r.summary.dynamics.to_string(),
        scenario,
        summary,
        seconds,
    })
}

fn pool(jobs: usize) -> Result<rayon::ThreadPool, InputError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| InputError::new(format!("cannot start {jobs} worker threads: {e}")))
}

pub fn read_manifest(dir: &Path) -> Option<Manifest> {
    serde_json::from_str(&std::fs::read_to_string(dir.join(MANIFEST)).ok()?).ok()
}

/// Runs every world and writes its reference into `dir` (created), adding
/// to or replacing entries of the manifest. Returns the files written.
pub fn bless(worlds: &[PathBuf], dir: &Path, opts: &Options) -> Result<Vec<PathBuf>, InputError> {
    let runs: Vec<Result<Recorded, String>> =
        pool(opts.jobs)?.install(|| worlds.par_iter().map(|w| record(w)).collect());
    // Nothing is written unless every world ran.
    let mut recorded = Vec::new();
    for (w, r) in worlds.iter().zip(runs) {
        recorded.push((w, r.map_err(InputError::new)?));
    }
    let io = |p: &Path, e: std::io::Error| InputError::new(format!("cannot write {}: {e}", p.display()));
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut manifest = read_manifest(dir).unwrap_or(Manifest {
        dronesim_version: String::new(),
        worlds: BTreeMap::new(),
    });
    manifest.dronesim_version = env!("CARGO_PKG_VERSION").to_string();
    let mut written = Vec::new();
    for (w, r) in recorded {
        let name = stem(w);
        let csv_path = dir.join(format!("{name}.csv"));
        let json_path = dir.join(format!("{name}.summary.json"));
        let json = serde_json::to_string_pretty(&r.summary).map_err(|e| InputError::new(e.to_string()))? + "\n";
        crate::report::files::write_atomic(&csv_path, r.csv.as_bytes()).map_err(|e| io(&csv_path, e))?;
        crate::report::files::write_atomic(&json_path, json.as_bytes()).map_err(|e| io(&json_path, e))?;
        let vehicle = match &r.scenario.dynamics {
            DynamicsModel::Rigid { vehicle_path, .. } => Some(vehicle_path.clone()),
            DynamicsModel::Integrator => None,
        };
        manifest.worlds.insert(
            name,
            Entry {
                world_file: w.display().to_string(),
                world_hash: file_hash(w).unwrap_or_default(),
                tolerance: tolerance_for(&r.scenario, &r.dynamics, opts),
                dynamics: r.dynamics,
                vehicle_hash: vehicle.as_deref().and_then(file_hash),
                vehicle_file: vehicle.map(|p| p.display().to_string()),
            },
        );
        written.extend([csv_path, json_path]);
    }
    let m = dir.join(MANIFEST);
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| InputError::new(e.to_string()))? + "\n";
    crate::report::files::write_atomic(&m, text.as_bytes()).map_err(|e| io(&m, e))?;
    written.push(m);
    Ok(written)
}

/// Runs every world and compares it with its reference in `dir`.
pub fn check(worlds: &[PathBuf], dir: &Path, opts: &Options) -> Result<Vec<WorldResult>, InputError> {
    let manifest = read_manifest(dir);
    let results = pool(opts.jobs)?.install(|| {
        worlds
            .par_iter()
            .map(|w| check_one(w, dir, manifest.as_ref(), opts))
            .collect()
    });
    Ok(results)
}

fn check_one(world: &Path, dir: &Path, manifest: Option<&Manifest>, opts: &Options) -> WorldResult {
    let name = stem(world);
    let result = |seconds, verdict| WorldResult {
        name: name.clone(),
        world: world.to_path_buf(),
        seconds,
        verdict,
    };
    let bless_hint = format!(
        "bless it with `dronesim golden bless {} --dir {}`",
        world.display(),
        dir.display()
    );
    let csv_path = dir.join(format!("{name}.csv"));
    let json_path = dir.join(format!("{name}.summary.json"));
    let (Ok(want_csv), Ok(want_json)) = (std::fs::read_to_string(&csv_path), std::fs::read_to_string(&json_path))
    else {
        return result(
            0.0,
            Verdict::Error(format!("no reference for {name} in {}; {bless_hint}", dir.display())),
        );
    };
    let Ok(want_json) = serde_json::from_str::<serde_json::Value>(&want_json) else {
        return result(
            0.0,
            Verdict::Error(format!("{} is not JSON; {bless_hint}", json_path.display())),
        );
    };
    let r = match record(world) {
        Ok(r) => r,
        Err(e) => return result(0.0, Verdict::Error(e)),
    };
    let tol = tolerance_for(&r.scenario, &r.dynamics, opts);
    let entry = manifest.and_then(|m| m.worlds.get(&name));
    let mut problems = Vec::new();
    match entry {
        None => problems.push(format!(
            "{name} is not in {}; {bless_hint}",
            dir.join(MANIFEST).display()
        )),
        Some(e) => {
            if file_hash(world).as_deref() != Some(e.world_hash.as_str()) {
                problems.push(format!(
                    "{} was edited since it was blessed (hash {}, blessed {}); if the change is intended, {bless_hint}",
                    world.display(),
                    file_hash(world).unwrap_or_default(),
                    e.world_hash
                ));
            }
        }
    }
    match compare::trajectory(&r.csv, &want_csv, &tol) {
        Ok(Some(d)) => problems.push(d.to_string()),
        Ok(None) => {}
        Err(e) => return result(r.seconds, Verdict::Error(format!("{}: {e}", csv_path.display()))),
    }
    if problems.is_empty() {
        if let Some(d) = compare::summary("summary", &r.summary, &want_json, &tol) {
            problems.push(d);
        }
    }
    if !problems.is_empty() {
        // A physics change the world file does not show.
        if let Some(e) = entry {
            if let Some(v) = &e.vehicle_file {
                if file_hash(Path::new(v)) != e.vehicle_hash {
                    problems.push(format!("note: {v} changed since bless"));
                }
            }
        }
    }
    let verdict = if problems.is_empty() {
        Verdict::Pass
    } else {
        Verdict::Fail(problems.join("; "))
    };
    result(r.seconds, verdict)
}
