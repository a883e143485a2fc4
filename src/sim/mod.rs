//! The simulation loop and the dynamics behind it.

#[allow(missing_docs)]
pub mod dynamics;
#[allow(missing_docs)]
pub mod integrator;
#[allow(missing_docs)]
pub mod models;
#[allow(missing_docs)]
pub mod outcome;
#[allow(missing_docs)]
pub mod result;
#[allow(missing_docs)]
pub mod rigid;
#[allow(missing_docs)]
pub mod run;
pub mod simulation;
