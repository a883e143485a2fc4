//! Validated communication settings (SI units), built by
//! `scenario::comms` from a `comms` section.

/// Probability that one message on one link is lost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Loss {
    /// p on every link.
    Bernoulli(f64),
    /// p0 at distance 0, rising linearly to `at_range` at the radio range.
    Distance { p0: f64, at_range: f64 },
}

impl Loss {
    /// The loss probability of a link of length `d` on a radio of `range`.
    pub fn probability(&self, d: f64, range: f64) -> f64 {
        match *self {
            Loss::Bernoulli(p) => p,
            Loss::Distance { p0, at_range } => p0 + (at_range - p0) * (d / range).clamp(0.0, 1.0),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radio {
    /// m, G_c's disk radius.
    pub range: f64,
    pub loss: Loss,
    /// s, per hop: `latency_fixed` + U(0, `latency_jitter`).
    pub latency_fixed: f64,
    pub latency_jitter: f64,
    /// Control updates between two broadcasts of a robot (≥ 1).
    pub broadcast_stride: usize,
    pub seed: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Relay {
    None,
    /// Entries older than `max_age` (s) are neither used nor forwarded.
    Flood {
        max_age: f64,
    },
}

/// Which law runs on what each robot knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KnowledgeLaw {
    /// Law (6) with R_i from robot i's own Kabsch over its known set.
    Known,
    /// Only the directly sensed robots and the target.
    Neighbours,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommsParams {
    /// m, G_s's disk radius.
    pub sensing_range: f64,
    /// Control periods between a measurement and its use (0: none).
    pub sensing_delay_updates: usize,
    pub radio: Option<Radio>,
    pub relay: Relay,
    pub law: KnowledgeLaw,
}
