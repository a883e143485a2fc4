//! Which [`Dynamics`] a scenario runs on: the one match over the models.

use super::dynamics::Dynamics;
use super::integrator::Integrator;
use crate::physics::rigid_world::{RigidConfig, RigidWorld};
use crate::scenario::{DynamicsModel, Scenario};

/// The scenario's dynamics, robots at their starts.
pub fn build(scenario: &Scenario) -> Box<dyn Dynamics + Send> {
    match &scenario.dynamics {
        DynamicsModel::Integrator => Box::new(Integrator::new(
            &scenario.robots,
            scenario.robot_radius,
            scenario.target_radius,
            scenario.target.position(0.0),
        )),
        DynamicsModel::Rigid { vehicle, .. } => {
            let target = scenario.target.position(0.0);
            Box::new(RigidWorld::new(
                vehicle,
                &scenario.robots,
                target,
                &rigid_config(scenario),
            ))
        }
    }
}

/// The rapier world's fixed numbers for this scenario (its engine settings,
/// each defaulting to rapier's).
pub fn rigid_config(scenario: &Scenario) -> RigidConfig {
    RigidConfig {
        dt: scenario.dt,
        target_radius: scenario.target_radius,
        engine: scenario.engine,
        aero: scenario.aero,
    }
}
