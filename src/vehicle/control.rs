//! Inner loops of one drone: velocity → acceleration → thrust and attitude →
//! body torque → rotor thrusts → first-order rotor lag → wrench.
//!
//! Attitude law: quaternion PD with inertia scaling and gyroscopic
//! feed-forward, τ_b = J·(Kp ⊙ e_b − Kd ⊙ ω_b) + ω_b × Jω_b, where e_b is the
//! rotation vector of the error quaternion q_wbᵀ·q_des (shortest way round).
//! Chosen over Lee–Leok–McClamroch's geometric SO(3) law because the tilt is
//! capped well below 90°, where both behave the same, and in quaternion form
//! the closed loop is per-axis linear (ω_n = √Kp, ζ = Kd / 2√Kp), so the
//! gains in a vehicle file read directly as bandwidth and damping.
//!
//! World frame: z up, gravity −z. All nalgebra f64.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::mixer;
use super::params::{VehicleParams, GRAVITY};

/// Lowest vertical acceleration the velocity loop may ask for, as a fraction
/// of g: keeps thrust pointing up so a dive command never flips the drone.
pub const MIN_VERTICAL_ACCEL_FRACTION: f64 = 0.3;

/// Rigid-body state as the controller sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Position of the centre of mass (m, world).
    pub pos_w: Vector3<f64>,
    /// Velocity (m/s, world).
    pub vel_w: Vector3<f64>,
    /// Body → world rotation.
    pub rot_wb: UnitQuaternion<f64>,
    /// Angular velocity (rad/s, body).
    pub omega_b: Vector3<f64>,
}

/// Force and torque to apply to the rigid body, both world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force through the centre of mass (N, world); excludes gravity.
    pub force_w: Vector3<f64>,
    /// Torque (N·m, world).
    pub torque_w: Vector3<f64>,
}

/// The four rotors (quad-X order, see [`mixer`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorState {
    /// Last commanded thrusts after clamping to the rotor limits (N).
    pub commanded: [f64; 4],
    /// Actual (lagged) thrusts that produced the last wrench (N).
    pub actual: [f64; 4],
}

/// Per-drone controller and actuator state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    pub rotors: RotorState,
    /// Heading held by the attitude loop (rad about world z).
    pub yaw_hold: f64,
    /// Tilt of the last desired attitude (rad), for diagnostics.
    pub tilt_cmd: f64,
}

impl VehicleState {
    /// Rotors spinning at hover thrust, so a hovering drone does not sag at
    /// t = 0; holds the heading of `rot_wb`.
    pub fn hover(params: &VehicleParams, rot_wb: &UnitQuaternion<f64>) -> Self {
        let f = params.hover_thrust_per_rotor();
        Self {
            rotors: RotorState {
                commanded: [f; 4],
                actual: [f; 4],
            },
            yaw_hold: yaw_of(rot_wb),
            tilt_cmd: 0.0,
        }
    }
}

/// Heading of body x projected on the world x–y plane (rad).
pub fn yaw_of(rot_wb: &UnitQuaternion<f64>) -> f64 {
    let x = rot_wb * Vector3::x();
    if x.x.hypot(x.y) < 1e-9 {
        0.0
    } else {
        x.y.atan2(x.x)
    }
}

/// Desired acceleration (m/s², world) of the velocity loop: P on velocity,
/// gravity and drag compensation, vertical floor, then tilt limit by
/// shrinking the horizontal part (altitude first).
pub fn desired_accel(params: &VehicleParams, vel_w: &Vector3<f64>, vel_cmd_w: &Vector3<f64>) -> Vector3<f64> {
    let mut a = params.velocity_gain * (vel_cmd_w - vel_w)
        + Vector3::new(0.0, 0.0, GRAVITY)
        + (params.drag_coefficient / params.mass) * vel_w;
    a.z = a.z.max(MIN_VERTICAL_ACCEL_FRACTION * GRAVITY);
    let horiz = a.x.hypot(a.y);
    let horiz_max = a.z * params.max_tilt.tan();
    if horiz > horiz_max {
        let s = horiz_max / horiz;
        a.x *= s;
        a.y *= s;
    }
    a
}

