//! Suite files (`benches/suites/*.ron`): their serde mirror and the
//! validated [`Suite`]. The format is documented in `docs/avoidance.md`.

use crate::avoidance::modulate::Strategy;
use crate::config::world::{AvoidanceFile, FormationFile, Vec3File};
use crate::error::{locate_field, parse_ron, InputError};
use crate::formation::Shape;
use crate::scenario::validate_avoidance;
use crate::vehicle::params::{load_vehicle, VehicleParams};
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    pub name: String,
    /// Default master seed (`--seed` overrides).
    #[serde(default)]
    pub seed: u64,
    /// Default trials per (family, dynamics, strategy) cell (`--trials` overrides).
    pub trials: usize,
    pub families: Vec<FamilyFile>,
    pub dynamics: Vec<DynamicsEntryFile>,
    pub strategies: Vec<StrategyFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyFile {
    pub name: String,
    pub formation: FormationFile,
    /// Robot count, needed only for `Line`.
    #[serde(default)]
    pub count: Option<usize>,
    pub start: StartFile,
    #[serde(default)]
    pub target: BenchTargetFile,
    /// 1/s (default 1.0).
    #[serde(default = "default_gain")]
    pub gain: f64,
    /// m (default 0.05).
    #[serde(default = "default_target_radius")]
    pub target_radius: f64,
}

fn default_gain() -> f64 {
    1.0
}

fn default_target_radius() -> f64 {
    0.05
}

fn default_min_distance() -> f64 {
    0.5
}

/// How a trial's starts are drawn (target at the origin at t = 0).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum StartFile {
    /// Uniform in the box ±half_extent around the target, redrawn until
    /// every pair of agents (target included) is `min_distance` apart.
    Box {
        half_extent: Vec3File,
        #[serde(default = "default_min_distance")]
        min_distance: f64,
    },
    /// Uniform on the plane z = 0 through the target, in ±half_extent.
    Plane {
        half_extent: [f64; 2],
        #[serde(default = "default_min_distance")]
        min_distance: f64,
    },
    /// Every robot at its own offset, except `pairs` random disjoint pairs
    /// that start at each other's offsets: q_ij(0) = −c_ij, the antipode of
    /// the desired relative vector, so with R₀ = I they cross head-on.
    /// Gaussian `jitter` (m, per axis) on every start.
    Swap {
        #[serde(default = "default_pairs")]
        pairs: usize,
        #[serde(default)]
        jitter: f64,
    },
}

