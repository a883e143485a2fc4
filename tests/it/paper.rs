//! The paper's own claims, checked against full simulation runs of our code.

use crate::common::*;
use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3};

/// Closed form (20): q_ij(t) = q_ij(0) e^{−Kt} + R₀ c_ij (1 − e^{−Kt}), for
/// every ordered pair of agents (robots and target), at every recorded row.
#[test]
fn closed_form_20_matches_simulated_relative_vectors() {
    let s = world("octahedron.ron");
    let k = s.controller.gain;
    let r = simulate(&s);
    let c = layout(&s);
    let q0 = agents(&r.trajectory.rows[0]);
    let r0 = r.trajectory.rows[0].rotation;
    let mut worst: f64 = 0.0;
    for row in &r.trajectory.rows {
        let q = agents(row);
        let e = (-k * row.t).exp();
        for i in 0..q.len() {
            for j in 0..q.len() {
                let predicted = (q0[i] - q0[j]) * e + r0 * (c[i] - c[j]) * (1.0 - e);
                worst = worst.max(((q[i] - q[j]) - predicted).norm());
            }
        }
    }
    assert!(worst <= 1e-6, "closed form (20) off by {worst:e} m");
}

/// Prop. 1: with A1 holding, R stays at R₀, and γ(t) = γ₀ e^{−2Kt}.
/// Derivation: (19) gives q_ij − R₀c_ij = e^{−Kt}(q_ij(0) − R₀c_ij) for
/// every pair, and γ is the sum of their squared norms, so γ ∝ e^{−2Kt}.
#[test]
fn rotation_is_constant_and_gamma_decays_at_twice_the_gain() {
    for gain in [1.0, 2.5] {
        let mut s = world("octahedron.ron");
        s.controller.gain = gain;
        let r = simulate(&s);
        let first = &r.trajectory.rows[0];
        let ctl = dronesim::control::enclosing::Controller::new(s.controller.clone(), s.law, s.offsets.clone());
        let k0 = ctl.rotation(&first.robots, first.target);
        assert!(
            k0.satisfies_a1(1e-6),
            "A1 must hold for this start: {:?}",
            k0.singular_values
        );
        let g0 = first.gamma;
        for row in &r.trajectory.rows {
            if row.gamma < 1e-9 * g0 {
                break;
            }
            let drift = (row.rotation - first.rotation).norm();
            assert!(drift < 1e-9, "R moved by {drift:e} at t = {}", row.t);
            let expected = g0 * (-2.0 * gain * row.t).exp();
            assert_relative_eq!(row.gamma, expected, max_relative = 1e-6);
        }
        let fitted = r.summary.fitted_gamma_rate.unwrap();
        assert_relative_eq!(fitted, 2.0 * gain, max_relative = 1e-6);
        assert_eq!(r.summary.theoretical_gamma_rate, Some(2.0 * gain));
        // γ < 1e-6 γ₀ first at ln(1e6)/(2K), to the step.
        let t_conv = r.summary.time_to_converge.unwrap();
        assert!((t_conv - 1e6f64.ln() / (2.0 * gain)).abs() <= s.dt + 1e-12);
    }
}

/// Inequality (21): ‖q_ij(t)‖ ≤ max(‖q_ij(t₀)‖, ‖c_ij‖) for every pair
/// (robots and target) at every recorded row (every 10 ms), with t₀ = 0.
#[test]
fn inequality_21_holds_for_every_pair_at_every_step() {
    for name in ["octahedron.ron", "line.ron"] {
        let s = world(name);
        let r = simulate(&s);
        let c = layout(&s);
        let q0 = agents(&r.trajectory.rows[0]);
        for row in &r.trajectory.rows {
            let q = agents(row);
            for i in 0..q.len() {
                for j in i + 1..q.len() {
                    let bound = (q0[i] - q0[j]).norm().max((c[i] - c[j]).norm());
                    let d = (q[i] - q[j]).norm();
                    assert!(
                        d <= bound + 1e-9,
                        "{name}: pair ({i},{j}) at t = {}: {d} > {bound}",
                        row.t
                    );
                }
            }
        }
    }
}

