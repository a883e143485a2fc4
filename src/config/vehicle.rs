//! Serde mirror of `vehicles/*.ron`; validated into
//! `vehicle::params::VehicleParams` (units and sources in docs/vehicles.md).

use serde::Deserialize;

/// Serde mirror of a vehicle file. Units as in `VehicleParams`, except
/// `max_tilt_deg` (degrees).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    pub name: String,
    pub mass: f64,
    pub inertia: (f64, f64, f64),
    pub radius: f64,
    pub arm_length: f64,
    pub rotor_thrust_min: f64,
    pub rotor_thrust_max: f64,
    pub rotor_time_constant: f64,
    pub rotor_torque_coefficient: f64,
    pub drag_coefficient: f64,
    pub max_tilt_deg: f64,
    pub velocity_gain: f64,
    pub attitude_gain: f64,
    pub rate_gain: f64,
    /// Default: `attitude_gain / 4` (see `VehicleParams::yaw_gain`).
    #[serde(default)]
    pub yaw_gain: Option<f64>,
}
