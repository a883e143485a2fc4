//! Batch scaling (issue 30): world-steps per second for M = 1 … 1024
//! simulations stepped together (`dronesim::Batch`, rayon over the cores)
//! against the same M stepped one after another on one thread, for
//! six-drone worlds (octahedron, rigid Crazyflies, random start) and
//! one-drone worlds (a rigid Crazyflie holding its start under law (23)
//! with no target: the vehicle model and rapier at hover): crazyflow's
//! "N worlds × 1 drone" layout. dt = 1 ms, control at 100 Hz; 20 steps of
//! warm-up, then 200 timed physics steps of every world (construction not
//! timed). Plain timing (`harness = false`), one line per (layout, M), in
//! world-steps per wall second and per CPU second of the process (the
//! latter is what a loaded machine still measures):
//!
//!   cargo bench --bench batch               # M = 1 4 16 64 256 1024
//!   BATCH_M="1 1024" cargo bench --bench batch
use dronesim::{Batch, Scenario, Simulation};
use std::path::Path;
use std::time::Instant;

const WARM: usize = 20;

/// CPU seconds used by this process so far (all threads): on a shared
/// machine the wall clock also counts time spent waiting for a core.
fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}
const STEPS: usize = 200;

fn world(drones: usize, seed: usize) -> Scenario {
    let (formation, robots) = if drones == 6 {
        (
            "Octahedron(radius: 1.0)".to_string(),
            format!("Random(count: 6, seed: {seed}, center: (0.0, 0.0, 0.0), half_extent: (2.0, 2.0, 2.0))"),
        )
    } else {
        (
            "Offsets([(0.0, 0.0, 0.0)])".to_string(),
            format!("Positions([({}.0, 0.5, 1.0)])", seed % 7),
        )
    };
    let target = if drones == 6 { "Static((0.0, 0.0, 0.0))" } else { "None" };
    let src = format!(
        "(name: \"batch{drones}_{seed}\", duration: 100.0, dt: 0.001,
          dynamics: Rigid(vehicle: \"vehicles/crazyflie.ron\"),
          formation: {formation}, target: {target}, robots: {robots})"
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Scenario::from_source(&root.join("batch.ron"), &src).expect("bench world is valid")
}

fn main() {
    let sizes: Vec<usize> = std::env::var("BATCH_M")
        .unwrap_or_else(|_| "1 4 16 64 256 1024".into())
        .split_whitespace()
        .map(|m| m.parse().expect("BATCH_M: sizes"))
        .collect();
    println!("threads: {}", rayon::current_num_threads());
    for drones in [6usize, 1] {
        for &m in &sizes {
            let worlds: Vec<Scenario> = (0..m).map(|i| world(drones, i + 1)).collect();
            let mut batch = Batch::from_scenarios(&worlds);
            batch.steps(WARM);
            let (t, c) = (Instant::now(), cpu_seconds());
            batch.steps(STEPS);
            let (par, par_cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
            let mut serial: Vec<Simulation> = worlds.iter().map(Simulation::new).collect();
            for s in &mut serial {
                for _ in 0..WARM {
                    s.step();
                }
            }
            let (t, c) = (Instant::now(), cpu_seconds());
            for s in &mut serial {
                for _ in 0..STEPS {
                    s.step();
                }
            }
            let (ser, ser_cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
            // The slowest and fastest member alone (serially, 200 steps).
            let mut each: Vec<f64> = serial
                .iter_mut()
                .map(|s| {
                    let t = Instant::now();
                    for _ in 0..STEPS {
                        s.step();
                    }
                    t.elapsed().as_secs_f64() / STEPS as f64 * 1e6
                })
                .collect();
            each.sort_by(f64::total_cmp);
            let ws = (m * STEPS) as f64;
            println!(
                "{drones}-drone worlds, M = {m:4}: batch {:8.0} world-steps/s wall, {:8.0} per CPU-s; serial {:8.0} wall, {:8.0} per CPU-s; batch/serial wall {:.2}; one world alone: {:.1}–{:.1} µs/step (wall)",
                ws / par,
                ws / par_cpu,
                ws / ser,
                ws / ser_cpu,
                ser / par,
                each[0],
                each[each.len() - 1]
            );
        }
    }
}
