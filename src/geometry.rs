//! Pairwise proximity over a set of points by sort-and-sweep along x:
//! O(N log N) for spread-out swarms instead of O(N²), so that per-step
//! separation metrics stay cheap next to the physics.

use nalgebra::Vector3;

/// Smallest distance between any two points, with the pair; `None` for
/// fewer than two points. `order` is scratch space.
pub fn min_pair_distance(points: &[Vector3<f64>], order: &mut Vec<usize>) -> Option<(f64, usize, usize)> {
    sort_by_x(points, order);
    let mut best: Option<(f64, usize, usize)> = None;
    for (a, &i) in order.iter().enumerate() {
        for &j in &order[a + 1..] {
            let dx = points[j].x - points[i].x;
            if best.is_some_and(|(d, _, _)| dx >= d) {
                break;
            }
            let d = (points[j] - points[i]).norm();
            if best.is_none_or(|(b, _, _)| d < b) {
                best = Some((d, i.min(j), i.max(j)));
            }
        }
    }
    best
}

/// Calls `f(i, j, distance)` (i < j) for every pair closer than `threshold`.
pub fn pairs_within(
    points: &[Vector3<f64>],
    threshold: f64,
    order: &mut Vec<usize>,
    mut f: impl FnMut(usize, usize, f64),
) {
    sort_by_x(points, order);
    for (a, &i) in order.iter().enumerate() {
        for &j in &order[a + 1..] {
            if points[j].x - points[i].x >= threshold {
                break;
            }
            let d = (points[j] - points[i]).norm();
            if d < threshold {
                f(i.min(j), i.max(j), d);
            }
        }
    }
}

/// Points sorted by x for radius queries around one of them
/// ([`XSorted::within`]): a slab of the sorted order, then the exact
/// distance test.
pub struct XSorted {
    order: Vec<usize>,
    xs: Vec<f64>,
}

impl XSorted {
    /// Sorts `points` by x (ties by index; NaN last).
    pub fn new(points: &[Vector3<f64>]) -> Self {
        let mut order = Vec::new();
        sort_by_x(points, &mut order);
        let xs = order.iter().map(|&i| points[i].x).collect();
        Self { order, xs }
    }

    /// How many points have x within r of x (the slab [`XSorted::within`]
    /// scans, before its distance test).
    pub fn slab_len(&self, x: f64, r: f64) -> usize {
        let w = r * (1.0 + 1e-9) + 1e-300;
        self.xs.partition_point(|&v| v <= x + w) - self.xs.partition_point(|&v| v < x - w)
    }

    /// Replaces `out` with every j ≠ i whose squared distance from point i
    /// is ≤ r² (as computed, `(p_j − p_i).norm_squared()`), in ascending
    /// index. The slab is widened by a relative 1e-9 so that rounding in
    /// x_i ± r never drops such a j: a point left out is at a distance > r
    /// up to the rounding of its squared distance.
    pub fn within(&self, points: &[Vector3<f64>], i: usize, r: f64, out: &mut Vec<usize>) {
        out.clear();
        let (x, w) = (points[i].x, r * (1.0 + 1e-9) + 1e-300);
        let lo = self.xs.partition_point(|&v| v < x - w);
        let hi = self.xs.partition_point(|&v| v <= x + w);
        let r2 = r * r;
        out.extend(
            self.order[lo..hi]
                .iter()
                .copied()
                .filter(|&j| j != i && (points[j] - points[i]).norm_squared() <= r2),
        );
        if out.len() <= 32 {
            out.sort_unstable();
            return;
        }
        // Many: ascending through a bit set of the indices (each appears
        // once), the order the sort gives.
        let mut bits = vec![0u64; self.order.len().div_ceil(64)];
        for &j in out.iter() {
            bits[j / 64] |= 1 << (j % 64);
        }
        out.clear();
        for (w, &word) in bits.iter().enumerate() {
            let mut b = word;
            while b != 0 {
                out.push(w * 64 + b.trailing_zeros() as usize);
                b &= b - 1;
            }
        }
    }
}

