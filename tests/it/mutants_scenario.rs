//! Round 5, group "scenario": tests written against the survivors of the
//! mutation run over `src/scenario/` (docs/testing.md, "Round 5, scenario").
//! Each feeds a documented bound exactly (accepted at it, rejected just past
//! it) and checks the located error (`file:line:col` of the field and the
//! `help:` line), or checks an invariant computed independently here.

use crate::common::{load_error, scenario, GOOD};
use dronesim::scenario::overrides::{Overridden, SetArg};
use dronesim::scenario::validate::Locate;
use dronesim::scenario::Scenario;
use std::path::Path;

/// The next double above / below a positive finite `x`.
fn up(x: f64) -> f64 {
    f64::from_bits(x.to_bits() + 1)
}
fn down(x: f64) -> f64 {
    f64::from_bits(x.to_bits() - 1)
}

/// The error is located (`bad.ron:LINE:COL:`) on a line of `src` holding
/// `needle`, says `message` and has a `help:` line.
fn located(err: &str, src: &str, needle: &str, message: &str) {
    let loc = err
        .strip_prefix("bad.ron:")
        .unwrap_or_else(|| panic!("not located: {err}"));
    let mut parts = loc.splitn(3, ':');
    let line: usize = parts.next().unwrap().parse().expect("line number");
    let col: usize = parts.next().unwrap().parse().expect("column number");
    let text = src.lines().nth(line - 1).expect("line");
    assert!(
        col >= 1 && text.contains(needle),
        "{err}\nline {line}: {text} (wants {needle})"
    );
    assert!(err.contains(message), "wants {message:?}:\n{err}");
    assert!(err.contains("\n  help: "), "no help line:\n{err}");
}

/// An octahedron around a static target with a `comms` section; each
/// field that matters here is on its own line so that an error's line
/// names it.
fn comms_world(dt: f64, rate: f64, gain: f64, comms: &str) -> String {
    format!(
        "(name: \"c\", duration: 3.0,\n dt: {dt:?},\n control_rate: {rate:?},\n controller: (gain: {gain:?}),\n record: (every: {dt:?}),\n formation: Octahedron(radius: 1.0),\n target: Static((2.0, 1.0, 0.0)),\n robots: Positions([(-1.0, -2.0, 0.5), (4.0, -1.5, 1.5), (0.5, 3.5, -1.0), (3.5, 3.0, 2.0), (-1.5, 1.0, -2.0), (2.5, -2.5, -1.5)]),\n comms: (\n{comms}\n ),\n)"
    )
}

fn comms_of(s: &Scenario) -> &dronesim::internals::comms::params::CommsParams {
    s.comms.as_ref().expect("comms on")
}

/// `comms.radio.latency.fixed` must be at least one physics step dt (no
/// message arrives faster), with a relative allowance of 1e-9 for a value
/// written in other units: dt itself and dt·(1 − 1e-9) are accepted, the
/// double just below dt·(1 − 1e-9) is refused at the `fixed` line.
/// Kills comms.rs:101:22 (`<` → `<=`), 101:31 (`*` → `/`), 101:38 (`-` → `+`).
#[test]
fn mutants_scenario_radio_latency_is_at_least_one_step() {
    let dt = 0.001;
    let at = |fixed: f64| {
        comms_world(
            dt,
            100.0,
            1.0,
            &format!("  radio: Some((latency: (\n   fixed: {fixed:?}))),"),
        )
    };
    let s = scenario(&at(dt));
    assert_eq!(comms_of(&s).radio.as_ref().unwrap().latency_fixed, dt);
    let bound = dt * (1.0 - 1e-9);
    let s = scenario(&at(bound));
    assert_eq!(comms_of(&s).radio.as_ref().unwrap().latency_fixed, bound);
    let src = at(down(bound));
    located(
        &load_error(&src),
        &src,
        "fixed:",
        "is below the physics step dt = 0.001 s: no message can arrive faster than one step",
    );
    assert!(load_error(&src).contains("help: use a latency ≥ 0.001 s"));
}