/// Attitude whose body z is `z_des` (unit) and whose heading is `yaw`
/// (Lee et al.'s construction; `z_des` is never near horizontal here because
/// the tilt is limited below 90°). Built from the frame, not from a rotation
/// arc, so there is no small-angle deadband.
pub fn attitude_from_z_yaw(z_des: &Vector3<f64>, yaw: f64) -> UnitQuaternion<f64> {
    let x_c = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let y_b = z_des.cross(&x_c).normalize();
    let x_b = y_b.cross(z_des);
    let m = Matrix3::from_columns(&[x_b, y_b, *z_des]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Body-frame attitude error (rad) taking `rot_wb` to `q_des`, shortest way.
pub fn attitude_error(rot_wb: &UnitQuaternion<f64>, q_des: &UnitQuaternion<f64>) -> Vector3<f64> {
    let mut e = (rot_wb.inverse() * q_des).into_inner();
    if e.w < 0.0 {
        e = -e;
    }
    let v = e.vector();
    let s = v.norm();
    if s < 1e-12 {
        // Small-angle limit of the rotation vector, 2·v.
        2.0 * v.into_owned()
    } else {
        v * (2.0 * s.atan2(e.w) / s)
    }
}

/// One control step of duration `dt` (s): runs the inner loops from the
/// velocity command, advances the rotor lag, and returns the wrench of the
/// actual rotor thrusts plus linear drag.
pub fn wrench(
    params: &VehicleParams,
    state: &mut VehicleState,
    body: &BodyState,
    vel_cmd_w: Vector3<f64>,
    dt: f64,
) -> Wrench {
    let a = desired_accel(params, &body.vel_w, &vel_cmd_w);
    let z_des = a.normalize();
    state.tilt_cmd = z_des.z.clamp(-1.0, 1.0).acos();
    let z_b = body.rot_wb * Vector3::z();
    // Thrust projected on the current body axis (Lee et al.): while the drone
    // is still rotating, only the useful component is asked for.
    let f_min = 4.0 * params.rotor_thrust_min;
    let f_max = 4.0 * params.rotor_thrust_max;
    let thrust = (params.mass * a.dot(&z_b)).clamp(f_min, f_max);

    let q_des = attitude_from_z_yaw(&z_des, state.yaw_hold);
    let e_b = attitude_error(&body.rot_wb, &q_des);
    let j = Vector3::new(params.inertia.0, params.inertia.1, params.inertia.2);
    let yaw_ratio = (params.yaw_gain / params.attitude_gain).sqrt();
    let kp = Vector3::new(params.attitude_gain, params.attitude_gain, params.yaw_gain);
    let kd = Vector3::new(params.rate_gain, params.rate_gain, params.rate_gain * yaw_ratio);
    let w = body.omega_b;
    let ang_acc = kp.component_mul(&e_b) - kd.component_mul(&w);
    let torque_b = j.component_mul(&ang_acc) + w.cross(&j.component_mul(&w));

    let raw = mixer::mix(thrust, torque_b, params.arm_length, params.rotor_torque_coefficient);
    let decay = (-dt / params.rotor_time_constant).exp();
    let rotors = &mut state.rotors;
    for ((raw_i, cmd_i), act_i) in raw.iter().zip(&mut rotors.commanded).zip(&mut rotors.actual) {
        let cmd = raw_i.clamp(params.rotor_thrust_min, params.rotor_thrust_max);
        *cmd_i = cmd;
        // Exact zero-order-hold solution of ḟ = (cmd − f)/τ over dt.
        *act_i = cmd + (*act_i - cmd) * decay;
    }
    let (t_act, tau_act_b) = mixer::wrench_of(&state.rotors.actual, params.arm_length, params.rotor_torque_coefficient);
    Wrench {
        force_w: body.rot_wb * Vector3::new(0.0, 0.0, t_act) - params.drag_coefficient * body.vel_w,
        torque_w: body.rot_wb * tau_act_b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn tiny_tilt_has_no_deadband() {
        let z = Vector3::new(1e-6, 0.0, 1.0).normalize();
        let q = attitude_from_z_yaw(&z, 0.3);
        assert_relative_eq!(q * Vector3::z(), z, epsilon = 1e-15);
        let e = attitude_error(&UnitQuaternion::identity(), &q);
        assert!(e.y > 0.9e-6, "{e}");
        assert_relative_eq!(yaw_of(&q), 0.3, epsilon = 1e-9);
    }

    #[test]
    fn error_is_shortest_rotation_vector() {
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.2, -0.1, 0.4));
        let e = attitude_error(&UnitQuaternion::identity(), &q);
        assert_relative_eq!(e, Vector3::new(0.2, -0.1, 0.4), epsilon = 1e-12);
    }
}
