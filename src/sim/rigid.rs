//! Rigid dynamics: the rapier world of `physics::rigid_world` behind the
//! dynamics seam. Robots track the velocity commands through the vehicle
//! model; contacts are the engine's.

use super::dynamics::{Diverged, Dynamics, Observation, Step};
use crate::contacts::ContactSource;
use crate::physics::rigid_world::{BodyFault, RigidWorld};
use crate::record::{RobotAero, RobotAttitude};
use crate::theory::Saturation;
use nalgebra::Vector3;

impl Dynamics for RigidWorld {
    fn label(&self) -> &'static str {
        "rigid"
    }

    /// Metrics at the control rate: the per-step path is inner loops + rapier.
    fn observation(&self) -> Observation {
        Observation::ControlTicks
    }

    fn positions(&self, out: &mut [Vector3<f64>]) {
        self.robot_positions(out);
    }

    /// The bodies' velocities (not the commands: they are tracked, not obeyed).
    fn velocities(&self, _: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        self.robot_velocities(out);
    }

    fn accelerations(&self, out: &mut [Vector3<f64>]) {
        self.robot_accelerations(out);
    }

    /// Commands are held over the step (the controller is always sampled
    /// for Rigid dynamics).
    fn advance(&mut self, step: Step) {
        self.step(step.commands, step.target_next);
    }

    fn contact_source(&self) -> Option<&dyn ContactSource> {
        Some(self)
    }

    fn attitude(&self, i: usize, command: Vector3<f64>) -> Option<RobotAttitude> {
        let a = RigidWorld::attitude(self, i);
        Some(RobotAttitude {
            quaternion: a.quat_wxyz,
            omega_b: a.omega_b,
            rotor_thrusts: a.rotor_thrusts,
            vel_cmd: command,
        })
    }

    fn aero(&self, i: usize) -> Option<RobotAero> {
        self.aero_forces(i).map(|a| RobotAero {
            downwash: a.downwash,
            wind: a.wind,
        })
    }

    fn aero_summary(&self) -> Option<crate::aero::field::AeroSummary> {
        RigidWorld::aero_summary(self)
    }

    fn unphysical(&self) -> Option<(usize, Diverged)> {
        self.first_unphysical().map(|(i, fault)| {
            let what = match fault {
                BodyFault::NonFiniteVelocity => Diverged::Velocity,
                BodyFault::NonFiniteForce => Diverged::Force,
                BodyFault::SpeedCapped => Diverged::EngineCap,
            };
            (i, what)
        })
    }

    fn saturation(&self) -> Option<Saturation> {
        let (rotor_fraction, tilt_fraction) = self.saturation_fractions();
        Some(Saturation {
            rotor_fraction,
            tilt_fraction,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Through the dynamics seam a rigid world writes every robot's
    /// acceleration (thrust, drag and gravity): at the hover start they are
    /// finite and below 2 g, whatever the buffer held.
    #[test]
    fn rigid_accelerations_are_written_through_the_seam() {
        let src = "(name: \"t\", duration: 0.1, dt: 0.001, dynamics: Rigid(vehicle: \"vehicles/crazyflie.ron\"),
             formation: Tetrahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
             robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.0)]))";
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let s = crate::scenario::Scenario::from_source(&root.join("t.ron"), src).expect("valid test world");
        let d = super::super::models::build(&s);
        let mut a = [Vector3::repeat(f64::NAN); 4];
        d.accelerations(&mut a);
        for a in a {
            assert!(a.iter().all(|x| x.is_finite()) && a.norm() < 2.0 * 9.81, "{a:?}");
        }
    }
}