/// Problem 1 is solved: the target ends at the robots' centroid and every
/// final relative vector equals R₀ c_ij — not its mirror image −R₀ c_ij, and
/// with R₀ a proper rotation (a sign slip in q_ij or c_ij shows up here).
#[test]
fn target_ends_at_the_centroid_and_the_formation_is_r0_c() {
    let mut s = world("octahedron.ron");
    s.duration = 20.0; // e^{−20} leaves < 1e-8 m of the initial error
    let r = simulate(&s);
    let last = r.trajectory.rows.last().unwrap();
    let r0 = r.trajectory.rows[0].rotation;
    assert_relative_eq!(r0.determinant(), 1.0, epsilon = 1e-12);
    let target = last.target.unwrap();
    assert_relative_eq!(target, Vector3::new(2.0, 1.0, 0.0));
    let centroid = last.robots.iter().sum::<Vector3<f64>>() / last.robots.len() as f64;
    assert!(
        (centroid - target).norm() < 1e-7,
        "centroid {centroid} vs target {target}"
    );
    for (q, c) in last.robots.iter().zip(&s.offsets) {
        let rel = q - target;
        assert!((rel - r0 * c).norm() < 1e-7, "q_i − q_N = {rel}, R₀c_i = {}", r0 * c);
        assert!((rel + r0 * c).norm() > 1.9, "mirrored formation");
    }
    // And the run converged: γ < 1e-6 γ₀ within the 20 s.
    assert!(r.summary.time_to_converge.is_some());
}

/// §III: no common frame is needed. Robots in random local frames (each
/// computing its own R from rotated measurements) produce the same global
/// trajectories as the Global run, to 1e-9.
#[test]
fn local_frames_reproduce_global_trajectories() {
    let cases = [
        (1, "", "Static((0.5, 0.0, 1.0))"),
        (2, ", cyclic_pursuit: 0.4", "Static((-1.0, 2.0, 0.0))"),
        (
            3,
            ", max_speed: 1.5",
            "Sinusoid(center: (0.0, 0.0, 0.0), amplitude: (1.0, 0.5, 0.2), omega: (0.5, 0.3, 0.8))",
        ),
        (
            4,
            ", target_feedforward: true",
            "Waypoints(points: [(0.0, 0.0, 0.0), (2.0, 1.0, 0.0), (2.0, 1.0, 1.0)], speed: 0.6)",
        ),
        (5, "", "None"),
    ];
    for (seed, extra, target) in cases {
        let global = simulate(&random_world(seed, "Global", extra, target));
        let local = simulate(&random_world(
            seed,
            &format!("Local(seed: {})", 100 + seed),
            extra,
            target,
        ));
        assert_eq!(global.trajectory.rows.len(), local.trajectory.rows.len());
        let mut worst: f64 = 0.0;
        for (g, l) in global.trajectory.rows.iter().zip(&local.trajectory.rows) {
            for (a, b) in g.robots.iter().zip(&l.robots) {
                worst = worst.max((a - b).norm());
            }
        }
        assert!(
            worst <= 1e-9,
            "seed {seed}: local frames differ from global by {worst:e} m"
        );
        // The robots really moved (the comparison is not vacuous).
        let moved = (global.trajectory.rows.last().unwrap().robots[0] - global.trajectory.rows[0].robots[0]).norm();
        assert!(moved > 0.05, "seed {seed}: robot 0 moved only {moved}");
    }
}

/// Fig. 4 and Remark 1: a planar start forming a line (rank A ≤ 1
/// throughout) and a start with every agent collinear both converge, with
/// no NaN anywhere.
#[test]
fn planar_and_collinear_starts_converge_without_nan() {
    let line = world("line.ron");
    let collinear = scenario(
        "(name: \"collinear\", duration: 10.0, dt: 0.001, formation: Octahedron(radius: 1.0),
          target: Static((1.0, 1.0, 1.0)),
          robots: Positions([(-2.0, -2.0, -2.0), (-1.0, -1.0, -1.0), (0.0, 0.0, 0.0), (2.0, 2.0, 2.0), (3.0, 3.0, 3.0), (4.0, 4.0, 4.0)]))",
    );
    for s in [line, collinear] {
        let r = simulate(&s);
        assert_eq!(r.outcome, dronesim::sim::outcome::Outcome::Completed);
        for row in &r.trajectory.rows {
            assert!(row.gamma.is_finite());
            assert!(row.robots.iter().all(|p| p.iter().all(|x| x.is_finite())));
            assert!(row.rotation.iter().all(|x| x.is_finite()));
            assert_relative_eq!(row.rotation.determinant(), 1.0, epsilon = 1e-9);
        }
        let t = r
            .summary
            .time_to_converge
            .unwrap_or_else(|| panic!("{} did not converge", s.name));
        assert!(t < s.duration);
        // The final shape is the desired one up to a rotation: γ ≈ 0.
        assert!(r.summary.gamma_final < 1e-6 * r.summary.gamma_initial);
    }
}

/// Law (23) without a target: relative vectors decay at K (N−1), so γ at
/// 2K (N−1); the robots' centroid never moves.
#[test]
fn formation_only_law_23_converges_at_k_times_n_minus_1() {
    let s = world("formation_only.ron");
    let r = simulate(&s);
    let m = s.robot_count() as f64;
    let rate = 2.0 * s.controller.gain * m;
    assert_relative_eq!(r.summary.fitted_gamma_rate.unwrap(), rate, max_relative = 1e-6);
    let g0 = r.trajectory.rows[0].gamma;
    for row in r.trajectory.rows.iter().take(100) {
        assert_relative_eq!(row.gamma, g0 * (-rate * row.t).exp(), max_relative = 1e-6);
    }
    let centroid = |p: &[Vector3<f64>]| p.iter().sum::<Vector3<f64>>() / p.len() as f64;
    let rows = &r.trajectory.rows;
    assert!((centroid(&rows[0].robots) - centroid(&rows.last().unwrap().robots)).norm() < 1e-9);
}

