//! Issue 29: a signal during the output-set commit. The binary is paused
//! inside `OutputSet::commit` by its test-only hook
//! (`DRONESIM_TEST_PAUSE_IN_COMMIT=STAGE`, docs/testing.md) and signalled
//! there; what docs/outputs-reference.md promises is then checked on the
//! directory byte for byte: a reader finds the complete previous set (a
//! signal before the swap began) or the complete new one (a signal once the
//! swap began: it waits for the swap), never a mix or a half set; no staging
//! directory is left (SIGKILL's is removed by the next run); the exit code is
//! 130 for SIGINT and 143 for SIGTERM; and the next run works.
//!
//! The stages, in the commit's order: `staged` (every file and the marker
//! written, the staging list not yet held), `locked` (held, nothing swapped),
//! `swapped` (the new set is the target, the previous one still in the
//! staging path), `cleaned` (the previous one removed, the list still held).

use crate::common::wait_timed;
use std::collections::BTreeMap;
use std::io::BufRead as _;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const WORLD: &str = "(name: \"w\", duration: 1.0, formation: Tetrahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
  robots: Random(count: 4, seed: 1, center: (0.0, 0.0, 0.0), half_extent: (1.0, 1.0, 1.0)))";

/// An output set: every file's name and bytes.
type Set = BTreeMap<String, Vec<u8>>;

/// Every file of `dir` with its bytes (an absent directory: `None`).
fn snapshot(dir: &Path) -> Option<Set> {
    let rd = std::fs::read_dir(dir).ok()?;
    Some(
        rd.map(|e| {
            let e = e.unwrap();
            assert!(e.file_type().unwrap().is_file(), "{}: not a file", e.path().display());
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect(),
    )
}

/// Asserts that `got` (a [`snapshot`]) is the set `expected` byte for byte,
/// naming the first file that differs (not printing the sets' bytes).
fn assert_set(got: Option<Set>, expected: &Set, what: &str) {
    let got = got.unwrap_or_else(|| panic!("{what}: no directory"));
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>(),
        "{what}: not the same files"
    );
    for (name, bytes) in expected {
        assert!(
            got[name] == *bytes,
            "{what}: {name} differs ({} bytes, expected {})",
            got[name].len(),
            bytes.len()
        );
    }
}

/// The world file (written into `dir`) and the sets of a 1 s and a 2 s run
/// of it into `dir/old` and `dir/new`, written without interruption (runs
/// are deterministic).
fn world_and_sets(dir: &Path) -> (std::path::PathBuf, Set, Set) {
    let world = dir.join("w.ron");
    std::fs::write(&world, WORLD).unwrap();
    run(&world, &dir.join("old"), "1");
    run(&world, &dir.join("new"), "2");
    (
        world,
        snapshot(&dir.join("old")).unwrap(),
        snapshot(&dir.join("new")).unwrap(),
    )
}

/// The entries of `dir` (the output directory and anything left beside it).
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn spawn(world: &Path, out: &Path, duration: &str, pause: Option<&str>) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dronesim"));
    c.arg(world)
        .args(["--out", out.to_str().unwrap(), "--quiet", "--duration", duration])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .env_remove("DRONESIM_TEST_PAUSE_IN_COMMIT");
    if let Some(stage) = pause {
        c.env("DRONESIM_TEST_PAUSE_IN_COMMIT", stage);
    }
    c.spawn().unwrap()
}

