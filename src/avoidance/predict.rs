//! Collision prediction from the closed form (20) of Aranda et al. §V-A.
//!
//! Under law (6) with equal gains K and a static target, every relative
//! vector obeys q̇_ij = −K (q_ij − R₀ c_ij) (eq. 19), so from the update
//! instant t₀ on
//!
//! q_ij(t) = q_ij(t₀) e^{−K(t−t₀)} + R₀ c_ij (1 − e^{−K(t−t₀)})      (20)
//!
//! which is the straight segment from q_ij(t₀) to R₀ c_ij, travelled with
//! the parameter s = 1 − e^{−K(t−t₀)} ∈ [0, 1). Agents i and j are predicted
//! to collide when that segment comes within `contact` = r_i + r_j + margin
//! of the origin. We ask parry3d two questions about the segment:
//!
//! * the closest point to the origin (`Segment` point projection with its
//!   barycentric location) gives the minimum predicted distance and the s at
//!   which it occurs;
//! * a ball shape-cast of radius `contact` moved along the segment against
//!   the origin gives s*, the first predicted contact, and from it
//!   t* = t₀ − ln(1 − s*) / K.
//!
//! **When (20) is exact.** Only for equal gains, a static target and a
//! constant R (assumption A1). With modulated, unequal gains the relative
//! vector is q_ij(t) = R c_ij + e_i(t₀) e^{−K_i τ} − e_j(t₀) e^{−K_j τ} (for
//! constant R, e_i = q_i − q_N − R c_i), which is not a straight line, and R
//! itself starts to turn. The prediction is then an approximation; we use
//! the pair's mean gain as K. It is re-evaluated at every control update,
//! so the error is bounded by what changes within one update. For law (23)
//! (no target) the relative rate is K(N−1) instead of K.
//!
//! **Head-on.** The paper's exact head-on condition, q_ij × R₀c_ij = 0 and
//! q_ijᵀ R₀c_ij < 0, makes the segment pass through the origin, at
//! s₀ = |q_ij(t₀)| / (|q_ij(t₀)| + |R₀c_ij|), i.e. at
//! t₀ + ln((|q_ij(t₀)| + |R₀c_ij|) / |R₀c_ij|) / K. This equals the paper's
//! t₀ + ln 2 / K only when |q_ij(t₀)| = |R₀c_ij|.

use super::path_model::{rigid_horizon, PathModel, RigidPropagator, RIGID_SEGMENTS};
use crate::agent::Agent;
use crate::physics::queries::{ball_sweep_hits_origin, segment_closest_to_origin};
use nalgebra::{Matrix3, Vector3};

/// The predicted straight-line path of one relative vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPrediction {
    /// The segment comes within the contact distance.
    pub collision: bool,
    /// s* ∈ [0, 1] of first contact, when predicted.
    pub s_contact: Option<f64>,
    /// Minimum predicted distance |q_ij| along the segment (m).
    pub min_distance: f64,
    /// s at which the minimum occurs.
    pub s_min: f64,
}

/// The prediction for one pair of agents at one control update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// `a < b` (robots by index, then the target).
    pub a: Agent,
    pub b: Agent,
    pub path: PathPrediction,
    /// Predicted time of first contact t* (s, absolute); `None` when no
    /// collision is predicted or it is only reached asymptotically (s* = 1).
    pub time_of_contact: Option<f64>,
    /// When the predicted path comes closest (s, absolute), and the end of
    /// the window the prediction speaks for: the rigid horizon, or for (20)
    /// the time its error has decayed to 1 % (ln 100 / K).
    pub time_of_closest: f64,
    pub horizon_end: f64,
    /// q_ab(t₀) and R₀ c_ab, the segment's ends.
    pub start: Vector3<f64>,
    pub end: Vector3<f64>,
}

impl Prediction {
    pub fn collision(&self) -> bool {
        self.path.collision
    }
}

/// The path of (20) from `start` = q_ij(t₀) to `end` = R₀ c_ij against a
/// contact distance `contact` (m, ≥ 0), by parry queries.
pub fn predict_path(start: &Vector3<f64>, end: &Vector3<f64>, contact: f64) -> PathPrediction {
    let (min_distance, s_min) = segment_closest_to_origin(start, end);
    if min_distance > contact {
        return PathPrediction {
            collision: false,
            s_contact: None,
            min_distance,
            s_min,
        };
    }
    // A ball of radius `contact` swept from q_ij(t₀) to R₀c_ij over the unit
    // "time" s, against a point (zero ball) at the origin. The projection
    // says the segment touches; should the cast miss by round-off at
    // tangency, the closest point is the first contact.
    let s_contact = ball_sweep_hits_origin(start, end, contact).unwrap_or(s_min);
    PathPrediction {
        collision: true,
        s_contact: Some(s_contact),
        min_distance,
        s_min,
    }
}

/// t* = t₀ − ln(1 − s*) / K; `None` for s* ≥ 1 (reached only as t → ∞).
pub fn time_of_s(t0: f64, s: f64, rate: f64) -> Option<f64> {
    (s < 1.0 && rate > 0.0).then(|| t0 - (1.0 - s).ln() / rate)
}

/// Everything a prediction round needs, in one frame (positions may be in
/// any frame: only differences are used).
#[derive(Debug, Clone, Copy)]
pub struct PredictInput<'a> {
    pub t0: f64,
    pub robots: &'a [Vector3<f64>],
    pub target: Option<Vector3<f64>>,
    /// The Kabsch rotation the robots compute at t₀ (R₀).
    pub rotation: &'a Matrix3<f64>,
    pub offsets: &'a [Vector3<f64>],
    /// Current per-robot gains K_i.
    pub gains: &'a [f64],
    /// Relative rate per unit gain: 1 for law (6), N−1 for law (23).
    pub rate_factor: f64,
    pub robot_radius: f64,
    pub target_radius: f64,
    /// Extra clearance (m) added to every contact distance.
    pub margin: f64,
    /// How paths are predicted: (20) or the linearised rigid loop.
    pub model: PathModel,
    /// Measured robot velocities and accelerations (m/s, m/s²; used by the
    /// rigid model only, may be empty for `Straight`).
    pub velocities: &'a [Vector3<f64>],
    pub accelerations: &'a [Vector3<f64>],
    /// The target's velocity (rigid model; `None` = at rest).
    pub target_velocity: Option<Vector3<f64>>,
}

