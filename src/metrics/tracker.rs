//! Run metrics, observed instant by instant and finished into
//! [`Metrics`] (the report layer turns them into `summary.json`).

use super::convergence::{Convergence, CONVERGED_RATIO};
use crate::control::kabsch::Kabsch;
use crate::geometry::min_pair_distance;
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// Samples the γ fit keeps at most (see [`Tracker::sample_for_fit`]).
pub const MAX_FIT_SAMPLES: usize = 100_000;

/// The exponential fit of γ uses samples down to this fraction of γ₀
/// (below it floating-point round-off, not the dynamics, sets γ).
pub const FIT_FLOOR_RATIO: f64 = 1e-12;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RotationSummary {
    pub angle_rad: f64,
    /// Unit axis; `None` for the identity.
    pub axis: Option<[f64; 3]>,
    /// Row-major.
    pub matrix: [[f64; 3]; 3],
}

impl RotationSummary {
    pub fn from_kabsch(k: &Kabsch) -> Self {
        // Via the quaternion: Rotation3::axis_angle loses the axis at π.
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(k.rotation));
        let (axis, angle) = match q.axis_angle() {
            Some((axis, angle)) => (Some([axis.x, axis.y, axis.z]), angle),
            None => (None, 0.0),
        };
        let m = k.rotation;
        Self {
            angle_rad: angle,
            axis,
            matrix: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Connectivity {
    pub comm_radius: f64,
    /// Robot pairs closer than `comm_radius` in the desired formation.
    pub desired_edges: usize,
    pub desired_graph_connected: bool,
    /// 𝓔_d ⊆ 𝓔_0: every desired edge is present at t = 0 (§V-B).
    pub desired_subgraph_of_initial: bool,
    /// Desired edges present at t = 0 whose length later reached
    /// `comm_radius` (what §V-B says cannot happen when 𝓔_d ⊆ 𝓔_0).
    pub lost_desired_edges: Vec<(usize, usize)>,
    /// Desired edges already absent at t = 0.
    pub initially_missing_desired_edges: Vec<(usize, usize)>,
}

/// What a run measured (see the fields of `summary.json` of the same names).
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    pub gamma_initial: f64,
    pub gamma_final: f64,
    /// Time from which γ stayed below 1e-6 γ₀ to the end of a finite run
    /// (s); `None`: not converged.
    pub time_to_converge: Option<f64>,
    /// Largest γ from `time_to_converge` to the end.
    pub gamma_max_after_converge: Option<f64>,
    /// −slope of a least-squares fit of ln γ over the recorded rows (1/s).
    pub fitted_gamma_rate: Option<f64>,
    /// The fit's samples: first and last time and the number of rows.
    pub fit_window: Option<FitWindow>,
    pub min_inter_robot_distance: Option<f64>,
    pub min_inter_robot_pair: Option<(usize, usize)>,
    pub min_robot_target_distance: Option<f64>,
    /// Largest robot speed seen (m/s).
    pub peak_speed: f64,
    pub rotation_initial: RotationSummary,
    /// Largest angle between R(t) and R(0) over the observed instants
    /// (degrees). Prop. 1: 0 for the single integrator with equal gains and
    /// a static target.
    pub rotation_drift_deg: f64,
    pub inequality_21: Inequality21,
    pub connectivity: Option<Connectivity>,
    /// With a hull check from time T: the first recorded row at or after T
    /// whose target was outside the robots' convex hull (`None`: none was).
    pub hull_first_outside: Option<f64>,
    /// Mean γ over the recorded rows of the last third of the planned run
    /// (`None` when the run ended before that third began).
    pub gamma_mean_last_third: Option<f64>,
    /// γ's tail rate over the last decades before the floor
    /// ([`super::tail`]); `None` when γ did not decay enough.
    pub tail_fit: Option<super::tail::TailFit>,
    /// The recorded (t, γ) rows (thinned past [`super::tail::MAX_SERIES`]),
    /// for comparing a model's whole curve with the run's.
    pub gamma_series: Vec<(f64, f64)>,
}

/// The samples the γ fit used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FitWindow {
    pub t_first: f64,
    pub t_last: f64,
    pub samples: usize,
}

/// Inequality (21), ‖q_ij(t)‖ ≤ max(‖q_ij(0)‖, ‖c_ij‖) for every robot pair,
/// checked at the recorded rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inequality21 {
    /// Largest ‖q_ij(t)‖ − max(‖q_ij(0)‖, ‖c_ij‖) over pairs and rows, or 0
    /// when it holds (m); `None` when not evaluated (see `note`).
    pub max_violation: Option<f64>,
    /// The pair and time of the largest violation (none when it holds).
    pub worst_pair: Option<(usize, usize)>,
    pub worst_time: Option<f64>,
    pub note: String,
}

/// Robots above which (21) is not evaluated (it keeps one bound per pair).
pub const MAX_ROBOTS_FOR_21: usize = 512;

