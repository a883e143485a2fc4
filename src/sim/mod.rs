//! The simulation loop and the dynamics behind it.

pub mod integrator;
pub mod rigid;
pub mod run;
