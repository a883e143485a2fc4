//! Helpers shared by the integration tests.

use dronesim::report::summary::RunReport;
use dronesim::scenario::Scenario;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scenario from inline RON (located as `inline.ron` in the repo root).
pub fn scenario(src: &str) -> Scenario {
    Scenario::from_source(&repo().join("inline.ron"), src).unwrap_or_else(|e| panic!("{e}"))
}

pub fn world(name: &str) -> Scenario {
    Scenario::from_file(&repo().join("worlds").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

pub fn simulate(s: &Scenario) -> RunReport {
    dronesim::simulate(s)
}

pub fn load_error(src: &str) -> String {
    match Scenario::from_source(Path::new("bad.ron"), src) {
        Ok(_) => panic!("expected this world to be rejected:\n{src}"),
        Err(e) => e.to_string(),
    }
}

/// All agents' positions of a row: robots, then the target if any.
pub fn agents(row: &dronesim::record::Row) -> Vec<Vector3<f64>> {
    let mut q = row.robots.clone();
    q.extend(row.target);
    q
}

/// The desired layout c of all agents (target at the origin).
pub fn layout(s: &Scenario) -> Vec<Vector3<f64>> {
    let mut c = s.offsets.clone();
    if s.target.exists() {
        c.push(Vector3::zeros());
    }
    c
}

pub fn fmt3(v: Vector3<f64>) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

/// A world with `n` random robots, a random zero-sum formation and a
/// static target, drawn from `seed`.
pub fn random_world(seed: u64, frames: &str, extra_controller: &str, target: &str) -> Scenario {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(3..9);
    let mut offsets: Vec<Vector3<f64>> = (0..n)
        .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.5..1.5)))
        .collect();
    let mean = offsets.iter().sum::<Vector3<f64>>() / n as f64;
    offsets.iter_mut().for_each(|o| *o -= mean);
    let list = offsets.iter().map(|o| fmt3(*o)).collect::<Vec<_>>().join(", ");
    scenario(&format!(
        "(name: \"random{seed}\", duration: 4.0, dt: 0.001,
          controller: (gain: 1.3, frames: {frames} {extra_controller}),
          formation: Offsets([{list}]),
          target: {target},
          robots: Random(count: {n}, seed: {seed}, center: (1.0, -2.0, 0.5), half_extent: (3.0, 2.0, 2.5)),
          record: (every: 0.01))"
    ))
}
