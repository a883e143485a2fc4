//! Wind: spatially uniform air velocity w(t), felt by each drone through its
//! linear drag, F = c (w − v) (the plant already applies −c v, so wind adds
//! c w). Constant, a sinusoidal gust, or Dryden turbulence (MIL-F-8785C)
//! on top of a mean wind.
//!
//! Dryden: three independent channels, white noise through the shaping
//! filters of the standard, with V = |mean wind| (Taylor's frozen
//! turbulence carried past a hovering drone by the mean wind):
//! H_u(s) ∝ 1/(1 + τ_u s), H_v,w(s) ∝ (1 + √3 τ s)/(1 + τ s)², τ = L/V.
//! Each filter is discretised exactly (the linear SDE's transition and
//! noise covariance over one step), scaled to stationary standard
//! deviation σ, and started from its stationary distribution, so the
//! statistics do not depend on dt. u is along the mean wind, v horizontal
//! and perpendicular to it, w completes the frame (vertical for a
//! horizontal mean wind). Seeded ChaCha8: the same seed gives the same bits.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Dryden turbulence parameters (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenParams {
    /// Mean wind (m/s, world); its speed V sets the time scales L/V.
    pub mean: Vector3<f64>,
    /// σ_u, σ_v, σ_w (m/s).
    pub intensity: Vector3<f64>,
    /// L_u, L_v, L_w (m).
    pub scale_length: Vector3<f64>,
    pub seed: u64,
}

/// Which wind blows.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum WindModel {
    #[default]
    None,
    Constant(Vector3<f64>),
    /// w(t) = mean + amplitude · sin(2π t / period).
    Gust {
        mean: Vector3<f64>,
        amplitude: Vector3<f64>,
        period: f64,
    },
    Dryden(DrydenParams),
}

/// ∫₀¹ uⁿ e^{−x u} du for n = 0, 1, 2: a series for small x (the closed
/// forms cancel catastrophically there), the closed forms otherwise.
fn moment(n: usize, x: f64) -> f64 {
    if x < 0.5 {
        let (mut term, mut sum) = (1.0, 0.0);
        for k in 0..30 {
            sum += term / (n + k + 1) as f64;
            term *= -x / (k + 1) as f64;
        }
        sum
    } else {
        let e = (-x).exp();
        match n {
            0 => (1.0 - e) / x,
            1 => (1.0 - e * (1.0 + x)) / (x * x),
            _ => (2.0 - e * (2.0 + 2.0 * x + x * x)) / (x * x * x),
        }
    }
}

/// One first-order channel: x ← a x + σ √(1 − a²) n (exact for an
/// Ornstein–Uhlenbeck process of variance σ²).
#[derive(Debug, Clone)]
struct FirstOrder {
    a: f64,
    gain: f64,
    x: f64,
}

impl FirstOrder {
    fn new(sigma: f64, lambda: f64, dt: f64, rng: &mut ChaCha8Rng) -> Self {
        let a = (-lambda * dt).exp();
        let x0: f64 = StandardNormal.sample(rng);
        Self {
            a,
            gain: sigma * (1.0 - a * a).max(0.0).sqrt(),
            x: sigma * x0,
        }
    }

    fn step(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        let n: f64 = StandardNormal.sample(rng);
        self.x = self.a * self.x + self.gain * n;
        self.x
    }
}

/// One second-order channel (1 + √3 τ s)/(1 + τ s)², λ = 1/τ, as
/// ẋ₁ = −λx₁ + η, ẋ₂ = −λx₂ + x₁, y = σ λ^{3/2} (√3/λ x₁ + (1 − √3) x₂),
/// whose stationary variance is σ² (docs/aero.md).
#[derive(Debug, Clone)]
struct SecondOrder {
    decay: f64,
    dt: f64,
    /// Cholesky factor (l11, l21, l22) of the one-step noise covariance.
    chol: (f64, f64, f64),
    out: (f64, f64),
    x: (f64, f64),
}

