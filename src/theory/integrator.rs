//! The single integrator's predictions (docs/theory.md §1, §2, §4).

use super::floor::floor;
use super::{Context, Theory};
use crate::metrics::tracker::Metrics;
use crate::scenario::Scenario;
use crate::target::TargetMotion;

pub(super) fn predict(s: &Scenario, c: &Context, m: &Metrics, end: f64) -> Theory {
    let (kappa, law) = (c.kappa, c.law);
    if c.moving && !c.feedforward {
        return moving_floor(s, c, end);
    }
    let (model, rate) = match s.control_stride {
        None => (
            format!("integrator, continuous control, {law}: γ = γ₀ e^(−2κt)"),
            Some(2.0 * kappa),
        ),
        Some(stride) => {
            let h = stride as f64 * s.dt;
            let f = kappa * h;
            let rate = (f != 1.0).then(|| -2.0 * (1.0 - f).abs().ln() / h);
            (
                format!("integrator, zero-order hold at h = {h} s, {law}: γ × (1 − κh)² per period"),
                rate,
            )
        }
    };
    let held = s.control_stride.map(|k| k as f64 * s.dt);
    Theory {
        model: Some(model),
        gamma_rate: rate,
        gamma_rate_over_fit_window: rate,
        ln_gamma_rms_error: whole_curve_error(&m.gamma_series, kappa, held),
        reason: if rate.is_none() {
            Some("deadbeat (κh = 1): the errors vanish in one period".into())
        } else {
            c.noise.clone()
        },
        ..Theory::none("")
    }
}

/// √(mean (ln γ_model − ln γ_run)²) over the recorded rows with
/// γ ≥ 1e-12 γ₀ (the rigid model's definition). Every error obeys the same
/// scalar law, so γ_model/γ₀ is the square of one error's factor:
/// e^(−κt) under continuous control; with the command held over h, the
/// factor (1 − κh) per period and, inside period k, (1 − κ(t − kh)).
fn whole_curve_error(rows: &[(f64, f64)], kappa: f64, held: Option<f64>) -> Option<f64> {
    let g0 = rows.first()?.1;
    if !(g0 > 0.0 && g0.is_finite()) {
        return None;
    }
    let ln_factor = |t: f64| match held {
        None => -kappa * t,
        Some(h) => {
            let k = (t / h + 1e-9).floor();
            k * (1.0 - kappa * h).abs().ln() + (1.0 - kappa * (t - k * h)).abs().ln()
        }
    };
    let (mut sum, mut count) = (0.0, 0usize);
    for &(t, g) in rows {
        let lm = g0.ln() + 2.0 * ln_factor(t);
        if g > 0.0 && g >= 1e-12 * g0 && lm.is_finite() {
            sum += (lm - g.ln()).powi(2);
            count += 1;
        }
    }
    (count > 0).then(|| (sum / count as f64).sqrt())
}

