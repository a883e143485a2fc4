//! The aerodynamic field of a run: every drone's wake acting on the drones
//! below it, plus the wind, evaluated each physics step.
//!
//! Pairs: a Verlet list per source. The candidate bodies of every source
//! are found by sort-and-sweep along x with the wake's reach plus a skin as
//! cutoff, and kept until some drone has moved more than half the skin
//! since (then all lists are rebuilt); a source whose thrust axis has
//! turned more than [`ANGLE_SKIN`] since its list was built gets its own
//! list refreshed from the same sorted positions. A body is a candidate of
//! a source when it lies within the reach, not above the source, and close
//! enough to the source's axis line to be in the wake of any axis within
//! the angle skin, now or after both moved up to half the skin
//! (docs/aero.md, "Finding the pairs"). Each step evaluates the exact force on the candidates only:
//! O(N + pairs) per step, O(N log N + the sweep's window) per rebuild, and
//! O(window) per refreshed source.

use super::downwash::{DownwashParams, Wake, CUTOFF_WIDTHS};
use super::wind::{Wind, WindModel};
use nalgebra::Vector3;
use serde::Serialize;

/// What the aerodynamics did in a run (`summary.json`'s `aero`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AeroSummary {
    /// The models that were on, named (docs/aero.md).
    pub model: String,
    /// Largest downwash force on any robot in any step (N); 0 without downwash.
    pub peak_downwash_force: f64,
    /// The robot that felt it and the start of that step (s).
    pub peak_downwash_robot: Option<usize>,
    pub peak_downwash_time: Option<f64>,
    /// Σ over robots of ∫ |F_downwash| dt (N·s): how hard and how long the
    /// formation was pushed by wakes.
    pub downwash_impulse: f64,
    /// Fraction of steps in which some robot was inside a wake.
    pub steps_in_wake_fraction: f64,
    /// Candidate-list work of the pair search (full rebuilds, single-source refreshes).
    pub pair_list_rebuilds: u64,
    pub pair_list_refreshes: u64,
}

impl AeroConfig {
    /// The models on, in words.
    pub fn model(&self) -> String {
        let wind = match self.wind {
            WindModel::None => "no wind",
            WindModel::Constant(_) => "constant wind through linear drag",
            WindModel::Gust { .. } => "sinusoidal gust through linear drag",
            WindModel::Dryden(_) => "Dryden turbulence (MIL-F-8785C) through linear drag",
        };
        match self.downwash {
            Some(_) => format!("downwash: momentum-theory Gaussian jet, drag on the body in it; {wind}"),
            None => format!("no downwash; {wind}"),
        }
    }
}

/// Verlet skin (m): all lists are rebuilt once a drone has moved half of it.
pub const SKIN: f64 = 0.1;

/// Angle skin (rad): a source's list is refreshed once its thrust axis has
/// turned this far from the axis the list was built with. Small, so that a
/// level drone's list holds only what is nearly below it (a 1 m lattice's
/// diagonal neighbours stay out); tilting drones refresh their own list
/// (a window of the sorted array) often.
pub const ANGLE_SKIN: f64 = 0.1;

/// What the world asked for (validated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroConfig {
    /// The downwash model, when on.
    pub downwash: Option<DownwashParams>,
    pub wind: WindModel,
}

/// One drone as a wake source this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Source {
    /// Position (m, world).
    pub pos: Vector3<f64>,
    /// Unit direction the wake flows in (minus the body z axis, world).
    pub flow: Vector3<f64>,
    /// Total rotor thrust (N).
    pub thrust: f64,
}

/// Candidate lists and what they were built from.
#[derive(Debug, Clone, Default)]
struct Verlet {
    /// Candidate bodies of each source, ascending.
    targets: Vec<Vec<u32>>,
    /// Positions at the last full rebuild.
    built_at: Vec<Vector3<f64>>,
    /// The axis each source's list was built with.
    axis_at: Vec<Vector3<f64>>,
    /// Sources sorted by built x (kept between rebuilds: near-sorted re-sorts),
    /// and those x.
    order: Vec<usize>,
    sorted_x: Vec<f64>,
    rebuilds: u64,
    refreshes: u64,
}

