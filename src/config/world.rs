//! Serde mirror of `worlds/*.ron`. Field names here are the file format;
//! every default is named in [`super::defaults`] and in docs/reference.md.

use super::defaults;
use serde::{Deserialize, Serialize};

pub type Vec3File = [f64; 3];

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    pub name: String,
    /// s
    pub duration: f64,
    /// s, integration (or physics) step.
    #[serde(default = "defaults::dt")]
    pub dt: f64,
    /// Hz. `None`: Integrator evaluates the law continuously (at every RK4
    /// stage); Rigid runs it at 100 Hz.
    #[serde(default)]
    pub control_rate: Option<f64>,
    #[serde(default)]
    pub dynamics: DynamicsFile,
    #[serde(default)]
    pub controller: ControllerFile,
    pub formation: FormationFile,
    pub target: TargetFile,
    /// m, the target's collision sphere.
    #[serde(default = "defaults::target_radius")]
    pub target_radius: f64,
    pub robots: RobotsFile,
    #[serde(default)]
    pub record: RecordFile,
    /// m; when set, the summary reports proximity-graph connectivity (§V-B).
    #[serde(default)]
    pub comm_radius: Option<f64>,
    #[serde(default)]
    pub sensing: SensingFile,
    /// End the run at the first counted contact (Rigid) or first overlap
    /// closer than 2r (Integrator with `robot_radius`).
    #[serde(default)]
    pub stop_on_collision: bool,
    /// What a robot–robot or robot–target contact does: `Crash` ends the run
    /// with outcome `crashed` (multirotors whose propellers touch fall);
    /// `Continue` lets the bodies press on (the old behaviour, for study).
    /// Default: `Crash` for Rigid, `Continue` for the Integrator.
    #[serde(default)]
    pub on_contact: Option<OnContactFile>,
    /// Scenario assertions checked after the run (exit 1 if one fails).
    #[serde(default)]
    pub expect: ExpectFile,
    /// m, robot sphere radius for the Integrator (Rigid takes it from the
    /// vehicle file); used for overlap counting and prediction.
    #[serde(default)]
    pub robot_radius: Option<f64>,
    /// Collision avoidance (needs a robot radius: `robot_radius` for the
    /// Integrator, the vehicle's `radius` for Rigid).
    #[serde(default)]
    pub avoidance: AvoidanceFile,
    /// Evaluate the collision prediction of (20) at every control update
    /// and report `predicted_collisions` even with `avoidance: None` (costs
    /// a pair sweep per update; on whenever a strategy is set).
    #[serde(default)]
    pub count_predictions: bool,
    /// How `dronesim golden check` compares this world with its reference.
    #[serde(default)]
    pub golden: GoldenFile,
    /// Aerodynamic interactions (Rigid only): downwash between drones and
    /// wind. `None` (the default): still air, no wakes.
    #[serde(default)]
    pub aero: Option<AeroFile>,
    /// What each robot can know: sensing range, radio, relay (docs/communication.md).
    #[serde(default)]
    pub comms: Option<super::comms::CommsFile>,
}

/// `aero: (downwash: true, wind: Constant((1.0, 0.0, 0.0)))` — models and
/// sources in docs/aero.md; the rotor and body numbers come from the
/// vehicle file's `aero` section.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AeroFile {
    /// Each drone's rotor wake pushes on the drones below it.
    #[serde(default)]
    pub downwash: bool,
    /// kg/m³ (default 1.225, ISA sea level).
    #[serde(default = "defaults::air_density")]
    pub air_density: f64,
    /// m, axial length of each wake (default 1.5).
    #[serde(default = "defaults::downwash_range")]
    pub downwash_range: f64,
    #[serde(default)]
    pub wind: WindFile,
}

/// Spatially uniform wind, felt through the vehicle's `drag_coefficient`.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum WindFile {
    #[default]
    None,
    /// m/s, world.
    Constant(Vec3File),
    /// w(t) = mean + amplitude · sin(2π t / period): m/s, m/s, s.
    Gust {
        #[serde(default)]
        mean: Vec3File,
        amplitude: Vec3File,
        period: f64,
    },
    /// Dryden turbulence (MIL-F-8785C) on a mean wind: `intensity`
    /// (σ_u, σ_v, σ_w) in m/s and `scale_length` (L_u, L_v, L_w) in m along
    /// the mean wind, across it and vertically; `seed` for the noise.
    Dryden {
        mean: Vec3File,
        intensity: Vec3File,
        scale_length: Vec3File,
        #[serde(default)]
        seed: u64,
    },
}

