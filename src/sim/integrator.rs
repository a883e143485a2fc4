//! Single-integrator dynamics (1), q̇_i = u_i: the paper's model.
//!
//! With a continuous controller the law is evaluated at each stage of a
//! classical RK4 step (error O(dt⁴), so (20) is reproduced to ~1e-12 at
//! dt = 1 ms). With a sampled controller (zero-order hold) the command is
//! constant over the step and q += u·dt is the exact solution.
//!
//! Robots pass through each other; with a robot radius, contacts are sphere
//! overlaps found from positions by sort-and-sweep (criterion in `contacts`).

use super::dynamics::{Dynamics, Observation, Step, VelocityField};
use crate::agent::Agent;
use crate::contacts::{surface_gap, ContactSource};
use crate::geometry::pairs_within;
use crate::record::{RobotAero, RobotAttitude};
use crate::theory::Saturation;
use nalgebra::Vector3;
use std::sync::Mutex;

/// Robots that move exactly as commanded.
#[derive(Debug)]
pub struct Integrator {
    q: Vec<Vector3<f64>>,
    /// (robot r, target r) when the robots have a size.
    radii: Option<(f64, f64)>,
    target: Option<Vector3<f64>>,
    rk4: Rk4,
    /// Sort-and-sweep order, kept between calls (near-linear re-sorts);
    /// behind a (never contended) lock so the model is `Send` and `Sync`.
    order: Mutex<Vec<usize>>,
}

impl Integrator {
    /// The single-integrator model of the paper, started at `start`.
    pub fn new(
        robots: &[Vector3<f64>],
        robot_radius: Option<f64>,
        target_radius: f64,
        target: Option<Vector3<f64>>,
    ) -> Self {
        Self {
            q: robots.to_vec(),
            radii: robot_radius.map(|r| (r, target_radius)),
            target,
            rk4: Rk4::default(),
            order: Mutex::new(Vec::new()),
        }
    }

    fn centre_and_radius(&self, a: Agent) -> (Vector3<f64>, f64) {
        let (r, rt) = self.radii.unwrap_or((0.0, 0.0));
        match a {
            Agent::Robot(i) => (self.q[i], r),
            Agent::Target => (self.target.unwrap_or_else(Vector3::zeros), rt),
        }
    }
}

impl Dynamics for Integrator {
    fn label(&self) -> &'static str {
        "integrator"
    }

    fn observation(&self) -> Observation {
        Observation::EveryStep
    }

    fn positions(&self, out: &mut [Vector3<f64>]) {
        out.copy_from_slice(&self.q);
    }

    /// The robots move exactly as commanded.
    fn velocities(&self, commands: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        out.copy_from_slice(commands);
    }

    /// A single integrator changes velocity instantly: no acceleration state.
    fn accelerations(&self, out: &mut [Vector3<f64>]) {
        out.fill(Vector3::zeros());
    }

    fn advance(&mut self, step: Step) {
        match step.law {
            Some(law) => self.rk4.step(law, step.t, step.dt, &mut self.q, step.commands),
            None => hold_step(&mut self.q, step.commands, step.dt),
        }
        self.target = step.target_next;
    }

    fn contact_source(&self) -> Option<&dyn ContactSource> {
        self.radii.is_some().then_some(self as &dyn ContactSource)
    }

    fn attitude(&self, _: usize, _: Vector3<f64>) -> Option<RobotAttitude> {
        None
    }

    fn aero(&self, _: usize) -> Option<RobotAero> {
        None
    }

    fn aero_summary(&self) -> Option<crate::aero::field::AeroSummary> {
        None
    }

    fn saturation(&self) -> Option<Saturation> {
        None
    }
}