/// Pair checks of (21) per recorded row, on average: up to 64 robots
/// (2,016 pairs) every row is checked; larger swarms every k-th row, so the
/// check never costs more than 64 robots' worth per row.
pub const PAIRS_PER_ROW_FOR_21: usize = 2016;

/// What the tracker sees at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Instant<'a> {
    pub t: f64,
    pub robots: &'a [Vector3<f64>],
    pub target: Option<Vector3<f64>>,
    /// Cost (2) now, with its minimising rotation.
    pub gamma: f64,
    pub rotation: &'a Kabsch,
    /// Largest robot speed now (m/s).
    pub speed_max: f64,
}

/// Accumulates metrics step by step.
pub struct Tracker {
    gamma0: Option<f64>,
    gamma_last: f64,
    convergence: Convergence,
    fit: Vec<(f64, f64)>,
    fit_open: bool,
    /// Keep every this-many-th fit sample (doubles when the fit is full).
    fit_stride: usize,
    fit_seen: usize,
    series: super::tail::GammaSeries,
    min_inter: Option<(f64, usize, usize)>,
    min_target: Option<f64>,
    peak_speed: f64,
    rotation0: Option<RotationSummary>,
    r0: Option<nalgebra::Matrix3<f64>>,
    drift_rad: f64,
    /// The desired layout's direction when it is collinear: only R applied
    /// to it is unique (Remark 1), so the drift is measured on it.
    layout_axis: Option<Vector3<f64>>,
    bound21: Option<Bound21>,
    comm: Option<CommTracker>,
    order: Vec<usize>,
    hull_after: Option<f64>,
    hull_first_outside: Option<f64>,
    /// Rows from this time on enter the last-third mean.
    last_third_from: f64,
    last_third: (f64, usize),
}

/// (21) state: the per-pair bound max(‖q_ij(0)‖, ‖c_ij‖), set at the first row.
struct Bound21 {
    offsets: Vec<Vector3<f64>>,
    /// Robot positions at the first row.
    q0: Vec<Vector3<f64>>,
    /// max(‖q_ij(0)‖, ‖c_ij‖) per pair, kept when every row is checked;
    /// recomputed at each check otherwise (no O(N²) memory or first-row cost).
    bound: Vec<f64>,
    worst: (f64, Option<(usize, usize)>, Option<f64>),
    /// Check every this many recorded rows.
    row_stride: usize,
    rows: usize,
}

struct CommTracker {
    radius: f64,
    desired: Vec<(usize, usize)>,
    connected: bool,
    subgraph: Option<bool>,
    /// Desired edges absent at t = 0 (they cannot be "lost").
    missing: BTreeSet<(usize, usize)>,
    lost: BTreeSet<(usize, usize)>,
}

