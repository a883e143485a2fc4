//! The vehicle step for several drones at once, one drone per SIMD lane
//! (issue 30): every operation of [`super::inner_loop::wrench_with`] done
//! lane by lane on `[f64; N]`, in the same order, so each lane gives the
//! scalar step's bits (IEEE arithmetic is per lane; the test
//! `lanes_match_the_scalar_step_bit_for_bit` checks it). The compiler turns
//! the lane loops into packed instructions (two f64 per SSE2 register),
//! which is where the time goes: the step is arithmetic-bound. On x86-64
//! the lanes are SSE2 registers (explicit intrinsics: the compiler's own
//! vectorisation of the array form left a third of the arithmetic scalar).

use nalgebra::Vector3;
use std::ops::{Add, Div, Mul, Sub};

use super::inner_loop::{BodyState, LoopConstants, VehicleState, Wrench, MIN_VERTICAL_ACCEL_FRACTION};
use super::params::{VehicleParams, GRAVITY};

/// Drones per lane group.
pub const LANES: usize = 4;

/// One f64 per drone of a group: on x86-64 two SSE2 registers (SSE2 is part
/// of the x86-64 baseline, so no runtime detection), elsewhere an array the
/// compiler may vectorise. Both are IEEE arithmetic lane by lane.
#[derive(Clone, Copy)]
struct L(Inner);

#[cfg(target_arch = "x86_64")]
type Inner = [std::arch::x86_64::__m128d; LANES / 2];
#[cfg(not(target_arch = "x86_64"))]
type Inner = [f64; LANES];

#[cfg(target_arch = "x86_64")]
mod simd {
    //! SSE2 (x86-64 baseline) lane operations.
    pub use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_and_pd, _mm_andnot_pd, _mm_cmpgt_pd, _mm_cmplt_pd, _mm_cmpneq_pd, _mm_div_pd,
        _mm_max_pd, _mm_movemask_pd, _mm_mul_pd, _mm_or_pd, _mm_set1_pd, _mm_set_pd, _mm_sqrt_pd, _mm_storeu_pd,
        _mm_sub_pd,
    };
    /// mask ? a : b, per lane (mask lanes all-ones or all-zeros).
    #[inline(always)]
    pub fn select(mask: __m128d, a: __m128d, b: __m128d) -> __m128d {
        // SAFETY: SSE2 is enabled on every x86-64 target.
        unsafe { _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b)) }
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt, $intr:ident) => {
        impl $tr for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                let mut r = self.0;
                for i in 0..r.len() {
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: SSE2 is enabled on every x86-64 target.
                    {
                        r[i] = unsafe { simd::$intr(r[i], o.0[i]) };
                    }
                    #[cfg(not(target_arch = "x86_64"))]
                    {
                        r[i] = r[i] $op o.0[i];
                    }
                }
                L(r)
            }
        }
    };
}
lane_op!(Add, add, +, _mm_add_pd);
lane_op!(Sub, sub, -, _mm_sub_pd);
lane_op!(Mul, mul, *, _mm_mul_pd);
lane_op!(Div, div, /, _mm_div_pd);

