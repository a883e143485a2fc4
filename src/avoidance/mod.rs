//! Collision prediction (§V-A, eq. 20) and the avoidance strategies.

pub mod cbf;
pub mod modulate;
pub mod predict;