/// A run from start to end (it must succeed).
fn run(world: &Path, out: &Path, duration: &str) {
    let o = wait_timed(spawn(world, out, duration, None), 300, "dronesim");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Spawns a run paused at `stage`, waits (at most 120 s) until it says so,
/// sends `sig` and returns its exit status (waited for at most 60 s) and
/// its stderr.
fn interrupted(world: &Path, out: &Path, stage: &str, sig: i32) -> (Option<i32>, String) {
    let mut child = spawn(world, out, "2", Some(stage));
    let err = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for line in std::io::BufReader::new(err).lines() {
            let line = line.unwrap_or_default();
            if line.starts_with("dronesim: test pause in commit at ") {
                let _ = tx.send(line.clone());
            }
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    match rx.recv_timeout(Duration::from_secs(120)) {
        Ok(line) => assert_eq!(line, format!("dronesim: test pause in commit at {stage}")),
        Err(e) => {
            let _ = child.kill();
            let o = wait_timed(child, 60, "dronesim never paused");
            panic!("{stage}: no pause line ({e}); status {:?}", o.status);
        }
    }
    // SAFETY: signalling our own child process.
    unsafe { libc::kill(child.id() as i32, sig) };
    let o = wait_timed(child, 60, "dronesim after the signal");
    (o.status.code(), reader.join().unwrap())
}

/// SIGINT and SIGTERM at each stage of a commit over a previous set: the
/// previous set whole before the swap began, the new one whole after, no
/// staging directory, exit 130/143, and the next run replaces it normally.
/// Caught mutations: the commit swapping without holding the staging list
/// (the handler removes the staging directory under it: `locked` finds the
/// previous set, or half a set); the commit not ending with 130/143 after a
/// signal that waited for it (`cleaned` exits 0 with the handler blocked).
#[test]
fn issue_29_a_signal_during_the_commit_leaves_one_whole_set() {
    let dir = tempfile::tempdir().unwrap();
    let (world, old, new) = world_and_sets(dir.path());
    assert_ne!(old.get("summary.json"), new.get("summary.json"));
    assert!(old.contains_key(".dronesim-output") && new.contains_key("trajectory.csv"));
    for stage in ["staged", "locked", "swapped", "cleaned"] {
        for (sig, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
            let place = tempfile::tempdir().unwrap();
            let out = place.path().join("o");
            run(&world, &out, "1");
            let (status, stderr) = interrupted(&world, &out, stage, sig);
            let what = format!("{stage}, signal {sig}");
            assert_eq!(status, Some(code), "{what}: exit code; stderr:\n{stderr}");
            let (expected, which) = if stage == "staged" {
                (&old, "previous")
            } else {
                (&new, "new")
            };
            assert_set(snapshot(&out), expected, &format!("{what}: the {which} set"));
            assert_eq!(entries(place.path()), ["o"], "{what}: left beside the output");
            // The next run works and replaces it whole.
            run(&world, &out, "1");
            assert_set(snapshot(&out), &old, &format!("{what}: the next run's set"));
            assert_eq!(entries(place.path()), ["o"], "{what}: left after the next run");
        }
    }
}

/// Without a previous set (the commit renames the staging directory into
/// place): a signal before the swap leaves nothing, one after it the new set
/// whole; exit 130/143 and nothing staged left either way.
#[test]
fn issue_29_a_signal_during_the_first_commit_leaves_nothing_or_the_whole_set() {
    let dir = tempfile::tempdir().unwrap();
    let (world, _, new) = world_and_sets(dir.path());
    for (stage, whole) in [("staged", false), ("locked", true), ("cleaned", true)] {
        for (sig, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
            let place = tempfile::tempdir().unwrap();
            let out = place.path().join("o");
            let (status, stderr) = interrupted(&world, &out, stage, sig);
            let what = format!("first commit, {stage}, signal {sig}");
            assert_eq!(status, Some(code), "{what}: exit code; stderr:\n{stderr}");
            if whole {
                assert_set(snapshot(&out), &new, &format!("{what}: not the whole new set"));
                assert_eq!(entries(place.path()), ["o"], "{what}: left beside the output");
            } else {
                assert!(entries(place.path()).is_empty(), "{what}: {:?}", entries(place.path()));
            }
        }
    }
}

/// SIGKILL gives no chance to clean up: killed after the swap, the target
/// is the new set whole and the previous one is left in the staging path
/// (never in the target); killed before it, the previous set stays and the
/// new one is left staged. The next run into the same place removes what
/// was left and works.
#[test]
fn issue_29_a_kill_during_the_commit_is_cleaned_by_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let (world, old, new) = world_and_sets(dir.path());
    for (stage, in_target, staged) in [("staged", &old, &new), ("swapped", &new, &old)] {
        let place = tempfile::tempdir().unwrap();
        let out = place.path().join("o");
        run(&world, &out, "1");
        let (status, _) = interrupted(&world, &out, stage, libc::SIGKILL);
        assert_eq!(status, None, "{stage}: killed");
        assert_set(snapshot(&out), in_target, &format!("{stage}: the target"));
        let left: Vec<String> = entries(place.path()).into_iter().filter(|e| e != "o").collect();
        assert_eq!(left.len(), 1, "{stage}: {left:?}");
        assert!(left[0].starts_with(".o.staging-"), "{stage}: {left:?}");
        assert_set(
            snapshot(&place.path().join(&left[0])),
            staged,
            &format!("{stage}: the staging directory"),
        );
        run(&world, &out, "1");
        assert_set(snapshot(&out), &old, &format!("{stage}: the next run's set"));
        assert_eq!(entries(place.path()), ["o"], "{stage}: left after the next run");
    }
}
