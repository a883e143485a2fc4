//! Issue 10: numbers that never lie. Convergence means settled, a diverging
//! run is never converged, and every rate in the summary comes with the
//! model it belongs to — checked against each model's prediction.

use crate::common::*;
use dronesim::scenario::Scenario;

fn gamma_ratio_rows(r: &dronesim::report::summary::RunReport) -> Vec<(f64, f64)> {
    let g0 = r.trajectory.rows[0].gamma;
    r.trajectory.rows.iter().map(|row| (row.t, row.gamma / g0)).collect()
}

/// K·h = 2.5 (validation rejects it; built here by hand to see the run):
/// every error grows by 1.5 per period while R flips, and γ dips below the
/// threshold on the way. A first crossing would call it converged; the
/// settled definition does not, and `converged_by` fails.
#[test]
fn a_dip_below_the_threshold_of_a_diverging_run_is_not_convergence() {
    let mut s = world("octahedron.ron");
    s.control_stride = Some(100); // h = 0.1 s
    s.controller.gain = 25.0;
    s.duration = 3.0;
    s.expect.converged_by = Some(3.0);
    let r = simulate(&s);
    let rows = gamma_ratio_rows(&r);
    assert!(
        rows.iter().any(|(_, g)| *g < 1e-6),
        "the run must dip below 1e-6 γ₀ to test this"
    );
    assert!(rows.last().unwrap().1 > 1.0, "and then grow");
    assert_eq!(r.summary.time_to_converge, None);
    assert_eq!(r.summary.gamma_max_after_converge, None);
    let v = r
        .summary
        .expectations
        .iter()
        .find(|v| v.name == "converged_by")
        .unwrap();
    assert!(!v.passed && v.detail.contains("did not settle"), "{v:?}");
}

/// The octahedron under law (6) held over h = 0.1 s (control stride 100)
/// at K = 1e6 for 30 s: a run that ends non-finite (the derivation is at
/// `sim_outcome_detail_names_what_diverged_and_the_help`).
fn diverging_octahedron() -> (Scenario, dronesim::RunReport) {
    let mut s = world("octahedron.ron");
    s.control_stride = Some(100);
    s.controller.gain = 1e6;
    s.duration = 30.0;
    let r = simulate(&s);
    (s, r)
}

