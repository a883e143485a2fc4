//! The checks every input goes through, shared by world files and suites:
//! finite and positive numbers, periods as whole steps, formations and
//! their offsets, vehicles, controller, targets, starts, avoidance and
//! expectations. Each error is located by a [`Locate`], so the same bad
//! value gets the same message wherever it was written.

use super::{Expectations, MAX_ROBOTS, MAX_STEPS};
use crate::aero::downwash::DownwashParams;
use crate::aero::field::AeroConfig;
use crate::aero::wind::{DrydenParams, WindModel};
use crate::avoidance::cbf::{CbfOrder, CbfParams};
use crate::avoidance::gain_modulation::{GainModulation, YieldPolicy};
use crate::avoidance::strategy::Strategy;
use crate::config::world::*;
use crate::control::classical::{self, LawChoice};
use crate::control::enclosing::{ControllerParams, Frames};
use crate::error::{locate_field, num, InputError, SourceLocation};
use crate::formation::Shape;
use crate::target::TargetMotion;
use crate::vehicle::params::{load_vehicle, VehicleParams};
use nalgebra::Vector3;

/// Largest agent count whose given graph is checked for rigidity (one SVD of
/// an E × 3P matrix).
const MAX_RIGIDITY_CHECK: usize = 200;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// Offsets must sum to zero within this tolerance times their largest norm.
const OFFSET_SUM_TOL: f64 = 1e-9;

/// Largest |coordinate| of a start position, a target position or a
/// waypoint (m): 1000 km, far beyond any flight, and small enough that γ
/// (sums of squared distances over all pairs) stays finite and a metre
/// still has 10 significant digits.
pub const MAX_COORDINATE: f64 = 1e6;

/// Largest wind speed a world may set (m/s, per component of a mean,
/// amplitude or turbulence intensity): above the strongest measured gusts
/// (~110 m/s), below which drag forces stay physical.
pub const MAX_WIND_SPEED: f64 = 120.0;

/// Where a world-file field is in the file being read. A world file is
/// read as itself ([`InFile`]); a benchmark cell maps each world field to
/// the suite entry that sets it.
pub trait Locate {
    /// The file being read (relative paths inside it are relative to it).
    fn file(&self) -> &Path;
    /// The location of a world-file field, e.g. `["controller", "gain"]`.
    fn locate(&self, field: &[&str]) -> SourceLocation;
}

/// A world file, located as itself.
pub struct InFile<'a> {
    /// The file's path (for `file:line:col`).
    pub path: &'a Path,
    /// Its text.
    pub source: &'a str,
}

impl Locate for InFile<'_> {
    fn file(&self) -> &Path {
        self.path
    }

    fn locate(&self, field: &[&str]) -> SourceLocation {
        locate_field(self.path, self.source, field)
    }
}

/// The checks, reporting through a locator.
pub struct Checker<'a> {
    /// Where a field is, for errors.
    pub loc: &'a dyn Locate,
}

