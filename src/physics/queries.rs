//! parry3d geometric queries used by collision prediction: where a straight
//! path comes closest to a point, and when a ball swept along it first
//! touches that point. Inputs and outputs are nalgebra.

use super::convert::to_glam;
use nalgebra::Vector3;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{self, PointQueryWithLocation, ShapeCastOptions};
use parry3d_f64::shape::{Ball, Segment};

/// Closest point of the segment `a`–`b` to the origin: (distance, s) with
/// the point at (1 − s) a + s b.
pub fn segment_closest_to_origin(a: &Vector3<f64>, b: &Vector3<f64>) -> (f64, f64) {
    let seg = Segment::new(to_glam(a), to_glam(b));
    let (proj, loc) = seg.project_local_point_and_get_location(Vector::ZERO, true);
    let [_, s] = loc.barycentric_coordinates();
    (proj.point.length(), s)
}

/// First s ∈ [0, 1] at which a ball of radius `radius` moved from `a` to
/// `b` touches the origin (s = 0 when it already does); `None` if it never
/// does (or the query fails at exact tangency).
pub fn ball_sweep_hits_origin(a: &Vector3<f64>, b: &Vector3<f64>, radius: f64) -> Option<f64> {
    let opts = ShapeCastOptions {
        max_time_of_impact: 1.0,
        target_distance: 0.0,
        stop_at_penetration: true,
        compute_impact_geometry_on_penetration: false,
    };
    let (ga, gb) = (to_glam(a), to_glam(b));
    query::cast_shapes(
        &Pose::from_translation(ga),
        gb - ga,
        &Ball::new(radius),
        &Pose::IDENTITY,
        Vector::ZERO,
        &Ball::new(0.0),
        opts,
    )
    .ok()
    .flatten()
    .map(|h| h.time_of_impact.clamp(0.0, 1.0))
}

/// The points `q_i − p` as one convex shape: parry's GJK asks it only for
/// its support point (the farthest point along a direction), which is one
/// O(n) pass, so no hull is ever built.
struct CloudAround<'a> {
    points: &'a [Vector3<f64>],
    p: Vector3<f64>,
}

impl parry3d_f64::shape::SupportMap for CloudAround<'_> {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let d = Vector3::new(dir.x, dir.y, dir.z);
        let best = self
            .points
            .iter()
            .max_by(|a, b| a.dot(&d).total_cmp(&b.dot(&d)))
            .copied()
            .unwrap_or(self.p);
        to_glam(&(best - self.p))
    }
}

/// Distance (m) from `p` to the convex hull of `points` (0 inside), by
/// GJK on the hull's support function: O(n) per GJK iteration, a few
/// dozen iterations, where enumerating facets costs O(n⁴).
pub fn distance_to_hull(points: &[Vector3<f64>], p: &Vector3<f64>) -> f64 {
    use parry3d_f64::query::gjk::{project_origin, ConstantOrigin, CsoPoint, VoronoiSimplex};
    let cloud = CloudAround { points, p: *p };
    // GJK starts from one support point of the shape (as parry's own point
    // queries do); an empty simplex would hold the origin already.
    let start = CsoPoint::from_shapes(&Pose::IDENTITY, &cloud, &ConstantOrigin, Vector::X);
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(start);
    match project_origin(&Pose::IDENTITY, &cloud, &mut simplex) {
        None => 0.0,
        Some(closest) => closest.length(),
    }
}
