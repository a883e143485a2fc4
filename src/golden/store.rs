//! Golden directories: per world `<stem>.csv` (the trajectory thinned to
//! every 0.1 s plus the final row) and `<stem>.summary.json`, and one
//! `manifest.json` saying which dronesim, dynamics, tolerance and input
//! files (by hash) each reference was blessed from, and the schema (CSV
//! columns, summary fields) each reference must have.
//!
//! A golden directory has the guarantees of a run's outputs
//! (`report::output_set`): `bless` stages every reference and the manifest
//! and swaps the whole directory in at once (a signal or a full disk leaves
//! the old set intact), holds a lock so concurrent blesses into one
//! directory serialise, and refuses a directory holding files dronesim did
//! not write. Details: docs/outputs.md.

use super::compare::{self, thin, Tolerance};
use crate::error::InputError;
use crate::fingerprint::fnv1a;
use crate::scenario::{DynamicsModel, Scenario};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The manifest's file name in a golden directory.
pub const MANIFEST: &str = "manifest.json";

/// `manifest.json`: what was blessed, by which version, with which tolerances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The dronesim version that blessed the references.
    pub dronesim_version: String,
    /// By world file stem.
    pub worlds: BTreeMap<String, Entry>,
}

/// One blessed world in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The world file as given to `bless`.
    pub world_file: String,
    /// FNV-1a of the world file's text, hex.
    pub world_hash: String,
    /// `integrator` or `rigid`: picks the default tolerance.
    pub dynamics: String,
    /// The tolerance in force when blessed (the one a check uses unless
    /// overridden).
    pub tolerance: Tolerance,
    /// The vehicle file the world used (as written in the world), if any.
    pub vehicle_file: Option<String>,
    /// Its content hash at bless time (the vehicle-changed note compares by content).
    pub vehicle_hash: Option<String>,
    /// FNV-1a of the world's RON tokens (comments and whitespace outside
    /// strings dropped), hex: a comment-only edit keeps it. Absent in
    /// manifests from before it (then `world_hash` is compared).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world_tokens_hash: Option<String>,
    /// The reference CSV's columns; absent in older manifests.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<Vec<String>>,
    /// The reference summary's top-level fields; absent in older manifests.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary_fields: Option<Vec<String>>,
}

/// Top-level fields every reference summary has had since golden
/// directories exist: a summary without them was not written by dronesim.
const CORE_SUMMARY_FIELDS: &[&str] = &[
    "name",
    "dynamics",
    "robots",
    "outcome",
    "trajectory_hash",
    "gamma_final",
];

/// Per-run choices (flags).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Overrides every world's tolerance.
    pub tolerance: Option<f64>,
    /// Bit identity (overrides `tolerance`).
    pub exact: bool,
    /// Worlds run in parallel (≥ 1).
    pub jobs: usize,
    /// Bless a world whose run failed or whose `expect:` fails.
    pub allow_failing: bool,
}

/// A world's result.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Matches its reference within the tolerance.
    Pass,
    /// Differs from its reference (exit 1).
    Fail(String),
    /// Cannot be checked: unreadable world, missing reference (exit 2).
    Error(String),
}

/// One world's check: what was compared and the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldResult {
    /// The world file's stem (the reference's name).
    pub name: String,
    /// The world file checked.
    pub world: PathBuf,
    /// Wall time of the run (s).
    pub seconds: f64,
    /// Pass, fail (exit 1) or error (exit 2).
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
    crate::error::read_bounded(p, crate::error::MAX_INPUT_BYTES)
        .ok()
        .map(|b| hex(fnv1a(&b)))
}

