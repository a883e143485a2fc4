//! The wake below a multirotor as a momentum-conserving round jet with a
//! Gaussian profile, and the drag it puts on a body inside it.
//!
//! Momentum theory gives the induced velocity v_h = √(T / 2ρA) at the rotor
//! disks (area A, all rotors) and 2 v_h in the contracted wake, whose
//! momentum flux is the thrust T. Below the drone the wake is a jet whose
//! Gaussian width grows linearly, b(s) = b₀ + k s at axial distance s; with
//! the momentum flux ρ π b² u_c² / 2 = T conserved, the centreline speed is
//! u_c = 2 v_h b₀ / b (b₀ = √(A/π) makes u_c(0) = 2 v_h), and
//! u(s, r) = u_c e^{−r²/b²}. A body of drag area C_d·S_f in it feels
//! F = ½ ρ C_d S_f u² along the wake axis, i.e. F = C_d S_f T e^{−2r²/b²} / (π b²):
//! the fraction of the jet's momentum flux the body intercepts. The
//! derivation, the constants (k = 0.2 from Jain et al. 2019's c_rad = 25,
//! C_d = 1.18) and where it is wrong (near field, tilted and interacting
//! wakes, the lower rotors' inflow) are in docs/aero.md.

use nalgebra::Vector3;
use std::f64::consts::PI;

/// The wake ends radially at this many Gaussian widths b: the force there
/// is e^{−2·2²} = 3.4e-4 of the centreline value.
pub const CUTOFF_WIDTHS: f64 = 2.0;

/// One wake model: the rotor of the drone making it, the body feeling it,
/// the air, and where the wake is cut off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DownwashParams {
    /// Air density ρ (kg/m³).
    pub air_density: f64,
    /// Total rotor disk area A of the drone making the wake (m²).
    pub rotor_disk_area: f64,
    /// Drag area C_d·S_f of the drone in the wake, seen along the wake (m²).
    pub drag_area: f64,
    /// Growth of the Gaussian width with axial distance, k = db/ds.
    pub spread: f64,
    /// Axial length of the wake (m); beyond it the force is taken as 0.
    pub range: f64,
}

impl DownwashParams {
    /// Gaussian width of the wake at the rotor plane, b₀ = √(A/π) (m).
    pub fn source_width(&self) -> f64 {
        (self.rotor_disk_area / PI).sqrt()
    }

    /// Gaussian width b(s) = b₀ + k s at axial distance `s` (m).
    pub fn width(&self, s: f64) -> f64 {
        self.source_width() + self.spread * s
    }

    /// Momentum-theory induced velocity at the disks, v_h = √(T / 2ρA) (m/s).
    pub fn induced_velocity(&self, thrust: f64) -> f64 {
        (thrust.max(0.0) / (2.0 * self.air_density * self.rotor_disk_area)).sqrt()
    }

    /// Wake speed (m/s) at axial distance `s` and radial distance `r`
    /// from the axis; 0 outside the wake.
    pub fn velocity(&self, thrust: f64, s: f64, r: f64) -> f64 {
        if !(s > 0.0 && s <= self.range) {
            return 0.0;
        }
        let b = self.width(s);
        if r > CUTOFF_WIDTHS * b {
            return 0.0;
        }
        2.0 * self.induced_velocity(thrust) * self.source_width() / b * (-(r * r) / (b * b)).exp()
    }

    /// Drag force magnitude ½ ρ C_d S_f u² (N) on a body at (s, r).
    pub fn force(&self, thrust: f64, s: f64, r: f64) -> f64 {
        let u = self.velocity(thrust, s, r);
        0.5 * self.air_density * self.drag_area * u * u
    }

    /// Force (N, world) on a body at `d` = p_body − p_source from a wake
    /// flowing along the unit vector `axis` (minus the source's thrust axis).
    pub fn force_at(&self, thrust: f64, axis: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
        let s = d.dot(axis);
        if !(s > 0.0 && s <= self.range) {
            return Vector3::zeros();
        }
        let r = (d.norm_squared() - s * s).max(0.0).sqrt();
        axis * self.force(thrust, s, r)
    }

    /// Radius of the ball around the source that holds the whole wake (m).
    pub fn reach(&self) -> f64 {
        self.range.hypot(CUTOFF_WIDTHS * self.width(self.range))
    }

    /// The per-step form with its constants precomputed.
    pub fn wake(&self) -> Wake {
        Wake {
            source_width: self.source_width(),
            spread: self.spread,
            range: self.range,
            drag_area_over_pi: self.drag_area / PI,
        }
    }
}

/// [`DownwashParams::force_at`] for the per-step path: the closed form
/// F = C_d S_f T e^{−2r²/b²} / (π b²), no square roots, one exp per body
/// inside a wake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wake {
    source_width: f64,
    spread: f64,
    range: f64,
    drag_area_over_pi: f64,
}

