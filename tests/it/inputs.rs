//! Bad input is rejected with a message that says where and what to do.

use crate::common::*;
use std::path::Path;

#[test]
fn the_reference_world_is_accepted() {
    let s = scenario(GOOD);
    assert_eq!(s.robot_count(), 6);
    assert_eq!(s.step_count(), 1000);
    // Named defaults.
    assert_eq!(s.controller.gain, 1.0);
    assert_eq!(s.record_stride, 10);
    assert_eq!(s.control_stride, None);
}

#[test]
fn offsets_that_do_not_sum_to_zero_are_rejected_with_their_sum() {
    let src = GOOD.replace(
        "Octahedron(radius: 1.0)",
        "Offsets([(1.5, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)])",
    );
    let e = load_error(&src);
    assert_eq!(
        e.lines().next().unwrap(),
        "bad.ron:5:5: formation offsets must sum to zero (the target is their centroid, §II); their sum is (0.5, 0, 0)"
    );
    assert!(e.contains("never re-centres them silently"), "{e}");
    // Without a target (law 23) the same offsets are fine.
    let no_target = src.replace("Static((2.0, 1.0, 0.0))", "None");
    scenario(&no_target);
}

#[test]
fn a_robot_count_mismatch_is_rejected() {
    let src = GOOD.replace("(1.0, 0.0, 1.0)]", "]");
    let e = load_error(&src);
    assert!(
        e.starts_with("bad.ron:5:5: the formation has 6 robots but `robots` has 5"),
        "{e}"
    );
}

#[test]
fn non_positive_dt_is_rejected_at_its_line() {
    for dt in ["0.0", "-0.001"] {
        let e = load_error(&GOOD.replace("dt: 0.001", &format!("dt: {dt}")));
        let v: f64 = dt.parse().unwrap();
        assert!(
            e.starts_with(&format!("bad.ron:4:5: `dt` must be a finite number > 0 s, got {v}")),
            "{e}"
        );
    }
}

#[test]
fn absurd_step_counts_are_rejected() {
    let e = load_error(&GOOD.replace("dt: 0.001", "dt: 1e-12"));
    assert!(
        e.starts_with("bad.ron:3:5: `duration` / `dt` = 1.000e12 steps is more than dronesim runs"),
        "{e}"
    );
}

#[test]
fn nan_values_are_rejected() {
    let e = load_error(&GOOD.replace("(2.0, 1.0, 0.0)", "(2.0, NaN, 0.0)"));
    assert!(
        e.starts_with("bad.ron:6:5: `target` must be finite, got (2, NaN, 0)"),
        "{e}"
    );
    let e = load_error(&GOOD.replace("duration: 1.0", "duration: NaN"));
    assert!(
        e.starts_with("bad.ron:3:5: `duration` must be a finite number > 0 s, got NaN"),
        "{e}"
    );
    let e = load_error(&GOOD.replace("radius: 1.0", "radius: inf"));
    assert!(
        e.contains("`formation.radius` must be a finite number > 0 m, got inf"),
        "{e}"
    );
}

#[test]
fn unknown_fields_are_rejected_with_ron_location() {
    let e = load_error(&GOOD.replace("dt: 0.001,", "dt: 0.001,\n    gian: 2.0,"));
    assert!(e.starts_with("bad.ron:5:"), "{e}");
    assert!(e.contains("gian"), "{e}");
    let e = load_error(&GOOD.replace("Octahedron(radius: 1.0)", "Octahedron(radius: 1.0, edge: 2.0)"));
    assert!(e.contains("edge"), "{e}");
}

#[test]
fn syntax_errors_point_at_the_place() {
    let e = load_error(&GOOD.replace("duration: 1.0,", "duration 1.0,"));
    assert!(e.starts_with("bad.ron:3:"), "{e}");
}

#[test]
fn sampled_periods_must_be_whole_steps() {
    let e = load_error(&GOOD.replace("dt: 0.001,", "dt: 0.001,\n    control_rate: 300.0,"));
    assert!(e.contains("is not a whole multiple of dt"), "{e}");
    let e = load_error(&GOOD.replace("dt: 0.001,", "dt: 0.001,\n    record: (every: 0.0015),"));
    assert!(
        e.contains("`record.every` = 0.0015 s is not a whole multiple of dt = 0.001 s"),
        "{e}"
    );
}

#[test]
fn feedforward_without_a_target_is_rejected() {
    let src = GOOD
        .replace("Static((2.0, 1.0, 0.0))", "None")
        .replace("dt: 0.001,", "dt: 0.001,\n    controller: (target_feedforward: true),");
    let e = load_error(&src);
    assert!(e.contains("`target_feedforward: true` needs a target"), "{e}");
}

