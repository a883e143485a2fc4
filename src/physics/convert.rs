//! glam (rapier/parry math; rapier re-exports parry's types) ↔ nalgebra
//! (everything else), in one place.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use parry3d_f64::math::{Rotation, Vector};

pub fn to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub fn to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// rapier keeps its rotations normalised, so no renormalisation here.
pub fn quat_to_na(q: &Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q.w, q.x, q.y, q.z))
}
