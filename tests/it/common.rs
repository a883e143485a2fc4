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
pub fn agents(row: &dronesim::internals::record::Row) -> Vec<Vector3<f64>> {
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

/// Waits for `child` at most `secs` seconds, collecting its output; a child
/// still running then is killed and the test fails (a hang is a bug, not a
/// stuck CI job).
pub fn wait_timed(mut child: std::process::Child, secs: u64, what: &str) -> std::process::Output {
    use std::io::Read;
    let pipe = |p: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            if let Some(mut p) = p {
                let _ = p.read_to_end(&mut v);
            }
            v
        })
    };
    let out = pipe(child.stdout.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let err = pipe(child.stderr.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for dronesim") {
            break s;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {secs} s (killed)");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    std::process::Output {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// The binary the CLI tests run: this build's, or `DRONESIM_TEST_BIN` (to
/// show a new test fails on an older binary).
pub fn dronesim_bin() -> std::ffi::OsString {
    std::env::var_os("DRONESIM_TEST_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_dronesim").into())
}

/// `dronesim ARGS` in `dir`, killed (and the test failed) after `secs` s.
pub fn dronesim_timed(dir: &Path, args: &[&str], secs: u64) -> std::process::Output {
    let child = std::process::Command::new(dronesim_bin())
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn dronesim");
    wait_timed(child, secs, &format!("dronesim {}", args.join(" ")))
}

/// Runs `cmd` to the end like `Command::output`, with stdin closed, killed
/// (and the test failed with `what`) after `secs` s.
pub fn output_timed(cmd: &mut std::process::Command, secs: u64, what: &str) -> std::process::Output {
    let child = cmd
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    wait_timed(child, secs, what)
}

/// The longest any test's `dronesim` run may take before it counts as a hang.
pub const RUN_TIMEOUT_S: u64 = 300;

/// `dronesim ARGS` in the repository, with `env` set (the CLI tests' and
/// the first-five tests' runner), killed after [`RUN_TIMEOUT_S`].
pub fn dronesim_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = std::process::Command::new(dronesim_bin());
    c.args(args).current_dir(repo());
    for (k, v) in env {
        c.env(k, v);
    }
    output_timed(&mut c, RUN_TIMEOUT_S, &format!("dronesim {}", args.join(" ")))
}

/// `dronesim ARGS` in the repository (see [`dronesim_env`]).
pub fn dronesim(args: &[&str]) -> std::process::Output {
    dronesim_env(args, &[])
}

pub fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A valid six-robot octahedron world (law (6), static target, 1,000 steps):
/// the base the input tests perturb one field at a time.
pub const GOOD: &str = r#"(
    name: "ok",
    duration: 1.0,
    dt: 0.001,
    formation: Octahedron(radius: 1.0),
    target: Static((2.0, 1.0, 0.0)),
    robots: Positions([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 1.0, 0.0), (1.0, 0.0, 1.0)]),
)"#;
