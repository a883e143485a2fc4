//! The enclosing controller of Aranda et al. and its Kabsch rotation.

pub mod enclosing;
pub mod kabsch;
