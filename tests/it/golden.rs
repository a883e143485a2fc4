//! Golden trajectories: every world in `worlds/` is run and compared with
//! its reference in `tests/golden/` by the same code as `dronesim golden
//! check` (`src/golden/`). Tolerances and their reasons: `Tolerance::default_for`.
//!
//! A test run never writes references. Regenerate them on purpose with
//! `cargo run --release -- golden bless worlds --dir tests/golden`
//! and say why in the commit.

use crate::common::*;
use dronesim::golden::compare::{self, thin, Tolerance};
use dronesim::golden::store::{self, Options, Verdict};
use std::path::{Path, PathBuf};
use std::process::Command;

#[test]
fn golden_every_world_matches_its_reference() {
    let worlds = store::expand(&[repo().join("worlds")]).unwrap();
    let opts = Options {
        tolerance: None,
        exact: false,
        jobs: 2,
    };
    let results = store::check(&worlds, &repo().join("tests/golden"), &opts).unwrap();
    assert_eq!(results.len(), worlds.len());
    let bad: Vec<String> = results
        .iter()
        .filter(|r| r.verdict != Verdict::Pass)
        .map(|r| format!("{}: {:?}", r.name, r.verdict))
        .collect();
    assert!(
        bad.is_empty(),
        "golden mismatches (re-bless only on purpose: cargo run --release -- golden bless worlds --dir tests/golden):\n{}",
        bad.join("\n")
    );
}

/// The comparison itself can fail: a perturbed trajectory is reported with
/// the first diverging time, robot and field, and the largest deviation.
#[test]
fn golden_comparison_names_the_first_divergence() {
    let s = world("line.ron").with_duration(0.3).unwrap();
    let r = simulate(&s);
    let good = thin(&r.trajectory);
    let mut bad = good.clone();
    bad.rows[2].robots[3].y += 1e-6;
    bad.rows[3].robots[1].x -= 3e-6;
    let tol = Tolerance::default_for("integrator");
    let d = compare::trajectory(&bad.to_csv(), &good.to_csv(), &tol)
        .unwrap()
        .unwrap();
    assert!(
        d.first.starts_with("first divergence at t = 0.2 s, r3 field y: got"),
        "{d}"
    );
    assert!(
        d.largest.starts_with("largest deviation: 2.99999") && d.largest.contains("e-6 m in r1_x at t = 0.3 s"),
        "{d}"
    );
    assert!(compare::trajectory(&good.to_csv(), &good.to_csv(), &tol)
        .unwrap()
        .is_none());
    // A looser tolerance accepts the 1e-6 and 3e-6 changes; --exact sees a last-bit one.
    let loose = Tolerance {
        value: 1e-5,
        exact: false,
    };
    assert!(compare::trajectory(&bad.to_csv(), &good.to_csv(), &loose)
        .unwrap()
        .is_none());
    let mut bit = good.clone();
    bit.rows[1].robots[0].z = f64::from_bits(bit.rows[1].robots[0].z.to_bits() + 1);
    assert!(compare::trajectory(&bit.to_csv(), &good.to_csv(), &tol)
        .unwrap()
        .is_none());
    assert!(compare::trajectory(&bit.to_csv(), &good.to_csv(), &Tolerance::exact())
        .unwrap()
        .is_some());
}

fn dronesim(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dronesim"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run dronesim")
}

/// A user's repository: a rigid world and its own copy of the vehicle.
fn user_repo() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("worlds")).unwrap();
    std::fs::copy(repo().join("vehicles/crazyflie.ron"), d.path().join("cf.ron")).unwrap();
    std::fs::write(
        d.path().join("worlds/hover_swap.ron"),
        "(name: \"hover_swap\", duration: 1.0, dynamics: Rigid(vehicle: \"../cf.ron\"),
          formation: Octahedron(radius: 1.0), target: Static((0.0, 0.0, 1.0)),
          robots: Random(count: 6, seed: 4, center: (0.0, 0.0, 1.0), half_extent: (2.0, 2.0, 1.0)))",
    )
    .unwrap();
    std::fs::write(
        d.path().join("worlds/point.ron"),
        "(name: \"point\", duration: 1.0, formation: Tetrahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
          robots: Random(count: 4, seed: 1, center: (0.0, 0.0, 0.0), half_extent: (1.0, 1.0, 1.0)))",
    )
    .unwrap();
    d
}

