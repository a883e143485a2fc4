//! The relative equilibrium of law (6) plus cyclic pursuit (Fig. 7), for
//! single integrators under continuous control around a static target
//! (derivation: docs/beyond-integrators.md §3).
//!
//! In the frame of the Kabsch rotation, x_i(t) = R(t) y_i with R(t) turning
//! at a constant ω, the shape y is fixed when, for every robot,
//!   ω × y_i = K (c_i − y_i) + K_p P_i (y_next(i) − y_i)
//! (P_i = I for the paper's term, I − ĉ_i ĉ_iᵀ for the tangent-only one),
//! and R(t) is the Kabsch rotation of x(t), i.e. Σ_i c_i y_iᵀ is symmetric
//! positive definite. For a given ω the first set is linear in y; the
//! three conditions skew(Σ c_i y_iᵀ) = 0 fix ω (Newton's method from ω = 0).
//! For the octahedron in its pursuit order the solution has a closed form,
//! ω = K_p sin 60° about (1, 1, 1)/√3, which the tests check this against.

use crate::control::kabsch;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;

/// Largest robot count solved for (a dense 3M × 3M system per Newton step).
pub const MAX_ROBOTS: usize = 64;

/// `summary.json`'s `theory.pursuit`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PursuitEquilibrium {
    pub model: String,
    /// |ω| (rad/s): how fast R turns once the shape has settled.
    pub angular_rate: f64,
    /// ω / |ω| in the desired formation's frame (R = I).
    pub axis: Vector3<f64>,
    /// Smallest and largest robot–target distance of the settled shape (m).
    pub radius_min: f64,
    pub radius_max: f64,
    /// Settled cost (2) over the robots and the target: how far the
    /// settled shape is from the desired one.
    pub gamma: f64,
}

/// The settled shape y and ω, or `None` when Newton's method does not
/// converge or the solution is not a Kabsch optimum.
pub fn solve(
    offsets: &[Vector3<f64>],
    next: &[usize],
    k: f64,
    kp: f64,
    tangent: bool,
) -> Option<(Vec<Vector3<f64>>, Vector3<f64>)> {
    let m = offsets.len();
    if m == 0 || m > MAX_ROBOTS || next.len() != m {
        return None;
    }
    let residual = |w: &Vector3<f64>| -> Option<(Vec<Vector3<f64>>, Vector3<f64>)> {
        let y = shape_for(offsets, next, k, kp, tangent, w)?;
        let a: Matrix3<f64> = offsets.iter().zip(&y).map(|(c, yi)| c * yi.transpose()).sum();
        let s = a - a.transpose();
        Some((y, Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)]) * 0.5))
    };
    let scale = offsets
        .iter()
        .map(|c| c.norm_squared())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let mut w = Vector3::zeros();
    for _ in 0..50 {
        let (y, f) = residual(&w)?;
        if f.norm() <= 1e-13 * scale {
            let a: Matrix3<f64> = offsets.iter().zip(&y).map(|(c, yi)| c * yi.transpose()).sum();
            let r = kabsch::rotation(&a.transpose()).rotation;
            return ((r - Matrix3::identity()).norm() < 1e-9).then_some((y, w));
        }
        // Finite-difference Jacobian of the three skew conditions.
        let step = 1e-6 * (k.abs() + kp.abs()).max(1e-12);
        let mut jac = Matrix3::zeros();
        for j in 0..3 {
            let mut wj = w;
            wj[j] += step;
            let (_, fj) = residual(&wj)?;
            jac.set_column(j, &((fj - f) / step));
        }
        // Damped: |f| → 0 also as |ω| → ∞ (y shrinks to 0), so a full
        // step may leap to that spurious branch. Cap the step at the gain
        // scale and halve it until |f| decreases.
        let mut delta = jac.lu().solve(&f)?;
        let cap = 0.5 * (k.abs() + kp.abs());
        if delta.norm() > cap {
            delta *= cap / delta.norm();
        }
        let mut accepted = false;
        for _ in 0..30 {
            let trial = w - delta;
            if let Some((_, ft)) = residual(&trial) {
                if ft.norm() < f.norm() {
                    w = trial;
                    accepted = true;
                    break;
                }
            }
            delta *= 0.5;
        }
        if !accepted || !w.iter().all(|x| x.is_finite()) {
            return None;
        }
    }
    None
}