impl Wake {
    pub fn force_at(&self, thrust: f64, axis: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
        let s = d.dot(axis);
        if !(s > 0.0 && s <= self.range) {
            return Vector3::zeros();
        }
        let r2 = (d.norm_squared() - s * s).max(0.0);
        let b = self.source_width + self.spread * s;
        let b2 = b * b;
        if r2 > CUTOFF_WIDTHS * CUTOFF_WIDTHS * b2 {
            return Vector3::zeros();
        }
        axis * (self.drag_area_over_pi * thrust.max(0.0) / b2 * (-2.0 * r2 / b2).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Crazyflie-like constants (vehicles/crazyflie.ron).
    fn cf() -> DownwashParams {
        DownwashParams {
            air_density: 1.225,
            rotor_disk_area: 4.0 * PI * 0.0231 * 0.0231,
            drag_area: 1.18 * 4.0 * PI * 0.0231 * 0.0231,
            spread: 0.2,
            range: 1.5,
        }
    }

    /// The wake carries the thrust as momentum flux at every distance:
    /// ∫ ρ u² dA over the cross-section = T (numerical quadrature of the
    /// profile, independent of the closed form of u_c).
    #[test]
    fn momentum_flux_of_the_wake_is_the_thrust() {
        let p = DownwashParams { range: 10.0, ..cf() };
        let t = 0.2747;
        for s in [0.01, 0.3, 1.0, 5.0] {
            let rmax = CUTOFF_WIDTHS * p.width(s);
            let n = 20_000;
            let dr = rmax / n as f64;
            let flux: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    p.air_density * p.velocity(t, s, r).powi(2) * 2.0 * PI * r * dr
                })
                .sum();
            // The cut at 2b drops e^{-8} of the flux.
            let expected = t * (1.0 - (-8.0f64).exp());
            assert!((flux / expected - 1.0).abs() < 1e-6, "s = {s}: flux {flux}");
        }
    }

    /// At the rotor plane the centreline speed is momentum theory's fully
    /// contracted wake, 2 v_h, with v_h = √(T/2ρA) ≈ 4.0 m/s for a
    /// Crazyflie (the number in the aero notes).
    #[test]
    fn speed_at_the_rotor_is_twice_the_induced_velocity() {
        let p = cf();
        let t = 0.027 * 9.81;
        let vh = p.induced_velocity(t);
        assert!((vh - 4.0).abs() < 0.1, "{vh}");
        let u0 = p.velocity(t, 1e-12, 0.0);
        assert!((u0 / (2.0 * vh) - 1.0).abs() < 1e-9, "{u0}");
    }

    #[test]
    fn no_force_above_the_source_beyond_the_range_or_outside_the_cut() {
        let p = cf();
        let down = -Vector3::z();
        assert_eq!(p.force_at(0.27, &down, &Vector3::new(0.0, 0.0, 0.3)), Vector3::zeros());
        assert_eq!(p.force_at(0.27, &down, &Vector3::new(0.0, 0.0, -1.6)), Vector3::zeros());
        let b = p.width(0.3);
        let edge = CUTOFF_WIDTHS * b;
        assert_eq!(
            p.force_at(0.27, &down, &Vector3::new(edge * 1.001, 0.0, -0.3)),
            Vector3::zeros()
        );
        let f = p.force_at(0.27, &down, &Vector3::new(0.0, 0.0, -0.3));
        assert!(f.z < 0.0 && f.x == 0.0 && f.y == 0.0, "{f}");
        // Every point with force lies within `reach`.
        assert!(p.reach() >= p.range && p.reach() < p.range + edge.max(1.0));
    }

    /// The force does not depend on ρ (a denser jet is slower for the same
    /// momentum flux) and is linear in thrust.
    #[test]
    fn force_is_linear_in_thrust_and_independent_of_density() {
        let p = cf();
        let thin = DownwashParams {
            air_density: 0.9,
            ..cf()
        };
        let (a, b) = (p.force(0.27, 0.3, 0.02), thin.force(0.27, 0.3, 0.02));
        assert!((a / b - 1.0).abs() < 1e-12);
        assert!((p.force(0.54, 0.3, 0.02) / a - 2.0).abs() < 1e-12);
        // Closed form F = C_d S_f T e^{−2r²/b²} / (π b²), and the per-step path.
        let axis = Vector3::new(0.6, 0.0, -0.8);
        let d = axis * 0.3 + Vector3::new(0.016, 0.05, 0.012);
        let (slow, fast) = (p.force_at(0.27, &axis, &d), p.wake().force_at(0.27, &axis, &d));
        assert!(
            slow.norm() > 1e-3 && (fast - slow).norm() <= 1e-12 * slow.norm(),
            "{slow} {fast}"
        );
        let bw = p.width(0.3);
        let closed = p.drag_area * 0.27 * (-2.0 * 0.02f64.powi(2) / (bw * bw)).exp() / (PI * bw * bw);
        assert!((a / closed - 1.0).abs() < 1e-12, "{a} vs {closed}");
    }

