//! The floor a moving target leaves without feed-forward (docs/theory.md
//! §4): every error is the same filtered copy of the target's velocity, so
//! γ settles to 2M‖e_ss‖² (T3, T4).

use crate::target::TargetMotion;

/// H(iω) as (re, im): the steady-state error's response to the target
/// velocity, e = −H v_N.
/// Per world axis a (0, 1, 2): H_a(iω).
pub type Response<'a> = &'a dyn Fn(usize, f64) -> (f64, f64);

/// The floor's predictions for a moving target: (time-mean of γ_ss over all
/// time, mean of γ_ss over the last third of a run ending at `end`), with
/// γ_ss(t) = 2M‖e_ss(t)‖² (T3, T4). `None` for a static target.
pub fn floor(target: &TargetMotion, robots: f64, end: f64, h: Response) -> Option<(f64, f64)> {
    let h0 = |a: usize| h(a, 0.0).0;
    let long_run = match target {
        TargetMotion::Sinusoid {
            drift,
            amplitude,
            omega,
            ..
        } => (0..3)
            .map(|a| {
                let (hr, hi) = h(a, omega[a]);
                let b = (amplitude[a] * omega[a]).abs() * hr.hypot(hi);
                (drift[a] * h0(a)).powi(2) + if omega[a] != 0.0 { 0.5 * b * b } else { 0.0 }
            })
            .sum::<f64>(),
        TargetMotion::Waypoints { speed, .. } => (0..3).map(|a| (speed * h0(a)).powi(2)).fold(0.0, f64::max),
        _ => return None,
    };
    // e_ss(t): each velocity component through H (sinusoids exactly; a
    // piecewise-constant Waypoints velocity quasi-statically).
    let e_ss = |t: f64| -> f64 {
        match target {
            TargetMotion::Sinusoid {
                drift,
                amplitude,
                omega,
                phase,
                ..
            } => (0..3)
                .map(|a| {
                    let (hr, hi) = h(a, omega[a]);
                    let theta = omega[a] * t + phase[a];
                    let osc = amplitude[a] * omega[a] * (hr * theta.cos() - hi * theta.sin());
                    (drift[a] * h0(a) + osc).powi(2)
                })
                .sum(),
            _ => target
                .velocity(t)
                .map_or(0.0, |v| (0..3).map(|a| (v[a] * h0(a)).powi(2)).sum()),
        }
    };
    let n = 3000;
    let tail = (0..=n)
        .map(|k| e_ss(end * (2.0 + k as f64 / n as f64) / 3.0))
        .sum::<f64>()
        / (n + 1) as f64;
    Some((2.0 * robots * long_run, 2.0 * robots * tail))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// κ per axis of the test's filters H_a(s) = 1/(s + κ_a): distinct, so
    /// every axis has its own gain and phase.
    const KAPPA: [f64; 3] = [0.7, 1.3, 2.1];

    fn lag(a: usize, w: f64) -> (f64, f64) {
        let d = KAPPA[a] * KAPPA[a] + w * w;
        (KAPPA[a] / d, -w / d)
    }

    /// One axis's steady error written as D + B cos(ω t + ψ) with
    /// D = d/κ, B = A ω |H(iω)|, ψ = φ + arg H(iω) = φ − atan2(ω, κ)
    /// (the polar form, not the code's real/imaginary parts).
    fn polar(a: usize, d: f64, amp: f64, w: f64, ph: f64) -> (f64, f64, f64, f64) {
        let k = KAPPA[a];
        (d / k, amp * w / k.hypot(w), w, ph - w.atan2(k))
    }

    /// ∫ (D + B cos(ωt + ψ))² dt from t1 to t2, in closed form.
    fn integral((dd, b, w, psi): (f64, f64, f64, f64), t1: f64, t2: f64) -> f64 {
        let l = t2 - t1;
        if w == 0.0 {
            return (dd + b * psi.cos()).powi(2) * l;
        }
        let s1 = |t: f64| (w * t + psi).sin();
        let s2 = |t: f64| (2.0 * (w * t + psi)).sin();
        dd * dd * l + 2.0 * dd * b * (s1(t2) - s1(t1)) / w + b * b * l / 2.0 + b * b * (s2(t2) - s2(t1)) / (4.0 * w)
    }

    fn value((dd, b, w, psi): (f64, f64, f64, f64), t: f64) -> f64 {
        (dd + b * (w * t + psi).cos()).powi(2)
    }

    /// (T4) for a sinusoid with a drift on every axis and one axis at
    /// ω = 0 (no oscillating term there): the all-time mean is
    /// 2M Σ_a (d_a²/κ_a² + ½ (A_a ω_a)²/(κ_a² + ω_a²)); the last-third mean
    /// is the closed-form integral of 2M Σ e_a² over [2T/3, T], corrected
    /// for the 3001 equally spaced samples k = 0..=3000 the mean is taken
    /// over (both ends included: mean = (n Ī + (f₀ + f_n)/2)/(n + 1),
    /// n = 3000, the trapezoid rule's Ī within 1e-7 of the integral's).
    #[test]
    fn sinusoid_floor_is_t4_and_the_tail_is_the_integral_mean() {
        let (drift, amplitude, omega, phase) = (
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(1.0, 0.8, 0.5),
            Vector3::new(0.9, 0.0, 1.7),
            Vector3::new(0.2, 1.0, -0.6),
        );
        let target = TargetMotion::Sinusoid {
            center: Vector3::new(5.0, -1.0, 2.0),
            drift,
            amplitude,
            omega,
            phase,
        };
        let (robots, end) = (5.0, 11.0);
        let (mean, tail) = floor(&target, robots, end, &lag).expect("a floor");
        let t4: f64 = (0..3)
            .map(|a| {
                let k = KAPPA[a];
                let osc = if omega[a] == 0.0 {
                    0.0
                } else {
                    0.5 * (amplitude[a] * omega[a]).powi(2) / (k * k + omega[a] * omega[a])
                };
                (drift[a] / k).powi(2) + osc
            })
            .sum::<f64>()
            * 2.0
            * robots;
        assert!((mean / t4 - 1.0).abs() < 1e-12, "{mean} vs (T4) {t4}");
        let axes: Vec<_> = (0..3)
            .map(|a| polar(a, drift[a], amplitude[a], omega[a], phase[a]))
            .collect();
        let (t1, t2) = (2.0 * end / 3.0, end);
        let f = |t: f64| 2.0 * robots * axes.iter().map(|&p| value(p, t)).sum::<f64>();
        let ibar = 2.0 * robots * axes.iter().map(|&p| integral(p, t1, t2)).sum::<f64>() / (t2 - t1);
        let n = 3000.0;
        let want = (n * ibar + (f(t1) + f(t2)) / 2.0) / (n + 1.0);
        assert!((tail / want - 1.0).abs() < 1e-7, "{tail} vs {want}");
        // A pure drift (no oscillation anywhere): constant error d/κ, the
        // tail equals the all-time mean.
        let still = TargetMotion::Sinusoid {
            center: Vector3::zeros(),
            drift,
            amplitude: Vector3::zeros(),
            omega: Vector3::new(0.5, 0.5, 0.5),
            phase: Vector3::zeros(),
        };
        let drift_only: f64 = 2.0 * robots * (0..3).map(|a| (drift[a] / KAPPA[a]).powi(2)).sum::<f64>();
        let (m2, t2v) = floor(&still, robots, end, &lag).unwrap();
        assert!((m2 / drift_only - 1.0).abs() < 1e-12 && (t2v / drift_only - 1.0).abs() < 1e-12);
    }

    /// Waypoints at speed v: while the target moves along an axis the error
    /// is the constant v/κ there, so the tail over a segment along y is
    /// 2M v²/κ_y², and 0 once the target has stopped; the all-time floor is
    /// the constant-speed one, 2M v²/κ² (here with the same κ on every axis,
    /// the documented case, and with the per-axis filters: the largest).
    #[test]
    fn waypoint_floor_is_the_constant_speed_lag() {
        let target = TargetMotion::Waypoints {
            points: vec![
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(3.0, 0.0, 0.0),
                Vector3::new(3.0, 15.0, 0.0),
            ],
            speed: 1.5,
        };
        // Segment 1 (along x) for t < 2 s, segment 2 (along y) to t = 12 s.
        let (robots, v) = (4.0, 1.5);
        let (mean, tail) = floor(&target, robots, 9.0, &lag).unwrap();
        assert!(
            (tail / (2.0 * robots * (v / KAPPA[1]).powi(2)) - 1.0).abs() < 1e-12,
            "{tail}"
        );
        let slowest = KAPPA.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            (mean / (2.0 * robots * (v / slowest).powi(2)) - 1.0).abs() < 1e-12,
            "{mean}"
        );
        let (mean_stopped, tail_stopped) = floor(&target, robots, 30.0, &lag).unwrap();
        assert_eq!(tail_stopped, 0.0, "the target stopped at 12 s, the tail is [20, 30] s");
        assert_eq!(
            mean_stopped, mean,
            "the all-time floor does not depend on the run's end"
        );
        let kappa = 0.8;
        let same = move |_: usize, w: f64| {
            let d = kappa * kappa + w * w;
            (kappa / d, -w / d)
        };
        let (m, t) = floor(&target, robots, 6.0, &same).unwrap();
        let want = 2.0 * robots * v * v / (kappa * kappa);
        assert!(
            (m / want - 1.0).abs() < 1e-12 && (t / want - 1.0).abs() < 1e-12,
            "{m} {t} vs {want}"
        );
    }

    /// No moving target, no floor.
    #[test]
    fn a_static_target_or_none_has_no_floor() {
        assert_eq!(
            floor(&TargetMotion::Static(Vector3::new(1.0, 2.0, 3.0)), 4.0, 10.0, &lag),
            None
        );
        assert_eq!(floor(&TargetMotion::None, 4.0, 10.0, &lag), None);
    }
}
