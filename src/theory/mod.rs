//! The theory each run is compared with, named by model (derivations in
//! docs/theory.md). Every number here is a prediction from the scenario
//! alone (plus, for the rigid model, the run's own fit window and how long
//! its actuators were saturated); where no model applies the prediction is
//! null and `reason` says why.
//!
//! Models, with κ the per-error rate (κ = K for law (6), K(N−1) for law (23)):
//! * integrator, continuous control: γ = γ₀ e^{−2κt};
//! * integrator, zero-order hold at period h: each error × (1 − κh) per
//!   period, so γ decays at −2 ln|1 − κh| / h;
//! * rigid (vehicle velocity loop v̇ = K_v (u − v) around the law, attitude
//!   assumed instantaneous): every relative error obeys
//!   ë + K_v ė + K_v κ e = 0 from rest, so γ = γ₀ φ(t)² with the same φ for
//!   all pairs; ζ = ½√(K_v/κ), ω_n = √(K_v κ);
//! * moving target without feed-forward: the errors settle to the target
//!   velocity filtered by the loop, and γ to a floor 2M‖e_ss‖² (M robots).

pub mod pursuit;

use crate::avoidance::strategy::Strategy;
use crate::control::enclosing::{Controller, Law};
use crate::control::kabsch;
use crate::metrics::tracker::Metrics;
use crate::scenario::{DynamicsModel, Scenario};
use crate::target::TargetMotion;
use nalgebra::Vector3;
use serde::Serialize;

/// How long the actuators of a rigid run were at a limit (where the
/// linearised model stops holding), as fractions of physics steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Saturation {
    /// Steps in which any rotor command was clamped to its thrust range.
    pub rotor_fraction: f64,
    /// Steps in which any drone's requested tilt was capped at max_tilt.
    pub tilt_fraction: f64,
}

/// `summary.json`'s `theory`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Theory {
    /// Which model the numbers come from; `None` when none applies.
    pub model: Option<String>,
    /// Predicted asymptotic decay rate of γ (1/s).
    pub gamma_rate: Option<f64>,
    /// The prediction fitted like `fitted_gamma_rate` (least squares of
    /// ln γ over the run's own fit window): what the fitted rate is
    /// compared with. Equal to `gamma_rate` for a pure exponential.
    pub gamma_rate_over_fit_window: Option<f64>,
    /// Moving target: predicted time-mean of γ once the transient has
    /// decayed (the floor the centroid's lag leaves).
    pub gamma_floor_mean: Option<f64>,
    /// The same floor averaged over the last third of this run: what the
    /// measured `gamma_mean_last_third` is compared with.
    pub gamma_floor_mean_last_third: Option<f64>,
    /// Rigid: damping ratio and natural frequency (rad/s) of every
    /// relative error, and its predicted overshoot past the goal (fraction).
    pub damping_ratio: Option<f64>,
    pub natural_frequency: Option<f64>,
    pub overshoot: Option<f64>,
    /// Rigid: how long the actuators were at a limit.
    pub saturation: Option<Saturation>,
    /// Cyclic pursuit: the settled shape and turn rate (integrator,
    /// continuous control, static target, no avoidance; otherwise null).
    pub pursuit: Option<pursuit::PursuitEquilibrium>,
    /// Why there is no prediction, or what it does not cover.
    pub reason: Option<String>,
}

impl Theory {
    fn none(reason: impl Into<String>) -> Self {
        Self {
            model: None,
            gamma_rate: None,
            gamma_rate_over_fit_window: None,
            gamma_floor_mean: None,
            gamma_floor_mean_last_third: None,
            damping_ratio: None,
            natural_frequency: None,
            overshoot: None,
            saturation: None,
            pursuit: None,
            reason: Some(reason.into()),
        }
    }
}

/// The linearised rigid loop of one relative error (docs/theory.md §3):
/// the velocity loop K_v around the law's rate κ, with the attitude loop as
/// a first-order lag τ = K_d/K_p on the achieved acceleration:
/// τ e‴ + ë + K_v ė + K_v κ e = 0 (τ = 0: the second-order loop).
struct RigidLoop {
    kv: f64,
    kappa: f64,
    tau: f64,
}

