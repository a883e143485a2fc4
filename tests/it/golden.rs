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
        allow_failing: false,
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
        d.first.starts_with("first divergence at t = 0.2 s, column r3_y: got"),
        "{d}"
    );
    assert!(
        d.largest.starts_with("largest deviation: 3e-6 m in r1_x at t = 0.3 s"),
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
    crate::common::output_timed(
        Command::new(env!("CARGO_BIN_EXE_dronesim")).args(args).current_dir(dir),
        crate::common::RUN_TIMEOUT_S,
        &format!("dronesim {}", args.join(" ")),
    )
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
        out.contains("FAIL  hover_swap: first divergence at t = 0.1 s, column r") && out.contains("largest deviation"),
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

    // A comment-only edit is not an edit (issue 26: the hash is of the
    // RON tokens); an edited world is, even with an identical trajectory.
    let w = p.join("worlds/point.ron");
    std::fs::write(&w, std::fs::read_to_string(&w).unwrap() + "\n// a comment\n").unwrap();
    let o = dronesim(p, &["golden", "check", "worlds/point.ron", "--dir", "golden"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    let text = std::fs::read_to_string(&w).unwrap();
    std::fs::write(
        &w,
        text.replace("duration: 1.0,", "duration: 1.0, record: (every: 0.05),"),
    )
    .unwrap();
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
        allow_failing: false,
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

fn run_in(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let o = crate::common::dronesim_timed(dir, args, 300);
    let text = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    (o.status.code(), text)
}

/// Issue 25 findings 4, 7 and the corrupt manifest: a reference gutted to
/// its `t` column or to `{}` passed `golden check`; a corrupt manifest was
/// "not in manifest", exit 1; bless overwrote files dronesim did not write.
/// Now each is exit 2 with the reason, and nothing of the user's is touched.
#[test]
fn issue_25_gutted_references_and_foreign_files_are_refused() {
    let d = user_repo();
    let p = d.path();
    let (code, out) = run_in(p, &["golden", "bless", "worlds", "--dir", "golden"]);
    assert_eq!(code, Some(0), "{out}");
    let g = p.join("golden");
    let csv = std::fs::read_to_string(g.join("point.csv")).unwrap();
    let t_only: String = csv
        .lines()
        .map(|l| l.split(',').next().unwrap().to_string() + "\n")
        .collect();
    std::fs::write(g.join("point.csv"), &t_only).unwrap();
    let (code, out) = run_in(p, &["golden", "check", "worlds/point.ron", "--dir", "golden"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("the reference") && out.contains("was altered"), "{out}");
    std::fs::write(g.join("point.csv"), &csv).unwrap();
    let json = std::fs::read_to_string(g.join("point.summary.json")).unwrap();
    std::fs::write(g.join("point.summary.json"), "{}").unwrap();
    let (code, out) = run_in(p, &["golden", "check", "worlds/point.ron", "--dir", "golden"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("its summary lacks the field"), "{out}");
    std::fs::write(g.join("point.summary.json"), &json).unwrap();
    // A corrupt manifest: exit 2 with the reason, for check and bless.
    let manifest = std::fs::read_to_string(g.join("manifest.json")).unwrap();
    std::fs::write(g.join("manifest.json"), "{\"worlds\": 3").unwrap();
    for cmd in ["check", "bless"] {
        let (code, out) = run_in(p, &["golden", cmd, "worlds/point.ron", "--dir", "golden"]);
        assert_eq!(code, Some(2), "{cmd}: {out}");
        assert!(
            out.contains("is not a dronesim golden manifest") && out.contains("help: "),
            "{cmd}: {out}"
        );
    }
    std::fs::write(g.join("manifest.json"), &manifest).unwrap();
    // A file dronesim did not write stops a bless; it is left as it was.
    std::fs::write(g.join("octahedron.csv"), "mine").unwrap();
    let (code, out) = run_in(p, &["golden", "bless", "worlds/point.ron", "--dir", "golden"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("which dronesim did not write"), "{out}");
    assert_eq!(std::fs::read_to_string(g.join("octahedron.csv")).unwrap(), "mine");
    std::fs::remove_file(g.join("octahedron.csv")).unwrap();
    // A clean directory checks, from another working directory too, with
    // no false "vehicle changed" note when the world is edited.
    let (code, out) = run_in(p, &["golden", "check", "worlds", "--dir", "golden"]);
    assert_eq!(code, Some(0), "{out}");
    let w = p.join("worlds/hover_swap.ron");
    let text = std::fs::read_to_string(&w).unwrap();
    std::fs::write(&w, text.replace("seed: 4", "seed: 5")).unwrap();
    let elsewhere = p.join("worlds");
    let (code, out) = run_in(
        &elsewhere,
        &["golden", "check", "hover_swap.ron", "--dir", g.to_str().unwrap()],
    );
    assert_eq!(code, Some(1), "{out}");
    assert!(!out.contains("changed since bless"), "{out}");
    // Each failure is printed once (issue 26), also with --quiet.
    let (_, out) = run_in(
        &elsewhere,
        &[
            "golden",
            "check",
            "hover_swap.ron",
            "--dir",
            g.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert_eq!(out.matches("was edited since it was blessed").count(), 1, "{out}");
}

/// Issue 25 finding 5: eight concurrent blesses into one --dir left 2-5
/// of the 8 worlds in the manifest. Under the lock they serialise: all 8.
#[test]
fn issue_25_concurrent_blesses_keep_every_world() {
    let d = user_repo();
    let p = d.path();
    let point = std::fs::read_to_string(p.join("worlds/point.ron")).unwrap();
    let children: Vec<_> = (0..8)
        .map(|k| {
            let name = format!("w{k}");
            std::fs::write(
                p.join(format!("{name}.ron")),
                point.replace("\"point\"", &format!("\"{name}\"")),
            )
            .unwrap();
            std::process::Command::new(crate::common::dronesim_bin())
                .args([
                    "golden",
                    "bless",
                    &format!("{name}.ron"),
                    "--dir",
                    "golden",
                    "--jobs",
                    "1",
                ])
                .current_dir(p)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = crate::common::wait_timed(c, 300, "golden bless");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.join("golden/manifest.json")).unwrap()).unwrap();
    let n = m["worlds"].as_object().unwrap().len();
    assert_eq!(n, 8, "{m}");
    for k in 0..8 {
        assert!(p.join(format!("golden/w{k}.csv")).is_file());
    }
}

/// Issue 26: a world whose `expect:` fails is not blessed unless
/// --allow-failing; issue 25: --junit refuses a FIFO, device or symlink,
/// and a closed stdout is not a crash (never exit 101).
#[test]
fn issue_25_failing_worlds_special_junit_paths_and_broken_pipes() {
    let d = user_repo();
    let p = d.path();
    let point = std::fs::read_to_string(p.join("worlds/point.ron")).unwrap();
    std::fs::write(
        p.join("failing.ron"),
        point.replace("duration: 1.0,", "duration: 1.0, expect: (converged_by: 0.01),"),
    )
    .unwrap();
    let (code, out) = run_in(p, &["golden", "bless", "failing.ron", "--dir", "g2"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(
        out.contains("fails, so it is not blessed") && out.contains("--allow-failing"),
        "{out}"
    );
    assert!(!p.join("g2/failing.csv").exists());
    let (code, out) = run_in(p, &["golden", "bless", "failing.ron", "--dir", "g2", "--allow-failing"]);
    assert_eq!(code, Some(0), "{out}");
    let (code, out) = run_in(p, &["golden", "bless", "worlds", "--dir", "golden"]);
    assert_eq!(code, Some(0), "{out}");
    std::os::unix::fs::symlink("/proc/self/fd/1", p.join("link.xml")).unwrap();
    for target in ["/dev/null", "link.xml"] {
        let (code, out) = run_in(p, &["golden", "check", "worlds", "--dir", "golden", "--junit", target]);
        assert_eq!(code, Some(2), "{target}: {out}");
        assert!(out.contains("dronesim replaces only regular files"), "{target}: {out}");
    }
    assert!(std::fs::symlink_metadata(p.join("link.xml"))
        .unwrap()
        .file_type()
        .is_symlink());
    // stdout closed before dronesim writes to it.
    let mut child = std::process::Command::new(crate::common::dronesim_bin())
        .args(["golden", "check", "worlds", "--dir", "golden"])
        .current_dir(p)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = crate::common::wait_timed(child, 300, "golden check | closed");
    assert_ne!(o.status.code(), Some(101), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
}

/// Significant digits of a number as printed (sign, point, exponent and
/// leading zeros do not count).
fn significant_digits(s: &str) -> usize {
    let mantissa = s.trim_start_matches('-').split(['e', 'E']).next().unwrap();
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    digits.trim_start_matches('0').len().max(1)
}

/// The numbers after "got " and "reference " in a message.
fn got_and_reference(msg: &str) -> (String, String) {
    let after = |key: &str| {
        let rest = &msg[msg.find(key).unwrap_or_else(|| panic!("{key} in {msg}")) + key.len()..];
        rest.split([',', ' ', ';', ')']).next().unwrap().to_string()
    };
    (after("got "), after("reference "))
}

/// Issue 26 item 5: golden messages printed 17-digit numbers and said "r0
/// field x" where the CSV column is `r0_x`. Now every number has at most 7
/// significant digits unless two different numbers need more to print
/// differently, and columns are named as in the CSV: on stdout and in the
/// JUnit report alike. Mutation check: printing `{}` of the f64 (the old
/// code) fails the digit counts below.
#[test]
fn issue_26_golden_messages_have_compact_numbers_and_csv_column_names() {
    let d = user_repo();
    let p = d.path();
    let o = dronesim(p, &["golden", "bless", "worlds/point.ron", "--dir", "golden"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv_path = p.join("golden/point.csv");
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    let col = lines[0].split(',').position(|c| c == "r0_x").expect("an r0_x column");
    let row: Vec<&str> = lines[3].split(',').collect();
    let t: f64 = row[0].parse().unwrap();
    let v: f64 = row[col].parse().unwrap();
    let with = |new: f64| {
        let mut r = row.clone();
        let s = new.to_string();
        r[col] = &s;
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        out[3] = r.join(",");
        std::fs::write(&csv_path, out.join("\n") + "\n").unwrap();
    };
    let check = || {
        let o = dronesim(
            p,
            &[
                "golden",
                "check",
                "worlds/point.ron",
                "--dir",
                "golden",
                "--junit",
                "junit.xml",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let line = out
            .lines()
            .find(|l| l.starts_with("FAIL  point: "))
            .unwrap()
            .to_string();
        let (_, _, _, cases) = junit(&p.join("junit.xml"));
        let junit = cases[0].1.clone().unwrap();
        (line, junit)
    };
    // A difference of 3e-9 m on a value of order 1 needs ~10 digits to show;
    // one of 0.25 m needs none beyond 7.
    for (delta, most) in [(3e-9, 11), (0.25, 7)] {
        with(v + delta);
        let (line, junit) = check();
        for msg in [&line, &junit] {
            assert!(!msg.contains("field"), "{msg}");
            let at = &msg[msg.find("first divergence at t = ").expect(msg) + 24..];
            let (shown_t, rest) = at.split_once(" s, ").unwrap();
            assert!(
                significant_digits(shown_t) <= 7 && (shown_t.parse::<f64>().unwrap() - t).abs() < 1e-9,
                "{msg}"
            );
            assert!(rest.starts_with("column r0_x: got "), "{msg}");
            let (a, b) = got_and_reference(msg);
            assert_ne!(a, b, "{msg}");
            assert!(
                significant_digits(&a) <= most && significant_digits(&b) <= most,
                "{msg}"
            );
            let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
            assert!(
                (a - v).abs() < delta / 2.0 && (b - (v + delta)).abs() < delta / 2.0,
                "{msg}"
            );
        }
        // The largest deviation (stdout; JUnit's message attribute is the
        // first divergence): compact, named by column.
        let largest = &line[line.find("largest deviation: ").expect(&line) + 19..];
        let dev = largest.split(' ').next().unwrap();
        assert!(significant_digits(dev) <= 7, "{line}");
        assert!(
            (dev.parse::<f64>().unwrap() - delta).abs() <= 1e-6 * delta.max(1e-3),
            "{line}"
        );
        assert!(largest.contains(" m in r0_x at t = "), "{line}");
    }
    // A summary number, 17 digits in the file: 7 in the message.
    std::fs::write(&csv_path, &csv).unwrap();
    let json_path = p.join("golden/point.summary.json");
    let mut summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    let g = summary["gamma_final"].as_f64().unwrap();
    summary["gamma_final"] = serde_json::json!(g * (1.0 + 1.0 / 3.0));
    std::fs::write(&json_path, serde_json::to_string_pretty(&summary).unwrap()).unwrap();
    let (line, junit) = check();
    for msg in [&line, &junit] {
        assert!(msg.contains("summary.gamma_final: got "), "{msg}");
        let (a, b) = got_and_reference(msg);
        assert!(significant_digits(&a) <= 7 && significant_digits(&b) <= 7, "{msg}");
        assert!((a.parse::<f64>().unwrap() / g - 1.0).abs() < 1e-6, "{msg}");
    }
}

/// `golden::report` (references made in code): the pair `bless_report`
/// writes is the thinned trajectory (rows at t = 0, 0.1, 0.2, 0.3 of a 0.3 s
/// run) and the summary as pretty JSON with a final newline, with no
/// temporary file left; `check_report` passes the same run, names a moved
/// robot (trajectory) and an edited summary field, and refuses a missing
/// or unreadable reference.
#[test]
fn golden_report_bless_and_check_in_code() {
    use dronesim::golden::report::{bless_report, check_report};
    let mut r = simulate(&world("line.ron").with_duration(0.3).unwrap());
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("refs/nested");
    bless_report(&r, &dir, "mine").unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(files, ["mine.csv", "mine.summary.json"]);
    let csv = std::fs::read_to_string(dir.join("mine.csv")).unwrap();
    assert!(csv.starts_with("t,target_x,target_y,target_z,r0_x"), "{csv}");
    let times: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times.len(), 4, "{csv}");
    for (t, want) in times.iter().zip([0.0, 0.1, 0.2, 0.3]) {
        assert!((t - want).abs() < 1e-9, "{times:?}");
    }
    let json = std::fs::read_to_string(dir.join("mine.summary.json")).unwrap();
    assert!(
        json.ends_with("}\n") && json.contains("\n  \""),
        "pretty JSON with a final newline"
    );
    let parsed: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(parsed, serde_json::to_value(&r.summary).unwrap());

    let tol = Tolerance::default_for("integrator");
    assert_eq!(check_report(&r, &dir, "mine", &tol).unwrap(), None);
    let last = r.trajectory.rows.len() - 1;
    r.trajectory.rows[last].robots[0].x += 1e-3;
    let msg = check_report(&r, &dir, "mine", &tol)
        .unwrap()
        .expect("a moved robot is seen");
    assert!(
        msg.starts_with("trajectory: first divergence at t = 0.3 s, column r0_x"),
        "{msg}"
    );
    r.trajectory.rows[last].robots[0].x -= 1e-3;
    assert_eq!(check_report(&r, &dir, "mine", &tol).unwrap(), None);

    let mut edited = parsed.clone();
    edited["peak_speed"] = (parsed["peak_speed"].as_f64().unwrap() + 1.0).into();
    std::fs::write(dir.join("mine.summary.json"), edited.to_string()).unwrap();
    let msg = check_report(&r, &dir, "mine", &tol)
        .unwrap()
        .expect("an edited summary is seen");
    assert!(msg.starts_with("summary.peak_speed: got"), "{msg}");

    let e = check_report(&r, &dir, "other", &tol).unwrap_err().to_string();
    assert!(e.contains("no reference") && e.contains("other.csv"), "{e}");
    std::fs::write(dir.join("mine.summary.json"), "{ not json").unwrap();
    let e = check_report(&r, &dir, "mine", &tol).unwrap_err().to_string();
    assert!(e.contains("mine.summary.json"), "{e}");
    std::fs::write(dir.join("mine.summary.json"), &json).unwrap();
    std::fs::write(dir.join("mine.csv"), csv.replacen("\n0,", "\nzero,", 1)).unwrap();
    let msg = check_report(&r, &dir, "mine", &tol)
        .unwrap()
        .expect("an unreadable CSV is reported");
    assert!(msg.starts_with("reference CSV: row 1: `zero` is not a number"), "{msg}");
}

/// The JUnit XML written out by hand: counts, summed time (3 decimals), the
/// five XML escapes, tab and newline kept, control characters and the
/// non-characters U+FFFE/U+FFFF dropped (XML 1.0 cannot carry them), other
/// characters (U+FFFD) kept; a failure's message is its first clause.
#[test]
fn golden_junit_report_written_out_by_hand() {
    use dronesim::golden::junit;
    use dronesim::golden::store::WorldResult;
    let res = |name: &str, file: &str, seconds: f64, verdict: Verdict| WorldResult {
        name: name.into(),
        world: PathBuf::from(file),
        seconds,
        verdict,
    };
    let results = [
        res(
            "a&b<c>d\"e'f\tg\nh\u{1}i\u{1f}j k\u{FFFE}l\u{FFFF}m\u{FFFD}n",
            "w/x.ron",
            0.25,
            Verdict::Pass,
        ),
        res(
            "bad",
            "w/bad.ron",
            1.0,
            Verdict::Fail("first divergence; largest <1>".into()),
        ),
        res("err", "w/e\u{7}rr.ron", 0.5, Verdict::Error("no reference".into())),
    ];
    let want = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
<testsuite name=\"s &amp; t\" tests=\"3\" failures=\"1\" errors=\"1\" skipped=\"0\" time=\"1.750\">\n  \
<testcase name=\"a&amp;b&lt;c&gt;d&quot;e&apos;f\tg\nhij klm\u{FFFD}n\" classname=\"dronesim.golden\" file=\"w/x.ron\" time=\"0.250\"/>\n  \
<testcase name=\"bad\" classname=\"dronesim.golden\" file=\"w/bad.ron\" time=\"1.000\">\n    \
<failure message=\"first divergence\" type=\"divergence\">first divergence; largest &lt;1&gt;</failure>\n  \
</testcase>\n  \
<testcase name=\"err\" classname=\"dronesim.golden\" file=\"w/err.ron\" time=\"0.500\">\n    \
<error message=\"no reference\" type=\"input\">no reference</error>\n  \
</testcase>\n\
</testsuite>\n";
    assert_eq!(junit::report("s & t", &results), want);
}

/// `compare::trajectory` on CSVs written by hand: positions absolute
/// (1e-6 m off at 10 km is seen, 5e-10 m off at 1 mm is not), γ relative
/// (1e-10 of γ = 50 is not seen, 1e-8 of γ = 40 is, marked relative), empty
/// target cells equal, the time column not a position, the largest
/// deviation reported at the first time it occurs, and the message's
/// numbers with as many digits as it takes to differ.
#[test]
fn golden_trajectory_comparison_of_hand_written_csv() {
    let tol = Tolerance::default_for("integrator");
    assert_eq!(tol.value, 1e-9);
    let header = "t,target_x,target_y,target_z,r0_x,r0_y,r0_z,gamma\n";
    let csv = |rows: [[&str; 4]; 2]| {
        let mut s = header.to_string();
        for r in rows {
            s += &format!("{},,,,{},{},1,{}\n", r[0], r[1], r[2], r[3]);
        }
        s
    };
    let want = csv([["0", "10000", "0.001", "50"], ["0.1", "10000", "0.001", "40"]]);
    let cmp = |got: &str| compare::trajectory(got, &want, &tol).unwrap();
    assert_eq!(cmp(&want), None, "empty target cells match");
    // Absolute on positions.
    let d = cmp(&csv([
        ["0", "10000", "0.001", "50"],
        ["0.1", "10000.000001", "0.001", "40"],
    ]))
    .expect("1e-6 m at 10 km");
    assert_eq!(
        d.first,
        "first divergence at t = 0.1 s, column r0_x: got 10000.000001, reference 10000 (tolerance 1e-9)"
    );
    assert_eq!(
        cmp(&csv([
            ["0", "10000", "0.0010000005", "50"],
            ["0.1", "10000", "0.001", "40"]
        ])),
        None
    );
    // Relative on γ.
    let g50 = (50.0f64 * (1.0 + 1e-10)).to_string();
    assert_eq!(
        cmp(&csv([["0", "10000", "0.001", &g50], ["0.1", "10000", "0.001", "40"]])),
        None
    );
    let g40 = (40.0f64 * (1.0 + 1e-8)).to_string();
    let d = cmp(&csv([["0", "10000", "0.001", "50"], ["0.1", "10000", "0.001", &g40]])).expect("1e-8 of γ");
    assert!(
        d.first.starts_with("first divergence at t = 0.1 s, column gamma: got")
            && d.first.ends_with("(tolerance 1e-9, relative)"),
        "{d}"
    );
    let gamma_dev: f64 = d
        .largest
        .split("γ ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((gamma_dev / 1e-8 - 1.0).abs() < 1e-6, "{d}");
    assert!(d.largest.ends_with("(relative) at t = 0.1 s"), "{d}");
    assert!(d.largest.starts_with("largest deviation: 0 m in t at t = 0 s,"), "{d}");
    // Equal largest deviations (2^-20 exactly, in m and relative): the first time is reported.
    let x = (10000.0 + 2f64.powi(-20)).to_string();
    let (w2, g3) = ("64".to_string(), (64.0 * (1.0 + 2f64.powi(-20))).to_string());
    let want2 = csv([["0", "10000", "0.001", "32"], ["0.1", "10000", "0.001", &w2]]);
    let g32 = (32.0 * (1.0 + 2f64.powi(-20))).to_string();
    let d = compare::trajectory(
        &csv([["0", &x, "0.001", &g32], ["0.1", &x, "0.001", &g3]]),
        &want2,
        &tol,
    )
    .unwrap()
    .unwrap();
    assert_eq!(
        d.largest, "largest deviation: 9.536743e-7 m in r0_x at t = 0 s, γ 9.536743e-7 (relative) at t = 0 s",
        "{d}"
    );
    // The time column is not a position: a 5e-7 s shift is the first
    // divergence, the largest position deviation is r0_z's 1e-7 m.
    let shifted = format!("{header}0,,,,10000,0.001,1,50\n0.1000005,,,,10000,0.001,1.0000001,40\n");
    let d = cmp(&shifted).unwrap();
    assert!(d.first.starts_with("first divergence at t = 0.1 s, column t:"), "{d}");
    assert!(
        d.largest.starts_with("largest deviation: 1e-7 m in r0_z at t = 0.1 s"),
        "{d}"
    );
    // One row short.
    let short = format!("{header}0,,,,10000,0.001,1,50\n");
    assert_eq!(cmp(&short).unwrap().first, "1 rows, reference has 2");
}

/// `compare::thin` keeps rows within 1e-6 of a multiple of 0.1 s (strictly)
/// and the last: t = 1e-7 is exactly 1e-6 of a step (1e-7 / 0.1 = 1e-6 in
/// f64) and dropped.
#[test]
fn golden_thin_keeps_the_tenths_and_the_last_row() {
    let mut t = simulate(&world("line.ron").with_duration(0.3).unwrap()).trajectory;
    let proto = t.rows[0].clone();
    t.rows = [0.0, 1e-7, 0.05, 0.1, 0.2000000999, 0.25, 0.27]
        .iter()
        .map(|&time| {
            let mut r = proto.clone();
            r.t = time;
            r
        })
        .collect();
    assert_eq!((1e-7f64 / 0.1 - 0.0).abs(), 1e-6);
    let kept: Vec<f64> = thin(&t).rows.iter().map(|r| r.t).collect();
    assert_eq!(kept, [0.0, 0.1, 0.2000000999, 0.27]);
}

/// `compare::summary` on JSON written by hand: a longer list is a
/// difference, list elements compare as numbers within the tolerance,
/// warnings and the theory's model and reason texts are not compared
/// (they quote paths and numbers), other texts are.
#[test]
fn golden_summary_comparison_of_hand_written_json() {
    use serde_json::json;
    let tol = Tolerance::default_for("integrator");
    let want = json!({
        "list": [1.0, 2.0],
        "warnings": ["file a.ron"],
        "theory": {"model": "m at 1.5", "reason": "r", "law": "Aranda"},
        "small": 0.5,
    });
    let cmp = |got: serde_json::Value| compare::summary("s", &got, &want, &tol);
    assert_eq!(cmp(want.clone()), None);
    let mut g = want.clone();
    g["list"] = json!([1.0, 2.0, 3.0]);
    assert_eq!(
        cmp(g).as_deref(),
        Some("s.list: got [1.0,2.0,3.0], reference [1.0,2.0]")
    );
    let mut g = want.clone();
    g["list"][1] = json!(2.0 + 1e-12);
    assert_eq!(cmp(g), None, "within the tolerance");
    let mut g = want.clone();
    g["warnings"][0] = json!("file /elsewhere/a.ron");
    g["theory"]["model"] = json!("m at 1.5000001");
    g["theory"]["reason"] = json!("other");
    g["small"] = json!(0.5 + 9e-10);
    assert_eq!(cmp(g), None, "texts not compared; absolute below 1");
    let mut g = want.clone();
    g["theory"]["law"] = json!("other");
    assert_eq!(
        cmp(g).as_deref(),
        Some("s.theory.law: got \"other\", reference \"Aranda\"")
    );
}
