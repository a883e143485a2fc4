//! The collision-avoidance benchmark suite (`dronesim bench`): suite files,
//! deterministic trials, parallel and sharded runs, and the report.

#[cfg(feature = "cli")]
pub mod figure;
pub mod report;
#[cfg(feature = "cli")]
pub mod runner;
#[cfg(feature = "cli")]
pub mod study_figures;
pub mod suite;
pub mod trial;