/// Predicts every robot–robot pair and every robot–target pair that can
/// collide. In a common frame every robot computes the same prediction for
/// a pair (and with local frames the same up to its frame rotation, since
/// R c_ij is frame-independent, §III), so each unordered pair is evaluated
/// once.
///
/// Culling: q_ij(s) = p_i(s) − p_j(s) with each robot on its own segment
/// p_i(s) = (1 − s) q_i + s R c_i, so a pair can only come within the
/// contact distance d if the two segments' bounding boxes come within d. A
/// sort-and-sweep on those boxes skips the other pairs (they cannot be
/// predicted to collide and are left out of `out`), which keeps a control
/// update near O(N log N) for a spread-out swarm instead of O(N²). Output
/// order is as the full double loop would give it: for each i, pairs (i, j)
/// by j, then (i, target).
pub fn predict_all(inp: &PredictInput, out: &mut Vec<Prediction>) {
    out.clear();
    if let PathModel::Rigid { velocity_gain, lag } = inp.model {
        predict_all_rigid(inp, velocity_gain, lag, out);
        return;
    }
    let n = inp.robots.len();
    let robot_contact = 2.0 * inp.robot_radius + inp.margin;
    let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = (0..n)
        .map(|i| {
            let (a, b) = (inp.robots[i], inp.rotation * inp.offsets[i]);
            (a.inf(&b), a.sup(&b))
        })
        .collect();
    let candidates = candidate_pairs(&boxes, robot_contact);
    let mut next = candidates.iter().peekable();
    for i in 0..n {
        while let Some(&(_, j)) = next.next_if(|(a, _)| *a == i) {
            let start = inp.robots[i] - inp.robots[j];
            let end = inp.rotation * (inp.offsets[i] - inp.offsets[j]);
            let rate = 0.5 * (inp.gains[i] + inp.gains[j]) * inp.rate_factor;
            out.push(prediction(
                Agent::Robot(i),
                Agent::Robot(j),
                start,
                end,
                robot_contact,
                rate,
                inp.t0,
            ));
        }
        if let Some(qn) = inp.target {
            // c_N = 0, so c_iN = c_i.
            let start = inp.robots[i] - qn;
            let end = inp.rotation * inp.offsets[i];
            let contact = inp.robot_radius + inp.target_radius + inp.margin;
            let rate = inp.gains[i] * inp.rate_factor;
            out.push(prediction(
                Agent::Robot(i),
                Agent::Target,
                start,
                end,
                contact,
                rate,
                inp.t0,
            ));
        }
    }
}

/// Pairs whose boxes (inflated by `contact`) overlap, sorted: a
/// sort-and-sweep on x, then the y and z intervals.
fn candidate_pairs(boxes: &[(Vector3<f64>, Vector3<f64>)], contact: f64) -> Vec<(usize, usize)> {
    let mut order: Vec<usize> = (0..boxes.len()).collect();
    let mut candidates = Vec::new();
    sweep_pairs(boxes, contact, &mut order, &mut candidates);
    candidates.sort_unstable();
    candidates
}

/// Boxes from which [`sweep_pairs`] sweeps strip by strip (below, the
/// single sweep is cheap and is kept as it was).
const STRIPS_FROM: usize = 32;

/// Appends every pair (i < j) of `boxes` that overlap when inflated by
/// `reach`: sort `order` by the boxes' lower x (ties by index), sweep.
///
/// From [`STRIPS_FROM`] boxes with finite coordinates (issue 30) the sweep
/// runs in strips along y: each box is listed, in the x order, in every
/// strip its y range [lo, hi + reach] meets, and a pair is tested only in
/// the strip of max(lo_i.y, lo_j.y) — a point of both ranges whenever the
/// y test passes, so each pair that overlaps is found there once. Within a
/// strip the window is the boxes later in the order up to the first whose
/// lower x is past upper x + reach, and the y and z tests are the
/// same comparisons on the same values as in the single sweep
/// ([`sweep_pairs_stepwise`]): the same pairs, without every box in an x
/// window of the whole swarm (a lattice's layer, or fast robots' long
/// segments) being visited.
fn sweep_pairs(
    boxes: &[(Vector3<f64>, Vector3<f64>)],
    reach: f64,
    order: &mut [usize],
    pairs: &mut Vec<(usize, usize)>,
) {
    order.sort_by(|&a, &b| boxes[a].0.x.total_cmp(&boxes[b].0.x).then(a.cmp(&b)));
    let n = boxes.len();
    let finite = boxes
        .iter()
        .all(|(lo, hi)| lo.iter().chain(hi.iter()).all(|v| v.is_finite()));
    if n < STRIPS_FROM || !(finite && reach.is_finite() && reach >= 0.0) {
        sweep_pairs_stepwise(boxes, reach, order, pairs);
        return;
    }
    let (mut y_min, mut y_max, mut extent) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for (lo, hi) in boxes {
        y_min = y_min.min(lo.y);
        y_max = y_max.max(hi.y);
        extent += hi.y - lo.y;
    }
    // Twice a mean box's reach in y, and at most 4n strips.
    let height = (2.0 * (extent / n as f64 + reach)).max((y_max + reach - y_min) / (4 * n) as f64);
    if !(height > 0.0 && height.is_finite()) {
        sweep_pairs_stepwise(boxes, reach, order, pairs);
        return;
    }
    // Monotone in y, and in range for every y in [y_min, y_max + reach].
    let strip = |y: f64| ((y - y_min) / height) as usize;
    let strips = strip(y_max + reach) + 1;
    let mut start = vec![0usize; strips + 1];
    for (lo, hi) in boxes {
        for s in strip(lo.y)..=strip(hi.y + reach) {
            start[s + 1] += 1;
        }
    }
    for s in 0..strips {
        start[s + 1] += start[s];
    }
    // Each strip's boxes in the x order: (lower x, index).
    let mut members = vec![(0.0, 0usize); start[strips]];
    let mut fill = start.clone();
    for &i in order.iter() {
        let (lo, hi) = boxes[i];
        for s in strip(lo.y)..=strip(hi.y + reach) {
            members[fill[s]] = (lo.x, i);
            fill[s] += 1;
        }
    }
    for s in 0..strips {
        let list = &members[start[s]..start[s + 1]];
        for (k, &(_, i)) in list.iter().enumerate() {
            let (lo, hi) = boxes[i];
            let (x_end, y_end, z_end) = (hi.x + reach, hi.y + reach, hi.z + reach);
            for &(x, j) in &list[k + 1..] {
                // Lower x ascends along the list: the window ends at the
                // first box past x_end.
                if x > x_end {
                    break;
                }
                let (lo_j, hi_j) = boxes[j];
                let near = lo_j.y <= y_end && lo.y <= hi_j.y + reach && lo_j.z <= z_end && lo.z <= hi_j.z + reach;
                if near && strip(lo.y.max(lo_j.y)) == s {
                    pairs.push((i.min(j), i.max(j)));
                }
            }
        }
    }
}

/// [`sweep_pairs`]' loop as before issue 30: each box against the next in
/// the order until one starts past its reach (sorted by `sweep_pairs`).
fn sweep_pairs_stepwise(
    boxes: &[(Vector3<f64>, Vector3<f64>)],
    reach: f64,
    order: &[usize],
    pairs: &mut Vec<(usize, usize)>,
) {
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if boxes[j].0.x > boxes[i].1.x + reach {
                break;
            }
            let near =
                (1..3).all(|ax| boxes[j].0[ax] <= boxes[i].1[ax] + reach && boxes[i].0[ax] <= boxes[j].1[ax] + reach);
            if near {
                pairs.push((i.min(j), i.max(j)));
            }
        }
    }
}