#[test]
fn a_missing_world_file_is_reported() {
    let e = dronesim::scenario::Scenario::from_file(std::path::Path::new("no/such/world.ron")).unwrap_err();
    assert!(e.to_string().starts_with("cannot read no/such/world.ron"), "{e}");
}

/// Every validated field's error points at that field's own line and
/// column, and names it.
#[test]
fn each_bad_field_is_located_at_its_own_line() {
    let base = "(
  name: \"loc\",
  duration: 2.0,
  dt: 0.001,
  control_rate: 100.0,
  controller: (
    gain: 1.0,
    max_speed: 3.0,
    pursuit_order: Shape,
  ),
  formation: Octahedron(
    radius: 1.0,
  ),
  target: Sinusoid(
    center: (0.0, 0.0, 0.0),
    amplitude: (1.0, 0.0, 0.0),
    omega: (0.1, 0.0, 0.0),
  ),
  target_radius: 0.05,
  robot_radius: 0.05,
  robots: Random(
    count: 6,
    seed: 1,
    center: (0.0, 0.0, 0.0),
    half_extent: (1.0, 1.0, 1.0),
  ),
  record: (
    every: 0.01,
  ),
  comm_radius: 4.0,
  sensing: (
    noise_std: 0.0,
  ),
  avoidance: GainModulation(
    factor: 0.5,
    hold: 0.5,
    margin: 0.05,
  ),
  expect: (
    converged_by: 5.0,
    max_peak_speed: 5.0,
  ),
)";
    let cases = [
        ("duration: 2.0", "duration: -2.0", "`duration`"),
        ("dt: 0.001", "dt: 0.0", "`dt`"),
        ("control_rate: 100.0", "control_rate: 300.0", "control_rate"),
        ("gain: 1.0", "gain: -1.0", "`controller.gain`"),
        ("max_speed: 3.0", "max_speed: 0.0", "`controller.max_speed`"),
        (
            "pursuit_order: Shape",
            "pursuit_order: Given([0, 1, 2, 3, 4, 4])",
            "`controller.pursuit_order",
        ),
        ("radius: 1.0", "radius: -1.0", "`formation.radius`"),
        (
            "center: (0.0, 0.0, 0.0),\n    amplitude",
            "center: (0.0, NaN, 0.0),\n    amplitude",
            "`target.center`",
        ),
        ("target_radius: 0.05", "target_radius: 0.0", "`target_radius`"),
        ("robot_radius: 0.05", "robot_radius: -0.05", "`robot_radius`"),
        ("count: 6", "count: 0", "`robots.count`"),
        (
            "half_extent: (1.0, 1.0, 1.0)",
            "half_extent: (1.0, -1.0, 1.0)",
            "`robots.half_extent`",
        ),
        ("every: 0.01", "every: 0.0015", "`record.every`"),
        ("comm_radius: 4.0", "comm_radius: -4.0", "`comm_radius`"),
        ("noise_std: 0.0", "noise_std: -1.0", "`sensing.noise_std`"),
        ("factor: 0.5", "factor: 0.0", "`avoidance.factor`"),
        ("hold: 0.5", "hold: -1.0", "`avoidance.hold`"),
        ("margin: 0.05", "margin: -0.05", "`avoidance.margin`"),
        ("converged_by: 5.0", "converged_by: -5.0", "`expect.converged_by`"),
        ("max_peak_speed: 5.0", "max_peak_speed: 0.0", "`expect.max_peak_speed`"),
    ];
    // The base world itself is valid.
    dronesim::scenario::Scenario::from_source(Path::new("loc.ron"), base).unwrap_or_else(|e| panic!("{e}"));
    for (old, new, name) in cases {
        assert!(base.contains(old), "{old}");
        let src = base.replacen(old, new, 1);
        let e = dronesim::scenario::Scenario::from_source(Path::new("loc.ron"), &src).unwrap_err();
        let key = new.split(':').next().unwrap().trim();
        let (line, text) = src
            .lines()
            .enumerate()
            .find(|(_, l)| l.trim_start().starts_with(&format!("{key}:")) && l.contains(new.lines().next().unwrap()))
            .unwrap();
        let loc = e.location.clone().expect("located");
        assert_eq!(
            (loc.line, loc.col),
            (line + 1, text.find(key).unwrap() + 1),
            "{new}: {e}"
        );
        assert!(e.message.contains(name), "{new}: {e}");
    }
}

