//! Simulation back-ends.

pub mod rigid;