/// A run that ends non-finite is never converged, whatever γ did before.
#[test]
fn a_non_finite_run_is_never_converged() {
    let (s, r) = diverging_octahedron();
    assert_eq!(r.summary.outcome, "non_finite");
    assert_eq!(r.summary.time_to_converge, None);
    // On the parsed values (serde_json writes NaN as null, so the text
    // never shows one): every null is a documented optional field or is
    // explained by the non-finite outcome, and every number is finite.
    crate::fuzz::assert_no_silent_non_finite(&r.summary);
    let v = serde_json::to_value(&r.summary).unwrap();
    assert_eq!(v["outcome"], "non_finite");
    assert!(
        v["time_to_converge"].is_null() && v["gamma_max_after_converge"].is_null(),
        "{v:#}"
    );
    // The steps it did fly are counted, and fewer than planned.
    assert!(
        r.summary.steps < s.step_count() && r.summary.simulated_time < s.duration,
        "{v:#}"
    );
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Integrator: the fitted rate is the model's, to round-off, for
/// continuous control (2K, 2K(N−1)) and for a zero-order hold
/// (−2 ln|1 − Kh|/h, here with K h = 0.25 and = 1.5, alternating).
#[test]
fn integrator_rates_match_their_models_exactly() {
    for (name, rate) in [("octahedron.ron", 2.0), ("line.ron", 2.0), ("formation_only.ron", 5.0)] {
        let r = simulate(&world(name));
        let th = &r.summary.theory;
        assert!(th.model.as_deref().unwrap().contains("continuous"), "{name}");
        assert_eq!(r.summary.theoretical_gamma_rate, Some(rate), "{name}");
        assert!(rel(r.summary.fitted_gamma_rate.unwrap(), rate) < 1e-6, "{name}");
        // Prop. 1 and (21): R constant, no pair ever farther than it started or should end.
        assert!(
            r.summary.rotation_drift_deg < 1e-6,
            "{name}: {}",
            r.summary.rotation_drift_deg
        );
        assert!(r.summary.inequality_21.max_violation.unwrap() < 1e-9, "{name}");
    }
    // Rows every 10 ms inside each 50 ms period: with K h = 0.25 the errors
    // shrink linearly between updates and the row fit matches to 1e-6; with
    // K h = 1.5 they pass through zero mid-period (γ dips between the
    // updates) and the row fit reads 0.06 % high (measured), so 0.5 % there.
    for (gain, rate_hz, tol) in [(5.0, 20.0, 1e-6), (30.0, 20.0, 5e-3)] {
        let mut s = world("octahedron.ron");
        s.control_stride = Some((1.0 / rate_hz / s.dt).round() as usize);
        s.controller.gain = gain;
        s.duration = 4.0;
        let h = 1.0 / rate_hz;
        let want = -2.0 * (1.0 - gain * h).abs().ln() / h;
        let r = simulate(&s);
        assert!(r.summary.theory.model.as_deref().unwrap().contains("zero-order hold"));
        assert!(rel(r.summary.theoretical_gamma_rate.unwrap(), want) < 1e-12);
        let fitted = r.summary.fitted_gamma_rate.unwrap();
        assert!(
            rel(fitted, want) < tol,
            "K h = {}: fitted {fitted}, model {want}",
            gain * h
        );
    }
}

/// A stretched octahedron (semi-axes 1.5, 1, 0.7 m: distinct singular
/// values, so A1 holds) around a static target at the origin, its start
/// 2 cm off along one axis in a pattern orthogonal to the rotations (robots
/// on ±x and ±y moved in z, on ±y and ±z moved in x, opposite pairs
/// opposite ways): the cross-covariance, hence R, stays exactly the same
/// and γ = γ₀ φ_a(t)² with φ_a that axis's response.
fn one_axis_world(vehicle: &str, k: f64, axis: char) -> String {
    let offs = [
        (1.5, 0.0, 0.0),
        (-1.5, 0.0, 0.0),
        (0.0, 1.0, 0.0),
        (0.0, -1.0, 0.0),
        (0.0, 0.0, 0.7),
        (0.0, 0.0, -0.7),
    ];
    let d = 0.02;
    let push: [f64; 6] = match axis {
        'z' => [d, d, -d, -d, 0.0, 0.0],
        _ => [0.0, 0.0, -d, -d, d, d],
    };
    let robots: Vec<String> = offs
        .iter()
        .zip(push)
        .map(|(o, p)| match axis {
            'z' => format!("({}, {}, {})", o.0, o.1, o.2 + p),
            _ => format!("({}, {}, {})", o.0 + p, o.1, o.2),
        })
        .collect();
    format!(
        r#"(name: "one_axis", duration: 20.0, dt: 0.001,
            dynamics: Rigid(vehicle: "vehicles/{vehicle}.ron"), control_rate: 100.0,
            controller: (gain: {k}), formation: Offsets([{}]),
            target: Static((0.0, 0.0, 0.0)), robots: Positions([{}]),
            record: (every: 0.01, replay: false))"#,
        offs.iter()
            .map(|o| format!("({}, {}, {})", o.0, o.1, o.2))
            .collect::<Vec<_>>()
            .join(", "),
        robots.join(", ")
    )
}

/// The vehicle's per-axis linearisation against unsaturated rigid runs of
/// both vehicles at K = 0.5, 1, 2: the run's tail rate matches the axis's
/// slowest eigenvalue within 1 % (measured −0.45 % to +0.38 %), for the
/// slowest axis of every case (so `theory.gamma_rate` is matched) and the
/// other axis where its tail can be read. Not read: the X500's horizontal
/// axis at K = 1, whose slowest pair oscillates with a period of 8.2 s,
/// longer than its decay to the floor (fewer than three peaks), so neither
/// fit method gives its envelope. (T2′) is off by up to 22 % here.
#[test]
fn rigid_rates_match_the_vehicles_linearisation() {
    for vehicle in ["crazyflie", "x500"] {
        for k in [0.5, 1.0, 2.0] {
            for axis in ['x', 'z'] {
                if vehicle == "x500" && k == 1.0 && axis == 'x' {
                    continue;
                }
                let r = simulate(&scenario(&one_axis_world(vehicle, k, axis)));
                let s = &r.summary;
                let th = &s.theory;
                let axes = th.axes.as_ref().expect("per-axis theory");
                let model = axes[usize::from(axis == 'z')].gamma_rate;
                let tail = s.tail_gamma_rate.expect("a tail");
                let sat = th.saturation.unwrap();
                eprintln!(
                    "{vehicle} K = {k} {axis}: tail {:.4} ({}), model {model:.4} ({:+.2} %), slowest {:.4}, (T2′) {:.4}, RMS ln γ {:?}",
                    tail.rate,
                    tail.method,
                    100.0 * (tail.rate / model - 1.0),
                    th.gamma_rate.unwrap(),
                    th.t2_prime_gamma_rate.unwrap(),
                    th.ln_gamma_rms_error
                );
                assert_eq!((sat.rotor_fraction, sat.tilt_fraction), (0.0, 0.0), "unsaturated");
                assert!(s.rotation_stayed_constant, "{}", s.rotation_drift_deg);
                assert!(
                    rel(tail.rate, model) < 0.01,
                    "{vehicle} K = {k} {axis}: tail {} vs {model}",
                    tail.rate
                );
                assert!(th.gamma_rate.unwrap() <= model + 1e-12);
            }
        }
    }
}