impl Tracker {
    /// `offsets` are the desired c_i (for the connectivity graph and (21));
    /// `with_target`: the target is an agent of the layout (law (6)).
    pub fn new(offsets: &[Vector3<f64>], with_target: bool, comm_radius: Option<f64>) -> Self {
        let comm = comm_radius.map(|radius| {
            let n = offsets.len();
            let mut desired = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    if (offsets[i] - offsets[j]).norm() < radius {
                        desired.push((i, j));
                    }
                }
            }
            CommTracker {
                radius,
                connected: is_connected(n, &desired),
                desired,
                subgraph: None,
                missing: BTreeSet::new(),
                lost: BTreeSet::new(),
            }
        });
        Self {
            gamma0: None,
            gamma_last: 0.0,
            convergence: Convergence::new(CONVERGED_RATIO),
            fit: Vec::new(),
            fit_open: true,
            fit_stride: 1,
            fit_seen: 0,
            series: Default::default(),
            min_inter: None,
            min_target: None,
            peak_speed: 0.0,
            rotation0: None,
            r0: None,
            drift_rad: 0.0,
            layout_axis: collinear_axis(offsets, with_target),
            bound21: (offsets.len() <= MAX_ROBOTS_FOR_21).then(|| Bound21 {
                offsets: offsets.to_vec(),
                q0: Vec::new(),
                bound: Vec::new(),
                worst: (0.0, None, None),
                row_stride: (offsets.len() * offsets.len().saturating_sub(1) / 2)
                    .div_ceil(PAIRS_PER_ROW_FOR_21)
                    .max(1),
                rows: 0,
            }),
            comm,
            order: Vec::new(),
            hull_after: None,
            hull_first_outside: None,
            last_third_from: f64::INFINITY,
            last_third: (0.0, 0),
        }
    }

    /// Checks made at recorded rows: the target inside the hull from
    /// `hull_after` on, and the mean γ from 2/3 of `planned_end` on.
    pub fn with_row_checks(mut self, hull_after: Option<f64>, planned_end: f64) -> Self {
        self.hull_after = hull_after;
        self.last_third_from = planned_end * 2.0 / 3.0;
        self
    }

    /// Observes one instant.
    pub fn observe(&mut self, s: &Instant) {
        let Instant {
            t,
            robots,
            target,
            gamma,
            rotation,
            speed_max,
        } = *s;
        self.gamma0.get_or_insert(gamma);
        if self.rotation0.is_none() {
            self.rotation0 = Some(RotationSummary::from_kabsch(rotation));
        }
        let r0 = *self.r0.get_or_insert(rotation.rotation);
        let angle = match self.layout_axis {
            // ‖R − R₀‖_F = 2√2 sin(θ/2): accurate for small angles, unlike acos.
            None => {
                2.0 * ((rotation.rotation - r0).norm() / (2.0 * std::f64::consts::SQRT_2))
                    .min(1.0)
                    .asin()
            }
            // Between the two images of a unit axis: ‖a − b‖ = 2 sin(θ/2).
            Some(d) => 2.0 * ((rotation.rotation * d - r0 * d).norm() / 2.0).min(1.0).asin(),
        };
        self.drift_rad = self.drift_rad.max(angle);
        self.gamma_last = gamma;
        self.convergence.observe(t, gamma);
        if let Some(p) = target {
            let d = robots.iter().map(|q| (q - p).norm()).fold(f64::INFINITY, f64::min);
            self.min_target = Some(self.min_target.map_or(d, |b| b.min(d)));
        }
        self.peak_speed = self.peak_speed.max(speed_max);
        if let Some((d, i, j)) = min_pair_distance(robots, &mut self.order) {
            if self.min_inter.is_none_or(|(b, _, _)| d < b) {
                self.min_inter = Some((d, i, j));
            }
        }
        if let Some(c) = &mut self.comm {
            let present = |(i, j): (usize, usize)| (robots[i] - robots[j]).norm() < c.radius;
            if c.subgraph.is_none() {
                c.missing = c.desired.iter().copied().filter(|&e| !present(e)).collect();
                c.subgraph = Some(c.missing.is_empty());
            }
            for &e in &c.desired {
                if !present(e) && !c.missing.contains(&e) {
                    c.lost.insert(e);
                }
            }
        }
    }

    /// At a recorded row: inequality (21) for every robot pair, the hull
    /// check and the last-third mean of γ.
    pub fn observe_row(&mut self, t: f64, robots: &[Vector3<f64>], target: Option<Vector3<f64>>, gamma: f64) {
        if let (Some(after), Some(p), None) = (self.hull_after, target, self.hull_first_outside) {
            if t >= after && !crate::geometry::inside_convex_hull(robots, &p, 0.0) {
                self.hull_first_outside = Some(t);
            }
        }
        if t >= self.last_third_from {
            self.last_third.0 += gamma;
            self.last_third.1 += 1;
        }
        let Some(b) = &mut self.bound21 else { return };
        b.rows += 1;
        let n = robots.len();
        if b.q0.is_empty() {
            // The first row is t = 0, where (21) holds by definition.
            b.q0 = robots.to_vec();
            if b.row_stride == 1 {
                for i in 0..n {
                    for j in i + 1..n {
                        let d0 = (robots[i] - robots[j]).norm();
                        b.bound.push(d0.max((b.offsets[i] - b.offsets[j]).norm()));
                    }
                }
            }
            return;
        }
        if (b.rows - 1) % b.row_stride != 0 {
            return;
        }
        let mut k = 0;
        for i in 0..n {
            for j in i + 1..n {
                let bound = match b.bound.get(k) {
                    Some(x) => *x,
                    None => (b.q0[i] - b.q0[j]).norm().max((b.offsets[i] - b.offsets[j]).norm()),
                };
                let excess = (robots[i] - robots[j]).norm() - bound;
                if excess > b.worst.0 {
                    b.worst = (excess, Some((i, j)), Some(t));
                }
                k += 1;
            }
        }
    }

    /// Feeds a recorded row into the exponential fit of γ.
    /// At most [`MAX_FIT_SAMPLES`] samples are kept: beyond, every other
    /// one is dropped and the stride doubles, so a run whose γ never
    /// reaches the floor (a moving target) keeps flat memory; runs below
    /// that many rows use every row.
    pub fn sample_for_fit(&mut self, t: f64, gamma: f64) {
        self.series.push(t, gamma);
        let gamma0 = self.gamma0.unwrap_or(gamma);
        if self.fit_open && gamma > 0.0 && gamma >= FIT_FLOOR_RATIO * gamma0 {
            if self.fit_seen % self.fit_stride == 0 {
                if self.fit.len() == MAX_FIT_SAMPLES {
                    let mut k = 0;
                    self.fit.retain(|_| {
                        k += 1;
                        (k - 1) % 2 == 0
                    });
                    self.fit_stride *= 2;
                }
                if self.fit_seen % self.fit_stride == 0 {
                    self.fit.push((t, gamma.ln()));
                }
            }
            self.fit_seen += 1;
        } else {
            self.fit_open = false;
        }
    }

    /// The run's metrics; `ended_finite`: the run did not end non-finite.
    pub fn finish(self, ended_finite: bool) -> Metrics {
        let inequality_21 = match &self.bound21 {
            Some(b) => Inequality21 {
                max_violation: Some(b.worst.0),
                worst_pair: b.worst.1,
                worst_time: b.worst.2,
                note: if b.row_stride == 1 {
                    "checked at every recorded row against t = 0".into()
                } else {
                    format!(
                        "checked at every {}th recorded row against t = 0 (O(N²) per check)",
                        b.row_stride
                    )
                },
            },
            None => Inequality21 {
                max_violation: None,
                worst_pair: None,
                worst_time: None,
                note: format!("not evaluated for more than {MAX_ROBOTS_FOR_21} robots (O(N²) per row)"),
            },
        };
        let gamma_series = self.series.into_rows();
        Metrics {
            tail_fit: super::tail::tail_rate(&gamma_series),
            gamma_series,
            gamma_initial: self.gamma0.unwrap_or(0.0),
            gamma_final: self.gamma_last,
            time_to_converge: self.convergence.settled(ended_finite),
            gamma_max_after_converge: self.convergence.gamma_max_after(ended_finite),
            fitted_gamma_rate: fit_rate(&self.fit),
            fit_window: (self.fit.len() >= 2).then(|| FitWindow {
                t_first: self.fit[0].0,
                t_last: self.fit[self.fit.len() - 1].0,
                samples: self.fit.len(),
            }),
            min_inter_robot_distance: self.min_inter.map(|m| m.0),
            min_inter_robot_pair: self.min_inter.map(|m| (m.1, m.2)),
            min_robot_target_distance: self.min_target,
            peak_speed: self.peak_speed,
            rotation_initial: self.rotation0.unwrap_or(RotationSummary {
                angle_rad: 0.0,
                axis: None,
                matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            }),
            rotation_drift_deg: self.drift_rad.to_degrees(),
            inequality_21,
            hull_first_outside: self.hull_first_outside,
            gamma_mean_last_third: (self.last_third.1 > 0).then(|| self.last_third.0 / self.last_third.1 as f64),
            connectivity: self.comm.map(|c| Connectivity {
                comm_radius: c.radius,
                desired_edges: c.desired.len(),
                desired_graph_connected: c.connected,
                desired_subgraph_of_initial: c.subgraph.unwrap_or(false),
                lost_desired_edges: c.lost.into_iter().collect(),
                initially_missing_desired_edges: c.missing.into_iter().collect(),
            }),
        }
    }
}