impl SecondOrder {
    fn new(sigma: f64, lambda: f64, dt: f64, rng: &mut ChaCha8Rng) -> Self {
        // Noise covariance over h: ∫₀ʰ e^{−2λs} (1, s)ᵀ(1, s) ds.
        let x = 2.0 * lambda * dt;
        let q = (dt * moment(0, x), dt * dt * moment(1, x), dt * dt * dt * moment(2, x));
        let chol = |q: (f64, f64, f64)| {
            let l11 = q.0.sqrt();
            let l21 = q.1 / l11;
            (l11, l21, (q.2 - l21 * l21).max(0.0).sqrt())
        };
        // Stationary covariance (h → ∞) for the start.
        let p = (
            1.0 / (2.0 * lambda),
            1.0 / (4.0 * lambda * lambda),
            1.0 / (4.0 * lambda.powi(3)),
        );
        let start = chol(p);
        let (n1, n2): (f64, f64) = (StandardNormal.sample(rng), StandardNormal.sample(rng));
        let scale = sigma * lambda.powf(1.5);
        Self {
            decay: (-lambda * dt).exp(),
            dt,
            chol: chol(q),
            out: (scale * 3f64.sqrt() / lambda, scale * (1.0 - 3f64.sqrt())),
            x: (start.0 * n1, start.1 * n1 + start.2 * n2),
        }
    }

    fn step(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        let (n1, n2): (f64, f64) = (StandardNormal.sample(rng), StandardNormal.sample(rng));
        let (x1, x2) = self.x;
        let (l11, l21, l22) = self.chol;
        self.x = (
            self.decay * x1 + l11 * n1,
            self.decay * (self.dt * x1 + x2) + l21 * n1 + l22 * n2,
        );
        self.out.0 * self.x.0 + self.out.1 * self.x.1
    }
}

#[derive(Debug, Clone)]
struct Dryden {
    mean: Vector3<f64>,
    /// Unit vectors of the u, v, w channels (world).
    axes: [Vector3<f64>; 3],
    u: FirstOrder,
    v: SecondOrder,
    w: SecondOrder,
    rng: ChaCha8Rng,
}

impl Dryden {
    /// `p.mean` must be non-zero and the intensities and lengths > 0
    /// (validated by the scenario layer).
    fn new(p: &DrydenParams, dt: f64) -> Self {
        let speed = p.mean.norm();
        let eu = p.mean / speed;
        let side = Vector3::z().cross(&eu);
        let ev = if side.norm() > 1e-9 {
            side.normalize()
        } else {
            Vector3::y()
        };
        let ew = eu.cross(&ev);
        let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
        let lam = |k: usize| speed / p.scale_length[k];
        let u = FirstOrder::new(p.intensity.x, lam(0), dt, &mut rng);
        let v = SecondOrder::new(p.intensity.y, lam(1), dt, &mut rng);
        let w = SecondOrder::new(p.intensity.z, lam(2), dt, &mut rng);
        Self {
            mean: p.mean,
            axes: [eu, ev, ew],
            u,
            v,
            w,
            rng,
        }
    }

    fn step(&mut self) -> Vector3<f64> {
        let (u, v, w) = (
            self.u.step(&mut self.rng),
            self.v.step(&mut self.rng),
            self.w.step(&mut self.rng),
        );
        self.mean + self.axes[0] * u + self.axes[1] * v + self.axes[2] * w
    }
}

/// The wind of one run, stepped once per physics step.
#[derive(Debug, Clone)]
pub struct Wind {
    model: WindModel,
    dryden: Option<Box<Dryden>>,
}

impl Wind {
    pub fn new(model: WindModel, dt: f64) -> Self {
        let dryden = match &model {
            WindModel::Dryden(p) => Some(Box::new(Dryden::new(p, dt))),
            _ => None,
        };
        Self { model, dryden }
    }

    pub fn is_calm(&self) -> bool {
        self.model == WindModel::None
    }

    /// The wind velocity (m/s, world) for the step starting at `t`; Dryden
    /// advances its filters by one step per call.
    pub fn next(&mut self, t: f64) -> Vector3<f64> {
        match (&self.model, &mut self.dryden) {
            (_, Some(d)) => d.step(),
            (WindModel::Constant(w), _) => *w,
            (
                WindModel::Gust {
                    mean,
                    amplitude,
                    period,
                },
                _,
            ) => mean + amplitude * (std::f64::consts::TAU * t / period).sin(),
            _ => Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(seed: u64) -> DrydenParams {
        DrydenParams {
            mean: Vector3::new(3.0, 0.0, 0.0),
            intensity: Vector3::new(1.0, 0.7, 0.4),
            scale_length: Vector3::new(6.0, 3.0, 1.5),
            seed,
        }
    }

    fn series(p: &DrydenParams, dt: f64, n: usize) -> Vec<Vector3<f64>> {
        let mut w = Wind::new(WindModel::Dryden(*p), dt);
        (0..n).map(|k| w.next(k as f64 * dt) - p.mean).collect()
    }

    #[test]
    fn the_same_seed_gives_the_same_bits_and_another_seed_does_not() {
        let a = series(&params(5), 1e-3, 2000);
        let b = series(&params(5), 1e-3, 2000);
        let bits = |v: &[Vector3<f64>]| v.iter().flat_map(|x| x.iter().map(|c| c.to_bits())).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&series(&params(6), 1e-3, 2000)));
    }