impl RigidLoop {
    /// Damping ratio of the velocity loop alone, ë + K_v ė + K_v κ e = 0.
    fn zeta(&self) -> f64 {
        0.5 * (self.kv / self.kappa).sqrt()
    }

    fn omega_n(&self) -> f64 {
        (self.kv * self.kappa).sqrt()
    }

    /// Roots of the characteristic polynomial (Durand–Kerner for the cubic).
    fn roots(&self) -> Vec<Complex> {
        let (kv, k2) = (self.kv, self.kv * self.kappa);
        if self.tau == 0.0 {
            let disc = Complex::new(kv * kv - 4.0 * k2, 0.0).sqrt();
            return vec![(disc - kv) * 0.5, (-disc - kv) * 0.5];
        }
        // Monic: s³ + b s² + c s + d.
        let (b, c, d) = (1.0 / self.tau, kv / self.tau, k2 / self.tau);
        let p = |z: Complex| ((z + b) * z + c) * z + d;
        let seed = Complex::new(0.4, 0.9);
        let mut z = [Complex::new(1.0, 0.0), seed, seed * seed];
        for _ in 0..200 {
            for i in 0..3 {
                let mut den = Complex::new(1.0, 0.0);
                for j in 0..3 {
                    if j != i {
                        den *= z[i] - z[j];
                    }
                }
                z[i] -= p(z[i]) / den;
            }
        }
        z.to_vec()
    }

    /// Decay rate of the slowest mode (1/s).
    fn sigma(&self) -> f64 {
        self.roots().iter().map(|r| -r.re).fold(f64::INFINITY, f64::min)
    }

    /// φ at the times `ts` (increasing), φ(0) = 1 from rest: RK4 on the
    /// state (e, ė, ë) (or (e, ė) for τ = 0). `None` when that would take
    /// more than [`MAX_PHI_STEPS`] steps (a lag τ far shorter than the
    /// window): bounded in time by construction.
    fn phi(&self, ts: &[f64]) -> Option<Vec<f64>> {
        let (kv, k2, tau) = (self.kv, self.kv * self.kappa, self.tau);
        let f = |x: [f64; 3]| -> [f64; 3] {
            if tau == 0.0 {
                [x[1], -kv * x[1] - k2 * x[0], 0.0]
            } else {
                [x[1], x[2], (-x[2] - kv * x[1] - k2 * x[0]) / tau]
            }
        };
        let h = if tau == 0.0 { 1e-3 } else { (tau / 20.0).min(1e-3) };
        let span = ts.last().copied().unwrap_or(0.0).max(0.0);
        let steps = span / h + ts.len() as f64;
        if steps.is_nan() || steps > MAX_PHI_STEPS {
            return None;
        }
        let (mut x, mut t) = ([1.0, 0.0, 0.0], 0.0);
        let mut out = Vec::with_capacity(ts.len());
        for &target in ts {
            while t < target - 1e-12 {
                let dt = h.min(target - t);
                let add = |a: [f64; 3], k: [f64; 3], s: f64| [a[0] + s * k[0], a[1] + s * k[1], a[2] + s * k[2]];
                let k1 = f(x);
                let k2v = f(add(x, k1, dt / 2.0));
                let k3 = f(add(x, k2v, dt / 2.0));
                let k4 = f(add(x, k3, dt));
                for i in 0..3 {
                    x[i] += dt / 6.0 * (k1[i] + 2.0 * k2v[i] + 2.0 * k3[i] + k4[i]);
                }
                t += dt;
            }
            out.push(x[0]);
        }
        Some(out)
    }

    /// H(iω) (re, im) of the error's response to the target velocity:
    /// (τs² + s + K_v(1 − ff)) / (τs³ + s² + K_v s + K_v κ) at s = iω.
    fn response(&self, omega: f64, feedforward: bool) -> (f64, f64) {
        let (kv, tau) = (self.kv, self.tau);
        let lead = if feedforward { 0.0 } else { kv };
        let num = Complex::new(lead - tau * omega * omega, omega);
        let den = Complex::new(kv * self.kappa - omega * omega, kv * omega - tau * omega.powi(3));
        let h = num / den;
        (h.re, h.im)
    }
}

