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

/// Round 5 (issue 29 item 4): the boundaries of the proximity queries and
/// the bounded decompositions, against their documented contracts.
#[cfg(test)]
mod contract_tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn brute_within(points: &[Vector3<f64>], i: usize, r: f64) -> Vec<usize> {
        (0..points.len())
            .filter(|&j| j != i && (points[j] - points[i]).norm_squared() <= r * r)
            .collect()
    }

    /// A neighbour exactly r away along x (squared distance exactly r²) is
    /// in the set on both sides, one ulp beyond r is not; the slab counts
    /// the points with x within r of x, the boundary ones included, and not
    /// those 1e-6 of r beyond it (the slab is widened by a relative 1e-9).
    #[test]
    fn the_radius_is_inclusive_on_both_sides_of_the_slab() {
        let beyond = 1.0 + f64::EPSILON;
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(beyond, 0.0, 0.0),
            Vector3::new(-beyond, 0.0, 0.0),
            Vector3::new(0.5, 0.5, 0.5),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(-1.0 - 1e-6, 3.0, 0.0),
            Vector3::new(1.0 + 1e-6, 0.0, -3.0),
        ];
        let index = XSorted::new(&pts);
        let mut out = Vec::new();
        index.within(&pts, 0, 1.0, &mut out);
        assert_eq!(out, vec![1, 2, 3, 6]);
        assert_eq!(out, brute_within(&pts, 0, 1.0));
        // x in [−1, 1]: points 0, 1, 2, 3, 4 and 5 (x = ±(1 + ε), inside the
        // widening), 6; not 7 (x = 2) nor 8, 9 (1e-6 of r beyond).
        assert_eq!(index.slab_len(0.0, 1.0), 7);
        // From point 1 at x = 1 with r = 1: the slab is x in [0, 2].
        index.within(&pts, 1, 1.0, &mut out);
        assert_eq!(out, brute_within(&pts, 1, 1.0));
        assert!(out.contains(&0) && out.contains(&7) && out.contains(&4));
        // x in [0, 2]: 0, 1, 3, 4, 6, 7, 9.
        assert_eq!(index.slab_len(1.0, 1.0), 7);
        // A slab of half-width 3 around x = 0 holds all but none: every x is within 2.
        assert_eq!(index.slab_len(0.0, 3.0), pts.len());
        assert_eq!(index.slab_len(10.0, 1.0), 0);
    }

    /// r = 0: the duplicates of point i, and the neighbours whose squared
    /// distance underflows to 0 (1e-300 away: 1e-600 rounds to 0 ≤ 0²), on
    /// both sides in x; 1e-150 away (1e-300 > 0) is not. Every point
    /// returned lies in the slab, which also holds point i itself.
    #[test]
    fn a_zero_radius_returns_duplicates_and_underflowing_neighbours() {
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(-1e-300, 0.0, 0.0),
            Vector3::new(1e-300, 0.0, 0.0),
            Vector3::new(1e-150, 0.0, 0.0),
            Vector3::new(-1e-150, 0.0, 0.0),
            Vector3::new(0.0, 1e-300, 0.0),
            Vector3::new(3.0, 0.0, 0.0),
        ];
        let index = XSorted::new(&pts);
        let mut out = Vec::new();
        index.within(&pts, 0, 0.0, &mut out);
        assert_eq!(out, vec![1, 2, 3, 6]);
        assert_eq!(out, brute_within(&pts, 0, 0.0));
        assert!(index.slab_len(0.0, 0.0) > out.len(), "{}", index.slab_len(0.0, 0.0));
        // Duplicates away from the origin (x = 3, no underflow there).
        let pts = [
            Vector3::new(3.0, 1.0, 0.0),
            Vector3::new(3.0, 1.0, 0.0),
            Vector3::new(3.0, 1.5, 0.0),
        ];
        let index = XSorted::new(&pts);
        index.within(&pts, 1, 0.0, &mut out);
        assert_eq!(out, vec![0]);
        assert_eq!(index.slab_len(3.0, 0.0), 3);
    }

    /// Many neighbours (the bit-set path, > 32) across several 64-bit
    /// words: the ascending brute-force set, for every point of a dense
    /// cloud of 200.
    #[test]
    fn many_neighbours_come_back_ascending_across_words() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let pts: Vec<Vector3<f64>> = (0..200)
            .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)))
            .collect();
        let index = XSorted::new(&pts);
        let mut out = Vec::new();
        let mut large = 0;
        for i in 0..pts.len() {
            index.within(&pts, i, 1.2, &mut out);
            large += usize::from(out.len() > 32 && out.iter().any(|&j| j >= 128));
            assert_eq!(out, brute_within(&pts, i, 1.2), "i = {i}");
        }
        assert!(large > 150, "{large}");
    }

    /// "Closer than `threshold`": a pair exactly at the threshold (d = 0.5
    /// exactly, along x and along a 3-4-5 diagonal) is not reported; just
    /// above it, both are, each once with i < j and its distance.
    #[test]
    fn pairs_at_exactly_the_threshold_are_not_within_it() {
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.5, 0.0, 0.0),
            Vector3::new(0.0, 0.3, 0.4),
        ];
        let mut order = Vec::new();
        let mut got = Vec::new();
        pairs_within(&pts, 0.5, &mut order, |i, j, d| got.push((i, j, d)));
        assert!(got.is_empty(), "{got:?}");
        pairs_within(&pts, 0.5 + 1e-12, &mut order, |i, j, d| got.push((i, j, d)));
        got.sort_by_key(|a| (a.0, a.1));
        assert_eq!(got, vec![(0, 1, 0.5), (0, 2, 0.5)]);
        // The closest pair of the three, at 0.5, is one of the two tied ones.
        let (d, i, j) = min_pair_distance(&pts, &mut order).unwrap();
        assert_eq!(d, 0.5);
        assert!((i, j) == (0, 1) || (i, j) == (0, 2), "{i} {j}");
    }

    /// Ties for the closest pair: the first pair the sweep meets is kept.
    /// With every point at the same x the sweep runs in index order (sort
    /// ties by index), so the lexicographically first pair, (0, 1) here of
    /// three equal unit gaps along y.
    #[test]
    fn a_tie_for_the_closest_pair_keeps_the_first_pair_swept() {
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
            Vector3::new(0.0, 3.0, 0.0),
        ];
        let mut order = Vec::new();
        assert_eq!(min_pair_distance(&pts, &mut order), Some((1.0, 0, 1)));
        // The sweep cut-off is on x only: a closer pair far along y is found.
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1, 5.0, 0.0),
            Vector3::new(0.2, 5.0, 0.0),
            Vector3::new(0.9, 0.0, 0.0),
        ];
        let (d, i, j) = min_pair_distance(&pts, &mut order).unwrap();
        assert_eq!((i, j), (1, 2));
        assert!((d - 0.1).abs() < 1e-15, "{d}");
    }

    /// A set with its farthest point exactly PLANE_TOL = 1e-9 m off the
    /// plane of the others is degenerate ("within 1e-9 m of one plane"):
    /// it contains nothing, not even a point of that plane inside it; 2e-9
    /// m off, it spans 3-D and holds a point of its interior.
    #[test]
    fn a_hull_exactly_plane_tol_thick_is_flat() {
        let set = |h: f64| {
            vec![
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(2.0, 0.0, 0.0),
                Vector3::new(0.0, 1.0, 0.0),
                Vector3::new(0.5, 0.5, h),
            ]
        };
        assert!(!spans_3d(&set(1e-9)));
        assert!(!inside_convex_hull(&set(1e-9), &Vector3::new(0.5, 0.3, 0.0), 0.0));
        assert!(spans_3d(&set(2e-9)));
        assert!(spans_3d(&set(-2e-9)));
        // (0.5, 0.4, 1e-10) lies inside the thin tetrahedron of height 2e-9.
        assert!(inside_convex_hull(&set(2e-9), &Vector3::new(0.5, 0.4, 1e-10), 0.0));
    }

    /// Round 6: a flat set off the origin (a square with its centre in the
    /// plane z = 5, first point not at the origin) is degenerate: every
    /// point is 0 m from that plane, so the hull contains nothing, not even
    /// the square's centre. The plane's normal is ±z and the offsets from
    /// the first point all have z = 0; a test that measured from the origin
    /// (|n·q| = 5) or took the normal of b − a and c + a would call it 3-D.
    #[test]
    fn a_flat_set_away_from_the_origin_is_flat() {
        let square = [
            Vector3::new(1.0, 1.0, 5.0),
            Vector3::new(3.0, 1.0, 5.0),
            Vector3::new(3.0, 3.0, 5.0),
            Vector3::new(1.0, 3.0, 5.0),
            Vector3::new(2.0, 2.0, 5.0),
        ];
        assert!(!spans_3d(&square));
        assert!(!inside_convex_hull(&square, &Vector3::new(2.0, 2.0, 5.0), 0.0));
        assert!(!inside_convex_hull(&square, &Vector3::new(1.5, 2.5, 5.0), 0.0));
        // With the centre lifted by 1 m it is a pyramid (apex (2, 2, 6)),
        // which holds (2, 2, 5.2) in its interior.
        let mut pyramid = square;
        pyramid[4].z = 6.0;
        assert!(spans_3d(&pyramid));
        assert!(inside_convex_hull(&pyramid, &Vector3::new(2.0, 2.0, 5.2), 0.0));
    }

    /// Round 6: `slab_len` counts points, so it is at most their number; at
    /// r = 0 it is the points at exactly that x when no other x lies within
    /// the 1e-300 widening (x = 0, 0 and 3 here: 2 at x = 0, 1 at x = 3,
    /// none at x = 1).
    #[test]
    fn a_zero_width_slab_counts_the_points_at_that_x() {
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(3.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 2.0),
        ];
        let index = XSorted::new(&pts);
        assert_eq!(index.slab_len(0.0, 0.0), 2);
        assert_eq!(index.slab_len(3.0, 0.0), 1);
        assert_eq!(index.slab_len(1.0, 0.0), 0);
        assert_eq!(index.slab_len(0.0, 1.0), 2);
        assert_eq!(index.slab_len(0.0, 3.0), 3);
    }

    /// Round 6: the contract is the squared distance *as computed*. With
    /// x_i = −200 and x_j = 2⁶⁰ − 128 the difference 2⁶⁰ + 72 rounds to 2⁶⁰
    /// (the spacing above 2⁶⁰ is 256), so (p_j − p_i)² = 2¹²⁰ = r² exactly
    /// for r = 2⁶⁰, and each is in the other's set. The relative widening
    /// r·1e-9 (≈ 1.2e9 m here) keeps it in the slab; x_i + r itself rounds
    /// to 2⁶⁰ − 256 < x_j (spacing 128 below 2⁶⁰), so a slab of r plus a
    /// constant 1 m would lose j.
    #[test]
    fn a_neighbour_at_r_as_rounded_stays_in_a_huge_slab() {
        let r = 2f64.powi(60);
        let pts = [Vector3::new(-200.0, 0.0, 0.0), Vector3::new(r - 128.0, 0.0, 0.0)];
        assert_eq!((pts[1] - pts[0]).norm_squared(), r * r);
        let index = XSorted::new(&pts);
        let mut out = Vec::new();
        index.within(&pts, 0, r, &mut out);
        assert_eq!(out, vec![1]);
        index.within(&pts, 1, r, &mut out);
        assert_eq!(out, vec![0]);
        assert_eq!(out, brute_within(&pts, 1, r));
    }

    /// The SVD is nalgebra's own, bit for bit ("the same algorithm and
    /// tolerance as nalgebra's `svd`"), singular values descending; the
    /// symmetric eigenvalues are nalgebra's `symmetric_eigenvalues`; both
    /// refuse non-finite entries.
    #[test]
    fn bounded_decompositions_are_nalgebras_where_they_converge() {
        use nalgebra::{DMatrix, Matrix3};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        for _ in 0..200 {
            let a = Matrix3::from_fn(|_, _| rng.random_range(-3.0..3.0));
            let ours = svd3_bounded(&a).expect("converges");
            let theirs = a.svd(true, true);
            assert_eq!(ours.singular_values, theirs.singular_values, "{a}");
            assert_eq!(ours.u, theirs.u);
            assert_eq!(ours.v_t, theirs.v_t);
            let s = ours.singular_values;
            assert!(s[0] >= s[1] && s[1] >= s[2]);
            let back = ours.u.unwrap() * Matrix3::from_diagonal(&s) * ours.v_t.unwrap();
            assert!((back - a).norm() < 1e-12 * a.norm().max(1.0), "{a}");
            let m = DMatrix::from_column_slice(3, 3, (a + a.transpose()).as_slice());
            let ev = symmetric_eigenvalues_bounded(&m).expect("converges");
            let want: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
            assert_eq!(ev, want);
        }
        let mut bad = Matrix3::identity();
        bad[(1, 2)] = f64::NAN;
        assert!(svd3_bounded(&bad).is_none());
        bad[(1, 2)] = f64::INFINITY;
        assert!(svd3_bounded(&bad).is_none());
        let bad = DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, f64::NAN, 1.0]);
        assert!(symmetric_eigenvalues_bounded(&bad).is_none());
        // The 2 × 2 [[2, 1], [1, 2]] has eigenvalues 1 and 3.
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]);
        let mut ev = symmetric_eigenvalues_bounded(&m).unwrap();
        ev.sort_by(f64::total_cmp);
        assert!((ev[0] - 1.0).abs() < 1e-14 && (ev[1] - 3.0).abs() < 1e-14, "{ev:?}");
    }
}
