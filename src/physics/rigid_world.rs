//! The rapier back-end: drones are dynamic rigid bodies driven by the vehicle
//! model's wrench, the target is a kinematic body on a scripted path.
//! rapier runs in f64 so a scene 1 km from the origin behaves as one at the
//! origin; the `f32-engine` build runs it in f32 around a floating origin
//! ([`Origin`]) instead.
//!
//! Contacts: after each step the narrow phase's candidate pairs are offered
//! with their exact centre gap and whether the solver pushed them
//! ([`RigidWorld::for_each_contact_candidate`]); what counts as a touch and
//! an encounter is decided in `contacts`. rapier's `CollisionEvent::Started`
//! is predictive (it fires within the prediction distance, on near-misses
//! too), so events are not used.

use super::engine::prelude::*;
use nalgebra::{UnitQuaternion, Vector3};

use super::convert::{from_engine, quat_from_engine, real, to_engine, wide, Origin};
use crate::aero::field::{AeroConfig, AeroField, AeroSummary, Source};
use crate::agent::Agent;
use crate::contacts::{surface_gap, ContactSource};
use crate::vehicle::inner_loop::{self, BodyState, VehicleState};
use crate::vehicle::lanes;
use crate::vehicle::params::{VehicleParams, GRAVITY};

/// rapier's default prediction distance (m): `normalized_prediction_distance`
/// 0.02 × `length_unit` 1 m. It only affects how early speculative contacts
/// are built; counting filters on real touch regardless.
pub const DEFAULT_PREDICTION_DISTANCE: f64 = 0.02;

/// `user_data` of the target's collider; robots use their index.
const TARGET_TAG: u128 = u128::MAX;

/// Attitude and actuator snapshot of one robot, for recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSample {
    /// Body → world rotation as (w, x, y, z).
    pub quat_wxyz: [f64; 4],
    /// Angular velocity (rad/s, body).
    pub omega_b: Vector3<f64>,
    /// Actual (lagged) rotor thrusts (N), quad-X order of `vehicle::mixer`.
    pub rotor_thrusts: [f64; 4],
    /// Commanded rotor thrusts after clamping (N).
    pub rotor_commanded: [f64; 4],
}

/// Fixed numbers of a rigid world.
/// Why a drone's body is not in a state to go on from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyFault {
    NonFiniteVelocity,
    NonFiniteForce,
    /// At one of the engine's speed caps (it clips speeds silently).
    SpeedCapped,
}

/// rapier's integration settings a world may choose (`Rigid(...)` fields);
/// `None` keeps today's default: [`DEFAULT_SOLVER_ITERATIONS`], CCD off,
/// [`DEFAULT_PREDICTION_DISTANCE`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineSettings {
    /// rapier's `num_solver_iterations` (the substeps each step is split into).
    pub solver_iterations: Option<usize>,
    /// Continuous collision detection on every drone body.
    pub ccd: Option<bool>,
    /// rapier prediction distance (m).
    pub prediction_distance: Option<f64>,
}

/// rapier's default `num_solver_iterations`.
pub const DEFAULT_SOLVER_ITERATIONS: usize = 4;

/// `summary.json`'s `engine`: the rapier settings a rigid run used, each
/// resolved to rapier's default where the world left it out, and the
/// engine's precision.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EngineSummary {
    pub solver_iterations: usize,
    pub ccd: bool,
    /// m
    pub prediction_distance: f64,
    /// "f64", or "f32" from the experimental `f32-engine` build.
    pub precision: &'static str,
}

impl EngineSettings {
    /// What the summary reports; `None` for rapier's defaults in the f64
    /// engine, so the summary of a world that sets nothing is unchanged.
    pub fn summary(&self) -> Option<EngineSummary> {
        if *self == Self::default() && !Origin::FLOATING {
            return None;
        }
        Some(EngineSummary {
            solver_iterations: self.solver_iterations.unwrap_or(DEFAULT_SOLVER_ITERATIONS),
            ccd: self.ccd.unwrap_or(false),
            prediction_distance: self.prediction_distance.unwrap_or(DEFAULT_PREDICTION_DISTANCE),
            precision: if Origin::FLOATING { "f32" } else { "f64" },
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidConfig {
    /// Physics and control step (s).
    pub dt: f64,
    /// Radius of the target's ball collider (m).
    pub target_radius: f64,
    /// Solver iterations, CCD and prediction distance; default: rapier's.
    pub engine: EngineSettings,
    /// Downwash and wind; `None`: still air.
    pub aero: Option<AeroConfig>,
}

impl Default for RigidConfig {
    /// dt = 1 ms, target radius 0.15 m, rapier's prediction distance, still air.
    fn default() -> Self {
        Self {
            dt: 1.0e-3,
            target_radius: 0.15,
            engine: EngineSettings::default(),
            aero: None,
        }
    }
}

/// Aerodynamic forces of one robot in the last step (N, world).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AeroSample {
    /// Sum of the other drones' wakes on it.
    pub downwash: Vector3<f64>,
    /// Wind through its linear drag, c·w.
    pub wind: Vector3<f64>,
}

/// The aerodynamic field and the forces it gave in the last step.
struct Aero {
    model: String,
    field: AeroField,
    sources: Vec<Source>,
    forces: Vec<AeroSample>,
    scratch: Vec<Vector3<f64>>,
    /// Running totals for the summary.
    peak: (f64, Option<(usize, f64)>),
    impulse: f64,
    steps_in_wake: u64,
}

/// Drones and target in one rapier world.
pub struct RigidWorld {
    world: PhysicsWorld,
    /// World position of the engine's (0, 0, 0) (always zero in f64).
    origin: Origin,
    robots: Vec<RigidBodyHandle>,
    target: Option<RigidBodyHandle>,
    params: VehicleParams,
    states: Vec<VehicleState>,
    loop_constants: inner_loop::LoopConstants,
    target_radius: f64,
    /// Steps taken, and steps in which any drone clamped a rotor or capped
    /// its tilt (where the linearised model stops holding).
    steps: u64,
    rotor_saturated_steps: u64,
    tilt_limited_steps: u64,
    dt: f64,
    aero: Option<Aero>,
    scratch: StepScratch,
}

/// Per-step buffers of [`RigidWorld::step`], kept to avoid allocating.
#[derive(Default)]
struct StepScratch {
    bodies: Vec<BodyState>,
    cmds: Vec<Vector3<f64>>,
    wrenches: Vec<inner_loop::Wrench>,
}

/// The controller's view of a rapier body.
fn state_of(rb: &RigidBody, origin: &Origin) -> BodyState {
    let rot_wb = quat_from_engine(rb.rotation());
    BodyState {
        pos_w: origin.from_engine(rb.translation()),
        vel_w: from_engine(rb.linvel()),
        rot_wb,
        omega_b: rot_wb.inverse() * from_engine(rb.angvel()),
    }
}

impl RigidWorld {
    /// Robots start level and at rest at `robots`, rotors at hover thrust.
    /// `cfg.dt` must be finite and > 0 (validated by the scenario layer).
    pub fn new(
        params: &VehicleParams,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
        cfg: &RigidConfig,
    ) -> Self {
        assert!(
            cfg.dt.is_finite() && cfg.dt > 0.0,
            "RigidConfig::dt must be > 0, got {}",
            cfg.dt
        );
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, real(-GRAVITY));
        world.integration_parameters.dt = real(cfg.dt);
        let p = real(cfg.engine.prediction_distance.unwrap_or(DEFAULT_PREDICTION_DISTANCE));
        world.integration_parameters.normalized_prediction_distance = p / world.integration_parameters.length_unit;
        if let Some(n) = cfg.engine.solver_iterations {
            world.integration_parameters.num_solver_iterations = n;
        }
        let ccd = cfg.engine.ccd.unwrap_or(false);
        let origin = Origin::around(robots);

        let (ix, iy, iz) = params.inertia;
        let mprops = MassProperties::new(
            Vector::ZERO,
            real(params.mass),
            Vector::new(real(ix), real(iy), real(iz)),
        );
        let handles = robots
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (h, _) = world.insert(
                    RigidBodyBuilder::dynamic()
                        .translation(origin.to_engine(p))
                        .can_sleep(false)
                        .ccd_enabled(ccd)
                        .user_data(i as u128),
                    // Explicit mass properties replace the density-derived ones.
                    ColliderBuilder::ball(real(params.radius))
                        .mass_properties(mprops)
                        .user_data(i as u128),
                );
                h
            })
            .collect();
        let target = target.map(|p| {
            let (h, _) = world.insert(
                RigidBodyBuilder::kinematic_position_based()
                    .translation(origin.to_engine(&p))
                    .user_data(TARGET_TAG),
                ColliderBuilder::ball(real(cfg.target_radius)).user_data(TARGET_TAG),
            );
            h
        });
        let level = UnitQuaternion::identity();
        Self {
            world,
            origin,
            robots: handles,
            target,
            params: params.clone(),
            states: vec![VehicleState::hover(params, &level); robots.len()],
            loop_constants: inner_loop::LoopConstants::new(params, cfg.dt),
            target_radius: cfg.target_radius,
            steps: 0,
            rotor_saturated_steps: 0,
            tilt_limited_steps: 0,
            dt: cfg.dt,
            scratch: StepScratch::default(),
            aero: cfg.aero.map(|a| Aero {
                model: a.model(),
                peak: (0.0, None),
                impulse: 0.0,
                steps_in_wake: 0,
                field: AeroField::new(&a, cfg.dt, params.max_tilt),
                sources: Vec::with_capacity(robots.len()),
                forces: vec![AeroSample::default(); robots.len()],
                scratch: Vec::with_capacity(robots.len()),
            }),
        }
    }

