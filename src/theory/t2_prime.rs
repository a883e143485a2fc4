//! (T2′), the documented approximation of the rigid loop (docs/theory.md
//! §3): the velocity loop K_v around the law's rate κ, the attitude loop as
//! a first-order lag τ = K_d/K_p applied to every axis. Kept for
//! comparison (`theory.t2_prime_gamma_rate`); the prediction is the
//! vehicle's own linearisation (`vehicle_loop`).

/// The linearised rigid loop of one relative error (docs/theory.md §3):
/// the velocity loop K_v around the law's rate κ, with the attitude loop as
/// a first-order lag τ = K_d/K_p on the achieved acceleration:
/// τ e‴ + ë + K_v ė + K_v κ e = 0 (τ = 0: the second-order loop).
pub struct RigidLoop {
    pub kv: f64,
    pub kappa: f64,
    pub tau: f64,
}

impl RigidLoop {
    /// Damping ratio of the velocity loop alone, ë + K_v ė + K_v κ e = 0.
    #[cfg(test)]
    pub fn zeta(&self) -> f64 {
        0.5 * (self.kv / self.kappa).sqrt()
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
    pub fn sigma(&self) -> f64 {
        self.roots().iter().map(|r| -r.re).fold(f64::INFINITY, f64::min)
    }

    /// φ at the times `ts` (increasing), φ(0) = 1 from rest: RK4 on the
    /// state (e, ė, ë) (or (e, ė) for τ = 0).
    #[cfg(test)]
    pub fn phi(&self, ts: &[f64]) -> Vec<f64> {
        let (kv, k2, tau) = (self.kv, self.kv * self.kappa, self.tau);
        let f = |x: [f64; 3]| -> [f64; 3] {
            if tau == 0.0 {
                [x[1], -kv * x[1] - k2 * x[0], 0.0]
            } else {
                [x[1], x[2], (-x[2] - kv * x[1] - k2 * x[0]) / tau]
            }
        };
        let h = if tau == 0.0 { 1e-3 } else { (tau / 20.0).min(1e-3) };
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
        out
    }

    /// H(iω) (re, im) of the error's response to the target velocity:
    /// (τs² + s + K_v(1 − ff)) / (τs³ + s² + K_v s + K_v κ) at s = iω.
    #[cfg(test)]
    fn response(&self, omega: f64, feedforward: bool) -> (f64, f64) {
        let (kv, tau) = (self.kv, self.tau);
        let lead = if feedforward { 0.0 } else { kv };
        let num = Complex::new(lead - tau * omega * omega, omega);
        let den = Complex::new(kv * self.kappa - omega * omega, kv * omega - tau * omega.powi(3));
        let h = num / den;
        (h.re, h.im)
    }
}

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

#[cfg(test)]
pub(crate) mod tests {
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
        for (t, p) in ts.iter().zip(crit.phi(&ts)) {
            assert!((p - (1.0 + 2.0 * t) * (-2.0 * t).exp()).abs() < 1e-9, "t {t}");
        }
        let under = RigidLoop {
            kv: 4.0,
            kappa: 2.5,
            tau: 0.0,
        };
        let (sigma, wd) = (2.0, (10.0f64 - 4.0).sqrt());
        for (t, p) in ts.iter().zip(under.phi(&ts)) {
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
        let p = lp.phi(&ts);
        let d1 = (p[3] - p[1]) / (2.0 * h);
        let d2 = (p[3] - 2.0 * p[2] + p[1]) / (h * h);
        let d3 = (p[4] - 2.0 * p[3] + 2.0 * p[1] - p[0]) / (2.0 * h * h * h);
        let res = 0.07 * d3 + d2 + 4.0 * d1 + 4.0 * p[2];
        assert!(res.abs() < 1e-4, "residual {res}");
        // The lag slows the slowest mode: σ below the lag-free 2.
        assert!(lp.sigma() < 2.0 && lp.sigma() > 1.0);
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
    /// σ of the cubic τs³ + s² + K_v s + K_v κ by other algebra: its real
    /// root by bisection (p is increasing below the real root's bracket:
    /// p(−∞) = −∞, p(0) = K_v κ > 0, and there is one real root when the
    /// other two are complex), the remaining pair from the deflated
    /// quadratic τs² + (1 + τ r)s + (K_v + r(1 + τ r)) (synthetic division),
    /// σ the smallest of −r and −Re(pair); τ = 0: the quadratic's roots.
    pub(crate) fn sigma_by_bisection(kv: f64, kappa: f64, tau: f64) -> f64 {
        let quad_sigma = |a: f64, b: f64, c: f64| {
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                b / (2.0 * a)
            } else {
                (b - disc.sqrt()) / (2.0 * a)
            }
        };
        if tau == 0.0 {
            return quad_sigma(1.0, kv, kv * kappa);
        }
        let p = |s: f64| ((tau * s + 1.0) * s + kv) * s + kv * kappa;
        let (mut lo, mut hi) = (-1.0, 0.0);
        while p(lo) > 0.0 {
            lo *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if p(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let r = 0.5 * (lo + hi);
        let (b1, c1) = (1.0 + tau * r, kv + r * (1.0 + tau * r));
        (-r).min(quad_sigma(tau, b1, c1))
    }

    /// sigma() against the bisection root for lagged and lag-free loops,
    /// over- and underdamped (K_v = 4, κ from 0.3 to 6, τ from 0 to 0.2).
    #[test]
    fn sigma_is_the_slowest_root_found_by_bisection() {
        for (kv, kappa, tau) in [
            (4.0, 0.3, 0.0),
            (4.0, 2.5, 0.0),
            (4.0, 1.0, 0.07),
            (4.0, 0.3, 0.07),
            (4.0, 6.0, 0.07),
            (3.0, 1.5, 0.2),
            (9.0, 0.8, 0.03),
        ] {
            let lp = RigidLoop { kv, kappa, tau };
            let want = sigma_by_bisection(kv, kappa, tau);
            assert!(
                (lp.sigma() - want).abs() < 1e-9 * want.max(1.0),
                "K_v {kv} κ {kappa} τ {tau}: {} vs {want}",
                lp.sigma()
            );
            assert!((lp.zeta() - kv.sqrt() / (2.0 * kappa.sqrt())).abs() < 1e-12);
        }
    }

    /// H(iω) of the floor filter at ω ≠ 0 against nalgebra's complex
    /// arithmetic on (τs² + s + K_v(1 − ff)) / (τs³ + s² + K_v s + K_v κ).
    #[test]
    fn floor_filter_at_a_frequency() {
        use nalgebra::Complex as C;
        let (kv, kappa, tau) = (4.0, 2.0, 0.07);
        let lp = RigidLoop { kv, kappa, tau };
        for w in [0.3, 1.7, 12.0] {
            for ff in [false, true] {
                let s = C::new(0.0, w);
                let lead = if ff { 0.0 } else { kv };
                let h = (s * s * tau + s + lead) / (s * s * s * tau + s * s + s * kv + kv * kappa);
                let (re, im) = lp.response(w, ff);
                assert!(
                    (re - h.re).abs() < 1e-12 && (im - h.im).abs() < 1e-12,
                    "ω {w} ff {ff}: {re} {im} vs {h}"
                );
            }
        }
    }

    /// The small complex type against hand-computed values.
    #[test]
    fn complex_arithmetic_by_hand() {
        let (a, b) = (Complex::new(1.0, 2.0), Complex::new(3.0, -1.0));
        assert_eq!(a + b, Complex::new(4.0, 1.0));
        assert_eq!(a - b, Complex::new(-2.0, 3.0));
        assert_eq!(a * b, Complex::new(5.0, 5.0));
        assert_eq!(a + 2.0, Complex::new(3.0, 2.0));
        assert_eq!(a - 2.0, Complex::new(-1.0, 2.0));
        assert_eq!(a * 2.0, Complex::new(2.0, 4.0));
        assert_eq!(-a, Complex::new(-1.0, -2.0));
        // (1 + 2i)/(3 − i) = (1 + 2i)(3 + i)/10 = (1 + 7i)/10.
        let q = a / b;
        assert!((q.re - 0.1).abs() < 1e-15 && (q.im - 0.7).abs() < 1e-15, "{q:?}");
        let mut m = a;
        m *= b;
        assert_eq!(m, Complex::new(5.0, 5.0));
        let mut s = a;
        s -= b;
        assert_eq!(s, Complex::new(-2.0, 3.0));
        // √(3 + 4i) = 2 + i, √(3 − 4i) = 2 − i, √(−4) = 2i, √9 = 3.
        assert_eq!(Complex::new(3.0, 4.0).sqrt(), Complex::new(2.0, 1.0));
        assert_eq!(Complex::new(3.0, -4.0).sqrt(), Complex::new(2.0, -1.0));
        assert_eq!(Complex::new(-4.0, 0.0).sqrt(), Complex::new(0.0, 2.0));
        assert_eq!(Complex::new(9.0, 0.0).sqrt(), Complex::new(3.0, 0.0));
    }
}