/// Per-run state of the aerodynamic field.
#[derive(Debug, Clone)]
pub struct AeroField {
    downwash: Option<DownwashParams>,
    wind: Wind,
    verlet: Verlet,
}

impl AeroField {
    /// `_max_tilt` (rad), the vehicle's tilt limit, is not needed: lists
    /// follow each source's axis.
    pub fn new(cfg: &AeroConfig, dt: f64, _max_tilt: f64) -> Self {
        Self {
            downwash: cfg.downwash,
            wind: Wind::new(cfg.wind, dt),
            verlet: Verlet::default(),
        }
    }

    pub fn has_downwash(&self) -> bool {
        self.downwash.is_some()
    }

    pub fn has_wind(&self) -> bool {
        !self.wind.is_calm()
    }

    /// The wind velocity (m/s, world) for the step starting at `t`.
    pub fn wind(&mut self, t: f64) -> Vector3<f64> {
        self.wind.next(t)
    }

    /// (full rebuilds, single-source refreshes) of the candidate lists.
    pub fn counters(&self) -> (u64, u64) {
        (self.verlet.rebuilds, self.verlet.refreshes)
    }

    /// Adds every wake's force on every drone (N, world) into `out`
    /// (one entry per source, same order).
    pub fn downwash(&mut self, sources: &[Source], out: &mut [Vector3<f64>]) {
        let Some(p) = self.downwash else { return };
        if self.needs_rebuild(sources) {
            self.rebuild(&p, sources);
        } else {
            let turned = ANGLE_SKIN.cos();
            for (i, s) in sources.iter().enumerate() {
                if s.flow.dot(&self.verlet.axis_at[i]) < turned {
                    self.verlet.refreshes += 1;
                    self.refresh(&p, sources, i);
                }
            }
        }
        let wake: Wake = p.wake();
        for (src, targets) in sources.iter().zip(&self.verlet.targets) {
            for &j in targets {
                let j = j as usize;
                out[j] += wake.force_at(src.thrust, &src.flow, &(sources[j].pos - src.pos));
            }
        }
    }

    fn needs_rebuild(&self, sources: &[Source]) -> bool {
        let v = &self.verlet;
        v.built_at.len() != sources.len()
            || sources
                .iter()
                .zip(&v.built_at)
                .any(|(s, b)| (s.pos - b).norm_squared() > 0.25 * SKIN * SKIN)
    }

    /// Sorts the sources along x (insertion sort on the previous order)
    /// and rebuilds every list.
    fn rebuild(&mut self, p: &DownwashParams, sources: &[Source]) {
        let v = &mut self.verlet;
        v.rebuilds += 1;
        v.built_at.clear();
        v.built_at.extend(sources.iter().map(|s| s.pos));
        v.axis_at.resize(sources.len(), Vector3::zeros());
        v.targets.resize(sources.len(), Vec::new());
        if v.order.len() != sources.len() {
            v.order = (0..sources.len()).collect();
        }
        let x = |i: usize| sources[i].pos.x;
        for k in 1..v.order.len() {
            let mut m = k;
            while m > 0 && x(v.order[m - 1]) > x(v.order[m]) {
                v.order.swap(m - 1, m);
                m -= 1;
            }
        }
        v.sorted_x.clear();
        v.sorted_x.extend(v.order.iter().map(|&i| x(i)));
        for i in 0..sources.len() {
            self.refresh(p, sources, i);
        }
    }

