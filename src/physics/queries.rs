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
