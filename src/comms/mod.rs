//! What each robot can know (issue 28): the sensing and radio disk graphs
//! G_s and G_c, seeded packet loss, per-hop latency, the paper's §II flood
//! relay, and per robot the freshest relative position of every other
//! robot with its age. Models and defaults in docs/communication.md.

pub mod graph;
pub mod knowledge;
pub mod law;
pub mod params;
pub mod run;
pub mod stats;