/// The shipped rigid worlds: the per-axis model names itself, the tail rate
/// and the whole curve are compared with it, and where actuators saturate
/// the reason says so with the fractions.
#[test]
fn shipped_rigid_worlds_compare_tail_and_curve_with_the_model() {
    for name in ["octahedron_rigid.ron", "line_rigid.ron", "formation_only_rigid.ron"] {
        let r = simulate(&world(name));
        let s = &r.summary;
        let th = &s.theory;
        assert!(
            th.model
                .as_deref()
                .unwrap()
                .starts_with("rigid, the vehicle's linearisation"),
            "{name}"
        );
        assert_eq!(th.gamma_rate_over_fit_window, None, "{name}: deprecated for rigid");
        let sat = th.saturation.unwrap();
        eprintln!(
            "{name}: tail {:?}, theory {:.4}, tail error {:?}, RMS ln γ {:?}, (T2′) {:?}, sat {sat:?}, drift {}",
            s.tail_gamma_rate,
            th.gamma_rate.unwrap(),
            th.tail_rate_error,
            th.ln_gamma_rms_error,
            th.t2_prime_gamma_rate,
            s.rotation_drift_deg
        );
        assert!(th.tail_rate_error.is_some() && th.ln_gamma_rms_error.is_some());
        if sat.rotor_fraction > 0.0 || sat.tilt_fraction > 0.0 {
            assert!(th.reason.as_deref().unwrap().contains("actuators at a limit"), "{name}");
        }
        assert!(!s.rotation_stayed_constant || name.starts_with("line"));
    }
}

/// Moving target without feed-forward: the predicted floor γ_ss(t) =
/// 2M‖e_ss(t)‖², averaged over the last third of the run, against the
/// measured mean there. Measured: integrator +0.05 %, rigid +0.19 %; the
/// tolerance, 1 %, covers the neglected transient and, for rigid, the
/// model's lags. With feed-forward the static-target rate comes back.
#[test]
fn a_moving_target_leaves_the_predicted_floor() {
    for name in ["cube_moving.ron", "cube_moving_rigid.ron"] {
        let r = simulate(&world(name));
        let th = &r.summary.theory;
        assert_eq!(r.summary.theoretical_gamma_rate, None, "{name}: a floor, not a rate");
        assert!(th.reason.as_deref().unwrap().contains("floor"));
        let predicted = th.gamma_floor_mean_last_third.unwrap();
        let measured = r.summary.gamma_mean_last_third.unwrap();
        eprintln!("{name}: floor predicted {predicted:.6e}, measured {measured:.6e}");
        assert!(
            rel(measured, predicted) < 0.01,
            "{name}: measured {measured}, predicted {predicted}"
        );
    }
    let mut s = world("cube_moving.ron");
    s.controller.target_feedforward = true;
    s.duration = 5.0;
    let r = simulate(&s);
    assert_eq!(r.summary.theoretical_gamma_rate, Some(4.0));
    assert!(rel(r.summary.fitted_gamma_rate.unwrap(), 4.0) < 1e-6);
}

