//! Rigid vehicles: the vehicle's own linearised closed loop, per axis
//! (docs/theory.md §3), against the run's tail rate and whole γ curve.

use super::floor::floor;
use super::t2_prime::RigidLoop;
use super::{Context, Saturation, Theory};
use crate::control::enclosing::{Controller, Measurement};
use crate::metrics::tracker::Metrics;
use crate::scenario::Scenario;
use crate::vehicle::linearisation::{continuous_equivalent, critical_kappa, damping, AxisModel, VehicleLinearisation};
use crate::vehicle::params::VehicleParams;
use nalgebra::{Complex, DVector, Vector3};
use serde::Serialize;

/// Largest κ searched for an axis's stability limit (1/s).
const KAPPA_SEARCH_MAX: f64 = 1000.0;

/// Robots × control updates above which the whole-curve model is not run.
const MAX_CURVE_WORK: f64 = 2e6;

/// One axis of the linearised closed loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisTheory {
    /// "horizontal (x, y)" or "vertical (z)".
    pub axis: &'static str,
    /// The states of the axis's model.
    pub states: &'static str,
    /// 2σ of its slowest mode (1/s): γ's rate if this axis were alone.
    pub gamma_rate: f64,
    /// ζ and |s| (rad/s) of the slowest mode.
    pub damping_ratio: Option<f64>,
    pub natural_frequency: Option<f64>,
    /// Largest −φ of the position from rest (fraction of the start error).
    pub overshoot: f64,
    /// Of the per-period map (< 1: stable).
    pub spectral_radius: f64,
    /// Continuous-equivalent eigenvalues ln(λ)/h as [re, im] (1/s),
    /// slowest first.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Largest κ for which this axis's sampled loop is stable; `None`:
    /// stable up to 1000 1/s.
    pub critical_kappa: Option<f64>,
}

/// The control period of a rigid scenario (s).
pub fn period(s: &Scenario) -> f64 {
    s.control_stride.unwrap_or(1) as f64 * s.dt
}

fn axis_theory(axis: &'static str, model: &AxisModel, kappa: f64, h: f64, end: f64) -> AxisTheory {
    let sampled = model.sampled(kappa, h);
    let (sigma, slow) = sampled.slowest();
    let mut eigenvalues: Vec<[f64; 2]> = sampled
        .eigenvalues()
        .into_iter()
        .filter_map(|l| continuous_equivalent(l, h))
        .map(|s| [s.re, s.im])
        .collect();
    eigenvalues.sort_by(|a, b| b[0].total_cmp(&a[0]).then(b[1].total_cmp(&a[1])));
    let ticks = (end.max(10.0) / h).min(1e5) as usize;
    let overshoot = sampled.response(ticks).iter().fold(0.0f64, |m, p| m.max(-p));
    AxisTheory {
        axis,
        states: model.states,
        gamma_rate: 2.0 * sigma,
        damping_ratio: slow.map(damping),
        natural_frequency: slow.map(|s| s.norm()),
        overshoot,
        spectral_radius: sampled.spectral_radius(),
        eigenvalues,
        critical_kappa: critical_kappa(model, h, KAPPA_SEARCH_MAX),
    }
}

/// What the actuator limits did to the linearisation.
fn saturation_note(saturation: Option<Saturation>) -> String {
    match saturation {
        Some(s) if s.rotor_fraction > 0.0 || s.tilt_fraction > 0.0 => format!(
            "actuators at a limit in part of the run (a rotor clamped in {:.2} % and the tilt capped in {:.2} % of physics steps): the linearisation does not hold there, so the rate and curve are approximate",
            100.0 * s.rotor_fraction,
            100.0 * s.tilt_fraction
        ),
        _ => "no actuator reached a limit: the linearisation holds up to small-angle terms".into(),
    }
}