/// Sorts point indices by x. The previous order is kept as the starting
/// point, so a slowly moving swarm re-sorts in near-linear time.
fn sort_by_x(points: &[Vector3<f64>], order: &mut Vec<usize>) {
    if order.len() != points.len() {
        order.clear();
        order.extend(0..points.len());
    }
    order.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x).then(a.cmp(&b)));
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `XSorted::within` returns exactly the brute-force neighbour set, in
    /// ascending index, on random clouds with duplicated points and radii
    /// from 0 to the cloud's size.
    #[test]
    fn radius_query_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut out = Vec::new();
        for _ in 0..200 {
            let n = rng.random_range(1..80);
            let mut pts: Vec<Vector3<f64>> = (0..n)
                .map(|_| Vector3::from_fn(|_, _| rng.random_range(-5.0..5.0)))
                .collect();
            if n > 2 {
                pts[1] = pts[0];
            }
            let index = XSorted::new(&pts);
            for i in 0..n {
                let r = rng.random_range(0.0..12.0);
                index.within(&pts, i, r, &mut out);
                assert!(index.slab_len(pts[i].x, r) > out.len());
                let brute: Vec<usize> = (0..n)
                    .filter(|&j| j != i && (pts[j] - pts[i]).norm_squared() <= r * r)
                    .collect();
                assert_eq!(out, brute);
            }
        }
    }

    #[test]
    fn sweep_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut order = Vec::new();
        for n in [2usize, 3, 10, 60] {
            let pts: Vec<Vector3<f64>> = (0..n)
                .map(|_| Vector3::from_fn(|_, _| rng.random_range(-2.0..2.0)))
                .collect();
            let mut brute = f64::INFINITY;
            let mut close = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let d = (pts[i] - pts[j]).norm();
                    brute = brute.min(d);
                    if d < 0.8 {
                        close.push((i, j));
                    }
                }
            }
            assert_eq!(min_pair_distance(&pts, &mut order).unwrap().0, brute);
            let mut got = Vec::new();
            pairs_within(&pts, 0.8, &mut order, |i, j, _| got.push((i, j)));
            got.sort();
            assert_eq!(got, close);
        }
        assert!(min_pair_distance(&[Vector3::zeros()], &mut order).is_none());
    }
}

/// Whether `p` lies inside the convex hull of `points`, or within `tol`
/// (m) of it. A degenerate hull (all points within `PLANE_TOL` of one plane)
/// has no interior and contains nothing. O(n) per GJK iteration
/// ([`crate::physics::queries::distance_to_hull`]), so it is affordable at
/// every recorded row of a 4096-drone run; the facet enumeration it
/// replaced was O(n⁴) (kept as the reference in the tests).
///
/// `tol` is a Euclidean distance to the hull (the facet enumeration took it
/// past each face plane; every caller passes 0). GJK stops at a precision
/// relative to the hull's extent (≈ 1e-9 of it), so a point closer than
/// that outside a large hull may count as inside. A non-finite point or
/// robot gives `false`.
pub fn inside_convex_hull(points: &[Vector3<f64>], p: &Vector3<f64>, tol: f64) -> bool {
    let finite = |q: &Vector3<f64>| q.iter().all(|x| x.is_finite());
    finite(p)
        && points.iter().all(finite)
        && spans_3d(points)
        && crate::physics::queries::distance_to_hull(points, p) <= tol + PLANE_TOL
}

/// Points this close (m) to a plane count as on it.
const PLANE_TOL: f64 = 1e-9;

/// Whether `points` are not all within 1e-9 m of one plane, judged
/// greedily (not a minimum-width test): the farthest point from the first,
/// the farthest from that line, the farthest from that plane (three O(n)
/// passes).
fn spans_3d(points: &[Vector3<f64>]) -> bool {
    let Some(&a) = points.first() else { return false };
    let farthest = |f: &dyn Fn(&Vector3<f64>) -> f64| points.iter().map(f).fold(0.0, f64::max);
    let argmax =
        |f: &dyn Fn(&Vector3<f64>) -> f64| points.iter().max_by(|x, y| f(x).total_cmp(&f(y))).copied().unwrap_or(a);
    let b = argmax(&|q| (q - a).norm());
    let Some(u) = (b - a).try_normalize(1e-12) else {
        return false;
    };
    let off_line = |q: &Vector3<f64>| {
        let r = q - a;
        (r - u * r.dot(&u)).norm()
    };
    let c = argmax(&off_line);
    let Some(n) = (b - a).cross(&(c - a)).try_normalize(1e-24) else {
        return false;
    };
    farthest(&|q| n.dot(&(q - a)).abs()) > PLANE_TOL
}