/// No model, no number: null with the reason.
#[test]
fn without_a_model_the_rate_is_null_with_a_reason() {
    let r = simulate(&world("cyclic_pursuit.ron"));
    assert_eq!(r.summary.theoretical_gamma_rate, None);
    assert!(r.summary.theory.model.is_none());
    assert!(r.summary.theory.reason.as_deref().unwrap().contains("cyclic pursuit"));
    let s = scenario(
        "(name: \"gm\", duration: 2.0, control_rate: 100.0, robot_radius: 0.05, avoidance: GainModulation(),
          formation: Octahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
          robots: Random(count: 6, seed: 3, center: (0.0, 0.0, 0.0), half_extent: (2.0, 2.0, 2.0)))",
    );
    let r = simulate(&s);
    assert_eq!(r.summary.theoretical_gamma_rate, None);
    assert!(r.summary.theory.reason.as_deref().unwrap().contains("avoidance"));
}

/// §V-B beyond the integrator: (21) makes a desired edge present at t = 0
/// unlosable on the integrator, but the rigid law-(23) overshoot breaks
/// (21) (measured 0.18 m for r1–r3), and with a communication radius just
/// above the pair's bound the edge is lost — and reported.
#[test]
fn a_rigid_overshoot_loses_a_desired_edge_that_the_integrator_keeps() {
    let s = world("formation_only_rigid.ron");
    let r = simulate(&s);
    let b = &r.summary.inequality_21;
    let (i, j) = b.worst_pair.unwrap();
    let violation = b.max_violation.unwrap();
    assert!(violation > 0.1, "{violation}");
    let bound = (s.robots[i] - s.robots[j])
        .norm()
        .max((s.offsets[i] - s.offsets[j]).norm());
    let radius = bound + 0.5 * violation;
    let mut rigid = s.clone();
    rigid.comm_radius = Some(radius);
    let c = simulate(&rigid).summary.connectivity.unwrap();
    // Lost edges are, by definition, desired and present at t = 0.
    assert!(c.lost_desired_edges.contains(&(i, j)), "{c:?}");
    // The integrator flying the same world with the same radius keeps every edge.
    let mut integ = world("formation_only.ron");
    integ.comm_radius = Some(radius);
    let c = simulate(&integ).summary.connectivity.unwrap();
    assert!(c.lost_desired_edges.is_empty(), "{c:?}");
}

/// Cyclic pursuit (Fig. 7) settles into a relative equilibrium: a fixed
/// shape turning at a constant rate. Against the derived one
/// (`theory.pursuit`; closed form for the octahedron in its pursuit order:
/// ω = K_p sin 60° = 0.4330 rad/s about (1,1,1)/√3, every robot at
/// √((α² + 2β²)/3) = 0.7141 m with α = 1/2, β = 4/5), measured over the
/// last 5 s of the 20-s Fig. 7 world: distances and turn rate within 1e-4
/// (measured errors below 1e-6; the tolerance leaves room for RK4 and the
/// e^{−15} transient). The same for the paper's index order (three links
/// across the octahedron) and for the tangent-only term.
#[test]
fn cyclic_pursuit_settles_where_the_derivation_says() {
    use nalgebra::{Matrix3, Rotation3};
    let base = std::fs::read_to_string(repo().join("worlds/cyclic_pursuit.ron")).unwrap();
    for (variant, extra) in [
        ("shape order", ""),
        ("index order", "pursuit_order: Index, "),
        ("tangent", "pursuit_mode: Tangent, "),
    ] {
        let src = base.replace("controller: (", &format!("controller: ({extra}"));
        let r = simulate(&scenario(&src));
        let th = r
            .summary
            .theory
            .pursuit
            .as_ref()
            .unwrap_or_else(|| panic!("{variant}: no pursuit theory"));
        if variant == "shape order" {
            assert!((th.angular_rate - 0.5 * 3f64.sqrt() / 2.0).abs() < 1e-9, "{th:?}");
            let radius = ((0.25 + 2.0 * 0.64) / 3.0f64).sqrt();
            assert!(
                (th.radius_min - radius).abs() < 1e-9 && (th.radius_max - radius).abs() < 1e-9,
                "{th:?}"
            );
        }
        let rows: Vec<_> = r.trajectory.rows.iter().filter(|row| row.t >= 15.0).collect();
        let (first, last) = (rows[0], rows[rows.len() - 1]);
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for row in &rows {
            for q in &row.robots {
                let d = (q - row.target.unwrap()).norm();
                lo = lo.min(d);
                hi = hi.max(d);
            }
        }
        let turn: Matrix3<f64> = first.rotation.transpose() * last.rotation;
        let (axis, angle) = Rotation3::from_matrix_unchecked(turn).axis_angle().unwrap();
        let rate = angle / (last.t - first.t);
        eprintln!(
            "{variant}: radius {lo:.6}–{hi:.6} m (theory {:.6}–{:.6}), rate {rate:.6} rad/s (theory {:.6}), axis {:?} (theory {:?})",
            th.radius_min, th.radius_max, th.angular_rate, axis.into_inner(), th.axis
        );
        assert!(
            (lo - th.radius_min).abs() < 1e-4 && (hi - th.radius_max).abs() < 1e-4,
            "{variant}"
        );
        assert!(
            (rate - th.angular_rate).abs() < 1e-4,
            "{variant}: {rate} vs {}",
            th.angular_rate
        );
        assert!((axis.into_inner() - th.axis).norm() < 1e-4, "{variant}");
    }
}