/// The world's RON text without comments and with whitespace outside
/// strings dropped: what the parser sees, so a reformatting or a comment
/// does not count as an edit.
pub fn ron_tokens(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match crate::error::skip_comment_or_string(b, i) {
            Some(j) if b[i] == b'"' => {
                out.extend_from_slice(&b[i..j]);
                i = j;
            }
            Some(j) => {
                // A comment separates tokens like a space does.
                out.push(b' ');
                i = j;
            }
            None => {
                out.push(if b[i].is_ascii_whitespace() { b' ' } else { b[i] });
                i += 1;
            }
        }
    }
    // Spaces matter only between two word characters (`a b` vs `ab`).
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c == b'-' || c == b'+';
    let mut tokens = Vec::with_capacity(out.len());
    for (k, &c) in out.iter().enumerate() {
        if c == b' ' {
            let prev = tokens.last().copied();
            let next = out[k + 1..].iter().copied().find(|c| *c != b' ');
            if let (Some(p), Some(n)) = (prev, next) {
                if word(p) && word(n) && p != b' ' {
                    tokens.push(b' ');
                }
            }
        } else {
            tokens.push(c);
        }
    }
    String::from_utf8_lossy(&tokens).into_owned()
}

fn tokens_hash(p: &Path) -> Option<String> {
    crate::error::read_input(p)
        .ok()
        .map(|s| hex(fnv1a(ron_tokens(&s).as_bytes())))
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
    /// Why the run failed (its outcome, a failed expectation), if it did.
    failed: Option<String>,
}

fn record(world: &Path) -> Result<Recorded, String> {
    let scenario = Scenario::from_file(world).map_err(|e| e.to_string())?;
    scenario.check_fits_in_memory().map_err(|e| e.to_string())?;
    let start = std::time::Instant::now();
    let r = crate::simulate(&scenario);
    let seconds = start.elapsed().as_secs_f64();
    let summary = serde_json::to_value(&r.summary).map_err(|e| e.to_string())?;
    let failed = r.outcome.message().or_else(|| {
        r.summary
            .expectations
            .iter()
            .find(|v| !v.passed)
            .map(|v| format!("expectation `{}` failed: {}", v.name, v.detail))
    });
    Ok(Recorded {
        csv: thin(&r.trajectory).to_csv(),
        dynamics: r.summary.dynamics.to_string(),
        scenario,
        summary,
        seconds,
        failed,
    })
}

fn pool(jobs: usize) -> Result<rayon::ThreadPool, InputError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| InputError::new(format!("cannot start {jobs} worker threads: {e}")))
}

/// The manifest of `dir`: `Ok(None)` when there is none, an error saying
/// why when it cannot be read or is not a manifest.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, InputError> {
    let path = dir.join(MANIFEST);
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        _ => {}
    }
    let text = crate::error::read_data(&path)?;
    serde_json::from_str(&text).map(Some).map_err(|e| {
        InputError::new(format!(
            "{} is not a dronesim golden manifest: {}",
            path.display(),
            crate::error::excerpt(&e.to_string())
        ))
        .hint("restore it from version control, or bless every world again into a new --dir")
    })
}

/// The reference files a manifest names (what a bless may replace).
fn own_files(m: &Manifest) -> Vec<String> {
    let mut names = vec![MANIFEST.to_string()];
    for name in m.worlds.keys() {
        names.push(format!("{name}.csv"));
        names.push(format!("{name}.summary.json"));
    }
    names
}

/// Holds an exclusive lock on `dir`'s lock file (beside it, so the
/// directory swap does not move it) until dropped; blocks while another
/// bless holds it. The kernel releases it when the process dies.
struct DirLock {
    _file: std::fs::File,
}

fn lock(dir: &Path) -> Result<DirLock, InputError> {
    use std::os::fd::AsRawFd as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    let abs = std::path::absolute(dir).map_err(|e| InputError::new(e.to_string()))?;
    let parent = abs.parent().unwrap_or(Path::new("/"));
    std::fs::create_dir_all(parent).map_err(|e| InputError::new(format!("cannot create {}: {e}", parent.display())))?;
    let name = abs
        .file_name()
        .map_or_else(|| "golden".into(), |n| n.to_string_lossy().into_owned());
    let path = parent.join(format!(".{name}.dronesim-lock"));
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .custom_flags(libc::O_NOFOLLOW)
        .open(&path)
        .map_err(|e| {
            InputError::new(format!("cannot open the lock file {}: {e}", path.display()))
                .hint("bless into a directory whose parent you can write")
        })?;
    // SAFETY: flock on a file descriptor this process owns.
    if unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX) } != 0 {
        return Err(InputError::new(format!(
            "cannot lock {}: {}",
            path.display(),
            std::io::Error::last_os_error()
        )));
    }
    Ok(DirLock { _file: f })
}