#[cfg(target_arch = "x86_64")]
impl L {
    #[inline(always)]
    fn splat(x: f64) -> L {
        // SAFETY: SSE2 is enabled on every x86-64 target.
        L([unsafe { simd::_mm_set1_pd(x) }; LANES / 2])
    }
    #[inline(always)]
    fn from_lanes(v: [f64; LANES]) -> L {
        // SAFETY: as above.
        L(std::array::from_fn(|h| unsafe {
            simd::_mm_set_pd(v[2 * h + 1], v[2 * h])
        }))
    }
    #[inline(always)]
    fn lanes(self) -> [f64; LANES] {
        let mut out = [0.0; LANES];
        for (h, r) in self.0.iter().enumerate() {
            // SAFETY: as above; the slice holds two f64.
            unsafe { simd::_mm_storeu_pd(out[2 * h..].as_mut_ptr(), *r) };
        }
        out
    }
    #[inline(always)]
    fn sqrt(self) -> L {
        // SAFETY: as above.
        L(self.0.map(|r| unsafe { simd::_mm_sqrt_pd(r) }))
    }
    /// f64::max against a constant that is not NaN: maxpd returns its second
    /// operand when the first is NaN, as f64::max returns the non-NaN one.
    #[inline(always)]
    fn max(self, m: f64) -> L {
        let m = Self::splat(m).0[0];
        // SAFETY: as above.
        L(self.0.map(|r| unsafe { simd::_mm_max_pd(r, m) }))
    }
    /// f64::clamp lane by lane: x < lo → lo, then x > hi → hi (NaN stays).
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> L {
        let (lo, hi) = (Self::splat(lo).0[0], Self::splat(hi).0[0]);
        // SAFETY: as above.
        L(self.0.map(|x| unsafe {
            let x = simd::select(simd::_mm_cmplt_pd(x, lo), lo, x);
            simd::select(simd::_mm_cmpgt_pd(x, hi), hi, x)
        }))
    }
    /// Lanes where self > o.
    #[inline(always)]
    fn gt(self, o: L) -> Mask {
        // SAFETY: as above.
        Mask(std::array::from_fn(|h| unsafe {
            simd::_mm_cmpgt_pd(self.0[h], o.0[h])
        }))
    }
    /// Lanes where self != o (true for NaN, as `!=`).
    #[inline(always)]
    fn ne(self, o: L) -> Mask {
        // SAFETY: as above.
        Mask(std::array::from_fn(|h| unsafe {
            simd::_mm_cmpneq_pd(self.0[h], o.0[h])
        }))
    }
}

/// A per-lane condition.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Mask([std::arch::x86_64::__m128d; LANES / 2]);

#[cfg(target_arch = "x86_64")]
impl Mask {
    /// mask ? a : b.
    #[inline(always)]
    fn select(self, a: L, b: L) -> L {
        L(std::array::from_fn(|h| simd::select(self.0[h], a.0[h], b.0[h])))
    }
    #[inline(always)]
    fn lanes(self) -> [bool; LANES] {
        let mut out = [false; LANES];
        for (h, m) in self.0.iter().enumerate() {
            // SAFETY: SSE2 is enabled on every x86-64 target.
            let bits = unsafe { simd::_mm_movemask_pd(*m) };
            out[2 * h] = bits & 1 != 0;
            out[2 * h + 1] = bits & 2 != 0;
        }
        out
    }
}

#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy)]
struct Mask([bool; LANES]);

#[cfg(not(target_arch = "x86_64"))]
impl Mask {
    fn select(self, a: L, b: L) -> L {
        L(std::array::from_fn(|i| if self.0[i] { a.0[i] } else { b.0[i] }))
    }
    fn lanes(self) -> [bool; LANES] {
        self.0
    }
}

#[cfg(not(target_arch = "x86_64"))]
impl L {
    fn splat(x: f64) -> L {
        L([x; LANES])
    }
    fn from_lanes(v: [f64; LANES]) -> L {
        L(v)
    }
    fn lanes(self) -> [f64; LANES] {
        self.0
    }
    fn sqrt(self) -> L {
        L(self.0.map(f64::sqrt))
    }
    fn max(self, m: f64) -> L {
        L(self.0.map(|x| x.max(m)))
    }
    fn clamp(self, lo: f64, hi: f64) -> L {
        L(self.0.map(|x| {
            let x = if x < lo { lo } else { x };
            if x > hi {
                hi
            } else {
                x
            }
        }))
    }
    fn gt(self, o: L) -> Mask {
        Mask(std::array::from_fn(|i| self.0[i] > o.0[i]))
    }
    fn ne(self, o: L) -> Mask {
        Mask(std::array::from_fn(|i| self.0[i] != o.0[i]))
    }
}