#[cfg(test)]
mod hull_tests {
    use super::*;

    #[test]
    fn hull_of_a_cube() {
        let cube = crate::formation::Shape::Cube { edge: 2.0 }.offsets();
        assert!(inside_convex_hull(&cube, &Vector3::new(0.2, -0.5, 0.9), 0.0));
        assert!(!inside_convex_hull(&cube, &Vector3::new(1.1, 0.0, 0.0), 0.0));
        assert!(!inside_convex_hull(&cube, &Vector3::new(0.9, 0.9, 0.9 + 0.2), 0.0));
        let flat = crate::formation::Shape::Ring { radius: 1.0, count: 6 }.offsets();
        assert!(!inside_convex_hull(&flat, &Vector3::zeros(), 0.0));
    }

    /// The O(n⁴) definition this replaced: `p` is inside when no supporting
    /// plane through three of the points has it on its outer side.
    fn inside_by_facets(points: &[Vector3<f64>], p: &Vector3<f64>) -> bool {
        let n = points.len();
        let mut facets = 0;
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let normal = (points[j] - points[i]).cross(&(points[k] - points[i]));
                    let Some(nrm) = normal.try_normalize(1e-12) else {
                        continue;
                    };
                    let side = |q: &Vector3<f64>| nrm.dot(&(q - points[i]));
                    let above = points.iter().any(|q| side(q) > 1e-9);
                    let below = points.iter().any(|q| side(q) < -1e-9);
                    if above && below {
                        continue;
                    }
                    if !above && !below {
                        return false;
                    }
                    facets += 1;
                    if (if above { 1.0 } else { -1.0 }) * side(p) < 0.0 {
                        return false;
                    }
                }
            }
        }
        facets > 0
    }

    /// GJK on the support function agrees with the facet enumeration on
    /// random clouds, lattice clouds with many coplanar points, flat and
    /// collinear sets, and points on and just off the shipped shapes' hulls.
    #[test]
    fn hull_test_matches_the_facet_definition() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut clouds: Vec<Vec<Vector3<f64>>> = Vec::new();
        for n in 4..=14 {
            for _ in 0..40 {
                clouds.push(
                    (0..n)
                        .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)))
                        .collect(),
                );
            }
        }
        // A 3×3×3 lattice (faces of nine coplanar points) and its corners.
        let lattice: Vec<_> = (0..27)
            .map(|i| Vector3::new((i % 3) as f64 - 1.0, ((i / 3) % 3) as f64 - 1.0, (i / 9) as f64 - 1.0))
            .collect();
        clouds.push(lattice);
        clouds.push(crate::formation::Shape::Cube { edge: 2.0 }.offsets());
        clouds.push(crate::formation::Shape::Octahedron { radius: 1.0 }.offsets());
        clouds.push((0..8).map(|i| Vector3::new(i as f64, 2.0 * i as f64, 0.5)).collect());
        clouds.push(
            (0..8)
                .map(|i| Vector3::new((i % 3) as f64, (i / 3) as f64, 0.0))
                .collect(),
        );
        let (mut inside, mut outside, mut flat) = (0, 0, 0);
        for cloud in &clouds {
            for _ in 0..30 {
                let p = Vector3::from_fn(|_, _| rng.random_range(-1.3..1.3));
                let want = inside_by_facets(cloud, &p);
                // Skip points within 1e-6 m of a facet, where the two may
                // round differently; the definition is the same.
                let near_facet = [-1e-6, 1e-6].iter().any(|&e| {
                    (0..3).any(|k| {
                        let mut q = p;
                        q[k] += e;
                        inside_by_facets(cloud, &q) != want
                    })
                });
                if near_facet {
                    continue;
                }
                assert_eq!(inside_convex_hull(cloud, &p, 0.0), want, "p = {p:?} in {cloud:?}");
                match (want, spans_3d(cloud)) {
                    (true, _) => inside += 1,
                    (false, true) => outside += 1,
                    (false, false) => flat += 1,
                }
            }
        }
        assert!(
            inside > 500 && outside > 2000 && flat >= 60,
            "{inside} {outside} {flat}"
        );
        // On a face and on a vertex: inside (closed hull); 1 µm beyond: not,
        // unless the tolerance allows it.
        let cube = crate::formation::Shape::Cube { edge: 2.0 }.offsets();
        assert!(inside_convex_hull(&cube, &Vector3::new(1.0, 0.3, -0.2), 0.0));
        assert!(inside_convex_hull(&cube, &Vector3::new(1.0, 1.0, 1.0), 0.0));
        let beyond = Vector3::new(1.0 + 1e-6, 0.3, -0.2);
        assert!(!inside_convex_hull(&cube, &beyond, 0.0));
        assert!(inside_convex_hull(&cube, &beyond, 2e-6));
        assert!(!inside_convex_hull(&[], &Vector3::zeros(), 1.0));
        // Non-finite input is never inside.
        assert!(!inside_convex_hull(&cube, &Vector3::new(f64::NAN, 0.0, 0.0), 1.0));
        let mut broken = cube.clone();
        broken[3].y = f64::NAN;
        assert!(!inside_convex_hull(&broken, &Vector3::zeros(), 1.0));
    }
}