/// The y solving ω × y_i + K y_i + K_p P_i (y_i − y_next(i)) = K c_i.
fn shape_for(
    offsets: &[Vector3<f64>],
    next: &[usize],
    k: f64,
    kp: f64,
    tangent: bool,
    w: &Vector3<f64>,
) -> Option<Vec<Vector3<f64>>> {
    let m = offsets.len();
    let mut a = DMatrix::<f64>::zeros(3 * m, 3 * m);
    let mut b = DVector::<f64>::zeros(3 * m);
    let cross = w.cross_matrix();
    for i in 0..m {
        let c = offsets[i];
        let p = if tangent && c.norm_squared() > 0.0 {
            let u = c.normalize();
            Matrix3::identity() - u * u.transpose()
        } else {
            Matrix3::identity()
        };
        let own = cross + Matrix3::identity() * k + p * kp;
        for r in 0..3 {
            for col in 0..3 {
                a[(3 * i + r, 3 * i + col)] += own[(r, col)];
                a[(3 * i + r, 3 * next[i] + col)] -= kp * p[(r, col)];
            }
            b[3 * i + r] = k * c[r];
        }
    }
    let y = a.lu().solve(&b)?;
    Some(
        (0..m)
            .map(|i| Vector3::new(y[3 * i], y[3 * i + 1], y[3 * i + 2]))
            .collect(),
    )
}