/// `relay: Flood(max_age)` must keep an entry one hop old: max_age equal to
/// sensing_latency + the radio's fixed latency is accepted, the double
/// below it is refused at `max_age`. Kills comms.rs:159:24 (`<` → `<=`).
#[test]
fn mutants_scenario_flood_max_age_is_at_least_one_hop() {
    let at = |max_age: f64| {
        comms_world(
            0.001,
            100.0,
            1.0,
            &format!("  radio: Some((latency: (fixed: 0.02))),\n  relay: Flood(\n   max_age: {max_age:?}),"),
        )
    };
    let s = scenario(&at(0.02));
    assert_eq!(
        comms_of(&s).relay,
        dronesim::internals::comms::params::Relay::Flood { max_age: 0.02 }
    );
    let src = at(down(0.02));
    located(
        &load_error(&src),
        &src,
        "max_age:",
        "forgets every relayed entry on arrival: a relayed position is at least sensing_latency + one hop = 0.02 s old",
    );
}

/// K·d = 1/e is the boundary of the delayed loop's ringing: there
/// s + K e^(−sd) = 0 has the real double root s = −1/d, so no warning; just
/// above it the rightmost roots are complex (warned). h = d = 0.25 s and
/// K = 4/e make K·d = 1/e exactly in floating point (scaling by 2^-2 is
/// exact). K = 1 with d = 0.1 s (K·d = 0.1) must not warn either.
/// Kills comms.rs:197:18 (`>` → `>=`), 197:14 (`*` → `+`, `*` → `/`).
#[test]
fn mutants_scenario_delay_ringing_warning_starts_above_k_d_one_over_e() {
    let k = 4.0 / std::f64::consts::E;
    assert_eq!(k * 0.25, 1.0 / std::f64::consts::E, "premise: K·d is exactly 1/e");
    let rings = |s: &Scenario| s.warnings.iter().any(|w| w.contains("> 1/e"));
    let s = scenario(&comms_world(0.25, 4.0, k, "  sensing_latency: 0.25,"));
    assert_eq!(comms_of(&s).sensing_delay_updates, 1);
    assert!(!rings(&s), "K·d = 1/e exactly: {:?}", s.warnings);
    let s = scenario(&comms_world(0.25, 4.0, up(k), "  sensing_latency: 0.25,"));
    assert!(rings(&s), "K·d just above 1/e: {:?}", s.warnings);
    let s = scenario(&comms_world(0.001, 100.0, 1.0, "  sensing_latency: 0.1,"));
    assert_eq!(comms_of(&s).sensing_delay_updates, 10);
    assert!(!rings(&s), "K·d = 0.1: {:?}", s.warnings);
}

/// At most 10,000 control periods of history are modelled: a broadcast
/// period of exactly 10,000 h (h = 0.01 s, rate 0.01 Hz) is accepted, 10,101
/// periods (rate 0.0099 Hz) refused at `rate` with the longest delay in the
/// help. Kills comms.rs:237:28 (`>` → `>=`).
#[test]
fn mutants_scenario_at_most_ten_thousand_periods_are_modelled() {
    let at = |rate: f64| comms_world(0.001, 100.0, 1.0, &format!("  radio: Some((\n   rate: {rate:?})),"));
    let s = scenario(&at(0.01));
    assert_eq!(comms_of(&s).radio.as_ref().unwrap().broadcast_stride, 10_000);
    let src = at(0.0099);
    let e = load_error(&src);
    located(
        &e,
        &src,
        "rate: 0.0099",
        "control periods of 0.01 s; at most 10000 are modelled",
    );
    assert!(
        e.contains("help: use a delay of at most 100 s at this control rate"),
        "{e}"
    );
}