/// Most RK4 steps [`RigidLoop::phi`] takes (about 0.1 s of arithmetic).
pub const MAX_PHI_STEPS: f64 = 4e6;

/// Just enough complex arithmetic for the cubic's roots.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    fn sqrt(self) -> Self {
        let r = self.re.hypot(self.im);
        let re = ((r + self.re) / 2.0).max(0.0).sqrt();
        let im = ((r - self.re) / 2.0)
            .max(0.0)
            .sqrt()
            .copysign(if self.im == 0.0 { 1.0 } else { self.im });
        Self { re, im }
    }
}

impl std::ops::Add for Complex {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
}
impl std::ops::Add<f64> for Complex {
    type Output = Self;
    fn add(self, o: f64) -> Self {
        Self::new(self.re + o, self.im)
    }
}
impl std::ops::Sub for Complex {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
}
impl std::ops::Sub<f64> for Complex {
    type Output = Self;
    fn sub(self, o: f64) -> Self {
        Self::new(self.re - o, self.im)
    }
}
impl std::ops::Neg for Complex {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.re, -self.im)
    }
}
impl std::ops::Mul for Complex {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)
    }
}
impl std::ops::Mul<f64> for Complex {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        Self::new(self.re * o, self.im * o)
    }
}
impl std::ops::MulAssign for Complex {
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}
impl std::ops::Div for Complex {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let d = o.re * o.re + o.im * o.im;
        Self::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}
impl std::ops::SubAssign for Complex {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

/// Least-squares slope of ln y over (t, y) samples, negated; `None` if a
/// sample is not positive.
fn fitted_rate(samples: &[(f64, f64)]) -> Option<f64> {
    if samples.len() < 2 || samples.iter().any(|p| p.1.is_nan() || p.1 <= 0.0) {
        return None;
    }
    let n = samples.len() as f64;
    let (mt, my) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, y)| (a + t / n, b + y.ln() / n));
    let (num, den) = samples.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
        (a + (t - mt) * (y.ln() - my), b + (t - mt) * (t - mt))
    });
    (den > 0.0).then(|| -num / den)
}

/// The pursuit equilibrium's model holds: integrator, continuous control,
/// a static target, law (6), nothing else acting on the commands.
fn pursuit_applies(s: &Scenario) -> bool {
    s.controller.cyclic_pursuit != 0.0
        && matches!(s.dynamics, DynamicsModel::Integrator)
        && s.control_stride.is_none()
        && matches!(s.target, TargetMotion::Static(_))
        && s.law == Law::Enclosing
        && s.avoidance == Strategy::None
        && s.controller.max_speed.is_none()
        && !s.controller.target_feedforward
}

/// Why the paper's models do not apply to this scenario, if they do not.
fn inapplicable(s: &Scenario) -> Option<String> {
    if s.avoidance != Strategy::None {
        return Some(format!(
            "avoidance ({}) changes gains or commands, so no closed-form rate applies",
            s.avoidance.label()
        ));
    }
    if s.controller.cyclic_pursuit != 0.0 {
        let settled = if pursuit_applies(s) {
            "theory.pursuit gives the settled shape and turn rate"
        } else {
            "theory.pursuit (the settled shape) is derived only for the integrator under continuous control around a static target"
        };
        return Some(format!(
            "cyclic pursuit keeps the robots gyrating: γ is not a decaying exponential; {settled}"
        ));
    }
    if s.controller.max_speed.is_some() {
        return Some("commands may saturate at max_speed: the rate holds only once none does".into());
    }
    // Remark 1: a degenerate start (A1 fails) with a non-collinear layout
    // leaves R ambiguous at t = 0.
    let target = s.target.position(0.0);
    let ctl = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
    let mut layout = s.offsets.clone();
    if s.law == Law::Enclosing {
        layout.push(Vector3::zeros());
    }
    let own = kabsch::rotation(&kabsch::cross_covariance(&layout, &layout)).singular_values;
    let collinear_layout = own[1] <= 1e-9 * own[0].max(f64::MIN_POSITIVE);
    if !collinear_layout && !ctl.rotation(&s.robots, target).satisfies_a1(1e-9) {
        return Some("degenerate start (assumption A1 fails at t = 0): R is not unique".into());
    }
    None
}