/// Pairs of sampled paths (one time grid) that may come within `contact`
/// of each other at the same time: for every segment of the grid, a
/// sort-and-sweep of the robots' segment boxes (inflated by `contact` plus
/// a 1e-9 rounding allowance), pairs merged and sorted. Two robots can only
/// be within `contact` on segment k if their segment-k boxes overlap, so no
/// possible contact is lost; where whole-path boxes would pair every robot
/// of a swarm that crosses itself, robots that pass the same place at
/// different times are not paired.
fn candidate_pairs_in_time(paths: &[Vec<Vector3<f64>>], contact: f64) -> Vec<(usize, usize)> {
    let reach = with_rounding_allowance(contact);
    // One time grid: every path has the same samples (the propagator's).
    debug_assert!(paths.windows(2).all(|w| w[0].len() == w[1].len()));
    debug_assert!(paths.iter().all(|p| p.len() >= 2));
    let segments = paths.iter().map(|p| p.len().saturating_sub(1)).min().unwrap_or(0);
    let mut boxes = vec![(Vector3::zeros(), Vector3::zeros()); paths.len()];
    let mut order: Vec<usize> = (0..paths.len()).collect();
    let mut candidates = Vec::new();
    for k in 0..segments {
        for (b, p) in boxes.iter_mut().zip(paths) {
            *b = (p[k].inf(&p[k + 1]), p[k].sup(&p[k + 1]));
        }
        // The previous segment's order is nearly sorted already.
        sweep_pairs(&boxes, reach, &mut order, &mut candidates);
    }
    candidates.sort_unstable();
    candidates.dedup();
    candidates
}

/// The rigid model: every robot's sampled path relative to the anchor (the
/// target, or for law (23) the point the offsets hang from), on one time
/// grid over the longest of the robots' horizons; then, per candidate pair,
/// the polyline of the difference against the contact distance, segment
/// by segment with the same parry queries as (20). `s` of the result is
/// the fraction of the horizon, so t = t₀ + s·H.
fn predict_all_rigid(inp: &PredictInput, velocity_gain: f64, lag: f64, out: &mut Vec<Prediction>) {
    let n = inp.robots.len();
    if n == 0 {
        return;
    }
    let kappa = |i: usize| inp.gains[i] * inp.rate_factor;
    // The horizon must cover every robot's slowest mode, and which κ decays
    // slowest depends on the loop (a large κ can be the slow one near the
    // loop's stability limit κ < 1/τ), so take the longest over all robots.
    // If any robot's linearised loop is unstable there is no rigid
    // forecast: this update falls back to (20).
    let mut horizon: f64 = 0.0;
    // One horizon (an eigenvalue problem) per distinct rate, by its bits.
    let mut horizons: Vec<(u64, Option<f64>)> = Vec::new();
    for i in 0..n {
        let k = kappa(i);
        let h = match horizons.iter().find(|(bits, _)| *bits == k.to_bits()) {
            Some(&(_, h)) => h,
            None => {
                let h = rigid_horizon(velocity_gain, lag, k);
                horizons.push((k.to_bits(), h));
                h
            }
        };
        match h {
            Some(h) => horizon = horizon.max(h),
            None => {
                predict_all(
                    &PredictInput {
                        model: PathModel::Straight,
                        ..*inp
                    },
                    out,
                );
                return;
            }
        }
    }
    let (anchor, v_ref) = match inp.target {
        Some(qn) => (qn, inp.target_velocity.unwrap_or_default()),
        None => {
            let q_mean = inp.robots.iter().sum::<Vector3<f64>>() / n as f64;
            let c_mean = inp.offsets.iter().sum::<Vector3<f64>>() / n as f64;
            let v_mean = inp.velocities.iter().sum::<Vector3<f64>>() / n as f64;
            (q_mean - inp.rotation * c_mean, v_mean)
        }
    };
    // One propagator per distinct rate (gains are few distinct values).
    let mut props: Vec<(f64, RigidPropagator)> = Vec::new();
    let mut paths: Vec<Vec<Vector3<f64>>> = Vec::with_capacity(n);
    for i in 0..n {
        let k = kappa(i);
        let prop = match props.iter().find(|(x, _)| *x == k) {
            Some((_, p)) => *p,
            None => {
                let p = RigidPropagator::with_horizon(velocity_gain, lag, k, horizon);
                props.push((k, p));
                p
            }
        };
        let mut path = Vec::with_capacity(RIGID_SEGMENTS + 1);
        let v = inp.velocities.get(i).copied().unwrap_or_default() - v_ref;
        let a = inp.accelerations.get(i).copied().unwrap_or_default();
        prop.path(
            &(inp.rotation * inp.offsets[i]),
            &(inp.robots[i] - anchor),
            &v,
            &a,
            &mut path,
        );
        paths.push(path);
    }
    let robot_contact = 2.0 * inp.robot_radius + inp.margin;
    let candidates = candidate_pairs_in_time(&paths, robot_contact);
    let mut next = candidates.iter().peekable();
    let mut rel = Vec::with_capacity(RIGID_SEGMENTS + 1);
    for i in 0..n {
        while let Some(&(_, j)) = next.next_if(|(a, _)| *a == i) {
            rel.clear();
            rel.extend(paths[i].iter().zip(&paths[j]).map(|(a, b)| a - b));
            // Only predicted contacts are acted on or audited, so a pair that
            // provably stays apart is left out (the rest keep their order).
            if !polyline_may_touch(&rel, robot_contact) {
                continue;
            }
            let path = predict_polyline(&rel, robot_contact);
            out.push(Prediction {
                a: Agent::Robot(i),
                b: Agent::Robot(j),
                path,
                time_of_contact: path.s_contact.map(|s| inp.t0 + s * horizon),
                time_of_closest: inp.t0 + path.s_min * horizon,
                horizon_end: inp.t0 + horizon,
                start: inp.robots[i] - inp.robots[j],
                end: inp.rotation * (inp.offsets[i] - inp.offsets[j]),
            });
        }
        if let Some(qn) = inp.target {
            let contact = inp.robot_radius + inp.target_radius + inp.margin;
            let path = predict_polyline(&paths[i], contact);
            out.push(Prediction {
                a: Agent::Robot(i),
                b: Agent::Target,
                path,
                time_of_contact: path.s_contact.map(|s| inp.t0 + s * horizon),
                time_of_closest: inp.t0 + path.s_min * horizon,
                horizon_end: inp.t0 + horizon,
                start: inp.robots[i] - qn,
                end: inp.rotation * inp.offsets[i],
            });
        }
    }
}

/// Whether any segment of the polyline may come within `contact` of the
/// origin. A point of the segment [a, b] is at least
/// max(|a| − sL, |b| − (1 − s)L) ≥ (|a| + |b| − L)/2 from it (L = |b − a|),
/// so a path whose every segment has that bound above `contact` (with a
/// 1e-9 relative allowance for rounding) cannot touch: a few dozen square
/// roots, where [`predict_polyline`]'s parry queries cost ten times more —
/// in a swarm most candidate pairs are of this kind.
pub fn polyline_may_touch(points: &[Vector3<f64>], contact: f64) -> bool {
    let limit = with_rounding_allowance(contact);
    if points.len() < 2 {
        return points.first().is_none_or(|p| p.norm() <= limit);
    }
    points
        .windows(2)
        .any(|w| 0.5 * (w[0].norm() + w[1].norm() - (w[1] - w[0]).norm()) <= limit)
}

/// The distance the conservative cullings test against: `contact` plus a
/// relative 1e-9 and an absolute 1e-12 m, so that rounding in their bounds
/// never drops a pair [`predict_polyline`] would count as touching.
fn with_rounding_allowance(contact: f64) -> f64 {
    contact * (1.0 + 1e-9) + 1e-12
}