/// A moving target without feed-forward: H = 1/(κ + iω) on every axis.
fn moving_floor(s: &Scenario, c: &Context, end: f64) -> Theory {
    let kappa = c.kappa;
    let h = |_: usize, w: f64| {
        let d = kappa * kappa + w * w;
        (kappa / d, -w / d)
    };
    let fl = floor(&s.target, c.robots, end, &h);
    let waypoints = matches!(s.target, TargetMotion::Waypoints { .. });
    Theory {
        model: Some(format!(
            "integrator, {}, moving target without feed-forward: steady-state lag e = −v/(s + κ){}",
            c.law,
            if s.control_stride.is_some() {
                " (continuous-time, ωh ≪ 1)"
            } else {
                ""
            }
        )),
        gamma_floor_mean: fl.map(|f| f.0),
        gamma_floor_mean_last_third: fl.map(|f| f.1),
        reason: Some(if waypoints {
            "no decay rate: γ settles at a floor (the constant-speed floor, while the target moves; 0 after it stops)"
                .into()
        } else {
            "no decay rate: γ settles at a floor".into()
        }),
        ..Theory::none("")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows t_i = i·dt (i = 0..n) of γ = γ₀ (e(t_i)/e(0))² e^{d_i}: the
    /// model's curve times a known perturbation, so the whole-curve error
    /// is √(Σ d_i² / (n + 1)) by hand (ln γ_model − ln γ = −d_i per row).
    fn rows(g0: f64, dt: f64, d: &[f64], e: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        d.iter()
            .enumerate()
            .map(|(i, &di)| {
                let t = i as f64 * dt;
                (t, g0 * (e(t) / e(0.0)).powi(2) * di.exp())
            })
            .collect()
    }

    fn rms(d: &[f64]) -> f64 {
        (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
    }

    /// The error one robot's integrator leaves when its command −κ e(kh)
    /// is held over each period h: e decreases linearly inside a period
    /// (slope −κ e(kh)), stepped here period by period from e(0) = 1.
    fn held_error(kappa: f64, h: f64, t: f64) -> f64 {
        let (mut e, mut start) = (1.0, 0.0);
        while start + h <= t + 1e-12 {
            e -= kappa * h * e;
            start += h;
        }
        e - kappa * (t - start) * e
    }

    const D: [f64; 11] = [0.0, 0.1, -0.2, 0.05, 0.3, -0.1, 0.0, 0.25, -0.15, 0.2, 0.4];

    /// Continuous control (e = e^{−κt}) and the hold at κh = 0.4 and at
    /// κh = 1.5 (e changes sign inside each period), rows every 0.07 s
    /// (inside the periods of h = 0.2 s, not on their edges), each γ off
    /// the model by e^{d_i}: the error is the rms of d.
    #[test]
    fn the_error_is_the_rms_of_ln_gamma_off_the_model() {
        let want = rms(&D);
        let cont = rows(3.0, 0.07, &D, |t| (-0.8 * t).exp());
        let got = whole_curve_error(&cont, 0.8, None).unwrap();
        assert!((got - want).abs() < 1e-12, "continuous: {got} vs {want}");
        for kappa in [2.0, 7.5] {
            let held = rows(3.0, 0.07, &D, |t| held_error(kappa, 0.2, t));
            let got = whole_curve_error(&held, kappa, Some(0.2)).unwrap();
            assert!((got - want).abs() < 1e-12, "κ {kappa}, h 0.2: {got} vs {want}");
            // On the model exactly: 0 (round-off).
            let exact = rows(3.0, 0.07, &[0.0; 11], |t| held_error(kappa, 0.2, t));
            assert!(whole_curve_error(&exact, kappa, Some(0.2)).unwrap() < 1e-12);
        }
    }

    /// Rows left out: γ ≤ 0 and γ < 1e-12 γ₀ (γ = 1e-12 γ₀ itself is kept),
    /// also with a subnormal γ₀ (1e-320, where 1e-12 γ₀ rounds to 0 but a
    /// γ of 0 is still not a row to compare); no usable γ₀ (empty, ≤ 0,
    /// non-finite) and no finite model value (the deadbeat hold κh = 1:
    /// the factor is 0 from the first period on, and 0 · ln 0 at t = 0)
    /// give no error.
    #[test]
    fn unusable_rows_and_starts_give_no_error() {
        let kappa = 0.5;
        let on = |t: f64| 2.0 * (-2.0 * kappa * t).exp();
        let mut rows = vec![(0.0, 2.0), (0.5, on(0.5) * 0.3f64.exp())];
        let base = whole_curve_error(&rows, kappa, None).unwrap();
        assert!((base - 0.3 / 2f64.sqrt()).abs() < 1e-12, "{base}");
        rows.extend([(1.0, 0.0), (1.5, -1.0), (2.0, 0.99e-12 * 2.0), (2.5, f64::NAN)]);
        assert_eq!(whole_curve_error(&rows, kappa, None), Some(base));
        // γ = 1e-12 γ₀ at t = 3 is a row: 3 rows, the new one off by ln(1e-12) + 6κ.
        rows.push((3.0, 1e-12 * 2.0));
        let off = (1e-12f64).ln() + 2.0 * kappa * 3.0;
        let want = ((0.09 + off * off) / 3.0).sqrt();
        let got = whole_curve_error(&rows, kappa, None).unwrap();
        assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
        let tiny = [(0.0, 1e-320), (0.5, 0.0)];
        assert_eq!(whole_curve_error(&tiny, 0.0, None), Some(0.0));
        for g0 in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            assert_eq!(
                whole_curve_error(&[(0.0, g0), (0.5, 1.0)], kappa, None),
                None,
                "γ₀ {g0}"
            );
        }
        assert_eq!(whole_curve_error(&[], kappa, None), None);
        let deadbeat = [(0.0, 1.0), (0.1, 0.25), (0.3, 1e-3)];
        assert_eq!(whole_curve_error(&deadbeat, 5.0, Some(0.2)), None);
    }

    /// The deprecated fit-window rate is the model's own for the
    /// integrator: 2K under continuous control (the octahedron, K = 1).
    #[test]
    fn the_fit_window_rate_is_the_models() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/octahedron.ron");
        let mut s = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        s.duration = 0.05;
        let m = crate::sim::run::run(&s).metrics;
        let th = predict(&s, &Context::of(&s), &m, 0.05);
        assert_eq!((th.gamma_rate, th.gamma_rate_over_fit_window), (Some(2.0), Some(2.0)));
    }
}