/// H(iω) as (re, im): the steady-state error's response to the target
/// velocity, e = −H v_N.
type Response<'a> = &'a dyn Fn(f64) -> (f64, f64);

/// The floor's predictions for a moving target: (time-mean of γ_ss over all
/// time, mean of γ_ss over the last third of a run ending at `end`), with
/// γ_ss(t) = 2M‖e_ss(t)‖² (T3, T4). `None` for a static target.
fn floor(target: &TargetMotion, robots: f64, end: f64, h: Response) -> Option<(f64, f64)> {
    let (h0, _) = h(0.0);
    let long_run = match target {
        TargetMotion::Sinusoid {
            drift,
            amplitude,
            omega,
            ..
        } => (0..3)
            .map(|a| {
                let (hr, hi) = h(omega[a]);
                let b = (amplitude[a] * omega[a]).abs() * hr.hypot(hi);
                (drift[a] * h0).powi(2) + if omega[a] != 0.0 { 0.5 * b * b } else { 0.0 }
            })
            .sum::<f64>(),
        TargetMotion::Waypoints { speed, .. } => (speed * h0).powi(2),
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
                    let (hr, hi) = h(omega[a]);
                    let theta = omega[a] * t + phase[a];
                    let osc = amplitude[a] * omega[a] * (hr * theta.cos() - hi * theta.sin());
                    (drift[a] * h0 + osc).powi(2)
                })
                .sum(),
            _ => target.velocity(t).map_or(0.0, |v| (v * h0).norm_squared()),
        }
    };
    let n = 3000;
    let tail = (0..=n)
        .map(|k| e_ss(end * (2.0 + k as f64 / n as f64) / 3.0))
        .sum::<f64>()
        / (n + 1) as f64;
    Some((2.0 * robots * long_run, 2.0 * robots * tail))
}

