//! dronesim: a physics-backed multi-drone simulator for 3D multirobot target
//! enclosing (Aranda, López-Nicolás, Sagüés & Zavlanos).
//!
//! Data flows world file → [`config`] (serde mirror) → validated
//! [`scenario::Scenario`] → [`control`] → dynamics ([`sim`]: integrator or
//! rapier) → [`record`] and [`metrics`] → [`output`] files.

pub mod avoidance;
pub mod bench;
pub mod cli;
pub mod config;
pub mod control;
pub mod error;
pub mod expect;
pub mod figures;
pub mod formation;
pub mod geometry;
pub mod metrics;
pub mod output;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod target;
pub mod vehicle;

/// Runs a scenario and checks its expectations: what `dronesim WORLD.ron`
/// does before writing the outputs.
pub fn simulate(scenario: &scenario::Scenario) -> sim::run::RunResult {
    let mut result = sim::run::run(scenario);
    result.summary.expectations = expect::evaluate(&scenario.expect, &result);
    result
}
