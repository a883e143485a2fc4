//! Fuzzing on stable Rust (proptest): mutated world, vehicle and suite
//! files never make parsing or validation panic, and a valid world flown for
//! a few steps never panics and reports non-finite numbers only as
//! `outcome: non_finite`. Bounded for `cargo test` (PROPTEST_CASES, default
//! 64 per property); docs/outputs-reference.md says how to run it for an hour. Minimised
//! reproducers of anything found go into `tests/fuzz_regressions/`, which
//! the last test replays.

use crate::common::repo;
use proptest::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

fn shipped() -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for dir in ["worlds", "vehicles", "benches/suites"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(repo().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .collect();
        files.sort();
        out.extend(files.into_iter().map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        }));
    }
    out
}

/// Loads text as whatever kind of file `path` is; on a valid world also
/// flies it for 20 steps and renders its replay page and figures. Panics
/// are what the property forbids.
fn exercise(path: &Path, text: &str) {
    let dir = path
        .parent()
        .unwrap()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .to_string();
    match dir.as_str() {
        "vehicles" => {
            let _ = dronesim::vehicle::params::parse_vehicle(path, text);
        }
        "suites" => {
            let _ = dronesim::bench::suite::Suite::from_source(path, text);
        }
        _ => {
            if let Ok(s) = dronesim::scenario::Scenario::from_source(path, text) {
                let dt = s.dt;
                if let Ok(short) = s.with_duration(20.0 * dt) {
                    let r = dronesim::simulate_into(&short, dronesim::record::Recorder::keep_all_with_view());
                    // The replay page and the figures take whatever a valid world gives.
                    if let Some(page) = dronesim::report::replay::render(&r) {
                        assert!(page.len() <= 3_000_000, "{} bytes", page.len());
                    }
                    let _ = dronesim::report::figures::render(&r.summary.name, &r.trajectory, &r.scene);
                    // The world's own name may say "NaN" or "inf": look at
                    // what dronesim wrote, not at what the user named it.
                    let name = serde_json::to_string(&r.summary.name).unwrap();
                    let json = serde_json::to_string(&r.summary).unwrap().replace(&name, "\"<name>\"");
                    if r.summary.outcome != "non_finite" {
                        assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
                    }
                }
            }
        }
    }
}

fn mutate(text: &str, ops: &[(u8, usize, u8)]) -> String {
    let mut b = text.as_bytes().to_vec();
    for &(op, at, byte) in ops {
        if b.is_empty() {
            b.push(byte);
            continue;
        }
        let i = at % b.len();
        match op % 4 {
            0 => b[i] = byte,
            1 => b.insert(i, byte),
            2 => {
                b.remove(i);
            }
            // Splice a token that RON and our validation care about.
            _ => {
                let tokens: [&[u8]; 10] = [
                    b"-",
                    b"1e308",
                    b"NaN",
                    b"inf",
                    b"0",
                    b"(",
                    b")",
                    b"/*",
                    b"\xc3\xa9",
                    b"-1e-320",
                ];
                let t = tokens[byte as usize % tokens.len()];
                b.splice(i..i, t.iter().copied());
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn fuzz_mutated_inputs_never_panic(file in 0usize..64, ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..8)) {
        let files = shipped();
        let (path, text) = &files[file % files.len()];
        let mutated = mutate(text, &ops);
        let r = catch_unwind(AssertUnwindSafe(|| exercise(path, &mutated)));
        prop_assert!(r.is_ok(), "panic on a mutation of {}:\n{mutated}", path.display());
    }

    /// Structured values in every numeric field of a world: zero, negative,
    /// huge, tiny, NaN-like text.
    #[test]
    fn fuzz_world_values_never_panic(
        gain in prop_oneof![Just(0.0f64), Just(-1.0), Just(1e308), Just(1e-300), 0.01f64..50.0],
        rate in prop_oneof![Just(0.0f64), Just(1e12), 1.0f64..2000.0],
        dt in prop_oneof![Just(1e-12f64), Just(1.0), 1e-4f64..0.05],
        radius in prop_oneof![Just(0.0f64), Just(-0.5), Just(1e300), 0.01f64..10.0],
        count in prop_oneof![Just(0usize), Just(1), 2usize..40, Just(100_001)],
        noise in prop_oneof![Just(0.0f64), Just(1e6), 0.0f64..0.1],
    ) {
        let text = format!(
            "(name: \"f\", duration: 0.05, dt: {dt:e}, control_rate: {rate:e}, controller: (gain: {gain:e}),
              sensing: (noise_std: {noise:e}), robot_radius: 0.05, avoidance: GainModulation(sidestep: 1.0),
              formation: Ring(radius: {radius:e}, count: {count}), target: Static((0.0, 0.0, 0.0)),
              robots: Random(count: {count}, seed: 3, center: (0.0, 0.0, 0.0), half_extent: (1.0, 1.0, 1.0)))"
        );
        let path = repo().join("worlds/fuzz.ron");
        let r = catch_unwind(AssertUnwindSafe(|| exercise(&path, &text)));
        prop_assert!(r.is_ok(), "panic on:\n{text}");
    }
}

/// Every reproducer committed under tests/fuzz_regressions/ (kind/name.ron,
/// kind = worlds, vehicles or suites) loads without a panic.
#[test]
fn fuzz_regressions_replay() {
    let root = repo().join("tests/fuzz_regressions");
    let mut n = 0;
    for kind in ["worlds", "vehicles", "suites"] {
        let Ok(rd) = std::fs::read_dir(root.join(kind)) else {
            continue;
        };
        for e in rd {
            let p = e.unwrap().path();
            let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).into_owned();
            assert!(
                catch_unwind(AssertUnwindSafe(|| exercise(&p, &text))).is_ok(),
                "{}",
                p.display()
            );
            n += 1;
        }
    }
    assert!(n > 0, "no reproducers found under {}", root.display());
}