impl ContactSource for Integrator {
    fn contact_label(&self) -> &'static str {
        "overlap"
    }

    /// Robot pairs closer than 2r, and robots closer than r + r_target to
    /// the target (never pushed: there is no solver).
    fn for_each_candidate(&self, f: &mut dyn FnMut(Agent, Agent, f64, bool)) {
        let Some((r, rt)) = self.radii else { return };
        pairs_within(
            &self.q,
            2.0 * r,
            &mut self.order.lock().unwrap_or_else(|e| e.into_inner()),
            |i, j, d| {
                f(Agent::Robot(i), Agent::Robot(j), surface_gap(d, r, r), false);
            },
        );
        if let Some(p) = self.target {
            for (i, q) in self.q.iter().enumerate() {
                let d = (q - p).norm();
                if d < r + rt {
                    f(Agent::Robot(i), Agent::Target, surface_gap(d, r, rt), false);
                }
            }
        }
    }

    fn gap(&self, a: Agent, b: Agent) -> f64 {
        let (pa, ra) = self.centre_and_radius(a);
        let (pb, rb) = self.centre_and_radius(b);
        surface_gap((pa - pb).norm(), ra, rb)
    }
}

/// Scratch space for RK4, reused across steps.
#[derive(Debug, Default)]
pub struct Rk4 {
    k2: Vec<Vector3<f64>>,
    k3: Vec<Vector3<f64>>,
    k4: Vec<Vector3<f64>>,
    tmp: Vec<Vector3<f64>>,
}

impl Rk4 {
    /// Advances q by one RK4 step from t; `k1` is the field at (t, q),
    /// already computed by the caller.
    pub fn step(&mut self, field: &mut VelocityField, t: f64, dt: f64, q: &mut [Vector3<f64>], k1: &[Vector3<f64>]) {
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
        field(t + dt / 2.0, &self.tmp, &mut self.k2);
        stage(&mut self.tmp, &self.k2, dt / 2.0);
        field(t + dt / 2.0, &self.tmp, &mut self.k3);
        stage(&mut self.tmp, &self.k3, dt);
        field(t + dt, &self.tmp, &mut self.k4);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// One RK4 step of the linear field q̇ = A q + b(t), A the rotation
    /// generator ω× (ω = (0, 0, 2)) and b(t) = (t³, −t², 1): on the
    /// autonomous part RK4 is exactly the degree-4 Taylor polynomial of
    /// exp(A h); on the forcing it is Simpson's rule, exact for cubics. Both
    /// written out here, from t = 0.3 with h = 0.1 (k1 from the caller, as
    /// the simulation passes it).
    #[test]
    fn rk4_is_the_fourth_order_taylor_step_and_simpson_on_the_forcing() {
        let w = Vector3::new(0.0, 0.0, 2.0);
        let b = |t: f64| Vector3::new(t * t * t, -t * t, 1.0);
        let mut field = |t: f64, q: &[Vector3<f64>], out: &mut [Vector3<f64>]| {
            for (o, q) in out.iter_mut().zip(q) {
                *o = w.cross(q) + b(t);
            }
        };
        // Without forcing first: the Taylor polynomial of the rotation.
        let mut free = |_: f64, q: &[Vector3<f64>], out: &mut [Vector3<f64>]| {
            for (o, q) in out.iter_mut().zip(q) {
                *o = w.cross(q);
            }
        };
        let (t, h) = (0.3, 0.1);
        let q0 = [Vector3::new(1.0, 0.5, -0.25), Vector3::new(-2.0, 0.0, 3.0)];
        let mut rk4 = Rk4::default();
        let mut q = q0;
        let mut k1 = [Vector3::zeros(); 2];
        free(t, &q, &mut k1);
        rk4.step(&mut free, t, h, &mut q, &k1);
        for (got, q0) in q.iter().zip(&q0) {
            let a = |v: Vector3<f64>| w.cross(&v);
            let (a1, a2) = (a(*q0), a(a(*q0)));
            let (a3, a4) = (a(a2), a(a(a2)));
            let want = q0 + a1 * h + a2 * (h * h / 2.0) + a3 * (h.powi(3) / 6.0) + a4 * (h.powi(4) / 24.0);
            assert!((got - want).norm() < 1e-15, "{got} vs {want}");
        }
        // A pure time-dependent field (q̇ = b(t)): Simpson's rule is exact
        // for t³, so the step is the integral of b over [t, t + h].
        let mut forcing = |t: f64, _: &[Vector3<f64>], out: &mut [Vector3<f64>]| out.fill(b(t));
        let mut q = q0;
        forcing(t, &q, &mut k1);
        rk4.step(&mut forcing, t, h, &mut q, &k1);
        let integral = |t: f64| Vector3::new(t.powi(4) / 4.0, -t.powi(3) / 3.0, t);
        for (got, q0) in q.iter().zip(&q0) {
            let want = q0 + integral(t + h) - integral(t);
            assert!((got - want).norm() < 1e-15, "{got} vs {want}");
        }
        // Both together, against a fine RK4 reference of the exact flow:
        // RK4's local error is ≈ (ωh)⁵/5! |q| = 2.7e-6 |q| here.
        let mut q = q0;
        field(t, &q, &mut k1);
        rk4.step(&mut field, t, h, &mut q, &k1);
        let mut fine = q0;
        let n = 1000;
        for s in 0..n {
            let ts = t + h * s as f64 / n as f64;
            field(ts, &fine, &mut k1);
            rk4.step(&mut field, ts, h / n as f64, &mut fine, &k1);
        }
        for (a, b) in q.iter().zip(&fine) {
            assert!((a - b).norm() < 1e-5 * b.norm(), "{a} vs {b}");
        }
    }

    /// The zero-order hold is the exact solution of q̇ = u over dt.
    #[test]
    fn the_hold_step_moves_by_u_dt() {
        let mut q = [Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.0, 0.0, 0.0)];
        hold_step(
            &mut q,
            &[Vector3::new(0.5, -4.0, 2.0), Vector3::new(3.0, 0.0, 0.0)],
            0.25,
        );
        assert_eq!(q, [Vector3::new(1.125, 1.0, 3.5), Vector3::new(0.75, 0.0, 0.0)]);
    }