    /// Source `i`'s list from the built positions and its current axis a₀:
    /// with d = p_j − p_i at the last rebuild, δ the angle skin and ε the
    /// skin, body j is a candidate when |d| ≤ reach + ε, d·a₀ ≥ −(|d| + ε)δ − ε
    /// (not above the source) and its distance from the axis line
    /// |d − (d·a₀)a₀| ≤ 2b₀ + ε + (2k + sin δ)(|d| + ε).
    fn refresh(&mut self, p: &DownwashParams, sources: &[Source], i: usize) {
        let v = &mut self.verlet;
        let a0 = sources[i].flow;
        v.axis_at[i] = a0;
        let cut = p.reach() + SKIN;
        let e = CUTOFF_WIDTHS * p.source_width() + SKIN;
        let widen = CUTOFF_WIDTHS * p.spread + ANGLE_SKIN.sin();
        let pi = v.built_at[i];
        let lo = v.sorted_x.partition_point(|&x| x < pi.x - cut);
        let hi = v.sorted_x.partition_point(|&x| x <= pi.x + cut);
        let list = &mut v.targets[i];
        list.clear();
        for &j in &v.order[lo..hi] {
            if j == i {
                continue;
            }
            let d = v.built_at[j] - pi;
            let d2 = d.norm_squared();
            if d2 > cut * cut {
                continue;
            }
            let (n, s) = (d2.sqrt() + SKIN, d.dot(&a0));
            let beside2 = (d2 - s * s).max(0.0);
            let width = e + widen * n;
            if s >= -n * ANGLE_SKIN - SKIN && beside2 <= width * width {
                list.push(j as u32);
            }
        }
        // A fixed evaluation order: the sums into each body are the same
        // bits for the same positions.
        list.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn cf() -> DownwashParams {
        let a = 4.0 * std::f64::consts::PI * 0.0231f64.powi(2);
        DownwashParams {
            air_density: 1.225,
            rotor_disk_area: a,
            drag_area: 1.18 * a,
            spread: 0.2,
            range: 1.5,
        }
    }

    /// The Verlet lists with their cones find exactly the forces of the
    /// brute O(N²) sum, for random swarms whose thrust axes swing up to
    /// 40° from vertical, over many steps of motion (full rebuilds,
    /// single-source refreshes and kept lists all exercised).
    #[test]
    fn verlet_lists_give_the_brute_force_sum() {
        let p = cf();
        let cfg = AeroConfig {
            downwash: Some(p),
            wind: WindModel::None,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 120;
        let mut field = AeroField::new(&cfg, 1e-3, 30f64.to_radians());
        let mut sources: Vec<Source> = (0..n)
            .map(|_| Source {
                pos: Vector3::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(0.0..3.0),
                ),
                flow: -Vector3::z(),
                thrust: 0.27,
            })
            .collect();
        let vel: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::from_fn(|_, _| rng.random_range(-0.3..0.3)))
            .collect();
        let swing: Vec<(f64, f64, f64)> = (0..n)
            .map(|_| {
                (
                    rng.random_range(0.5..4.0),
                    rng.random_range(0.0..6.3),
                    rng.random_range(0.0..6.3),
                )
            })
            .collect();
        let mut nonzero = 0;
        for step in 0..300 {
            let t = step as f64 * 0.01;
            for ((s, v), (w, ph, az)) in sources.iter_mut().zip(&vel).zip(&swing) {
                s.pos += v * 0.01;
                let tilt = 40f64.to_radians() * (w * t + ph).sin();
                let az = az + 0.3 * t;
                s.flow = -Vector3::new(tilt.sin() * az.cos(), tilt.sin() * az.sin(), tilt.cos());
            }
            let mut fast = vec![Vector3::zeros(); n];
            field.downwash(&sources, &mut fast);
            let wake = p.wake();
            for j in 0..n {
                let mut brute = Vector3::zeros();
                for i in 0..n {
                    if i != j {
                        let (s, b) = (&sources[i], &sources[j]);
                        brute += wake.force_at(s.thrust, &s.flow, &(b.pos - s.pos));
                    }
                }
                assert!(
                    (fast[j] - brute).norm() <= 1e-12 * (1.0 + brute.norm()),
                    "step {step} body {j}: {} vs {}",
                    fast[j],
                    brute
                );
                nonzero += usize::from(brute.norm() > 0.0);
            }
        }
        let (rebuilds, refreshes) = field.counters();
        eprintln!("{nonzero} body-steps in a wake, {rebuilds} rebuilds, {refreshes} refreshes");
        assert!(nonzero > 1000, "the test must see wakes: {nonzero}");
        assert!(rebuilds > 5 && rebuilds < 300, "{rebuilds}");
        assert!(refreshes > 100, "{refreshes}");
    }

