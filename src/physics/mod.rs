//! The only modules that use rapier and parry. Their math types (glam) are
//! converted to nalgebra in [`convert`] and nowhere else.

pub mod convert;
pub mod queries;
pub mod rigid_world;

#[cfg(feature = "f32-engine")]
pub(crate) use rapier3d as engine;
/// The rigid-body engine: rapier in f64 (the default) or, with the
/// `f32-engine` feature, rapier in f32 behind the same seam (positions then
/// go through [`convert::Origin`], a floating origin). Collision prediction
/// ([`queries`]) stays on parry3d-f64 either way.
#[cfg(not(feature = "f32-engine"))]
pub(crate) use rapier3d_f64 as engine;
