//! What a run measured, gathered while it goes: the cost γ and its fit,
//! convergence, separations, speeds, R and connectivity.

pub mod convergence;
pub mod tail;
pub mod tracker;
