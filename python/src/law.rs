//! A Python object as a [`ControlLaw`]: any object with a
//! `commands(obs) -> (N, 3) float64 array` method, called by the core at
//! every control update, with what the robots know as an [`Observation`].
//!
//! A law that raises, or returns anything but N finite float64 rows, must
//! not crash the interpreter or fly the robots on made-up commands: the
//! failure is kept, the update's commands are NaN, so the core ends the run
//! right there (outcome `non_finite`, before the dynamics use them), and the
//! binding raises `dronesim.ControlLawError` (its `__cause__` the law's own
//! exception) from the call that was stepping.

use crate::arrays;
use dronesim::{ControlLaw, Observation as CoreObservation};
use nalgebra::Vector3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};

pyo3::create_exception!(
    dronesim,
    ControlLawError,
    PyRuntimeError,
    "A Python control law raised or returned a bad array; the simulation has finished (outcome \
     non_finite) at that control update. `__cause__` is the law's own exception."
);

/// What the robots know at one control update, copied into fresh arrays
/// (valid after the call; nothing in it changes later).
///
/// Every robot's knowledge is in that robot's own frame. With the world's
/// `frames: Global` and no `comms` section every robot knows every robot and
/// the target, measured now, in the common (world) frame: `positions`,
/// `target`, `target_velocity` and `rotation` are given and `relative` and
/// `ages` are None. Otherwise — `frames: Local`, or any world with `comms`,
/// where each robot knows only what it senses or is relayed, possibly aged —
/// those four are None and `relative` and `ages` hold each robot's view
/// (NaN where a robot knows nothing of another).
#[pyclass(module = "dronesim", frozen, get_all)]
pub struct Observation {
    /// Simulated time of the update (s).
    t: f64,
    /// Number of robots (rows of commands to return).
    robot_count: usize,
    /// Desired offsets c_i from the target (m, the layout's frame), (N, 3).
    offsets: Py<PyArray2<f64>>,
    /// Scheduled gain K_i per robot (1/s), (N,): the law's `nominal_gain`
    /// unless collision avoidance modulates it.
    gains: Py<PyArray1<f64>>,
    /// Sidestep skew ω_i per robot in its own frame, (N, 3) (zero unless
    /// avoidance sidesteps): a gain law applies u ← u + ω_i × u.
    skews: Py<PyArray2<f64>>,
    /// Measured robot positions (m) in the common frame, (N, 3), with the
    /// world's sensing noise; None in local frames and with `comms`.
    positions: Option<Py<PyArray2<f64>>>,
    /// Measured target position (m), (3,); None without a target, in
    /// local frames and with `comms`.
    target: Option<Py<PyArray1<f64>>>,
    /// The target's broadcast velocity (m/s), (3,), when it broadcasts one
    /// (common frame only: None in local frames and with `comms`).
    target_velocity: Option<Py<PyArray1<f64>>>,
    /// R (5): the rotation that best maps the layout onto the measured
    /// snapshot, (3, 3), the one the built-in law uses; common frame only
    /// (None in local frames and with `comms`).
    rotation: Option<Py<PyArray2<f64>>>,
    /// The target relative to each robot, in its own frame, (N, 3); None
    /// without a target.
    target_from: Option<Py<PyArray2<f64>>>,
    /// relative[i, j] = q_j − q_i as robot i knows it, in its own frame,
    /// (N, N, 3); NaN where robot i knows nothing of robot j (`comms`);
    /// None in the common frame (use `positions`).
    relative: Option<Py<PyArray3<f64>>>,
    /// ages[i, j]: how old robot i's knowledge of robot j is (s; 0 =
    /// measured at this update), (N, N), given with `relative`: with `comms`
    /// the sensing latency for a sensed robot, more for a relayed one (the
    /// oldest measurement behind the relayed entry), NaN where robot i knows
    /// nothing of robot j; 0 everywhere without `comms`. None in the common
    /// frame, where every measurement is fresh (age 0).
    ages: Option<Py<PyArray2<f64>>>,
    /// target_ages[i]: how old robot i's measurement of the target is (s),
    /// (N,), given with `target_from` (with `comms` the sensing latency,
    /// else 0); None without a target.
    target_ages: Option<Py<PyArray1<f64>>>,
}

#[pymethods]
impl Observation {
    fn __repr__(&self) -> String {
        format!(
            "Observation(t={}, robots={}, common_frame={})",
            self.t,
            self.robot_count,
            self.positions.is_some()
        )
    }
}

