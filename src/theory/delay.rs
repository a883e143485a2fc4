//! Delay theory for the enclosing error (docs/theory.md, "Delay").
//!
//! When every robot acts on measurements d old, each relative error of law
//! (6) on the single integrator obeys e'(t) = −K e(t − d):
//! * continuous control: asymptotically stable iff K d < π/2; the rightmost
//!   root of s + K e^{−s d} = 0 is s* = W₀(−K d)/d (Lambert W, principal
//!   branch), and the error decays as e^{Re(s*) t} (oscillating when
//!   K d > 1/e, where s* is complex);
//! * zero-order hold at period h with a delay of m whole periods:
//!   `e[k+1] = e[k] − K h e[k−m]`, characteristic z^{m+1} − z^m + K h = 0,
//!   stable iff every root is inside the unit circle, i.e. (a classical
//!   result, checked against the roots in the tests) K h < 2 sin(π/(4m+2));
//!   the error decays as ρ^k with ρ the largest root modulus.
//!
//! A leaf: imports nothing of dronesim.

use nalgebra::{Complex, DMatrix};

/// W₀(x), the principal branch of Lambert's W (w e^w = x): real for
/// x ≥ −1/e, complex with Im ∈ (0, π) for x < −1/e, for every finite x
/// (at the double nearest −1/e, 1.2e-17 below it, the result is −1
/// exactly, 8e-9 from W₀ there: within the conditioning); NaN for a
/// non-finite x. Measured against mpmath on 32,154 points from ±5e-324 to
/// ±1.8e308 (docs/theory.md, "Lambert W"): within 1.25 s(x) of the
/// correctly rounded value, s(x) = ε |W| (1 + 1/|1 + W|) (one rounding of W
/// plus what one rounding of x moves it by); at most 5 Halley steps on
/// those points and on 4 million more.
pub fn lambert_w0(x: f64) -> Complex<f64> {
    halley(x).0
}

/// Where Halley's iteration for W₀(x) starts. Near the branch point,
/// |e x + 1| < 0.5: the series −1 + p − p²/3 + 11p³/72, p = √(2(e x + 1))
/// (principal root, imaginary for x < −1/e; the next term is −43p⁴/540).
/// Elsewhere on (−1/e, 3): ln(1 + x). Beyond: ln x − ln ln x (principal
/// complex logarithms for x < 0).
fn start(x: f64) -> Complex<f64> {
    let e = std::f64::consts::E;
    if (e * x + 1.0).abs() < 0.5 {
        let p = Complex::new(2.0 * (e * x + 1.0), 0.0).sqrt();
        Complex::new(-1.0, 0.0) + p - p * p / 3.0 + p * p * p * (11.0 / 72.0)
    } else if x > -1.0 / e && x < 3.0 {
        Complex::new((1.0 + x).ln(), 0.0)
    } else {
        let l = Complex::new(x, 0.0).ln();
        l - l.ln()
    }
}

/// A guard on [`halley`]'s steps (at most 5 are measured).
const MAX_HALLEY_STEPS: usize = 100;

/// Halley's iteration on f(w) = w e^w − x from [`start`]: W₀(x) and the
/// number of steps taken (0 for a non-finite x, which gives NaN). The step
/// f/(f′ − f f″/(2 f′)) is written with f/e^w = w − x e^{−w}, so e^w never
/// appears (w e^w, and its square in the complex division, overflowed for
/// |x| above about 1e154). It stops when a step is below
/// 1e-15 (1 + |w|)(1 + 1/|1 + w|): rounding alone moves a step by about
/// ε |w|/|1 + w| (the residual's rounding over f′/e^w = 1 + w), so near the
/// branch point, where w e^w is flat, a fixed tolerance is never met (the
/// iteration used to run all 100 steps there).
fn halley(x: f64) -> (Complex<f64>, usize) {
    if !x.is_finite() {
        return (Complex::new(f64::NAN, f64::NAN), 0);
    }
    let mut w = start(x);
    for steps in 1..=MAX_HALLEY_STEPS {
        let wp1 = w + 1.0;
        if wp1.norm() == 0.0 {
            // w = −1 exactly, where f′ = 0: the series' start at x = −1/e
            // (e x + 1 rounds to 0), which is W₀ there to the conditioning.
            return (w, steps - 1);
        }
        let g = w - (-w).exp() * x;
        let step = g / (wp1 - (w + 2.0) * g / (wp1 * 2.0));
        w -= step;
        if step.norm() <= 1e-15 * (1.0 + w.norm()) * (1.0 + 1.0 / wp1.norm()) {
            return (w, steps);
        }
    }
    (w, MAX_HALLEY_STEPS)
}