/// A sampled relative path (equal time steps) against the contact
/// distance: the closest point over all segments, and the first segment
/// the swept ball touches; s is the fraction of the whole path.
pub fn predict_polyline(points: &[Vector3<f64>], contact: f64) -> PathPrediction {
    let segments = points.len().saturating_sub(1).max(1) as f64;
    let (mut min_distance, mut s_min) = (f64::INFINITY, 0.0);
    let mut s_contact = None;
    for (k, w) in points.windows(2).enumerate() {
        let (d, s) = segment_closest_to_origin(&w[0], &w[1]);
        if d < min_distance {
            min_distance = d;
            s_min = (k as f64 + s) / segments;
        }
        if s_contact.is_none() && d <= contact {
            let s = ball_sweep_hits_origin(&w[0], &w[1], contact).unwrap_or(s);
            s_contact = Some((k as f64 + s) / segments);
        }
    }
    if points.len() == 1 {
        min_distance = points[0].norm();
        if min_distance <= contact {
            s_contact = Some(0.0);
        }
    }
    PathPrediction {
        collision: s_contact.is_some(),
        s_contact,
        min_distance,
        s_min,
    }
}

fn prediction(
    a: Agent,
    b: Agent,
    start: Vector3<f64>,
    end: Vector3<f64>,
    contact: f64,
    rate: f64,
    t0: f64,
) -> Prediction {
    let path = predict_path(&start, &end, contact);
    Prediction {
        a,
        b,
        path,
        time_of_contact: path.s_contact.and_then(|s| time_of_s(t0, s, rate)),
        // s = 1 − e^{−K τ}: the window ends where 99 % of the path is done.
        time_of_closest: time_of_s(t0, path.s_min.min(0.99), rate).unwrap_or(t0),
        horizon_end: time_of_s(t0, 0.99, rate).unwrap_or(t0),
        start,
        end,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The swarm culling loses no contact: on random crossing swarms (paths
    /// of 33 samples through a shared region, at several speeds), every
    /// pair whose relative polyline touches is a time-sliced candidate and
    /// passes the segment bound, and the candidates are a subset of the
    /// whole-path-box pairs (fewer of them: the point of it).
    #[test]
    fn swarm_culling_keeps_every_touching_pair() {
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        let contact = 0.3;
        let (mut touching, mut sliced, mut whole) = (0, 0, 0);
        for _ in 0..20 {
            let n = 60;
            let speed = rng.random_range(0.5..6.0);
            let paths: Vec<Vec<Vector3<f64>>> = (0..n)
                .map(|_| {
                    let start = Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0));
                    let dir = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * speed;
                    let bend = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
                    (0..=32)
                        .map(|k| {
                            let s = k as f64 / 32.0;
                            start + dir * s + bend * (s * s)
                        })
                        .collect()
                })
                .collect();
            let candidates = candidate_pairs_in_time(&paths, contact);
            let boxes: Vec<_> = paths
                .iter()
                .map(|p| {
                    let lo = p.iter().fold(Vector3::repeat(f64::INFINITY), |m, q| m.inf(q));
                    let hi = p.iter().fold(Vector3::repeat(f64::NEG_INFINITY), |m, q| m.sup(q));
                    (lo, hi)
                })
                .collect();
            let by_box = candidate_pairs(&boxes, contact);
            assert!(candidates.iter().all(|c| by_box.binary_search(c).is_ok()));
            for i in 0..n {
                for j in i + 1..n {
                    let rel: Vec<_> = paths[i].iter().zip(&paths[j]).map(|(a, b)| a - b).collect();
                    if predict_polyline(&rel, contact).collision {
                        touching += 1;
                        assert!(candidates.binary_search(&(i, j)).is_ok(), "({i}, {j}) touches");
                        assert!(polyline_may_touch(&rel, contact), "({i}, {j}) touches");
                    }
                }
            }
            sliced += candidates.len();
            whole += by_box.len();
        }
        assert!(touching > 50, "the swarms must cross: {touching}");
        assert!(sliced * 2 < whole, "time slicing pairs {sliced} of {whole}");
    }

    /// The cullings keep what `predict_polyline` counts as a contact, down
    /// to exact tangency (distance = contact, at a contact of 1 m and of
    /// 0.1 mm, where the 1e-12 allowance is no longer negligible): two
    /// robots held exactly `contact` apart along x, as time slices, as
    /// whole-path boxes (inflated by exactly `contact`) and as a path.
    #[test]
    fn the_cullings_keep_an_exactly_tangent_pair() {
        for contact in [1.0, 1e-4] {
            let paths = vec![vec![Vector3::zeros(); 3], vec![Vector3::new(contact, 0.0, 0.0); 3]];
            let rel: Vec<_> = paths[0].iter().zip(&paths[1]).map(|(a, b)| a - b).collect();
            assert!(predict_polyline(&rel, contact).collision, "{contact}");
            assert_eq!(candidate_pairs_in_time(&paths, contact), [(0, 1)], "{contact}");
            let boxes: Vec<_> = paths.iter().map(|p| (p[0], p[0])).collect();
            assert_eq!(candidate_pairs(&boxes, contact), [(0, 1)], "{contact}");
            assert!(polyline_may_touch(&rel, contact), "{contact}");
            assert!(polyline_may_touch(&rel[..1], contact), "{contact}");
        }
    }

    /// Two robots that cross between samples: one segment each, x from −1
    /// to 0.5 and from 1 to −0.5, level, so they meet at s = 2/3 while every
    /// sample is 1–2 m apart. Their segment boxes overlap (a box of the
    /// segment's two ends, not of one end); a third robot 5 m away is not
    /// paired.
    #[test]
    fn time_slices_pair_robots_that_cross_between_samples() {
        let paths = vec![
            vec![Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.5, 0.0, 0.0)],
            vec![Vector3::new(1.0, 0.0, 0.0), Vector3::new(-0.5, 0.0, 0.0)],
            vec![Vector3::new(0.0, 5.0, 0.0), Vector3::new(0.0, 5.0, 0.0)],
        ];
        let rel: Vec<_> = paths[0].iter().zip(&paths[1]).map(|(a, b)| a - b).collect();
        assert!(predict_polyline(&rel, 0.1).collision);
        assert_eq!(candidate_pairs_in_time(&paths, 0.1), [(0, 1)]);
    }

    /// The segment bound (|a| + |b| − L)/2 ≤ the distance from the origin:
    /// a point or a segment that comes within `contact` may touch (a segment
    /// from (−1, 0.05) to (1, 0.05) whose ends are 1 m away), a path that
    /// stays far cannot: a 32-gon of radius 1 (bound 1 − sin(π/32) = 0.90)
    /// against a contact of 0.5, a point 0.2 m away against 0.1.
    #[test]
    fn the_segment_bound_rejects_only_paths_that_cannot_touch() {
        assert!(polyline_may_touch(&[Vector3::new(0.05, 0.0, 0.0)], 0.1));
        assert!(!polyline_may_touch(&[Vector3::new(0.2, 0.0, 0.0)], 0.1));
        let through = [Vector3::new(-1.0, 0.05, 0.0), Vector3::new(1.0, 0.05, 0.0)];
        assert!(polyline_may_touch(&through, 0.1));
        let circle: Vec<_> = (0..=32)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 32.0;
                Vector3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        assert!(!polyline_may_touch(&circle, 0.5));
        assert!(polyline_may_touch(&circle, 0.91));
    }

    /// The paper's exact head-on condition: the segment crosses zero at
    /// s₀ = |q|/(|q|+|Rc|), i.e. t₀ + ln((|q|+|Rc|)/|Rc|)/K, which is
    /// t₀ + ln 2/K only for |q| = |Rc|.
    #[test]
    fn head_on_crosses_zero_when_derived() {
        let (k, t0) = (1.7, 0.4);
        for (q, rc) in [
            (Vector3::new(-2.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0)),
            (Vector3::new(0.0, -3.0, 1.5), Vector3::new(0.0, 1.0, -0.5)),
            (Vector3::new(1.0, 1.0, 1.0), Vector3::new(-4.0, -4.0, -4.0)),
        ] {
            // The condition holds.
            assert!(q.cross(&rc).norm() < 1e-12 && q.dot(&rc) < 0.0);
            let p = predict_path(&q, &rc, 0.0);
            assert!(p.collision);
            assert_relative_eq!(p.min_distance, 0.0, epsilon = 1e-12);
            let s0 = q.norm() / (q.norm() + rc.norm());
            assert_relative_eq!(p.s_min, s0, epsilon = 1e-12);
            assert_relative_eq!(p.s_contact.unwrap(), s0, epsilon = 1e-9);
            let t_zero = t0 + ((q.norm() + rc.norm()) / rc.norm()).ln() / k;
            assert_relative_eq!(time_of_s(t0, s0, k).unwrap(), t_zero, epsilon = 1e-12);
            // Evaluating (20) there gives zero.
            let e = (-k * (t_zero - t0)).exp();
            assert_relative_eq!((q * e + rc * (1.0 - e)).norm(), 0.0, epsilon = 1e-12);
            let ln2 = t0 + 2f64.ln() / k;
            assert_eq!((t_zero - ln2).abs() < 1e-12, (q.norm() - rc.norm()).abs() < 1e-12);
        }
        // Parallel but on the same side: no zero crossing.
        let p = predict_path(&Vector3::new(2.0, 0.0, 0.0), &Vector3::new(1.0, 0.0, 0.0), 0.0);
        assert!(!p.collision && (p.min_distance - 1.0).abs() < 1e-12);
    }

    fn two_robots(gains: &[f64; 2], model: PathModel) -> Vec<Prediction> {
        let robots = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let offsets = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        robot_pair(&robots, &offsets, gains, 0.0, model)
    }

    /// Predictions for two robots (radius 0.1 m) at rest, no target, R = I.
    fn robot_pair(
        robots: &[Vector3<f64>; 2],
        offsets: &[Vector3<f64>; 2],
        gains: &[f64; 2],
        margin: f64,
        model: PathModel,
    ) -> Vec<Prediction> {
        let zeros = [Vector3::zeros(); 2];
        let mut out = Vec::new();
        predict_all(
            &PredictInput {
                t0: 0.0,
                robots,
                target: None,
                rotation: &Matrix3::identity(),
                offsets,
                gains,
                rate_factor: 1.0,
                robot_radius: 0.1,
                target_radius: 0.05,
                margin,
                model,
                velocities: &zeros,
                accelerations: &zeros,
                target_velocity: None,
            },
            &mut out,
        );
        out
    }

    /// The rigid horizon covers every robot: the longest of their horizons
    /// (for this loop a larger κ can decay slower); a robot whose
    /// linearised loop is unstable (κ ≥ 1/τ) sends the update back to (20).
    #[test]
    fn the_rigid_horizon_is_the_longest_and_unstable_loops_fall_back() {
        let (kv, lag) = (3.0, 17.0 / 150.0);
        let model = PathModel::Rigid { velocity_gain: kv, lag };
        let (h1, h5) = (
            rigid_horizon(kv, lag, 1.0).unwrap(),
            rigid_horizon(kv, lag, 5.0).unwrap(),
        );
        assert!(h5 > h1, "κ = 5 decays slower than κ = 1 here: {h5} vs {h1}");
        let p = two_robots(&[1.0, 5.0], model);
        assert_eq!(p.len(), 1);
        assert!((p[0].horizon_end - h1.max(h5)).abs() < 1e-12, "{}", p[0].horizon_end);
        // κ = 10 > 1/τ ≈ 8.8: unstable, so the straight prediction is used.
        assert!(rigid_horizon(kv, lag, 10.0).is_none());
        assert_eq!(
            two_robots(&[1.0, 10.0], model),
            two_robots(&[1.0, 10.0], PathModel::Straight)
        );
    }

    #[test]
    fn first_contact_of_a_head_on_pair_is_before_the_crossing() {
        let (q, rc) = (Vector3::new(-2.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0));
        let p = predict_path(&q, &rc, 0.2);
        // |q(s)| = |−2 + 4s| = 0.2 first at s = 0.45.
        assert_relative_eq!(p.s_contact.unwrap(), 0.45, epsilon = 1e-9);
        // Already touching at t₀: s* = 0.
        let p = predict_path(&Vector3::new(0.1, 0.0, 0.0), &rc, 0.2);
        assert_eq!(p.s_contact, Some(0.0));
    }

    /// Brute force over (20): sample t densely, take the minimum |q_ij(t)|
    /// and the first t with |q_ij(t)| ≤ contact; compare with the parry
    /// answer on 2,000 seeded random cases (a third of them near head-on).
    #[test]
    fn prediction_matches_brute_force_sampling_of_20() {
        let mut rng = ChaCha8Rng::seed_from_u64(20);
        let mut collisions = 0;
        for case in 0..2000 {
            let mut v = || Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0));
            let q = v();
            let mut rc = v();
            if case % 3 == 0 {
                // Nearly antiparallel: a small perpendicular nudge.
                rc = -q * 0.8 + v() * 0.03;
            }
            let contact = rng.random_range(0.05..0.6);
            let k = rng.random_range(0.3..3.0);
            let p = predict_path(&q, &rc, contact);
            // Sample s uniformly on [0, 1] (the whole future, t ∈ [t₀, ∞)).
            let m = 20_000;
            let (mut best, mut first) = (f64::INFINITY, None);
            for step in 0..=m {
                let s = step as f64 / m as f64;
                let d = (q * (1.0 - s) + rc * s).norm();
                best = best.min(d);
                if first.is_none() && d <= contact {
                    first = Some(s);
                }
            }
            // Sampling resolution in distance: |q − rc| / m.
            let tol = (q - rc).norm() / m as f64 + 1e-12;
            assert!(
                p.min_distance <= best + 1e-12 && p.min_distance >= best - tol,
                "case {case}"
            );
            if best < contact - tol {
                collisions += 1;
                assert!(p.collision, "case {case}: sampled {best} < {contact}");
                let (s_pred, s_bf) = (p.s_contact.unwrap(), first.unwrap());
                assert!(
                    s_pred <= s_bf + 1e-9 && s_pred >= s_bf - 1.0 / m as f64 - 1e-9,
                    "case {case}"
                );
                // Times agree through t* = t₀ − ln(1 − s*)/K where finite.
                if s_bf < 0.999 {
                    let (tp, tb) = (time_of_s(0.0, s_pred, k).unwrap(), time_of_s(0.0, s_bf, k).unwrap());
                    assert!((tp - tb).abs() <= 2e-4 / k / (1.0 - s_bf), "case {case}: {tp} vs {tb}");
                }
            } else if best > contact + tol {
                assert!(!p.collision, "case {case}");
            }
        }
        assert!(collisions > 500, "only {collisions} colliding cases");
    }
    /// The sort-and-sweep culling drops only pairs that cannot collide: on
    /// a crowded random swarm (40 robots, unequal gains, a rotated layout,
    /// a target, law (23)'s rate factor) the predicted collisions are
    /// exactly those of the full double loop over (20), in its order, each
    /// with t* = t₀ − ln(1 − s*)/K̄ at the pair's mean gain (the robot's
    /// own gain against the target), the closest approach at s_min (at most
    /// s = 0.99) and the window's end at ln 100 / K̄; every robot has its
    /// target entry.
    #[test]
    fn culling_keeps_every_pair_the_double_loop_predicts() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 40;
        let mut v = |s: f64| Vector3::from_fn(|_, _| rng.random_range(-s..s));
        let robots: Vec<_> = (0..n).map(|_| v(2.0)).collect();
        let offsets: Vec<_> = (0..n).map(|_| v(2.0)).collect();
        let qn = v(0.5);
        let target = Some(qn);
        let rotation = *nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), 0.7).matrix();
        let gains: Vec<_> = (0..n).map(|k| 0.5 + 0.05 * k as f64).collect();
        let (r, r_n, margin, rf, t0) = (0.1, 0.2, 0.05, 3.0, 1.5);
        let mut out = Vec::new();
        predict_all(
            &PredictInput {
                t0,
                robots: &robots,
                target,
                rotation: &rotation,
                offsets: &offsets,
                gains: &gains,
                rate_factor: rf,
                robot_radius: r,
                target_radius: r_n,
                margin,
                model: PathModel::Straight,
                velocities: &[],
                accelerations: &[],
                target_velocity: None,
            },
            &mut out,
        );
        let mut expected = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let (start, end) = (robots[i] - robots[j], rotation * (offsets[i] - offsets[j]));
                let p = predict_path(&start, &end, 2.0 * r + margin);
                expected.push((Agent::Robot(i), Agent::Robot(j), p, 0.5 * (gains[i] + gains[j]) * rf));
            }
            let p = predict_path(&(robots[i] - qn), &(rotation * offsets[i]), r + r_n + margin);
            expected.push((Agent::Robot(i), Agent::Target, p, gains[i] * rf));
        }
        let hits: Vec<_> = out.iter().filter(|p| p.collision()).collect();
        let expected_hits: Vec<_> = expected.iter().filter(|e| e.2.collision).collect();
        assert!(expected_hits.len() >= 10, "only {} collisions", expected_hits.len());
        assert!(out.len() < expected.len(), "the culling must drop pairs");
        assert_eq!(hits.len(), expected_hits.len());
        for (p, (a, b, path, rate)) in hits.iter().zip(expected_hits) {
            assert_eq!((p.a, p.b), (*a, *b));
            assert_eq!(p.path, *path);
            let s = path.s_contact.unwrap();
            assert_relative_eq!(
                p.time_of_contact.unwrap(),
                t0 - (1.0 - s).ln() / rate,
                max_relative = 1e-12
            );
            let s_closest = path.s_min.min(0.99);
            assert_relative_eq!(
                p.time_of_closest,
                t0 - (1.0 - s_closest).ln() / rate,
                max_relative = 1e-12
            );
            assert_relative_eq!(p.horizon_end, t0 + 100f64.ln() / rate, max_relative = 1e-12);
        }
        assert_eq!(out.iter().filter(|p| p.b == Agent::Target).count(), n);
        // The robot pairs kept are exactly those whose segments' boxes,
        // inflated by the contact distance, overlap on every axis (brute force).
        let boxes: Vec<_> = (0..n)
            .map(|i| {
                let (a, b) = (robots[i], rotation * offsets[i]);
                (a.inf(&b), a.sup(&b))
            })
            .collect();
        let d = 2.0 * r + margin;
        let overlapping: Vec<_> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                (0..3).all(|ax| boxes[j].0[ax] <= boxes[i].1[ax] + d && boxes[i].0[ax] <= boxes[j].1[ax] + d)
            })
            .map(|(i, j)| (Agent::Robot(i), Agent::Robot(j)))
            .collect();
        let kept: Vec<_> = out
            .iter()
            .filter(|p| p.b != Agent::Target)
            .map(|p| (p.a, p.b))
            .collect();
        assert_eq!(kept, overlapping);
        // The full double loop's order: by i, robot pairs by j, then the target.
        let key = |p: &Prediction| (p.a, p.b);
        assert!(out.windows(2).all(|w| key(&w[0]) < key(&w[1])));
    }

    /// t* = t₀ − ln(1 − s*)/K only for s* < 1 and K > 0.
    #[test]
    fn time_of_s_needs_a_finite_future_and_a_positive_rate() {
        assert_relative_eq!(
            time_of_s(2.0, 0.75, 0.5).unwrap(),
            2.0 + 4f64.ln() / 0.5,
            epsilon = 1e-12
        );
        assert_eq!(time_of_s(2.0, 1.0, 0.5), None);
        assert_eq!(time_of_s(2.0, 0.5, 0.0), None);
        assert_eq!(time_of_s(2.0, 0.0, 0.5), Some(2.0));
    }

    /// A sampled path's s is the fraction of the whole polyline: the
    /// closest point of [(−2, 1), (2, 1), (2, −3)] is (0, 1) at s = ¼, the
    /// first contact at distance 1.5 is where (−2 + 4σ)² + 1 = 1.5² on the
    /// first segment; a contact first reached on the second segment of
    /// [(3, 1), (2, 1), (−2, 1)] at distance 1.2 is at (1 + σ)/2 with
    /// (2 − 4σ)² + 1 = 1.2². A single point is its own closest approach.
    #[test]
    fn polyline_fractions_are_of_the_whole_path() {
        let p = |x: f64, y: f64| Vector3::new(x, y, 0.0);
        let a = predict_polyline(&[p(-2.0, 1.0), p(2.0, 1.0), p(2.0, -3.0)], 1.5);
        assert_relative_eq!(a.min_distance, 1.0, epsilon = 1e-12);
        assert_relative_eq!(a.s_min, 0.25, epsilon = 1e-12);
        let sigma = (2.0 - 1.25f64.sqrt()) / 4.0;
        assert!(a.collision);
        assert_relative_eq!(a.s_contact.unwrap(), sigma / 2.0, epsilon = 1e-9);
        let b = predict_polyline(&[p(3.0, 1.0), p(2.0, 1.0), p(-2.0, 1.0)], 1.2);
        let sigma = (2.0 - 0.44f64.sqrt()) / 4.0;
        assert_relative_eq!(b.s_contact.unwrap(), (1.0 + sigma) / 2.0, epsilon = 1e-9);
        assert_relative_eq!(b.s_min, 0.75, epsilon = 1e-12);
        // Equally close on two segments: the first time it comes closest.
        let tie = predict_polyline(&[p(-1.0, 1.0), p(1.0, 1.0), p(1.0, -1.0), p(-1.0, -1.0)], 0.5);
        assert_relative_eq!(tie.s_min, 0.5 / 3.0, epsilon = 1e-12);
        let far = predict_polyline(&[p(3.0, 1.0), p(2.0, 1.0), p(-2.0, 1.0)], 0.9);
        assert!(!far.collision && far.s_contact.is_none());
        let point = predict_polyline(&[p(0.3, 0.4)], 0.6);
        assert_eq!((point.min_distance, point.s_contact), (0.5, Some(0.0)));
        assert!(!predict_polyline(&[p(0.3, 0.4)], 0.4).collision);
    }

    fn rigid_input<'a>(
        robots: &'a [Vector3<f64>],
        target: Option<Vector3<f64>>,
        offsets: &'a [Vector3<f64>],
        gains: &'a [f64],
        velocities: &'a [Vector3<f64>],
        target_velocity: Option<Vector3<f64>>,
        t0: f64,
    ) -> PredictInput<'a> {
        const I: Matrix3<f64> = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        PredictInput {
            t0,
            robots,
            target,
            rotation: &I,
            offsets,
            gains,
            rate_factor: 1.0,
            robot_radius: 0.1,
            target_radius: 0.05,
            margin: 0.05,
            model: PathModel::Rigid {
                velocity_gain: 8.0,
                lag: 0.0,
            },
            velocities,
            accelerations: &[],
            target_velocity,
        }
    }

    /// Rigid head-on pair from rest, K_v = 8, κ = 1, no lag: the relative
    /// path is x(t) = −2 + 4(1 − φ(t)) with the lag-free step response
    /// φ = (r₂e^{r₁t} − r₁e^{r₂t})/(r₂ − r₁). It crosses zero (closest
    /// approach) where φ = ½ and first touches D = 2·0.1 + 0.05 where
    /// φ = 0.5625; the predicted times match those to a sample step H/32,
    /// counted from t₀, and the window ends at t₀ + H. A robot heading for
    /// the target, x(t) = 1 − 2φ(t) relative to it, crosses it at φ = ½ and
    /// first touches D = 0.1 + 0.05 + 0.05 at φ = 0.6.
    #[test]
    fn rigid_times_are_the_fraction_of_the_horizon_from_t0() {
        let robots = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let offsets = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        let zeros = [Vector3::zeros(); 2];
        let t0 = 2.0;
        let mut out = Vec::new();
        predict_all(
            &rigid_input(&robots, None, &offsets, &[1.0, 1.0], &zeros, None, t0),
            &mut out,
        );
        assert_eq!(out.len(), 1);
        let p = out[0];
        let h = rigid_horizon(8.0, 0.0, 1.0).unwrap();
        assert_relative_eq!(p.horizon_end, t0 + h, epsilon = 1e-12);
        let (r1, r2) = (-4.0 + 8f64.sqrt(), -4.0 - 8f64.sqrt());
        let phi = |t: f64| (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1);
        let when = |level: f64| {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if phi(mid) > level {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        assert!(p.collision());
        assert!(
            (p.time_of_closest - t0 - when(0.5)).abs() < h / 32.0,
            "{} vs {}",
            p.time_of_closest,
            t0 + when(0.5)
        );
        let contact = p.time_of_contact.unwrap();
        assert!(
            (contact - t0 - when(0.5625)).abs() < h / 32.0,
            "{contact} vs {}",
            t0 + when(0.5625)
        );
        assert!(contact < p.time_of_closest);
        assert_eq!((p.start, p.end), (robots[0] - robots[1], offsets[0] - offsets[1]));
        let qn = Vector3::new(3.0, -2.0, 1.0);
        let one = [qn + Vector3::new(-1.0, 0.0, 0.0)];
        predict_all(
            &rigid_input(&one, Some(qn), &offsets[..1], &[1.0], &zeros[..1], None, t0),
            &mut out,
        );
        assert_eq!(out.len(), 1);
        let p = out[0];
        assert!(p.collision() && p.b == Agent::Target);
        assert_eq!((p.start, p.end), (one[0] - qn, offsets[0]));
        assert!(
            (p.time_of_closest - t0 - when(0.5)).abs() < h / 32.0,
            "{}",
            p.time_of_closest
        );
        let contact = p.time_of_contact.unwrap();
        assert!(
            (contact - t0 - when(0.6)).abs() < h / 32.0,
            "{contact} vs {}",
            t0 + when(0.6)
        );
        assert_relative_eq!(p.horizon_end, t0 + h, epsilon = 1e-12);
    }

    /// Only relative motion matters: a target moving at v_N with robots at
    /// velocities v_i predicts as a static target with robots at v_i − v_N;
    /// without a target (law (23)) a velocity common to all robots changes
    /// nothing, and the anchor is the point the offsets hang from,
    /// q̄ − R c̄: a static target placed there predicts the same robot pairs.
    /// Unequal gains make each robot's own path matter.
    #[test]
    fn rigid_predictions_depend_on_relative_motion_only() {
        let robots = [
            Vector3::new(-0.6, 0.1, 0.0),
            Vector3::new(0.6, -0.1, 0.2),
            Vector3::new(0.0, 0.8, -0.1),
        ];
        let offsets = [
            Vector3::new(0.5, 0.0, 0.0),
            Vector3::new(-0.5, 0.0, 0.0),
            Vector3::new(0.0, -0.4, 0.3),
        ];
        let gains = [1.0, 2.5, 1.5];
        let v = [
            Vector3::new(0.3, 0.0, 0.1),
            Vector3::new(-0.2, 0.1, 0.0),
            Vector3::new(0.0, 0.4, 0.0),
        ];
        let vn = Vector3::new(0.5, -0.3, 0.2);
        let target = Some(Vector3::new(0.1, 0.1, 0.1));
        let run = |inp: PredictInput| {
            let mut out = Vec::new();
            predict_all(&inp, &mut out);
            out
        };
        let moving = run(rigid_input(&robots, target, &offsets, &gains, &v, Some(vn), 0.0));
        let relative: Vec<_> = v.iter().map(|x| x - vn).collect();
        let still = run(rigid_input(&robots, target, &offsets, &gains, &relative, None, 0.0));
        assert!(moving.iter().any(|p| p.collision()), "the case must predict something");
        assert_eq!(moving.len(), still.len());
        for (a, b) in moving.iter().zip(&still) {
            assert_eq!((a.a, a.b), (b.a, b.b));
            assert!((a.path.min_distance - b.path.min_distance).abs() < 1e-12);
            assert!((a.time_of_closest - b.time_of_closest).abs() < 1e-12);
        }
        let formation = run(rigid_input(&robots, None, &offsets, &gains, &v, None, 0.0));
        let shifted: Vec<_> = v.iter().map(|x| x + vn).collect();
        let common = run(rigid_input(&robots, None, &offsets, &gains, &shifted, None, 0.0));
        let q_mean = robots.iter().sum::<Vector3<f64>>() / 3.0;
        let c_mean = offsets.iter().sum::<Vector3<f64>>() / 3.0;
        let v_mean = v.iter().sum::<Vector3<f64>>() / 3.0;
        let centred: Vec<_> = v.iter().map(|x| x - v_mean).collect();
        let anchored = run(rigid_input(
            &robots,
            Some(q_mean - c_mean),
            &offsets,
            &gains,
            &centred,
            None,
            0.0,
        ));
        let anchored: Vec<_> = anchored.into_iter().filter(|p| p.b != Agent::Target).collect();
        assert!(formation.iter().all(|p| p.b != Agent::Target));
        for other in [&common, &anchored] {
            assert_eq!(formation.len(), other.len());
            for (a, b) in formation.iter().zip(other.iter()) {
                assert_eq!((a.a, a.b), (b.a, b.b));
                assert!((a.path.min_distance - b.path.min_distance).abs() < 1e-12);
                assert!((a.time_of_closest - b.time_of_closest).abs() < 1e-12);
            }
        }
        assert!(!formation.is_empty());
    }

    /// Robots at rest at their goals (the target off the origin) stay
    /// there: every rigid path is constant, so each robot–target distance
    /// is ‖c_i‖ from s = 0 on (the pair, 0.5 m apart, is culled).
    #[test]
    fn rigid_robots_at_rest_at_their_goals_stay_there() {
        let qn = Vector3::new(3.0, -2.0, 1.0);
        let offsets = [Vector3::new(0.4, 0.0, 0.0), Vector3::new(-0.2, 0.3, 0.0)];
        let robots = [qn + offsets[0], qn + offsets[1]];
        let zeros = [Vector3::zeros(); 2];
        let mut out = Vec::new();
        predict_all(
            &rigid_input(&robots, Some(qn), &offsets, &[1.0, 2.0], &zeros, None, 0.0),
            &mut out,
        );
        let target: Vec<_> = out.iter().filter(|p| p.b == Agent::Target).collect();
        assert_eq!(target.len(), 2);
        for (p, c) in target.iter().zip(&offsets) {
            assert!(
                (p.path.min_distance - c.norm()).abs() < 1e-12,
                "{}",
                p.path.min_distance
            );
            assert!(!p.collision());
        }
    }

    /// κ_i = K_i · rate factor: gains 2 at factor 1 predict as gains 1 at
    /// factor 2 (law (23) with two robots), unlike gains 1 at factor 1.
    /// With unequal gains each robot follows its own κ: the pair's
    /// relative path is the difference of the two robots' own paths
    /// (the model is linear), on the grid of the longest horizon.
    #[test]
    fn rigid_rates_are_per_robot_gain_times_the_rate_factor() {
        let robots = [Vector3::new(-1.0, 0.2, 0.0), Vector3::new(1.0, 0.0, 0.1)];
        let offsets = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        let zeros = [Vector3::zeros(); 2];
        let run = |gains: &[f64], rf: f64| {
            let mut inp = rigid_input(&robots, None, &offsets, gains, &zeros, None, 0.0);
            inp.rate_factor = rf;
            let mut out = Vec::new();
            predict_all(&inp, &mut out);
            out
        };
        let (two, doubled, one) = (run(&[2.0, 2.0], 1.0), run(&[1.0, 1.0], 2.0), run(&[1.0, 1.0], 1.0));
        assert_eq!(two, doubled);
        assert!((two[0].horizon_end - one[0].horizon_end).abs() > 1e-3);
        let unequal = run(&[1.0, 3.0], 1.0);
        let (k0, k1) = (1.0, 3.0);
        let h = rigid_horizon(8.0, 0.0, k0)
            .unwrap()
            .max(rigid_horizon(8.0, 0.0, k1).unwrap());
        let (mut p0, mut p1) = (Vec::new(), Vec::new());
        let anchor = Vector3::new(0.0, 0.1, 0.05); // q̄ − c̄
        let z = Vector3::zeros();
        RigidPropagator::with_horizon(8.0, 0.0, k0, h).path(&offsets[0], &(robots[0] - anchor), &z, &z, &mut p0);
        RigidPropagator::with_horizon(8.0, 0.0, k1, h).path(&offsets[1], &(robots[1] - anchor), &z, &z, &mut p1);
        let rel: Vec<_> = p0.iter().zip(&p1).map(|(a, b)| a - b).collect();
        let expected = predict_polyline(&rel, 2.0 * 0.1 + 0.05);
        assert_eq!(unequal.len(), 1);
        assert!((unequal[0].path.min_distance - expected.min_distance).abs() < 1e-12);
        assert!((unequal[0].time_of_closest - expected.s_min * h).abs() < 1e-12);
        assert_eq!(unequal[0].path.s_contact, expected.s_contact);
    }

    /// Two robots on parallel tracks 0.15 m apart in x (less than the
    /// contact distance 0.25 m), passing each other along y: their paths'
    /// boxes do not overlap in x, yet they must be predicted to collide.
    /// The strip sweep finds exactly the single sweep's pairs, each once:
    /// 600 seeded box sets of 32–300 boxes — uniform clouds, lattices
    /// (layers of one x and one y, where whole strips share a window), all
    /// boxes alike, a few very tall or wide boxes among small ones, reach 0
    /// to 2 m. Mutation that this catches: the pair tested in the strip of
    /// min(lo_i.y, lo_j.y) instead of the max (pairs then lost: the strip of
    /// the lower box need not hold the upper one).
    #[test]
    fn the_strip_sweep_finds_the_single_sweeps_pairs() {
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        let mut found = 0;
        for case in 0..600 {
            let n = rng.random_range(STRIPS_FROM..300);
            let kind = case % 4;
            let side = (n as f64).cbrt().ceil() as usize;
            let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = (0..n)
                .map(|k| {
                    let c = match kind {
                        0 => Vector3::from_fn(|_, _| rng.random_range(-10.0..10.0)),
                        1 => Vector3::new((k % side) as f64, ((k / side) % side) as f64, (k / side / side) as f64),
                        2 => Vector3::repeat(1.5),
                        _ => Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0)),
                    };
                    let mut e = Vector3::from_fn(|_, _| rng.random_range(0.0..0.4));
                    if kind == 3 && rng.random_bool(0.05) {
                        e[rng.random_range(0..3)] = rng.random_range(2.0..20.0);
                    }
                    if kind == 1 && rng.random_bool(0.5) {
                        e = Vector3::zeros();
                    }
                    (c, c + e)
                })
                .collect();
            let reach = if rng.random_bool(0.1) {
                0.0
            } else {
                rng.random_range(0.0..2.0)
            };
            let (mut strips, mut single) = (Vec::new(), Vec::new());
            let mut order: Vec<usize> = (0..n).collect();
            sweep_pairs(&boxes, reach, &mut order, &mut strips);
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| boxes[a].0.x.total_cmp(&boxes[b].0.x).then(a.cmp(&b)));
            sweep_pairs_stepwise(&boxes, reach, &order, &mut single);
            strips.sort_unstable();
            single.sort_unstable();
            assert_eq!(strips, single, "case {case}: n {n}, reach {reach}");
            found += single.len();
        }
        assert!(found > 100_000, "{found} pairs");
    }

    #[test]
    fn culling_keeps_parallel_tracks_closer_than_contact() {
        let robots = [Vector3::new(0.0, -1.0, 0.0), Vector3::new(0.15, 1.0, 0.0)];
        let offsets = [Vector3::new(0.0, 1.0, 0.0), Vector3::new(0.15, -1.0, 0.0)];
        let out = robot_pair(&robots, &offsets, &[1.0, 1.0], 0.05, PathModel::Straight);
        assert_eq!(out.len(), 1);
        assert!(out[0].collision());
        assert_relative_eq!(out[0].path.min_distance, 0.15, epsilon = 1e-12);
    }

    /// A rigid robot passing the target 0.18 m to the side (its path stays
    /// on the line through its position and its goal) collides at the
    /// contact distance r + r_N + margin = 0.2 m, and would not at a smaller one.
    #[test]
    fn rigid_target_contact_is_the_radii_plus_the_margin() {
        let qn = Vector3::new(3.0, -2.0, 1.0);
        let offsets = [Vector3::new(1.0, 0.18, 0.0)];
        let robots = [qn + Vector3::new(-1.0, 0.18, 0.0)];
        let zeros = [Vector3::zeros()];
        let mut out = Vec::new();
        predict_all(
            &rigid_input(&robots, Some(qn), &offsets, &[1.0], &zeros, None, 0.0),
            &mut out,
        );
        assert_eq!(out.len(), 1);
        assert!(out[0].collision());
        assert_relative_eq!(out[0].path.min_distance, 0.18, epsilon = 1e-9);
    }
}