/// A delay must be a whole number of control periods to within a relative
/// 1e-9 (of the larger of the delay and the period). 1 ppm off is refused;
/// at exactly the allowance it is accepted and one rounding unit beyond it
/// refused. The tie: h = 0.5820766091346741 s rounds 1e-9·h to exactly
/// x = 5·2^-33, and the latency h − x is then exactly x off one period
/// (both checked as premises here).
/// Kills comms.rs:249:49 (`*` → `/`), 249:42 (`>` → `>=`).
#[test]
fn mutants_scenario_a_delay_is_a_whole_number_of_periods_to_one_part_in_1e9() {
    let src = comms_world(0.001, 100.0, 1.0, "  sensing_latency: 0.01000001,");
    located(
        &load_error(&src),
        &src,
        "sensing_latency:",
        "`comms.sensing_latency` = 0.01000001 s is not a whole multiple of the control period 0.01 s",
    );
    let h: f64 = 0.5820766091346741;
    let x = 5.0 * 2f64.powi(-33);
    assert_eq!(1e-9 * h, x, "premise: the allowance is exactly x");
    let p = h - x;
    assert_eq!(h - p, x, "premise: the latency is exactly x short of one period");
    let at = |latency: f64| comms_world(h, 1.0 / h, 0.5, &format!("  sensing_latency: {latency:?},"));
    let s = scenario(&at(p));
    assert_eq!(s.control_stride, Some(1));
    assert_eq!(comms_of(&s).sensing_delay_updates, 1, "at the allowance: one period");
    let src = at(down(p));
    located(
        &load_error(&src),
        &src,
        "sensing_latency:",
        "is not a whole multiple of the control period",
    );
}

/// `recorded_values` bounds what a run that keeps its rows holds: each row
/// is the time, 3 coordinates per robot and the target's 3. It must never
/// count fewer values than the run records (it guards memory), and counts
/// at most one row more. Checked against the rows a 100-step run records,
/// for strides that divide the step count and strides that do not.
/// Kills mod.rs:212–213 (every arithmetic mutant of `recorded_values`,
/// and its constant returns).
#[test]
fn mutants_scenario_recorded_values_bound_the_rows_a_run_keeps() {
    for stride in [1, 7, 10, 30, 100, 150] {
        let mut s = scenario(GOOD);
        s.duration = 0.1;
        s.record_stride = stride;
        assert_eq!(s.step_count(), 100);
        let rows = dronesim::sim::run::run(&s).rows_recorded as f64;
        let width = (3 * 6 + 4) as f64;
        let v = s.recorded_values();
        assert!(
            rows * width <= v && v <= (rows + 1.0) * width,
            "stride {stride}: {v} values for {rows} rows of {width}"
        );
    }
}

/// `check_fits_in_memory`: 2.5e8 values are allowed, one row more is not.
/// Two robots (rows of 3·2 + 4 = 10 values), dt = 1 s, every step recorded:
/// 24,999,998 s are 24,999,998 steps, 25,000,000 rows with the first and
/// the last: exactly 2.5e8 values.
/// Kills mod.rs:220:19 (`>` → `>=`, `>` → `==`), 219:9 (→ `Ok(())`).
#[test]
fn mutants_scenario_memory_bound_is_inclusive() {
    let mut s = scenario(GOOD);
    s.robots.truncate(2);
    s.dt = 1.0;
    s.record_stride = 1;
    s.duration = 24_999_998.0;
    assert_eq!(s.recorded_values(), 2.5e8);
    s.check_fits_in_memory().expect("exactly at the bound");
    s.duration = 24_999_999.0;
    let e = s.check_fits_in_memory().unwrap_err().to_string();
    assert!(
        e.starts_with("ok: the run would keep 2.500e8 recorded values in memory, more than 2.5e8"),
        "{e}"
    );
    assert!(e.contains("help: record less often"), "{e}");
}

