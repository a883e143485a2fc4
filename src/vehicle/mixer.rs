//! Quad-X mixing between (collective thrust, body torque) and four rotor
//! thrusts.
//!
//! Rotor `i` sits at azimuth 45° + 90°·i in the body x–y plane, at distance
//! `arm_length`: 0 front-left (+x, +y), 1 rear-left, 2 rear-right, 3
//! front-right. Rotors 0 and 2 give +z reaction torque (k·f), 1 and 3 give −z.

use nalgebra::Vector3;

/// Body x/y coordinate sign of each rotor, and its yaw-torque sign.
pub(super) const X_SIGN: [f64; 4] = [1.0, -1.0, -1.0, 1.0];
pub(super) const Y_SIGN: [f64; 4] = [1.0, 1.0, -1.0, -1.0];
pub(super) const YAW_SIGN: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Quad-X geometry with its divisions done once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixer {
    /// Rotor offset along body x and y (m): arm_length/√2.
    d: f64,
    k_torque: f64,
    inv_4d: f64,
    inv_4k: f64,
}

impl Mixer {
    pub fn new(arm_length: f64, k_torque: f64) -> Self {
        let d = arm_length / std::f64::consts::SQRT_2;
        Self {
            d,
            k_torque,
            inv_4d: 1.0 / (4.0 * d),
            inv_4k: 1.0 / (4.0 * k_torque),
        }
    }

    /// Rotor offset along body x and y (m).
    pub fn arm_offset(&self) -> f64 {
        self.d
    }

    /// Reaction torque per newton of thrust (m).
    pub fn torque_coefficient(&self) -> f64 {
        self.k_torque
    }

    /// 1 / (4 d) and 1 / (4 k) of the inverse.
    pub(super) fn inv_4d(&self) -> f64 {
        self.inv_4d
    }

    pub(super) fn inv_4k(&self) -> f64 {
        self.inv_4k
    }

    /// Rotor thrusts (N) that produce collective thrust `thrust` (N) and
    /// body torque `torque_b` (N·m), before any clamping. Exact inverse of
    /// [`Mixer::wrench_of`].
    pub fn mix(&self, thrust: f64, torque_b: Vector3<f64>) -> [f64; 4] {
        let mut f = [0.0; 4];
        for (i, fi) in f.iter_mut().enumerate() {
            *fi = thrust / 4.0
                + (Y_SIGN[i] * torque_b.x - X_SIGN[i] * torque_b.y) * self.inv_4d
                + YAW_SIGN[i] * torque_b.z * self.inv_4k;
        }
        f
    }

    /// Collective thrust (N) and body torque (N·m) of four rotor thrusts (N).
    pub fn wrench_of(&self, f: &[f64; 4]) -> (f64, Vector3<f64>) {
        let mut thrust = 0.0;
        let mut tau = Vector3::zeros();
        for i in 0..4 {
            thrust += f[i];
            // r × (0, 0, f) = (y f, −x f, 0), plus the reaction torque.
            tau.x += Y_SIGN[i] * self.d * f[i];
            tau.y -= X_SIGN[i] * self.d * f[i];
            tau.z += YAW_SIGN[i] * self.k_torque * f[i];
        }
        (thrust, tau)
    }
}

/// [`Mixer::mix`] for one-off use.
pub fn mix(thrust: f64, torque_b: Vector3<f64>, arm_length: f64, k_torque: f64) -> [f64; 4] {
    Mixer::new(arm_length, k_torque).mix(thrust, torque_b)
}

/// [`Mixer::wrench_of`] for one-off use.
pub fn wrench_of(f: &[f64; 4], arm_length: f64, k_torque: f64) -> (f64, Vector3<f64>) {
    Mixer::new(arm_length, k_torque).wrench_of(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn mix_inverts_wrench() {
        let tau = Vector3::new(1.3e-3, -2.1e-3, 4.0e-4);
        let f = mix(0.3, tau, 0.046, 0.006);
        let (t, back) = wrench_of(&f, 0.046, 0.006);
        assert_relative_eq!(t, 0.3, epsilon = 1e-12);
        assert_relative_eq!(back, tau, epsilon = 1e-12);
        // Positive roll torque lifts the left (+y) side.
        let f = mix(0.0, Vector3::new(1.0, 0.0, 0.0), 0.046, 0.006);
        assert!(f[0] > 0.0 && f[1] > 0.0 && f[2] < 0.0 && f[3] < 0.0);
    }
}