fn junit(path: &Path) -> (usize, usize, usize, Vec<(String, Option<String>)>) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let suite = doc.root_element();
    assert_eq!(suite.tag_name().name(), "testsuite");
    let n = |a: &str| suite.attribute(a).unwrap().parse::<usize>().unwrap();
    let cases = suite
        .children()
        .filter(|c| c.has_tag_name("testcase"))
        .map(|c| {
            assert_eq!(c.attribute("classname"), Some("dronesim.golden"));
            assert!(c.attribute("time").unwrap().parse::<f64>().unwrap() >= 0.0);
            let failure = c
                .children()
                .find(|f| f.has_tag_name("failure") || f.has_tag_name("error"))
                .map(|f| format!("{}: {}", f.tag_name().name(), f.attribute("message").unwrap()));
            (c.attribute("name").unwrap().to_string(), failure)
        })
        .collect();
    (n("tests"), n("failures"), n("errors"), cases)
}

/// Two commands in a user's repository: bless once, check on every push. A
/// 5 % change of the vehicle's velocity gain (which the world file does not
/// show) fails the check with the first divergence named, in the JUnit
/// report too; an edited world is reported as edited; a missing reference
/// is bad input (exit 2).
#[test]
fn bless_then_check_in_a_users_repository() {
    let d = user_repo();
    let p = d.path();
    let o = dronesim(p, &["golden", "bless", "worlds", "--dir", "golden"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "hover_swap.csv",
        "hover_swap.summary.json",
        "point.csv",
        "point.summary.json",
        "manifest.json",
    ] {
        assert!(p.join("golden").join(f).is_file(), "{f}");
    }
    let o = dronesim(
        p,
        &["golden", "check", "worlds", "--dir", "golden", "--junit", "junit.xml"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    let (tests, failures, errors, cases) = junit(&p.join("junit.xml"));
    assert_eq!((tests, failures, errors), (2, 0, 0));
    assert!(cases.iter().all(|c| c.1.is_none()));
    // Same binary, same machine: bit-identical.
    let o = dronesim(p, &["golden", "check", "worlds", "--dir", "golden", "--exact"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));

    // A physics change the world file does not show.
    let cf = std::fs::read_to_string(p.join("cf.ron")).unwrap();
    assert!(cf.contains("velocity_gain: 4.0,"));
    std::fs::write(
        p.join("cf.ron"),
        cf.replace("velocity_gain: 4.0,", "velocity_gain: 4.2,"),
    )
    .unwrap();
    let o = dronesim(
        p,
        &["golden", "check", "worlds", "--dir", "golden", "--junit", "junit.xml"],
    );
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("FAIL  hover_swap: first divergence at t = 0.1 s, r") && out.contains("largest deviation"),
        "{out}"
    );
    assert!(
        out.contains("note: ../cf.ron changed since bless") || out.contains("cf.ron changed since bless"),
        "{out}"
    );
    assert!(out.contains("ok    point"), "{out}");
    let (tests, failures, errors, cases) = junit(&p.join("junit.xml"));
    assert_eq!((tests, failures, errors), (2, 1, 0));
    let hover = cases.iter().find(|c| c.0 == "hover_swap").unwrap();
    assert!(
        hover
            .1
            .as_deref()
            .unwrap()
            .starts_with("failure: first divergence at t = 0.1 s"),
        "{hover:?}"
    );
    // A loose enough tolerance accepts it (the flag overrides the defaults).
    let o = dronesim(
        p,
        &["golden", "check", "worlds", "--dir", "golden", "--tolerance", "10"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    std::fs::write(p.join("cf.ron"), &cf).unwrap();

    // An edited world, even with an identical trajectory.
    let w = p.join("worlds/point.ron");
    std::fs::write(&w, std::fs::read_to_string(&w).unwrap() + "\n// a comment\n").unwrap();
    let o = dronesim(p, &["golden", "check", "worlds/point.ron", "--dir", "golden"]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("worlds/point.ron was edited since it was blessed") && out.contains("golden bless"),
        "{out}"
    );

    // No reference: bad input.
    std::fs::write(
        p.join("worlds/new.ron"),
        std::fs::read_to_string(&w).unwrap().replace("\"point\"", "\"new\""),
    )
    .unwrap();
    let o = dronesim(
        p,
        &[
            "golden",
            "check",
            "worlds/new.ron",
            "--dir",
            "golden",
            "--junit",
            "junit.xml",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stdout).contains("no reference for new"));
    let (_, failures, errors, _) = junit(&p.join("junit.xml"));
    assert_eq!((failures, errors), (0, 1));
}

/// The per-world tolerance in the world file is used, and the flag wins.
#[test]
fn the_world_files_tolerance_is_the_default_for_its_check() {
    let d = user_repo();
    let w = d.path().join("worlds/point.ron");
    let text = std::fs::read_to_string(&w)
        .unwrap()
        .replace("duration: 1.0,", "duration: 1.0, golden: (tolerance: 0.5),");
    std::fs::write(&w, text).unwrap();
    let s = dronesim::scenario::Scenario::from_file(&w).unwrap();
    let none = Options {
        tolerance: None,
        exact: false,
        jobs: 1,
    };
    assert_eq!(store::tolerance_for(&s, "integrator", &none).value, 0.5);
    let flag = Options {
        tolerance: Some(1e-3),
        ..none
    };
    assert_eq!(store::tolerance_for(&s, "integrator", &flag).value, 1e-3);
    let exact = Options { exact: true, ..none };
    assert!(store::tolerance_for(&s, "integrator", &exact).exact);
    let _: PathBuf = w;
}

/// `compare::summary` against hand-made differences of a real summary:
/// equal passes; a number past the tolerance, a nested number, a list
/// element, a changed outcome and a missing field each fail naming their
/// path; inside the tolerance passes; one ulp fails only under --exact, as
/// does a different trajectory hash; verdict texts are not compared. (An
/// "always match" `summary` passed every test before this one.)
#[test]
fn golden_summary_comparison_sees_each_kind_of_difference() {
    let r = simulate(&world("octahedron.ron").with_duration(0.5).unwrap());
    let want = serde_json::to_value(&r.summary).unwrap();
    let tol = Tolerance {
        value: 1e-9,
        exact: false,
    };
    let exact = Tolerance {
        value: 0.0,
        exact: true,
    };
    let cmp = |got: &serde_json::Value, tol: &Tolerance| compare::summary("summary", got, &want, tol);
    assert_eq!(cmp(&want, &tol), None);
    assert_eq!(cmp(&want, &exact), None);
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = want.clone();
        f(&mut v);
        v
    };
    let g0 = want["gamma_initial"].as_f64().unwrap();
    assert!(g0 > 1.0, "relative and absolute tolerances agree above 1: {g0}");
    for (what, got, path) in [
        (
            "gamma 1e-6 off",
            edit(&|v| v["gamma_initial"] = (g0 * (1.0 + 1e-6)).into()),
            "summary.gamma_initial",
        ),
        (
            "nested",
            edit(&|v| v["theory"]["gamma_rate"] = 2.5.into()),
            "summary.theory.gamma_rate",
        ),
        (
            "list element",
            edit(&|v| v["min_inter_robot_pair"][1] = 5.into()),
            "summary.min_inter_robot_pair[1]",
        ),
        (
            "outcome",
            edit(&|v| v["outcome"] = "collided".into()),
            "summary.outcome",
        ),
        (
            "missing",
            edit(&|v| drop(v.as_object_mut().unwrap().remove("peak_speed"))),
            "summary.peak_speed",
        ),
        (
            "null for a number",
            edit(&|v| v["peak_speed"] = serde_json::Value::Null),
            "summary.peak_speed",
        ),
    ] {
        let msg = cmp(&got, &tol).unwrap_or_else(|| panic!("{what}: not seen"));
        assert!(msg.starts_with(path), "{what}: {msg}");
        assert!(cmp(&got, &exact).is_some(), "{what}: not seen under --exact");
    }
    // Within the tolerance: passes; one ulp: only --exact sees it.
    let near = edit(&|v| v["gamma_initial"] = (g0 * (1.0 + 1e-10)).into());
    assert_eq!(cmp(&near, &tol), None);
    let ulp = edit(&|v| v["gamma_initial"] = f64::from_bits(g0.to_bits() + 1).into());
    assert_eq!(cmp(&ulp, &tol), None);
    assert!(cmp(&ulp, &exact).unwrap().starts_with("summary.gamma_initial"));
    let hash = edit(&|v| v["trajectory_hash"] = "0000000000000000".into());
    assert_eq!(cmp(&hash, &tol), None);
    assert!(cmp(&hash, &exact).is_some());
    let detail = edit(&|v| v["expectations"][0]["detail"] = "other words".into());
    assert_eq!(cmp(&detail, &exact), None);
}