/// `with_starts` needs one finite start per robot: a wrong count of finite
/// starts is refused, as is a right count with a non-finite one.
/// Kills mod.rs:238:46 (`||` → `&&`).
#[test]
fn mutants_scenario_with_starts_needs_one_finite_start_per_robot() {
    let s = scenario(GOOD);
    let starts: Vec<_> = (0..6).map(|i| nalgebra::Vector3::new(i as f64, 2.0, -1.0)).collect();
    let t = s.clone().with_starts("trial".into(), starts.clone()).unwrap();
    assert_eq!((t.name.as_str(), &t.robots), ("trial", &starts));
    let e = s.clone().with_starts("five".into(), starts[..5].to_vec()).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("five: 5 starts for 6 robots, or a non-finite start"),
        "{e}"
    );
    let mut nan = starts.clone();
    nan[3].y = f64::NAN;
    let e = s.with_starts("nan".into(), nan).unwrap_err();
    assert!(e.to_string().starts_with("nan: 6 starts for 6 robots"), "{e}");
}

/// `with_duration` (`--duration`): finite and > 0 (0 is refused by that
/// check, with its message), at least one step, at most 1e9 steps — both
/// bounds inclusive. dt = 0.5 s: 0.5 s is one step, 5e8 s exactly 1e9.
/// Kills mod.rs:252:47, 259:21 (`<` → `<=`, `==`), 259:31 (`||` → `&&`),
/// 259:43 (`/` → `%`, `*`), 259:53 (`>` → `>=`, `==`).
#[test]
fn mutants_scenario_with_duration_bounds_are_one_step_and_1e9_steps() {
    let s = scenario(&GOOD.replace("dt: 0.001,", "dt: 0.5,\n    record: (every: 0.5),"));
    assert_eq!(s.dt, 0.5);
    for d in [0.5, 5e8, 3.0] {
        let t = s.clone().with_duration(d).unwrap_or_else(|e| panic!("{d}: {e}"));
        assert_eq!(t.duration, d);
    }
    for d in [0.25, down(0.5), 5e8 + 0.5, 6e8] {
        let e = s.clone().with_duration(d).unwrap_err().to_string();
        assert!(
            e.contains("s must be between one step (dt = 0.5 s) and 1e9 steps")
                && e.contains("help: give a duration in seconds"),
            "{d}: {e}"
        );
    }
    for (d, shown) in [(0.0, "0"), (-1.0, "-1"), (f64::NAN, "NaN"), (f64::INFINITY, "inf")] {
        let e = s.clone().with_duration(d).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("--duration must be a finite number > 0 s, got {shown}")),
            "{d}: {e}"
        );
    }
}

/// `Expectations::is_empty`: true exactly when nothing is checked.
/// Kills mod.rs:86:9 (→ `false`, → `true`).
#[test]
fn mutants_scenario_expectations_are_empty_only_without_checks() {
    assert!(scenario(GOOD).expect.is_empty());
    let s = scenario(&GOOD.replace("dt: 0.001,", "dt: 0.001,\n    expect: (converged_by: 5.0),"));
    assert_eq!(s.expect.converged_by, Some(5.0));
    assert!(!s.expect.is_empty());
}

fn set(s: &str) -> SetArg {
    s.parse().unwrap()
}

const SRC: &str = "(\n  name: \"w\",\n  controller: (gain: 1.0),\n  robots: Random(count: 6, seed: 1),\n)\n";