impl Observation {
    fn new(py: Python<'_>, obs: &CoreObservation) -> Self {
        let n = obs.robot_count();
        let common = obs.common_frame();
        let gains: Vec<f64> = (0..n).map(|i| obs.gain(i)).collect();
        let skews: Vec<Vector3<f64>> = (0..n).map(|i| obs.skew(i)).collect();
        let target_from = obs.has_target().then(|| {
            let v: Vec<Vector3<f64>> = (0..n)
                .map(|i| obs.target_from(i).map_or(Vector3::repeat(f64::NAN), |s| s.vector))
                .collect();
            arrays::vectors(py, &v).unbind()
        });
        let target_ages = obs.has_target().then(|| {
            let a: Vec<f64> = (0..n).map(|i| obs.target_from(i).map_or(f64::NAN, |s| s.age)).collect();
            a.into_pyarray(py).unbind()
        });
        let (relative, ages) = if common.is_none() {
            let mut flat = Vec::with_capacity(n * n * 3);
            let mut ages = Vec::with_capacity(n * n);
            let mut view = Vec::with_capacity(n);
            for i in 0..n {
                if obs.view(i, &mut view) {
                    // A complete view: every entry measured now.
                    flat.extend(view.iter().flat_map(|v| [v.x, v.y, v.z]));
                    ages.extend(std::iter::repeat_n(0.0, n));
                } else {
                    for j in 0..n {
                        let seen = obs.relative(i, j);
                        let v = seen.map_or(Vector3::repeat(f64::NAN), |s| s.vector);
                        flat.extend([v.x, v.y, v.z]);
                        ages.push(seen.map_or(f64::NAN, |s| s.age));
                    }
                }
            }
            let relative = numpy::ndarray::Array3::from_shape_vec((n, n, 3), flat)
                .expect("n*n*3 values")
                .into_pyarray(py)
                .unbind();
            let ages = numpy::ndarray::Array2::from_shape_vec((n, n), ages)
                .expect("n*n values")
                .into_pyarray(py)
                .unbind();
            (Some(relative), Some(ages))
        } else {
            (None, None)
        };
        Self {
            t: obs.time(),
            robot_count: n,
            offsets: arrays::vectors(py, obs.offsets()).unbind(),
            gains: gains.into_pyarray(py).unbind(),
            skews: arrays::vectors(py, &skews).unbind(),
            positions: common.map(|c| arrays::vectors(py, c.robots).unbind()),
            target: common.and_then(|c| c.target).map(|p| arrays::vector(py, &p).unbind()),
            target_velocity: common
                .and_then(|c| c.target_velocity)
                .map(|v| arrays::vector(py, &v).unbind()),
            rotation: obs.formation_rotation().map(|r| arrays::matrix(py, r).unbind()),
            target_from,
            relative,
            ages,
            target_ages,
        }
    }
}

/// The first failure of a Python law, kept for the binding to raise.
pub type Failure = Arc<Mutex<Option<PyErr>>>;

/// A Python object flying the robots.
pub struct PyLaw {
    law: Py<PyAny>,
    name: String,
    gain: Option<f64>,
    failure: Failure,
}

impl PyLaw {
    /// Wraps `law`: it must have a callable `commands`; an optional
    /// `nominal_gain` (float, 1/s) exposes its gain to gain modulation, an
    /// optional `name` names it in reports and errors.
    pub fn new(law: &Bound<'_, PyAny>, failure: Failure) -> PyResult<Self> {
        let commands = law.getattr("commands").ok().filter(|c| c.is_callable());
        if commands.is_none() {
            return Err(crate::errors::bad_value(
                format!(
                    "a control law must have a method commands(obs) -> (N, 3) array; got a {}",
                    law.get_type().name()?
                ),
                "pass an object with def commands(self, obs): ... returning np.ndarray of shape (N, 3)",
            ));
        }
        let name = match law.getattr("name") {
            Ok(n) => n.extract::<String>().unwrap_or_else(|_| "python".into()),
            Err(_) => law.get_type().name()?.to_string(),
        };
        let gain = match law.getattr("nominal_gain") {
            Ok(g) if !g.is_none() => {
                let g: f64 = g.extract().map_err(|_| {
                    crate::errors::bad_value(
                        format!("control law `{name}`: nominal_gain must be a float (1/s)"),
                        "set nominal_gain = K, or leave it out (None) for a law without one",
                    )
                })?;
                if !(g.is_finite() && g > 0.0) {
                    return Err(crate::errors::bad_value(
                        format!("control law `{name}`: nominal_gain must be finite and > 0, got {g}"),
                        "the gain K of the law (1/s)",
                    ));
                }
                Some(g)
            }
            _ => None,
        };
        Ok(Self {
            law: law.clone().unbind(),
            name,
            gain,
            failure,
        })
    }

    fn call(&self, py: Python<'_>, obs: &CoreObservation, out: &mut [Vector3<f64>]) -> PyResult<()> {
        let observation = Bound::new(py, Observation::new(py, obs))?;
        let result = self.law.bind(py).call_method1("commands", (observation,))?;
        let commands = arrays::read_vectors(
            &result,
            out.len(),
            &format!("control law `{}`: the commands returned", self.name),
        )?;
        out.copy_from_slice(&commands);
        Ok(())
    }
}

impl ControlLaw for PyLaw {
    fn name(&self) -> &str {
        &self.name
    }

    fn commands(&mut self, obs: &CoreObservation, out: &mut [Vector3<f64>]) {
        let failed = Python::attach(|py| match self.call(py, obs, out) {
            Ok(()) => false,
            Err(e) => {
                let t = obs.time();
                let err = ControlLawError::new_err(format!(
                    "control law `{}` failed at t = {t} s: {e}; the simulation has finished (outcome non_finite)",
                    self.name
                ));
                err.set_cause(py, Some(e));
                let mut slot = self.failure.lock().unwrap_or_else(|p| p.into_inner());
                slot.get_or_insert(err);
                true
            }
        });
        if failed {
            out.fill(Vector3::repeat(f64::NAN));
        }
    }

    fn nominal_gain(&self) -> Option<f64> {
        self.gain
    }
}
