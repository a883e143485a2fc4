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

fn sort_by_x(points: &[Vector3<f64>], order: &mut Vec<usize>) {
    order.clear();
    order.extend(0..points.len());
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