/// The unit direction of a collinear layout (offsets, plus the target at
/// the origin when it is an agent); `None` when the layout spans a plane.
fn collinear_axis(offsets: &[Vector3<f64>], with_target: bool) -> Option<Vector3<f64>> {
    let mut pts = offsets.to_vec();
    if with_target {
        pts.push(Vector3::zeros());
    }
    let mean = pts.iter().sum::<Vector3<f64>>() / pts.len().max(1) as f64;
    let cov = pts.iter().fold(nalgebra::Matrix3::zeros(), |c, p| {
        c + (p - mean) * (p - mean).transpose()
    });
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let (l1, l2) = (eig.eigenvalues[order[0]], eig.eigenvalues[order[1]]);
    (l1 > 0.0 && l2 <= 1e-12 * l1).then(|| eig.eigenvectors.column(order[0]).normalize())
}

/// Least-squares slope of (t, ln γ), negated; `None` with < 2 samples.
fn fit_rate(samples: &[(f64, f64)]) -> Option<f64> {
    if samples.len() < 2 {
        return None;
    }
    let n = samples.len() as f64;
    let (st, sy) = samples.iter().fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (mt, my) = (st / n, sy / n);
    let (mut num, mut den) = (0.0, 0.0);
    for (t, y) in samples {
        num += (t - mt) * (y - my);
        den += (t - mt) * (t - mt);
    }
    (den > 0.0).then(|| -num / den)
}