pub(super) fn predict(
    s: &Scenario,
    c: &Context,
    vehicle: &VehicleParams,
    m: &Metrics,
    saturation: Option<Saturation>,
    end: f64,
) -> Theory {
    let h = period(s);
    let lin = VehicleLinearisation::new(vehicle);
    let axes = vec![
        axis_theory("horizontal (x, y)", &lin.horizontal, c.kappa, h, end),
        axis_theory("vertical (z)", &lin.vertical, c.kappa, h, end),
    ];
    let slowest = axes
        .iter()
        .min_by(|a, b| a.gamma_rate.total_cmp(&b.gamma_rate))
        .expect("two axes")
        .clone();
    let t2 = RigidLoop {
        kv: vehicle.velocity_gain,
        kappa: c.kappa,
        tau: vehicle.rate_gain / vehicle.attitude_gain,
    };
    let model = format!(
        "rigid, the vehicle's linearisation at hover (Jacobian of its inner loop: rotor lag {} s, attitude loop, drag feed-forward) per axis — horizontal [p, v, θ, ω, τ], vertical [p, v, T] — around {} with the command held over h = {h} s (exact zero-order hold)",
        vehicle.rotor_time_constant, c.law
    );
    let base = Theory {
        model: Some(model),
        damping_ratio: slowest.damping_ratio,
        natural_frequency: slowest.natural_frequency,
        overshoot: Some(axes.iter().map(|a| a.overshoot).fold(0.0, f64::max)),
        saturation,
        t2_prime_gamma_rate: Some(2.0 * t2.sigma()),
        axes: Some(axes),
        ..Theory::none("")
    };
    if c.moving {
        // e = −H v_N per axis, H = (1 − ff·V)/(s + κV), V the velocity's
        // response to the command (continuous-time: ωh ≪ 1).
        let ff = if c.feedforward { 1.0 } else { 0.0 };
        let models = lin.axes();
        let resp = |a: usize, w: f64| {
            let s = Complex::new(0.0, w);
            let v = models[a].velocity_response(s);
            let hh = (Complex::new(1.0, 0.0) - v * ff) / (s + v * c.kappa);
            (hh.re, hh.im)
        };
        let fl = floor(&s.target, c.robots, end, &resp);
        if fl.is_some_and(|f| f.0 > 0.0) {
            return Theory {
                gamma_floor_mean: fl.map(|f| f.0),
                gamma_floor_mean_last_third: fl.map(|f| f.1),
                reason: Some(format!(
                    "no decay rate: γ settles at a floor (its filter from the same linearisation, continuous-time: ωh ≪ 1); {}",
                    saturation_note(saturation)
                )),
                ..base
            };
        }
    }
    let rate = slowest.gamma_rate;
    let notes = [
        Some(saturation_note(saturation)),
        Some(
            "gamma_rate is the slowest eigenvalue with R held constant; the two axes respond differently, so R turns a little and mixes them (ln_gamma_rms_error's model includes that)"
                .to_string(),
        ),
        c.noise.clone(),
    ];
    Theory {
        gamma_rate: Some(rate),
        tail_rate_error: m.tail_fit.map(|t| t.rate / rate - 1.0),
        ln_gamma_rms_error: (!c.moving).then(|| whole_curve_error(s, &lin, h, m)).flatten(),
        reason: Some(notes.into_iter().flatten().collect::<Vec<_>>().join("; ")),
        ..base
    }
}

/// γ(t) of the linearised vehicles flown by the scenario's own law (R
/// solved at every control update from the model's positions), at the
/// control ticks 0..=n.
fn model_curve(s: &Scenario, lin: &VehicleLinearisation, h: f64, n: usize) -> Vec<f64> {
    let mut ctl = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
    let gains = ctl.nominal_gains();
    let maps: Vec<_> = lin.axes().iter().map(|a| a.sampled(0.0, h)).collect();
    let robots = s.robot_count();
    let mut states: Vec<[DVector<f64>; 3]> = (0..robots)
        .map(|_| std::array::from_fn(|a| DVector::zeros(maps[a].phi.nrows())))
        .collect();
    let mut q = s.robots.clone();
    let mut cmds = vec![Vector3::zeros(); robots];
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * h;
        for (qi, (q0, x)) in q.iter_mut().zip(s.robots.iter().zip(&states)) {
            *qi = q0 + Vector3::new(x[0][0], x[1][0], x[2][0]);
        }
        let target = s.target.position(t);
        let m = Measurement {
            robots: &q,
            target,
            target_velocity: s.target.velocity(t),
        };
        let solve = ctl.solve_and_command(&m, &gains, &mut cmds);
        out.push(ctl.cost(&q, target, &solve.rotation.rotation));
        for (x, u) in states.iter_mut().zip(&cmds) {
            for a in 0..3 {
                x[a] = &maps[a].phi * &x[a] + &maps[a].gamma * u[a];
            }
        }
    }
    out
}