/// The sampled law's messages, checked on the octahedron (K = 1) below and
/// above K·h = 1.588: K·h = 1 is said to be deadbeat (and R stays constant,
/// (21) holds); for 1 < K·h < 2 the warning says R's constancy depends on
/// the start and (21) may be lost — and it is what happens: R constant at
/// 1.5 and 1.588 (measured drift 0), flipped by 180° at 1.6, (21) broken by
/// 0.245 m at 1.5. `rotation_stayed_constant` reports it.
#[test]
fn sampled_control_messages_match_the_octahedron_below_and_above_1_588() {
    let src = std::fs::read_to_string(repo().join("worlds/octahedron.ron")).unwrap();
    for (kh, constant) in [(1.0, true), (1.5, true), (1.588, true), (1.6, false)] {
        let world = src.replace("duration: 10.0", "duration: 40.0").replace(
            "    controller: (gain: 1.0,",
            &format!("    control_rate: {},\n    controller: (gain: 1.0,", 1.0 / kh),
        );
        assert_ne!(world, src);
        let s = Scenario::from_source(&repo().join("worlds/octahedron_sampled.ron"), &world).unwrap();
        let warning = s.warnings.join("\n");
        if kh == 1.0 {
            assert!(
                warning.contains("deadbeat") && !warning.contains("changes sign"),
                "{warning}"
            );
        } else {
            assert!(
                warning.contains("depends on the start") && warning.contains("(21) and connectivity may be lost"),
                "{warning}"
            );
        }
        let r = simulate(&s);
        let sum = &r.summary;
        assert_eq!(
            sum.rotation_stayed_constant, constant,
            "K·h = {kh}: drift {}",
            sum.rotation_drift_deg
        );
        if !constant {
            assert!(
                (sum.rotation_drift_deg - 180.0).abs() < 1e-6,
                "{}",
                sum.rotation_drift_deg
            );
        }
        let v21 = sum.inequality_21.max_violation.unwrap();
        if kh == 1.0 {
            assert!(v21 < 1e-9, "{v21}");
        } else if kh == 1.5 {
            assert!((v21 - 0.245).abs() < 1e-3, "{v21}");
        }
    }
}