    /// Stationary standard deviations σ_u, σ_v, σ_w (many correlation
    /// times, so the sample σ is within a few % of the truth: 2000 L/V for u
    /// gives a standard error of about 1/√1000 ≈ 3 %), at two step sizes
    /// 10× apart (exact discretisation: the statistics do not depend on dt).
    #[test]
    fn channels_have_the_asked_intensity_at_any_step() {
        let p = params(11);
        for dt in [0.01, 0.1] {
            let n = (4000.0 / dt) as usize;
            let s = series(&p, dt, n);
            for (k, sigma) in p.intensity.iter().enumerate() {
                let var = s.iter().map(|x| x[k] * x[k]).sum::<f64>() / n as f64;
                let sd = var.sqrt();
                assert!((sd / sigma - 1.0).abs() < 0.08, "dt {dt} axis {k}: sd {sd} vs {sigma}");
            }
        }
    }

    /// The u channel's autocorrelation is e^{−V|τ|/L_u} (first-order Dryden):
    /// at a lag of L_u/V it is e^{−1} = 0.368.
    #[test]
    fn longitudinal_autocorrelation_is_exponential_with_the_scale_length() {
        let p = params(3);
        let dt = 0.02;
        let n = 400_000;
        let s = series(&p, dt, n);
        let lag = (p.scale_length.x / p.mean.norm() / dt).round() as usize;
        let c0 = s.iter().map(|x| x.x * x.x).sum::<f64>();
        let cl = s.windows(lag + 1).map(|w| w[0].x * w[lag].x).sum::<f64>();
        let rho = cl / c0;
        assert!((rho - (-1f64).exp()).abs() < 0.04, "{rho}");
    }

    #[test]
    fn moments_match_their_closed_forms_across_the_switch() {
        for n in 0..3 {
            let (a, b) = (moment(n, 0.4999999), moment(n, 0.5));
            assert!((a / b - 1.0).abs() < 1e-6, "n {n}: {a} {b}");
        }
        assert!((moment(0, 1e-8) - 1.0).abs() < 1e-8);
        assert!((moment(2, 0.0) - 1.0 / 3.0).abs() < 1e-15);
    }

    /// Round 6: x = 0.5 is on the closed-form side of the switch, where
    /// (1 − e^{−x})/x is accurate: ∫₀¹ e^{−u/2} du = 2(1 − e^{−1/2}) =
    /// 0.786938680574733152792… (mpmath, 30 digits), and moment(0, 0.5) is
    /// that to within one ulp (2⁻⁵³ here). The 30-term series summed at x =
    /// 0.5 lands 3 ulp off (0x1.92e9a0720d3e9p-1 against …3ecp-1).
    #[test]
    fn at_the_switch_the_closed_form_is_within_an_ulp() {
        // 0.786938680574733152792… rounded to the nearest f64.
        let exact = 0.786_938_680_574_733_2_f64;
        let got = moment(0, 0.5);
        assert!((got - exact).abs() <= 2f64.powi(-53), "{got:e} vs {exact:e}");
    }

    #[test]
    fn constant_and_gust() {
        let mut c = Wind::new(WindModel::Constant(Vector3::new(1.0, 2.0, 0.0)), 1e-3);
        assert_eq!(c.next(5.0), Vector3::new(1.0, 2.0, 0.0));
        let mut g = Wind::new(
            WindModel::Gust {
                mean: Vector3::new(1.0, 0.0, 0.0),
                amplitude: Vector3::new(0.0, 2.0, 0.0),
                period: 4.0,
            },
            1e-3,
        );
        let w = g.next(1.0);
        assert!((w - Vector3::new(1.0, 2.0, 0.0)).norm() < 1e-12, "{w}");
        assert!(Wind::new(WindModel::None, 1e-3).is_calm());
    }

