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

/// Whether `p` lies inside the convex hull of `points` (within `tol`, in
/// m), by checking it against every supporting plane through three of the
/// points: O(n⁴), meant for the few robots of an enclosing formation. A
/// degenerate (planar or lower-dimensional) hull contains no interior point.
pub fn inside_convex_hull(points: &[Vector3<f64>], p: &Vector3<f64>, tol: f64) -> bool {
    let n = points.len();
    let mut facets = 0;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let normal = (points[j] - points[i]).cross(&(points[k] - points[i]));
                let len = normal.norm();
                if len < 1e-12 {
                    continue;
                }
                let nrm = normal / len;
                let side = |q: &Vector3<f64>| nrm.dot(&(q - points[i]));
                let (mut above, mut below) = (false, false);
                for q in points {
                    let s = side(q);
                    above |= s > 1e-9;
                    below |= s < -1e-9;
                }
                if above && below {
                    continue; // not a supporting plane
                }
                if !above && !below {
                    return false; // every point on one plane: flat hull
                }
                facets += 1;
                let inward = if above { 1.0 } else { -1.0 };
                if inward * side(p) < -tol {
                    return false;
                }
            }
        }
    }
    facets > 0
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
}
