//! glam (rapier/parry math; rapier re-exports parry's types) ↔ nalgebra
//! (everything else), in one place: parry3d-f64's types for the collision
//! prediction queries, and the engine's (f64, or f32 with the `f32-engine`
//! feature) for the rigid world, whose positions go through a floating
//! [`Origin`].

use super::engine::math::{Real, Rotation as EngineRotation, Vector as EngineVector};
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

/// An f64 in the engine's precision (the identity in the f64 build; the
/// nearest f32 in the f32 build).
#[cfg(not(feature = "f32-engine"))]
pub fn real(x: f64) -> Real {
    x
}

/// An f64 in the engine's precision (the identity in the f64 build; the
/// nearest f32 in the f32 build).
#[cfg(feature = "f32-engine")]
pub fn real(x: f64) -> Real {
    x as Real
}

/// An engine number in f64 (exact).
#[cfg(not(feature = "f32-engine"))]
pub fn wide(x: Real) -> f64 {
    x
}

/// An engine number in f64 (exact).
#[cfg(feature = "f32-engine")]
pub fn wide(x: Real) -> f64 {
    f64::from(x)
}

/// A free vector of the engine (velocity, force, torque: no origin) in f64.
pub fn from_engine(v: EngineVector) -> Vector3<f64> {
    Vector3::new(wide(v.x), wide(v.y), wide(v.z))
}

/// A free vector (velocity, force, torque) in the engine's precision.
pub fn to_engine(v: &Vector3<f64>) -> EngineVector {
    EngineVector::new(real(v.x), real(v.y), real(v.z))
}

/// An engine rotation in f64; rapier keeps it normalised, so no
/// renormalisation here (in the f32 build the f64 copy of a unit f32
/// quaternion is unit to f32 round-off, ~1e-7).
pub fn quat_from_engine(q: &EngineRotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(wide(q.w), wide(q.x), wide(q.y), wide(q.z)))
}

/// A rotation in the engine's precision.
pub fn quat_to_engine(q: &UnitQuaternion<f64>) -> EngineRotation {
    let q = q.quaternion();
    EngineRotation::from_xyzw(real(q.i), real(q.j), real(q.k), real(q.w))
}

/// The floating origin of one rigid world: the engine holds positions
/// relative to it (world = engine + origin), so the engine's precision is
/// spent near the swarm, not near (0, 0, 0). In the f64 build it is always
/// zero and never applied (the positions are the engine's, bit for bit); in
/// the f32 build it starts at the robots' centroid rounded to whole metres
/// and [`Origin::recentre`] moves it with the swarm.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Origin {
    #[cfg(feature = "f32-engine")]
    at: Vector3<f64>,
}

/// The engine re-centres when the robots' centroid is farther than this
/// from its origin (m): there f32 spacing is 3.8e-6 m, and a step of 1 ms
/// at 0.1 m/s moves 1e-4 m (docs/performance.md, "f32 engine").
#[cfg(feature = "f32-engine")]
pub const RECENTRE_DISTANCE: f64 = 32.0;

impl Origin {
    /// The origin for a world whose robots start at `points` (zero when
    /// there are none, and always in the f64 build).
    #[cfg_attr(not(feature = "f32-engine"), allow(unused_variables))]
    pub fn around(points: &[Vector3<f64>]) -> Self {
        #[cfg(feature = "f32-engine")]
        {
            let n = points.len().max(1) as f64;
            let c = points.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
            Self { at: c.map(f64::round) }
        }
        #[cfg(not(feature = "f32-engine"))]
        Self::default()
    }

    /// Where the origin is (m, world).
    pub fn position(&self) -> Vector3<f64> {
        #[cfg(feature = "f32-engine")]
        {
            self.at
        }
        #[cfg(not(feature = "f32-engine"))]
        Vector3::zeros()
    }

    /// A world position (m) in engine coordinates.
    pub fn to_engine(&self, p: &Vector3<f64>) -> EngineVector {
        #[cfg(feature = "f32-engine")]
        {
            to_engine(&(p - self.at))
        }
        #[cfg(not(feature = "f32-engine"))]
        to_engine(p)
    }

    /// An engine position as a world position (m).
    pub fn from_engine(&self, v: EngineVector) -> Vector3<f64> {
        #[cfg(feature = "f32-engine")]
        {
            from_engine(v) + self.at
        }
        #[cfg(not(feature = "f32-engine"))]
        from_engine(v)
    }

    /// When `centroid` (engine coordinates) is farther than
    /// [`RECENTRE_DISTANCE`] from the engine's origin: moves the origin by
    /// it rounded to whole metres and returns that shift in engine
    /// coordinates (every engine position must then be moved by −shift;
    /// an integer shift is exact in f32 for a body nearer the new origin
    /// than the old one). Never in the f64 build.
    #[cfg_attr(not(feature = "f32-engine"), allow(unused_variables))]
    pub fn recentre(&mut self, centroid: &Vector3<f64>) -> Option<EngineVector> {
        #[cfg(feature = "f32-engine")]
        {
            if centroid.norm() <= RECENTRE_DISTANCE {
                return None;
            }
            let shift = centroid.map(f64::round);
            self.at += shift;
            Some(to_engine(&shift))
        }
        #[cfg(not(feature = "f32-engine"))]
        None
    }

    /// Whether this build re-centres at all (the f32 engine).
    pub const FLOATING: bool = cfg!(feature = "f32-engine");
}
