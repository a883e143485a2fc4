//! World file → validated [`Scenario`]: SI units, every default resolved,
//! random starts drawn. Every rejection points at the offending field.

use crate::avoidance::cbf::CbfParams;
use crate::avoidance::modulate::{GainModulation, Strategy, YieldPolicy};
use crate::config::world::*;
use crate::control::enclosing::{ControllerParams, Frames, Law};
use crate::error::{locate_field, parse_ron, InputError};
use crate::expect::Expectations;
use crate::formation::Shape;
use crate::target::TargetMotion;
use crate::vehicle::params::{load_vehicle, VehicleParams};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// Control rate used by Rigid dynamics when the world names none (Hz).
pub const DEFAULT_RIGID_CONTROL_RATE: f64 = 100.0;

/// Largest number of steps a world may ask for (guards against typos such
/// as `dt: 1e-12` that would run for days).
pub const MAX_STEPS: f64 = 1e9;

/// Offsets must sum to zero within this tolerance times their largest norm.
const OFFSET_SUM_TOL: f64 = 1e-9;

#[derive(Debug, Clone, PartialEq)]
pub enum DynamicsSpec {
    Integrator,
    /// rapier rigid bodies flying the vehicle loaded from `vehicle_path`.
    Rigid {
        vehicle_path: PathBuf,
        vehicle: VehicleParams,
    },
}

/// A validated, ready-to-run world.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    /// s
    pub duration: f64,
    /// s
    pub dt: f64,
    /// Controller update period in physics steps; `None` = continuous (law
    /// evaluated at every RK4 stage; Integrator only).
    pub control_stride: Option<usize>,
    pub dynamics: DynamicsSpec,
    pub controller: ControllerParams,
    pub law: Law,
    /// c_i per robot (desired position relative to the target).
    pub offsets: Vec<Vector3<f64>>,
    pub target: TargetMotion,
    /// m
    pub target_radius: f64,
    /// Robot sphere radius r (m), if known.
    pub robot_radius: Option<f64>,
    /// Initial robot positions.
    pub robots: Vec<Vector3<f64>>,
    /// Trajectory rows every this many steps.
    pub record_stride: usize,
    pub record_attitude: bool,
    pub comm_radius: Option<f64>,
    /// (std in m, seed) of sensing noise, when on.
    pub sensing_noise: Option<(f64, u64)>,
    pub stop_on_collision: bool,
    pub expect: Expectations,
    /// Collision avoidance; anything but `None` implies `robot_radius` is set.
    pub avoidance: Strategy,
    /// Predict and count collisions even with `avoidance: None`.
    pub count_predictions: bool,
}

impl Scenario {
    /// Reads, parses and validates a world file.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let source = std::fs::read_to_string(path).map_err(|e| InputError::unreadable(path, &e))?;
        Self::from_source(path, &source)
    }

    /// Parses and validates world text; `path` is used for locations and to
    /// resolve relative paths.
    pub fn from_source(path: &Path, source: &str) -> Result<Self, InputError> {
        let file: WorldFile = parse_ron(path, source)?;
        Validator { path, source }.world(&file)
    }

    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Number of physics steps in the run.
    pub fn step_count(&self) -> usize {
        (self.duration / self.dt - 1e-9).ceil().max(0.0) as usize
    }

    /// Replaces the duration (e.g. from `--duration`), keeping it valid.
    pub fn with_duration(mut self, duration: f64) -> Result<Self, InputError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(InputError::new(format!(
                "--duration must be a finite number > 0 s, got {duration}"
            )));
        }
        if duration < self.dt || duration / self.dt > MAX_STEPS {
            return Err(InputError::new(format!(
                "--duration {duration} s must be between one step (dt = {} s) and {MAX_STEPS:e} steps",
                self.dt
            )));
        }
        self.duration = duration;
        Ok(self)
    }

    /// Turns on attitude columns (e.g. from `--record attitude`).
    pub fn with_attitude_recording(mut self) -> Result<Self, InputError> {
        if matches!(self.dynamics, DynamicsSpec::Integrator) {
            return Err(
                InputError::new("--record attitude needs rigid dynamics: a point integrator has no attitude")
                    .hint("run a *_rigid.ron world"),
            );
        }
        self.record_attitude = true;
        Ok(self)
    }
}

