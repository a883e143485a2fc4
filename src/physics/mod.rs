//! The only modules that use rapier and parry. Their math types (glam) are
//! converted to nalgebra in [`convert`] and nowhere else.

pub mod convert;
pub mod queries;
pub mod rigid_world;