/// `on_contact:` values.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum OnContactFile {
    Crash,
    Continue,
}

/// `golden: (tolerance: 1e-6)`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenFile {
    /// Positions absolute (m), γ and summary numbers relative; default by
    /// dynamics (Integrator 1e-9, Rigid 1e-6).
    #[serde(default)]
    pub tolerance: Option<f64>,
}

/// `avoidance:` — see `avoidance::strategy` for what each strategy does.
/// Every field may be left out; defaults are in [`defaults`].
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum AvoidanceFile {
    #[default]
    None,
    GainModulation {
        /// × nominal gain for the yielding robot (default 0.25).
        #[serde(default = "defaults::gm_factor")]
        factor: f64,
        /// s after the last prediction (default 0.5).
        #[serde(default = "defaults::gm_hold")]
        hold: f64,
        /// m added to the contact distance (default 0.05).
        #[serde(default = "defaults::gm_margin")]
        margin: f64,
        /// `Both` (default) or `HigherIndex`.
        #[serde(default)]
        yield_policy: YieldPolicyFile,
        /// λ of the skew gain K (I + λ\[n\]×) (default 0: the paper's plain version).
        #[serde(default = "defaults::gm_sidestep")]
        sidestep: f64,
    },
    /// Control-barrier-function safety filter (Wang, Ames & Egerstedt 2017).
    Cbf {
        /// 1/s, α(h) = γ h (default 1.0).
        #[serde(default = "defaults::cbf_gamma")]
        gamma: f64,
        /// m added to the safety distance (default 0.05).
        #[serde(default = "defaults::cbf_margin")]
        margin: f64,
        /// Downwash-aware separation between robots: the tall-ellipsoid
        /// metric ‖diag(1/a, 1/a, 1/c) q_ij‖ ≥ 1 with (a, c) in m (margin
        /// added to both), instead of the sphere ‖q_ij‖ ≥ 2r + margin.
        /// Crazyswarm's radii are `(0.125, 0.375)`. Default: sphere.
        #[serde(default)]
        downwash_ellipsoid: Option<(f64, f64)>,
        /// `First` (default: the command taken for the velocity, Wang et
        /// al.'s form) or `Auto` (first order for the integrator, the
        /// second-order barrier through the velocity loop for rigid robots).
        #[serde(default)]
        order: CbfOrderFile,
    },
}

#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub enum YieldPolicyFile {
    #[default]
    Both,
    HigherIndex,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum DynamicsFile {
    /// Single integrator (1): the robots move exactly as commanded.
    #[default]
    Integrator,
    /// rapier rigid bodies; `vehicle` is relative to the world file. The
    /// engine settings are optional (`None`: rapier's defaults, as before
    /// they existed): docs/reference.md, docs/performance.md.
    Rigid {
        vehicle: String,
        /// rapier's `num_solver_iterations` (1..=64; default 4).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        solver_iterations: Option<u64>,
        /// Continuous collision detection on every drone (default false).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ccd: Option<bool>,
        /// rapier prediction distance, m (0 < d ≤ 1; default 0.02).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        prediction_distance: Option<f64>,
    },
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    #[serde(default = "defaults::gain")]
    pub gain: f64,
    #[serde(default)]
    pub cyclic_pursuit: f64,
    #[serde(default)]
    pub target_feedforward: bool,
    #[serde(default)]
    pub max_speed: Option<f64>,
    #[serde(default)]
    pub frames: FramesFile,
    /// Who pursues whom in the cyclic-pursuit term.
    #[serde(default)]
    pub pursuit_order: PursuitOrderFile,
    /// The whole pursuit term (the paper's) or its part tangent to R c_i.
    #[serde(default)]
    pub pursuit_mode: PursuitModeFile,
    /// Which control law (default the paper's); see docs/laws.md.
    #[serde(default)]
    pub law: LawFile,
}

/// `controller.law`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum LawFile {
    /// The paper's law (6)/(23) with cyclic pursuit etc.
    #[default]
    Aranda,
    /// Distance-based (rigidity) gradient law.
    Distance {
        #[serde(default)]
        graph: GraphFile,
    },
    /// Displacement-based (consensus) law; needs a common frame.
    Consensus {
        /// Run it under `frames: Local` anyway, each robot taking its own
        /// frame for the common one (the offsets then point the wrong way).
        #[serde(default)]
        assume_common_frame: bool,
    },
}

/// The distance law's graph.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum GraphFile {
    /// Every pair of agents (robots and the target).
    #[default]
    Complete,
    /// These pairs (robots 0..M−1, the target as M).
    Edges(Vec<(usize, usize)>),
}

