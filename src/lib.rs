//! dronesim: a physics-backed multi-drone simulator for 3D multirobot target
//! enclosing (Aranda, López-Nicolás, Sagüés & Zavlanos).
//!
//! Data flows world file → [`config`] (serde mirror) → validated
//! [`scenario::Scenario`] → [`control`] (with [`avoidance`]) → dynamics
//! ([`sim`]: integrator, or rapier through [`physics`]) → [`record`],
//! [`metrics`] and [`contacts`] → [`checks`] → [`report`] (summary, files)
//! → [`cli`]. Imports point the same way: each layer uses only those
//! before it.

pub mod aero;
pub mod agent;
pub mod avoidance;
pub mod bench;
pub mod checks;
pub mod cli;
pub mod config;
pub mod contacts;
pub mod control;
pub mod error;
pub mod fingerprint;
pub mod formation;
pub mod geometry;
pub mod golden;
pub mod metrics;
pub mod physics;
pub mod record;
pub mod report;
pub mod scenario;
pub mod sensing;
pub mod sim;
pub mod target;
pub mod theory;
pub mod vehicle;

/// Runs a scenario, checks its expectations and assembles the report,
/// keeping every recorded row in memory.
pub fn simulate(scenario: &scenario::Scenario) -> report::summary::RunReport {
    simulate_into(scenario, record::Recorder::keep_all())
}

/// The same with the rows sent to `recorder` (what `dronesim WORLD.ron`
/// does: rows stream to `trajectory.csv`).
pub fn simulate_into(scenario: &scenario::Scenario, recorder: record::Recorder) -> report::summary::RunReport {
    let run = sim::run::run_into(scenario, recorder);
    let verdicts = checks::evaluate(
        &scenario.expect,
        &checks::Observed {
            metrics: &run.metrics,
            contacts: run.contacts.as_ref(),
            simulated_time: run.simulated_time,
            diverged: match run.outcome {
                sim::outcome::Outcome::NonFinite { t, .. } => {
                    Some(format!("ended non_finite at t = {} s", error::num(t)))
                }
                _ => None,
            },
        },
    );
    report::summary::assemble(scenario, run, verdicts)
}