/// Runs every world and writes its reference into `dir` (created), adding
/// to or replacing entries of the manifest. Every reference and the
/// manifest are staged and swapped in together, under a lock. Returns the
/// files written.
pub fn bless(worlds: &[PathBuf], dir: &Path, opts: &Options) -> Result<Vec<PathBuf>, InputError> {
    let runs: Vec<Result<Recorded, String>> =
        pool(opts.jobs)?.install(|| worlds.par_iter().map(|w| record(w)).collect());
    // Nothing is written unless every world ran (and passed, unless allowed).
    let mut recorded = Vec::new();
    for (w, r) in worlds.iter().zip(runs) {
        let r = r.map_err(InputError::new)?;
        if let (Some(why), false) = (&r.failed, opts.allow_failing) {
            return Err(InputError::new(format!(
                "{} fails, so it is not blessed: {why}",
                w.display()
            ))
            .hint("a reference of a failing run would pass `golden check`: fix the world, or pass --allow-failing to record it anyway"));
        }
        recorded.push((w, r));
    }
    let _lock = lock(dir)?;
    // Read under the lock: a bless that finished meanwhile is kept.
    let old = read_manifest(dir)?;
    let adopt = old.as_ref().map(own_files);
    let mut set = crate::report::output_set::OutputSet::begin_adopting(dir, adopt.as_deref()).map_err(|e| {
        InputError::new(format!("cannot write references to {}: {e}", dir.display()))
            .hint("give a golden directory that holds only dronesim's references (or a new one)")
    })?;
    let mut manifest = old.unwrap_or(Manifest {
        dronesim_version: String::new(),
        worlds: BTreeMap::new(),
    });
    manifest.dronesim_version = env!("CARGO_PKG_VERSION").to_string();
    let io = |p: String, e: std::io::Error| InputError::new(format!("cannot write {p} in {}: {e}", dir.display()));
    let fresh: Vec<String> = recorded.iter().map(|(w, _)| stem(w)).collect();
    // The references this bless keeps, carried into the new set.
    for name in manifest.worlds.keys().filter(|n| !fresh.contains(n)) {
        for file in [format!("{name}.csv"), format!("{name}.summary.json")] {
            let p = dir.join(&file);
            if let Ok(bytes) = crate::error::read_bounded(&p, crate::error::MAX_DATA_BYTES) {
                set.write(&file, &bytes).map_err(|e| io(file.clone(), e))?;
            }
        }
    }
    for (w, r) in recorded {
        let name = stem(w);
        let json = serde_json::to_string_pretty(&r.summary).map_err(|e| InputError::new(e.to_string()))? + "\n";
        let csv_name = format!("{name}.csv");
        let json_name = format!("{name}.summary.json");
        set.write(&csv_name, r.csv.as_bytes()).map_err(|e| io(csv_name, e))?;
        set.write(&json_name, json.as_bytes()).map_err(|e| io(json_name, e))?;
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
                world_tokens_hash: tokens_hash(w),
                columns: Some(header(&r.csv)),
                summary_fields: r.summary.as_object().map(|o| o.keys().cloned().collect()),
            },
        );
    }
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| InputError::new(e.to_string()))? + "\n";
    set.write(MANIFEST, text.as_bytes())
        .map_err(|e| io(MANIFEST.into(), e))?;
    set.commit().map_err(|e| io("the references".into(), e))
}

fn header(csv: &str) -> Vec<String> {
    csv.lines().next().unwrap_or("").split(',').map(String::from).collect()
}