/// Most Schur iterations [`eigenvalues_bounded`] allows: nalgebra's
/// `complex_eigenvalues` iterates without a limit, and on a matrix holding
/// an infinity or a NaN it never returns.
pub const SCHUR_MAX_ITERATIONS: usize = 10_000;

/// The (complex) eigenvalues of a square matrix, bounded in time: `None`
/// when an entry is not finite or the Schur iteration has not converged
/// within [`SCHUR_MAX_ITERATIONS`].
pub fn eigenvalues_bounded(m: &nalgebra::DMatrix<f64>) -> Option<Vec<nalgebra::Complex<f64>>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, SCHUR_MAX_ITERATIONS)
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
}

/// Most iterations [`svd3_bounded`] and [`symmetric_eigenvalues_bounded`]
/// allow: nalgebra's `svd` and `symmetric_eigenvalues` have no limit.
pub const DECOMPOSITION_MAX_ITERATIONS: usize = 10_000;

/// The SVD of a 3×3 matrix (U and Vᵀ, singular values descending), bounded
/// in time: `None` when an entry is not finite or the iteration has not
/// converged within [`DECOMPOSITION_MAX_ITERATIONS`]. The same algorithm
/// and tolerance as nalgebra's `svd`, so the same bits where it converges.
pub fn svd3_bounded(a: &nalgebra::Matrix3<f64>) -> Option<nalgebra::SVD<f64, nalgebra::U3, nalgebra::U3>> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    nalgebra::SVD::try_new(*a, true, true, f64::EPSILON * 5.0, DECOMPOSITION_MAX_ITERATIONS)
}

/// The eigenvalues of a symmetric matrix (lower triangle read), bounded in
/// time: `None` when an entry is not finite or the iteration has not
/// converged within [`DECOMPOSITION_MAX_ITERATIONS`] (nalgebra's
/// `symmetric_eigenvalues`, with a cap).
pub fn symmetric_eigenvalues_bounded(m: &nalgebra::DMatrix<f64>) -> Option<Vec<f64>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    nalgebra::linalg::SymmetricEigen::try_new(m.clone(), f64::EPSILON, DECOMPOSITION_MAX_ITERATIONS)
        .map(|e| e.eigenvalues.iter().copied().collect())
}

#[cfg(test)]
mod eigen_tests {
    use super::eigenvalues_bounded;
    use nalgebra::DMatrix;

    #[test]
    fn eigenvalues_of_a_rotation_block_and_refusal_of_non_finite_matrices() {
        // [[0, -2], [2, 0]] has eigenvalues ±2i.
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -2.0, 2.0, 0.0]);
        let mut ev = eigenvalues_bounded(&m).unwrap();
        ev.sort_by(|a, b| a.im.total_cmp(&b.im));
        assert!((ev[0].im + 2.0).abs() < 1e-12 && ev[0].re.abs() < 1e-12);
        assert!((ev[1].im - 2.0).abs() < 1e-12 && ev[1].re.abs() < 1e-12);
        // An infinity (nalgebra's unbounded iteration never returns on it).
        let bad = DMatrix::from_row_slice(2, 2, &[f64::INFINITY, 1.0, 0.0, 1.0]);
        assert!(eigenvalues_bounded(&bad).is_none());
        let nan = DMatrix::from_row_slice(2, 2, &[f64::NAN, 1.0, 0.0, 1.0]);
        assert!(eigenvalues_bounded(&nan).is_none());
    }
}
