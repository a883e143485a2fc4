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