/// `controller.pursuit_order`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum PursuitOrderFile {
    /// The shape's own order (adjacent vertices for the polyhedra; index
    /// order for `Offsets`, `Line`, `Ring`): `formation::Shape::pursuit_order`.
    #[default]
    Shape,
    /// Robot i pursues robot i + 1 (mod N−1), whatever the shape.
    Index,
    /// The cycle in this order: `order[k]` pursues `order[k + 1]`.
    Given(Vec<usize>),
}

/// `controller.pursuit_mode`.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum PursuitModeFile {
    /// K_p (q_next − q_i), as in the paper.
    #[default]
    Full,
    /// Only the part of it tangent to the robot's desired offset R c_i.
    Tangent,
}

impl Default for ControllerFile {
    fn default() -> Self {
        Self {
            gain: defaults::GAIN,
            cyclic_pursuit: 0.0,
            target_feedforward: false,
            max_speed: None,
            frames: FramesFile::Global,
            pursuit_order: PursuitOrderFile::Shape,
            pursuit_mode: PursuitModeFile::Full,
            law: LawFile::Aranda,
        }
    }
}

#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum FramesFile {
    #[default]
    Global,
    Local {
        seed: u64,
    },
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum FormationFile {
    Octahedron { radius: f64 },
    Cube { edge: f64 },
    Line { length: f64 },
    Tetrahedron { radius: f64 },
    Icosahedron { radius: f64 },
    Ring { radius: f64, count: usize },
    Offsets(Vec<Vec3File>),
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum TargetFile {
    Static(Vec3File),
    Sinusoid {
        center: Vec3File,
        #[serde(default)]
        drift: Vec3File,
        #[serde(default)]
        amplitude: Vec3File,
        #[serde(default)]
        omega: Vec3File,
        #[serde(default)]
        phase: Vec3File,
    },
    Waypoints {
        points: Vec<Vec3File>,
        speed: f64,
    },
    None,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum RobotsFile {
    Positions(Vec<Vec3File>),
    /// Uniform in the box center ± half_extent (per axis), from `seed`.
    Random {
        count: usize,
        seed: u64,
        center: Vec3File,
        half_extent: Vec3File,
    },
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RecordFile {
    /// s between trajectory rows (a multiple of dt); the final state is
    /// always written too.
    #[serde(default = "defaults::record_every")]
    pub every: f64,
    /// Add quaternion, body rates, rotor thrusts and commanded velocity per
    /// robot (Rigid only).
    #[serde(default)]
    pub attitude: bool,
    /// Write `replay.html` beside the run's outputs (default true; also
    /// `--no-replay`).
    #[serde(default = "defaults::record_replay")]
    pub replay: bool,
    /// Add each robot's downwash and wind forces (Rigid with `aero` only).
    #[serde(default)]
    pub aero: bool,
}

impl Default for RecordFile {
    fn default() -> Self {
        Self {
            every: defaults::RECORD_EVERY,
            attitude: false,
            replay: true,
            aero: false,
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensingFile {
    /// m, standard deviation of Gaussian noise added per axis to every
    /// position the controller reads (0 = exact).
    #[serde(default)]
    pub noise_std: f64,
    #[serde(default)]
    pub seed: u64,
}

/// Scenario assertions: every field is optional; unset ones are not checked.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectFile {
    /// s: γ < 1e-6 γ₀ at or before this time.
    #[serde(default)]
    pub converged_by: Option<f64>,
    /// γ_final / γ₀ at most this.
    #[serde(default)]
    pub final_gamma_ratio_below: Option<f64>,
    /// m: the smallest robot–robot distance stays above this (e.g. 2r).
    #[serde(default)]
    pub min_separation_above: Option<f64>,
    /// m: the smallest robot–target distance stays above this.
    #[serde(default)]
    pub min_target_distance_above: Option<f64>,
    /// No robot–robot or robot–target contact (engine contacts for Rigid,
    /// sphere overlaps for Integrator with `robot_radius`).
    #[serde(default)]
    pub no_contacts: bool,
    /// s: from this time on, the target is inside the robots' convex hull
    /// at every recorded row.
    #[serde(default)]
    pub target_inside_hull_after: Option<f64>,
    /// m/s: peak robot speed at most this.
    #[serde(default)]
    pub max_peak_speed: Option<f64>,
}

/// `Cbf(order: …)`.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub enum CbfOrderFile {
    #[default]
    First,
    Auto,
}