/// The summary's object for a solved equilibrium.
pub fn equilibrium(
    offsets: &[Vector3<f64>],
    next: &[usize],
    k: f64,
    kp: f64,
    tangent: bool,
) -> Option<PursuitEquilibrium> {
    let (y, w) = solve(offsets, next, k, kp, tangent)?;
    let radii = y.iter().map(|v| v.norm());
    let radius_min = radii.clone().fold(f64::INFINITY, f64::min);
    let radius_max = radii.fold(0.0, f64::max);
    // Cost (2) over robots and target (c_N = 0, y_N = 0): 2n Σ‖x − x̄‖².
    let xs: Vec<Vector3<f64>> = y
        .iter()
        .zip(offsets)
        .map(|(yi, c)| yi - c)
        .chain([Vector3::zeros()])
        .collect();
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<Vector3<f64>>() / n;
    let gamma = 2.0 * n * xs.iter().map(|x| (x - mean).norm_squared()).sum::<f64>();
    let rate = w.norm();
    Some(PursuitEquilibrium {
        model: format!(
            "integrator, continuous control, static target: relative equilibrium of law (6) + K_p·{} (docs/beyond-integrators.md §3)",
            if tangent { "P_i(q_next − q_i), tangent part" } else { "(q_next − q_i)" }
        ),
        angular_rate: rate,
        axis: if rate > 0.0 { w / rate } else { Vector3::zeros() },
        radius_min,
        radius_max,
        gamma,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::Shape;

    fn next_of(order: &[usize]) -> Vec<usize> {
        let mut next = vec![0; order.len()];
        for (k, &i) in order.iter().enumerate() {
            next[i] = order[(k + 1) % order.len()];
        }
        next
    }

    /// The octahedron in its pursuit order (the Petrie polygon): heights
    /// along n = (1,1,1)/√3 scale by α = K/(K + 2K_p), the in-plane parts by
    /// β = K/(K + K_p(1 − cos 60°)), and ω = K_p sin 60° about n — derived by
    /// hand in docs/beyond-integrators.md §3, found here numerically.
    #[test]
    fn the_octahedron_matches_its_closed_form() {
        let shape = Shape::Octahedron { radius: 1.0 };
        let c = shape.offsets();
        let next = next_of(&shape.pursuit_order());
        for (k, kp) in [(1.0, 0.5), (2.0, 0.3), (0.7, 1.9)] {
            let (y, w) = solve(&c, &next, k, kp, false).expect("an equilibrium");
            let n = Vector3::new(1.0, 1.0, 1.0).normalize();
            assert!((w - n * kp * 3f64.sqrt() / 2.0).norm() < 1e-9, "K {k}, K_p {kp}: ω {w}");
            let (alpha, beta) = (k / (k + 2.0 * kp), k / (k + kp / 2.0));
            for (yi, ci) in y.iter().zip(&c) {
                let along = n * n.dot(ci);
                let expected = along * alpha + (ci - along) * beta;
                assert!((yi - expected).norm() < 1e-9, "K {k}, K_p {kp}: {yi} vs {expected}");
            }
        }
    }

    /// No pursuit: the shape is the desired one and nothing turns.
    #[test]
    fn without_pursuit_the_shape_is_exact() {
        let c = Shape::Cube { edge: 1.0 }.offsets();
        let next: Vec<usize> = (1..=8).map(|i| i % 8).collect();
        let (y, w) = solve(&c, &next, 1.0, 0.0, false).unwrap();
        assert!(w.norm() < 1e-12);
        for (a, b) in y.iter().zip(&c) {
            assert!((a - b).norm() < 1e-12);
        }
    }

    /// The failure paths give `None` (the summary then prints no pursuit
    /// theory), never a panic or a non-finite equilibrium: no robots, more
    /// than [`MAX_ROBOTS`], a successor list of the wrong length, a
    /// singular system (K = K_p = 0 at ω = 0), non-finite gains, and a
    /// solution that is not a Kabsch optimum: a square in two 2-cycles with
    /// K = 1, K_p = −1 settles (by hand: y_i (K + 2K_p) = K c_i for c_next = −c_i)
    /// at y = −c, so Σ c yᵀ = −Σ c cᵀ and the Kabsch rotation is a half
    /// turn about z, not I.
    #[test]
    fn failure_paths_give_none() {
        let square = vec![
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, -1.0, 0.0),
        ];
        let pairs = vec![1, 0, 3, 2];
        // The same layout with a sound gain solves (y_i = c_i/(1 + 2·0.5)).
        let (y, w) = solve(&square, &pairs, 1.0, 0.5, false).expect("a sound pursuit solves");
        assert!(w.norm() < 1e-12);
        for (yi, ci) in y.iter().zip(&square) {
            assert!((yi - ci * 0.5).norm() < 1e-12, "{yi} vs {ci}");
        }
        assert_eq!(solve(&square, &pairs, 1.0, -1.0, false), None, "not a Kabsch optimum");
        assert_eq!(equilibrium(&square, &pairs, 1.0, -1.0, false), None);
        assert_eq!(solve(&[], &[], 1.0, 0.5, false), None, "no robots");
        assert_eq!(
            solve(&square, &pairs[..3], 1.0, 0.5, false),
            None,
            "successors of 3 robots"
        );
        assert_eq!(solve(&square, &pairs, 0.0, 0.0, false), None, "singular system");
        for (k, kp) in [(f64::NAN, 0.5), (1.0, f64::INFINITY), (f64::INFINITY, 0.5)] {
            assert_eq!(solve(&square, &pairs, k, kp, false), None, "K {k}, K_p {kp}");
            assert_eq!(equilibrium(&square, &pairs, k, kp, true), None, "K {k}, K_p {kp}");
        }
        // 65 robots (a ring, each pursuing the next): over the limit.
        let ring: Vec<Vector3<f64>> = (0..MAX_ROBOTS + 1)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / (MAX_ROBOTS + 1) as f64;
                Vector3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let next: Vec<usize> = (0..ring.len()).map(|i| (i + 1) % ring.len()).collect();
        assert_eq!(solve(&ring, &next, 1.0, 0.0, false), None, "more than MAX_ROBOTS");
        // At the limit it solves (no pursuit: y = c).
        assert!(solve(
            &ring[..MAX_ROBOTS],
            &next[..MAX_ROBOTS].iter().map(|&j| j % MAX_ROBOTS).collect::<Vec<_>>(),
            1.0,
            0.0,
            false
        )
        .is_some());
    }

    /// The closed form of `the_octahedron_matches_its_closed_form` at other
    /// scales and gains: y scales with the radius (1e-2 and 1e2 m) and ω
    /// does not; gains from 1e-2 to 1e6 (ω = K_p sin 60°, the Newton steps
    /// capped at ½(K + K_p), the finite-difference step ∝ K + K_p).
    #[test]
    fn the_octahedron_closed_form_at_any_scale_and_gain() {
        let n = Vector3::new(1.0, 1.0, 1.0).normalize();
        for (radius, k, kp) in [
            (1e-2, 1.0, 0.5),
            (1e2, 1.0, 0.5),
            (1.0, 0.01, 0.01),
            (1.0, 1e3, 5e2),
            (1.0, 1e6, 5e5),
        ] {
            let shape = Shape::Octahedron { radius };
            let c = shape.offsets();
            let next = next_of(&shape.pursuit_order());
            let (y, w) = solve(&c, &next, k, kp, false)
                .unwrap_or_else(|| panic!("radius {radius}, K {k}, K_p {kp}: no equilibrium"));
            let want = n * kp * 3f64.sqrt() / 2.0;
            assert!((w - want).norm() < 1e-9 * kp, "radius {radius}, K {k}, K_p {kp}: ω {w}");
            let (alpha, beta) = (k / (k + 2.0 * kp), k / (k + kp / 2.0));
            for (yi, ci) in y.iter().zip(&c) {
                let along = n * n.dot(ci);
                let expected = along * alpha + (ci - along) * beta;
                assert!(
                    (yi - expected).norm() < 1e-9 * radius,
                    "radius {radius}, K {k}, K_p {kp}: {yi} vs {expected}"
                );
            }
        }
    }

    /// Without pursuit the tangent-only term changes nothing either, also
    /// for a robot whose offset is 0 (no direction to project out: P = I):
    /// y = c, ω = 0, so the summary has no turn (rate 0, axis 0, not NaN),
    /// radii from 0 to the largest |c|, and γ = 0.
    #[test]
    fn without_pursuit_a_zero_offset_is_exact_too() {
        let c = vec![
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, -1.5),
        ];
        let next = vec![1, 2, 3, 0];
        let (y, w) = solve(&c, &next, 1.0, 0.0, true).expect("y = c solves");
        assert!(w.norm() < 1e-12, "{w}");
        for (a, b) in y.iter().zip(&c) {
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
        let eq = equilibrium(&c, &next, 1.0, 0.0, true).unwrap();
        assert_eq!(eq.angular_rate, 0.0);
        assert_eq!(eq.axis, Vector3::zeros());
        assert!(
            eq.radius_min.abs() < 1e-12 && (eq.radius_max - 2.0).abs() < 1e-12,
            "{eq:?}"
        );
        assert!(eq.gamma.abs() < 1e-20, "{eq:?}");
    }

    /// The summary of a layout not centred on the target (offsets
    /// (1, 0, 0), (0, 2, 0), (0, 0, 0.5), pursuing 0 → 1 → 2 → 0, K = 1,
    /// K_p = 0.6), against its definitions: radii the smallest and largest
    /// |y_i|, rate and axis |ω| and ω/|ω|, and γ the cost (2) over the
    /// robots' errors x_i = y_i − c_i and the target's x = 0 written as the
    /// sum over ordered pairs Σ_ij ‖x_i − x_j‖² (= 2n Σ‖x − x̄‖²); here
    /// Σ x ≠ 0 (K Σ(y − c) = −ω × Σ y), so the mean matters.
    #[test]
    fn the_summary_of_an_off_centre_layout_follows_its_definitions() {
        let c = vec![
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
            Vector3::new(0.0, 0.0, 0.5),
        ];
        let next = vec![1, 2, 0];
        let (y, w) = solve(&c, &next, 1.0, 0.6, false).expect("an equilibrium");
        let eq = equilibrium(&c, &next, 1.0, 0.6, false).unwrap();
        let mut xs: Vec<Vector3<f64>> = y.iter().zip(&c).map(|(yi, ci)| yi - ci).collect();
        assert!(xs.iter().sum::<Vector3<f64>>().norm() > 1e-3, "the mean must matter");
        xs.push(Vector3::zeros());
        let pairs: f64 = xs
            .iter()
            .flat_map(|a| xs.iter().map(move |b| (a - b).norm_squared()))
            .sum();
        assert!((eq.gamma - pairs).abs() < 1e-12 * pairs, "{} vs {pairs}", eq.gamma);
        let radii: Vec<f64> = y.iter().map(|v| v.norm()).collect();
        assert_eq!(eq.radius_min, radii.iter().cloned().fold(f64::INFINITY, f64::min));
        assert_eq!(eq.radius_max, radii.iter().cloned().fold(0.0, f64::max));
        assert!((eq.angular_rate - w.norm()).abs() < 1e-15 && w.norm() > 0.1, "{eq:?}");
        assert!((eq.axis - w / w.norm()).norm() < 1e-15, "{eq:?}");
    }

    /// Generic layouts (random offsets within ±2 m, the cycle
    /// 0 → 1 → … → 0; one with the paper's term at K = 2.31, K_p = 5.68, one
    /// tangent-only at K = 3.28, K_p = 6.53, where the capped Newton steps
    /// must be shortened by the line search; and four offsets within ±0.13 m
    /// at K = 1165, K_p = 47164, |ω| ≈ 4e4, where the finite-difference step
    /// must stay small against ω): the equilibrium found solves
    /// its defining equations, ω × y_i + K (y_i − c_i) + K_p P_i (y_i − y_next)
    /// = 0 for every robot and Σ c_i y_iᵀ symmetric positive definite (the
    /// Kabsch rotation of the settled shape is I).
    #[test]
    fn generic_layouts_solve_the_defining_equations() {
        for (c, k, kp, tangent) in [
            (
                vec![
                    Vector3::new(0.3409337209751544, -1.044199370175059, -0.9900309391205782),
                    Vector3::new(-0.3143828602010834, -0.7298280983267054, 0.8136706098141504),
                    Vector3::new(1.0592764904793976, 1.986292762301281, 0.3262929366275129),
                    Vector3::new(-0.3815108152711031, 0.40428833601358694, 0.5129048726114811),
                    Vector3::new(1.1585554181755708, -1.2985810982462986, -0.25671849657308243),
                    Vector3::new(-0.2950081620214431, -0.7013139790212244, -1.0396228190092702),
                ],
                2.313815074885963,
                5.681329140779509,
                false,
            ),
            (
                vec![
                    Vector3::new(0.4454755002193447, -0.986474514761793, -1.3478482629875046),
                    Vector3::new(-0.4720053502685859, 1.0924202944690924, 0.5118021243780735),
                    Vector3::new(1.8083018032973834, 1.7144569005527397, -0.42846312919892116),
                    Vector3::new(1.9936257769261099, 0.4845736619775578, -0.28564626271005755),
                    Vector3::new(-0.17572283779145836, -1.3214161964634585, 1.8200282629306077),
                    Vector3::new(-0.031964768126784726, 1.189126734924209, 0.5091485370784534),
                    Vector3::new(-1.9298736132460323, 1.3688835877599494, 0.8497181492386554),
                ],
                3.280711110504026,
                6.529374954066931,
                true,
            ),
            (
                vec![
                    Vector3::new(0.026949100908071184, 0.05755304414252403, -0.10839070969876301),
                    Vector3::new(0.01063309373316188, 0.07909637597027663, -0.12378224674803741),
                    Vector3::new(0.10190272948148263, -0.08813587059586975, 0.08674382403918691),
                    Vector3::new(0.07034690270149252, 0.10528408825131268, 0.03245407848029455),
                ],
                1165.1934037252934,
                47163.934121814294,
                false,
            ),
        ] {
            let m = c.len();
            let size = c.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let next: Vec<usize> = (0..m).map(|i| (i + 1) % m).collect();
            let (y, w) = solve(&c, &next, k, kp, tangent).unwrap_or_else(|| panic!("{m} robots: no equilibrium"));
            for i in 0..m {
                let p = if tangent {
                    let u = c[i].normalize();
                    Matrix3::identity() - u * u.transpose()
                } else {
                    Matrix3::identity()
                };
                let r = w.cross(&y[i]) + (y[i] - c[i]) * k + p * (y[i] - y[next[i]]) * kp;
                assert!(
                    r.norm() < 1e-12 * size * (k + kp + w.norm()),
                    "{m} robots, robot {i}: residual {r}"
                );
            }
            let a: Matrix3<f64> = c.iter().zip(&y).map(|(ci, yi)| ci * yi.transpose()).sum();
            let scale: f64 = c.iter().map(|v| v.norm_squared()).sum();
            assert!((a - a.transpose()).norm() < 1e-11 * scale, "{m} robots: {a}");
            let ev = a.symmetric_eigenvalues();
            assert!(ev.iter().all(|&l| l > 0.0), "{m} robots: eigenvalues {ev}");
        }
    }
}