/// `sim::run::expected_rows` (the row count the CLI's streaming recorder
/// sizes its figure decimation by) against the rows a run actually
/// records, and the hand count: a row at step 0, one every
/// `record_stride` steps, and the last step's row when the stride does
/// not divide the step count (100 steps: stride 1 → 101, 10 → 11,
/// 7 → 14 + 1 + 1 = 16, 30 → 3 + 1 + 1 = 5, 100 → 2, 150 → 0 + 1 + 1 = 2).
#[test]
fn sim_run_expected_rows_are_the_rows_a_run_records() {
    for (stride, want) in [(1, 101), (10, 11), (7, 16), (30, 5), (100, 2), (150, 2)] {
        let mut s = scenario(GOOD);
        s.record_stride = stride;
        assert_eq!(s.step_count(), 100 * 10, "GOOD flies 1000 steps");
        s.duration /= 10.0;
        assert_eq!(s.step_count(), 100);
        let r = dronesim::sim::run::run(&s);
        assert_eq!(r.steps, 100, "stride {stride}");
        assert_eq!(r.rows_recorded, want, "stride {stride}: rows recorded");
        assert_eq!(dronesim::sim::run::expected_rows(&s), want, "stride {stride}");
    }
}

/// The rigid engine settings (`Rigid(solver_iterations, ccd,
/// prediction_distance)`): absent means rapier's defaults; each bad value
/// is located at its own field with a help line naming the default.
#[test]
fn rigid_engine_settings_are_optional_and_each_bad_value_is_located() {
    let base = "(
  name: \"engine\",
  duration: 1.0,
  dt: 0.001,
  dynamics: Rigid(
    vehicle: \"crazyflie\",
    solver_iterations: 2,
    ccd: true,
    prediction_distance: 0.002,
  ),
  formation: Octahedron(radius: 1.0),
  target: Static((0.0, 0.0, 0.0)),
  robots: Random(count: 6, seed: 1, center: (0.0, 0.0, 0.0), half_extent: (2.0, 2.0, 2.0)),
)";
    let s =
        dronesim::scenario::Scenario::from_source(&repo().join("engine.ron"), base).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (s.engine.solver_iterations, s.engine.ccd, s.engine.prediction_distance),
        (Some(2), Some(true), Some(0.002))
    );
    let plain = base
        .replace("    solver_iterations: 2,\n", "")
        .replace("    ccd: true,\n", "")
        .replace("    prediction_distance: 0.002,\n", "");
    let s =
        dronesim::scenario::Scenario::from_source(&repo().join("engine.ron"), &plain).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.engine, Default::default());
    let cases = [
        (
            "solver_iterations: 2",
            "solver_iterations: 0",
            7,
            "`dynamics.solver_iterations` must be a whole number from 1 to 64, got 0",
            "rapier's default is 4",
        ),
        (
            "solver_iterations: 2",
            "solver_iterations: 65",
            7,
            "got 65",
            "rapier's default is 4",
        ),
        (
            "prediction_distance: 0.002",
            "prediction_distance: 0.0",
            9,
            "`dynamics.prediction_distance` must be a number > 0 and ≤ 1 m, got 0",
            "rapier's default is 0.02 m",
        ),
        (
            "prediction_distance: 0.002",
            "prediction_distance: 1.5",
            9,
            "got 1.5",
            "0.002 m builds contacts only near touch",
        ),
        (
            "prediction_distance: 0.002",
            "prediction_distance: NaN",
            9,
            "got NaN",
            "rapier's default is 0.02 m",
        ),
    ];
    for (old, new, line, message, help) in cases {
        let e =
            dronesim::scenario::Scenario::from_source(&repo().join("engine.ron"), &base.replace(old, new)).unwrap_err();
        let loc = e.location.clone().expect("located");
        assert_eq!((loc.line, loc.col), (line, 5), "{new}: {e}");
        let text = e.to_string();
        assert!(e.message.contains(message), "{new}: {text}");
        assert!(text.contains("help: ") && text.contains(help), "{new}: {text}");
    }
    // The summary says which settings flew (resolved to rapier's defaults),
    // and says nothing for a world that sets none in the default build.
    let precision = if cfg!(feature = "f32-engine") { "f32" } else { "f64" };
    let set = base
        .replace("    ccd: true,\n", "")
        .replace("    prediction_distance: 0.002,\n", "");
    let s =
        dronesim::scenario::Scenario::from_source(&repo().join("engine.ron"), &set).unwrap_or_else(|e| panic!("{e}"));
    let e = simulate(&s.with_duration(0.01).unwrap())
        .summary
        .engine
        .expect("engine settings reported");
    assert_eq!(
        (e.solver_iterations, e.ccd, e.prediction_distance, e.precision),
        (2, false, 0.02, precision)
    );
    let s =
        dronesim::scenario::Scenario::from_source(&repo().join("engine.ron"), &plain).unwrap_or_else(|e| panic!("{e}"));
    let e = simulate(&s.with_duration(0.01).unwrap()).summary.engine;
    assert_eq!(e.map(|e| e.precision), (precision == "f32").then_some("f32"));
    // The Integrator has no engine: the fields are not part of it (ron rejects them).
    let e = load_error(&GOOD.replace("dt: 0.001,", "dt: 0.001, dynamics: Integrator(solver_iterations: 2),"));
    assert!(e.starts_with("bad.ron:"), "{e}");
}