/// The theory for a scenario, given what its run measured.
/// `end` is the time of the run's last recorded row (s).
pub fn predict(s: &Scenario, m: &Metrics, saturation: Option<Saturation>, end: f64) -> Theory {
    if let Some(reason) = inapplicable(s) {
        let pursuit = pursuit_applies(s)
            .then(|| {
                let ctl = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
                pursuit::equilibrium(
                    &s.offsets,
                    ctl.pursuit_next(),
                    s.controller.gain,
                    s.controller.cyclic_pursuit,
                    s.controller.pursuit_tangent,
                )
            })
            .flatten();
        return Theory {
            saturation,
            pursuit,
            ..Theory::none(reason)
        };
    }
    let robots = s.robot_count() as f64;
    let kappa = match s.law {
        Law::Enclosing => s.controller.gain,
        Law::FormationOnly => s.controller.gain * robots,
    };
    let law = match s.law {
        Law::Enclosing => "law (6)",
        Law::FormationOnly => "law (23)",
    };
    let ff = s.controller.target_feedforward;
    let moving = matches!(s.target, TargetMotion::Sinusoid { .. } | TargetMotion::Waypoints { .. });
    let noise = s
        .sensing_noise
        .map(|(std, _)| format!("sensing noise (σ = {std} m) sets a floor the rate does not describe"));
    let window = m.fit_window;
    match &s.dynamics {
        DynamicsModel::Integrator => {
            if moving && !ff {
                // H = 1/(κ + iω).
                let h = |w: f64| {
                    let d = kappa * kappa + w * w;
                    (kappa / d, -w / d)
                };
                let fl = floor(&s.target, robots, end, &h);
                let waypoints = matches!(s.target, TargetMotion::Waypoints { .. });
                return Theory {
                    model: Some(format!(
                        "integrator, {law}, moving target without feed-forward: steady-state lag e = −v/(s + κ){}",
                        if s.control_stride.is_some() {
                            " (continuous-time, ωh ≪ 1)"
                        } else {
                            ""
                        }
                    )),
                    gamma_floor_mean: fl.map(|f| f.0),
                    gamma_floor_mean_last_third: fl.map(|f| f.1),
                    reason: Some(if waypoints {
                        "no decay rate: γ settles at a floor (the constant-speed floor, while the target moves; 0 after it stops)".into()
                    } else {
                        "no decay rate: γ settles at a floor".into()
                    }),
                    ..Theory::none("")
                };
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
            Theory {
                model: Some(model),
                gamma_rate: rate,
                gamma_rate_over_fit_window: rate,
                reason: if rate.is_none() {
                    Some("deadbeat (κh = 1): the errors vanish in one period".into())
                } else {
                    noise
                },
                ..Theory::none("")
            }
        }
        DynamicsModel::Rigid { vehicle, .. } => {
            let lp = RigidLoop {
                kv: vehicle.velocity_gain,
                kappa,
                tau: vehicle.rate_gain / vehicle.attitude_gain,
            };
            let model = format!(
                "rigid, linearised: velocity loop K_v = {} around {law}, attitude loop as a lag τ = K_d/K_p = {:.4} s: τ e‴ + ë + K_v ė + K_v κ e = 0",
                lp.kv, lp.tau
            );
            // The run's own rows, or 20 s at 100 Hz for the overshoot.
            let times: Vec<f64> = match window {
                Some(w) => (0..w.samples)
                    .map(|k| w.t_first + (w.t_last - w.t_first) * k as f64 / (w.samples.max(2) - 1) as f64)
                    .collect(),
                None => (0..=2000).map(|k| k as f64 * 0.01).collect(),
            };
            let Some(phi) = lp.phi(&times) else {
                return Theory::none(format!(
                    "the attitude lag τ = {} s is too short against the {} s window to integrate within {MAX_PHI_STEPS:e} steps",
                    crate::error::compact(lp.tau),
                    crate::error::compact(times.last().copied().unwrap_or(0.0))
                ));
            };
            let overshoot = phi.iter().fold(0.0f64, |m, p| m.max(-p));
            let base = Theory {
                model: Some(model),
                damping_ratio: Some(lp.zeta()),
                natural_frequency: Some(lp.omega_n()),
                overshoot: Some(overshoot),
                saturation,
                ..Theory::none("")
            };
            if moving {
                let fl = floor(&s.target, robots, end, &|w| lp.response(w, ff));
                if fl.is_some_and(|f| f.0 > 0.0) {
                    return Theory {
                        gamma_floor_mean: fl.map(|f| f.0),
                        gamma_floor_mean_last_third: fl.map(|f| f.1),
                        reason: Some("no decay rate: γ settles at a floor".into()),
                        ..base
                    };
                }
            }
            let rate = 2.0 * lp.sigma();
            // γ = γ₀ φ²; where φ crosses zero in the window the fit follows
            // the envelope, whose rate is the asymptotic one.
            let samples: Vec<(f64, f64)> = times.iter().zip(&phi).map(|(t, p)| (*t, p * p)).collect();
            let over_window = if window.is_some() && phi.iter().all(|p| *p > 0.0) {
                fitted_rate(&samples)
            } else {
                Some(rate)
            };
            Theory {
                gamma_rate: Some(rate),
                gamma_rate_over_fit_window: over_window,
                reason: Some(
                    [
                        Some("holds while no rotor saturates and the tilt stays below max_tilt (see saturation); rotor lag, the control period and the turn of R are neglected".to_string()),
                        noise,
                    ]
                    .into_iter()
                    .flatten()
                    .collect::<Vec<_>>()
                    .join("; "),
                ),
                ..base
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without the attitude lag φ has closed forms: (1 + 2t)e^{−2t} for
    /// K_v = 4, κ = 1 (critical) and the underdamped one for κ = 2.5.
    #[test]
    fn phi_matches_the_second_order_closed_forms() {
        let ts: Vec<f64> = (0..50).map(|k| k as f64 * 0.1).collect();
        let crit = RigidLoop {
            kv: 4.0,
            kappa: 1.0,
            tau: 0.0,
        };
        for (t, p) in ts.iter().zip(crit.phi(&ts).unwrap()) {
            assert!((p - (1.0 + 2.0 * t) * (-2.0 * t).exp()).abs() < 1e-9, "t {t}");
        }
        let under = RigidLoop {
            kv: 4.0,
            kappa: 2.5,
            tau: 0.0,
        };
        let (sigma, wd) = (2.0, (10.0f64 - 4.0).sqrt());
        for (t, p) in ts.iter().zip(under.phi(&ts).unwrap()) {
            let exact = (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin());
            assert!((p - exact).abs() < 1e-9, "t {t}");
        }
        assert!((crit.sigma() - 2.0).abs() < 1e-6 && (under.sigma() - 2.0).abs() < 1e-12);
        assert!((crit.zeta() - 1.0).abs() < 1e-12 && (under.zeta() - 0.632_455_532).abs() < 1e-9);
    }

    /// The cubic's roots are roots, and its φ solves the ODE (finite differences).
    #[test]
    fn the_lagged_loop_is_solved() {
        let lp = RigidLoop {
            kv: 4.0,
            kappa: 1.0,
            tau: 0.07,
        };
        for r in lp.roots() {
            let v = ((r * 0.07 + 1.0) * r + 4.0) * r + 4.0;
            assert!(v.re.hypot(v.im) < 1e-9, "{r:?}");
        }
        let h = 1e-3;
        let ts: Vec<f64> = (0..5).map(|k| 1.0 + k as f64 * h).collect();
        let p = lp.phi(&ts).unwrap();
        let d1 = (p[3] - p[1]) / (2.0 * h);
        let d2 = (p[3] - 2.0 * p[2] + p[1]) / (h * h);
        let d3 = (p[4] - 2.0 * p[3] + 2.0 * p[1] - p[0]) / (2.0 * h * h * h);
        let res = 0.07 * d3 + d2 + 4.0 * d1 + 4.0 * p[2];
        assert!(res.abs() < 1e-4, "residual {res}");
        // The lag slows the slowest mode: σ below the lag-free 2.
        assert!(lp.sigma() < 2.0 && lp.sigma() > 1.0);
    }

    /// Issue 25 finding 1: a lag τ of 2.5e-9 s (rate_gain 1e-6 over
    /// attitude_gain 400) made φ take 8e10 RK4 steps (minutes); now the
    /// step count is capped and φ says it cannot, at once.
    #[test]
    fn issue_25_a_vanishing_lag_does_not_hang_phi() {
        let lp = RigidLoop {
            kv: 4.0,
            kappa: 1.0,
            tau: 1e-6 / 400.0,
        };
        let ts: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
        let start = std::time::Instant::now();
        assert!(lp.phi(&ts).is_none());
        assert!(start.elapsed().as_secs_f64() < 1.0);
        // The shortest lag validation lets through (τ ≥ 1e-4 s) over 10 s fits.
        let shortest = RigidLoop { tau: 1e-4, ..lp };
        assert!(shortest.phi(&ts).is_some());
    }

    #[test]
    fn static_gain_of_the_floor_filter() {
        let lp = RigidLoop {
            kv: 4.0,
            kappa: 2.0,
            tau: 0.07,
        };
        // A constant target velocity leaves e = −v/κ with or without the loop.
        assert_eq!(lp.response(0.0, false), (0.5, 0.0));
        assert_eq!(lp.response(0.0, true), (0.0, 0.0));
        // Without the loop (τ → 0, K_v → ∞) H tends to 1/(κ + iω).
        let stiff = RigidLoop {
            kv: 1e9,
            kappa: 2.0,
            tau: 0.0,
        };
        let (re, im) = stiff.response(0.3, false);
        let d = 4.0 + 0.09;
        assert!((re - 2.0 / d).abs() < 1e-6 && (im + 0.3 / d).abs() < 1e-6, "{re} {im}");
    }
}
