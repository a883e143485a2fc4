//! Serde mirror of a world's (or a suite strategy's) `comms` section: what
//! each robot can know (issue 28, docs/communication.md). Absent, every
//! robot reads every other robot's relative position exactly and at once
//! (the paper's assumption, §II).
//!
//! Every default is named here with the numbers it comes from:
//! * `sensing_range` 3 m: the ARGoS range-and-bearing sensor's range;
//! * `sensing_latency` 0 s: onboard sensing (Crazyswarm's motion capture
//!   reaches the drones over the radio, 8–26 ms: set it to study that);
//! * radio `range` 50 m: Gazebo `RFComms`' hard cut-off (at formation scale
//!   this is "everyone hears everyone"; set a smaller one to study G_c);
//! * `loss` `Bernoulli(0.0)`: ARGoS' and StarL's default (no drops);
//! * `latency` 8 ms fixed + 18 ms uniform jitter per hop: Crazyswarm's
//!   8–26 ms broadcast latency (Preiss et al., ICRA 2017: 8–23 ms estimated,
//!   26 ms measured for 49 vehicles on 3 radios);
//! * `rate` 100 Hz: the controller rate of rigid worlds
//!   (`defaults::RIGID_CONTROL_RATE`), one broadcast per control update;
//! * `relay` default `None`; `Flood`'s `max_age` 0.5 s is this
//!   simulator's choice, not a published number: half the error's time
//!   constant 1/K at the default gain K = 1/s, and about twenty 26 ms hops;
//! * a message is counted in Crazyflie peer-to-peer packets of 60 bytes
//!   ([`P2P_PAYLOAD_BYTES`]), each relative position taking
//!   [`ENTRY_BYTES`].

use serde::{Deserialize, Serialize};

/// m, ARGoS range-and-bearing range.
pub const SENSING_RANGE: f64 = 3.0;
/// m, Gazebo RFComms' hard range cut-off.
pub const RADIO_RANGE: f64 = 50.0;
/// s, the fixed part of one hop's latency (Crazyswarm's lowest estimate).
pub const LATENCY_FIXED: f64 = 0.008;
/// s, the uniform jitter on top (8 + 18 = 26 ms, Crazyswarm's measured worst).
pub const LATENCY_JITTER: f64 = 0.018;
/// Hz, broadcasts per robot (one per control update at the rigid default).
pub const MESSAGE_RATE: f64 = 100.0;
/// s, relayed entries older than this are dropped.
pub const MAX_AGE: f64 = 0.5;
/// Bytes of a Crazyflie peer-to-peer packet's payload.
pub const P2P_PAYLOAD_BYTES: usize = 60;
/// Bytes one relayed relative position takes: robot id (2), three int16
/// millimetre coordinates (6), age in ms (2).
pub const ENTRY_BYTES: usize = 10;

pub fn sensing_range() -> f64 {
    SENSING_RANGE
}
pub fn radio_range() -> f64 {
    RADIO_RANGE
}
pub fn message_rate() -> f64 {
    MESSAGE_RATE
}
pub fn max_age() -> f64 {
    MAX_AGE
}

/// `comms: (sensing_range: 2.0, radio: Some((range: 4.0)), relay: Flood())`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CommsFile {
    /// m: robot i measures q_ij directly only when ‖q_ij‖ ≤ this (G_s).
    /// The target is sensed by every robot wherever it is (a beacon).
    #[serde(default = "sensing_range")]
    pub sensing_range: f64,
    /// s: every measurement a robot uses (robots and target) was taken this
    /// long ago, a whole number of control periods (default 0: onboard
    /// sensing; a motion-capture swarm fed by radio, as Crazyswarm, has
    /// 8–26 ms). The delay theory (`theory::delay`) is about this delay.
    #[serde(default)]
    pub sensing_latency: f64,
    /// The radio robots relay what they sense over (G_c); `None`: no radio.
    #[serde(default)]
    pub radio: Option<RadioFile>,
    /// What robots forward (default `None`: each uses only what it senses).
    #[serde(default)]
    pub relay: RelayFile,
    /// Which law runs on what each robot knows (default `Known`).
    #[serde(default)]
    pub law: KnowledgeLawFile,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RadioFile {
    /// m: robots closer than this can hear each other (G_c).
    #[serde(default = "radio_range")]
    pub range: f64,
    #[serde(default)]
    pub loss: LossFile,
    #[serde(default)]
    pub latency: LatencyFile,
    /// Hz: broadcasts per robot per second (a whole number of control
    /// periods apart).
    #[serde(default = "message_rate")]
    pub rate: f64,
    /// Seed of the loss and jitter draws.
    #[serde(default)]
    pub seed: u64,
}

/// Probability that one message on one link is lost.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum LossFile {
    /// The same p on every link.
    Bernoulli(f64),
    /// p0 at distance 0 rising linearly to p_at_range at the radio's range.
    Distance(f64, f64),
}

impl Default for LossFile {
    fn default() -> Self {
        Self::Bernoulli(0.0)
    }
}

/// One hop's latency: `fixed` + U(0, `jitter`) seconds.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LatencyFile {
    #[serde(default = "latency_fixed")]
    pub fixed: f64,
    #[serde(default = "latency_jitter")]
    pub jitter: f64,
}

fn latency_fixed() -> f64 {
    LATENCY_FIXED
}
fn latency_jitter() -> f64 {
    LATENCY_JITTER
}

impl Default for LatencyFile {
    fn default() -> Self {
        Self {
            fixed: LATENCY_FIXED,
            jitter: LATENCY_JITTER,
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum RelayFile {
    /// A robot knows only what it senses.
    #[default]
    None,
    /// The paper's §II scheme: every broadcast carries the sender's whole
    /// table (what it sensed and what it was told), so each hop adds its
    /// latency; entries older than `max_age` (s) are dropped.
    Flood {
        #[serde(default = "max_age")]
        max_age: f64,
    },
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum KnowledgeLawFile {
    /// Law (6) on the robot's known set: its own Kabsch over every robot
    /// it knows (stale entries as they are) and the target.
    #[default]
    Known,
    /// Neighbour-only: Kabsch and the formation terms over the directly
    /// sensed robots and the target only.
    Neighbours,
}