/// Validates an `avoidance:` value found under `prefix` in some RON file
/// (the bench suite reuses the world syntax).
pub fn validate_avoidance(
    path: &Path,
    source: &str,
    prefix: &[&str],
    a: &AvoidanceFile,
    has_radius: bool,
    sampled: bool,
) -> Result<Strategy, InputError> {
    Validator { path, source }.avoidance(prefix, a, has_radius, sampled)
}

struct Validator<'a> {
    path: &'a Path,
    source: &'a str,
}

impl Validator<'_> {
    fn err(&self, field: &[&str], message: String, hint: &str) -> InputError {
        InputError::new(message)
            .at(locate_field(self.path, self.source, field))
            .hint(hint)
    }

    fn positive(&self, field: &[&str], name: &str, unit: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("`{name}` must be a finite number > 0 {unit}, got {v}"),
                "set a positive value",
            ))
        }
    }

    fn finite3(&self, field: &[&str], name: &str, v: &Vec3File) -> Result<Vector3<f64>, InputError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vector3::from(*v))
        } else {
            Err(self.err(
                field,
                format!("`{name}` must be finite, got ({}, {}, {})", v[0], v[1], v[2]),
                "replace NaN/inf with a number",
            ))
        }
    }

    fn world(&self, f: &WorldFile) -> Result<Scenario, InputError> {
        if f.name.is_empty() || f.name.contains(['/', '\\']) || f.name == "." || f.name == ".." {
            return Err(self.err(
                &["name"],
                format!(
                    "`name` must be a non-empty plain file name (it names out/<name>/), got {:?}",
                    f.name
                ),
                "use letters, digits, '-' or '_'",
            ));
        }
        let duration = self.positive(&["duration"], "duration", "s", f.duration)?;
        let dt = self.positive(&["dt"], "dt", "s", f.dt)?;
        if duration / dt > MAX_STEPS {
            return Err(self.err(
                &["duration"],
                format!(
                    "`duration` / `dt` = {:.3e} steps is more than dronesim runs in one world ({MAX_STEPS:e})",
                    duration / dt
                ),
                "shorten the run or use a larger dt",
            ));
        }
        if dt > duration {
            return Err(self.err(
                &["dt"],
                format!("`dt` = {dt} s is longer than `duration` = {duration} s"),
                "shorten dt",
            ));
        }
        let dynamics = match &f.dynamics {
            DynamicsFile::Integrator => DynamicsSpec::Integrator,
            DynamicsFile::Rigid { vehicle } => {
                let vehicle_path = self.path.parent().unwrap_or(Path::new("")).join(vehicle);
                let params = load_vehicle(&vehicle_path).map_err(|e| match e.missing_file {
                    // Point at the world file's reference to the missing file.
                    Some(_) => InputError {
                        location: Some(locate_field(self.path, self.source, &["dynamics", "vehicle"])),
                        ..e
                    },
                    None => e,
                })?;
                DynamicsSpec::Rigid {
                    vehicle_path,
                    vehicle: params,
                }
            }
        };
        let control_stride = match (f.control_rate, &dynamics) {
            (None, DynamicsSpec::Integrator) => None,
            (rate, _) => {
                let hz = rate.unwrap_or(DEFAULT_RIGID_CONTROL_RATE);
                self.positive(&["control_rate"], "control_rate", "Hz", hz)?;
                Some(self.stride(&["control_rate"], "control period 1/control_rate", 1.0 / hz, dt)?)
            }
        };
        let controller = self.controller(&f.controller, matches!(f.target, TargetFile::None))?;
        let robots = self.robots(&f.robots)?;
        let target = self.target(&f.target)?;
        let law = if target.exists() {
            Law::Enclosing
        } else {
            Law::FormationOnly
        };
        let offsets = self.formation(&f.formation, robots.len(), target.exists())?;
        let record_stride = self.stride(
            &["record", "every"],
            "`record.every`",
            self.positive(&["record", "every"], "record.every", "s", f.record.every)?,
            dt,
        )?;
        let comm_radius = match f.comm_radius {
            Some(r) => Some(self.positive(&["comm_radius"], "comm_radius", "m", r)?),
            None => None,
        };
        let robot_radius = match (&dynamics, f.robot_radius) {
            (DynamicsSpec::Rigid { .. }, Some(_)) => {
                return Err(self.err(
                    &["robot_radius"],
                    "`robot_radius` is for the Integrator; rigid robots take `radius` from their vehicle file".into(),
                    "remove robot_radius or edit the vehicle file",
                ))
            }
            (DynamicsSpec::Rigid { vehicle, .. }, None) => Some(vehicle.radius),
            (DynamicsSpec::Integrator, Some(r)) => Some(self.positive(&["robot_radius"], "robot_radius", "m", r)?),
            (DynamicsSpec::Integrator, None) => None,
        };
        let target_radius = self.positive(&["target_radius"], "target_radius", "m", f.target_radius)?;
        let noise = f.sensing.noise_std;
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(self.err(
                &["sensing", "noise_std"],
                format!("`sensing.noise_std` must be a finite number ≥ 0 m, got {noise}"),
                "use 0 for exact sensing",
            ));
        }
        if noise > 0.0 && control_stride.is_none() {
            return Err(self.err(
                &["sensing", "noise_std"],
                "sensing noise needs a sampled controller, but `control_rate` is unset (continuous RK4 control)".into(),
                "set e.g. `control_rate: 100.0`",
            ));
        }
        if f.record.attitude && matches!(dynamics, DynamicsSpec::Integrator) {
            return Err(self.err(
                &["record", "attitude"],
                "`record.attitude` needs `dynamics: Rigid(...)`: a point integrator has no attitude".into(),
                "remove it or switch to rigid dynamics",
            ));
        }
        let expect = self.expectations(&f.expect, robot_radius.is_some(), target.exists())?;
        let avoidance = self.avoidance(&[], &f.avoidance, robot_radius.is_some(), control_stride.is_some())?;
        Ok(Scenario {
            name: f.name.clone(),
            duration,
            dt,
            control_stride,
            dynamics,
            controller,
            law,
            offsets,
            target,
            target_radius,
            robot_radius,
            robots,
            record_stride,
            record_attitude: f.record.attitude,
            comm_radius,
            sensing_noise: (noise > 0.0).then_some((noise, f.sensing.seed)),
            stop_on_collision: f.stop_on_collision,
            expect,
            avoidance,
            count_predictions: f.count_predictions,
        })
    }

    fn expectations(&self, e: &ExpectFile, has_radius: bool, has_target: bool) -> Result<Expectations, InputError> {
        let check = |name: &str, v: Option<f64>, allow_zero: bool| -> Result<Option<f64>, InputError> {
            match v {
                Some(x) if !(x.is_finite() && (x > 0.0 || (allow_zero && x == 0.0))) => Err(self.err(
                    &["expect", name],
                    format!(
                        "`expect.{name}` must be a finite number {} 0, got {x}",
                        if allow_zero { "≥" } else { ">" }
                    ),
                    "fix the value or remove the expectation",
                )),
                _ => Ok(v),
            }
        };
        if e.no_contacts && !has_radius {
            return Err(self.err(
                &["expect", "no_contacts"],
                "`expect.no_contacts` needs a robot size: set `robot_radius` (Integrator) or use rigid dynamics".into(),
                "add e.g. `robot_radius: 0.05`",
            ));
        }
        let needs_target = |name: &str, v: Option<f64>| -> Result<(), InputError> {
            if v.is_some() && !has_target {
                return Err(self.err(
                    &["expect", name],
                    format!("`expect.{name}` needs a target, but `target: None`"),
                    "remove it",
                ));
            }
            Ok(())
        };
        needs_target("min_target_distance_above", e.min_target_distance_above)?;
        needs_target("target_inside_hull_after", e.target_inside_hull_after)?;
        Ok(Expectations {
            converged_by: check("converged_by", e.converged_by, true)?,
            final_gamma_ratio_below: check("final_gamma_ratio_below", e.final_gamma_ratio_below, false)?,
            min_separation_above: check("min_separation_above", e.min_separation_above, true)?,
            min_target_distance_above: check("min_target_distance_above", e.min_target_distance_above, true)?,
            no_contacts: e.no_contacts,
            target_inside_hull_after: check("target_inside_hull_after", e.target_inside_hull_after, true)?,
            max_peak_speed: check("max_peak_speed", e.max_peak_speed, false)?,
        })
    }

    /// `prefix` is the field path leading to `avoidance` (empty in a world file).
    fn avoidance(
        &self,
        prefix: &[&str],
        a: &AvoidanceFile,
        has_radius: bool,
        sampled: bool,
    ) -> Result<Strategy, InputError> {
        let field = |name: &'static str| -> Vec<&str> {
            let mut v = prefix.to_vec();
            v.push("avoidance");
            if !name.is_empty() {
                v.push(name);
            }
            v
        };
        let name = |n: &str| format!("avoidance.{n}");
        let strategy = match *a {
            AvoidanceFile::None => return Ok(Strategy::None),
            AvoidanceFile::GainModulation {
                factor,
                hold,
                margin,
                yield_policy,
                sidestep,
            } => Strategy::GainModulation(GainModulation {
                factor: self.positive(&field("factor"), &name("factor"), "(a multiplier)", factor)?,
                hold: self.non_negative(&field("hold"), &name("hold"), "s", hold)?,
                margin: self.non_negative(&field("margin"), &name("margin"), "m", margin)?,
                yield_policy: match yield_policy {
                    YieldPolicyFile::Both => YieldPolicy::Both,
                    YieldPolicyFile::HigherIndex => YieldPolicy::HigherIndex,
                },
                sidestep: self.non_negative(&field("sidestep"), &name("sidestep"), "(dimensionless)", sidestep)?,
            }),
            AvoidanceFile::Cbf { gamma, margin } => {
                if !sampled {
                    return Err(self.err(
                        &field(""),
                        "the Cbf safety filter needs a sampled controller, but `control_rate` is unset (continuous RK4 control)".into(),
                        "set e.g. `control_rate: 100.0`",
                    ));
                }
                Strategy::Cbf(CbfParams {
                    gamma: self.positive(&field("gamma"), &name("gamma"), "1/s", gamma)?,
                    margin: self.non_negative(&field("margin"), &name("margin"), "m", margin)?,
                })
            }
        };
        if !has_radius {
            return Err(self.err(
                &field(""),
                format!(
                    "`avoidance: {}` needs the robots' radius, but `robot_radius` is unset",
                    strategy.label()
                ),
                "set `robot_radius` (m) for Integrator dynamics",
            ));
        }
        Ok(strategy)
    }

    fn non_negative(&self, field: &[&str], name: &str, unit: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("`{name}` must be a finite number ≥ 0 {unit}, got {v}"),
                "set a value ≥ 0",
            ))
        }
    }

    /// A period as a whole number of steps.
    fn stride(&self, field: &[&str], what: &str, period: f64, dt: f64) -> Result<usize, InputError> {
        let k = (period / dt).round();
        if k < 1.0 || (k * dt - period).abs() > 1e-9 * period.max(dt) {
            return Err(self.err(
                field,
                format!("{what} = {period} s is not a whole multiple of dt = {dt} s"),
                "choose a period that is k·dt for a whole k ≥ 1",
            ));
        }
        Ok(k as usize)
    }

    fn controller(&self, c: &ControllerFile, no_target: bool) -> Result<ControllerParams, InputError> {
        let gain = self.positive(&["controller", "gain"], "controller.gain", "1/s", c.gain)?;
        if !c.cyclic_pursuit.is_finite() {
            return Err(self.err(
                &["controller", "cyclic_pursuit"],
                format!("`controller.cyclic_pursuit` must be finite, got {}", c.cyclic_pursuit),
                "use 0.0 to disable",
            ));
        }
        let max_speed = match c.max_speed {
            Some(v) => Some(self.positive(&["controller", "max_speed"], "controller.max_speed", "m/s", v)?),
            None => None,
        };
        if c.target_feedforward && no_target {
            return Err(self.err(
                &["controller", "target_feedforward"],
                "`target_feedforward: true` needs a target, but `target: None`".into(),
                "set it to false or give the world a target",
            ));
        }
        let frames = match c.frames {
            FramesFile::Global => Frames::Global,
            FramesFile::Local { seed } => Frames::Local { seed },
        };
        Ok(ControllerParams {
            gain,
            cyclic_pursuit: c.cyclic_pursuit,
            target_feedforward: c.target_feedforward,
            max_speed,
            frames,
        })
    }

    fn robots(&self, r: &RobotsFile) -> Result<Vec<Vector3<f64>>, InputError> {
        let field = &["robots"];
        match r {
            RobotsFile::Positions(ps) => {
                if ps.is_empty() {
                    return Err(self.err(
                        field,
                        "`robots` lists no positions".into(),
                        "give one (x, y, z) per robot",
                    ));
                }
                ps.iter().map(|p| self.finite3(field, "robots position", p)).collect()
            }
            RobotsFile::Random {
                count,
                seed,
                center,
                half_extent,
            } => {
                if *count == 0 {
                    return Err(self.err(
                        &["robots", "count"],
                        "`robots.count` must be ≥ 1".into(),
                        "set the number of robots",
                    ));
                }
                let c = self.finite3(&["robots", "center"], "robots.center", center)?;
                let h = self.finite3(&["robots", "half_extent"], "robots.half_extent", half_extent)?;
                if h.iter().any(|x| *x < 0.0) {
                    return Err(self.err(
                        &["robots", "half_extent"],
                        "`robots.half_extent` must be ≥ 0 on every axis".into(),
                        "use the box's half size per axis",
                    ));
                }
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                Ok((0..*count)
                    .map(|_| c + Vector3::from_fn(|k, _| h[k] * rng.random_range(-1.0..=1.0)))
                    .collect())
            }
        }
    }

    fn target(&self, t: &TargetFile) -> Result<TargetMotion, InputError> {
        Ok(match t {
            TargetFile::None => TargetMotion::None,
            TargetFile::Static(p) => TargetMotion::Static(self.finite3(&["target"], "target", p)?),
            TargetFile::Sinusoid {
                center,
                drift,
                amplitude,
                omega,
                phase,
            } => TargetMotion::Sinusoid {
                center: self.finite3(&["target", "center"], "target.center", center)?,
                drift: self.finite3(&["target", "drift"], "target.drift", drift)?,
                amplitude: self.finite3(&["target", "amplitude"], "target.amplitude", amplitude)?,
                omega: self.finite3(&["target", "omega"], "target.omega", omega)?,
                phase: self.finite3(&["target", "phase"], "target.phase", phase)?,
            },
            TargetFile::Waypoints { points, speed } => {
                if points.is_empty() {
                    return Err(self.err(
                        &["target", "points"],
                        "`target.points` is empty".into(),
                        "give at least one waypoint",
                    ));
                }
                TargetMotion::Waypoints {
                    points: points
                        .iter()
                        .map(|p| self.finite3(&["target", "points"], "target.points", p))
                        .collect::<Result<_, _>>()?,
                    speed: self.positive(&["target", "speed"], "target.speed", "m/s", *speed)?,
                }
            }
        })
    }

    fn formation(&self, f: &FormationFile, robots: usize, has_target: bool) -> Result<Vec<Vector3<f64>>, InputError> {
        let p = |name: &str, v: f64| self.positive(&["formation", name], &format!("formation.{name}"), "m", v);
        let shape = match f {
            FormationFile::Octahedron { radius } => Shape::Octahedron {
                radius: p("radius", *radius)?,
            },
            FormationFile::Cube { edge } => Shape::Cube {
                edge: p("edge", *edge)?,
            },
            FormationFile::Line { length } => Shape::Line {
                length: p("length", *length)?,
                count: robots,
            },
            FormationFile::Tetrahedron { radius } => Shape::Tetrahedron {
                radius: p("radius", *radius)?,
            },
            FormationFile::Icosahedron { radius } => Shape::Icosahedron {
                radius: p("radius", *radius)?,
            },
            FormationFile::Ring { radius, count } => {
                if *count == 0 {
                    return Err(self.err(
                        &["formation", "count"],
                        "`formation.count` must be ≥ 1".into(),
                        "set the number of robots on the ring",
                    ));
                }
                Shape::Ring {
                    radius: p("radius", *radius)?,
                    count: *count,
                }
            }
            FormationFile::Offsets(v) => Shape::Offsets(
                v.iter()
                    .map(|o| self.finite3(&["formation"], "formation offset", o))
                    .collect::<Result<_, _>>()?,
            ),
        };
        let offsets = shape.offsets();
        if offsets.len() != robots {
            return Err(self.err(
                &["formation"],
                format!("the formation has {} robots but `robots` has {robots}", offsets.len()),
                "make the formation's robot count match the robots list",
            ));
        }
        if has_target {
            let sum: Vector3<f64> = offsets.iter().sum();
            let scale = offsets.iter().map(|o| o.norm()).fold(1.0, f64::max);
            if sum.norm() > OFFSET_SUM_TOL * scale {
                return Err(self.err(
                    &["formation"],
                    format!(
                        "formation offsets must sum to zero (the target is their centroid, §II); their sum is ({}, {}, {})",
                        sum.x, sum.y, sum.z
                    ),
                    "shift the offsets so they sum to (0, 0, 0); dronesim never re-centres them silently",
                ));
            }
        }
        Ok(offsets)
    }
}
