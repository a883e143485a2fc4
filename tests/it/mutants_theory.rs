//! Issue 29 item 4, round 5 (group "theory"): the theory numbers of
//! `theory::{mod, integrator, rigid}` checked against closed forms and
//! their documented null-with-a-reason cases, where the other tests only
//! read them loosely. Each test names the mutants it was written for in its
//! commit.

use crate::common::*;
use dronesim::internals::target::TargetMotion;
use dronesim::scenario::Scenario;
use nalgebra::Vector3;

fn short(name: &str, duration: f64) -> Scenario {
    let mut s = world(name);
    s.duration = duration;
    s.expect = Default::default();
    s
}

fn reason(r: &dronesim::RunReport) -> String {
    r.summary.theory.reason.clone().unwrap_or_default()
}

/// Law (6) held over h = 1 s at K = 1: κh = 1, deadbeat. The hold model
/// has no rate (−2 ln|1 − κh|/h is infinite) and says why; the model names
/// the period. Sensing noise on a continuous run keeps the rate 2K and the
/// reason is the noise note.
#[test]
fn integrator_deadbeat_and_noise_reasons() {
    let mut s = short("octahedron.ron", 2.5);
    s.control_stride = Some(1000);
    let r = simulate(&s);
    let th = &r.summary.theory;
    assert!(
        th.model.as_deref().unwrap().contains("zero-order hold at h = 1 s"),
        "{th:?}"
    );
    assert_eq!(th.gamma_rate, None);
    assert!(reason(&r).contains("deadbeat (κh = 1)"), "{th:?}");
    let mut s = short("octahedron.ron", 1.0);
    s.sensing_noise = Some((0.01, 7));
    let r = simulate(&s);
    assert_eq!(r.summary.theory.gamma_rate, Some(2.0));
    assert!(
        reason(&r).contains("sensing noise (σ = 0.01 m)"),
        "{:?}",
        r.summary.theory
    );
}

/// γ = γ₀ e^{−2Kt} at K = 5 reaches 1e-12 γ₀ at t = 2.76 s and then the
/// round-off floor of the positions (errors ~1e-16 m): the whole-curve
/// error is defined over the rows with γ ≥ 1e-12 γ₀ only, where the run
/// follows the model to round-off. Rows below that (the floor, where
/// ln γ_model keeps falling at −10/s) would make it O(10).
#[test]
fn integrator_whole_curve_error_stops_at_1e_12_gamma0() {
    let mut s = short("octahedron.ron", 8.0);
    s.controller.gain = 5.0;
    let r = simulate(&s);
    let rows = &r.trajectory.rows;
    let g0 = rows[0].gamma;
    assert!(rows.last().unwrap().gamma < 1e-20 * g0, "the run must reach round-off");
    let rms = r.summary.theory.ln_gamma_rms_error.unwrap();
    assert!(rms < 1e-6, "{rms}");
    // The same run's rows above 1e-12 γ₀ against e^{−10 t}, computed here.
    let mut worst = 0.0f64;
    for row in rows.iter().filter(|row| row.gamma >= 1e-12 * g0) {
        worst = worst.max(((row.gamma / g0).ln() + 10.0 * row.t).abs());
    }
    assert!(worst < 1e-6, "{worst}");
}

/// (T4) for the Fig. 5 target (cube_moving: K = 2, M = 8 robots, no drift,
/// A = (1, 0.8, 0.3), ω = (0.2, 0.3, 0.25)): γ̄ = 2M Σ ½ (A ω)²/(K² + ω²),
/// computed here; with a control period the model says the floor is the
/// continuous-time one (ωh ≪ 1), without one it does not.
#[test]
fn integrator_moving_floor_is_t4_and_names_its_approximation() {
    let s = short("cube_moving.ron", 2.0);
    let r = simulate(&s);
    let th = &r.summary.theory;
    let (a, w) = ([1.0f64, 0.8, 0.3], [0.2f64, 0.3, 0.25]);
    let t4: f64 = 2.0
        * 8.0
        * (0..3)
            .map(|i| 0.5 * (a[i] * w[i]).powi(2) / (4.0 + w[i] * w[i]))
            .sum::<f64>();
    let got = th.gamma_floor_mean.unwrap();
    assert!((got / t4 - 1.0).abs() < 1e-12, "{got} vs (T4) {t4}");
    assert!(!th.model.as_deref().unwrap().contains("ωh ≪ 1"), "{th:?}");
    assert_eq!(reason(&r), "no decay rate: γ settles at a floor");
    let mut held = s.clone();
    held.control_stride = Some(10);
    let r = simulate(&held);
    let th = &r.summary.theory;
    assert!(
        th.model
            .as_deref()
            .unwrap()
            .ends_with("e = −v/(s + κ) (continuous-time, ωh ≪ 1)"),
        "{th:?}"
    );
    assert!((th.gamma_floor_mean.unwrap() / t4 - 1.0).abs() < 1e-12);
}