/// Issue 24 (a dash is not a reason): the integrator's "rate vs model" line
/// compares its tail rate and its whole γ(t) with the model — continuous
/// control γ₀e^(−2κt); held over h, each error × (1 − κh) per period and
/// (1 − κ(t − kh)) inside it — and says why (T2′) does not apply; the same
/// null + reason in summary.json. Measured: tail error 1.2e-12, RMS of
/// ln γ 2.3e-12 (continuous); at K·h = 0.5 the tail error is −0.04 % (the
/// tail's last decade) and the RMS still ~0.
#[test]
fn issue_24_the_integrator_compares_tail_and_curve_and_says_why_not_t2_prime() {
    for (stride, rms_tol) in [(None, 1e-9), (Some(10), 1e-9), (Some(500), 1e-9)] {
        let mut s = world("octahedron.ron");
        s.control_stride = stride;
        let r = simulate(&s);
        let th = &r.summary.theory;
        let tail = th
            .tail_rate_error
            .unwrap_or_else(|| panic!("{stride:?}: tail rate vs theory"));
        assert!(tail.abs() < 1e-3, "{stride:?}: tail rate error {tail}");
        let rms = th.ln_gamma_rms_error.unwrap();
        assert!(rms < rms_tol, "{stride:?}: whole-curve RMS {rms}");
        let why = th.null_reasons.as_ref().unwrap();
        assert!(
            why["t2_prime_gamma_rate"].contains("integrator has no vehicle loop"),
            "{why:?}"
        );
        assert_eq!(why.len(), 1, "only (T2′) is null: {why:?}");
        let text = dronesim::report::text::format_summary(&r.summary);
        let line = text.lines().find(|l| l.contains("rate vs model")).unwrap();
        assert!(!line.contains(" -;") && !line.ends_with(" -"), "a bare dash: {line}");
        assert!(
            line.contains("vs theory +0.00 %") || line.contains("vs theory -0.0"),
            "{line}"
        );
        assert!(
            line.contains("(T2′) n/a ((T2′) is the rigid-vehicle approximation"),
            "{line}"
        );
    }
    // A floor, not a rate: every comparison null, each with its reason.
    let r = simulate(&world("cube_moving.ron"));
    let th = &r.summary.theory;
    assert!(th.tail_rate_error.is_none() && th.ln_gamma_rms_error.is_none());
    let why = th.null_reasons.as_ref().unwrap();
    assert!(why["tail_rate_error"].contains("no theory rate"), "{why:?}");
    assert!(why["ln_gamma_rms_error"].contains("floor"), "{why:?}");
    let text = dronesim::report::text::format_summary(&r.summary);
    let line = text.lines().find(|l| l.contains("rate vs model")).unwrap();
    assert!(line.contains("vs theory n/a (no theory rate"), "{line}");
}

/// Issue 24, done-when line 2: a Crazyflie world at K = 15 and 100 Hz
/// (K·h = 0.15, far inside the integrator's K·h < 2) is rejected at load,
/// located at controller.gain, with the gain that works in `help:`
/// (critical κ 12.196 1/s, so ≤ 12.196/1.25 = 9.757). Mutation: the
/// load-time check answering Ok(None) (no stability check, the bug) lets
/// the world load and fails this test.
#[test]
fn issue_24_a_crazyflie_at_k_15_and_100_hz_is_rejected_with_a_gain_that_works() {
    let src = "(name: \"k15\", duration: 2.0, dt: 0.001,
    dynamics: Rigid(vehicle: \"crazyflie\"), control_rate: 100.0,
    controller: (gain: 15.0),
    formation: Octahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
    robots: Random(count: 6, seed: 3, center: (0.0, 0.0, 0.0), half_extent: (2.0, 2.0, 2.0)))";
    let err = load_error(src);
    assert!(err.contains("bad.ron:3:"), "located at controller.gain: {err}");
    assert!(
        err.contains("cannot fly this gain") && err.contains("horizontal"),
        "{err}"
    );
    assert!(err.contains("use controller.gain ≤ 9.757"), "{err}");
    // A gain below the one it names loads without a near-limit warning.
    let ok = Scenario::from_source(std::path::Path::new("ok.ron"), &src.replace("gain: 15.0", "gain: 9.7"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        !ok.warnings.iter().any(|w| w.contains("stability limit")),
        "{:?}",
        ok.warnings
    );
}

/// How a non-finite run is reported (`sim::outcome`, `sim::dynamics`):
/// the robot, what diverged and a help line, in `outcome_detail`. Law (6)
/// held over h = 0.1 s at K = 1e6: the command held from an update moves
/// each error linearly, by the factor 1 − K (t − t_k), so a period
/// multiplies it by −99 999 and its first 1 ms step by −999. The errors
/// (≈ 1 m at the start) are ≈ 1e150 m at t = 3.0 s (γ, a sum of ~100
/// squares, ≈ 1e302: finite) and ≈ 1e153 m one step later, where their
/// squares overflow γ: the cost check fires at t = 3.001 s, long before a
/// position is non-finite.
#[test]
fn sim_outcome_detail_names_what_diverged_and_the_help() {
    let (_, r) = diverging_octahedron();
    assert_eq!(r.summary.outcome, "non_finite");
    let detail = r.summary.outcome_detail.clone().expect("a detail");
    let (head, help) = detail.split_once("\n  help: ").expect("a help line");
    assert!(head.starts_with("robot r"), "{detail}");
    assert!(
        head.ends_with("'s distance to the others overflowed the cost γ at t = 3.001 s"),
        "{detail}"
    );
    assert_eq!(
        help,
        "the controller diverged: try a smaller dt, a lower gain, or a higher control_rate"
    );
}
