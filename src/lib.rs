//! dronesim: a physics-backed multi-drone simulator for 3D multirobot target
//! enclosing (Aranda, López-Nicolás, Sagüés & Zavlanos).
//!
//! Data flows world file → validated [`scenario::Scenario`] → controller →
//! dynamics (integrator or rapier) → recorder → outputs.

pub mod error;
pub mod sim;
pub mod vehicle;