/// A `--set` into the text of an earlier `--set` (the structure, then a
/// field of it set longer): what the first one wrote is still located in
/// it, the field set twice in a `--set`, and a field after both at its
/// place in the file (line 4, col 3).
/// Kills overrides.rs:173:38 (`&&` → `||`), 175:31 and 175:47 (`<=` → `>`),
/// 179:50 (`+` → `*`, `-`).
#[test]
fn mutants_scenario_a_set_inside_an_earlier_set_keeps_the_locations() {
    let p = Path::new("w.ron");
    let first = "controller=(gain: 1.0, max_speed: -1.0)";
    let o = Overridden::apply(
        p,
        SRC,
        &[set(first), set("controller.gain=2.000000000000000000000000000")],
    )
    .unwrap();
    assert!(
        o.edited
            .contains("controller: (gain: 2.000000000000000000000000000, max_speed: -1.0)"),
        "{}",
        o.edited
    );
    assert_eq!(
        o.locate(&["controller", "max_speed"]).to_string(),
        format!("--set {first}")
    );
    let gain = o.locate(&["controller", "gain"]);
    assert!(
        gain.line == 0 && gain.to_string().starts_with("--set controller"),
        "{gain}"
    );
    let robots = o.locate(&["robots"]);
    assert_eq!((robots.file.as_path(), robots.line, robots.col), (p, 4, 3));
    assert_eq!(o.locate(&["name"]).to_string(), "w.ron:2:3");
}

/// A `--set` of a whole structure over an earlier `--set` of one of its
/// fields (2.25: one byte longer than 1.0) absorbs it: the field after them
/// is still at its place in the file (line 4, col 3), the structure's new
/// fields in the later `--set`.
/// Kills overrides.rs:184:35 (`+` → `*`, `-`), 184:47 (`-` → `+`, `/`).
#[test]
fn mutants_scenario_a_set_over_an_earlier_set_absorbs_it() {
    let p = Path::new("w.ron");
    let later = "controller=(gain: 3.0, max_speed: 2.0)";
    let o = Overridden::apply(p, SRC, &[set("controller.gain=2.25"), set(later)]).unwrap();
    assert!(
        o.edited.contains("  controller: (gain: 3.0, max_speed: 2.0),\n"),
        "{}",
        o.edited
    );
    let robots = o.locate(&["robots"]);
    assert_eq!((robots.file.as_path(), robots.line, robots.col), (p, 4, 3));
    assert_eq!(
        o.locate(&["controller", "max_speed"]).to_string(),
        format!("--set {later}")
    );
}

/// A field right after an inserted `--set` (no space between them) is
/// still located in the file: `name` at line 1, col 2, the inserted `dt`
/// in its `--set`. A parse error after the insertion maps back too.
/// Kills overrides.rs:208:23 (`<` → `<=`).
#[test]
fn mutants_scenario_the_byte_after_an_insertion_is_in_the_file() {
    let p = Path::new("w.ron");
    let o = Overridden::apply(p, "(name: \"w\", duration: 1.0)", &[set("dt=0.5")]).unwrap();
    assert_eq!(o.edited, "(dt: 0.5, name: \"w\", duration: 1.0)");
    assert_eq!(o.locate(&["name"]).to_string(), "w.ron:1:2");
    assert_eq!(o.locate(&["dt"]).to_string(), "--set dt=0.5");
    assert_eq!(o.location_of(10).to_string(), "w.ron:1:2");
    assert_eq!(o.location_of(9).to_string(), "--set dt=0.5");
}

/// A file with no `( … )` outside comments cannot take a `--set`: a
/// located error with a help line, not a panic.
/// Kills overrides.rs:269:13 (`<` → `<=`: reads past the end).
#[test]
fn mutants_scenario_a_set_into_a_file_without_a_world_is_refused() {
    for text in ["// (not a world)\n", "name: 3", ""] {
        let e = Overridden::apply(Path::new("w.ron"), text, &[set("dt=0.5")]).unwrap_err();
        let e = e.to_string();
        assert!(
            e.starts_with("--set dt=0.5: cannot set `dt`: w.ron holds no world `( … )`")
                && e.contains("help: check the world file"),
            "{text:?}: {e}"
        );
    }
    // The same through the loader, from a real file.
    let dir = std::env::temp_dir().join(format!("dronesim-mutants-scenario-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("empty.ron");
    std::fs::write(&path, "// nothing here\n").unwrap();
    let e = Scenario::from_file_with(&path, &[set("dt=0.5")])
        .unwrap_err()
        .to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(e.contains("holds no world"), "{e}");
}