/// §VI: a friendly target broadcasting its velocity is kept at the centroid
/// as if static (γ decays at 2K); without feed-forward the error persists.
#[test]
fn target_feedforward_tracks_a_moving_target_exactly() {
    let with = |ff: bool| {
        let mut s = world("cube_moving.ron");
        s.controller.target_feedforward = ff;
        simulate(&s)
    };
    let ff = with(true);
    let gain = world("cube_moving.ron").controller.gain;
    assert_relative_eq!(ff.summary.fitted_gamma_rate.unwrap(), 2.0 * gain, max_relative = 1e-5);
    assert!(ff.summary.time_to_converge.is_some());
    let plain = with(false);
    assert!(plain.summary.time_to_converge.is_none());
    assert!(plain.summary.gamma_final > 1e6 * ff.summary.gamma_final);
}

/// A sampled controller (zero-order hold at control_rate) follows the exact
/// discrete solution: each control period of length h multiplies every
/// q_ij − R₀c_ij by (1 − K h).
#[test]
fn zero_order_hold_follows_the_discrete_closed_form() {
    let mut s = world("octahedron.ron");
    s.control_stride = Some(20); // 50 Hz at dt = 1 ms
    s.record_stride = 20;
    let h = 0.02;
    let k = s.controller.gain;
    let r = simulate(&s);
    let c = layout(&s);
    let q0 = agents(&r.trajectory.rows[0]);
    let r0 = r.trajectory.rows[0].rotation;
    for (p, row) in r.trajectory.rows.iter().enumerate().take(300) {
        let q = agents(row);
        let f = (1.0 - k * h).powi(p as i32);
        for i in 0..q.len() {
            for j in 0..q.len() {
                let predicted = r0 * (c[i] - c[j]) + (q0[i] - q0[j] - r0 * (c[i] - c[j])) * f;
                assert!(((q[i] - q[j]) - predicted).norm() < 1e-9);
            }
        }
    }
}

/// Optional speed saturation caps every command, and the run still converges.
#[test]
fn speed_saturation_caps_the_commands() {
    let mut s = world("octahedron.ron");
    s.controller.max_speed = Some(0.8);
    s.duration = 20.0;
    let r = simulate(&s);
    assert!(r.summary.peak_speed <= 0.8 + 1e-12);
    assert!(r.summary.peak_speed > 0.79);
    assert!(r.summary.gamma_final < 1e-6 * r.summary.gamma_initial);
}

/// The Kabsch R of the start equals the rotation that best aligns the
/// desired layout with the start (a brute-force check of eq. 5 by
/// comparing γ against many random rotations).
#[test]
fn kabsch_rotation_minimises_the_cost() {
    let s = world("octahedron.ron");
    let ctl = dronesim::control::enclosing::Controller::new(s.controller.clone(), s.law, s.offsets.clone());
    let target = s.target.position(0.0);
    let (gamma, k) = ctl.min_cost(&s.robots, target);
    for r in dronesim::control::enclosing::random_rotations(2000, 9) {
        assert!(ctl.cost(&s.robots, target, &r) >= gamma - 1e-9);
    }
    // Exact optimality, checked with an independent (dynamic-size) SVD: the
    // maximum of tr(R A) over SO(3) is s₁ + s₂ + sign(det A)·s₃, and at the
    // optimum A R is symmetric (stationarity, eq. 8).
    let mut q = s.robots.clone();
    q.push(target.unwrap());
    let mut c = s.offsets.clone();
    c.push(nalgebra::Vector3::zeros());
    let a = dronesim::control::kabsch::cross_covariance(&c, &q);
    let sv = nalgebra::DMatrix::from_iterator(3, 3, a.iter().copied()).singular_values();
    let mut sv: Vec<f64> = sv.iter().copied().collect();
    sv.sort_by(|x, y| y.total_cmp(x));
    let best = sv[0] + sv[1] + a.determinant().signum() * sv[2];
    assert!(a.determinant() < 0.0, "this start exercises d = −1");
    assert!(
        ((k.rotation * a).trace() - best).abs() < 1e-9 * best,
        "tr(RA) = {}, max {best}",
        (k.rotation * a).trace()
    );
    let ar = a * k.rotation;
    assert!((ar - ar.transpose()).norm() < 1e-9 * a.norm(), "A R not symmetric");
    assert!((k.rotation * k.rotation.transpose() - Matrix3::identity()).norm() < 1e-12);
}
