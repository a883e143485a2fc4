//! Serde mirrors of the input files.

pub mod world;
