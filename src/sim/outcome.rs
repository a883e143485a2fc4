//! How a run ended: a value, never a panic.

use super::dynamics::{Diverged, Dynamics};
use crate::agent::Agent;
use nalgebra::Vector3;

#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Completed,
    /// A state became NaN/inf or was capped by the engine (the run stops
    /// before recording it).
    NonFinite {
        t: f64,
        robot: usize,
        what: Diverged,
    },
    /// `stop_on_collision` and a contact happened.
    Collided {
        t: f64,
        a: Agent,
        b: Agent,
    },
}

/// The run's state at t is not one to go on from: a non-finite position
/// (of `positions`, just read) or what the model reports as unphysical.
pub fn diverged(dynamics: &dyn Dynamics, positions: &[Vector3<f64>], t: f64) -> Option<Outcome> {
    let position = positions
        .iter()
        .position(|p| !p.iter().all(|x| x.is_finite()))
        .map(|robot| (robot, Diverged::Position));
    position
        .or_else(|| dynamics.unphysical())
        .map(|(robot, what)| Outcome::NonFinite { t, robot, what })
}

impl Outcome {
    pub fn label(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::NonFinite { .. } => "non_finite",
            Outcome::Collided { .. } => "collided",
        }
    }

    /// A one-line explanation for failed runs.
    pub fn message(&self) -> Option<String> {
        match self {
            Outcome::Completed => None,
            Outcome::NonFinite { t, robot, what } => Some(format!(
                "robot r{robot}'s {} at t = {} s\n  help: {}",
                what.what(),
                crate::error::num(*t),
                what.hint()
            )),
            Outcome::Collided { t, a, b } => Some(format!(
                "{a} and {b} collided at t = {t} s and the world sets stop_on_collision: true"
            )),
        }
    }
}