    /// The same scene for benchmarking the bare engine: identical bodies and
    /// colliders, each carrying a constant upward force m·g (forces persist
    /// in rapier), stepped by [`Self::step_physics_only`] without the vehicle
    /// model or contact bookkeeping.
    pub fn bare(
        params: &VehicleParams,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
        cfg: &RigidConfig,
    ) -> Self {
        let mut w = Self::new(params, robots, target, cfg);
        for h in &w.robots {
            w.world.bodies[*h].add_force(Vector::new(0.0, 0.0, real(params.mass * GRAVITY)), true);
        }
        w
    }

    /// Sets every robot's linear velocity (m/s, world), e.g. to give a bare
    /// benchmark scene the motion of the controlled one.
    pub fn set_robot_velocities(&mut self, v: &[Vector3<f64>]) {
        for (h, v) in self.robots.iter().zip(v) {
            self.world.bodies[*h].set_linvel(to_engine(v), true);
        }
    }

    /// Sets every robot's angular velocity (rad/s, world), e.g. so a bare
    /// benchmark scene rotates like the controlled one.
    pub fn set_robot_angular_velocities(&mut self, w: &[Vector3<f64>]) {
        for (h, w) in self.robots.iter().zip(w) {
            self.world.bodies[*h].set_angvel(to_engine(w), true);
        }
    }

    /// One rapier step and nothing else (pairs with [`Self::bare`]).
    pub fn step_physics_only(&mut self) {
        self.world.step();
    }

    /// Writes robot positions (m, world) into `out[..min(len)]`.
    pub fn robot_positions(&self, out: &mut [Vector3<f64>]) {
        for (o, h) in out.iter_mut().zip(&self.robots) {
            *o = self.origin.from_engine(self.world.bodies[*h].translation());
        }
    }

    /// Writes robot velocities (m/s, world) into `out[..min(len)]`.
    pub fn robot_velocities(&self, out: &mut [Vector3<f64>]) {
        for (o, h) in out.iter_mut().zip(&self.robots) {
            *o = from_engine(self.world.bodies[*h].linvel());
        }
    }

    /// Writes robot accelerations (m/s², world) into `out[..min(len)]`:
    /// what the actual rotor thrust along the body z axis, the linear drag
    /// and gravity give now (contact forces excluded).
    pub fn robot_accelerations(&self, out: &mut [Vector3<f64>]) {
        let p = &self.params;
        for ((o, h), state) in out.iter_mut().zip(&self.robots).zip(&self.states) {
            let b = state_of(&self.world.bodies[*h], &self.origin);
            let thrust: f64 = state.rotors.actual.iter().sum();
            let force = b.rot_wb * Vector3::z() * thrust - p.drag_coefficient * b.vel_w;
            *o = force / p.mass - Vector3::z() * GRAVITY;
        }
    }

    /// Target position (m, world), if there is a target.
    pub fn target_position(&self) -> Option<Vector3<f64>> {
        self.target
            .map(|h| self.origin.from_engine(self.world.bodies[h].translation()))
    }

    fn body_state(&self, i: usize) -> BodyState {
        state_of(&self.world.bodies[self.robots[i]], &self.origin)
    }

    /// Attitude, body rates and rotor thrusts of robot `i` (panics if `i` is
    /// out of range, like slice indexing).
    pub fn attitude(&self, i: usize) -> AttitudeSample {
        let b = self.body_state(i);
        let q = b.rot_wb.into_inner();
        AttitudeSample {
            quat_wxyz: [q.w, q.i, q.j, q.k],
            omega_b: b.omega_b,
            rotor_thrusts: self.states[i].rotors.actual,
            rotor_commanded: self.states[i].rotors.commanded,
        }
    }

    /// Aerodynamic forces on robot `i` in the last step, when the world has
    /// an `aero` section.
    pub fn aero_forces(&self, i: usize) -> Option<AeroSample> {
        self.aero.as_ref().map(|a| a.forces[i])
    }

    /// (full rebuilds, single-source refreshes) of the downwash candidate
    /// lists, when the world has downwash.
    pub fn aero_counters(&self) -> Option<(u64, u64)> {
        self.aero
            .as_ref()
            .filter(|a| a.field.has_downwash())
            .map(|a| a.field.counters())
    }

    /// Downwash and wind forces for this step, from the bodies' poses and
    /// the rotor thrusts that acted in the last step.
    fn update_aero(&mut self) {
        let Some(a) = &mut self.aero else { return };
        let t = self.steps as f64 * self.dt;
        let wind = if a.field.has_wind() {
            self.params.drag_coefficient * a.field.wind(t)
        } else {
            Vector3::zeros()
        };
        for f in &mut a.forces {
            *f = AeroSample {
                downwash: Vector3::zeros(),
                wind,
            };
        }
        if !a.field.has_downwash() {
            return;
        }
        a.sources.clear();
        for (h, state) in self.robots.iter().zip(&self.states) {
            let rb = &self.world.bodies[*h];
            let z_b = from_engine(*rb.rotation() * Vector::Z);
            a.sources.push(Source {
                pos: self.origin.from_engine(rb.translation()),
                flow: -z_b,
                thrust: state.rotors.actual.iter().sum(),
            });
        }
        a.scratch.clear();
        a.scratch.resize(a.sources.len(), Vector3::zeros());
        a.field.downwash(&a.sources, &mut a.scratch);
        let mut in_wake = false;
        for (i, (f, d)) in a.forces.iter_mut().zip(&a.scratch).enumerate() {
            f.downwash = *d;
            if *d != Vector3::zeros() {
                in_wake = true;
                let m = d.norm();
                a.impulse += m * self.dt;
                if m > a.peak.0 {
                    a.peak = (m, Some((i, t)));
                }
            }
        }
        a.steps_in_wake += u64::from(in_wake);
    }

    /// What the aerodynamics did so far, when the world has them.
    pub fn aero_summary(&self) -> Option<AeroSummary> {
        let a = self.aero.as_ref()?;
        let (rebuilds, refreshes) = a.field.counters();
        Some(AeroSummary {
            model: a.model.clone(),
            peak_downwash_force: a.peak.0,
            peak_downwash_robot: a.peak.1.map(|p| p.0),
            peak_downwash_time: a.peak.1.map(|p| p.1),
            downwash_impulse: a.impulse,
            steps_in_wake_fraction: a.steps_in_wake as f64 / self.steps.max(1) as f64,
            pair_list_rebuilds: rebuilds,
            pair_list_refreshes: refreshes,
        })
    }