/// Runs every world and compares it with its reference in `dir`. A
/// manifest that cannot be read is bad input (exit 2), before any run.
pub fn check(worlds: &[PathBuf], dir: &Path, opts: &Options) -> Result<Vec<WorldResult>, InputError> {
    let manifest = read_manifest(dir)?;
    let results = pool(opts.jobs)?.install(|| {
        worlds
            .par_iter()
            .map(|w| check_one(w, dir, manifest.as_ref(), opts))
            .collect()
    });
    Ok(results)
}

/// Why a reference does not have the schema its manifest entry (or, for
/// an older manifest, the run and every dronesim summary) says it has.
fn schema_problem(
    entry: Option<&Entry>,
    run_csv: &str,
    want_csv: &str,
    want_json: &serde_json::Value,
) -> Option<String> {
    let got = header(want_csv);
    let columns = entry.and_then(|e| e.columns.clone()).unwrap_or_else(|| header(run_csv));
    if got != columns {
        return Some(format!(
            "its columns are {}, but the manifest (or this run) has {}",
            crate::error::excerpt(&got.join(",")),
            crate::error::excerpt(&columns.join(","))
        ));
    }
    let Some(obj) = want_json.as_object() else {
        return Some("its summary is not a JSON object".into());
    };
    let fields: Vec<String> = entry
        .and_then(|e| e.summary_fields.clone())
        .unwrap_or_else(|| CORE_SUMMARY_FIELDS.iter().map(|s| s.to_string()).collect());
    fields
        .iter()
        .find(|f| !obj.contains_key(f.as_str()))
        .map(|f| format!("its summary lacks the field `{f}`"))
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
    let missing = |p: &Path| std::fs::symlink_metadata(p).is_err();
    if missing(&csv_path) || missing(&json_path) {
        return result(
            0.0,
            Verdict::Error(format!("no reference for {name} in {}; {bless_hint}", dir.display())),
        );
    }
    let (want_csv, want_json) = match (crate::error::read_data(&csv_path), crate::error::read_data(&json_path)) {
        (Ok(c), Ok(j)) => (c, j),
        (Err(e), _) | (_, Err(e)) => return result(0.0, Verdict::Error(e.message)),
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
    let entry = manifest.and_then(|m| m.worlds.get(&name));
    let Some(e) = entry else {
        return result(
            r.seconds,
            Verdict::Error(format!(
                "{name} is not in {}; {bless_hint}",
                dir.join(MANIFEST).display()
            )),
        );
    };
    if let Some(why) = schema_problem(entry, &r.csv, &want_csv, &want_json) {
        return result(
            r.seconds,
            Verdict::Error(format!(
                "the reference {} was altered or is not dronesim's: {why}; restore it from version control or {bless_hint}",
                csv_path.display()
            )),
        );
    }
    let tol = tolerance_for(&r.scenario, &r.dynamics, opts);
    let mut problems = Vec::new();
    let (now, then) = match &e.world_tokens_hash {
        Some(h) => (tokens_hash(world), h.clone()),
        None => (file_hash(world), e.world_hash.clone()),
    };
    if now.as_deref() != Some(then.as_str()) {
        problems.push(format!(
            "{} was edited since it was blessed (hash of its RON tokens {}, blessed {}; comments and whitespace do not count); if the change is intended, {bless_hint}",
            world.display(),
            now.unwrap_or_default(),
            then
        ));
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
        // A physics change the world file does not show: the vehicle this
        // run loaded (found from the world, wherever the check runs), by
        // content.
        if let (DynamicsModel::Rigid { vehicle_path, .. }, Some(blessed)) = (&r.scenario.dynamics, &e.vehicle_hash) {
            if file_hash(vehicle_path).as_ref() != Some(blessed) {
                problems.push(format!("note: {} changed since bless", vehicle_path.display()));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> Options {
        Options {
            tolerance: None,
            exact: false,
            jobs: 1,
            allow_failing: false,
        }
    }

    /// A directory argument stands for the `*.ron` files in it, sorted:
    /// not its other files, not a subdirectory whose name ends in `.ron`.
    #[test]
    fn a_directory_stands_for_its_ron_files_only() {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path();
        for f in ["b.ron", "a.ron", "notes.txt", "ron", "c.ron.bak"] {
            std::fs::write(d.join(f), "()").unwrap();
        }
        std::fs::create_dir(d.join("sub.ron")).unwrap();
        let got = expand(&[d.to_path_buf()]).unwrap();
        assert_eq!(got, vec![d.join("a.ron"), d.join("b.ron")]);
    }

    /// `ron_tokens` keeps a space exactly where dropping it would join two
    /// word characters (ASCII letters and digits, `_`, `.`, `-`, `+`: the
    /// ones RON identifiers and numbers are made of), turns runs of
    /// whitespace and comments into that one space, and drops every other
    /// space (the doc's `a b` vs `ab`).
    #[test]
    fn a_space_survives_only_between_two_word_characters() {
        for (src, want) in [
            ("a b", "a b"),
            ("1 2", "1 2"),
            ("Z 9", "Z 9"),
            ("_ x", "_ x"),
            ("x _", "x _"),
            (". x", ". x"),
            ("x .", "x ."),
            ("- x", "- x"),
            ("x -", "x -"),
            ("+ x", "+ x"),
            ("x +", "x +"),
            ("a\t\n  b", "a b"),
            ("a /* c */ b", "a b"),
            ("a // c\n b", "a b"),
            ("a ( b", "a(b"),
            (" ( a ) ", "(a)"),
            ("k :  v ,", "k:v,"),
            ("x: \"ab\" ,", "x:\"ab\","),
        ] {
            assert_eq!(ron_tokens(src), want, "{src:?}");
        }
    }

    /// `--dir` naming a regular file: its manifest cannot be looked at
    /// (ENOTDIR), which is an error, not "there is no manifest" (that is
    /// only for a directory without one).
    #[test]
    fn a_manifest_that_cannot_be_looked_at_is_an_error_not_absent() {
        let tmp = tempfile::tempdir().unwrap();
        assert_eq!(read_manifest(tmp.path()).unwrap(), None);
        let file = tmp.path().join("golden");
        std::fs::write(&file, "not a directory").unwrap();
        let e = read_manifest(&file).expect_err("a file is not a golden directory");
        assert!(e.to_string().contains("golden"), "{e}");
    }

    /// The file layout: a manifest owns itself and, per world, `<stem>.csv`
    /// and `<stem>.summary.json` (what a bless may replace).
    #[test]
    fn a_manifest_owns_itself_and_two_references_per_world() {
        let entry = Entry {
            world_file: "w.ron".into(),
            world_hash: "0".into(),
            dynamics: "integrator".into(),
            tolerance: Tolerance {
                value: 1e-9,
                exact: false,
            },
            vehicle_file: None,
            vehicle_hash: None,
            world_tokens_hash: None,
            columns: None,
            summary_fields: None,
        };
        let m = Manifest {
            dronesim_version: "0".into(),
            worlds: [("b".to_string(), entry.clone()), ("a".to_string(), entry)].into(),
        };
        assert_eq!(
            own_files(&m),
            ["manifest.json", "a.csv", "a.summary.json", "b.csv", "b.summary.json"]
        );
    }

    /// A reference is its CSV and its summary: either one missing is "no
    /// reference" with the bless command to make it (exit 2), before any run.
    #[test]
    fn half_a_reference_is_no_reference() {
        for present in ["w.csv", "w.summary.json"] {
            let tmp = tempfile::tempdir().unwrap();
            std::fs::write(tmp.path().join(present), "{}\n").unwrap();
            let world = tmp.path().join("w.ron");
            let r = check(std::slice::from_ref(&world), tmp.path(), &opts()).unwrap();
            match &r[0].verdict {
                Verdict::Error(m) => assert!(
                    m.contains("no reference for w") && m.contains("dronesim golden bless"),
                    "{present}: {m}"
                ),
                v => panic!("{present}: {v:?}"),
            }
        }
    }
}