/// The rightmost root s* of s + K e^{−s d} = 0 (1/s), for K > 0, d > 0.
pub fn rightmost_root(gain: f64, delay: f64) -> Complex<f64> {
    lambert_w0(-gain * delay) / delay
}

/// K d < π/2.
pub fn continuous_stable(gain: f64, delay: f64) -> bool {
    gain * delay < std::f64::consts::FRAC_PI_2
}

/// Largest K h for which `e[k+1] = e[k] − K h e[k−m]` is stable.
pub fn sampled_limit(m: usize) -> f64 {
    2.0 * (std::f64::consts::PI / (4.0 * m as f64 + 2.0)).sin()
}

/// Largest modulus of the roots of z^{m+1} − z^m + K h = 0 (the
/// companion matrix's eigenvalues).
pub fn sampled_spectral_radius(kh: f64, m: usize) -> f64 {
    // Monic z^{m+1} + a_m z^m + … + a_0 with a_m = −1, a_0 = K h.
    let deg = m + 1;
    let mut c = DMatrix::<f64>::zeros(deg, deg);
    for i in 1..deg {
        c[(i, i - 1)] = 1.0;
    }
    // Last column: −a_0 … −a_m.
    c[(0, deg - 1)] = -kh;
    c[(deg - 1, deg - 1)] += 1.0;
    match crate::geometry::eigenvalues_bounded(&c) {
        Some(ev) => ev.iter().map(|z| z.norm()).fold(0.0, f64::max),
        None => f64::NAN,
    }
}

/// The largest delay (in periods) whose companion matrix is solved: the
/// dense eigen-solve costs ~(m + 1)³ (0.1 s at 256 on this machine class;
/// 30 s at 1,000), so beyond it the sampled rate is not computed.
pub const MAX_SPECTRAL_PERIODS: usize = 256;

/// Decay rate of γ (1/s, twice the error's) under the sampled delayed
/// model, or `None` when it does not decay (or m > [`MAX_SPECTRAL_PERIODS`]:
/// not computed; the caller says so).
pub fn sampled_gamma_rate(gain: f64, h: f64, m: usize) -> Option<f64> {
    if m > MAX_SPECTRAL_PERIODS {
        return None;
    }
    let rho = sampled_spectral_radius(gain * h, m);
    (rho < 1.0 && rho > 0.0).then(|| -2.0 * rho.ln() / h)
}

