//! The simulation loop as one call: build a [`Simulation`], step it to
//! the end. The order of a tick is documented (and kept) in
//! `sim::simulation`. A run always ends with a value ([`RunResult`]'s
//! outcome), never a panic.

pub use super::result::RunResult;
pub use super::simulation::path_model;
use super::simulation::Simulation;
use crate::record::Recorder;
use crate::scenario::Scenario;

/// Runs a scenario to the end (or to its first failure), keeping every row.
pub fn run(scenario: &Scenario) -> RunResult {
    run_into(scenario, Recorder::keep_all())
}

/// Rows a run of `scenario` to its end records.
pub fn expected_rows(scenario: &Scenario) -> usize {
    let steps = scenario.step_count();
    steps / scenario.record_stride + 1 + usize::from(steps % scenario.record_stride != 0)
}

/// Runs a scenario, sending every recorded row to `recorder`.
pub fn run_into(scenario: &Scenario, recorder: Recorder) -> RunResult {
    let mut sim = Simulation::new(scenario).with_recorder(recorder);
    while sim.step() {}
    sim.finish_run()
}
