//! dronesim: a physics-backed multi-drone simulator for 3D multirobot target
//! enclosing (Aranda, López-Nicolás, Sagüés & Zavlanos).
//!
//! Data flows world file → [`config`] (serde mirror) → validated
//! [`scenario::Scenario`] → [`control`] (with [`avoidance`]) → dynamics
//! ([`sim`]: integrator, or rapier through [`physics`]) → [`record`],
//! [`metrics`] and [`contacts`] → [`checks`] → [`report`] (summary, files)
//! → [`cli`]. Imports point the same way: each layer uses only those
//! before it.
//!
//! **The API** (docs/api.md): [`Scenario`] (a validated world), [`Simulation`]
//! (step it, read it, fly it with your own [`ControlLaw`] or your own
//! commands), [`Observation`] (what a robot may know), [`RunReport`] (what a
//! run measured) and [`Error`]. The other modules are the simulator's
//! internals: public so the binary, benches and tests can reach them, but
//! not covered by the API contract.
#![warn(missing_docs)]

#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod aero;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod agent;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod avoidance;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod bench;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod checks;
#[cfg(feature = "cli")]
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod cli;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod comms;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod config;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod contacts;
pub mod control;
pub mod error;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod fingerprint;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod formation;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod geometry;
pub mod golden;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod metrics;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod physics;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod record;
pub mod report;
pub mod scenario;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod sensing;
pub mod sim;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod target;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod theory;
#[allow(missing_docs)] // internals (pub for the binary, benches and tests)
pub mod vehicle;

pub use control::law::{ControlLaw, Observation, Seen};
pub use error::{Error, InputError};
pub use report::summary::RunReport;
pub use scenario::Scenario;
pub use sim::batch::Batch;
pub use sim::simulation::Simulation;

/// Runs a scenario, checks its expectations and assembles the report,
/// keeping every recorded row in memory.
pub fn simulate(scenario: &scenario::Scenario) -> report::summary::RunReport {
    simulate_into(scenario, record::Recorder::keep_all())
}

/// The same with the rows sent to `recorder` (what `dronesim WORLD.ron`
/// does: rows stream to `trajectory.csv`).
pub fn simulate_into(scenario: &scenario::Scenario, recorder: record::Recorder) -> report::summary::RunReport {
    report_run(scenario, sim::run::run_into(scenario, recorder))
}

/// Checks a finished run's expectations and assembles its report.
fn report_run(scenario: &scenario::Scenario, run: sim::run::RunResult) -> report::summary::RunReport {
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

impl Simulation {
    /// Runs the rest of the run (external commands held, the law still
    /// called) and returns its report: what [`simulate`] returns for this
    /// world when nothing was changed on the way.
    pub fn finish(self) -> RunReport {
        let scenario = self.scenario().clone();
        report_run(&scenario, self.finish_run())
    }
}
