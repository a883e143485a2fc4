//! Single-integrator dynamics (1), q̇_i = u_i.
//!
//! With a continuous controller the law is evaluated at each stage of a
//! classical RK4 step (error O(dt⁴), so (20) is reproduced to ~1e-12 at
//! dt = 1 ms). With a sampled controller (zero-order hold) the command is
//! constant over the step and q += u·dt is the exact solution.

use crate::control::enclosing::{Controller, Measurement};
use crate::target::TargetMotion;
use nalgebra::Vector3;

/// Scratch space for RK4, reused across steps.
#[derive(Debug, Default)]
pub struct Rk4 {
    k2: Vec<Vector3<f64>>,
    k3: Vec<Vector3<f64>>,
    k4: Vec<Vector3<f64>>,
    tmp: Vec<Vector3<f64>>,
}

/// Evaluates the law at time t for positions q into `out`.
pub fn velocity_field(
    ctl: &mut Controller,
    target: &TargetMotion,
    t: f64,
    q: &[Vector3<f64>],
    out: &mut [Vector3<f64>],
) {
    let m = Measurement {
        robots: q,
        target: target.position(t),
        target_velocity: target.velocity(t),
    };
    ctl.commands(&m, out);
}

impl Rk4 {
    /// Advances q by one RK4 step from t; `k1` is the field at (t, q),
    /// already computed by the caller.
    pub fn step(
        &mut self,
        ctl: &mut Controller,
        target: &TargetMotion,
        t: f64,
        dt: f64,
        q: &mut [Vector3<f64>],
        k1: &[Vector3<f64>],
    ) {
        let n = q.len();
        for v in [&mut self.k2, &mut self.k3, &mut self.k4, &mut self.tmp] {
            v.resize(n, Vector3::zeros());
        }
        let stage = |tmp: &mut Vec<Vector3<f64>>, k: &[Vector3<f64>], h: f64| {
            for ((x, q), k) in tmp.iter_mut().zip(q.iter()).zip(k) {
                *x = q + k * h;
            }
        };
        stage(&mut self.tmp, k1, dt / 2.0);
        velocity_field(ctl, target, t + dt / 2.0, &self.tmp, &mut self.k2);
        stage(&mut self.tmp, &self.k2, dt / 2.0);
        velocity_field(ctl, target, t + dt / 2.0, &self.tmp, &mut self.k3);
        stage(&mut self.tmp, &self.k3, dt);
        velocity_field(ctl, target, t + dt, &self.tmp, &mut self.k4);
        for i in 0..n {
            q[i] += (k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]) * (dt / 6.0);
        }
    }
}

/// Exact zero-order-hold step: q += u·dt.
pub fn hold_step(q: &mut [Vector3<f64>], u: &[Vector3<f64>], dt: f64) {
    for (q, u) in q.iter_mut().zip(u) {
        *q += u * dt;
    }
}