    /// One physics step: inner loops for every robot from its velocity
    /// command (missing commands mean hover), apply the wrench plus any
    /// downwash and wind, move the kinematic target to `target_next`, step
    /// rapier. Serial on purpose: spreading the inner loops over rayon's
    /// threads was measured slower on 2 cores (docs/performance.md).
    pub fn step(&mut self, vel_cmds: &[Vector3<f64>], target_next: Option<Vector3<f64>>) {
        if Origin::FLOATING {
            self.recentre();
        }
        self.update_aero();
        // Gather the bodies' states, run every vehicle step at once (in SIMD
        // lane groups, `vehicle::lanes`), then set the wrenches.
        let scratch = &mut self.scratch;
        scratch.bodies.clear();
        scratch.cmds.clear();
        for (i, h) in self.robots.iter().enumerate() {
            scratch.bodies.push(state_of(&self.world.bodies[*h], &self.origin));
            scratch
                .cmds
                .push(vel_cmds.get(i).copied().unwrap_or_else(Vector3::zeros));
        }
        scratch
            .wrenches
            .resize(self.robots.len(), inner_loop::Wrench::default());
        lanes::wrench_all(
            &self.params,
            &self.loop_constants,
            &mut self.states,
            &scratch.bodies,
            &scratch.cmds,
            &mut scratch.wrenches,
        );
        let (mut rotor, mut tilt) = (false, false);
        for (i, ((h, state), w)) in self.robots.iter().zip(&self.states).zip(&scratch.wrenches).enumerate() {
            let rb = &mut self.world.bodies[*h];
            // User forces persist across rapier steps: clear, then set.
            rb.reset_forces(false);
            rb.reset_torques(false);
            // No wake-up: drones are created with can_sleep(false).
            let force = match &self.aero {
                Some(a) => w.force_w + a.forces[i].downwash + a.forces[i].wind,
                None => w.force_w,
            };
            rb.add_force(to_engine(&force), false);
            rb.add_torque(to_engine(&w.torque_w), false);
            rotor |= state.rotor_saturated;
            tilt |= state.tilt_limited;
        }
        self.steps += 1;
        self.rotor_saturated_steps += u64::from(rotor);
        self.tilt_limited_steps += u64::from(tilt);
        if let (Some(h), Some(p)) = (self.target, target_next) {
            self.world.bodies[h].set_next_kinematic_translation(self.origin.to_engine(&p));
        }
        self.world.step();
    }

    /// Moves the floating origin with the swarm (the f32 engine): when the
    /// robots' centroid has drifted past `convert::RECENTRE_DISTANCE` from
    /// the engine's origin, every body is moved by the same whole-metre
    /// shift, so the engine's relative geometry is unchanged.
    fn recentre(&mut self) {
        let n = self.robots.len();
        if n == 0 {
            return;
        }
        let sum = self.robots.iter().fold(Vector3::zeros(), |a, h| {
            a + from_engine(self.world.bodies[*h].translation())
        });
        let Some(shift) = self.origin.recentre(&(sum / n as f64)) else {
            return;
        };
        for h in self.robots.iter().chain(&self.target) {
            let rb = &mut self.world.bodies[*h];
            let t = rb.translation() - shift;
            rb.set_translation(t, false);
        }
    }

    /// The first drone whose body the engine cannot go on from: a
    /// non-finite velocity or body rate, a non-finite force or torque, or a
    /// speed at rapier's caps (`max_linear_velocity`, and π/4 rad per step
    /// for the body rate), which rapier clips silently.
    pub fn first_unphysical(&self) -> Option<(usize, BodyFault)> {
        let params = &self.world.integration_parameters;
        // Just under the caps: a clipped speed lands on them up to rounding.
        let max_lin = wide(params.max_linear_velocity()) * (1.0 - 1e-9);
        let max_ang = std::f64::consts::FRAC_PI_4 / wide(params.dt) * (1.0 - 1e-9);
        let (ix, iy, iz) = self.params.inertia;
        let min_inertia = ix.min(iy).min(iz);
        self.robots.iter().enumerate().find_map(|(i, h)| {
            let b = &self.world.bodies[*h];
            let (v, w) = (from_engine(b.linvel()), from_engine(b.angvel()));
            let (f, tq) = (from_engine(b.user_force()), from_engine(b.user_torque()));
            let finite = |x: &Vector3<f64>| x.iter().all(|c| c.is_finite());
            if !(finite(&v) && finite(&w)) {
                Some((i, BodyFault::NonFiniteVelocity))
            } else if !(finite(&f) && finite(&tq)) {
                Some((i, BodyFault::NonFiniteForce))
            } else if v.norm() >= max_lin
                || w.norm() >= max_ang
                || f.norm() * wide(params.dt) / self.params.mass >= max_lin
                || tq.norm() * wide(params.dt) / min_inertia >= max_ang
            {
                // At a cap, or pushed past one within a step (rapier then
                // clips the speed, or zeroes it when its norm overflows).
                Some((i, BodyFault::SpeedCapped))
            } else {
                None
            }
        })
    }

    /// Fractions of the steps so far in which any drone clamped a rotor
    /// command, and in which any capped its tilt: (rotor, tilt).
    pub fn saturation_fractions(&self) -> (f64, f64) {
        let n = self.steps.max(1) as f64;
        (
            self.rotor_saturated_steps as f64 / n,
            self.tilt_limited_steps as f64 / n,
        )
    }

    fn agent_of(&self, c: ColliderHandle) -> Option<Agent> {
        let tag = self.world.colliders.get(c)?.user_data;
        if tag == TARGET_TAG {
            Some(Agent::Target)
        } else {
            usize::try_from(tag).ok().map(Agent::Robot)
        }
    }

    fn centre_and_radius(&self, a: Agent) -> (Vector3<f64>, f64) {
        match a {
            Agent::Robot(i) => (
                self.origin.from_engine(self.world.bodies[self.robots[i]].translation()),
                self.params.radius,
            ),
            Agent::Target => (
                self.target_position().unwrap_or_else(Vector3::zeros),
                self.target_radius,
            ),
        }
    }

    /// Surface gap of two agents from their current centres (m). Every
    /// collider is a ball, so this is exact and current.
    pub fn gap(&self, a: Agent, b: Agent) -> f64 {
        let (pa, ra) = self.centre_and_radius(a);
        let (pb, rb) = self.centre_and_radius(b);
        surface_gap((pa - pb).norm(), ra, rb)
    }

    /// Calls `f(a, b, gap, pushed)` for every pair the narrow phase holds
    /// after the last step: its exact surface gap and whether the solver
    /// applied a contact impulse to it.
    pub fn for_each_contact_candidate(&self, f: &mut dyn FnMut(Agent, Agent, f64, bool)) {
        for pair in self.world.narrow_phase.contact_pairs() {
            let (Some(x), Some(y)) = (self.agent_of(pair.collider1), self.agent_of(pair.collider2)) else {
                continue;
            };
            f(x, y, self.gap(x, y), pair.total_impulse_magnitude() > 0.0);
        }
    }
}