/// A Waypoints target at 0.5 m/s: the constant-speed floor 2M v²/K²
/// (M = 6, K = 1: 3.0), said to be the floor while the target moves.
#[test]
fn integrator_waypoint_floor_is_the_constant_speed_lag() {
    let mut s = short("octahedron.ron", 3.0);
    s.target = TargetMotion::Waypoints {
        points: vec![Vector3::new(2.0, 1.0, 0.0), Vector3::new(2.0, 11.0, 0.0)],
        speed: 0.5,
    };
    let r = simulate(&s);
    let th = &r.summary.theory;
    assert!(
        (th.gamma_floor_mean.unwrap() - 2.0 * 6.0 * 0.25).abs() < 1e-12,
        "{th:?}"
    );
    assert!((th.gamma_floor_mean_last_third.unwrap() - 3.0).abs() < 1e-12, "{th:?}");
    assert!(
        reason(&r).contains("the constant-speed floor, while the target moves"),
        "{th:?}"
    );
}

/// `theory.pursuit` only where its model holds: nothing without pursuit;
/// with pursuit, nothing on rigid vehicles, under a control period, with
/// max_speed or with feed-forward (the reason then says it is derived only
/// for the integrator under continuous control around a static target).
#[test]
fn pursuit_theory_only_where_its_model_holds() {
    let r = simulate(&short("octahedron.ron", 0.5));
    assert!(r.summary.theory.model.is_some() && r.summary.theory.pursuit.is_none());
    let base = short("cyclic_pursuit.ron", 0.3);
    assert!(simulate(&base).summary.theory.pursuit.is_some());
    let mut held = base.clone();
    held.control_stride = Some(10);
    let mut capped = base.clone();
    capped.controller.max_speed = Some(5.0);
    let mut ff = base.clone();
    ff.controller.target_feedforward = true;
    let mut rigid = short("cyclic_pursuit_rigid.ron", 0.3);
    rigid.controller.cyclic_pursuit = base.controller.cyclic_pursuit;
    for (what, s) in [
        ("held", held),
        ("max_speed", capped),
        ("feed-forward", ff),
        ("rigid", rigid),
    ] {
        let r = simulate(&s);
        assert!(r.summary.theory.pursuit.is_none(), "{what}");
        assert!(
            reason(&r).contains("derived only for the integrator"),
            "{what}: {}",
            reason(&r)
        );
    }
}

/// Remark 1: robots starting on a line (A has rank 1, so A1 fails) under
/// a non-collinear layout leave R ambiguous: no rate, the reason says so.
/// The same start under a collinear layout (line.ron, where R is never
/// unique about the line and does not matter) keeps the rate 2K. A law-(6)
/// layout that is collinear without the target but not with it (robots at
/// (1, 1, 0), (2, 1, 0), (3, 1, 0) from the target) is not collinear: the
/// line start is degenerate there too.
#[test]
fn a_degenerate_start_has_no_rate() {
    let on_line = |s: &mut Scenario| {
        let t = s.target.position(0.0).unwrap();
        for (i, q) in s.robots.iter_mut().enumerate() {
            *q = t + Vector3::new(1.0 + i as f64, 0.0, 0.0);
        }
    };
    let mut s = short("octahedron.ron", 0.3);
    on_line(&mut s);
    let r = simulate(&s);
    assert_eq!(r.summary.theory.gamma_rate, None);
    assert!(
        reason(&r).contains("degenerate start (assumption A1 fails at t = 0)"),
        "{}",
        reason(&r)
    );
    let mut line = short("line.ron", 0.3);
    on_line(&mut line);
    let r = simulate(&line);
    assert!(r.summary.theory.gamma_rate.is_some(), "{}", reason(&r));
    let mut off = short("octahedron.ron", 0.3);
    off.offsets = vec![
        Vector3::new(1.0, 1.0, 0.0),
        Vector3::new(2.0, 1.0, 0.0),
        Vector3::new(3.0, 1.0, 0.0),
    ];
    off.robots.truncate(3);
    on_line(&mut off);
    let r = simulate(&off);
    assert_eq!(r.summary.theory.gamma_rate, None, "{}", reason(&r));
    assert!(reason(&r).contains("degenerate start"), "{}", reason(&r));
}

/// Where no model applies to a rigid run, the actuators' saturation is
/// still reported (max_speed on the rigid octahedron).
#[test]
fn an_inapplicable_rigid_run_still_reports_saturation() {
    let mut s = short("octahedron_rigid.ron", 0.5);
    s.controller.max_speed = Some(0.5);
    let r = simulate(&s);
    let th = &r.summary.theory;
    assert!(th.model.is_none() && reason(&r).contains("max_speed"), "{th:?}");
    assert!(th.saturation.is_some(), "{th:?}");
}
