//! A formation law dronesim does not ship, written against the public API
//! only, flown through the same rigid physics, CBF safety filter, metrics
//! and golden check as the built-in laws.
//!
//! The law: consensus with each edge's pull saturated at `limit` m/s,
//! u_i = Σ_j sat(K((q_j − q_i) − (c_j − c_i))) + sat(K(q_N − q_i + c_i)),
//! so a far robot is pulled by every neighbour at bounded speed.
//!
//!     cargo run --release --example own_law            # run + golden check (exit 1 on a difference)
//!     cargo run --release --example own_law -- --bless # rewrite the reference

use dronesim::golden::compare::Tolerance;
use dronesim::golden::report::{bless_report, check_report};
use dronesim::{ControlLaw, Observation, Scenario, Simulation};
use nalgebra::Vector3;
use std::path::Path;
use std::process::ExitCode;

struct SaturatedConsensus {
    gain: f64,
    limit: f64,
}

fn sat(v: Vector3<f64>, limit: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > limit {
        v * (limit / n)
    } else {
        v
    }
}

impl ControlLaw for SaturatedConsensus {
    fn name(&self) -> &str {
        "saturated_consensus"
    }

    fn commands(&mut self, obs: &Observation, out: &mut [Vector3<f64>]) {
        let c = obs.offsets();
        for (i, u) in out.iter_mut().enumerate() {
            *u = Vector3::zeros();
            for j in 0..obs.robot_count() {
                // q_j − q_i in robot i's frame (None if robot i does not know j).
                if let Some(q) = obs.relative(i, j) {
                    *u += sat(self.gain * (q.vector - (c[j] - c[i])), self.limit);
                }
            }
            if let Some(t) = obs.target_from(i) {
                *u += sat(self.gain * (t.vector + c[i]), self.limit);
            }
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.code())
        }
    }
}

fn run() -> Result<ExitCode, dronesim::Error> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = Scenario::from_file(&root.join("worlds/laws/own_law_rigid.ron"))?;
    let law = SaturatedConsensus { gain: 1.0, limit: 0.5 };
    let mut sim = Simulation::with_law(&scenario, Box::new(law))?;
    while sim.step_control() {} // read sim.positions(), sim.commands() ... here
    let report = sim.finish();
    let s = &report.summary;
    println!(
        "{}: {} ({} dynamics), gamma {:.4e} -> {:.4e}, min separation {:?} m, CBF-filtered robot-updates {}",
        s.name,
        s.outcome,
        s.dynamics,
        s.gamma_initial,
        s.gamma_final,
        s.min_inter_robot_distance,
        s.avoidance.as_ref().map_or(0, |a| a.filtered_robot_updates),
    );
    let golden = root.join("examples/golden");
    if std::env::args().any(|a| a == "--bless") {
        bless_report(&report, &golden, &s.name)?;
        println!("blessed {}", golden.display());
        return Ok(ExitCode::SUCCESS);
    }
    match check_report(&report, &golden, &s.name, &Tolerance::default_for(s.dynamics))? {
        None => {
            println!("golden check: matches {}", golden.display());
            Ok(ExitCode::SUCCESS)
        }
        Some(diff) => {
            println!("golden check: differs: {diff}");
            Ok(ExitCode::FAILURE)
        }
    }
}