/// Decay rate of γ (1/s) under the continuous delayed model, or `None`
/// when unstable.
pub fn continuous_gamma_rate(gain: f64, delay: f64) -> Option<f64> {
    let re = rightmost_root(gain, delay).re;
    (re < 0.0).then(|| -2.0 * re)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{E, FRAC_PI_2, PI};

    /// W₀ solves w e^w = x on both sides of the branch point, and hits
    /// the known values W(−1/e) = −1, W(e) = 1, W(−π/2) = iπ/2.
    #[test]
    fn lambert_w_known_values_and_identity() {
        assert!((lambert_w0(E) - Complex::new(1.0, 0.0)).norm() < 1e-12);
        assert!((lambert_w0(-1.0 / E) - Complex::new(-1.0, 0.0)).norm() < 1e-6);
        assert!((lambert_w0(-FRAC_PI_2) - Complex::new(0.0, FRAC_PI_2)).norm() < 1e-12);
        for x in [-0.36, -0.3, -0.1, 0.5, 2.0, 10.0, -0.5, -1.0, -1.5, -3.0, -10.0, -100.0] {
            let w = lambert_w0(x);
            let r = w * w.exp() - Complex::new(x, 0.0);
            assert!(r.norm() < 1e-10 * (1.0 + x.abs()), "x {x}: w {w}");
            // Principal branch: real part ≥ −1, imaginary part in [0, π).
            assert!(w.re >= -1.0 - 1e-9 && w.im >= 0.0 && w.im < PI, "x {x}: {w}");
        }
    }

    /// The root's real part crosses zero exactly at K d = π/2 (the closed
    /// form's stability limit), and without delay the rate tends to K.
    #[test]
    fn stability_limit_is_k_d_pi_over_two() {
        let k = 2.0;
        let d_lim = FRAC_PI_2 / k;
        assert!(rightmost_root(k, d_lim * 0.999).re < 0.0);
        assert!(rightmost_root(k, d_lim * 1.001).re > 0.0);
        assert!(rightmost_root(k, d_lim).re.abs() < 1e-9);
        assert!((rightmost_root(k, 1e-6).re + k).abs() < 1e-4);
        // Each root solves the characteristic equation.
        for d in [0.05, 0.2, 0.5, 0.7] {
            let s = rightmost_root(k, d);
            let r = s + (-s * d).exp() * k;
            assert!(r.norm() < 1e-9, "d {d}");
        }
    }

    /// The sampled limit 2 sin(π/(4m+2)) is where the companion roots
    /// leave the unit circle (m = 0: K h < 2; m = 1: K h < 1).
    #[test]
    fn sampled_limit_matches_the_roots() {
        assert!((sampled_limit(0) - 2.0).abs() < 1e-15);
        assert!((sampled_limit(1) - 1.0).abs() < 1e-15);
        for m in 0..6 {
            let lim = sampled_limit(m);
            assert!(sampled_spectral_radius(lim * 0.99, m) < 1.0, "m {m}");
            assert!(sampled_spectral_radius(lim * 1.01, m) > 1.0, "m {m}");
        }
        // m = 0 is the undelayed hold: ρ = |1 − K h|.
        assert!((sampled_spectral_radius(0.3, 0) - 0.7).abs() < 1e-12);
        // Fine sampling tends to the continuous model: h = d/m, m large.
        let (k, d) = (1.0, 0.5);
        let m = 200;
        let cont = continuous_gamma_rate(k, d).unwrap();
        let samp = sampled_gamma_rate(k, d / m as f64, m).unwrap();
        assert!((samp / cont - 1.0).abs() < 0.01, "{samp} vs {cont}");
    }

    /// The sampled recursion itself, iterated, decays at the predicted ρ.
    #[test]
    fn sampled_recursion_decays_at_the_spectral_radius() {
        for (kh, m) in [(0.1, 3), (0.2, 2), (0.5, 1), (0.05, 8)] {
            let mut e = vec![1.0; m + 1];
            let steps = 300;
            for _ in 0..steps {
                let next = e[m] - kh * e[0];
                e.remove(0);
                e.push(next);
            }
            let norm = e.iter().map(|x: &f64| x.abs()).fold(0.0, f64::max);
            let mut later = e.clone();
            for _ in 0..300 {
                let next = later[m] - kh * later[0];
                later.remove(0);
                later.push(next);
            }
            let norm2 = later.iter().map(|x: &f64| x.abs()).fold(0.0, f64::max);
            let rho = (norm2 / norm).powf(1.0 / 300.0);
            assert!(
                (rho - sampled_spectral_radius(kh, m)).abs() < 5e-3,
                "kh {kh} m {m}: {rho}"
            );
        }
    }
    /// W₀(x) for real x ≥ −1/e by bisection on w e^w = x, which is
    /// increasing for w ≥ −1 (a different method from Halley's).
    fn w0_by_bisection(x: f64) -> f64 {
        let (mut lo, mut hi) = (-1.0, 1.0f64.max(x));
        for _ in 0..300 {
            let mid = 0.5 * (lo + hi);
            if mid * mid.exp() < x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// W₀(x) for x < −1/e: with w = a + ib, Im(w e^w) = 0 gives
    /// a = −b cot b, and then Re(w e^w) = −b e^{−b cot b} / sin b, which
    /// falls from −1/e (b → 0) to −∞ (b → π): b by bisection.
    fn w0_complex_by_bisection(x: f64) -> Complex<f64> {
        let g = |b: f64| -b * (-b / b.tan()).exp() / b.sin();
        let (mut lo, mut hi) = (1e-12, PI - 1e-12);
        for _ in 0..300 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let b = 0.5 * (lo + hi);
        Complex::new(-b / b.tan(), b)
    }

    /// W₀ against the bisection roots on every start region of the code
    /// (near the branch point on both sides, (−1/e, 3), beyond 3, below
    /// −1/e far out), to 1e-13 relative (1e-9 within 1e-9 of the branch
    /// point, where w e^w is flat).
    #[test]
    fn lambert_w_matches_roots_found_by_bisection() {
        assert_eq!(lambert_w0(0.0), Complex::new(0.0, 0.0));
        for x in [
            -0.367_879_441,
            -0.35,
            -0.3,
            -0.2,
            -0.18,
            -0.1,
            -1e-3,
            1e-3,
            0.2,
            1.0,
            2.5,
            2.999,
            3.0,
            3.5,
            10.0,
            1e3,
            1e8,
        ] {
            let w = lambert_w0(x);
            let want = w0_by_bisection(x);
            let tol = if (E * x + 1.0).abs() < 1e-8 { 1e-6 } else { 1e-13 };
            assert!(
                w.im == 0.0 && (w.re - want).abs() <= tol * want.abs().max(1.0),
                "x {x}: {w} vs {want}"
            );
        }
        for x in [-0.3679, -0.38, -0.45, -0.55, -0.6, -1.0, -FRAC_PI_2, -3.0, -10.0, -1e4] {
            let w = lambert_w0(x);
            let want = w0_complex_by_bisection(x);
            assert!(
                (w - want).norm() <= 1e-11 * want.norm().max(1.0),
                "x {x}: {w} vs {want}"
            );
            let r = w * w.exp() - Complex::new(x, 0.0);
            assert!(r.norm() < 1e-13 * x.abs().max(1.0), "x {x}: residual {r}");
        }
    }

    /// The continuous delayed rate −2 Re s*, s* = W₀(−K d)/d, against the
    /// bisection roots: real below K d = 1/e, complex between 1/e and π/2,
    /// none beyond; the K d < π/2 test at and around its edge (exactly
    /// π/2 = 2 · π/4 is not stable).
    #[test]
    fn continuous_rate_and_stability_edge() {
        for (k, d) in [(2.0, 0.1), (1.0, 0.3), (4.0, 0.2), (1.0, 1.2), (3.0, 0.5)] {
            let x = -k * d;
            let re = if x >= -1.0 / E {
                w0_by_bisection(x)
            } else {
                w0_complex_by_bisection(x).re
            } / d;
            let rate = continuous_gamma_rate(k, d).expect("stable");
            assert!(
                (rate + 2.0 * re).abs() < 1e-9 * rate.abs(),
                "K {k} d {d}: {rate} vs {}",
                -2.0 * re
            );
            assert!(continuous_stable(k, d), "K {k} d {d}");
        }
        assert_eq!(continuous_gamma_rate(1.0, 1.7), None, "K d = 1.7 > π/2");
        assert_eq!(continuous_gamma_rate(2.0, 2.0), None);
        assert!(!continuous_stable(2.0, FRAC_PI_2 / 2.0), "K d = π/2 exactly");
        assert!(continuous_stable(2.0, FRAC_PI_2 / 2.0 * (1.0 - 1e-12)));
        assert!(!continuous_stable(1.0, 1.6) && !continuous_stable(2.0, 0.8) && continuous_stable(0.5, 2.5));
        assert!(continuous_stable(2.0, 0.5), "K d = 1 < π/2 (K/d = 4 is not)");
    }

    /// Companion roots against the quadratic's closed form for m = 1
    /// (z² − z + K h: real roots (1 ± √(1 − 4Kh))/2 below K h = 1/4,
    /// |z| = √(Kh) above), the sampled rate −2 ln ρ/h, and the edges of
    /// `sampled_gamma_rate`: unstable and deadbeat (ρ = 0 at m = 0,
    /// K h = 1) give None, m = 256 is solved and 257 is not.
    #[test]
    fn sampled_rate_closed_forms_and_edges() {
        let h = 0.05;
        for kh in [0.1f64, 0.2, 0.5, 0.9] {
            let rho = if kh < 0.25 {
                (1.0 + (1.0 - 4.0 * kh).sqrt()) / 2.0
            } else {
                kh.sqrt()
            };
            assert!((sampled_spectral_radius(kh, 1) - rho).abs() < 1e-12, "K h {kh}");
            let rate = sampled_gamma_rate(kh / h, h, 1).unwrap();
            assert!((rate + 2.0 * rho.ln() / h).abs() < 1e-9 * rate, "K h {kh}: {rate}");
        }
        assert!((sampled_gamma_rate(0.3 / h, h, 0).unwrap() + 2.0 * 0.7f64.ln() / h).abs() < 1e-9);
        assert!((sampled_gamma_rate(1.7 / h, h, 0).unwrap() + 2.0 * 0.7f64.ln() / h).abs() < 1e-9);
        assert_eq!(sampled_spectral_radius(1.0, 0), 0.0);
        assert_eq!(sampled_gamma_rate(1.0 / h, h, 0), None, "deadbeat: ρ = 0");
        assert_eq!(sampled_gamma_rate(1.2 / h, h, 1), None, "K h = 1.2 > 1 at m = 1");
        assert_eq!(sampled_gamma_rate(2.5 / h, h, 0), None, "K h = 2.5 > 2 at m = 0");
        let kh = 0.5 * sampled_limit(MAX_SPECTRAL_PERIODS);
        let at = sampled_gamma_rate(kh / h, h, MAX_SPECTRAL_PERIODS).expect("m = 256 is solved");
        assert!(at > 0.0 && at.is_finite());
        assert_eq!(sampled_gamma_rate(kh / h, h, MAX_SPECTRAL_PERIODS + 1), None);
    }

    /// W₀ where only some of the start formulas lead Halley's iteration to
    /// the principal branch: inside the branch-point region, x = −0.415
    /// (|e x + 1| = 0.128 < 0.5: the series start −1 + p − p²/3 + 11p³/72,
    /// p = √(2(e x + 1)) = i 0.506, against the bisection root); and far
    /// out, |x| = 1e120 and 1e150 (start ln x − ln ln x), checked through
    /// the log form of w e^w = x, w + ln w = ln x (principal logs: for
    /// x > 0, w real; for x < 0, Im w ∈ (0, π) and Im(w + ln w) = π).
    #[test]
    fn lambert_w_principal_branch_inside_the_series_region_and_far_out() {
        let x = -0.415;
        let (w, want) = (lambert_w0(x), w0_complex_by_bisection(x));
        assert!((w - want).norm() < 1e-12, "x {x}: {w} vs {want}");
        for x in [1e120, 1e150, -1e120, -1e150] {
            let w = lambert_w0(x);
            let ln_x = Complex::new(x, 0.0).ln();
            let r = w + w.ln() - ln_x;
            assert!(r.norm() < 1e-13 * ln_x.norm(), "x {x}: w {w}, residual {r}");
            if x > 0.0 {
                assert!(w.im == 0.0 && w.re > 0.0, "x {x}: {w}");
            } else {
                assert!(w.im > 0.0 && w.im < PI, "x {x}: {w}");
            }
        }
    }

    /// No gain, nothing decays: the continuous root is s* = W₀(0)/d = 0
    /// (Re s* = 0 is not a decay), and the undelayed hold's characteristic
    /// polynomial z − 1 has its root at exactly 1 (ρ = 1: γ is constant).
    /// Neither model gives a rate.
    #[test]
    fn without_gain_there_is_no_decay_rate() {
        assert_eq!(rightmost_root(0.0, 0.5), Complex::new(0.0, 0.0));
        assert_eq!(continuous_gamma_rate(0.0, 0.5), None);
        assert_eq!(sampled_spectral_radius(0.0, 0), 1.0);
        assert_eq!(sampled_gamma_rate(0.0, 0.05, 0), None);
    }

    /// W₀(x) from mpmath at 200 bits, rounded once (`x re im` per line;
    /// scripts/lambert_w0_reference.py): 691 points from ±5e-324 to
    /// ±1.8e308 in the five regions of `halley_steps_stay_within_their_budgets`.
    fn mpmath_table() -> Vec<(f64, Complex<f64>)> {
        include_str!("../../tests/data/lambert_w0_mpmath.txt")
            .lines()
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                (v[0], Complex::new(v[1], v[2]))
            })
            .collect()
    }

    /// Every table point to 1.25 s(x), s = ε |W| (1 + 1/|1 + W|): one
    /// rounding of W plus what one rounding of x moves it by (x W′/W =
    /// 1/(1 + W)). Reaches the old overflow: |x| > 1e154 gave NaN when
    /// Halley's step was written with e^w.
    #[test]
    fn lambert_w_is_within_a_rounding_of_mpmath() {
        let table = mpmath_table();
        assert_eq!(table.len(), 691);
        for (x, want) in table {
            let w = lambert_w0(x);
            let s = f64::EPSILON * want.norm() * (1.0 + 1.0 / (want + 1.0).norm());
            assert!(
                (w - want).norm() <= 1.25 * s,
                "x {x:e}: {w} vs mpmath {want}, {} s",
                (w - want).norm() / s
            );
        }
    }

    /// The steps Halley's iteration takes from `start`, per region of the
    /// mpmath table (the largest measured on 32,154 mpmath points and 4
    /// million more, docs/theory.md "Lambert W"): exactly 1 for 0 < |x| <
    /// 1e-8 (ln(1 + x) is within x²/2 of W and the first step is below the
    /// tolerance); ≤ 2 within 1e-3 of the branch point (|e x + 1| < 1e-3: the
    /// series is within 0.08 |p|⁴ and the tolerance grows as 1/|1 + w|); ≤ 4
    /// in the rest of the series region |e x + 1| < 0.5 and elsewhere on
    /// (−1/e, 3); ≤ 5 beyond. At x = −1/e rounded, e x + 1 rounds to 0: the
    /// series gives −1 exactly, where f′ = 0, and no step is taken. A
    /// non-finite x takes none either and gives NaN.
    #[test]
    fn halley_steps_stay_within_their_budgets() {
        let mut worst = [0usize; 5];
        for (x, _) in mpmath_table() {
            let d = (E * x + 1.0).abs();
            let region = if x.abs() < 1e-8 {
                0
            } else if d < 1e-3 {
                1
            } else if d < 0.5 {
                2
            } else if x > -1.0 / E && x < 3.0 {
                3
            } else {
                4
            };
            let (_, steps) = halley(x);
            if region == 0 {
                assert_eq!(steps, 1, "x {x:e}");
            }
            worst[region] = worst[region].max(steps);
        }
        assert!(
            worst[1] <= 2 && worst[2] <= 4 && worst[3] <= 4 && worst[4] <= 5,
            "{worst:?}"
        );
        assert_eq!(halley(-1.0 / E), (Complex::new(-1.0, 0.0), 0));
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (w, steps) = halley(x);
            assert!(
                w.re.is_nan() && w.im.is_nan() && steps == 0,
                "x {x}: {w}, {steps} steps"
            );
        }
    }

    /// The starts as documented: the series is W₀ to fourth order (error ≤
    /// 0.1 |p|⁴ for 1e-5 ≤ |e x + 1| ≤ 1e-2; the next term is 43/540 |p|⁴);
    /// |e x + 1| = 0.5 exactly (x = −0.5/e, where e x + 1 rounds to 0.5) is
    /// outside the series region and starts from ln(1 + x); x = 3 exactly
    /// starts from ln x − ln ln x.
    #[test]
    fn start_series_is_fourth_order_and_the_regions_split_as_documented() {
        let mut checked = 0;
        for (x, want) in mpmath_table() {
            let d = E * x + 1.0;
            if (1e-5..=1e-2).contains(&d.abs()) {
                let p = Complex::new(2.0 * d, 0.0).sqrt().norm();
                assert!((start(x) - want).norm() <= 0.1 * p.powi(4), "x {x:e}");
                checked += 1;
            }
        }
        assert!(
            checked >= 20,
            "{checked} table points within 1e-5..1e-2 of the branch point"
        );
        let x = -0.5 / E;
        assert_eq!(E * x + 1.0, 0.5);
        assert_eq!(start(x), Complex::new((1.0 + x).ln(), 0.0));
        let l = 3.0f64.ln();
        assert_eq!(start(3.0), Complex::new(l - l.ln(), 0.0));
    }
}