fn default_pairs() -> usize {
    1
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BenchTargetFile {
    #[default]
    Static,
    /// Constant velocity (m/s) from the origin; `feedforward` adds it to the
    /// robots' commands (a friendly target that broadcasts it).
    Moving {
        velocity: Vec3File,
        #[serde(default)]
        feedforward: bool,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DynamicsEntryFile {
    Integrator {
        /// m
        robot_radius: f64,
        /// s
        dt: f64,
        /// Hz (a whole number of steps per update)
        control_rate: f64,
        /// s
        duration: f64,
        /// Overrides the suite's trials for this dynamics.
        #[serde(default)]
        trials: Option<usize>,
    },
    Rigid {
        /// Vehicle file, relative to the suite file.
        vehicle: String,
        dt: f64,
        control_rate: f64,
        duration: f64,
        #[serde(default)]
        trials: Option<usize>,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategyFile {
    /// Row label (letters, digits, '_' or '-').
    pub label: String,
    pub avoidance: AvoidanceFile,
}

/// Where trials start from.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Box {
        half_extent: Vector3<f64>,
        min_distance: f64,
    },
    Plane {
        half_extent: [f64; 2],
        min_distance: f64,
    },
    Swap {
        pairs: usize,
        jitter: f64,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    pub name: String,
    pub offsets: Vec<Vector3<f64>>,
    pub start: Start,
    /// Target velocity (m/s) and feed-forward; `None` = static.
    pub target_velocity: Option<(Vector3<f64>, bool)>,
    pub gain: f64,
    pub target_radius: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum DynamicsKind {
    Integrator {
        robot_radius: f64,
    },
    Rigid {
        vehicle: Box<VehicleParams>,
        vehicle_path: PathBuf,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsEntry {
    pub label: &'static str,
    pub kind: DynamicsKind,
    pub dt: f64,
    /// Physics steps per control update.
    pub control_stride: usize,
    pub duration: f64,
    pub trials: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct StrategyEntry {
    pub label: String,
    pub strategy: Strategy,
}

/// A validated suite.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    pub name: String,
    pub seed: u64,
    pub trials: usize,
    pub families: Vec<Family>,
    pub dynamics: Vec<DynamicsEntry>,
    pub strategies: Vec<StrategyEntry>,
    /// FNV-1a of the suite file's text: shard outputs must agree on it.
    pub source_hash: u64,
}

impl Suite {
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let source = std::fs::read_to_string(path).map_err(|e| InputError::unreadable(path, &e))?;
        Self::from_source(path, &source)
    }

    pub fn from_source(path: &Path, source: &str) -> Result<Self, InputError> {
        let f: SuiteFile = parse_ron(path, source)?;
        let err = |field: &[&str], msg: String, hint: &str| {
            InputError::new(msg).at(locate_field(path, source, field)).hint(hint)
        };
        let plain_name =
            |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !plain_name(&f.name) {
            return Err(err(
                &["name"],
                format!("suite `name` {:?} is not a plain name", f.name),
                "use letters, digits, '-' or '_'",
            ));
        }
        if f.trials == 0 {
            return Err(err(&["trials"], "`trials` must be ≥ 1".into(), "set trials per cell"));
        }
        for (what, empty) in [
            ("families", f.families.is_empty()),
            ("dynamics", f.dynamics.is_empty()),
            ("strategies", f.strategies.is_empty()),
        ] {
            if empty {
                return Err(err(&[what], format!("`{what}` is empty"), "list at least one"));
            }
        }
        let positive = |field: &[&str], name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(err(
                    field,
                    format!("`{name}` must be a finite number > 0, got {v}"),
                    "set a positive value",
                ))
            }
        };
        let mut families = Vec::new();
        for fam in &f.families {
            if !plain_name(&fam.name) || families.iter().any(|x: &Family| x.name == fam.name) {
                return Err(err(
                    &["families", "name"],
                    format!("family name {:?} is not a plain, unique name", fam.name),
                    "use letters, digits, '-' or '_', once each",
                ));
            }
            let shape = match &fam.formation {
                FormationFile::Octahedron { radius } => Shape::Octahedron { radius: *radius },
                FormationFile::Cube { edge } => Shape::Cube { edge: *edge },
                FormationFile::Line { length } => Shape::Line {
                    length: *length,
                    count: fam.count.ok_or_else(|| {
                        err(
                            &["families", "formation"],
                            format!("family {}: `Line` needs `count`", fam.name),
                            "add count: N",
                        )
                    })?,
                },
                FormationFile::Tetrahedron { radius } => Shape::Tetrahedron { radius: *radius },
                FormationFile::Icosahedron { radius } => Shape::Icosahedron { radius: *radius },
                FormationFile::Ring { radius, count } => Shape::Ring {
                    radius: *radius,
                    count: *count,
                },
                FormationFile::Offsets(v) => Shape::Offsets(v.iter().map(|o| Vector3::from(*o)).collect()),
            };
            let offsets = shape.offsets();
            let sum: Vector3<f64> = offsets.iter().sum();
            if offsets.len() < 2
                || !offsets.iter().all(|o| o.iter().all(|x| x.is_finite()))
                || sum.norm() > 1e-9 * offsets.iter().map(|o| o.norm()).fold(1.0, f64::max)
            {
                return Err(err(
                    &["families", "formation"],
                    format!(
                        "family {}: the formation needs ≥ 2 finite offsets summing to zero",
                        fam.name
                    ),
                    "centre the offsets on the target",
                ));
            }
            let start = match &fam.start {
                StartFile::Box {
                    half_extent,
                    min_distance,
                } => Start::Box {
                    half_extent: Vector3::from(*half_extent),
                    min_distance: *min_distance,
                },
                StartFile::Plane {
                    half_extent,
                    min_distance,
                } => Start::Plane {
                    half_extent: *half_extent,
                    min_distance: *min_distance,
                },
                StartFile::Swap { pairs, jitter } => {
                    if 2 * pairs > offsets.len() || !(jitter.is_finite() && *jitter >= 0.0) {
                        return Err(err(
                            &["families", "start"],
                            format!(
                                "family {}: Swap needs 2·pairs ≤ robots and a finite jitter ≥ 0",
                                fam.name
                            ),
                            "lower pairs",
                        ));
                    }
                    Start::Swap {
                        pairs: *pairs,
                        jitter: *jitter,
                    }
                }
            };
            let area = match &start {
                Start::Box {
                    half_extent: h,
                    min_distance: d,
                } => Some(("Box", h.iter().all(|x| x.is_finite() && *x > 0.0), *d)),
                Start::Plane {
                    half_extent: h,
                    min_distance: d,
                } => Some(("Plane", h.iter().all(|x| x.is_finite() && *x > 0.0), *d)),
                _ => None,
            };
            if let Some((kind, extent_ok, d)) = area {
                if !(extent_ok && d.is_finite() && d >= 0.0) {
                    return Err(err(
                        &["families", "start"],
                        format!("family {}: {kind} needs half_extent > 0 and min_distance ≥ 0", fam.name),
                        "fix the start area",
                    ));
                }
            }
            let target_velocity = match &fam.target {
                BenchTargetFile::Static => None,
                BenchTargetFile::Moving { velocity, feedforward } => {
                    let v = Vector3::from(*velocity);
                    if !v.iter().all(|x| x.is_finite()) {
                        return Err(err(
                            &["families", "target"],
                            format!("family {}: velocity must be finite", fam.name),
                            "fix it",
                        ));
                    }
                    Some((v, *feedforward))
                }
            };
            families.push(Family {
                name: fam.name.clone(),
                offsets,
                start,
                target_velocity,
                gain: positive(&["families", "gain"], "gain", fam.gain)?,
                target_radius: positive(&["families", "target_radius"], "target_radius", fam.target_radius)?,
            });
        }
        let mut dynamics = Vec::new();
        for d in &f.dynamics {
            let (label, kind, dt, rate, duration, trials) = match d {
                DynamicsEntryFile::Integrator {
                    robot_radius,
                    dt,
                    control_rate,
                    duration,
                    trials,
                } => (
                    "integrator",
                    DynamicsKind::Integrator {
                        robot_radius: positive(&["dynamics", "robot_radius"], "robot_radius", *robot_radius)?,
                    },
                    *dt,
                    *control_rate,
                    *duration,
                    *trials,
                ),
                DynamicsEntryFile::Rigid {
                    vehicle,
                    dt,
                    control_rate,
                    duration,
                    trials,
                } => {
                    let vpath: PathBuf = path.parent().unwrap_or(Path::new("")).join(vehicle);
                    let params = load_vehicle(&vpath).map_err(|e| match e.missing_file {
                        Some(_) => InputError {
                            location: Some(locate_field(path, source, &["dynamics", "vehicle"])),
                            ..e
                        },
                        None => e,
                    })?;
                    (
                        "rigid",
                        DynamicsKind::Rigid {
                            vehicle: Box::new(params),
                            vehicle_path: vpath,
                        },
                        *dt,
                        *control_rate,
                        *duration,
                        *trials,
                    )
                }
            };
            if dynamics.iter().any(|x: &DynamicsEntry| x.label == label) {
                return Err(err(
                    &["dynamics"],
                    format!("`dynamics` lists {label} twice"),
                    "list each dynamics once",
                ));
            }
            let dt = positive(&["dynamics", "dt"], "dt", dt)?;
            let rate = positive(&["dynamics", "control_rate"], "control_rate", rate)?;
            let duration = positive(&["dynamics", "duration"], "duration", duration)?;
            let stride = (1.0 / rate / dt).round();
            if stride < 1.0 || (stride * dt - 1.0 / rate).abs() > 1e-9 {
                return Err(err(
                    &["dynamics", "control_rate"],
                    format!("control period 1/{rate} s is not a whole multiple of dt = {dt} s"),
                    "choose k·dt",
                ));
            }
            if trials == Some(0) {
                return Err(err(
                    &["dynamics", "trials"],
                    "`trials` must be ≥ 1".into(),
                    "remove it or set ≥ 1",
                ));
            }
            dynamics.push(DynamicsEntry {
                label,
                kind,
                dt,
                control_stride: stride as usize,
                duration,
                trials,
            });
        }
        let mut strategies: Vec<StrategyEntry> = Vec::new();
        for s in &f.strategies {
            if !plain_name(&s.label) || strategies.iter().any(|x| x.label == s.label) {
                return Err(err(
                    &["strategies", "label"],
                    format!("strategy label {:?} is not a plain, unique name", s.label),
                    "use letters, digits, '-' or '_', once each",
                ));
            }
            strategies.push(StrategyEntry {
                label: s.label.clone(),
                strategy: validate_avoidance(path, source, &["strategies"], &s.avoidance, true, true)?,
            });
        }
        Ok(Suite {
            name: f.name,
            seed: f.seed,
            trials: f.trials,
            families,
            dynamics,
            strategies,
            source_hash: fnv1a(source.as_bytes()),
        })
    }
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
