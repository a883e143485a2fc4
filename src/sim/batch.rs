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

    /// The counts the stepping calls return, per the docs: a member of N
    /// steps advances on its first N `Simulation::step` calls and finishes
    /// on call N + 1 (it records the final state without advancing), so
    /// after c calls it is running while c ≤ N. Two members of 10 and 20
    /// steps (dt = 1 ms, 0.01 s and 0.02 s), flown by external commands.
    #[test]
    fn the_batch_counts_are_the_members_still_running() {
        let of = |name: &str, duration: f64| {
            let src = format!(
                "(name: \"{name}\", duration: {duration}, dt: 0.001, formation: Octahedron(radius: 1.0),
                  target: Static((0.0, 0.0, 0.0)),
                  robots: Random(count: 6, seed: 3, center: (0.0, 0.0, 0.0), half_extent: (2.0, 2.0, 2.0)))"
            );
            let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
            Scenario::from_source(&root.join("batch.ron"), &src).expect("valid test world")
        };
        let (short, long) = (of("short", 0.01), of("long", 0.02));
        assert_eq!((short.step_count(), long.step_count()), (10, 20));
        let running_after = |c: usize| [10usize, 20].iter().filter(|&&n| c <= n).count();
        let make = || {
            Batch::new(vec![
                Simulation::external(&short).unwrap(),
                Simulation::external(&long).unwrap(),
            ])
        };
        assert!(Batch::new(Vec::new()).is_empty());
        let mut b = make();
        assert!(!b.is_empty());
        assert_eq!((b.len(), b.running()), (2, 2));
        for c in 1..=25 {
            assert_eq!(b.step(), running_after(c), "after {c} steps");
            assert_eq!(b.running(), running_after(c));
        }
        assert_eq!(b.sims()[0].steps_taken(), 10);
        assert_eq!(b.sims()[1].steps_taken(), 20);
        // `steps(k)`: k calls at once.
        let mut b = make();
        assert_eq!(b.steps(4), 2);
        assert_eq!(b.sims()[0].steps_taken(), 4);
        assert_eq!(b.steps(7), 1);
        assert_eq!(b.steps(9), 1);
        assert_eq!(b.steps(1), 0, "call 21: the 20-step member has finished");
        assert_eq!(b.steps(1), 0);
        assert_eq!(b.sims()[1].steps_taken(), 20);
        // Control updates every step here (no control period): the same
        // counts as `step`.
        let mut b = make();
        for c in 1..=22 {
            assert_eq!(b.step_control(), running_after(c), "after {c} control steps");
        }
        // Commands reach the member named, through both doors; a wrong
        // count is refused.
        let mut b = make();
        assert!(b.set_commands(0, &[Vector3::x(); 5]).is_err());
        b.set_commands(0, &[Vector3::x(); 6]).unwrap();
        b.sims_mut()[1]
            .set_commands(&[Vector3::new(0.0, -2.0, 0.0); 6])
            .unwrap();
        let (p0, p1) = (b.sims()[0].positions(), b.sims()[1].positions());
        b.steps(100);
        let reports = b.finish();
        assert_eq!(reports.len(), 2);
        assert_eq!((reports[0].summary.steps, reports[1].summary.steps), (10, 20));
        let (q0, q1) = (&reports[0].trajectory.rows, &reports[1].trajectory.rows);
        let (last0, last1) = (q0.last().unwrap(), q1.last().unwrap());
        // 1 m/s along x for 0.01 s, 2 m/s along −y for 0.02 s.
        assert!((last0.robots[0] - p0[0] - Vector3::new(0.01, 0.0, 0.0)).norm() < 1e-12);
        assert!((last1.robots[3] - p1[3] - Vector3::new(0.0, -0.04, 0.0)).norm() < 1e-12);
    }
}