#[derive(Clone, Copy)]
struct V {
    x: L,
    y: L,
    z: L,
}

impl V {
    #[inline(always)]
    fn gather(f: impl Fn(usize) -> Vector3<f64>) -> V {
        let (mut x, mut y, mut z) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for i in 0..LANES {
            let v = f(i);
            (x[i], y[i], z[i]) = (v.x, v.y, v.z);
        }
        V {
            x: L::from_lanes(x),
            y: L::from_lanes(y),
            z: L::from_lanes(z),
        }
    }
    /// The drones' vectors, lane by lane.
    #[inline(always)]
    fn lanes(&self) -> [Vector3<f64>; LANES] {
        let (x, y, z) = (self.x.lanes(), self.y.lanes(), self.z.lanes());
        std::array::from_fn(|i| Vector3::new(x[i], y[i], z[i]))
    }
    #[inline(always)]
    fn add(self, o: V) -> V {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
    #[inline(always)]
    fn sub(self, o: V) -> V {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    #[inline(always)]
    fn scale(self, s: L) -> V {
        V {
            x: s * self.x,
            y: s * self.y,
            z: s * self.z,
        }
    }
    #[inline(always)]
    fn unscale(self, s: L) -> V {
        V {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
    /// nalgebra's `component_mul` by a constant vector.
    #[inline(always)]
    fn cmul(self, c: &Vector3<f64>) -> V {
        V {
            x: self.x * L::splat(c.x),
            y: self.y * L::splat(c.y),
            z: self.z * L::splat(c.z),
        }
    }
    #[inline(always)]
    fn dot(self, o: V) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    fn cross(self, b: V) -> V {
        V {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }
    /// nalgebra's `normalize`: v / √(0 + v·v).
    #[inline(always)]
    fn normalize(self) -> V {
        self.unscale((L::splat(0.0) + self.dot(self)).sqrt())
    }
}

/// [`super::inner_loop::wrench_with`] for `LANES` drones: `states`, `bodies`,
/// `cmds` and `out` hold exactly `LANES` each.
pub fn wrench_lanes(
    params: &VehicleParams,
    k: &LoopConstants,
    states: &mut [VehicleState],
    bodies: &[BodyState],
    cmds: &[Vector3<f64>],
    out: &mut [Wrench],
) {
    let (states, bodies, cmds, out) = (
        &mut states[..LANES],
        &bodies[..LANES],
        &cmds[..LANES],
        &mut out[..LANES],
    );
    let vel = V::gather(|i| bodies[i].vel_w);
    let cmd = V::gather(|i| cmds[i]);
    // Velocity loop.
    let mut a = cmd
        .sub(vel)
        .scale(L::splat(params.velocity_gain))
        .add(V {
            x: L::splat(0.0),
            y: L::splat(0.0),
            z: L::splat(GRAVITY),
        })
        .add(vel.scale(L::splat(k.drag_per_mass)));
    a.z = a.z.max(MIN_VERTICAL_ACCEL_FRACTION * GRAVITY);
    let horiz = (a.x * a.x + a.y * a.y).sqrt();
    let horiz_max = a.z * L::splat(k.tan_max_tilt);
    let ratio = horiz_max / horiz;
    let limited = horiz.gt(horiz_max);
    a.x = limited.select(a.x * ratio, a.x);
    a.y = limited.select(a.y * ratio, a.y);
    let z_des = a.normalize();
    // The rotation matrix of each body's quaternion (nalgebra's formula).
    let (mut qi, mut qj, mut qk, mut qw) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for (n, b) in bodies.iter().enumerate() {
        let q = b.rot_wb.quaternion();
        (qi[n], qj[n], qk[n], qw[n]) = (q.i, q.j, q.k, q.w);
    }
    let (i, j, kq, w) = (
        L::from_lanes(qi),
        L::from_lanes(qj),
        L::from_lanes(qk),
        L::from_lanes(qw),
    );
    let two = L::splat(2.0);
    let (ww, ii, jj, kk) = (w * w, i * i, j * j, kq * kq);
    let (ij, wk, wj, ik, jk, wi) = (
        i * j * two,
        w * kq * two,
        w * j * two,
        i * kq * two,
        j * kq * two,
        w * i * two,
    );
    let r0 = V {
        x: ww + ii - jj - kk,
        y: wk + ij,
        z: ik - wj,
    };
    let r1 = V {
        x: ij - wk,
        y: ww - ii + jj - kk,
        z: wi + jk,
    };
    let r2 = V {
        x: wj + ik,
        y: jk - wi,
        z: ww - ii - jj + kk,
    };
    let thrust = (L::splat(params.mass) * a.dot(r2)).clamp(k.collective_min, k.collective_max);
    // Attitude loop.
    let heading = V::gather(|i| states[i].heading_w);
    let y_d = z_des.cross(heading).normalize();
    let x_d = y_d.cross(z_des);
    let half = L::splat(0.5);
    let e_b = V {
        x: r2.dot(y_d) - r1.dot(z_des),
        y: r0.dot(z_des) - r2.dot(x_d),
        z: r1.dot(x_d) - r0.dot(y_d),
    }
    .scale(half);
    let om = V::gather(|i| bodies[i].omega_b);
    let ang_acc = e_b.cmul(&k.kp).sub(om.cmul(&k.kd));
    let torque_b = ang_acc.cmul(&k.inertia).add(om.cross(om.cmul(&k.inertia)));
    // Mixer, rotor limits and lag, wrench of the lagged rotors.
    let m = &k.mixer;
    let (inv_4d, inv_4k) = (L::splat(m.inv_4d()), L::splat(m.inv_4k()));
    let quarter = thrust / L::splat(4.0);
    let (f_lo, f_hi, decay) = (
        params.rotor_thrust_min,
        params.rotor_thrust_max,
        L::splat(k.rotor_decay),
    );
    let mut saturated = [false; LANES];
    let mut actual = [L::splat(0.0); 4];
    let mut commanded = [[0.0; LANES]; 4];
    for (r, act) in actual.iter_mut().enumerate() {
        let (xs, ys, yaw) = (
            L::splat(super::mixer::X_SIGN[r]),
            L::splat(super::mixer::Y_SIGN[r]),
            L::splat(super::mixer::YAW_SIGN[r]),
        );
        let raw = quarter + (ys * torque_b.x - xs * torque_b.y) * inv_4d + yaw * torque_b.z * inv_4k;
        let cmd = raw.clamp(f_lo, f_hi);
        let prev = L::from_lanes(std::array::from_fn(|n| states[n].rotors.actual[r]));
        *act = cmd + (prev - cmd) * decay;
        for (s, c) in saturated.iter_mut().zip(cmd.ne(raw).lanes()) {
            *s |= c;
        }
        commanded[r] = cmd.lanes();
    }
    let actual_lanes = actual.map(L::lanes);
    let (d, kt) = (L::splat(m.arm_offset()), L::splat(m.torque_coefficient()));
    let mut t_act = L::splat(0.0);
    let mut tau = V {
        x: L::splat(0.0),
        y: L::splat(0.0),
        z: L::splat(0.0),
    };
    for (r, f) in actual.iter().enumerate() {
        let (xs, ys, yaw) = (
            L::splat(super::mixer::X_SIGN[r]),
            L::splat(super::mixer::Y_SIGN[r]),
            L::splat(super::mixer::YAW_SIGN[r]),
        );
        t_act = t_act + *f;
        tau.x = tau.x + ys * d * *f;
        tau.y = tau.y - xs * d * *f;
        tau.z = tau.z + yaw * kt * *f;
    }
    let force = r2.scale(t_act).sub(vel.scale(L::splat(params.drag_coefficient)));
    let torque = r0.scale(tau.x).add(r1.scale(tau.y)).add(r2.scale(tau.z));
    let (limited, z_des, force, torque) = (limited.lanes(), z_des.lanes(), force.lanes(), torque.lanes());
    for (n, (s, o)) in states.iter_mut().zip(out.iter_mut()).enumerate() {
        s.tilt_limited = limited[n];
        s.thrust_axis_cmd = z_des[n];
        s.rotor_saturated = saturated[n];
        for r in 0..4 {
            s.rotors.commanded[r] = commanded[r][n];
            s.rotors.actual[r] = actual_lanes[r][n];
        }
        *o = Wrench {
            force_w: force[n],
            torque_w: torque[n],
        };
    }
}

/// [`super::inner_loop::wrench_with`] for every drone: groups of [`LANES`]
/// through [`wrench_lanes`], the rest one by one. All four slices have one
/// entry per drone.
pub fn wrench_all(
    params: &VehicleParams,
    k: &LoopConstants,
    states: &mut [VehicleState],
    bodies: &[BodyState],
    cmds: &[Vector3<f64>],
    out: &mut [Wrench],
) {
    let n = states.len();
    assert!(
        bodies.len() == n && cmds.len() == n && out.len() == n,
        "one entry per drone"
    );
    let grouped = n / LANES * LANES;
    for c in (0..grouped).step_by(LANES) {
        wrench_lanes(params, k, &mut states[c..], &bodies[c..], &cmds[c..], &mut out[c..]);
    }
    for i in grouped..n {
        out[i] = super::inner_loop::wrench_with(params, k, &mut states[i], &bodies[i], cmds[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::reference;

    /// Every lane of the grouped step is the scalar step to the bit (and so
    /// the pre-issue-30 step, `inner_loop::matches_the_reference_bit_for_bit`):
    /// 20,003 seeded flight states (five groups short of a full last group,
    /// so the scalar tail runs too), three steps each. A lane operation done
    /// in another order (e.g. the torque's sum r0 τx + (r1 τy + r2 τz)) or
    /// the tilt limit applied to every lane fails.
    #[test]
    fn lanes_match_the_scalar_step_bit_for_bit() {
        let p = crate::vehicle::params::load_vehicle(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/crazyflie.ron"),
        )
        .expect("shipped vehicle");
        let k = LoopConstants::new(&p, 1e-3);
        let samples = reference::sample_states(&p, 20_003, 31);
        let bodies: Vec<_> = samples.iter().map(|s| s.1).collect();
        let cmds: Vec<_> = samples.iter().map(|s| s.2).collect();
        let mut grouped: Vec<_> = samples.iter().map(|s| s.0).collect();
        let mut scalar = grouped.clone();
        let mut out = vec![
            Wrench {
                force_w: Vector3::zeros(),
                torque_w: Vector3::zeros()
            };
            samples.len()
        ];
        let bits = |v: &Vector3<f64>| v.map(f64::to_bits);
        for _ in 0..3 {
            wrench_all(&p, &k, &mut grouped, &bodies, &cmds, &mut out);
            for (i, s) in scalar.iter_mut().enumerate() {
                let w = super::super::inner_loop::wrench_with(&p, &k, s, &bodies[i], cmds[i]);
                assert_eq!(bits(&out[i].force_w), bits(&w.force_w), "drone {i}");
                assert_eq!(bits(&out[i].torque_w), bits(&w.torque_w), "drone {i}");
                let g = &grouped[i];
                assert_eq!(
                    g.rotors.actual.map(f64::to_bits),
                    s.rotors.actual.map(f64::to_bits),
                    "drone {i}"
                );
                assert_eq!(
                    g.rotors.commanded.map(f64::to_bits),
                    s.rotors.commanded.map(f64::to_bits)
                );
                assert_eq!(bits(&g.thrust_axis_cmd), bits(&s.thrust_axis_cmd));
                assert_eq!(
                    (g.tilt_limited, g.rotor_saturated),
                    (s.tilt_limited, s.rotor_saturated),
                    "drone {i}"
                );
            }
        }
    }
}