    /// Contacts of sized robots: pairs closer than 2r (not at exactly 2r)
    /// and robot–target pairs closer than r + r_t (not at exactly r + r_t),
    /// each with its surface gap |p_a − p_b| − r_a − r_b; the gap between
    /// any two agents from their centres (binary fractions: exact sums).
    #[test]
    fn overlaps_are_the_pairs_closer_than_the_radii_sum() {
        let (r, rt) = (0.125, 0.25);
        let target = Vector3::new(0.0, 0.0, 1.875);
        let robots = [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.125, 0.0, 1.0),  // 0.125 into robot 0
            Vector3::new(0.375, 0.0, 1.0),  // exactly 2r from robot 1
            Vector3::new(0.0, 0.0, 1.5),    // exactly r + r_t from the target
            Vector3::new(0.0, 0.25, 1.875), // 0.125 into the target
            Vector3::new(0.0, 0.0, -5.0),
        ];
        let w = Integrator::new(&robots, Some(r), rt, Some(target));
        let mut seen = Vec::new();
        w.for_each_candidate(&mut |a, b, gap, pushed| {
            assert!(!pushed);
            seen.push((a, b, gap));
        });
        assert_eq!(
            seen,
            vec![
                (Agent::Robot(0), Agent::Robot(1), -0.125),
                (Agent::Robot(4), Agent::Target, -0.125)
            ]
        );
        assert_eq!(w.contact_label(), "overlap");
        assert_eq!(w.gap(Agent::Robot(0), Agent::Robot(5)), 6.0 - 2.0 * r);
        assert_eq!(w.gap(Agent::Robot(5), Agent::Target), 6.875 - r - rt);
        assert_eq!(
            w.gap(Agent::Target, Agent::Robot(2)),
            (0.375f64.powi(2) + 0.875f64.powi(2)).sqrt() - rt - r
        );
        // Without a target, the target is at the origin for `gap`.
        let alone = Integrator::new(&robots, Some(r), rt, None);
        assert_eq!(alone.gap(Agent::Robot(3), Agent::Target), 1.5 - r - rt);
        // Without a size: no contact source; with one, this one.
        let pointlike = Integrator::new(&robots, None, rt, Some(target));
        assert!(pointlike.contact_source().is_none());
        assert_eq!(w.contact_source().map(|c| c.contact_label()), Some("overlap"));
    }

    /// A single integrator has no acceleration state: whatever the buffer
    /// held, the accelerations are zero.
    #[test]
    fn the_integrator_has_zero_accelerations() {
        let m = Integrator::new(&[Vector3::x(), Vector3::y()], None, 0.0, None);
        let mut a = [Vector3::repeat(f64::NAN); 2];
        m.accelerations(&mut a);
        assert_eq!(a, [Vector3::zeros(); 2]);
    }
}
