//! Serde mirrors of the input files (the file formats) and their defaults.
//! Imports nothing of dronesim: every other layer builds on these.

pub mod comms;
pub mod defaults;
pub mod suite;
pub mod vehicle;
pub mod world;