    /// Dryden with the mean wind along a diagonal, (2, 1, 2) m/s (V = 3):
    /// the deviation from the mean splits into the three channels along a
    /// frame built here by hand (u along the mean, v horizontal and
    /// perpendicular to it, w = u × v, which is not vertical now), with
    /// nothing left over; each channel has its σ, the channels are
    /// uncorrelated, and each autocorrelation is the Fourier pair of its
    /// transfer function's spectrum: e^{−ξ/L} for u's 1/(1 + τ s), and
    /// (1 − ξ/(2L)) e^{−ξ/L} for v's and w's (1 + √3 τ s)/(1 + τ s)² (the
    /// MIL-F-8785C lateral correlation, zero at ξ = Vt = 2L), checked at
    /// lags of ½, 1, 2 and 3 τ = L/V.
    #[test]
    fn dryden_along_a_diagonal_has_all_three_spectra() {
        let p = DrydenParams {
            mean: Vector3::new(2.0, 1.0, 2.0),
            intensity: Vector3::new(1.0, 0.7, 0.4),
            scale_length: Vector3::new(6.0, 3.0, 1.5),
            seed: 21,
        };
        let speed = 3.0;
        let eu = Vector3::new(2.0, 1.0, 2.0) / 3.0;
        let ev = Vector3::new(-1.0, 2.0, 0.0) / 5f64.sqrt();
        let ew = eu.cross(&ev);
        assert!(ew.z.abs() < 0.9, "w is not vertical for this mean");
        let dt = 0.02;
        let n = 400_000;
        let s = series(&p, dt, n);
        let ch: Vec<[f64; 3]> = s.iter().map(|d| [d.dot(&eu), d.dot(&ev), d.dot(&ew)]).collect();
        for (d, c) in s.iter().zip(&ch) {
            let back = eu * c[0] + ev * c[1] + ew * c[2];
            assert!((d - back).norm() < 1e-12, "the frame is orthonormal");
        }
        let corr = |a: usize, b: usize, lag: usize| -> f64 {
            let num = ch.windows(lag + 1).map(|w| w[0][a] * w[lag][b]).sum::<f64>() / (n - lag) as f64;
            num / (p.intensity[a] * p.intensity[b])
        };
        for k in 0..3 {
            let sd = corr(k, k, 0).sqrt();
            assert!((sd - 1.0).abs() < 0.08, "channel {k}: sd {sd} of σ");
        }
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let r = corr(a, b, 0);
            assert!(r.abs() < 0.05, "channels {a} and {b} correlate: {r}");
        }
        for k in 0..3 {
            let tau = p.scale_length[k] / speed;
            for m in [0.5, 1.0, 2.0, 3.0] {
                let lag = (m * tau / dt).round() as usize;
                let x = lag as f64 * dt / tau;
                let want = if k == 0 {
                    (-x).exp()
                } else {
                    (1.0 - x / 2.0) * (-x).exp()
                };
                let got = corr(k, k, lag) / corr(k, k, 0);
                assert!((got - want).abs() < 0.04, "channel {k} at {m} τ: {got} vs {want}");
            }
        }
    }

    /// The gust is w(t) = mean + amplitude · sin(2π t / period) (the
    /// variant's doc) at phases where the sine is ½, −1, √2/2 and 0.
    #[test]
    fn the_gust_is_the_documented_sinusoid() {
        let (mean, amp, period) = (Vector3::new(1.0, -0.5, 0.0), Vector3::new(0.0, 2.0, -1.0), 4.0);
        let mut g = Wind::new(
            WindModel::Gust {
                mean,
                amplitude: amp,
                period,
            },
            1e-3,
        );
        assert!(!g.is_calm());
        for (t, sine) in [
            (period / 12.0, 0.5),
            (0.75 * period, -1.0),
            (period / 8.0, 0.5f64.sqrt()),
            (2.0 * period, 0.0),
        ] {
            let want = mean + amp * sine;
            let got = g.next(t);
            assert!((got - want).norm() < 1e-12, "t = {t}: {got} vs {want}");
        }
        assert!(!Wind::new(WindModel::Constant(Vector3::new(0.5, 0.0, 0.0)), 1e-3).is_calm());
    }

    /// Dryden, recomputed here from the documented model alone and driven
    /// by the same seeded normal stream (ChaCha8 seeded with `seed`; the
    /// start states of u, v, w, then per step one normal for u and two
    /// each for v and w): u is an Ornstein–Uhlenbeck process of variance
    /// σ_u² stepped exactly, x ← a x + σ√(1 − a²) n with a = e^{−λh};
    /// v and w are the state (x₁, x₂) of ẋ₁ = −λx₁ + η, ẋ₂ = −λx₂ + x₁
    /// stepped by the matrix exponential e^{−λh}[[1, 0], [h, 1]] plus the
    /// lower Cholesky factor of the one-step noise covariance
    /// Q = ∫₀ʰ e^{−2λs} (1, s)ᵀ(1, s) ds (Simpson's rule here, not the
    /// code's series), started from the stationary covariance (the
    /// Lyapunov equation's P = (1/2λ, 1/4λ², 1/4λ³)), and read out as
    /// y = σλ^{3/2}(√3/λ x₁ + (1 − √3) x₂), whose variance c P cᵀ is σ²;
    /// the wind is mean + u e_u + v e_v + w e_w in the hand-built frame.
    /// The bits of a seed's wind are a contract (same seed, same run), and
    /// a sign flipped anywhere (same statistics, different wind) fails.
    #[test]
    fn dryden_is_the_exact_transition_driven_by_the_seeded_stream() {
        let p = DrydenParams {
            mean: Vector3::new(2.0, 1.0, 2.0),
            intensity: Vector3::new(1.0, 0.7, 0.4),
            scale_length: Vector3::new(6.0, 3.0, 1.5),
            seed: 9,
        };
        let (dt, speed) = (0.02, 3.0);
        let eu = p.mean / speed;
        let ev = Vector3::new(-1.0, 2.0, 0.0) / 5f64.sqrt();
        let ew = eu.cross(&ev);
        let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
        let mut normal = move || -> f64 { StandardNormal.sample(&mut rng) };
        let lam = |k: usize| speed / p.scale_length[k];
        let chol = |a: f64, b: f64, c: f64| {
            let l11 = a.sqrt();
            let l21 = b / l11;
            (l11, l21, (c - l21 * l21).sqrt())
        };
        let simpson = |f: &dyn Fn(f64) -> f64| {
            let m = 2000;
            let h = dt / m as f64;
            (0..=m)
                .map(|i| {
                    let w = if i == 0 || i == m {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * f(i as f64 * h)
                })
                .sum::<f64>()
                * h
                / 3.0
        };
        // u.
        let a = (-lam(0) * dt).exp();
        let mut xu = p.intensity.x * normal();
        // v and w: (λ, σ, Cholesky factor of Q, state).
        type Channel = (f64, f64, (f64, f64, f64), (f64, f64));
        let mut lateral: Vec<Channel> = Vec::new();
        for k in [1, 2] {
            let l = lam(k);
            let q = |n: i32| simpson(&|s: f64| (-2.0 * l * s).exp() * s.powi(n));
            let lq = chol(q(0), q(1), q(2));
            let lp = chol(1.0 / (2.0 * l), 1.0 / (4.0 * l * l), 1.0 / (4.0 * l.powi(3)));
            let (n1, n2) = (normal(), normal());
            lateral.push((l, p.intensity[k], lq, (lp.0 * n1, lp.1 * n1 + lp.2 * n2)));
            // The read-out has variance σ² under P.
            let c = (3f64.sqrt() * l.sqrt(), l.powf(1.5) * (1.0 - 3f64.sqrt()));
            let var = c.0 * c.0 / (2.0 * l) + 2.0 * c.0 * c.1 / (4.0 * l * l) + c.1 * c.1 / (4.0 * l.powi(3));
            assert!((var - 1.0).abs() < 1e-12, "read-out variance {var} σ²");
        }
        let mut wind = Wind::new(WindModel::Dryden(p), dt);
        let mut biggest = 0.0f64;
        for step in 0..300 {
            xu = a * xu + p.intensity.x * (1.0 - a * a).sqrt() * normal();
            let mut y = [0.0; 2];
            for (yk, (l, sigma, (l11, l21, l22), x)) in y.iter_mut().zip(lateral.iter_mut()) {
                let (n1, n2) = (normal(), normal());
                let e = (-*l * dt).exp();
                *x = (e * x.0 + *l11 * n1, e * (dt * x.0 + x.1) + *l21 * n1 + *l22 * n2);
                *yk = *sigma * l.powf(1.5) * (3f64.sqrt() / *l * x.0 + (1.0 - 3f64.sqrt()) * x.1);
            }
            let want = p.mean + eu * xu + ev * y[0] + ew * y[1];
            let got = wind.next(step as f64 * dt);
            assert!((got - want).norm() < 1e-9, "step {step}: {got} vs {want}");
            biggest = biggest.max((want - p.mean).norm());
        }
        assert!(biggest > 0.5, "the turbulence is there: {biggest}");
    }
}
