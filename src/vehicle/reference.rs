//! The vehicle step as it was before issue 30 (commit d57bbe0's
//! `inner_loop::wrench_with`, verbatim but for reading its constants from
//! [`Constants`]): the bit-for-bit reference of the faster
//! [`super::inner_loop::wrench_with`] (unit test) and the "before" column of
//! `benches/hot_paths.rs` (`vehicle_step`), so before and after are measured
//! in the same run. Not for simulation use.

use nalgebra::{UnitQuaternion, Vector3};

use super::inner_loop::{attitude_error_matrix, attitude_matrix, BodyState, VehicleState, Wrench};
use super::mixer;
use super::params::{VehicleParams, GRAVITY};

/// The constants the old loop precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constants {
    tan_max_tilt: f64,
    kp: Vector3<f64>,
    kd: Vector3<f64>,
    inertia: Vector3<f64>,
    rotor_decay: f64,
    mixer: mixer::Mixer,
}

impl Constants {
    pub fn new(params: &VehicleParams, dt: f64) -> Self {
        let yaw_ratio = (params.yaw_gain / params.attitude_gain).sqrt();
        Self {
            tan_max_tilt: params.max_tilt.tan(),
            kp: Vector3::new(params.attitude_gain, params.attitude_gain, params.yaw_gain),
            kd: Vector3::new(params.rate_gain, params.rate_gain, params.rate_gain * yaw_ratio),
            inertia: Vector3::new(params.inertia.0, params.inertia.1, params.inertia.2),
            rotor_decay: (-dt / params.rotor_time_constant).exp(),
            mixer: mixer::Mixer::new(params.arm_length, params.rotor_torque_coefficient),
        }
    }
}

fn accel_with(
    params: &VehicleParams,
    tan_max_tilt: f64,
    vel_w: &Vector3<f64>,
    vel_cmd_w: &Vector3<f64>,
) -> (Vector3<f64>, bool) {
    let mut a = params.velocity_gain * (vel_cmd_w - vel_w)
        + Vector3::new(0.0, 0.0, GRAVITY)
        + (params.drag_coefficient / params.mass) * vel_w;
    a.z = a.z.max(super::inner_loop::MIN_VERTICAL_ACCEL_FRACTION * GRAVITY);
    let horiz = (a.x * a.x + a.y * a.y).sqrt();
    let horiz_max = a.z * tan_max_tilt;
    let limited = horiz > horiz_max;
    if limited {
        let s = horiz_max / horiz;
        a.x *= s;
        a.y *= s;
    }
    (a, limited)
}

/// The old `wrench_with`.
pub fn wrench_with(
    params: &VehicleParams,
    k: &Constants,
    state: &mut VehicleState,
    body: &BodyState,
    vel_cmd_w: Vector3<f64>,
) -> Wrench {
    let (a, tilt_limited) = accel_with(params, k.tan_max_tilt, &body.vel_w, &vel_cmd_w);
    state.tilt_limited = tilt_limited;
    let z_des = a.normalize();
    state.thrust_axis_cmd = z_des;
    let r = *body.rot_wb.to_rotation_matrix().matrix();
    let z_b: Vector3<f64> = r.column(2).into();
    let f_min = 4.0 * params.rotor_thrust_min;
    let f_max = 4.0 * params.rotor_thrust_max;
    let thrust = (params.mass * a.dot(&z_b)).clamp(f_min, f_max);

    let e_b = attitude_error_matrix(&r, &attitude_matrix(&z_des, &state.heading_w));
    let j = k.inertia;
    let w = body.omega_b;
    let ang_acc = k.kp.component_mul(&e_b) - k.kd.component_mul(&w);
    let torque_b = j.component_mul(&ang_acc) + w.cross(&j.component_mul(&w));

    let raw = k.mixer.mix(thrust, torque_b);
    let decay = k.rotor_decay;
    let rotors = &mut state.rotors;
    let mut saturated = false;
    for ((raw_i, cmd_i), act_i) in raw.iter().zip(&mut rotors.commanded).zip(&mut rotors.actual) {
        let cmd = raw_i.clamp(params.rotor_thrust_min, params.rotor_thrust_max);
        saturated |= cmd != *raw_i;
        *cmd_i = cmd;
        *act_i = cmd + (*act_i - cmd) * decay;
    }
    state.rotor_saturated = saturated;
    let (t_act, tau_act_b) = k.mixer.wrench_of(&state.rotors.actual);
    Wrench {
        force_w: z_b * t_act - params.drag_coefficient * body.vel_w,
        torque_w: r * tau_act_b,
    }
}

/// `n` seeded flight states spread over what a swarm sees (tilts up to
/// 0.6 rad, any heading, body rates up to 5 rad/s, velocities and commands
/// up to 3 m/s, rotors anywhere in their range): the inputs of the
/// bit-for-bit test and of the bench.
pub fn sample_states(params: &VehicleParams, n: usize, seed: u64) -> Vec<(VehicleState, BodyState, Vector3<f64>)> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut v = |s: f64| {
                Vector3::new(
                    rng.random_range(-s..s),
                    rng.random_range(-s..s),
                    rng.random_range(-s..s),
                )
            };
            let tilt = v(0.35);
            let yaw = v(3.1).z;
            let rot = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, yaw))
                * UnitQuaternion::from_scaled_axis(Vector3::new(tilt.x, tilt.y, 0.0));
            let held = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, yaw + tilt.z));
            let body = BodyState {
                pos_w: v(10.0),
                vel_w: v(3.0),
                rot_wb: rot,
                omega_b: v(5.0),
            };
            let cmd = v(3.0);
            let mut state = VehicleState::hover(params, &held);
            let span = params.rotor_thrust_max - params.rotor_thrust_min;
            for f in state.rotors.actual.iter_mut() {
                *f = params.rotor_thrust_min + span * (0.5 + v(0.5).x);
            }
            (state, body, cmd)
        })
        .collect()
}
