//! A run's report, assembled once at the top from what the run measured,
//! the avoidance counters and the expectation verdicts; and its forms: the
//! printed text, `summary.json`, `trajectory.csv` and the SVG figures.

pub mod figures;
pub mod files;
pub mod output_set;
pub mod palette;
pub mod replay;
pub mod summary;
pub mod text;