impl ContactSource for RigidWorld {
    fn contact_label(&self) -> &'static str {
        "engine"
    }

    fn for_each_candidate(&self, f: &mut dyn FnMut(Agent, Agent, f64, bool)) {
        self.for_each_contact_candidate(f);
    }

    fn gap(&self, a: Agent, b: Agent) -> f64 {
        RigidWorld::gap(self, a, b)
    }

    /// The bodies' states gathered at the start of the last step.
    fn velocity_before_step(&self, robot: usize) -> Option<Vector3<f64>> {
        self.scratch.bodies.get(robot).map(|b| b.vel_w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contacts::{ContactEvent, EncounterCounter, TOUCH_GAP};
    use crate::physics::convert::quat_to_engine;

    /// The f32 engine (`--features f32-engine`): bounds that are round-off
    /// in f64 are widened to f32 round-off there, each where it is used.
    const F32: bool = cfg!(feature = "f32-engine");
    use crate::vehicle::params::load_vehicle;
    use std::path::PathBuf;

    /// A rigid world with the run's encounter counting, stepped by hand.
    struct Counted {
        w: RigidWorld,
        counter: EncounterCounter,
        steps: usize,
    }

    impl Counted {
        fn new(w: RigidWorld) -> Self {
            Self {
                w,
                counter: EncounterCounter::new("engine"),
                steps: 0,
            }
        }

        fn step(&mut self, cmds: &[Vector3<f64>], target: Option<Vector3<f64>>) -> Vec<ContactEvent> {
            self.w.step(cmds, target);
            self.steps += 1;
            self.counter.update(self.steps as f64 * cfg().dt, &self.w).to_vec()
        }
    }

    fn vehicle(name: &str) -> VehicleParams {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("vehicles").join(name);
        load_vehicle(&p).expect("shipped vehicle loads")
    }

    fn cfg() -> RigidConfig {
        RigidConfig::default()
    }

    fn steps(s: f64) -> usize {
        (s / cfg().dt).round() as usize
    }

    #[test]
    fn body_mass_and_inertia_are_the_params() {
        for name in ["crazyflie.ron", "x500.ron"] {
            let p = vehicle(name);
            let w = RigidWorld::new(&p, &[Vector3::zeros()], None, &cfg());
            let rb = &w.world.bodies[w.robots[0]];
            let rel = if F32 { 1e-7 } else { 1e-12 };
            assert!((wide(rb.mass()) - p.mass).abs() <= rel * p.mass, "{}", rb.mass());
            let i = rb.mass_properties().local_mprops.principal_inertia();
            let (ix, iy, iz) = p.inertia;
            for (got, want) in [(i.x, ix), (i.y, iy), (i.z, iz)] {
                let (got, rel) = (wide(got), if F32 { 1e-6 } else { 1e-9 });
                assert!((got - want).abs() <= rel * want, "{got} vs {want}");
            }
        }
    }

    /// Hover from rest with v_cmd = 0 for 3 s.
    fn hover(p: &VehicleParams, start: Vector3<f64>) -> (f64, f64) {
        let mut w = RigidWorld::new(p, &[start], None, &cfg());
        for _ in 0..steps(3.0) {
            w.step(&[Vector3::zeros()], None);
        }
        let mut pos = [Vector3::zeros()];
        w.robot_positions(&mut pos);
        let thrust: f64 = w.attitude(0).rotor_thrusts.iter().sum();
        ((pos[0] - start).norm(), thrust / (p.mass * GRAVITY))
    }

    #[test]
    fn crazyflie_hovers_in_place_at_weight() {
        let p = vehicle("crazyflie.ron");
        let (err, ratio) = hover(&p, Vector3::new(0.0, 0.0, 1.0));
        eprintln!("crazyflie hover: drift {err:.3e} m, thrust/weight {ratio:.9}");
        // Measured: drift 0.0 m, thrust = weight to the last digits; the
        // bounds are round-off, so any bias in the hover feed-forward or the
        // gravity compensation fails them. In f32 thrust and weight cancel
        // only to f32 round-off, |Δa| ≤ 2ε g ≈ 2.3e-6 m/s², a drift of at
        // most ½ Δa t² ≈ 1e-5 m in 3 s (measured 9.1e-7 m), and the loop
        // holds the thrust at the f32 weight (measured 1 + 1.2e-7).
        let (drift, off) = if F32 { (1e-5, 1e-6) } else { (1e-9, 1e-9) };
        assert!(err < drift, "drift {err}");
        assert!((ratio - 1.0).abs() < off, "ratio {ratio}");
        let p = vehicle("x500.ron");
        let (err, ratio) = hover(&p, Vector3::new(0.0, 0.0, 1.0));
        eprintln!("x500 hover: drift {err:.3e} m, thrust/weight {ratio:.9}");
        assert!(
            err < drift && (ratio - 1.0).abs() < off,
            "x500: drift {err}, ratio {ratio}"
        );
    }

    struct StepResponse {
        settling: f64,
        overshoot: f64,
        max_tilt: f64,
        displacement: Vector3<f64>,
        /// No rotor command had to be clamped (the mixer's request was
        /// always inside the thrust range).
        rotors_in_limits: bool,
    }

    /// Velocity step `v_step` at t = 0 from hover at `start`, flown for `secs`.
    /// Settling and overshoot are measured along the step direction.
    fn velocity_step(p: &VehicleParams, start: Vector3<f64>, v_step: Vector3<f64>, secs: f64) -> StepResponse {
        let mut w = RigidWorld::new(p, &[start], None, &cfg());
        let dir = v_step.normalize();
        let (mut settling, mut peak, mut max_tilt, mut ok) = (0.0, 0.0f64, 0.0f64, true);
        let mut vel = [Vector3::zeros()];
        for k in 1..=steps(secs) {
            w.step(&[v_step], None);
            w.robot_velocities(&mut vel);
            let along = vel[0].dot(&dir);
            peak = peak.max(along);
            if (vel[0] - v_step).norm() > 0.05 * v_step.norm() {
                settling = k as f64 * cfg().dt;
            }
            let a = w.attitude(0);
            let q = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                a.quat_wxyz[0],
                a.quat_wxyz[1],
                a.quat_wxyz[2],
                a.quat_wxyz[3],
            ));
            max_tilt = max_tilt.max((q * Vector3::z()).z.clamp(-1.0, 1.0).acos());
            ok &= !w.states[0].rotor_saturated;
        }
        let mut pos = [Vector3::zeros()];
        w.robot_positions(&mut pos);
        StepResponse {
            settling,
            overshoot: (peak - v_step.norm()) / v_step.norm(),
            max_tilt,
            displacement: pos[0] - start,
            rotors_in_limits: ok,
        }
    }

    /// Velocity-step bounds: 5 % settling time < 1.5 s (a first-order loop
    /// with Kv = 4 settles in 3/Kv = 0.75 s; the rest is attitude and rotor
    /// lag) and overshoot < 10 %; rotor thrusts stay within their limits.
    #[test]
    fn crazyflie_tracks_a_velocity_step() {
        let p = vehicle("crazyflie.ron");
        let r = velocity_step(&p, Vector3::new(0.0, 0.0, 1.0), Vector3::new(1.0, 0.0, 0.0), 3.0);
        eprintln!(
            "crazyflie 1 m/s x step: settling {:.3} s, overshoot {:.2} %, max tilt {:.2}°",
            r.settling,
            100.0 * r.overshoot,
            r.max_tilt.to_degrees()
        );
        assert!(r.settling < 1.5, "settling {}", r.settling);
        assert!(r.overshoot < 0.10, "overshoot {}", r.overshoot);
        assert!(r.max_tilt <= p.max_tilt + 0.02, "tilt {}", r.max_tilt);
        assert!(r.rotors_in_limits);

        let p = vehicle("x500.ron");
        let r = velocity_step(&p, Vector3::new(0.0, 0.0, 1.0), Vector3::new(1.0, 0.0, 0.0), 3.0);
        eprintln!(
            "x500 1 m/s x step: settling {:.3} s, overshoot {:.2} %, max tilt {:.2}°",
            r.settling,
            100.0 * r.overshoot,
            r.max_tilt.to_degrees()
        );
        assert!(r.settling < 1.5 && r.overshoot < 0.10 && r.rotors_in_limits);
    }

    /// A vertical velocity step against the closed form of the loop it
    /// flies: level attitude, so v̇ = T/m − g − (d/m) v, the thrust command
    /// m (K_v (v_c − v) + g + (d/m) v) reached through the rotors' lag
    /// Ṫ = (T_cmd − T)/τ. In the errors e = v − v_c, f = T/m − g − (d/m) v_c:
    /// ė = f − c e, ḟ = (−(K_v − c) e − f)/τ, c = d/m; characteristic
    /// s² + (1/τ + c) s + K_v/τ (for the Crazyflie roots −4.35 and −45.95
    /// 1/s; with K_v = 3, −3.18: the velocity at 0.5 s then differs by 6 %
    /// of the step). The whole response must match to 0.5 % of the step.
    #[test]
    fn a_vertical_velocity_step_follows_the_loops_closed_form() {
        // K_v as documented in each file (1/s), written here, not read back
        // from the loop under test.
        for (name, kv) in [("crazyflie.ron", 4.0), ("x500.ron", 3.0)] {
            let p = vehicle(name);
            let (tau, c) = (p.rotor_time_constant, p.drag_coefficient / p.mass);
            let vc = 0.3;
            let b = 1.0 / tau + c;
            let disc = (b * b - 4.0 * kv / tau).sqrt();
            let (s1, s2) = ((-b + disc) / 2.0, (-b - disc) / 2.0);
            let (e0, f0) = (-vc, -c * vc);
            let de0 = f0 - c * e0;
            let beta = (de0 - s1 * e0) / (s2 - s1);
            let alpha = e0 - beta;
            let mut w = RigidWorld::new(&p, &[Vector3::new(0.0, 0.0, 1.0)], None, &cfg());
            let mut vel = [Vector3::zeros()];
            let mut worst = 0.0f64;
            for k in 1..=steps(2.0) {
                w.step(&[Vector3::new(0.0, 0.0, vc)], None);
                w.robot_velocities(&mut vel);
                let t = k as f64 * cfg().dt;
                let model = vc + alpha * (s1 * t).exp() + beta * (s2 * t).exp();
                worst = worst.max((vel[0].z - model).abs());
                assert!(vel[0].x.abs() + vel[0].y.abs() < 1e-9, "{name}: {vel:?}");
            }
            eprintln!("{name} vertical step: roots {s1:.3} {s2:.3}, worst |v − model| {worst:.3e} m/s");
            assert!(worst < 0.005 * vc, "{name}: worst {worst} m/s");
        }
    }

    #[test]
    fn one_kilometre_out_flies_like_the_origin() {
        let p = vehicle("crazyflie.ron");
        let v = Vector3::new(1.0, -0.5, 0.3);
        let here = velocity_step(&p, Vector3::zeros(), v, 2.0);
        let far = velocity_step(&p, Vector3::new(1000.0, 1000.0, 1000.0), v, 2.0);
        let d = (here.displacement - far.displacement).norm();
        eprintln!("1 km precision: displacement difference {d:.3e} m");
        assert!(d < 1e-6, "{d}");
        let (h0, _) = hover(&p, Vector3::zeros());
        let (h1, _) = hover(&p, Vector3::new(1000.0, 1000.0, 1000.0));
        assert!((h0 - h1).abs() < 1e-6);
    }

    /// The f32 engine's floating origin follows a long flight: 3 m/s along
    /// x for 25 s (≈ 74 m) re-centres the engine at least twice, and the
    /// world track stays continuous through every re-centring (each step's
    /// move equals the mean velocity × dt to f32 round-off; a shift of the
    /// bodies without the origin, or of the origin the wrong way, is a
    /// 32 m jump) and ends at the commanded speed.
    #[cfg(feature = "f32-engine")]
    #[test]
    fn the_floating_origin_follows_a_long_flight_without_a_jump() {
        let p = vehicle("crazyflie.ron");
        let mut w = RigidWorld::new(&p, &[Vector3::new(0.0, 0.0, 1.0)], None, &cfg());
        let v_cmd = Vector3::new(3.0, 0.0, 0.0);
        let (mut pos, mut vel) = ([Vector3::zeros()], [Vector3::zeros()]);
        w.robot_positions(&mut pos);
        let (mut last_p, mut last_v) = (pos[0], vel[0]);
        let mut worst = 0.0f64;
        for _ in 0..steps(25.0) {
            w.step(&[v_cmd], None);
            w.robot_positions(&mut pos);
            w.robot_velocities(&mut vel);
            let moved = pos[0] - last_p;
            // rapier moves the body with each substep's velocity; the mean
            // of the step's end velocities is within its change of those.
            let slack = (vel[0] - last_v).norm() * cfg().dt;
            worst = worst.max((moved - 0.5 * (vel[0] + last_v) * cfg().dt).norm() - slack);
            (last_p, last_v) = (pos[0], vel[0]);
        }
        let origin = w.origin.position();
        eprintln!(
            "floating origin after 25 s at 3 m/s: {origin}, robot at {}, worst step error {worst:e} m",
            pos[0]
        );
        assert!(origin.x >= 64.0, "the origin did not follow: {origin}");
        assert!(
            (pos[0].x - origin.x).abs() <= crate::physics::convert::RECENTRE_DISTANCE + 1.0,
            "engine position {} from the origin",
            pos[0].x - origin.x
        );
        assert!(worst < 1e-4, "a jump in the track: {worst} m");
        assert!((vel[0] - v_cmd).norm() < 1e-3, "velocity {}", vel[0]);
    }

    /// Two drones flown at ±`speed` along x, centres offset by `dy`, for `secs`.
    fn fly_pair(p: &VehicleParams, dy: f64, speed: f64, secs: f64, cfg: &RigidConfig) -> Vec<ContactEvent> {
        let robots = [Vector3::new(-0.5, 0.0, 1.0), Vector3::new(0.5, dy, 1.0)];
        let mut w = Counted::new(RigidWorld::new(p, &robots, None, cfg));
        let cmds = [Vector3::new(speed, 0.0, 0.0), Vector3::new(-speed, 0.0, 0.0)];
        let mut all = Vec::new();
        for _ in 0..steps(secs) {
            let ev = w.step(&cmds, None);
            for e in &ev {
                // Counted at real touch: at most one step of closing since detection.
                let gap = w.w.gap(e.a, e.b);
                assert!(gap <= 2.0 * speed * cfg.dt + 1e-4, "gap {gap} at {e:?}");
            }
            all.extend(ev);
        }
        all
    }

    #[test]
    fn head_on_pair_counts_one_contact() {
        let p = vehicle("crazyflie.ron");
        let ev = fly_pair(&p, 0.0, 1.0, 2.0, &cfg());
        eprintln!("head-on events: {ev:?}");
        assert_eq!(ev.len(), 1, "{ev:?}");
        assert_eq!((ev[0].a, ev[0].b), (Agent::Robot(0), Agent::Robot(1)));
        // A short prediction distance changes the solver, not the count.
        let short = RigidConfig {
            engine: EngineSettings {
                prediction_distance: Some(0.002),
                ..EngineSettings::default()
            },
            ..cfg()
        };
        assert_eq!(fly_pair(&p, 0.0, 1.0, 2.0, &short).len(), 1);
    }

    /// `solver_iterations` reaches rapier: it splits each step into n
    /// substeps of symplectic Euler (h = dt/n), so the first step of free
    /// fall from rest drops g h² (1 + 2 + … + n) = g dt² (n + 1)/(2n) —
    /// 1, 0.75, 0.625 and 0.5625 g dt² for n = 1, 2, 4 (the default), 8.
    #[test]
    fn solver_iterations_are_the_substeps_of_free_fall() {
        let p = vehicle("crazyflie.ron");
        for n in [1usize, 2, 4, 8] {
            let cfg = RigidConfig {
                engine: EngineSettings {
                    solver_iterations: Some(n),
                    ..EngineSettings::default()
                },
                ..cfg()
            };
            // No user force on a `new` world before its first `step`: free fall.
            let mut w = RigidWorld::new(&p, &[Vector3::new(0.0, 0.0, 1.0)], None, &cfg);
            w.step_physics_only();
            let mut pos = [Vector3::zeros()];
            w.robot_positions(&mut pos);
            let dt = cfg.dt;
            let want = -GRAVITY * dt * dt * (n as f64 + 1.0) / (2.0 * n as f64);
            let dz = pos[0].z - 1.0;
            assert!(
                (dz - want).abs() <= 1e-5 * want.abs(),
                "n = {n}: dz {dz:e}, closed form {want:e}"
            );
        }
    }

    /// `ccd` reaches rapier: a drone shot at 200 m/s at a 1 cm target moves
    /// 0.2 m per 1 ms step, and its centre lands 0.1 m before and 0.1 m past
    /// the target's, outside their overlap (r + r_t = 0.065 m) and the 2 cm
    /// prediction distance, so a discrete step jumps the obstacle; CCD
    /// finds the time of impact within the step and stops it on the near
    /// side.
    #[test]
    fn ccd_stops_a_fast_drone_tunnelling_through_a_small_target() {
        let p = vehicle("crazyflie.ron");
        assert!(
            p.radius + 0.01 + DEFAULT_PREDICTION_DISTANCE < 0.1,
            "radius {}",
            p.radius
        );
        let fly = |ccd: bool| {
            let cfg = RigidConfig {
                target_radius: 0.01,
                engine: EngineSettings {
                    ccd: Some(ccd),
                    ..EngineSettings::default()
                },
                ..cfg()
            };
            let target = Vector3::new(0.0, 0.0, 1.0);
            let mut w = RigidWorld::bare(&p, &[Vector3::new(-1.1, 0.0, 1.0)], Some(target), &cfg);
            w.set_robot_velocities(&[Vector3::new(200.0, 0.0, 0.0)]);
            let mut pos = [Vector3::zeros()];
            for _ in 0..20 {
                w.step_physics_only();
            }
            w.robot_positions(&mut pos);
            pos[0].x
        };
        let (off, on) = (fly(false), fly(true));
        eprintln!("200 m/s at a 1 cm target: x after 20 steps {off:.3} m without CCD, {on:.3} m with");
        assert!(off > 2.0, "without CCD the drone should pass through: x = {off}");
        assert!(on < 0.0, "with CCD the drone must stay on the near side: x = {on}");
    }

    #[test]
    fn attitude_recovers_from_a_spin() {
        let p = vehicle("crazyflie.ron");
        let mut w = RigidWorld::new(&p, &[Vector3::new(0.0, 0.0, 1.0)], None, &cfg());
        let h = w.robots[0];
        w.world.bodies[h].set_angvel(Vector::new(3.0, -2.0, 5.0), true);
        for _ in 0..steps(1.5) {
            w.step(&[Vector3::zeros()], None);
        }
        let b = w.body_state(0);
        let tilt = (b.rot_wb * Vector3::z()).z.clamp(-1.0, 1.0).acos();
        let yaw = inner_loop::yaw_of(&b.rot_wb);
        eprintln!(
            "spin recovery after 1.5 s: tilt {tilt:.2e} rad, yaw {yaw:.2e} rad, |ω| {:.2e}",
            b.omega_b.norm()
        );
        assert!(tilt < 1e-2 && yaw.abs() < 2e-2 && b.omega_b.norm() < 0.05);
    }

    /// A slow approach: rapier's speculative contact stops the pair with the
    /// surfaces a hair apart (dist > 0), yet they are in contact and pushing.
    /// That counts, once.
    #[test]
    fn a_slow_touch_that_rapier_stops_short_counts_once() {
        let p = vehicle("crazyflie.ron");
        let mut closest = f64::INFINITY;
        let mut min_dist = f64::INFINITY;
        let robots = [Vector3::new(-0.1, 0.0, 1.0), Vector3::new(0.1, 0.0, 1.0)];
        let mut w = Counted::new(RigidWorld::new(&p, &robots, None, &cfg()));
        let toward = [Vector3::new(0.05, 0.0, 0.0), Vector3::new(-0.05, 0.0, 0.0)];
        let mut n = 0;
        for _ in 0..steps(3.0) {
            n += w.step(&toward, None).len();
            closest = closest.min(w.w.gap(Agent::Robot(0), Agent::Robot(1)));
            for pair in w.w.world.narrow_phase.contact_pairs() {
                if let Some((_, c)) = pair.find_deepest_contact() {
                    min_dist = min_dist.min(wide(c.dist));
                }
            }
        }
        // The manifold's own distance never reflects the touch (stale), which
        // is why counting uses the centre gap.
        eprintln!("slow touch: closest surface gap {closest:e} m, deepest manifold dist {min_dist:e} m, {n} events");
        assert!(closest < TOUCH_GAP, "the pair never reached contact: gap {closest}");
        assert_eq!(n, 1);
    }

    #[test]
    fn near_misses_count_nothing() {
        let p = vehicle("crazyflie.ron");
        // Surfaces 5 cm apart, and 5 mm apart (inside rapier's prediction distance).
        for gap in [0.05, 0.005] {
            let ev = fly_pair(&p, 2.0 * p.radius + gap, 1.0, 2.0, &cfg());
            assert!(ev.is_empty(), "gap {gap}: {ev:?}");
        }
    }

    #[test]
    fn separated_pair_counts_again() {
        let p = vehicle("crazyflie.ron");
        let robots = [Vector3::new(-0.3, 0.0, 1.0), Vector3::new(0.3, 0.0, 1.0)];
        let mut w = Counted::new(RigidWorld::new(&p, &robots, None, &cfg()));
        let toward = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        let apart = [toward[1], toward[0]];
        let mut n = 0;
        for (phase, secs) in [(toward, 1.0), (apart, 0.5), (toward, 2.0)] {
            for _ in 0..steps(secs) {
                n += w.step(&phase, None).len();
            }
        }
        assert_eq!(n, 2);
    }

    #[test]
    fn kinematic_target_hits_a_hovering_drone_once() {
        let p = vehicle("crazyflie.ron");
        let mut w = Counted::new(RigidWorld::new(
            &p,
            &[Vector3::new(0.0, 0.0, 1.0)],
            Some(Vector3::new(-1.0, 0.0, 1.0)),
            &cfg(),
        ));
        let mut ev = Vec::new();
        for k in 1..=steps(1.5) {
            let x = -1.0 + 1.0 * k as f64 * cfg().dt;
            ev.extend(w.step(&[Vector3::zeros()], Some(Vector3::new(x, 0.0, 1.0))));
        }
        assert_eq!(ev.len(), 1, "{ev:?}");
        assert_eq!((ev[0].a, ev[0].b), (Agent::Robot(0), Agent::Target));
        let tp = w.w.target_position().expect("target");
        assert!((tp.x - 0.5).abs() < 1e-9, "{tp}");
    }

    #[test]
    fn bare_scene_matches_and_steps() {
        let p = vehicle("crazyflie.ron");
        let robots: Vec<_> = (0..8).map(|i| Vector3::new(i as f64, 0.0, 1.0)).collect();
        let mut w = RigidWorld::bare(&p, &robots, Some(Vector3::new(0.0, 5.0, 1.0)), &cfg());
        for _ in 0..100 {
            w.step_physics_only();
        }
        let mut pos = vec![Vector3::zeros(); 8];
        w.robot_positions(&mut pos);
        for (a, b) in pos.iter().zip(&robots) {
            assert!((a - b).norm() < 1e-3, "{a} vs {b}");
        }
    }

    /// On a tilted body (body and world frames differ) the angular velocity
    /// set in the world frame reads back as body rates Rᵀω and, through the
    /// recorded attitude, as ω again (the benchmark's conversion).
    #[test]
    fn angular_velocity_is_set_and_read_back_in_the_world_frame() {
        let p = vehicle("crazyflie.ron");
        let mut w = RigidWorld::bare(&p, &[Vector3::new(0.0, 0.0, 1.0)], None, &cfg());
        let tilt = UnitQuaternion::from_euler_angles(0.4, -0.3, 1.1);
        w.world.bodies[w.robots[0]].set_rotation(quat_to_engine(&tilt), true);
        let tol = if F32 { 1e-6 } else { 1e-12 };
        let omega = Vector3::new(0.3, -1.2, 0.7);
        w.set_robot_angular_velocities(&[omega]);
        let a = w.attitude(0);
        assert!((a.omega_b - tilt.inverse() * omega).norm() < tol, "{}", a.omega_b);
        let recorded = crate::record::RobotAttitude {
            quaternion: a.quat_wxyz,
            omega_b: a.omega_b,
            rotor_thrusts: a.rotor_thrusts,
            vel_cmd: Vector3::zeros(),
        };
        assert!((recorded.omega_world() - omega).norm() < tol);
    }

    #[test]
    fn bare_bodies_spin_at_the_set_angular_velocity() {
        let p = vehicle("crazyflie.ron");
        let robots = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(2.0, 0.0, 1.0)];
        let mut w = RigidWorld::bare(&p, &robots, None, &cfg());
        // A spin about the principal z axis is torque-free and steady.
        w.set_robot_angular_velocities(&[Vector3::new(0.0, 0.0, 2.0), Vector3::new(0.0, 0.0, -1.0)]);
        for _ in 0..100 {
            w.step_physics_only();
        }
        // f32: each of the 100 steps rounds the rotation by ≲ 2ε (measured
        // 5.3e-6 rad in all).
        let tol = if F32 { 200.0 * f64::from(f32::EPSILON) } else { 1e-6 };
        for (i, rate) in [2.0, -1.0].into_iter().enumerate() {
            let yaw = inner_loop::yaw_of(&w.body_state(i).rot_wb);
            assert!((yaw - rate * 0.1).abs() < tol, "robot {i}: yaw {yaw}");
        }
    }

    /// Round 5 (issue 29 item 4). `robot_accelerations` is the documented
    /// sum: actual rotor thrust along the body z axis, linear drag, gravity.
    /// A new world's rotors are at hover thrust m g (per rotor m g / 4);
    /// with the body tilted by R and moving at v that is
    /// a = g R ẑ − (d/m) v − g ẑ, written out here.
    #[test]
    fn accelerations_are_thrust_along_the_body_axis_drag_and_gravity() {
        let p = vehicle("crazyflie.ron");
        let robots = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(3.0, 0.0, 1.0)];
        let mut w = RigidWorld::new(&p, &robots, None, &cfg());
        let thrust: f64 = w.attitude(0).rotor_thrusts.iter().sum();
        assert!((thrust - p.mass * GRAVITY).abs() < 1e-12, "{thrust}");
        let mut acc = [Vector3::repeat(9.0); 2];
        w.robot_accelerations(&mut acc);
        for a in &acc {
            assert!(a.norm() < 1e-12, "hover at rest: {a}");
        }
        let tilt = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7);
        w.world.bodies[w.robots[1]].set_rotation(quat_to_engine(&tilt), true);
        let v = [Vector3::new(0.5, -1.0, 2.0), Vector3::new(-3.0, 1.5, 0.25)];
        w.set_robot_velocities(&v);
        w.robot_accelerations(&mut acc);
        let c = p.drag_coefficient / p.mass;
        let want0 = -c * v[0];
        let want1 = GRAVITY * (tilt * Vector3::z()) - c * v[1] - GRAVITY * Vector3::z();
        let tol = if F32 { 1e-5 } else { 1e-12 };
        assert!((acc[0] - want0).norm() < tol, "{} vs {want0}", acc[0]);
        assert!((acc[1] - want1).norm() < tol, "{} vs {want1}", acc[1]);
        // The velocities read back are the ones set; before the first step
        // nothing was gathered, after it the start-of-step velocities are.
        let mut vel = [Vector3::zeros(); 2];
        w.robot_velocities(&mut vel);
        assert_eq!(vel, v);
        assert_eq!(ContactSource::velocity_before_step(&w, 0), None);
        w.step(&[], None);
        assert_eq!(ContactSource::velocity_before_step(&w, 0), Some(v[0]));
        assert_eq!(ContactSource::velocity_before_step(&w, 1), Some(v[1]));
        assert_eq!(ContactSource::velocity_before_step(&w, 2), None);
    }

    /// `first_unphysical` at rapier's caps, per the doc: a speed at
    /// `max_linear_velocity` (400 m/s) or a body rate at π/4 rad per step,
    /// or a force or torque that reaches one of them within a step
    /// (|F| dt / m, |τ| dt / I_min), is flagged, from just under the cap
    /// (the clip lands on it up to rounding: 1e-12 of it); 1 % under is
    /// not. Non-finite velocity comes before non-finite force, and the
    /// first robot (in index order) with a fault is named.
    #[test]
    fn engine_caps_and_non_finite_states_are_flagged_at_the_documented_thresholds() {
        let p = vehicle("crazyflie.ron");
        let dt = cfg().dt;
        let (ix, iy, iz) = p.inertia;
        let i_min = ix.min(iy).min(iz);
        let max_lin = 400.0;
        let max_ang = std::f64::consts::FRAC_PI_4 / dt;
        let fresh = || {
            RigidWorld::new(
                &p,
                &[Vector3::new(0.0, 0.0, 1.0), Vector3::new(5.0, 0.0, 1.0)],
                None,
                &cfg(),
            )
        };
        let w = fresh();
        assert_eq!(w.first_unphysical(), None);
        let near = 1.0 - 1e-12;
        let under = 0.99;
        let dir = Vector3::new(0.6, 0.0, -0.8);
        for (scale, want) in [(1.0, true), (near, true), (under, false)] {
            let flagged = |w: &RigidWorld| match w.first_unphysical() {
                None => false,
                Some((1, BodyFault::SpeedCapped)) => true,
                other => panic!("{other:?}"),
            };
            let mut w = fresh();
            w.world.bodies[w.robots[1]].set_linvel(to_engine(&(dir * max_lin * scale)), true);
            assert_eq!(flagged(&w), want, "linear speed {scale} of the cap");
            let mut w = fresh();
            w.world.bodies[w.robots[1]].set_angvel(to_engine(&(dir * max_ang * scale)), true);
            assert_eq!(flagged(&w), want, "body rate {scale} of the cap");
            let mut w = fresh();
            let f = dir * (max_lin * p.mass / dt * scale);
            w.world.bodies[w.robots[1]].add_force(to_engine(&f), true);
            assert_eq!(flagged(&w), want, "force {scale} of the cap");
            let mut w = fresh();
            let tq = dir * (max_ang * i_min / dt * scale);
            w.world.bodies[w.robots[1]].add_torque(to_engine(&tq), true);
            assert_eq!(flagged(&w), want, "torque {scale} of the cap");
        }
        let nan = Vector3::new(0.0, f64::NAN, 0.0);
        let mut w = fresh();
        w.world.bodies[w.robots[1]].set_linvel(to_engine(&nan), true);
        assert_eq!(w.first_unphysical(), Some((1, BodyFault::NonFiniteVelocity)));
        let mut w = fresh();
        w.world.bodies[w.robots[1]].set_angvel(to_engine(&nan), true);
        assert_eq!(w.first_unphysical(), Some((1, BodyFault::NonFiniteVelocity)));
        let mut w = fresh();
        w.world.bodies[w.robots[1]].add_force(to_engine(&nan), true);
        assert_eq!(w.first_unphysical(), Some((1, BodyFault::NonFiniteForce)));
        w.world.bodies[w.robots[1]].set_linvel(to_engine(&nan), true);
        assert_eq!(w.first_unphysical(), Some((1, BodyFault::NonFiniteVelocity)));
        let mut w = fresh();
        w.world.bodies[w.robots[1]].add_torque(to_engine(&nan), true);
        assert_eq!(w.first_unphysical(), Some((1, BodyFault::NonFiniteForce)));
        w.world.bodies[w.robots[0]].set_linvel(to_engine(&(dir * max_lin)), true);
        assert_eq!(w.first_unphysical(), Some((0, BodyFault::SpeedCapped)));
    }

    /// The saturation fractions are the shares of steps in which any drone
    /// clamped a rotor (resp. capped its tilt), counted here from each
    /// drone's flags after every step: drone 1 starts rolled by 1 rad (the
    /// roll error saturates single rotors while it rights itself), then
    /// drone 0 dashes at 5 m/s sideways (the tilt cap); a hovering pair
    /// saturates nothing.
    #[test]
    fn saturation_fractions_are_the_shares_of_steps_any_drone_saturated() {
        let p = vehicle("crazyflie.ron");
        let robots = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(3.0, 0.0, 1.0)];
        let mut w = RigidWorld::new(&p, &robots, None, &cfg());
        assert_eq!(w.saturation_fractions(), (0.0, 0.0));
        for _ in 0..200 {
            w.step(&[Vector3::zeros(); 2], None);
        }
        assert_eq!(w.saturation_fractions(), (0.0, 0.0));
        let mut w = RigidWorld::new(&p, &robots, None, &cfg());
        let rolled = UnitQuaternion::from_scaled_axis(Vector3::new(1.0, 0.0, 0.0));
        w.world.bodies[w.robots[1]].set_rotation(quat_to_engine(&rolled), true);
        let (mut rotor, mut tilt) = (0u32, 0u32);
        let n = 600;
        for k in 0..n {
            let dash = if k < 300 {
                Vector3::zeros()
            } else {
                Vector3::new(5.0, 0.0, 0.0)
            };
            w.step(&[dash, Vector3::zeros()], None);
            rotor += u32::from(w.states.iter().any(|s| s.rotor_saturated));
            tilt += u32::from(w.states.iter().any(|s| s.tilt_limited));
        }
        assert!(rotor > 5 && rotor < 300 && tilt > 10 && tilt < n, "{rotor} {tilt}");
        let (fr, ft) = w.saturation_fractions();
        assert_eq!(fr, f64::from(rotor) / f64::from(n), "{fr}");
        assert_eq!(ft, f64::from(tilt) / f64::from(n), "{ft}");
    }

    /// `pushed` is whether the solver applied an impulse: two drones at
    /// rest 0.5 mm apart (inside the prediction distance, so the narrow
    /// phase holds the pair) are offered with their exact gap, unpushed;
    /// driven into each other they are pushed.
    #[test]
    fn a_resting_pair_inside_the_prediction_distance_is_offered_unpushed() {
        let p = vehicle("crazyflie.ron");
        let gap = 0.0005;
        let d = 2.0 * p.radius + gap;
        let robots = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(d, 0.0, 1.0)];
        let mut w = RigidWorld::new(&p, &robots, None, &cfg());
        w.step(&[Vector3::zeros(); 2], None);
        let mut seen = Vec::new();
        w.for_each_contact_candidate(&mut |a, b, g, pushed| seen.push((a, b, g, pushed)));
        assert_eq!(seen.len(), 1, "{seen:?}");
        let (a, b, g, pushed) = seen[0];
        assert_eq!((a, b), (Agent::Robot(0), Agent::Robot(1)));
        assert!((g - gap).abs() < 1e-6, "{g}");
        assert!(!pushed);
        assert_eq!(w.contact_label(), "engine");
        // Closing at 1 m/s, the 0.5 mm close within the step: pushed.
        let mut w = RigidWorld::new(&p, &robots, None, &cfg());
        w.set_robot_velocities(&[Vector3::new(0.5, 0.0, 0.0), Vector3::new(-0.5, 0.0, 0.0)]);
        w.step(&[], None);
        let mut pushed = Vec::new();
        w.for_each_contact_candidate(&mut |_, _, _, p| pushed.push(p));
        assert_eq!(pushed, vec![true]);
    }

    /// The summary's `engine` block: none for rapier's defaults in the f64
    /// engine; any setting gives the block with the others resolved to
    /// rapier's defaults (4 iterations, CCD off, 0.02 m).
    #[test]
    fn engine_summary_resolves_unset_fields_to_rapiers_defaults() {
        let precision = if F32 { "f32" } else { "f64" };
        let default = EngineSettings::default().summary();
        if F32 {
            assert!(default.is_some());
        } else {
            assert_eq!(default, None);
        }
        let s = EngineSettings {
            ccd: Some(true),
            ..EngineSettings::default()
        };
        assert_eq!(
            s.summary(),
            Some(EngineSummary {
                solver_iterations: 4,
                ccd: true,
                prediction_distance: 0.02,
                precision,
            })
        );
        let s = EngineSettings {
            solver_iterations: Some(9),
            prediction_distance: Some(0.005),
            ccd: None,
        };
        assert_eq!(
            s.summary(),
            Some(EngineSummary {
                solver_iterations: 9,
                ccd: false,
                prediction_distance: 0.005,
                precision,
            })
        );
    }

    /// Downwash with the Crazyflie's wake constants (docs/aero.md), still air.
    fn downwash_only() -> AeroConfig {
        let a = 4.0 * std::f64::consts::PI * 0.0231f64.powi(2);
        AeroConfig {
            downwash: Some(crate::aero::downwash::DownwashParams {
                air_density: 1.225,
                rotor_disk_area: a,
                drag_area: 1.18 * a,
                spread: 0.2,
                range: 1.5,
            }),
            wind: crate::aero::wind::WindModel::None,
        }
    }

    /// `aero_counters` is (full rebuilds, single-source refreshes) of the
    /// downwash pair lists (aero::field's contract), and `None` without
    /// downwash. A stacked hovering pair: the first step builds the lists
    /// (1, 0) — a rebuild refreshes every list but counts no refresh;
    /// turning the upper drone's thrust axis by 0.2 rad (more than the
    /// 0.1 rad angle skin) refreshes its list alone (1, 1); moving the
    /// lower one by 0.3 m (more than half the 0.1 m skin) rebuilds (2, 1).
    #[test]
    fn aero_counters_count_the_pair_list_rebuilds_and_refreshes() {
        let p = vehicle("crazyflie.ron");
        let robots = [Vector3::new(0.0, 0.0, 1.3), Vector3::new(0.0, 0.0, 1.0)];
        let mut still = RigidWorld::new(&p, &robots, None, &cfg());
        still.step(&[Vector3::zeros(); 2], None);
        assert_eq!(still.aero_counters(), None, "no aero section");
        let windy = RigidConfig {
            aero: Some(AeroConfig {
                downwash: None,
                wind: crate::aero::wind::WindModel::Constant(Vector3::new(1.0, 0.0, 0.0)),
            }),
            ..cfg()
        };
        let mut still = RigidWorld::new(&p, &robots, None, &windy);
        still.step(&[Vector3::zeros(); 2], None);
        assert_eq!(still.aero_counters(), None, "wind only: no pair lists");

        let aero = RigidConfig {
            aero: Some(downwash_only()),
            ..cfg()
        };
        let mut w = RigidWorld::new(&p, &robots, None, &aero);
        w.step(&[Vector3::zeros(); 2], None);
        assert_eq!(w.aero_counters(), Some((1, 0)), "first step: one build");
        let turned = UnitQuaternion::from_scaled_axis(Vector3::new(0.2, 0.0, 0.0));
        w.world.bodies[w.robots[0]].set_rotation(quat_to_engine(&turned), true);
        w.step(&[Vector3::zeros(); 2], None);
        assert_eq!(w.aero_counters(), Some((1, 1)), "axis turned 0.2 rad: one refresh");
        let moved = w.origin.to_engine(&Vector3::new(0.3, 0.0, 1.0));
        w.world.bodies[w.robots[1]].set_translation(moved, true);
        w.step(&[Vector3::zeros(); 2], None);
        assert_eq!(w.aero_counters(), Some((2, 1)), "moved 0.3 m: a rebuild");
    }

    /// The summary's peak downwash names the first robot, in the earliest
    /// step, that felt the largest force: two identical stacked pairs 4 m
    /// apart along x (x = 0 and 4 exactly, so every relative position and
    /// hence the two lower drones' forces are the same bits) give robot 1,
    /// not its equal twin robot 3, at t = 0.
    #[test]
    fn a_tied_peak_downwash_is_credited_to_the_first_robot_that_felt_it() {
        let p = vehicle("crazyflie.ron");
        let robots = [
            Vector3::new(0.0, 0.0, 1.3),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(4.0, 0.0, 1.3),
            Vector3::new(4.0, 0.0, 1.0),
        ];
        let aero = RigidConfig {
            aero: Some(downwash_only()),
            ..cfg()
        };
        let mut w = RigidWorld::new(&p, &robots, None, &aero);
        w.step(&[Vector3::zeros(); 4], None);
        let (f1, f3) = (w.aero_forces(1).unwrap().downwash, w.aero_forces(3).unwrap().downwash);
        assert!(f1.z < 0.0 && f1 == f3, "the twins' forces: {f1} vs {f3}");
        let s = w.aero_summary().unwrap();
        assert_eq!(s.peak_downwash_force, f1.norm());
        assert_eq!((s.peak_downwash_robot, s.peak_downwash_time), (Some(1), Some(0.0)));
    }

    /// Re-centring (the f32 engine) moves the origin by the engine-frame
    /// centroid of the robots rounded to whole metres and every body (the
    /// target too) by minus that, so no world position changes. Robots at
    /// (0, 0, 1), (2, 0, 1), (1, 3, 2) start around the origin
    /// round((1, 1, 4/3)) = (1, 1, 1), engine centroid (0, 0, 1/3): within
    /// 32 m, nothing moves. Every body then carried by (40.3, −20.2, 10.1)
    /// puts the centroid at (40.3, −20.2, 10.43) (46 m out): the origin
    /// moves by (40, −20, 10) to (41, −19, 11), the engine centroid lands
    /// at (0.3, −0.2, 0.43).
    #[cfg(feature = "f32-engine")]
    #[test]
    fn recentring_moves_the_origin_by_the_rounded_centroid_and_no_world_position() {
        let p = vehicle("crazyflie.ron");
        let robots = [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(2.0, 0.0, 1.0),
            Vector3::new(1.0, 3.0, 2.0),
        ];
        let mut w = RigidWorld::new(&p, &robots, Some(Vector3::new(1.0, 1.0, 5.0)), &cfg());
        let start = Vector3::new(1.0, 1.0, 1.0);
        assert_eq!(w.origin.position(), start);
        let world = |w: &RigidWorld| {
            let mut pos = [Vector3::zeros(); 3];
            w.robot_positions(&mut pos);
            (pos, w.target_position().unwrap())
        };
        let before = world(&w);
        w.recentre();
        assert_eq!(w.origin.position(), start, "a third of a metre out: no re-centring");
        assert_eq!(world(&w), before);
        let carry = to_engine(&Vector3::new(40.3, -20.2, 10.1));
        for h in w.robots.clone().iter().chain(&w.target) {
            let t = w.world.bodies[*h].translation() + carry;
            w.world.bodies[*h].set_translation(t, false);
        }
        let (pos, target) = world(&w);
        w.recentre();
        assert_eq!(w.origin.position(), Vector3::new(41.0, -19.0, 11.0));
        let (after, target_after) = world(&w);
        for (a, b) in after.iter().zip(&pos).chain([(&target_after, &target)]) {
            assert!((a - b).norm() < 1e-5, "a world position moved: {b} -> {a}");
        }
        let centroid = w.robots.iter().fold(Vector3::zeros(), |a, h| {
            a + from_engine(w.world.bodies[*h].translation())
        }) / 3.0;
        let want = Vector3::new(0.3, -0.2, 1.3 / 3.0);
        assert!((centroid - want).norm() < 1e-5, "engine centroid {centroid}");
    }
}