/// √(mean (ln γ_model − ln γ_run)²) over the run's rows with γ ≥ 1e-12 γ₀
/// (ln γ_model interpolated linearly between control ticks).
fn whole_curve_error(s: &Scenario, lin: &VehicleLinearisation, h: f64, m: &Metrics) -> Option<f64> {
    let end = m.gamma_series.last()?.0;
    let n = (end / h + 1e-9).floor() as usize;
    if (s.robot_count() * (n + 1)) as f64 > MAX_CURVE_WORK {
        return None;
    }
    let model: Vec<f64> = model_curve(s, lin, h, n).iter().map(|g| g.ln()).collect();
    let g0 = m.gamma_series.first()?.1;
    let (mut sum, mut count) = (0.0, 0usize);
    for &(t, g) in &m.gamma_series {
        if !(g > 0.0 && g >= 1e-12 * g0) {
            continue;
        }
        let x = t / h;
        let k = (x.floor() as usize).min(n);
        let f = x - k as f64;
        let lm = if k < n && f > 1e-9 {
            model[k] * (1.0 - f) + model[k + 1] * f
        } else {
            model[k]
        };
        if lm.is_finite() {
            sum += (lm - g.ln()).powi(2);
            count += 1;
        }
    }
    (count > 0).then(|| (sum / count as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::DynamicsModel;

    /// The stretched octahedron of `tests/it/theory.rs::one_axis_world`
    /// (Crazyflie, K = 1, 100 Hz, static target): the robots on ±x and ±y
    /// start 2 cm off in z in a pattern that leaves R unchanged, so the run
    /// stays in the linearisation's small-signal regime.
    fn one_axis(duration: f64) -> (Scenario, VehicleParams) {
        one_axis_at(duration, 1.0, 'z')
    }

    /// The same at gain K, pushed in z (robots on ±x, ±y) or in x (on ±y, ±z).
    fn one_axis_at(duration: f64, gain: f64, axis: char) -> (Scenario, VehicleParams) {
        let robots = if axis == 'z' {
            "(1.5, 0.0, 0.02), (-1.5, 0.0, 0.02), (0.0, 1.0, -0.02), (0.0, -1.0, -0.02), (0.0, 0.0, 0.7), (0.0, 0.0, -0.7)"
        } else {
            "(1.5, 0.0, 0.0), (-1.5, 0.0, 0.0), (-0.02, 1.0, 0.0), (-0.02, -1.0, 0.0), (0.02, 0.0, 0.7), (0.02, 0.0, -0.7)"
        };
        let src = format!(
            r#"(name: "one_axis", duration: {duration}, dt: 0.001,
            dynamics: Rigid(vehicle: "crazyflie"), control_rate: 100.0,
            controller: (gain: {gain}),
            formation: Offsets([(1.5, 0.0, 0.0), (-1.5, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 0.7), (0.0, 0.0, -0.7)]),
            target: Static((0.0, 0.0, 0.0)),
            robots: Positions([{robots}]),
            record: (every: 0.01, replay: false))"#
        );
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("inline.ron");
        let s = Scenario::from_source(&path, &src).unwrap_or_else(|e| panic!("{e}"));
        let vehicle = match &s.dynamics {
            DynamicsModel::Rigid { vehicle, .. } => vehicle.clone(),
            _ => unreachable!(),
        };
        (s, vehicle)
    }

    /// ln γ_model(t) read back through `whole_curve_error` alone: with the
    /// series [(0, γ₀), (t, g), (end, g_end)] (γ₀ the run's own start,
    /// which the model's tick 0 reproduces), 3 rms² = (lm(t) − ln g)² + C,
    /// so two probes g = 1 and g = e give lm(t) = (3 (rms₁² − rms_e²) + 1)/2.
    fn probe(s: &Scenario, lin: &VehicleLinearisation, h: f64, m: &Metrics, t: f64, end: f64) -> f64 {
        let g0 = m.gamma_series[0].1;
        let rms2 = |g: f64| {
            let mut p = m.clone();
            p.gamma_series = vec![(0.0, g0), (t, g), (end, 0.5 * g0)];
            whole_curve_error(s, lin, h, &p).unwrap().powi(2)
        };
        (3.0 * (rms2(1.0) - rms2(std::f64::consts::E)) + 1.0) / 2.0
    }

    /// The whole-curve model against the run and against its documented
    /// reading rules: at the control ticks it follows the run's γ (the
    /// linearised vehicles fly the same law from the same start; 2 cm
    /// pushes, unsaturated: within 2e-3 in ln γ over the first 1.5 s, where
    /// γ falls by e^{−3.3}); between ticks ln γ_model is interpolated
    /// linearly; a tick does not depend on how long the series is; rows
    /// with γ ≤ 0 or below 1e-12 γ₀ are left out (the rms is unchanged);
    /// a series with no usable row has no error, and more than 2e6
    /// robot-updates (6 robots × (n + 1) ticks) are not computed.
    #[test]
    fn whole_curve_error_reads_the_linearised_curve_as_documented() {
        let (s, vehicle) = one_axis(1.6);
        let run = crate::sim::run::run(&s);
        let m = run.metrics;
        let lin = VehicleLinearisation::new(&vehicle);
        let h = period(&s);
        assert_eq!(h, 0.01);
        let end = 1.555;
        // Ticks against the run.
        let g0 = m.gamma_series[0].1;
        assert!(probe(&s, &lin, h, &m, 0.0, end).abs() > 0.0);
        assert!((probe(&s, &lin, h, &m, 0.0, end) - g0.ln()).abs() < 1e-9);
        for &(t, g) in m.gamma_series.iter().filter(|r| r.0 > 0.0 && r.0 <= 1.5) {
            let k = (t / h).round();
            let lm = probe(&s, &lin, h, &m, k * h, end);
            assert!((lm - g.ln()).abs() < 2e-3, "t {t}: model {lm}, run {}", g.ln());
        }
        let fall = (m.gamma_series.iter().find(|r| r.0 > 1.49).unwrap().1 / g0).ln();
        assert!(fall < -3.0, "ln γ(1.5)/γ₀ = {fall}");
        // Linear interpolation of ln γ between ticks 30 and 31.
        let (a, b) = (probe(&s, &lin, h, &m, 0.30, end), probe(&s, &lin, h, &m, 0.31, end));
        for f in [0.25, 0.5, 0.9] {
            let mid = probe(&s, &lin, h, &m, (30.0 + f) * h, end);
            assert!((mid - (a + f * (b - a))).abs() < 1e-9, "f {f}: {mid} vs {a}..{b}");
        }
        assert!((b - a).abs() > 1e-3, "the curve moves between the ticks");
        // A tick read as the last row (n = that tick) or inside the series.
        let t_end = 1.5;
        let mut last = m.clone();
        last.gamma_series = vec![(0.0, g0), (t_end, 1.0)];
        let as_last = 2.0 * whole_curve_error(&s, &lin, h, &last).unwrap().powi(2);
        let inner = probe(&s, &lin, h, &m, t_end, end);
        assert!((as_last.sqrt() - inner.abs()).abs() < 1e-9, "{as_last} vs {inner}²");
        // Rows that are not used change nothing.
        let base = whole_curve_error(&s, &lin, h, &m).unwrap();
        let mut junk = m.clone();
        let mut rows = junk.gamma_series.clone();
        for (i, g) in [0.0, -1.0, 1e-13 * g0, 0.5e-12 * g0].into_iter().enumerate() {
            rows.push((0.105 + 0.1 * i as f64, g));
        }
        rows.sort_by(|x, y| x.0.total_cmp(&y.0));
        junk.gamma_series = rows;
        assert_eq!(whole_curve_error(&s, &lin, h, &junk), Some(base));
        // No usable row: no error (not NaN).
        let mut none = m.clone();
        none.gamma_series = vec![(0.0, 0.0), (0.5, 0.0)];
        assert_eq!(whole_curve_error(&s, &lin, h, &none), None);
        // 6 × (n + 1) > 2e6: n + 1 = 333 334 ticks are not computed.
        let mut long = m.clone();
        long.gamma_series = vec![(0.0, g0), (333_333.0 * h + 0.005, 1.0)];
        assert_eq!(whole_curve_error(&s, &lin, h, &long), None);
    }

    // σ of (T2′)'s cubic τs³ + s² + K_v s + K_v κ by bisection on its
    // real root and the deflated quadratic: `t2_prime`'s own test helper.
    use super::super::t2_prime::tests::sigma_by_bisection as t2_sigma;

    /// `predict` on the one-axis world: (T2′)'s rate is 2σ of its cubic with
    /// τ = K_d/K_p (bisection here); ζ and ω_n are those of the slowest
    /// axis's slowest continuous eigenvalue (ζ = −Re s/|s|); the overshoot
    /// is the largest axis's; the tail error is the tail rate over the
    /// model's, minus 1; the reason carries the saturation note with the
    /// fractions in percent (each limit alone, both, none) and the
    /// slowest-eigenvalue note.
    #[test]
    fn predict_reports_t2_prime_damping_saturation_and_tail() {
        let (s, vehicle) = one_axis(0.3);
        let mut m = crate::sim::run::run(&s).metrics;
        let c = super::super::Context::of(&s);
        let tail = 0.9;
        m.tail_fit = Some(crate::metrics::tail::TailFit {
            rate: tail,
            t_first: 0.0,
            t_last: 0.3,
            samples: 30,
            method: "least squares",
        });
        let none = Saturation {
            rotor_fraction: 0.0,
            tilt_fraction: 0.0,
        };
        let th = predict(&s, &c, &vehicle, &m, Some(none), 0.3);
        let want = 2.0 * t2_sigma(vehicle.velocity_gain, 1.0, vehicle.rate_gain / vehicle.attitude_gain);
        let t2 = th.t2_prime_gamma_rate.unwrap();
        assert!((t2 - want).abs() < 1e-9 * want, "(T2′) {t2} vs {want}");
        let axes = th.axes.clone().unwrap();
        let slow = axes
            .iter()
            .min_by(|a, b| a.gamma_rate.total_cmp(&b.gamma_rate))
            .unwrap();
        let [re, im] = slow.eigenvalues[0];
        assert!((-2.0 * re - th.gamma_rate.unwrap()).abs() < 1e-9, "{th:?}");
        assert!((th.natural_frequency.unwrap() - re.hypot(im)).abs() < 1e-12, "{th:?}");
        assert!((th.damping_ratio.unwrap() + re / re.hypot(im)).abs() < 1e-9, "{th:?}");
        let most = axes.iter().map(|a| a.overshoot).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(th.overshoot, Some(most));
        assert!((th.tail_rate_error.unwrap() - (tail / th.gamma_rate.unwrap() - 1.0)).abs() < 1e-15);
        assert_eq!(th.saturation, Some(none));
        let reason = th.reason.unwrap();
        assert!(reason.starts_with("no actuator reached a limit"), "{reason}");
        assert!(
            reason.contains("gamma_rate is the slowest eigenvalue with R held constant"),
            "{reason}"
        );
        assert!(th.ln_gamma_rms_error.is_some());
        for (rotor, tilt, text) in [
            (0.25, 0.0, "a rotor clamped in 25.00 % and the tilt capped in 0.00 %"),
            (0.0, 0.125, "a rotor clamped in 0.00 % and the tilt capped in 12.50 %"),
            (0.5, 0.0625, "a rotor clamped in 50.00 % and the tilt capped in 6.25 %"),
        ] {
            let sat = Saturation {
                rotor_fraction: rotor,
                tilt_fraction: tilt,
            };
            let r = predict(&s, &c, &vehicle, &m, Some(sat), 0.3).reason.unwrap();
            assert!(
                r.starts_with("actuators at a limit in part of the run") && r.contains(text),
                "{r}"
            );
        }
        let r = predict(&s, &c, &vehicle, &m, None, 0.3).reason.unwrap();
        assert!(r.starts_with("no actuator reached a limit"), "{r}");
    }

    /// The predicted overshoot of the horizontal axis (Crazyflie, K = 2:
    /// an underdamped slowest pair) against the run pushed in x only, where
    /// γ = γ₀ φ² with φ that axis's response: after φ's first zero (γ's
    /// first minimum) the largest √(γ/γ₀) is the overshoot. Within 5 %.
    #[test]
    fn the_predicted_overshoot_is_the_runs() {
        let (s, vehicle) = one_axis_at(4.0, 2.0, 'x');
        let m = crate::sim::run::run(&s).metrics;
        let c = super::super::Context::of(&s);
        let th = predict(&s, &c, &vehicle, &m, None, 4.0);
        let predicted = th.axes.unwrap()[0].overshoot;
        let g = &m.gamma_series;
        let g0 = g[0].1;
        let first_min = (1..g.len() - 1)
            .find(|&i| g[i].1 < g[i - 1].1 && g[i].1 <= g[i + 1].1)
            .unwrap();
        let measured = g[first_min..].iter().map(|r| (r.1 / g0).sqrt()).fold(0.0, f64::max);
        assert!(predicted > 0.01, "an overshoot to compare: {predicted}");
        assert!(
            (measured / predicted - 1.0).abs() < 0.05,
            "measured {measured}, predicted {predicted}"
        );
    }

    /// A Sinusoid target that does not move (no drift, no amplitude)
    /// leaves no floor: the static target's rate is predicted, not a floor
    /// of 0.
    #[test]
    fn a_target_that_does_not_move_leaves_no_floor() {
        let (mut s, vehicle) = one_axis(0.3);
        let m = crate::sim::run::run(&s).metrics;
        let still = predict(&s, &super::super::Context::of(&s), &vehicle, &m, None, 0.3);
        s.target = crate::target::TargetMotion::Sinusoid {
            center: Vector3::zeros(),
            drift: Vector3::zeros(),
            amplitude: Vector3::zeros(),
            omega: Vector3::new(0.5, 0.5, 0.5),
            phase: Vector3::zeros(),
        };
        let c = super::super::Context::of(&s);
        assert!(c.moving);
        let th = predict(&s, &c, &vehicle, &m, None, 0.3);
        assert_eq!(th.gamma_floor_mean, None, "{th:?}");
        assert_eq!(th.gamma_rate, still.gamma_rate);
        assert!(th.gamma_rate.is_some_and(|r| r > 0.0), "{th:?}");
    }

    /// With feed-forward the target's velocity is commanded, so the error
    /// is the part the vehicle's velocity loop V does not follow:
    /// e = −H v_N with H = (1 − V)/(s + κV) per axis, and (T4) with no drift
    /// gives the floor 2M Σ_a ½ (A_a ω_a)² |H_a(iω_a)|² (6 robots, K = 1,
    /// the cube_moving_rigid target's amplitudes and frequencies); below a tenth of
    /// the floor without feed-forward, 2M Σ_a ½ (A_a ω_a)² |1/(iω_a + κV_a)|².
    #[test]
    fn the_feedforward_floor_is_what_the_velocity_loop_misses() {
        let (mut s, vehicle) = one_axis(0.3);
        let m = crate::sim::run::run(&s).metrics;
        let (amp, omega) = ([1.0, 0.8, 0.3], [0.2, 0.3, 0.25]);
        s.target = crate::target::TargetMotion::Sinusoid {
            center: Vector3::zeros(),
            drift: Vector3::zeros(),
            amplitude: Vector3::from(amp),
            omega: Vector3::from(omega),
            phase: Vector3::new(0.0, 1.0, 0.5),
        };
        let lin = VehicleLinearisation::new(&vehicle);
        let floor_with = |ff: f64| -> f64 {
            (0..3)
                .map(|a| {
                    let sw = Complex::new(0.0, omega[a]);
                    let v = lin.axes()[a].velocity_response(sw);
                    let h = (Complex::new(1.0, 0.0) - v * ff) / (sw + v);
                    0.5 * (amp[a] * omega[a]).powi(2) * h.norm_sqr()
                })
                .sum::<f64>()
                * 2.0
                * 6.0
        };
        for (ff, want) in [(false, floor_with(0.0)), (true, floor_with(1.0))] {
            s.controller.target_feedforward = ff;
            let th = predict(&s, &super::super::Context::of(&s), &vehicle, &m, None, 30.0);
            let got = th.gamma_floor_mean.unwrap_or_else(|| panic!("ff {ff}: {th:?}"));
            assert!((got / want - 1.0).abs() < 1e-9, "ff {ff}: {got} vs {want}");
        }
        assert!(floor_with(1.0) < 0.1 * floor_with(0.0));
    }

    /// The 2e6 robot-update limit is inclusive: 8 robots (the rigid cube,
    /// its target held still) × 250 000 ticks (n = 249 999: the last row at
    /// 2499.99 s, h = 0.01 s) is exactly 2e6 and is computed; one tick more
    /// is not.
    #[test]
    fn the_curve_work_limit_is_inclusive() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/cube_moving_rigid.ron");
        let mut s = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        s.target = crate::target::TargetMotion::Static(Vector3::new(0.0, 0.0, 1.0));
        s.duration = 0.02;
        let vehicle = match &s.dynamics {
            DynamicsModel::Rigid { vehicle, .. } => vehicle.clone(),
            _ => unreachable!(),
        };
        let mut m = crate::sim::run::run(&s).metrics;
        let (lin, h) = (VehicleLinearisation::new(&vehicle), period(&s));
        assert_eq!((s.robot_count(), h), (8, 0.01));
        let g0 = m.gamma_series[0].1;
        m.gamma_series = vec![(0.0, g0), (249_999.0 * h, 1.0)];
        assert!(whole_curve_error(&s, &lin, h, &m).is_some());
        m.gamma_series = vec![(0.0, g0), (250_000.0 * h, 1.0)];
        assert_eq!(whole_curve_error(&s, &lin, h, &m), None);
    }

    /// The row threshold is relative to γ₀ (here γ₀ < 1, so 1e-12 γ₀ and
    /// 1e-12/γ₀ differ): a row at 2e-12 γ₀ is compared (it changes the
    /// rms), one at 0.5e-12 γ₀ is not.
    #[test]
    fn rows_down_to_1e_12_gamma0_are_compared() {
        let (s, vehicle) = one_axis(0.3);
        let m = crate::sim::run::run(&s).metrics;
        let (lin, h) = (VehicleLinearisation::new(&vehicle), period(&s));
        let g0 = m.gamma_series[0].1;
        assert!(g0 < 0.5, "γ₀ {g0}");
        let base = whole_curve_error(&s, &lin, h, &m).unwrap();
        let with = |g: f64| {
            let mut p = m.clone();
            p.gamma_series.push((0.305, g));
            whole_curve_error(&s, &lin, h, &p).unwrap()
        };
        assert_eq!(with(0.5e-12 * g0), base);
        assert!((with(2e-12 * g0) - base).abs() > 1e-3 * base, "{base}");
    }
}
