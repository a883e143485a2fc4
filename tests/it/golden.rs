//! Golden trajectories: every world in `worlds/` is run and compared with
//! its reference in `tests/golden/` (states every 0.1 s plus the final
//! state, and the summary).
//!
//! Tolerances (absolute on positions in m, relative on γ and other
//! summary numbers): Integrator 1e-9 — our own arithmetic only, any real
//! change shows; Rigid 1e-6 — rapier's contact-free flight is bit-exact on
//! one binary, the slack covers other compilers/CPUs without hiding a real
//! change (a controller or vehicle change moves states by ≫ 1e-6).
//!
//! Regenerate on purpose with `DRONESIM_BLESS=1 cargo test --release golden`
//! and say why in the commit.

use crate::common::*;
use dronesim::record::Trajectory;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Reference rows are kept every this many seconds.
const GOLDEN_EVERY: f64 = 0.1;

struct Tolerance {
    position: f64,
    relative: f64,
}

fn tolerance(dynamics: &str) -> Tolerance {
    match dynamics {
        "integrator" => Tolerance {
            position: 1e-9,
            relative: 1e-9,
        },
        _ => Tolerance {
            position: 1e-6,
            relative: 1e-6,
        },
    }
}

fn golden_dir() -> PathBuf {
    repo().join("tests/golden")
}

/// Rows at multiples of 0.1 s plus the last row, as the CSV contract.
fn compact(t: &Trajectory) -> Trajectory {
    let last = t.rows.len().saturating_sub(1);
    let rows = t
        .rows
        .iter()
        .enumerate()
        .filter(|(i, r)| *i == last || ((r.t / GOLDEN_EVERY) - (r.t / GOLDEN_EVERY).round()).abs() < 1e-6)
        .map(|(_, r)| r.clone())
        .collect();
    Trajectory { rows }
}

fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<Option<f64>>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("").split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| {
                    if c.is_empty() {
                        None
                    } else {
                        Some(c.parse().expect("number"))
                    }
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// First difference between two trajectories, as a readable message.
fn first_divergence(name: &str, got: &str, want: &str, tol: &Tolerance) -> Option<String> {
    let (hg, rg) = parse_csv(got);
    let (hw, rw) = parse_csv(want);
    if hg != hw {
        return Some(format!(
            "{name}: CSV columns differ:\n  got       {}\n  reference {}",
            hg.join(","),
            hw.join(",")
        ));
    }
    if rg.len() != rw.len() {
        return Some(format!("{name}: {} rows, reference has {}", rg.len(), rw.len()));
    }
    for (g, w) in rg.iter().zip(&rw) {
        for (k, (a, b)) in g.iter().zip(w).enumerate() {
            let col = &hg[k];
            let ok = match (a, b) {
                (Some(a), Some(b)) if col == "gamma" => (a - b).abs() <= tol.relative * b.abs().max(1e-12),
                (Some(a), Some(b)) => (a - b).abs() <= tol.position,
                (None, None) => true,
                _ => false,
            };
            if !ok {
                let (robot, field) = col.split_once('_').unwrap_or((col.as_str(), ""));
                return Some(format!(
                    "{name}: first divergence at t = {} s, {robot} field {field}: got {a:?}, reference {b:?} (tolerance {})",
                    w[0].unwrap_or(f64::NAN),
                    if col == "gamma" { tol.relative } else { tol.position }
                ));
            }
        }
    }
    None
}

/// Every field of the reference summary must match (numbers within the
/// relative tolerance); fields added since the reference are ignored.
fn summary_divergence(path: &str, got: &Value, want: &Value, tol: &Tolerance) -> Option<String> {
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => w.iter().find_map(|(k, wv)| match g.get(k) {
            None => Some(format!("{path}.{k}: missing")),
            Some(gv) => summary_divergence(&format!("{path}.{k}"), gv, wv, tol),
        }),
        (Value::Array(g), Value::Array(w)) if g.len() == w.len() => g
            .iter()
            .zip(w)
            .enumerate()
            .find_map(|(i, (a, b))| summary_divergence(&format!("{path}[{i}]"), a, b, tol)),
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap_or(f64::NAN), b.as_f64().unwrap_or(f64::NAN));
            let ok = (a - b).abs() <= tol.relative * b.abs().max(1.0);
            (!ok).then(|| format!("{path}: got {a}, reference {b}"))
        }
        // The hash is bit-exact by design; the tolerances above decide.
        (Value::String(_), Value::String(_)) if path.ends_with("trajectory_hash") => None,
        // Verdict texts quote measured numbers; `passed` is compared.
        (Value::String(_), Value::String(_)) if path.ends_with("detail") => None,
        (a, b) => (a != b).then(|| format!("{path}: got {a}, reference {b}")),
    }
}

fn check_world(path: &Path, bless: bool) -> Result<(), String> {
    let s = dronesim::scenario::Scenario::from_file(path).map_err(|e| e.to_string())?;
    let r = dronesim::simulate(&s);
    let csv = compact(&r.trajectory).to_csv();
    let summary = serde_json::to_value(&r.summary).expect("summary serialises");
    let base = golden_dir().join(path.file_stem().unwrap());
    let (csv_path, json_path) = (base.with_extension("csv"), base.with_extension("summary.json"));
    if bless {
        std::fs::create_dir_all(golden_dir()).unwrap();
        std::fs::write(&csv_path, &csv).unwrap();
        std::fs::write(&json_path, serde_json::to_string_pretty(&summary).unwrap() + "\n").unwrap();
        return Ok(());
    }
    let missing = |p: &Path| {
        format!(
            "{}: no reference; create it with DRONESIM_BLESS=1 cargo test --release golden",
            p.display()
        )
    };
    let want_csv = std::fs::read_to_string(&csv_path).map_err(|_| missing(&csv_path))?;
    let want_json: Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).map_err(|_| missing(&json_path))?).unwrap();
    let tol = tolerance(r.summary.dynamics);
    let name = s.name.as_str();
    if let Some(d) = first_divergence(name, &csv, &want_csv, &tol) {
        return Err(d);
    }
    summary_divergence(name, &summary, &want_json, &tol).map_or(Ok(()), |d| Err(format!("summary {d}")))
}

#[test]
fn golden_every_world_matches_its_reference() {
    let bless = std::env::var("DRONESIM_BLESS").is_ok_and(|v| v == "1");
    let mut worlds: Vec<PathBuf> = std::fs::read_dir(repo().join("worlds"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    worlds.sort();
    // Two at a time (2-core CI).
    let failures: Vec<String> = std::thread::scope(|scope| {
        let chunks: Vec<_> = worlds.chunks(worlds.len().div_ceil(2)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .filter_map(|w| check_world(w, bless).err())
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert!(failures.is_empty(), "golden mismatches:\n{}", failures.join("\n"));
}

/// The comparison itself can fail: a perturbed trajectory is reported with
/// the first diverging time, robot and field.
#[test]
fn golden_comparison_names_the_first_divergence() {
    let s = world("line.ron").with_duration(0.3).unwrap();
    let r = simulate(&s);
    let good = compact(&r.trajectory);
    let mut bad = good.clone();
    bad.rows[2].robots[3].y += 1e-6;
    let msg = first_divergence("line", &bad.to_csv(), &good.to_csv(), &tolerance("integrator")).unwrap();
    assert!(
        msg.starts_with("line: first divergence at t = 0.2 s, r3 field y: got"),
        "{msg}"
    );
    assert!(first_divergence("line", &good.to_csv(), &good.to_csv(), &tolerance("integrator")).is_none());
}
