//! `WorldFile` (the serde mirror) → [`Scenario`]: the one place a
//! scenario is built, for world files and benchmark trials alike.

use super::validate::{Checker, Locate};
use super::{DynamicsModel, Scenario};
use crate::config::defaults;
use crate::config::world::*;
use crate::control::enclosing::Law;
use crate::error::InputError;

/// Validates a world; errors are located by `loc`.
pub fn validate(f: &WorldFile, loc: &dyn Locate) -> Result<Scenario, InputError> {
    let c = Checker { loc };
    if f.name.is_empty() || f.name.contains(['/', '\\']) || f.name == "." || f.name == ".." {
        return Err(c.err(
            &["name"],
            format!(
                "`name` must be a non-empty plain file name (it names out/<name>/), got {:?}",
                f.name
            ),
            "use letters, digits, '-' or '_'",
        ));
    }
    let (duration, dt) = c.duration_and_dt(f.duration, f.dt)?;
    let dynamics = match &f.dynamics {
        DynamicsFile::Integrator => DynamicsModel::Integrator,
        DynamicsFile::Rigid { vehicle } => {
            let (vehicle_path, vehicle) = c.vehicle(&["dynamics", "vehicle"], vehicle)?;
            DynamicsModel::Rigid { vehicle_path, vehicle }
        }
    };
    let control_stride = match (f.control_rate, &dynamics) {
        (None, DynamicsModel::Integrator) => None,
        (rate, _) => {
            let hz = rate.unwrap_or(defaults::RIGID_CONTROL_RATE);
            c.positive(&["control_rate"], "control_rate", "Hz", hz)?;
            Some(c.stride(&["control_rate"], "control period 1/control_rate", 1.0 / hz, dt)?)
        }
    };
    let controller = c.controller(&f.controller, matches!(f.target, TargetFile::None))?;
    let robots = c.robots(&f.robots)?;
    let target = c.target(&f.target)?;
    let law = if target.exists() {
        Law::Enclosing
    } else {
        Law::FormationOnly
    };
    let offsets = c.formation(&f.formation, robots.len(), target.exists())?;
    let record_stride = c.stride(
        &["record", "every"],
        "`record.every`",
        c.positive(&["record", "every"], "record.every", "s", f.record.every)?,
        dt,
    )?;
    let comm_radius = match f.comm_radius {
        Some(r) => Some(c.positive(&["comm_radius"], "comm_radius", "m", r)?),
        None => None,
    };
    let robot_radius = match (&dynamics, f.robot_radius) {
        (DynamicsModel::Rigid { .. }, Some(_)) => {
            return Err(c.err(
                &["robot_radius"],
                "`robot_radius` is for the Integrator; rigid robots take `radius` from their vehicle file".into(),
                "remove robot_radius or edit the vehicle file",
            ))
        }
        (DynamicsModel::Rigid { vehicle, .. }, None) => Some(vehicle.radius),
        (DynamicsModel::Integrator, Some(r)) => Some(c.positive(&["robot_radius"], "robot_radius", "m", r)?),
        (DynamicsModel::Integrator, None) => None,
    };
    let target_radius = c.positive(&["target_radius"], "target_radius", "m", f.target_radius)?;
    let noise = f.sensing.noise_std;
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(c.err(
            &["sensing", "noise_std"],
            format!("`sensing.noise_std` must be a finite number ≥ 0 m, got {noise}"),
            "use 0 for exact sensing",
        ));
    }
    if noise > 0.0 && control_stride.is_none() {
        return Err(c.err(
            &["sensing", "noise_std"],
            "sensing noise needs a sampled controller, but `control_rate` is unset (continuous RK4 control)".into(),
            "set e.g. `control_rate: 100.0`",
        ));
    }
    if f.record.attitude && matches!(dynamics, DynamicsModel::Integrator) {
        return Err(c.err(
            &["record", "attitude"],
            "`record.attitude` needs `dynamics: Rigid(...)`: a point integrator has no attitude".into(),
            "remove it or switch to rigid dynamics",
        ));
    }
    let expect = c.expectations(&f.expect, robot_radius.is_some(), target.exists())?;
    let avoidance = c.avoidance(&f.avoidance, robot_radius.is_some(), control_stride.is_some())?;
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