    /// A source that turns toward a body gets its list refreshed and pushes it.
    #[test]
    fn a_source_that_turns_is_not_missed() {
        let p = cf();
        let cfg = AeroConfig {
            downwash: Some(p),
            wind: WindModel::None,
        };
        let mut field = AeroField::new(&cfg, 1e-3, 10f64.to_radians());
        let tilt = 70f64.to_radians();
        let flow = -Vector3::new(tilt.sin(), 0.0, tilt.cos());
        let mut sources = [
            Source {
                pos: Vector3::zeros(),
                flow: -Vector3::z(),
                thrust: 0.27,
            },
            Source {
                pos: flow * 0.3,
                flow: -Vector3::z(),
                thrust: 0.27,
            },
        ];
        let mut out = [Vector3::zeros(); 2];
        field.downwash(&sources, &mut out);
        assert_eq!(out[1], Vector3::zeros(), "level: the body is beside the wake");
        sources[0].flow = flow;
        let mut out = [Vector3::zeros(); 2];
        field.downwash(&sources, &mut out);
        let expect = p.wake().force_at(0.27, &flow, &(flow * 0.3));
        assert!(expect.norm() > 0.01);
        assert_eq!(out[1], expect);
        assert_eq!(field.counters(), (1, 1));
    }

    /// The candidate test as the module doc and docs/aero.md ("Finding the
    /// pairs") state it, with d = p_body − p_source, δ = ANGLE_SKIN, ε = SKIN:
    /// |d| ≤ reach + ε, d·a₀ ≥ −(|d| + ε)δ − ε and
    /// |d − (d·a₀)a₀| ≤ 2b₀ + ε + (2k + sin δ)(|d| + ε).
    fn documented(p: &DownwashParams, a0: &Vector3<f64>, d: &Vector3<f64>) -> bool {
        let (eps, delta) = (SKIN, ANGLE_SKIN);
        let n = d.norm();
        let axial = d.dot(a0);
        let off_axis = (d - a0 * axial).norm();
        n <= p.reach() + eps
            && axial >= -(n + eps) * delta - eps
            && off_axis <= 2.0 * p.source_width() + eps + (2.0 * p.spread + delta.sin()) * (n + eps)
    }

    fn at(pos: Vector3<f64>, flow: Vector3<f64>) -> Source {
        Source {
            pos,
            flow,
            thrust: 0.27,
        }
    }

    fn field_of(p: &DownwashParams) -> AeroField {
        let cfg = AeroConfig {
            downwash: Some(*p),
            wind: WindModel::None,
        };
        AeroField::new(&cfg, 1e-3, 0.5)
    }

    /// The candidate lists after one step.
    fn lists(p: &DownwashParams, sources: &[Source]) -> Vec<Vec<u32>> {
        let mut field = field_of(p);
        let mut out = vec![Vector3::zeros(); sources.len()];
        field.downwash(sources, &mut out);
        field.verlet.targets.clone()
    }

    /// Every list is exactly the documented set (not merely a superset that
    /// gives the same forces): 400 drones in a 3 m cube, axes from vertical
    /// to horizontal in every azimuth.
    #[test]
    fn candidate_lists_are_exactly_the_documented_set() {
        let p = cf();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 400;
        let sources: Vec<Source> = (0..n)
            .map(|_| {
                let pos = Vector3::from_fn(|_, _| rng.random_range(-1.5..1.5));
                let (tilt, az): (f64, f64) = (rng.random_range(0.0..1.6), rng.random_range(0.0..6.3));
                at(
                    pos,
                    -Vector3::new(tilt.sin() * az.cos(), tilt.sin() * az.sin(), tilt.cos()),
                )
            })
            .collect();
        let got = lists(&p, &sources);
        let mut listed = 0;
        for i in 0..n {
            let (a0, pi) = (sources[i].flow, sources[i].pos);
            let want: Vec<u32> = (0..n)
                .filter(|&j| j != i && documented(&p, &a0, &(sources[j].pos - pi)))
                .map(|j| j as u32)
                .collect();
            assert_eq!(got[i], want, "source {i}");
            listed += want.len();
        }
        assert!(listed > 5 * n && listed < n * (n - 1) / 2, "{listed} candidates");
    }