fn is_connected(n: usize, edges: &[(usize, usize)]) -> bool {
    if n <= 1 {
        return true;
    }
    let mut adj: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &(i, j) in edges {
        adj.entry(i).or_default().push(j);
        adj.entry(j).or_default().push(i);
    }
    let mut seen = vec![false; n];
    let mut stack = vec![0];
    seen[0] = true;
    while let Some(i) = stack.pop() {
        for &j in adj.get(&i).into_iter().flatten() {
            if !seen[j] {
                seen[j] = true;
                stack.push(j);
            }
        }
    }
    seen.into_iter().all(|s| s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_an_exponential_rate() {
        let s: Vec<_> = (0..50)
            .map(|k| (k as f64 * 0.1, 3.0f64.ln() - 2.0 * k as f64 * 0.1))
            .collect();
        assert!((fit_rate(&s).unwrap() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn rotation_summary_keeps_the_axis_at_pi() {
        let rotation = Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI);
        let k = Kabsch {
            rotation: *rotation.matrix(),
            singular_values: Vector3::zeros(),
            d: 1.0,
        };
        let s = RotationSummary::from_kabsch(&k);
        assert!((s.angle_rad - std::f64::consts::PI).abs() < 1e-9);
        assert!((s.axis.unwrap()[1].abs() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn connectivity_of_small_graphs() {
        assert!(is_connected(3, &[(0, 1), (1, 2)]));
        assert!(!is_connected(3, &[(0, 1)]));
        // Robot 2 reached only through an edge listed as (2, 1).
        assert!(is_connected(3, &[(0, 1), (2, 1)]));
        assert!(!is_connected(4, &[(0, 1), (2, 3)]));
        assert!(is_connected(1, &[]));
    }

    fn kabsch(rotation: nalgebra::Matrix3<f64>) -> Kabsch {
        Kabsch {
            rotation,
            singular_values: Vector3::zeros(),
            d: 1.0,
        }
    }

    fn rot(axis: Vector3<f64>, angle: f64) -> Kabsch {
        kabsch(*Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).matrix())
    }

    /// Observes `robots` at time t with rotation `k`, γ and peak speed.
    fn see(tr: &mut Tracker, t: f64, robots: &[Vector3<f64>], target: Option<Vector3<f64>>, gamma: f64, k: &Kabsch) {
        tr.observe(&Instant {
            t,
            robots,
            target,
            gamma,
            rotation: k,
            speed_max: 0.0,
        });
    }

    fn x(v: f64) -> Vector3<f64> {
        Vector3::new(v, 0.0, 0.0)
    }

    /// The drift is the largest angle θ between R(t) and R(0): for
    /// R(t) = R(0)·Rot(a, θ) it is θ exactly (‖R − R₀‖_F = 2√2 sin(θ/2)),
    /// it keeps the maximum when R turns back, and it does not depend on R₀.
    #[test]
    fn rotation_drift_is_the_largest_angle_from_the_first_rotation() {
        let triangle = [x(1.0), Vector3::new(0.0, 1.0, 0.0), Vector3::new(0.0, 0.0, 1.0)];
        let robots = triangle;
        let r0 = rot(Vector3::new(0.3, -1.0, 0.2), 1.1);
        let axis = Vector3::new(1.0, 2.0, -0.5);
        let mut tr = Tracker::new(&triangle, true, None);
        see(&mut tr, 0.0, &robots, None, 1.0, &r0);
        for (t, theta) in [(1.0, 0.2), (2.0, 0.7), (3.0, 0.1)] {
            let r = kabsch(r0.rotation * rot(axis, theta).rotation);
            see(&mut tr, t, &robots, None, 1.0, &r);
        }
        let m = tr.finish(true);
        assert!(
            (m.rotation_drift_deg - 0.7f64.to_degrees()).abs() < 1e-9,
            "{}",
            m.rotation_drift_deg
        );
        assert!((m.rotation_initial.angle_rad - 1.1).abs() < 1e-12);
    }

    /// Remark 1: for a collinear layout only R applied to its axis is
    /// unique, so a turn about the axis is no drift and a turn by θ about
    /// a perpendicular axis is θ. Two offsets are collinear by themselves
    /// but not with the target at the origin as a third agent; the axis is
    /// that of the centred layout (here along x, off the origin).
    #[test]
    fn a_collinear_layout_measures_drift_on_its_axis_only() {
        let drift = |offsets: &[Vector3<f64>], with_target: bool, axis: Vector3<f64>| {
            let mut tr = Tracker::new(offsets, with_target, None);
            see(&mut tr, 0.0, offsets, None, 1.0, &kabsch(nalgebra::Matrix3::identity()));
            see(&mut tr, 1.0, offsets, None, 1.0, &rot(axis, 0.4));
            tr.finish(true).rotation_drift_deg.to_radians()
        };
        let line = [
            Vector3::new(1.0, 1.0, 0.0),
            Vector3::new(2.0, 1.0, 0.0),
            Vector3::new(3.0, 1.0, 0.0),
        ];
        assert!(drift(&line, false, Vector3::x()).abs() < 1e-12);
        assert!((drift(&line, false, Vector3::z()) - 0.4).abs() < 1e-12);
        // With the target at the origin the same offsets span a plane.
        assert!((drift(&line, true, Vector3::x()) - 0.4).abs() < 1e-12);
        let pair = [x(1.0), Vector3::new(0.0, 1.0, 0.0)];
        let diagonal = Vector3::new(1.0, -1.0, 0.0);
        assert!(drift(&pair, false, diagonal).abs() < 1e-12);
        assert!((drift(&pair, true, diagonal) - 0.4).abs() < 1e-12);
        // Collinear is a property of the shape, not of its units: a layout
        // bent by 1e-4 of its length spans a plane at 1 mm as at 1 m.
        for scale in [1.0, 1e-3] {
            let bent = [x(scale), Vector3::new(2.0, 1e-4, 0.0) * scale, x(3.0 * scale)];
            assert!((drift(&bent, false, Vector3::x()) - 0.4).abs() < 1e-12, "scale {scale}");
        }
        // A point layout (one robot, no target) has no axis: every turn counts.
        assert!((drift(&[x(1.0)], false, Vector3::x()) - 0.4).abs() < 1e-12);
        assert!(collinear_axis(&line, false).is_some_and(|a| (a.x.abs() - 1.0).abs() < 1e-12));
        assert!(collinear_axis(&[x(1.0)], false).is_none());
    }

    /// Distances and speeds are minima and maxima over every instant, with
    /// the closest pair named (lower index first).
    #[test]
    fn extremes_are_taken_over_all_instants() {
        let mut tr = Tracker::new(&[x(0.0), x(1.0), x(2.0)], true, None);
        let id = kabsch(nalgebra::Matrix3::identity());
        let speeds = [0.5, 2.5, 1.0, 0.0];
        let frames = [
            [x(0.0), x(3.0), x(7.0)], // closest pair (0, 1) at 3, target 2 from robot 0
            [x(0.0), x(5.0), x(6.5)], // (1, 2) at 1.5, target 2
            [x(0.0), x(4.0), x(9.0)], // (0, 1) at 4, target 0.5 from robot 1
            [x(0.0), x(1.5), x(9.0)], // (0, 1) at 1.5: a tie keeps the first pair
        ];
        let targets = [x(-2.0), x(-2.0), x(4.5), x(20.0)];
        for (k, robots) in frames.iter().enumerate() {
            tr.observe(&Instant {
                t: k as f64,
                robots,
                target: Some(targets[k]),
                gamma: 10.0 - k as f64,
                rotation: &id,
                speed_max: speeds[k],
            });
        }
        let m = tr.finish(true);
        assert_eq!(m.min_inter_robot_distance, Some(1.5));
        assert_eq!(m.min_inter_robot_pair, Some((1, 2)));
        assert_eq!(m.min_robot_target_distance, Some(0.5));
        assert_eq!(m.peak_speed, 2.5);
        assert_eq!((m.gamma_initial, m.gamma_final), (10.0, 7.0));
        assert_eq!(m.time_to_converge, None);
    }

    /// §V-B bookkeeping: desired edges are the offset pairs closer than
    /// the radius (a pair at exactly the radius is not one), an edge absent
    /// at t = 0 is "missing" and never "lost", and an edge present at t = 0
    /// is lost once its length reaches the radius.
    #[test]
    fn desired_edges_missing_and_lost() {
        let offsets = [x(0.0), x(1.0), x(2.5), x(3.5)];
        let mut tr = Tracker::new(&offsets, false, Some(1.5));
        let id = kabsch(nalgebra::Matrix3::identity());
        // Edges (0, 1) and (2, 3); (1, 2) is exactly 1.5 long: no edge.
        see(&mut tr, 0.0, &[x(0.0), x(1.0), x(10.0), x(20.0)], None, 1.0, &id);
        see(&mut tr, 1.0, &[x(0.0), x(1.4), x(10.0), x(20.0)], None, 1.0, &id);
        let still = tr.finish(true).connectivity.unwrap();
        assert_eq!(still.desired_edges, 2);
        assert!(!still.desired_graph_connected);
        assert!(!still.desired_subgraph_of_initial);
        assert_eq!(still.initially_missing_desired_edges, vec![(2, 3)]);
        assert!(still.lost_desired_edges.is_empty());
        assert_eq!(still.comm_radius, 1.5);

        let mut tr = Tracker::new(&offsets, false, Some(1.6));
        see(&mut tr, 0.0, &[x(0.0), x(1.0), x(2.0), x(3.0)], None, 1.0, &id);
        see(&mut tr, 1.0, &[x(0.0), x(1.6), x(2.0), x(3.0)], None, 1.0, &id);
        see(&mut tr, 2.0, &[x(0.0), x(1.0), x(2.0), x(3.0)], None, 1.0, &id);
        let lost = tr.finish(true).connectivity.unwrap();
        assert_eq!(lost.desired_edges, 3);
        assert!(lost.desired_graph_connected);
        assert!(lost.desired_subgraph_of_initial);
        assert!(lost.initially_missing_desired_edges.is_empty());
        assert_eq!(lost.lost_desired_edges, vec![(0, 1)]);
        assert!(Tracker::new(&offsets, false, None).finish(true).connectivity.is_none());
    }

    /// (21): ‖q_ij(t)‖ ≤ max(‖q_ij(0)‖, ‖c_ij‖). Pair (0, 1) starts 1 apart
    /// with ‖c_01‖ = 2, so it may grow to 2; pair (1, 2) starts 3 apart
    /// (‖c_12‖ = 1). The largest excess, its pair and time are reported.
    #[test]
    fn inequality_21_reports_the_largest_excess_over_the_pair_bound() {
        // Only differences count: the layout and the swarm sit off the origin.
        let (cs, qs) = (Vector3::new(-1.0, 4.0, 0.5), Vector3::new(5.0, -3.0, 2.0));
        let offsets = [x(0.0) + cs, x(2.0) + cs, x(3.0) + cs];
        let row = |a: f64, b: f64, c: f64| [x(a) + qs, x(b) + qs, x(c) + qs];
        let mut tr = Tracker::new(&offsets, false, None);
        tr.observe_row(0.0, &row(0.0, 1.0, 4.0), None, 1.0);
        tr.observe_row(1.0, &row(0.0, 1.5, 4.0), None, 1.0); // within every bound
        tr.observe_row(2.0, &row(0.0, 2.25, 5.5), None, 1.0); // 0.25; 0.25; (0, 2): 5.5 − 4 = 1.5
        tr.observe_row(3.0, &row(0.0, 2.5, 5.0), None, 1.0); // 0.5; 0; 1.0
        let q = tr.finish(true).inequality_21;
        assert_eq!(q.max_violation, Some(1.5));
        assert_eq!(q.worst_pair, Some((0, 2)));
        assert_eq!(q.worst_time, Some(2.0));
        assert_eq!(q.note, "checked at every recorded row against t = 0");

        // Inside the bounds, (0, 1) exactly on its bound ‖c_01‖: no violation, no pair.
        let mut tr = Tracker::new(&offsets, false, None);
        tr.observe_row(0.0, &row(0.0, 1.0, 4.0), None, 1.0);
        tr.observe_row(1.0, &row(0.0, 2.0, 3.5), None, 1.0);
        let q = tr.finish(true).inequality_21;
        assert_eq!((q.max_violation, q.worst_pair, q.worst_time), (Some(0.0), None, None));
        // (1, 2) may grow to its start, 3 m, not more: 3.25 m is 0.25 too long.
        let mut tr = Tracker::new(&offsets, false, None);
        tr.observe_row(0.0, &row(0.0, 1.0, 4.0), None, 1.0);
        tr.observe_row(1.0, &row(0.0, 0.75, 4.0), None, 1.0);
        let q = tr.finish(true).inequality_21;
        assert_eq!((q.max_violation, q.worst_pair), (Some(0.25), Some((1, 2))));
    }

    /// Beyond 64 robots (2,016 pairs) every k-th row is checked, k =
    /// ⌈pairs / 2016⌉ (3 for 100 robots: the 3rd, 6th, … row after the
    /// t = 0 row), and the bound is recomputed from the first row. Beyond
    /// 512 robots (21) is not evaluated.
    #[test]
    fn inequality_21_strides_for_large_swarms() {
        let n = 100;
        // Layout and swarm off the origin: only differences may count.
        let offsets: Vec<_> = (0..n).map(|i| x(i as f64) + Vector3::new(-1.0, 4.0, 0.5)).collect();
        let shift = Vector3::new(5.0, -3.0, 2.0);
        let stretched = |s: f64| -> Vec<_> { (0..n).map(|i| x(i as f64) * s + shift).collect() };
        // Bound from the start (start as wide as the layout) or from the
        // layout (start half as wide): the same bound |i − j| either way.
        for start in [1.0, 0.5] {
            let mut tr = Tracker::new(&offsets, false, None);
            tr.observe_row(0.0, &stretched(start), None, 1.0);
            tr.observe_row(1.0, &stretched(3.0), None, 1.0); // skipped
            tr.observe_row(2.0, &stretched(3.0), None, 1.0); // skipped
            tr.observe_row(3.0, &stretched(1.5), None, 1.0); // checked: (0, 99) 99 · 0.5 too long
            tr.observe_row(4.0, &stretched(3.0), None, 1.0); // skipped
            tr.observe_row(5.0, &stretched(3.0), None, 1.0); // skipped
            tr.observe_row(6.0, &stretched(1.2), None, 1.0); // checked: smaller
            let q = tr.finish(true).inequality_21;
            assert!((q.max_violation.unwrap() - 49.5).abs() < 1e-9, "start {start}: {q:?}");
            assert_eq!((q.worst_pair, q.worst_time), (Some((0, 99)), Some(3.0)));
            assert_eq!(
                q.note,
                "checked at every 3th recorded row against t = 0 (O(N²) per check)"
            );
        }

        let big: Vec<_> = (0..=MAX_ROBOTS_FOR_21).map(|i| x(i as f64)).collect();
        let mut tr = Tracker::new(&big, false, None);
        tr.observe_row(0.0, &big, None, 1.0);
        let q = tr.finish(true).inequality_21;
        assert_eq!(q.max_violation, None);
        assert_eq!(q.note, "not evaluated for more than 512 robots (O(N²) per row)");
        let just: Vec<_> = (0..MAX_ROBOTS_FOR_21).map(|i| x(i as f64)).collect();
        assert!(Tracker::new(&just, false, None)
            .finish(true)
            .inequality_21
            .max_violation
            .is_some());
    }

    /// The hull check reports the first recorded row at or after T with the
    /// target outside; the last-third mean averages the rows from 2/3 of
    /// the planned end on.
    #[test]
    fn hull_check_and_last_third_mean() {
        let cube = crate::formation::Shape::Cube { edge: 2.0 }.offsets();
        let mut tr = Tracker::new(&cube, true, None).with_row_checks(Some(1.0), 3.0);
        let outside = Some(x(5.0));
        tr.observe_row(0.5, &cube, outside, 100.0); // before T
        tr.observe_row(1.0, &cube, Some(x(0.5)), 7.0); // inside
        tr.observe_row(1.5, &cube, outside, 7.0); // first outside
        tr.observe_row(2.0, &cube, outside, 4.0); // last third from t = 2
        tr.observe_row(2.5, &cube, outside, 2.0);
        let m = tr.finish(true);
        assert_eq!(m.hull_first_outside, Some(1.5));
        assert_eq!(m.gamma_mean_last_third, Some(3.0));

        let mut tr = Tracker::new(&cube, true, None).with_row_checks(Some(1.0), 3.0);
        tr.observe_row(1.0, &cube, outside, 1.0); // at T exactly
        tr.observe_row(1.9, &cube, None, 1.0);
        let m = tr.finish(true);
        assert_eq!(m.hull_first_outside, Some(1.0));
        assert_eq!(m.gamma_mean_last_third, None);
        let mut tr = Tracker::new(&cube, true, None).with_row_checks(None, 3.0);
        tr.observe_row(2.0, &cube, outside, 1.0);
        assert_eq!(tr.finish(true).hull_first_outside, None);
    }

    /// The fit of γ = γ₀ e^{−λt} recovers λ, stops for good at the first
    /// sample below 1e-12 γ₀ (or at γ = 0) and reports its window.
    #[test]
    fn fit_stops_at_the_floor_and_reports_its_window() {
        let mut tr = Tracker::new(&[x(0.0), x(1.0)], false, None);
        let id = kabsch(nalgebra::Matrix3::identity());
        see(&mut tr, 0.0, &[x(0.0), x(1.0)], None, 100.0, &id);
        let lambda = 3.0;
        for k in 0..=10 {
            let t = k as f64;
            tr.sample_for_fit(t, 100.0 * (-lambda * t).exp()); // e^{−27} ≈ 1.9e-12 γ₀ at t = 9, e^{−30} ≈ 9e-14 γ₀ at t = 10
        }
        tr.sample_for_fit(11.0, 1.0); // after the floor: ignored
        let m = tr.finish(true);
        assert!((m.fitted_gamma_rate.unwrap() - lambda).abs() < 1e-12);
        assert_eq!(
            m.fit_window,
            Some(FitWindow {
                t_first: 0.0,
                t_last: 9.0,
                samples: 10
            })
        );

        let mut tr = Tracker::new(&[x(0.0), x(1.0)], false, None);
        tr.sample_for_fit(0.0, 1.0);
        tr.sample_for_fit(1.0, 0.5);
        tr.sample_for_fit(2.0, 0.0);
        tr.sample_for_fit(3.0, 0.25);
        let m = tr.finish(true);
        assert!((m.fitted_gamma_rate.unwrap() - 2f64.ln()).abs() < 1e-12);
        assert_eq!(m.fit_window.unwrap().samples, 2);
        // One sample, or samples at one time: no rate.
        let mut tr = Tracker::new(&[x(0.0), x(1.0)], false, None);
        tr.sample_for_fit(0.0, 1.0);
        assert_eq!(tr.finish(true).fit_window, None);
        assert_eq!(fit_rate(&[(1.0, 0.0), (1.0, 1.0)]), None);
    }

    /// Past MAX_FIT_SAMPLES every other sample is dropped and the stride
    /// doubles: 150,001 evenly spaced samples leave 50,000 (stride 2, from
    /// the first 100,000) plus 25,001 (every second of the rest), evenly
    /// spaced, first and last kept, and the rate is unchanged.
    #[test]
    fn fit_thins_evenly_past_its_cap() {
        let mut tr = Tracker::new(&[x(0.0), x(1.0)], false, None);
        let dt = 1e-4;
        for k in 0..=150_000usize {
            let t = k as f64 * dt;
            tr.sample_for_fit(t, (-0.5 * t).exp());
        }
        assert_eq!(tr.fit.len(), 75_001);
        assert!(tr.fit.windows(2).all(|w| ((w[1].0 - w[0].0) - 2.0 * dt).abs() < 1e-9));
        let m = tr.finish(true);
        let w = m.fit_window.unwrap();
        assert_eq!((w.t_first, w.samples), (0.0, 75_001));
        assert!((w.t_last - 15.0).abs() < 1e-12);
        assert!((m.fitted_gamma_rate.unwrap() - 0.5).abs() < 1e-9);
    }

    #[test]
    fn rotation_summary_is_row_major_with_a_unit_axis() {
        let s = RotationSummary::from_kabsch(&rot(Vector3::new(0.0, 0.0, 2.0), 0.3));
        assert!((s.angle_rad - 0.3).abs() < 1e-12);
        let axis = s.axis.unwrap();
        assert!((axis[2] - 1.0).abs() < 1e-12 && axis[0].abs() < 1e-12);
        assert!((s.matrix[0][1] + 0.3f64.sin()).abs() < 1e-12);
        assert!((s.matrix[1][0] - 0.3f64.sin()).abs() < 1e-12);
        assert!((s.matrix[2][2] - 1.0).abs() < 1e-12 && s.matrix[2][0].abs() < 1e-12);
        assert_eq!(
            RotationSummary::from_kabsch(&kabsch(nalgebra::Matrix3::identity())).axis,
            None
        );
    }
}
