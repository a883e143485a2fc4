//! Who is who: a robot (0-based index) or the target. A leaf type that the
//! contact, prediction and report layers share.

use serde::Serialize;

/// One of the agents: a robot (0-based) or the target. Robots order before
/// the target, so a pair written `(a, b)` with `a < b` is canonical.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Agent {
    Robot(usize),
    Target,
}

impl Agent {
    /// The pair in canonical order (`a < b`).
    pub fn ordered(a: Agent, b: Agent) -> (Agent, Agent) {
        if a <= b {
            (a, b)
        } else {
            (b, a)
        }
    }
}

impl std::fmt::Display for Agent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Agent::Robot(i) => write!(f, "r{i}"),
            Agent::Target => write!(f, "target"),
        }
    }
}

impl Serialize for Agent {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}