    /// The smallest x in [lo, hi] with `outside(x)` (bisection; `outside`
    /// false at lo, true at hi, monotone).
    fn boundary(lo: f64, hi: f64, outside: impl Fn(f64) -> bool) -> f64 {
        let (mut lo, mut hi) = (lo, hi);
        assert!(!outside(lo) && outside(hi));
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if outside(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    /// Each bound of the documented test, approached from both sides (a
    /// relative margin of 1e-9): a body just inside it is listed (else its
    /// wake force could be missed), one just outside is not (else the list
    /// is wider than the bound says). The reach bound is inclusive to the
    /// bit: a body at exactly |d| = reach + ε is listed.
    #[test]
    fn a_body_just_inside_a_bound_is_listed_and_one_just_outside_is_not() {
        let p = cf();
        let (eps, delta) = (SKIN, ANGLE_SKIN);
        let down = -Vector3::z();
        let listed = |d: Vector3<f64>, flow: Vector3<f64>| -> bool {
            match lists(&p, &[at(Vector3::zeros(), flow), at(d, down)])[0].as_slice() {
                [] => false,
                [1] => true,
                other => panic!("{other:?}"),
            }
        };
        let width = |n: f64| 2.0 * p.source_width() + eps + (2.0 * p.spread + delta.sin()) * (n + eps);
        let cut = p.reach() + eps;
        // Off the axis, 0.5 m below a level source.
        let s = 0.5;
        let r = boundary(0.0, 2.0, |r| r > width((r * r + s * s).sqrt()));
        assert!(
            listed(Vector3::new(r * (1.0 - 1e-9), 0.0, -s), down),
            "inside the width, r = {r}"
        );
        assert!(
            !listed(Vector3::new(r * (1.0 + 1e-9), 0.0, -s), down),
            "outside the width, r = {r}"
        );
        assert!(listed(Vector3::new(0.0, -r * (1.0 - 1e-9), -s), down));
        assert!(!listed(Vector3::new(0.0, -r * (1.0 + 1e-9), -s), down));
        // Above the source's disk plane, 0.1 m off its axis.
        let off = 0.1;
        let h = boundary(0.0, 1.0, |h| -h < -((off * off + h * h).sqrt() + eps) * delta - eps);
        assert!(
            listed(Vector3::new(off, 0.0, h * (1.0 - 1e-9)), down),
            "inside the top, h = {h}"
        );
        assert!(
            !listed(Vector3::new(off, 0.0, h * (1.0 + 1e-9)), down),
            "above the top, h = {h}"
        );
        // Along the axis, at the reach, for a level and a tilted source.
        let tilted = -Vector3::new(0.5f64.sin(), 0.0, 0.5f64.cos());
        for a in [down, tilted] {
            assert!(listed(a * cut * (1.0 - 1e-9), a), "inside the reach along {a}");
            assert!(!listed(a * cut * (1.0 + 1e-9), a), "beyond the reach along {a}");
        }
        // Exactly at the reach (|d|² = cut² to the bit, and the body's x is
        // exactly the sweep window's edge), on a horizontal axis either way.
        let minus_x = -Vector3::x();
        assert_eq!(Vector3::new(-cut, 0.0, 0.0).norm_squared(), cut * cut);
        assert!(listed(Vector3::new(-cut, 0.0, 0.0), minus_x), "at the reach, −x");
        assert!(listed(Vector3::new(cut, 0.0, 0.0), Vector3::x()), "at the reach, +x");
        assert!(!listed(Vector3::new(-cut * (1.0 + 1e-12), 0.0, 0.0), minus_x));
    }

    /// A source's list is refreshed once its axis has turned MORE than
    /// δ = ANGLE_SKIN (a dot product with the built axis below cos δ), and
    /// only that source's: an axis turned by exactly cos δ keeps its list.
    #[test]
    fn only_a_source_turned_more_than_the_angle_skin_is_refreshed() {
        let p = cf();
        let mut field = field_of(&p);
        let down = -Vector3::z();
        let mut sources: Vec<Source> = (0..3)
            .map(|k| at(Vector3::new(10.0 * k as f64, 0.0, 0.0), down))
            .collect();
        let step = |field: &mut AeroField, sources: &[Source]| {
            let mut out = vec![Vector3::zeros(); sources.len()];
            field.downwash(sources, &mut out);
            field.counters()
        };
        assert_eq!(step(&mut field, &sources), (1, 0));
        let c = ANGLE_SKIN.cos();
        sources[0].flow = Vector3::new((1.0 - c * c).sqrt(), 0.0, -c);
        assert_eq!(sources[0].flow.dot(&down), c, "turned by exactly δ");
        assert_eq!(step(&mut field, &sources), (1, 0), "not more than δ: kept");
        let c = (ANGLE_SKIN + 1e-6).cos();
        sources[0].flow = Vector3::new((1.0 - c * c).sqrt(), 0.0, -c);
        assert_eq!(step(&mut field, &sources), (1, 1), "more than δ: refreshed");
        assert_eq!(field.verlet.axis_at[0], sources[0].flow);
        assert_eq!(step(&mut field, &sources), (1, 1), "refreshed with the new axis");
        sources[2].flow = Vector3::new(0.0, 0.5f64.sin(), -0.5f64.cos());
        assert_eq!(step(&mut field, &sources), (1, 2));
    }

    /// All lists are rebuilt once some drone has moved MORE than half the
    /// skin since the last rebuild: exactly half keeps them.
    #[test]
    fn lists_are_rebuilt_after_a_move_of_more_than_half_the_skin() {
        let p = cf();
        let mut field = field_of(&p);
        let down = -Vector3::z();
        let mut sources = vec![at(Vector3::zeros(), down), at(Vector3::new(5.0, 0.0, 0.0), down)];
        let step = |field: &mut AeroField, sources: &[Source]| {
            let mut out = vec![Vector3::zeros(); sources.len()];
            field.downwash(sources, &mut out);
            field.counters().0
        };
        assert_eq!(step(&mut field, &sources), 1);
        // A move whose square is (ε/2)² to the bit.
        let half2 = 0.25 * SKIN * SKIN;
        let guess = half2.sqrt().to_bits();
        let dx = (guess - 8..=guess + 8)
            .map(f64::from_bits)
            .find(|x| x * x == half2)
            .expect("some x has x² = (ε/2)² exactly");
        sources[0].pos.x = dx;
        assert_eq!(step(&mut field, &sources), 1, "exactly half the skin: kept");
        sources[0].pos.x = f64::from_bits(dx.to_bits() + 1);
        assert!(sources[0].pos.x * sources[0].pos.x > half2);
        assert_eq!(step(&mut field, &sources), 2, "more than half: rebuilt");
        assert_eq!(step(&mut field, &sources), 2, "measured from the new positions");
    }

    /// Downwash is on exactly when configured; wind exactly when a model
    /// other than `None` is (a constant or a gust, even a weak one).
    #[test]
    fn has_downwash_and_has_wind_say_what_was_configured() {
        let with = |downwash, wind| AeroField::new(&AeroConfig { downwash, wind }, 1e-3, 0.5);
        assert!(with(Some(cf()), WindModel::None).has_downwash());
        assert!(!with(None, WindModel::Constant(Vector3::x())).has_downwash());
        assert!(!with(Some(cf()), WindModel::None).has_wind());
        assert!(with(None, WindModel::Constant(Vector3::new(0.0, 0.1, 0.0))).has_wind());
        let gust = WindModel::Gust {
            mean: Vector3::zeros(),
            amplitude: Vector3::x(),
            period: 2.0,
        };
        assert!(with(Some(cf()), gust).has_wind());
    }
}