impl Checker<'_> {
    /// A located error at `field` with its `help:` line.
    pub fn err(&self, field: &[&str], message: String, hint: &str) -> InputError {
        InputError::new(message).at(self.loc.locate(field)).hint(hint)
    }

    /// `v` if finite and > 0, else a located error naming `name` and its `unit`.
    pub fn positive(&self, field: &[&str], name: &str, unit: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("`{name}` must be a finite number > 0 {unit}, got {}", num(v)),
                "set a positive value",
            ))
        }
    }

    /// A position: finite and within ±[`MAX_COORDINATE`] on every axis.
    pub fn position3(&self, field: &[&str], name: &str, v: &Vec3File) -> Result<Vector3<f64>, InputError> {
        self.bounded3(
            field,
            name,
            v,
            MAX_COORDINATE,
            "m",
            "positions are metres from the origin; move the scene near it",
        )
    }

    /// Finite, and |x| ≤ `max` on every axis.
    fn bounded3(
        &self,
        field: &[&str],
        name: &str,
        v: &Vec3File,
        max: f64,
        unit: &str,
        hint: &str,
    ) -> Result<Vector3<f64>, InputError> {
        let p = self.finite3(field, name, v)?;
        if let Some(x) = p.iter().find(|x| x.abs() > max) {
            return Err(self.err(
                field,
                format!(
                    "`{name}` must be within ±{} {unit} on every axis, got {}",
                    num(max),
                    num(*x)
                ),
                hint,
            ));
        }
        Ok(p)
    }

    /// A wind vector: finite, every component within ±[`MAX_WIND_SPEED`].
    fn wind3(&self, field: &[&str], name: &str, v: &Vec3File) -> Result<Vector3<f64>, InputError> {
        self.bounded3(
            field,
            name,
            v,
            MAX_WIND_SPEED,
            "m/s",
            "wind speeds in m/s; a strong gale is 25 m/s",
        )
    }

    /// A finite 3-vector, else a located error.
    pub fn finite3(&self, field: &[&str], name: &str, v: &Vec3File) -> Result<Vector3<f64>, InputError> {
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

    /// The validated `expect:` section (checks that need a radius or a target are refused without them).
    pub fn expectations(&self, e: &ExpectFile, has_radius: bool, has_target: bool) -> Result<Expectations, InputError> {
        let check = |name: &str, v: Option<f64>, allow_zero: bool| -> Result<Option<f64>, InputError> {
            match v {
                Some(x) if !(x.is_finite() && (x > 0.0 || (allow_zero && x == 0.0))) => Err(self.err(
                    &["expect", name],
                    format!(
                        "`expect.{name}` must be a finite number {} 0, got {}",
                        if allow_zero { "≥" } else { ">" },
                        num(x)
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

    /// The validated `avoidance` strategy (prediction needs a radius; some strategies need sampled control).
    pub fn avoidance(&self, a: &AvoidanceFile, has_radius: bool, sampled: bool) -> Result<Strategy, InputError> {
        let field = |name: &'static str| -> Vec<&str> {
            let mut v = vec!["avoidance"];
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
            AvoidanceFile::Cbf {
                gamma,
                margin,
                downwash_ellipsoid,
                order,
            } => {
                if !sampled {
                    return Err(self.err(
                        &field(""),
                        "the Cbf safety filter needs a sampled controller, but `control_rate` is unset (continuous RK4 control)".into(),
                        "set e.g. `control_rate: 100.0`",
                    ));
                }
                let ellipsoid = match downwash_ellipsoid {
                    Some((a, c)) => {
                        let f = field("downwash_ellipsoid");
                        let n = name("downwash_ellipsoid");
                        Some((
                            self.positive(&f, &n, "m (horizontal radius)", a)?,
                            self.positive(&f, &n, "m (vertical radius)", c)?,
                        ))
                    }
                    None => None,
                };
                Strategy::Cbf(CbfParams {
                    gamma: self.positive(&field("gamma"), &name("gamma"), "1/s", gamma)?,
                    margin: self.non_negative(&field("margin"), &name("margin"), "m", margin)?,
                    ellipsoid,
                    order: match order {
                        CbfOrderFile::Auto => CbfOrder::Auto,
                        CbfOrderFile::First => CbfOrder::First,
                    },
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

    /// `v` if finite and ≥ 0, else a located error naming `name` and its `unit`.
    pub fn non_negative(&self, field: &[&str], name: &str, unit: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("`{name}` must be a finite number ≥ 0 {unit}, got {}", num(v)),
                "set a value ≥ 0",
            ))
        }
    }

    /// A period as a whole number of steps.
    pub fn stride(&self, field: &[&str], what: &str, period: f64, dt: f64) -> Result<usize, InputError> {
        let k = (period / dt).round();
        if k < 1.0 || (k * dt - period).abs() > 1e-9 * period.max(dt) {
            return Err(self.err(
                field,
                format!(
                    "{what} = {} s is not a whole multiple of dt = {} s",
                    num(period),
                    num(dt)
                ),
                "choose a period that is k·dt for a whole k ≥ 1",
            ));
        }
        Ok(k as usize)
    }

    /// `controller.law`: the distance law's graph must be infinitesimally
    /// rigid on the desired layout (agents: the robots, then the target as
    /// M), the consensus law needs a common frame.
    pub fn law(
        &self,
        c: &ControllerFile,
        offsets: &[Vector3<f64>],
        with_target: bool,
    ) -> Result<LawChoice, InputError> {
        let mut desired = offsets.to_vec();
        if with_target {
            desired.push(Vector3::zeros());
        }
        let agents = desired.len();
        match &c.law {
            LawFile::Aranda => Ok(LawChoice::Aranda),
            LawFile::Distance { graph } => {
                let (edges, rigid) = match graph {
                    GraphFile::Complete => (
                        classical::complete_graph(agents),
                        classical::complete_graph_rigid(&desired),
                    ),
                    GraphFile::Edges(given) => {
                        if agents > MAX_RIGIDITY_CHECK {
                            return Err(self.err(
                                &["controller", "law", "graph"],
                                format!("a given graph on {agents} agents is too large to check for rigidity (at most {MAX_RIGIDITY_CHECK})"),
                                "use graph: Complete",
                            ));
                        }
                        let mut edges = Vec::with_capacity(given.len());
                        for &(i, j) in given {
                            if i >= agents || j >= agents || i == j {
                                return Err(self.err(
                                    &["controller", "law", "graph"],
                                    format!(
                                        "edge ({i}, {j}) is not a pair of distinct agents 0..{} (robots 0..{}, {})",
                                        agents - 1,
                                        offsets.len() - 1,
                                        if with_target {
                                            format!("the target {}", offsets.len())
                                        } else {
                                            "no target".into()
                                        }
                                    ),
                                    "give pairs of distinct agent indices",
                                ));
                            }
                            edges.push((i.min(j), i.max(j)));
                        }
                        edges.sort_unstable();
                        edges.dedup();
                        let rigid = classical::infinitesimally_rigid(&desired, &edges);
                        (edges, rigid)
                    }
                };
                if !rigid {
                    return Err(self.err(
                        &["controller", "law"],
                        format!(
                            "the distance law's graph is not infinitesimally rigid on this formation ({} edges on {agents} agents{}): the shape it holds is not unique",
                            edges.len(),
                            if agents >= 3 { format!("; a rigid one needs rank 3·{agents} − 6 = {}", 3 * agents - 6) } else { String::new() }
                        ),
                        "use graph: Complete on a formation that spans 3D (e.g. a tetrahedron, octahedron or cube), or add edges",
                    ));
                }
                Ok(LawChoice::Distance { edges })
            }
            LawFile::Consensus { assume_common_frame } => {
                if matches!(c.frames, FramesFile::Local { .. }) && !assume_common_frame {
                    return Err(self.err(
                        &["controller", "law"],
                        "the consensus law needs a common frame, but `frames: Local` gives each robot its own".into(),
                        "use frames: Global, or Consensus(assume_common_frame: true) to run it anyway (each robot then applies the offsets in its own frame: the wrong shape)",
                    ));
                }
                Ok(LawChoice::Consensus)
            }
        }
    }

    /// The validated `controller` section (`no_target`: the world flies law (23)).
    pub fn controller(&self, c: &ControllerFile, no_target: bool) -> Result<ControllerParams, InputError> {
        let gain = self.positive(&["controller", "gain"], "controller.gain", "1/s", c.gain)?;
        if !c.cyclic_pursuit.is_finite() {
            return Err(self.err(
                &["controller", "cyclic_pursuit"],
                format!(
                    "`controller.cyclic_pursuit` must be finite, got {}",
                    num(c.cyclic_pursuit)
                ),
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
            // Resolved against the formation by `pursuit_order`.
            pursuit_order: Vec::new(),
            pursuit_tangent: matches!(c.pursuit_mode, PursuitModeFile::Tangent),
            target_feedforward: c.target_feedforward,
            max_speed,
            frames,
        })
    }

    /// The validated start positions (m).
    pub fn robots(&self, r: &RobotsFile) -> Result<Vec<Vector3<f64>>, InputError> {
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
                ps.iter().map(|p| self.position3(field, "robots position", p)).collect()
            }
            RobotsFile::Random {
                count,
                seed,
                center,
                half_extent,
            } => {
                if *count == 0 || *count > MAX_ROBOTS {
                    return Err(self.err(
                        &["robots", "count"],
                        format!("`robots.count` must be between 1 and {MAX_ROBOTS}, got {count}"),
                        "set the number of robots",
                    ));
                }
                let c = self.position3(&["robots", "center"], "robots.center", center)?;
                let h = self.position3(&["robots", "half_extent"], "robots.half_extent", half_extent)?;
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

    /// The validated target motion.
    pub fn target(&self, t: &TargetFile) -> Result<TargetMotion, InputError> {
        Ok(match t {
            TargetFile::None => TargetMotion::None,
            TargetFile::Static(p) => TargetMotion::Static(self.position3(&["target"], "target", p)?),
            TargetFile::Sinusoid {
                center,
                drift,
                amplitude,
                omega,
                phase,
            } => TargetMotion::Sinusoid {
                center: self.position3(&["target", "center"], "target.center", center)?,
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
                        .map(|p| self.position3(&["target", "points"], "target.points", p))
                        .collect::<Result<_, _>>()?,
                    speed: self.positive(&["target", "speed"], "target.speed", "m/s", *speed)?,
                }
            }
        })
    }

    /// The formation's offsets; `robots` is the robot count (a `Line` has
    /// that many), checked against the shape's.
    pub fn formation(
        &self,
        f: &FormationFile,
        robots: usize,
        has_target: bool,
    ) -> Result<(Vec<Vector3<f64>>, Shape), InputError> {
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
                if *count == 0 || *count > MAX_ROBOTS {
                    return Err(self.err(
                        &["formation", "count"],
                        format!("`formation.count` must be between 1 and {MAX_ROBOTS}, got {count}"),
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
                        crate::error::compact(sum.x),
                        crate::error::compact(sum.y),
                        crate::error::compact(sum.z)
                    ),
                    "shift the offsets so they sum to (0, 0, 0); dronesim never re-centres them silently",
                ));
            }
        }
        Ok((offsets, shape))
    }

    /// The pursuit cycle of `controller.pursuit_order` for `shape`: a
    /// `Given` order must list every robot index exactly once.
    pub fn pursuit_order(
        &self,
        order: &PursuitOrderFile,
        shape: &Shape,
        robots: usize,
    ) -> Result<Vec<usize>, InputError> {
        match order {
            PursuitOrderFile::Shape => Ok(shape.pursuit_order()),
            PursuitOrderFile::Index => Ok((0..robots).collect()),
            PursuitOrderFile::Given(v) => {
                let mut seen = vec![false; robots];
                let bad = v.len() != robots || v.iter().any(|&i| i >= robots || std::mem::replace(&mut seen[i], true));
                if bad {
                    return Err(self.err(
                        &["controller", "pursuit_order"],
                        format!(
                            "`controller.pursuit_order: Given([...])` must list each of the {robots} robot indices 0..{} exactly once, got {v:?}",
                            robots.saturating_sub(1)
                        ),
                        "give a permutation of the robot indices (robot order[k] pursues order[k + 1], the last the first)",
                    ));
                }
                Ok(v.clone())
            }
        }
    }

    /// Loads the vehicle file `vehicle` (relative to the file being read);
    /// a missing file is reported at `field`, errors inside it in it.
    pub fn vehicle(&self, field: &[&str], vehicle: &str) -> Result<(PathBuf, VehicleParams), InputError> {
        use crate::vehicle::builtin;
        if builtin::is_name(vehicle) {
            // A name: one of the vehicles embedded in the binary.
            let Some(b) = builtin::find(vehicle) else {
                let names: Vec<&str> = builtin::BUILTINS.iter().map(|b| b.name).collect();
                let guess = crate::error::did_you_mean(vehicle, names.iter().copied())
                    .map_or(String::new(), |g| format!("; did you mean \"{g}\"?"));
                return Err(self.err(
                    field,
                    format!("unknown vehicle \"{vehicle}\"{guess}"),
                    &format!(
                        "shipped vehicles: {} (`dronesim vehicles` lists them); a path to your own file ends in .ron",
                        names.join(", ")
                    ),
                ));
            };
            let path = builtin::display_path(b.name);
            let params = crate::vehicle::params::parse_vehicle(&path, b.source)?;
            return Ok((path, params));
        }
        let vehicle_path = self.loc.file().parent().unwrap_or(Path::new("")).join(vehicle);
        let params = load_vehicle(&vehicle_path).map_err(|e| match e.missing_file {
            // Point at the reference to the missing file.
            Some(_) => InputError {
                location: Some(self.loc.locate(field)),
                ..e
            },
            None => e,
        })?;
        Ok((vehicle_path, params))
    }

    /// The `aero` section of a rigid world flying `vehicle` (loaded from
    /// `vehicle_path`, which must have an `aero` section for downwash).
    pub fn aero(
        &self,
        a: &AeroFile,
        vehicle_path: &Path,
        vehicle: &VehicleParams,
        dt: f64,
    ) -> Result<AeroConfig, InputError> {
        let air_density = self.positive(&["aero", "air_density"], "aero.air_density", "kg/m³", a.air_density)?;
        let range = self.positive(
            &["aero", "downwash_range"],
            "aero.downwash_range",
            "m",
            a.downwash_range,
        )?;
        let downwash = if a.downwash {
            let Some(v) = vehicle.aero else {
                return Err(self.err(
                    &["aero", "downwash"],
                    format!(
                        "downwash needs the vehicle's rotor disk area, drag area and wake spread, but {} has no `aero` section",
                        vehicle_path.display()
                    ),
                    "add `aero: (rotor_disk_area: m², drag_area: m², wake_spread: 0.2)` to the vehicle file (vehicles/crazyflie.ron has one, with sources)",
                ));
            };
            Some(DownwashParams {
                air_density,
                rotor_disk_area: v.rotor_disk_area,
                drag_area: v.drag_area,
                spread: v.wake_spread,
                range,
            })
        } else {
            None
        };
        let wind = match &a.wind {
            WindFile::None => WindModel::None,
            WindFile::Constant(w) => WindModel::Constant(self.wind3(&["aero", "wind"], "aero.wind", w)?),
            WindFile::Gust {
                mean,
                amplitude,
                period,
            } => WindModel::Gust {
                mean: self.wind3(&["aero", "wind", "mean"], "aero.wind.mean", mean)?,
                amplitude: self.wind3(&["aero", "wind", "amplitude"], "aero.wind.amplitude", amplitude)?,
                period: self.at_least_dt(&["aero", "wind", "period"], "aero.wind.period", *period, dt)?,
            },
            WindFile::Dryden {
                mean,
                intensity,
                scale_length,
                seed,
            } => {
                let mean = self.wind3(&["aero", "wind", "mean"], "aero.wind.mean", mean)?;
                if mean.norm() == 0.0 {
                    return Err(self.err(
                        &["aero", "wind", "mean"],
                        "Dryden turbulence needs a non-zero mean wind: the filters' time scales are L/V with V = |mean| (frozen turbulence carried past the drones)".into(),
                        "give the mean wind, e.g. `mean: (3.0, 0.0, 0.0)`, or use `Gust`/`Constant`",
                    ));
                }
                let each = |field: &str, v: &Vec3File, unit: &str| -> Result<Vector3<f64>, InputError> {
                    let path = ["aero", "wind", field];
                    let name = format!("aero.wind.{field}");
                    for x in v {
                        self.positive(&path, &name, unit, *x)?;
                    }
                    if field == "intensity" {
                        self.wind3(&path, &name, v)?;
                    }
                    Ok(Vector3::from(*v))
                };
                WindModel::Dryden(DrydenParams {
                    mean,
                    intensity: each("intensity", intensity, "m/s on every axis")?,
                    scale_length: each("scale_length", scale_length, "m on every axis")?,
                    seed: *seed,
                })
            }
        };
        Ok(AeroConfig { downwash, wind })
    }

    /// A period that must span at least one step: finite, ≥ dt (a shorter
    /// one is aliased by the step and means nothing).
    fn at_least_dt(&self, field: &[&str], name: &str, v: f64, dt: f64) -> Result<f64, InputError> {
        let v = self.positive(field, name, "s", v)?;
        if v < dt {
            return Err(self.err(
                field,
                format!(
                    "`{name}` must be at least the step dt = {} s, got {} s",
                    num(dt),
                    num(v)
                ),
                "a period shorter than one step is aliased by it; use a longer period or a smaller dt",
            ));
        }
        Ok(v)
    }

    /// A rigid vehicle's linear drag must be resolved by the step: its time
    /// constant m/c at least dt (the engine integrates F = −c·v explicitly,
    /// which diverges or freezes for c·dt/m ≥ 2).
    pub fn drag_fits_step(
        &self,
        field: &[&str],
        vehicle_path: &Path,
        v: &VehicleParams,
        dt: f64,
    ) -> Result<(), InputError> {
        let rate = v.drag_coefficient / v.mass;
        if rate * dt > 1.0 {
            return Err(self.err(
                field,
                format!(
                    "{}: `drag_coefficient` {} N·s/m on {} kg gives a drag time constant m/c = {} s, shorter than the step dt = {} s",
                    vehicle_path.display(),
                    num(v.drag_coefficient),
                    num(v.mass),
                    crate::error::compact(1.0 / rate),
                    num(dt)
                ),
                &format!(
                    "lower drag_coefficient to at most {} N·s/m (m/dt), or dt",
                    crate::error::compact(v.mass / dt)
                ),
            ));
        }
        Ok(())
    }

    /// duration and dt: both > 0, dt ≤ duration, at most [`MAX_STEPS`] steps.
    pub fn duration_and_dt(&self, duration: f64, dt: f64) -> Result<(f64, f64), InputError> {
        let duration = self.positive(&["duration"], "duration", "s", duration)?;
        let dt = self.positive(&["dt"], "dt", "s", dt)?;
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
                format!("`dt` = {} s is longer than `duration` = {} s", num(dt), num(duration)),
                "shorten dt",
            ));
        }
        Ok((duration, dt))
    }
}

#[cfg(test)]
mod tests {
    //! Exact ties on, and values just past, the documented limits of the
    //! checks (issue 29 item 4): each limit is inclusive as documented.
    use super::*;
    use crate::vehicle::builtin;

    /// Runs `f` on a checker over the world text `source` (read as `w.ron`).
    fn with<R>(source: &str, f: impl FnOnce(&Checker) -> R) -> R {
        let file = InFile {
            path: Path::new("w.ron"),
            source,
        };
        f(&Checker { loc: &file })
    }

    /// The 1-based line an error points at.
    fn line(e: &InputError) -> usize {
        e.location.as_ref().expect("a located error").line
    }

    fn crazyflie() -> VehicleParams {
        let b = builtin::find("crazyflie").unwrap();
        crate::vehicle::params::parse_vehicle(&builtin::display_path(b.name), b.source).unwrap()
    }

    #[test]
    fn positions_may_sit_exactly_on_max_coordinate() {
        // "|x| ≤ max on every axis": ±1e6 m itself is allowed.
        with("(\n  target: Static((1e6, -1e6, 0.0)),\n)", |c| {
            let p = c.position3(&["target"], "target", &[1e6, -1e6, 0.0]).unwrap();
            assert_eq!(p, Vector3::new(1e6, -1e6, 0.0));
            let past = 1e6 * (1.0 + f64::EPSILON);
            let e = c.position3(&["target"], "target", &[0.0, past, 0.0]).unwrap_err();
            assert!(
                e.message.starts_with("`target` must be within ±1e6 m on every axis"),
                "{}",
                e.message
            );
            assert_eq!(line(&e), 2);
        });
    }

    #[test]
    fn stride_tolerance_is_inclusive_and_relative() {
        with("()", |c| {
            // dt = 1e9 / 2^30 exactly, so fl(1e-9 · dt) = 2^-30 exactly; a
            // period 2^-30 short of dt (exact: Sterbenz) is off by exactly the
            // tolerance 1e-9 · max(period, dt): accepted as one step.
            let dt = 1e9 / 1073741824.0;
            let t = 1.0 / 1073741824.0;
            assert_eq!(1e-9 * dt, t);
            assert_eq!(c.stride(&["record", "every"], "every", dt - t, dt).unwrap(), 1);
            // The tolerance scales with the period: 1e-7 s off 1000 s is
            // within 1e-9 · 1000 s = 1e-6 s.
            assert_eq!(
                c.stride(&["record", "every"], "every", 1000.0 + 1e-7, 1.0).unwrap(),
                1000
            );
            // ... and 1e-8 s off 1 ms (dt 1 µs) is past 1e-9 · 1e-3 s = 1e-12 s.
            let e = c.stride(&["record", "every"], "every", 1e-3 + 1e-8, 1e-6).unwrap_err();
            assert!(
                e.message.contains("is not a whole multiple of dt = 1e-6 s"),
                "{}",
                e.message
            );
        });
    }

    /// `n` points in general position (no three collinear, no four coplanar, almost surely).
    fn cloud(n: usize) -> Vec<Vector3<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        (0..n)
            .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)))
            .collect()
    }

    #[test]
    fn given_graph_checked_up_to_max_rigidity_check_agents() {
        let src = "(\n  controller: (\n    law: Distance(graph: Edges([(0, 1)])),\n  ),\n)";
        let c_file = ControllerFile {
            law: LawFile::Distance {
                graph: GraphFile::Edges(vec![(0, 1)]),
            },
            ..Default::default()
        };
        with(src, |c| {
            // 200 agents: checked (one edge is far from rigid: 3·200 − 6 = 594 needed).
            let e = c.law(&c_file, &cloud(MAX_RIGIDITY_CHECK), false).unwrap_err();
            assert!(
                e.message
                    .contains("not infinitesimally rigid on this formation (1 edges on 200 agents"),
                "{}",
                e.message
            );
            // 199 robots and the target: also 200 agents.
            let e = c.law(&c_file, &cloud(MAX_RIGIDITY_CHECK - 1), true).unwrap_err();
            assert!(e.message.contains("on 200 agents"), "{}", e.message);
            // 201 agents: refused as too large, at the graph.
            let e = c.law(&c_file, &cloud(MAX_RIGIDITY_CHECK + 1), false).unwrap_err();
            assert_eq!(
                e.message,
                "a given graph on 201 agents is too large to check for rigidity (at most 200)"
            );
            assert_eq!(line(&e), 3);
        });
    }

    #[test]
    fn random_robots_count_up_to_max_robots_and_flat_boxes() {
        let src = "(\n  robots: Random(\n    count: 100001,\n  ),\n)";
        with(src, |c| {
            let r = |count, half_extent| RobotsFile::Random {
                count,
                seed: 3,
                center: [1.0, 2.0, 3.0],
                half_extent,
            };
            assert_eq!(c.robots(&r(MAX_ROBOTS, [1.0, 1.0, 1.0])).unwrap().len(), MAX_ROBOTS);
            let e = c.robots(&r(MAX_ROBOTS + 1, [1.0, 1.0, 1.0])).unwrap_err();
            assert_eq!(e.message, "`robots.count` must be between 1 and 100000, got 100001");
            assert_eq!(line(&e), 3);
            // half_extent ≥ 0: a zero axis is a flat box, every robot at the centre's z.
            let ps = c.robots(&r(5, [1.0, 1.0, 0.0])).unwrap();
            assert_eq!(ps.len(), 5);
            assert!(ps
                .iter()
                .all(|p| p.z == 3.0 && (p.x - 1.0).abs() <= 1.0 && (p.y - 2.0).abs() <= 1.0));
        });
    }

    #[test]
    fn ring_count_between_one_and_max_robots() {
        let src = "(\n  formation: Ring(\n    radius: 1.0,\n    count: 0,\n  ),\n)";
        with(src, |c| {
            let ring = |count| FormationFile::Ring { radius: 1.0, count };
            let (offsets, _) = c.formation(&ring(MAX_ROBOTS), MAX_ROBOTS, false).unwrap();
            assert_eq!(offsets.len(), MAX_ROBOTS);
            for (count, robots) in [(0, 0), (MAX_ROBOTS + 1, MAX_ROBOTS + 1)] {
                let e = c.formation(&ring(count), robots, false).unwrap_err();
                assert_eq!(
                    e.message,
                    format!("`formation.count` must be between 1 and 100000, got {count}")
                );
                assert_eq!(line(&e), 4);
            }
        });
    }

    #[test]
    fn offsets_sum_tolerance_is_inclusive_and_relative() {
        let src = "(\n  formation: Offsets([(1.0, 0.0, 0.0)]),\n)";
        with(src, |c| {
            let offs = |v: Vec<Vec3File>| FormationFile::Offsets(v);
            // Norms below 1: scale 1, sum (1e-9, 0, 0) exactly; |sum| = 1e-9 is
            // the tolerance itself, accepted.
            assert!(c.formation(&offs(vec![[1e-9, 0.0, 0.0], [0.0; 3]]), 2, true).is_ok());
            // Scale 1000: |sum| ≈ 5e-7 is within 1e-9 · 1000 = 1e-6.
            assert!(c
                .formation(&offs(vec![[1000.0, 0.0, 0.0], [-1000.0 + 5e-7, 0.0, 0.0]]), 2, true)
                .is_ok());
            // ... 2e-6 is not.
            let e = c
                .formation(&offs(vec![[1000.0, 0.0, 0.0], [-1000.0 + 2e-6, 0.0, 0.0]]), 2, true)
                .unwrap_err();
            assert!(
                e.message.starts_with("formation offsets must sum to zero"),
                "{}",
                e.message
            );
            assert_eq!(line(&e), 2);
        });
    }

    #[test]
    fn given_pursuit_order_accepts_a_permutation() {
        let src = "(\n  controller: (\n    pursuit_order: Given([2, 0, 1]),\n  ),\n)";
        with(src, |c| {
            let shape = Shape::Octahedron { radius: 1.0 };
            let given = |v: Vec<usize>| PursuitOrderFile::Given(v);
            assert_eq!(
                c.pursuit_order(&given(vec![2, 0, 1]), &shape, 3).unwrap(),
                vec![2, 0, 1]
            );
            for bad in [vec![2, 0], vec![2, 0, 3], vec![2, 0, 2], vec![2, 0, 1, 0]] {
                let e = c.pursuit_order(&given(bad.clone()), &shape, 3).unwrap_err();
                assert!(
                    e.message
                        .contains("must list each of the 3 robot indices 0..2 exactly once"),
                    "{bad:?}: {}",
                    e.message
                );
                assert_eq!(line(&e), 3);
            }
        });
    }

    fn aero_file(wind: WindFile) -> AeroFile {
        AeroFile {
            downwash: false,
            air_density: 1.225,
            downwash_range: 1.5,
            wind,
        }
    }

    #[test]
    fn dryden_bounds_intensity_not_scale_length() {
        let src = "(\n  aero: (\n    wind: Dryden(\n      intensity: (121.0, 1.0, 1.0),\n    ),\n  ),\n)";
        let v = crazyflie();
        with(src, |c| {
            let dryden = |intensity, scale_length| {
                aero_file(WindFile::Dryden {
                    mean: [3.0, 0.0, 0.0],
                    intensity,
                    scale_length,
                    seed: 1,
                })
            };
            // Scale lengths are metres (MIL-F-8785C uses hundreds), not a wind speed.
            let a = c.aero(
                &dryden([1.0, 1.0, 0.5], [200.0, 200.0, 50.0]),
                Path::new("v.ron"),
                &v,
                0.01,
            );
            assert!(a.is_ok(), "{:?}", a.err());
            let e = c
                .aero(
                    &dryden([121.0, 1.0, 1.0], [200.0, 200.0, 50.0]),
                    Path::new("v.ron"),
                    &v,
                    0.01,
                )
                .unwrap_err();
            assert_eq!(
                e.message,
                "`aero.wind.intensity` must be within ±120 m/s on every axis, got 121"
            );
            assert_eq!(line(&e), 4);
        });
    }

    #[test]
    fn gust_period_may_be_exactly_dt() {
        let v = crazyflie();
        with("()", |c| {
            let gust = |period| {
                aero_file(WindFile::Gust {
                    mean: [0.0; 3],
                    amplitude: [1.0, 0.0, 0.0],
                    period,
                })
            };
            assert!(c.aero(&gust(0.01), Path::new("v.ron"), &v, 0.01).is_ok());
            let e = c.aero(&gust(0.005), Path::new("v.ron"), &v, 0.01).unwrap_err();
            assert_eq!(
                e.message,
                "`aero.wind.period` must be at least the step dt = 0.01 s, got 0.005 s"
            );
        });
    }

    #[test]
    fn drag_time_constant_may_equal_dt() {
        let mut v = crazyflie();
        // m = 0.5 kg, c = 64 N·s/m: m/c = 1/128 s (all exact in binary).
        v.mass = 0.5;
        v.drag_coefficient = 64.0;
        with("(\n  dynamics: Rigid(vehicle: \"v.ron\"),\n)", |c| {
            let f = &["dynamics", "vehicle"];
            // c·dt/m = 1 exactly: the time constant is one step, allowed.
            assert!(c.drag_fits_step(f, Path::new("v.ron"), &v, 1.0 / 128.0).is_ok());
            // dt = 1/64 s: c·dt/m = 2 > 1.
            let e = c.drag_fits_step(f, Path::new("v.ron"), &v, 1.0 / 64.0).unwrap_err();
            assert!(
                e.message.starts_with(
                    "v.ron: `drag_coefficient` 64 N·s/m on 0.5 kg gives a drag time constant m/c = 0.00781"
                ),
                "{}",
                e.message
            );
            assert!(
                e.message.ends_with("shorter than the step dt = 0.015625 s"),
                "{}",
                e.message
            );
            assert_eq!(line(&e), 2);
        });
    }

    #[test]
    fn duration_and_dt_limits_are_inclusive() {
        let src = "(\n  duration: 5e8,\n  dt: 0.5,\n)";
        with(src, |c| {
            // 5e8 / 0.5 = 1e9 steps exactly: MAX_STEPS itself is allowed.
            assert_eq!(c.duration_and_dt(5e8, 0.5).unwrap(), (5e8, 0.5));
            let e = c.duration_and_dt(5e8, 0.25).unwrap_err();
            assert!(
                e.message.starts_with("`duration` / `dt` = 2.000e9 steps"),
                "{}",
                e.message
            );
            assert_eq!(line(&e), 2);
            // dt = duration: one step, allowed; dt > duration is not.
            assert_eq!(c.duration_and_dt(0.5, 0.5).unwrap(), (0.5, 0.5));
            let e = c.duration_and_dt(0.25, 0.5).unwrap_err();
            assert_eq!(e.message, "`dt` = 0.5 s is longer than `duration` = 0.25 s");
            assert_eq!(line(&e), 3);
        });
    }
}