    /// The wake is the open-closed slab 0 < s ≤ range below the disks: a
    /// body level with the source (s = 0), above it or beyond the range
    /// feels nothing, in the speed, the force and both `force_at` paths,
    /// and "nothing" is the zero vector itself (+0.0 in every component,
    /// as `Vector3::zeros()`), so it prints and sums like no force at all.
    /// On the range itself the wake still acts (the bound is inclusive).
    #[test]
    fn the_wake_is_the_slab_below_the_disks_and_outside_it_the_force_is_plus_zero() {
        let p = cf();
        let t = 0.27;
        let down = -Vector3::z();
        for s in [0.0, -0.0, -0.1, p.range * 1.001, p.range + 0.5] {
            assert_eq!(p.velocity(t, s, 0.0), 0.0, "speed at s = {s}");
            assert_eq!(p.velocity(t, s, 0.01), 0.0, "speed at s = {s}, r = 0.01");
            assert_eq!(p.force(t, s, 0.0), 0.0, "force at s = {s}");
        }
        assert!(p.velocity(t, p.range, 0.0) > 0.0, "the range is inside the wake");
        assert!(p.force(t, p.range, 0.0) > 0.0);
        let positive_zero = |f: Vector3<f64>| f.iter().all(|c| c.to_bits() == 0);
        // Level with the source (beside it, within the source width), above
        // it, and beyond the range, on and off the axis.
        for d in [
            Vector3::new(0.02, 0.0, 0.0),
            Vector3::new(0.0, 0.03, 0.0),
            Vector3::new(0.01, 0.0, 0.2),
            Vector3::new(0.0, 0.0, -1.6),
            Vector3::new(0.01, 0.01, -2.0),
        ] {
            let slow = p.force_at(t, &down, &d);
            let fast = p.wake().force_at(t, &down, &d);
            assert!(positive_zero(slow), "slow path at {d}: {slow:?}");
            assert!(positive_zero(fast), "per-step path at {d}: {fast:?}");
        }
        // A tilted axis (negative components) too.
        let axis = Vector3::new(-0.6, 0.0, -0.8);
        let beside = Vector3::new(0.0, 0.02, 0.0);
        assert_eq!(beside.dot(&axis), 0.0);
        assert!(positive_zero(p.force_at(t, &axis, &beside)));
        assert!(positive_zero(p.wake().force_at(t, &axis, &beside)));
    }

    /// The radial cut is inclusive: at exactly r = 2b the speed is
    /// e^{−r²/b²} = e^{−4} of the centreline speed and the force
    /// e^{−8} of the centreline force (the value `CUTOFF_WIDTHS`'s doc
    /// gives), just beyond it they are 0.
    #[test]
    fn at_exactly_two_widths_the_wake_still_acts() {
        let p = cf();
        let (t, s) = (0.27, 0.4);
        let b = p.width(s);
        let edge = CUTOFF_WIDTHS * b;
        let ratio = p.velocity(t, s, edge) / p.velocity(t, s, 0.0);
        assert!((ratio / (-4.0f64).exp() - 1.0).abs() < 1e-12, "{ratio}");
        assert_eq!(p.velocity(t, s, edge * (1.0 + 1e-12)), 0.0);
        // The per-step path, with numbers chosen so that the edge is hit
        // exactly in floating point: b₀ = 0.25, k = 0.25, s = 1 → b = 0.5,
        // and the body 1 m off the axis: r² = 1 = (2b)².
        let w = Wake {
            source_width: 0.25,
            spread: 0.25,
            range: 2.0,
            drag_area_over_pi: 1.0,
        };
        let down = -Vector3::z();
        let on_axis = w.force_at(t, &down, &Vector3::new(0.0, 0.0, -1.0));
        let at_edge = w.force_at(t, &down, &Vector3::new(1.0, 0.0, -1.0));
        // F = (C_d S_f/π) T e^{−2r²/b²} / b² with C_d S_f/π = 1.
        assert!((on_axis.z + t / 0.25).abs() < 1e-15, "{on_axis}");
        assert!(
            (at_edge.z / on_axis.z / (-8.0f64).exp() - 1.0).abs() < 1e-12,
            "{at_edge}"
        );
        assert_eq!(
            w.force_at(t, &down, &Vector3::new(1.0 + 1e-12, 0.0, -1.0)),
            Vector3::zeros()
        );
        // Level with this source, 0.1 m beside it (inside 2b₀ = 0.5): nothing.
        assert_eq!(w.force_at(t, &down, &Vector3::new(0.1, 0.0, 0.0)), Vector3::zeros());
        // Both paths are F along the axis with the closed-form magnitude.
        let d = Vector3::new(0.03, -0.02, -0.5);
        let bw = p.width(0.5);
        let closed = p.drag_area * t * (-2.0 * 0.0013 / (bw * bw)).exp() / (PI * bw * bw);
        for f in [p.force_at(t, &down, &d), p.wake().force_at(t, &down, &d)] {
            assert!((f - down * closed).norm() <= 1e-12 * closed, "{f} vs {closed}");
        }
    }
}
