//! How a run ended: a value, never a panic.

use crate::agent::Agent;

#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Completed,
    /// A state became NaN/inf (the run stops before recording it).
    NonFinite {
        t: f64,
        robot: usize,
    },
    /// `stop_on_collision` and a contact happened.
    Collided {
        t: f64,
        a: Agent,
        b: Agent,
    },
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
            Outcome::NonFinite { t, robot } => Some(format!(
                "robot r{robot}'s state became non-finite at t = {t} s; try a smaller dt or a lower gain"
            )),
            Outcome::Collided { t, a, b } => Some(format!(
                "{a} and {b} collided at t = {t} s and the world sets stop_on_collision: true"
            )),
        }
    }
}
