//! Many simulations stepped together (issue 30): M worlds (the same or
//! different, any seeds) advanced from one call, spread over rayon's
//! threads. Each [`Simulation`] owns its whole state (its rapier world
//! included), so stepping them side by side cannot couple them: every
//! member is bit for bit the run it would be alone (test
//! `batch_members_are_their_runs_alone`). This is the layout of policy
//! training (N worlds × a few drones) and of the Python binding's vector
//! environment.

use rayon::prelude::*;

use super::simulation::Simulation;
use crate::error::InputError;
use crate::report::summary::RunReport;
use crate::scenario::Scenario;
use nalgebra::Vector3;

/// M simulations stepped together.
pub struct Batch {
    sims: Vec<Simulation>,
}

impl Batch {
    /// A batch of the given simulations (any mix of laws and modes).
    pub fn new(sims: Vec<Simulation>) -> Self {
        Self { sims }
    }

    /// One simulation per scenario, each with its world's own law.
    pub fn from_scenarios(scenarios: &[Scenario]) -> Self {
        Self::new(scenarios.par_iter().map(Simulation::new).collect())
    }

    /// Number of simulations M.
    pub fn len(&self) -> usize {
        self.sims.len()
    }

    /// Whether the batch has no members.
    pub fn is_empty(&self) -> bool {
        self.sims.is_empty()
    }

    /// The members, in the order given.
    pub fn sims(&self) -> &[Simulation] {
        &self.sims
    }

    /// The members, e.g. to read states or set commands between steps.
    pub fn sims_mut(&mut self) -> &mut [Simulation] {
        &mut self.sims
    }

    /// How many members have not finished.
    pub fn running(&self) -> usize {
        self.sims.iter().filter(|s| !s.is_finished()).count()
    }

    /// One physics step of every unfinished member ([`Simulation::step`]),
    /// in parallel; returns how many are still running.
    pub fn step(&mut self) -> usize {
        self.sims
            .par_iter_mut()
            .map(|s| usize::from(!s.is_finished() && s.step()))
            .sum()
    }

    /// [`Simulation::step_control`] on every unfinished member, in
    /// parallel: each advances to its own next control tick. Returns how
    /// many are still running.
    pub fn step_control(&mut self) -> usize {
        self.sims
            .par_iter_mut()
            .map(|s| usize::from(!s.is_finished() && s.step_control()))
            .sum()
    }

    /// `k` physics steps of every member (fewer for members that finish);
    /// one parallel section for all of them, so threads are woken once.
    pub fn steps(&mut self, k: usize) -> usize {
        self.sims
            .par_iter_mut()
            .map(|s| {
                for _ in 0..k {
                    if s.is_finished() || !s.step() {
                        break;
                    }
                }
                usize::from(!s.is_finished())
            })
            .sum()
    }

    /// Velocity commands of member `i` (external mode, see
    /// [`Simulation::set_commands`]).
    pub fn set_commands(&mut self, i: usize, commands: &[Vector3<f64>]) -> Result<(), InputError> {
        self.sims[i].set_commands(commands)
    }

    /// Runs every member to its end and returns their reports, in order.
    pub fn finish(self) -> Vec<RunReport> {
        self.sims.into_par_iter().map(Simulation::finish).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(name: &str, seed: u64, dynamics: &str, count: usize) -> Scenario {
        let src = format!(
            "(name: \"{name}\", duration: 0.3, dt: 0.001, {dynamics}
              formation: Octahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
              robots: Random(count: {count}, seed: {seed}, center: (0.0, 0.0, 0.0), half_extent: (2.0, 2.0, 2.0)))"
        );
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        Scenario::from_source(&root.join("batch.ron"), &src).expect("valid test world")
    }

    /// Members of a batch are bit for bit their runs alone: five different
    /// worlds (rigid with contacts from close random starts, integrator,
    /// different seeds) stepped together in a mix of `step`, `steps` and
    /// `step_control`, then finished, against each run alone with
    /// `simulate`. Positions are compared to the bit at every control tick
    /// and the reports (every field, floats in round-trip form) as text. Sharing one rapier world or
    /// one scratch buffer between members would fail.
    #[test]
    fn batch_members_are_their_runs_alone() {
        let rigid = "dynamics: Rigid(vehicle: \"vehicles/crazyflie.ron\"),";
        let worlds = vec![
            world("a", 1, rigid, 6),
            world("b", 2, rigid, 6),
            world("c", 3, "", 6),
            world("d", 1, rigid, 6),
            world("e", 4, rigid, 6),
        ];
        let mut alone: Vec<Simulation> = worlds.iter().map(Simulation::new).collect();
        let mut batch = Batch::from_scenarios(&worlds);
        assert_eq!(batch.len(), 5);
        batch.steps(7);
        for s in &mut alone {
            for _ in 0..7 {
                s.step();
            }
        }
        let bits = |s: &Simulation| -> Vec<[u64; 3]> {
            s.positions()
                .iter()
                .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
                .collect()
        };
        while batch.step_control() > 0 {
            for s in &mut alone {
                s.step_control();
            }
            for (b, a) in batch.sims().iter().zip(&alone) {
                assert_eq!(bits(b), bits(a), "{} at t = {}", b.scenario().name, b.time());
            }
            batch.step();
            for s in &mut alone {
                s.step();
            }
        }
        assert_eq!(batch.running(), 0);
        let together = batch.finish();
        for (r, w) in together.iter().zip(&worlds) {
            // Debug prints every float in its shortest round-trip form.
            let text = |r: &RunReport| format!("{r:?}");
            assert_eq!(text(r), text(&crate::simulate(w)), "{}", w.name);
        }
    }
}
