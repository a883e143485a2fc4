//! The literature baseline: decentralised control-barrier-function safety
//! filter on velocity commands (Wang, Ames & Egerstedt, "Safety barrier
//! certificates for collisions-free multirobot systems", IEEE T-RO 2017),
//! in its single-integrator form.
//!
//! For each pair the barrier is h_ij = ‖q_ij‖² − D², D = r_i + r_j + margin,
//! and safety requires ḣ_ij = 2 q_ijᵀ(u_i − u_j) ≥ −γ h_ij. As in Wang et al.
//! the pairwise constraint is split between the two robots, each taking
//! half. We write every constraint for the velocity relative to the
//! target, w_i = u_i − v_N (v_N: the target's broadcast velocity, 0 for a
//! static target): h depends only on relative positions, so a velocity
//! common to all agents cannot change it, and the halves still add up to
//! ḣ_ij = 2 q_ijᵀ(w_i − w_j) ≥ −γ h_ij. Each robot: −2 q_ijᵀ w_i ≤ γ h_ij / 2
//! per robot j, and (the target is not controlled, so the robot takes it
//! all) −2 q_iNᵀ w_i ≤ γ h_iN. Written on u instead, the split would make
//! robots that translate with a moving target brake for one another. We use
//! the linear class-K function α(h) = γ h (Wang et al. allow any extended
//! class-K function).
//!
//! **Downwash-aware variant** (`downwash_ellipsoid: (a, c)`): robot pairs
//! use the tall-ellipsoid metric of downwash-aware planners (Hönig et al.
//! 2018; Crazyswarm's a = 0.125, c = 0.375 m), h_ij = q_ijᵀ E q_ij − 1 with
//! E = diag(1, 1, (a/c)²)/a² (margin added to a and c), so
//! ḣ_ij = 2 (E q_ij)ᵀ(u_i − u_j) and each robot's half-constraint is
//! −2 (E q_ij)ᵀ w_i ≤ γ h_ij / 2. Robot–target stays spherical (the target
//! makes no wake).
//!
//! Each robot then solves its own QP, min ‖w − ŵ‖² s.t. a_kᵀ w ≤ b_k: the
//! Euclidean projection of the nominal command û onto a polyhedron in R³.
//! **Why no QP crate:** with three unknowns the optimum is the projection of
//! û onto the affine set of at most three linearly independent active
//! constraints (KKT); enumerating every such subset and keeping the feasible
//! candidate nearest to û is exact, allocation-free, deterministic to the
//! bit and has no solver tolerances. For m constraints it costs O(m⁴) dot
//! products — about 10⁴ for a 12-robot formation, microseconds. When all
//! h ≥ 0, w = 0 is feasible, so a solution exists; robots already
//! overlapping may make it infeasible, and then we return the candidate
//! with the smallest worst violation, counted as `infeasible` in the stats
//! (above 24 constraints after pruning — swarms — the smallest worst
//! violation over the cutting planes' working set, which may violate a
//! constraint outside it more; see [`project`]).

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// CBF settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CbfParams {
    /// γ (1/s) of α(h) = γ h: how fast the barrier may shrink.
    pub gamma: f64,
    /// Extra clearance (m) added to every safety distance.
    pub margin: f64,
    /// (a, c) of the robot–robot tall-ellipsoid metric (m); `None`: spheres.
    pub ellipsoid: Option<(f64, f64)>,
    /// Which barrier: on the velocity command (first order, [`filter`]) or
    /// through the vehicle's velocity loop ([`filter_second_order`]).
    pub order: CbfOrder,
}

/// `Cbf(order: …)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CbfOrder {
    /// The command is taken for the velocity (Wang et al.'s form), for every
    /// dynamics. The default: as safe as `Auto` in the measured suites and
    /// far faster to converge (docs/beyond-integrators.md §5).
    #[default]
    First,
    /// The dynamics' own order: first for the integrator, second (through
    /// the velocity loop, [`filter_second_order`]) for rigid robots.
    Auto,
}

impl Default for CbfParams {
    fn default() -> Self {
        Self {
            gamma: crate::config::defaults::CBF_GAMMA,
            margin: crate::config::defaults::CBF_MARGIN,
            ellipsoid: None,
            order: CbfOrder::First,
        }
    }
}

/// What the filter did in one call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FilterStats {
    /// Robots whose command was changed.
    pub modified: usize,
    /// Robots whose QP had no feasible point.
    pub infeasible: usize,
}

/// Filters every robot's command in place. Positions and velocities in any
/// common frame.
#[allow(clippy::too_many_arguments)]
pub fn filter(
    params: &CbfParams,
    robots: &[Vector3<f64>],
    target: Option<Vector3<f64>>,
    target_velocity: Option<Vector3<f64>>,
    robot_radius: f64,
    target_radius: f64,
    cmds: &mut [Vector3<f64>],
    scratch: &mut Vec<(Vector3<f64>, f64)>,
) -> FilterStats {
    let mut stats = FilterStats::default();
    let d_rr = 2.0 * robot_radius + params.margin;
    let d_rt = robot_radius + target_radius + params.margin;
    let vn = target.and(target_velocity).unwrap_or_default();
    let (metric, offset) = pair_metric(params, d_rr);
    let robot_pair = |i: usize, j: usize| {
        let q = robots[i] - robots[j];
        let eq = metric.component_mul(&q);
        let h = q.dot(&eq) - offset;
        (-2.0 * eq, 0.5 * params.gamma * h)
    };
    let with_target = |i: usize, scratch: &mut Vec<(Vector3<f64>, f64)>| {
        if let Some(qn) = target {
            let q = robots[i] - qn;
            let h = q.norm_squared() - d_rt * d_rt;
            scratch.push((-2.0 * q, params.gamma * h));
        }
    };
    let cull = Cull::new(params, metric, offset, robots);
    let mut near = Vec::new();
    let mut work = ActiveSet::default();
    for (i, cmd) in cmds.iter_mut().enumerate().take(robots.len()) {
        let u_hat = *cmd - vn;
        let fast = cull.as_ref().and_then(|c| {
            let gather = |radius: f64, cons: &mut Vec<(Vector3<f64>, f64)>, keys: &mut Vec<usize>| {
                c.index.within(robots, i, radius, &mut near);
                cons.clear();
                cons.extend(near.iter().map(|&j| robot_pair(i, j)));
                keys.clear();
                keys.extend(near.iter().copied());
                if target.is_some() {
                    with_target(i, cons);
                    keys.push(usize::MAX);
                }
                near.len() + 1 < robots.len()
            };
            work.solve(c, &u_hat, gather)
        });
        #[cfg(test)]
        if fast.is_some() {
            tests::ACTIVE.with(|c| c.set(c.get() + 1));
        }
        let culled = fast.or_else(|| {
            let c = cull.as_ref()?;
            c.levels(&u_hat).find_map(|(radius, far)| {
                // A radius whose slab holds most of the swarm saves nothing:
                // the full set is solved instead.
                if c.index.slab_len(robots[i].x, radius) * 2 > robots.len() {
                    return None;
                }
                c.index.within(robots, i, radius, &mut near);
                scratch.clear();
                scratch.extend(near.iter().map(|&j| robot_pair(i, j)));
                with_target(i, scratch);
                let far = far.filter(|_| near.len() + 1 < robots.len());
                let result = solve_with(&u_hat, scratch, far, enumerate);
                #[cfg(test)]
                if result.is_some() && far.is_some() {
                    tests::CULLED.with(|c| c.set(c.get() + 1));
                }
                result
            })
        });
        let result = culled.unwrap_or_else(|| {
            scratch.clear();
            scratch.extend((0..robots.len()).filter(|&j| j != i).map(|j| robot_pair(i, j)));
            with_target(i, scratch);
            project(&u_hat, scratch)
        });
        settle(cmd, vn, result, &mut stats);
    }
    stats
}

/// The filter for robots whose velocity follows the command through a
/// first-order loop, v̇ = K_v (u − v) (the rigid model of docs/theory.md §3
/// without its attitude lag): h has relative degree 2 in u, so the barrier
/// is the exponential CBF ψ = ḣ + γ h ≥ 0 with ψ̇ + γ ψ ≥ 0, i.e.
/// ḧ + 2γ ḣ + γ² h ≥ 0, where ḧ = 2‖v_ij‖² + 2 q_ijᵀ(a_i − a_j) and
/// a_i = K_v (u_i − v_i) (the target's acceleration taken as 0). Linear in
/// u; written, as in [`filter`], for w = u − v_N and split in half between
/// the two robots of a pair (the robot takes a target constraint whole):
///   −2K_v q_ijᵀ w_i ≤ ½ S_ij,   S_ij = 2‖v_ij‖² + 2γ ḣ_ij + γ² h_ij − 2K_v q_ijᵀ v_ij,
///   −2K_v q_iNᵀ w_i ≤ S_iN + 2K_v q_iNᵀ v_N,  S_iN the same with v_iN and
///   −2K_v q_iNᵀ v_i in place of the last term.
/// Robots moving with the target at its velocity (w = 0, v = v_N) are left
/// alone. With `ellipsoid`, robot pairs use the tall-ellipsoid metric as in
/// [`filter`]. Neglected: the attitude lag, tilt and rotor limits.
#[allow(clippy::too_many_arguments)]
pub fn filter_second_order(
    params: &CbfParams,
    velocity_gain: f64,
    robots: &[Vector3<f64>],
    velocities: &[Vector3<f64>],
    target: Option<Vector3<f64>>,
    target_velocity: Option<Vector3<f64>>,
    robot_radius: f64,
    target_radius: f64,
    cmds: &mut [Vector3<f64>],
    scratch: &mut Vec<(Vector3<f64>, f64)>,
) -> FilterStats {
    let mut stats = FilterStats::default();
    let (g, kv) = (params.gamma, velocity_gain);
    let d_rr = 2.0 * robot_radius + params.margin;
    let d_rt = robot_radius + target_radius + params.margin;
    let vn = target.and(target_velocity).unwrap_or_default();
    let vel = |i: usize| velocities.get(i).copied().unwrap_or_default();
    // Robot pairs: h = qᵀEq − c, so ḣ = 2 qᵀEv and ḧ = 2 vᵀEv + 2 qᵀE(a_i − a_j).
    let (metric, offset) = pair_metric(params, d_rr);
    for i in 0..robots.len() {
        scratch.clear();
        for (j, qj) in robots.iter().enumerate() {
            if j != i {
                let q = robots[i] - qj;
                let eq = metric.component_mul(&q);
                let v = vel(i) - vel(j);
                let h = q.dot(&eq) - offset;
                let hd = 2.0 * eq.dot(&v);
                let slack = 2.0 * v.dot(&metric.component_mul(&v)) + 2.0 * g * hd + g * g * h - 2.0 * kv * eq.dot(&v);
                scratch.push((-2.0 * kv * eq, 0.5 * slack));
            }
        }
        if let Some(qn) = target {
            let q = robots[i] - qn;
            let v = vel(i) - vn;
            let h = q.norm_squared() - d_rt * d_rt;
            let hd = 2.0 * q.dot(&v);
            let slack = 2.0 * v.norm_squared() + 2.0 * g * hd + g * g * h - 2.0 * kv * q.dot(&vel(i));
            scratch.push((-2.0 * kv * q, slack + 2.0 * kv * q.dot(&vn)));
        }
        apply(&mut cmds[i], vn, scratch, &mut stats);
    }
    stats
}

/// The robot–robot barrier h = qᵀEq − c as (diag E, c): spheres E = I,
/// c = D²; the tall-ellipsoid metric E = diag(1/a², 1/a², 1/c²), c = 1
/// (margin added to a and c).
fn pair_metric(params: &CbfParams, d_rr: f64) -> (Vector3<f64>, f64) {
    match params.ellipsoid {
        None => (Vector3::repeat(1.0), d_rr * d_rr),
        Some((a, c)) => {
            let (a, c) = (a + params.margin, c + params.margin);
            (Vector3::new(1.0 / (a * a), 1.0 / (a * a), 1.0 / (c * c)), 1.0)
        }
    }
}

/// One robot's QP on w = u − v_N: its command becomes the projection, and
/// the stats count a change or an infeasible QP.
fn apply(cmd: &mut Vector3<f64>, vn: Vector3<f64>, constraints: &[(Vector3<f64>, f64)], stats: &mut FilterStats) {
    let result = project(&(*cmd - vn), constraints);
    settle(cmd, vn, result, stats);
}

/// The command becomes v_N + w for the projection (w, feasible) of its
/// QP; the stats count a change or an infeasible QP.
fn settle(cmd: &mut Vector3<f64>, vn: Vector3<f64>, (w, feasible): (Vector3<f64>, bool), stats: &mut FilterStats) {
    let u = w + vn;
    if u != *cmd {
        stats.modified += 1;
    }
    if !feasible {
        stats.infeasible += 1;
    }
    *cmd = u;
}

/// Robots from which [`filter`] tries the spatial pre-cull first (below,
/// a robot's full constraint set is cheap).
const CULL_FROM: usize = 32;

/// The spatial pre-cull of the first-order filter (docs/avoidance.md,
/// "Which robots can constrain a CBF robot"). Robot j at distance d from
/// robot i gives a plane whose distance from the origin is
/// r_j = γh/(4‖Eq‖) ≥ r(d) = γ(m₋d² − c)/(4m₊d), increasing in d; so for
/// every w, its signed distance is s_j(w) ≤ ‖w‖ − r(d). Robots beyond a
/// radius R therefore all satisfy s(w) ≤ ‖w‖ − r(R) (`solve_with`'s far
/// bound), and [`solve_with`] runs the solver on the robots within R with
/// that bound as a certificate: the same steps and result as with every
/// robot, or `None`.
struct Cull {
    index: crate::geometry::XSorted,
    gamma: f64,
    /// min and max of diag E, and c, of h = qᵀEq − c.
    m_lo: f64,
    m_hi: f64,
    c: f64,
}

impl Cull {
    /// `None` where the bound does not apply (few robots, a non-positive or
    /// non-finite γ or metric, non-finite positions): every robot then
    /// takes the full set.
    fn new(params: &CbfParams, metric: Vector3<f64>, offset: f64, robots: &[Vector3<f64>]) -> Option<Self> {
        let (m_lo, m_hi) = (metric.min(), metric.max());
        let ok = robots.len() >= CULL_FROM
            && params.gamma > 0.0
            && params.gamma.is_finite()
            && m_lo > 0.0
            && m_hi.is_finite()
            && offset > 0.0
            && offset.is_finite()
            && robots.iter().all(|p| p.iter().all(|x| x.is_finite()));
        ok.then(|| Self {
            index: crate::geometry::XSorted::new(robots),
            gamma: params.gamma,
            m_lo,
            m_hi,
            c: offset,
        })
    }

    /// r(R), the least distance from the origin of a plane of a robot at
    /// distance ≥ R, lowered by relative margins for the rounding of the
    /// distances and of the constraints (valid for R ≥ 2√(c/m₋), where h ≥
    /// ¾ m₋d² keeps h's rounding relative).
    fn reach(&self, radius: f64) -> f64 {
        let r = radius * (1.0 - 1e-9);
        self.gamma * (self.m_lo * r * r - self.c) / (4.0 * self.m_hi * r) * (1.0 - 1e-9)
    }

    /// The (radius, far bound) to try in turn for û: the radius beyond
    /// which every plane is at least a quarter, a half and all of ‖û‖ from
    /// the origin (the last always bounds every far robot below violation
    /// in the ball ‖w‖ ≤ ‖û‖ that holds every iterate). Never below 2√(c/m₋):
    /// overlapping robots (h < 0) are always near.
    fn levels(&self, u_hat: &Vector3<f64>) -> impl Iterator<Item = (f64, Option<f64>)> + '_ {
        let speed = u_hat.norm();
        [0.25, 0.5, 1.0 + 1e-6]
            .into_iter()
            .filter(move |_| speed.is_finite())
            .map(move |fraction| {
                let radius = self.radius(fraction * speed);
                (radius, Some(self.reach(radius)))
            })
    }

    /// The radius R beyond which every robot's plane is at least `r` from
    /// the origin (r(R) = r before [`Cull::reach`]'s margins), never below
    /// 2√(c/m₋).
    fn radius(&self, r: f64) -> f64 {
        // r(R) = r: γm₋R² − 4m₊rR − γc = 0.
        let (g, lo, hi) = (self.gamma, self.m_lo, self.m_hi);
        ((2.0 * hi * r + (4.0 * hi * hi * r * r + g * g * lo * self.c).sqrt()) / (g * lo))
            .max(2.0 * (self.c / lo).sqrt())
    }
}

/// Rounds (constraints added) the active-set path may take before it
/// leaves the QP to the cutting planes.
const ACTIVE_ROUNDS: usize = 64;

/// The fraction of ‖û‖ the active-set path's first cull level puts r(R) at.
const ACTIVE_FIRST_LEVEL: f64 = 0.125;

/// The active-set path of the first-order filter for swarms
/// (docs/avoidance.md, "The active-set path"): the exact projection from a
/// working set of at most WORKING_SET constraints on the robots within a
/// cull radius R that grows until the result is certified. Each round
/// enumerates the working set, finds the constraint of the near set its
/// optimum violates most, and keeps only the working-set constraints that
/// are (nearly) tight there plus that one: the projection onto a relaxation
/// that excludes the previous optimum, so its distance from û grows strictly
/// and no working set repeats. It ends at an optimum that violates no near
/// constraint beyond the solver's tolerance; if its norm is below r(R) no
/// far constraint is violated either (s(w) ≤ ‖w‖ − r(R)), so it is the full
/// QP's projection: the enumeration's choice on a working set whose optimum
/// meets every constraint, as the cutting planes return. Otherwise R grows
/// (r(R) at least 1.25‖w‖ and twice the last) with the working set kept.
#[derive(Default)]
struct ActiveSet {
    /// The near constraints and their keys (robot index, the target last).
    cons: Vec<(Vector3<f64>, f64)>,
    keys: Vec<usize>,
    /// The working set, by key.
    set: Vec<(usize, (Vector3<f64>, f64))>,
    values: Vec<(Vector3<f64>, f64)>,
}

impl ActiveSet {
    /// The projection of `u_hat` certified against every robot, or `None`
    /// (some b < 0, an infeasible working set, more than WORKING_SET tight
    /// constraints or ACTIVE_ROUNDS rounds): the caller then takes the
    /// cutting planes. `gather(R, cons, keys)` fills the constraints of the
    /// robots within R (ascending index, the target's last, with their
    /// keys) and says whether some robot was left out.
    fn solve(
        &mut self,
        cull: &Cull,
        u_hat: &Vector3<f64>,
        mut gather: impl FnMut(f64, &mut Vec<(Vector3<f64>, f64)>, &mut Vec<usize>) -> bool,
    ) -> Option<(Vector3<f64>, bool)> {
        let speed = u_hat.norm();
        if !speed.is_finite() {
            return None;
        }
        let top = speed * (1.0 + 1e-6);
        let mut level = (ACTIVE_FIRST_LEVEL * speed).min(top);
        let mut rounds = 0;
        self.set.clear();
        loop {
            let radius = cull.radius(level);
            let partial = gather(radius, &mut self.cons, &mut self.keys);
            if !self.cons.iter().all(|c| c.1 >= 0.0) {
                return None;
            }
            let u = loop {
                let (u, ok) = if self.set.is_empty() {
                    (*u_hat, true)
                } else {
                    self.values.clear();
                    self.values.extend(self.set.iter().map(|s| s.1));
                    enumerate(u_hat, &self.values)
                };
                if !ok {
                    return None;
                }
                let tol = tolerance(&u, u_hat);
                let mut worst: Option<(f64, usize)> = None;
                for (k, c) in self.cons.iter().enumerate() {
                    if exceeds(c, &u, tol) {
                        let s = signed_distance(c, &u);
                        if worst.is_none_or(|(w, _)| s > w) {
                            worst = Some((s, k));
                        }
                    }
                }
                let Some((_, k)) = worst else { break u };
                rounds += 1;
                if rounds > ACTIVE_ROUNDS {
                    return None;
                }
                let keep = -1e-6 * (1.0 + u.norm() + u_hat.norm());
                self.set.retain(|(_, c)| signed_distance(c, &u) >= keep);
                let key = self.keys[k];
                let at = self.set.partition_point(|s| s.0 < key);
                if self.set.get(at).is_some_and(|s| s.0 == key) || self.set.len() >= WORKING_SET {
                    return None;
                }
                self.set.insert(at, (key, self.cons[k]));
            };
            if !partial || u.norm() < cull.reach(radius) * (1.0 - 1e-9) {
                return Some((u, true));
            }
            if level >= top {
                return None;
            }
            level = (2.0 * level).max(1.25 * u.norm()).min(top);
        }
    }
}

/// Tolerance on constraint satisfaction, relative to the constraint's scale.
const FEAS_TOL: f64 = 1e-9;

/// Signed distance of `u` from the plane aᵀu = b, positive on the violated
/// side. A zero normal has no plane: it gives −b·1e300, huge and of the
/// right sign for b ≠ 0 (a b < 0 no command meets counts as violated
/// everywhere).
fn signed_distance((a, b): &(Vector3<f64>, f64), u: &Vector3<f64>) -> f64 {
    (a.dot(u) - b) / a.norm().max(1e-300)
}

/// Whether `u` violates constraint `c` by more than `tol` (signed
/// distance > tol). Decided without the square root and the division when
/// aᵀu − b ≤ 0: the signed distance is then ≤ 0 < tol (a NaN numerator is
/// not a violation, as `worst_violation`'s max ignores NaN). The same answer
/// as `signed_distance(c, u) > tol` for every input.
#[inline]
fn exceeds(c: &(Vector3<f64>, f64), u: &Vector3<f64>, tol: f64) -> bool {
    let num = c.0.dot(u) - c.1;
    num > 0.0 && signed_distance(c, u) > tol
}

/// Whether `u` violates the constraints beyond `tol`, i.e.
/// `!(worst_violation(cons, u) <= tol)` (so also for a NaN `tol`), without
/// computing the maximum.
fn violated(cons: &[(Vector3<f64>, f64)], u: &Vector3<f64>, tol: f64) -> bool {
    tol.is_nan() || cons.iter().any(|c| exceeds(c, u, tol))
}

/// Largest signed distance of `u` over the constraints (−∞ for none).
fn worst_violation(cons: &[(Vector3<f64>, f64)], u: &Vector3<f64>) -> f64 {
    cons.iter()
        .map(|c| signed_distance(c, u))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// How far a candidate `u` of the projection of `u_hat` may sit on a
/// violated side and still count as feasible: FEAS_TOL relative to the
/// velocities' scale, so that rounding never makes a QP infeasible.
fn tolerance(u: &Vector3<f64>, u_hat: &Vector3<f64>) -> f64 {
    FEAS_TOL * (1.0 + u.norm() + u_hat.norm())
}

/// Euclidean projection of `u_hat` onto {u : aᵀu ≤ b for all (a, b)}.
/// Returns the point and whether it is feasible (see the module docs).
///
/// The active-set enumeration is O(m³) candidates, so constraints that
/// cannot be active are dropped first (`possibly_active`), and more than
/// WORKING_SET constraints are solved by cutting planes. Neither changes
/// the result: they keep large swarms, where most neighbours are far away,
/// cheap. The violation tests skip the signed distance's square root and
/// division wherever its sign decides (`exceeds`; issue 30): the same
/// result to the bit as before (test `project_is_the_previous_solver_to_the_bit`).
pub fn project(u_hat: &Vector3<f64>, all: &[(Vector3<f64>, f64)]) -> (Vector3<f64>, bool) {
    solve_with(u_hat, all, None, enumerate).expect("without a far set every step is decided")
}

/// An exact enumeration of a QP's candidates (the solver's, or the
/// previous one in the tests).
type Enumeration = fn(&Vector3<f64>, &[(Vector3<f64>, f64)]) -> (Vector3<f64>, bool);

/// [`project`]'s steps on `near` (the enumeration passed in), for a QP
/// whose other constraints are not given but each satisfy, for every w,
/// s(w) ≤ ‖w‖ − `far` (the far bound of [`Cull`]). Every step that those
/// constraints could change is certified by the bound — û and each iterate
/// u with ‖u‖ below `far` violate none of them, and the initial working set
/// is the same when its WORKING_SET signed distances at û exceed
/// ‖û‖ − `far` — so the result is the full problem's to the bit, or `None`
/// where a step would need them (an uncertified step; more than
/// WORKING_SET or EXACT_FALLBACK constraints unknown; some b < 0). With
/// `far: None`, `near` is every constraint and the result is always given.
fn solve_with(
    u_hat: &Vector3<f64>,
    near: &[(Vector3<f64>, f64)],
    far: Option<f64>,
    enumerate: Enumeration,
) -> Option<(Vector3<f64>, bool)> {
    let quiet = |w: &Vector3<f64>| far.is_none_or(|r| w.norm() < r * (1.0 - 1e-9));
    if near.is_empty() || !violated(near, u_hat, tolerance(u_hat, u_hat)) {
        return quiet(u_hat).then_some((*u_hat, true));
    }
    let pruned = possibly_active(u_hat, near);
    if pruned.is_none() && far.is_some() {
        return None;
    }
    let cons = pruned.as_deref().unwrap_or(near);
    if cons.len() <= WORKING_SET {
        return far.is_none().then(|| enumerate(u_hat, cons));
    }
    // Cutting planes: solve on the most violated constraints, add any the
    // result violates, repeat. The subset's region contains the full one,
    // so a subset optimum that satisfies every constraint is the projection.
    // The WORKING_SET most violated (ties to the lower index): a selection
    // on precomputed distances, O(m), the same set a full sort would take
    // (the comparison is a total order, so the partition's first
    // WORKING_SET are exactly the WORKING_SET smallest).
    let mut by_violation: Vec<(f64, usize)> = cons.iter().map(|c| signed_distance(c, u_hat)).zip(0..).collect();
    by_violation.select_nth_unstable_by(WORKING_SET, |x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    if let Some(r) = far {
        // A far constraint's signed distance at û is at most ‖û‖ − r.
        let above = u_hat.norm() - r * (1.0 - 1e-9) + 1e-9 * (u_hat.norm() + r);
        if !by_violation[..WORKING_SET].iter().all(|&(s, _)| s > above) {
            return None;
        }
    }
    let mut chosen: Vec<usize> = by_violation[..WORKING_SET].iter().map(|&(_, k)| k).collect();
    let mut subset = Vec::with_capacity(3 * WORKING_SET);
    loop {
        chosen.sort_unstable();
        subset.clear();
        subset.extend(chosen.iter().map(|&k| cons[k]));
        let (u, ok) = enumerate(u_hat, &subset);
        let tol = tolerance(&u, u_hat);
        let violated: Vec<usize> = (0..cons.len()).filter(|&k| exceeds(&cons[k], &u, tol)).collect();
        if !quiet(&u) {
            return None;
        }
        if ok && violated.is_empty() {
            return Some((u, true));
        }
        if chosen.len() + violated.len() <= 3 * WORKING_SET && ok {
            chosen.extend(violated);
            continue;
        }
        if cons.len() <= EXACT_FALLBACK {
            return far.is_none().then(|| enumerate(u_hat, cons));
        }
        // A swarm's robot can keep hundreds of constraints, where the exact
        // O(m⁴) enumeration would take minutes per step. An infeasible
        // working set makes the whole set infeasible: return its
        // least-violating candidate. Otherwise add the few constraints the
        // working set's optimum violates most; each round adds at least one
        // new constraint, so this ends, with the exact projection. There is
        // no cap: in the worst case the set grows to all m (O(m⁵) in all);
        // the 512- and 4096-drone CBF runs of docs/performance.md finish (rounds were
        // not counted).
        if !ok {
            return Some((u, false));
        }
        let mut worst = violated;
        worst.sort_by(|&x, &y| signed_distance(&cons[y], &u).total_cmp(&signed_distance(&cons[x], &u)));
        chosen.extend(worst.into_iter().take(GROWTH));
    }
}

/// The constraints that can be active at the projection of `u_hat`, or
/// `None` when no bound is known. When every b ≥ 0 the origin is
/// feasible, so the projection lies within ρ = ‖û‖ of û, and a constraint
/// whose plane is farther than ρ from û (on its feasible side) holds
/// strictly in that whole ball: it is dropped. ρ carries a relative 1e-9
/// and the feasibility tolerance as margins for rounding. With some b < 0
/// the origin may be infeasible and no ball is known: nothing is dropped.
///
/// The signed distance s = (aᵀû − b)/‖a‖ is only computed where its test
/// s ≥ −ρ is close: aᵀû − b ≥ 0 keeps, and (aᵀû − b)² > ρ²‖a‖² (1 + 1e-6)
/// with aᵀû − b < 0 drops (the float s is then below −ρ by far more than its
/// rounding), both without a square root or a division.
fn possibly_active(u_hat: &Vector3<f64>, all: &[(Vector3<f64>, f64)]) -> Option<Vec<(Vector3<f64>, f64)>> {
    if !all.iter().all(|(_, b)| *b >= 0.0) {
        return None;
    }
    let rho = u_hat.norm() * (1.0 + 1e-9) + tolerance(u_hat, u_hat);
    let rho2 = rho * rho * (1.0 + 1e-6);
    Some(
        all.iter()
            .copied()
            .filter(|c| {
                let num = c.0.dot(u_hat) - c.1;
                let aa = c.0.norm_squared();
                if aa.is_finite() && num.is_finite() && rho2.is_finite() {
                    if num >= 0.0 {
                        return true;
                    }
                    let nn = num * num;
                    if aa > 1e-100 && nn > 1e-100 && rho2 > 1e-100 && nn > rho2 * aa {
                        return false;
                    }
                }
                signed_distance(c, u_hat) >= -rho
            })
            .collect(),
    )
}

/// Constraints the exact enumeration still takes when the cutting planes
/// give up (O(m⁴): ≈ 5·10⁴ candidate checks at 24).
const EXACT_FALLBACK: usize = 3 * WORKING_SET;

/// Constraints a large problem's working set gains per round.
const GROWTH: usize = 3;

/// Constraints the cutting-plane loop starts from.
const WORKING_SET: usize = 8;

/// Constraint (a, b)'s candidate: û projected onto its plane (none for a
/// zero normal; `aa` = ‖a‖²).
#[inline]
fn single(u_hat: &Vector3<f64>, (a, b): &(Vector3<f64>, f64), aa: f64) -> Option<Vector3<f64>> {
    (aa > 0.0).then(|| u_hat - a * ((a.dot(u_hat) - b) / aa))
}

/// The candidate of two constraints: û projected onto their planes' line,
/// u = û − λ₁a − λ₂c with aᵀu = b, cᵀu = d (none when nearly parallel).
#[inline]
fn pair(
    u_hat: &Vector3<f64>,
    (a, b): &(Vector3<f64>, f64),
    aa: f64,
    (c, d): &(Vector3<f64>, f64),
) -> Option<Vector3<f64>> {
    let g = Matrix2::new(aa, a.dot(c), a.dot(c), c.norm_squared());
    let gi = g
        .try_inverse()
        .filter(|_| g.determinant().abs() > 1e-12 * aa * g[(1, 1)])?;
    let l = gi * Vector2::new(a.dot(u_hat) - b, c.dot(u_hat) - d);
    Some(u_hat - a * l.x - c * l.y)
}

/// The three planes' matrix and its determinant; they meet in one point
/// when |det| > 1e-12 ‖a‖‖c‖‖e‖ (`scale`).
#[inline]
fn triple_matrix(a: &Vector3<f64>, c: &Vector3<f64>, e: &Vector3<f64>) -> (Matrix3<f64>, f64) {
    let n = Matrix3::from_rows(&[a.transpose(), c.transpose(), e.transpose()]);
    (n, n.determinant())
}

/// Every candidate of the active-set enumeration, in order: constraint i's
/// plane, then i with each later j, then each triple i < j < k.
fn candidates(u_hat: &Vector3<f64>, cons: &[(Vector3<f64>, f64)], mut consider: impl FnMut(Vector3<f64>)) {
    let m = cons.len();
    for i in 0..m {
        let aa = cons[i].0.norm_squared();
        if let Some(u) = single(u_hat, &cons[i], aa) {
            consider(u);
        }
        for j in i + 1..m {
            if let Some(u) = pair(u_hat, &cons[i], aa, &cons[j]) {
                consider(u);
            }
            for k in j + 1..m {
                let (n, det) = triple_matrix(&cons[i].0, &cons[j].0, &cons[k].0);
                let scale = cons[i].0.norm() * cons[j].0.norm() * cons[k].0.norm();
                if det.abs() > 1e-12 * scale {
                    if let Some(ni) = n.try_inverse() {
                        consider(ni * Vector3::new(cons[i].1, cons[j].1, cons[k].1));
                    }
                }
            }
        }
    }
}

/// Exact projection by enumerating every active set of ≤ 3 constraints:
/// the nearest feasible candidate, or when none is feasible the one with
/// the least worst violation (ties: the first considered — constraint i's
/// plane, then i with each later j, then each triple i < j < k).
///
/// Two passes (issue 30): the first looks only for the nearest feasible
/// candidate, testing feasibility only for a candidate nearer than the best
/// so far and stopping at its first violated constraint ([`exceeds`]);
/// only when no candidate is feasible does a second pass rank them all by
/// their worst violation. Either pass picks what the single pass that
/// computed every worst violation picked.
fn enumerate(u_hat: &Vector3<f64>, cons: &[(Vector3<f64>, f64)]) -> (Vector3<f64>, bool) {
    #[cfg(test)]
    tests::ENUMERATED.with(|sizes| sizes.borrow_mut().push(cons.len()));
    let mut best: Option<(f64, Vector3<f64>)> = None;
    candidates(u_hat, cons, |u| {
        let d = (u - u_hat).norm_squared();
        if best.is_none_or(|(bd, _)| d < bd) && !violated(cons, &u, tolerance(&u, u_hat)) {
            best = Some((d, u));
        }
    });
    if let Some((_, u)) = best {
        return (u, true);
    }
    let mut least_bad: Option<(f64, Vector3<f64>)> = None;
    candidates(u_hat, cons, |u| {
        let v = worst_violation(cons, &u);
        // Not `v > tol`: a NaN tolerance counts as violated, as before.
        let feasible = v <= tolerance(&u, u_hat);
        if !feasible && least_bad.is_none_or(|(bv, _)| v < bv) {
            least_bad = Some((v, u));
        }
    });
    match least_bad {
        Some((_, u)) => (u, false),
        None => (*u_hat, false),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::cell::RefCell;

    thread_local! {
        /// The size of every `enumerate` call on this thread, in order: how
        /// the tests see which path `project` took.
        pub(super) static ENUMERATED: RefCell<Vec<usize>> = const { RefCell::new(Vec::new()) };
        /// Robot-QPs `filter` decided from a strict subset of the robots.
        pub(super) static CULLED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
        /// Robot-QPs `filter` decided by the active-set path.
        pub(super) static ACTIVE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    /// The enumeration as it was before issue 30 (commit d57bbe0), verbatim:
    /// the bit-for-bit reference of the faster one.
    pub(super) mod reference {
        // The unchanged helpers are the solver's own (not copied here).
        use super::super::{tolerance, worst_violation};
        use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

        /// The solver with the previous enumeration: the same cutting-plane
        /// steps (`solve_with`, shared, so the loop is not kept twice).
        pub fn project(u_hat: &Vector3<f64>, all: &[(Vector3<f64>, f64)]) -> (Vector3<f64>, bool) {
            super::super::solve_with(u_hat, all, None, enumerate).expect("no far set")
        }

        /// Exact projection by enumerating every active set of ≤ 3 constraints:
        /// the nearest feasible candidate, or when none is feasible the one with
        /// the least worst violation (ties: the first considered — constraint i's
        /// plane, then i with each later j, then each triple i < j < k).
        pub fn enumerate(u_hat: &Vector3<f64>, cons: &[(Vector3<f64>, f64)]) -> (Vector3<f64>, bool) {
            let mut best: Option<(f64, Vector3<f64>)> = None;
            let mut least_bad: Option<(f64, Vector3<f64>)> = None;
            let mut consider = |u: Vector3<f64>| {
                let v = worst_violation(cons, &u);
                if v <= tolerance(&u, u_hat) {
                    let d = (u - u_hat).norm_squared();
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, u));
                    }
                } else if least_bad.is_none_or(|(bv, _)| v < bv) {
                    least_bad = Some((v, u));
                }
            };
            let m = cons.len();
            for i in 0..m {
                let (a, b) = cons[i];
                let aa = a.norm_squared();
                if aa > 0.0 {
                    consider(u_hat - a * ((a.dot(u_hat) - b) / aa));
                }
                for j in i + 1..m {
                    let (c, d) = cons[j];
                    // u = û − λ₁a − λ₂c with aᵀu = b, cᵀu = d.
                    let g = Matrix2::new(aa, a.dot(&c), a.dot(&c), c.norm_squared());
                    if let Some(gi) = g
                        .try_inverse()
                        .filter(|_| g.determinant().abs() > 1e-12 * aa * g[(1, 1)])
                    {
                        let l = gi * Vector2::new(a.dot(u_hat) - b, c.dot(u_hat) - d);
                        consider(u_hat - a * l.x - c * l.y);
                    }
                    for &(e, f) in &cons[j + 1..] {
                        // Three independent planes meet in one point.
                        let n = Matrix3::from_rows(&[a.transpose(), c.transpose(), e.transpose()]);
                        let scale = a.norm() * c.norm() * e.norm();
                        if n.determinant().abs() > 1e-12 * scale {
                            if let Some(ni) = n.try_inverse() {
                                consider(ni * Vector3::new(b, d, f));
                            }
                        }
                    }
                }
            }
            match (best, least_bad) {
                (Some((_, u)), _) => (u, true),
                (None, Some((_, u))) => (u, false),
                (None, None) => (*u_hat, false),
            }
        }
    }

    /// The solver is the pre-issue-30 one (`reference`) to the bit, on 3,000
    /// seeded QPs: 1–60 constraints, b ≥ 0 and some b < 0 (no pruning ball;
    /// often infeasible), normals scaled over 1e-3…1e3, some constraints
    /// repeated. Mutations that this catches: the early feasibility exit
    /// testing aᵀu − b ≥ 0 instead of > 0 with ≥ tol, or the pruning's
    /// quick drop without its 1e-6 margin… any that changes a kept set or a
    /// chosen candidate.
    #[test]
    fn project_is_the_previous_solver_to_the_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        let (mut infeasible, mut big, mut moved) = (0, 0, 0);
        for case in 0..3000 {
            let m = rng.random_range(1..60);
            let negative = rng.random_bool(0.2);
            let u_hat = Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0));
            let mut cons: Vec<(Vector3<f64>, f64)> = (0..m)
                .map(|_| {
                    let scale = 10f64.powf(rng.random_range(-3.0..3.0));
                    let a = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * scale;
                    let lo = if negative { -0.3 } else { 0.0 };
                    (a, rng.random_range(lo..2.0) * scale)
                })
                .collect();
            if m > 3 && rng.random_bool(0.2) {
                cons[1] = cons[0];
            }
            let new = project(&u_hat, &cons);
            let old = reference::project(&u_hat, &cons);
            assert_eq!(new.0.map(f64::to_bits), old.0.map(f64::to_bits), "case {case}");
            assert_eq!(new.1, old.1, "case {case}");
            infeasible += usize::from(!new.1);
            big += usize::from(m > EXACT_FALLBACK);
            moved += usize::from(new.0 != u_hat);
        }
        assert!(
            infeasible > 50 && big > 500 && moved > 1000,
            "{infeasible} {big} {moved}"
        );
    }

    /// The filter as it was before the pre-cull: every robot's full
    /// constraint set, in index order, target last, then `project`.
    fn filter_full(
        params: &CbfParams,
        robots: &[Vector3<f64>],
        target: Option<Vector3<f64>>,
        target_velocity: Option<Vector3<f64>>,
        r: f64,
        rt: f64,
        cmds: &mut [Vector3<f64>],
    ) -> FilterStats {
        let mut stats = FilterStats::default();
        let d_rr = 2.0 * r + params.margin;
        let d_rt = r + rt + params.margin;
        let vn = target.and(target_velocity).unwrap_or_default();
        let (metric, offset) = pair_metric(params, d_rr);
        for i in 0..robots.len() {
            let mut cons = Vec::new();
            for (j, qj) in robots.iter().enumerate() {
                if j != i {
                    let q = robots[i] - qj;
                    let eq = metric.component_mul(&q);
                    cons.push((-2.0 * eq, 0.5 * params.gamma * (q.dot(&eq) - offset)));
                }
            }
            if let Some(qn) = target {
                let q = robots[i] - qn;
                cons.push((-2.0 * q, params.gamma * (q.norm_squared() - d_rt * d_rt)));
            }
            let result = reference::project(&(cmds[i] - vn), &cons);
            settle(&mut cmds[i], vn, result, &mut stats);
        }
        stats
    }

    /// A swarm's filter inputs: params, positions, target, its velocity, commands.
    type Swarm = (
        CbfParams,
        Vec<Vector3<f64>>,
        Option<Vector3<f64>>,
        Option<Vector3<f64>>,
        Vec<Vector3<f64>>,
    );

    /// Seeded swarms: 32–160 robots in boxes from 1 to 40 m, commands from
    /// mm/s to 20 m/s (some all alike, some zero), with and without a
    /// (moving) target, spheres and the tall ellipsoid, γ from 0.2 to 5,
    /// some robots overlapping (b < 0).
    fn random_swarm(rng: &mut ChaCha8Rng) -> Swarm {
        let n = rng.random_range(CULL_FROM..160);
        let half = 10f64.powf(rng.random_range(0.0..1.3));
        let mut robots: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::from_fn(|_, _| rng.random_range(-half..half)))
            .collect();
        if rng.random_bool(0.3) {
            robots[1] = robots[0] + Vector3::new(0.05, 0.0, 0.0);
        }
        let speed = 10f64.powf(rng.random_range(-3.0..1.3));
        let common = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * speed;
        let cmds: Vec<Vector3<f64>> = (0..n)
            .map(|k| match k % 7 {
                0 if rng.random_bool(0.5) => Vector3::zeros(),
                1 => common,
                _ => Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * speed,
            })
            .collect();
        let target = rng
            .random_bool(0.7)
            .then(|| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)));
        let target_velocity = rng
            .random_bool(0.5)
            .then(|| Vector3::from_fn(|_, _| rng.random_range(-0.5..0.5)));
        let p = CbfParams {
            gamma: 10f64.powf(rng.random_range(-0.7..0.7)),
            margin: 0.05,
            ellipsoid: rng.random_bool(0.3).then_some((0.125, 0.375)),
            order: CbfOrder::First,
        };
        (p, robots, target, target_velocity, cmds)
    }

    /// The pre-cull and the active-set path change nothing measurable: on
    /// 300 seeded swarms (`random_swarm`) the filter's commands and stats
    /// are those of every robot solving its full set with the previous
    /// enumeration, to the bit — and most robot-QPs were decided by the
    /// active-set path from a strict subset of the robots (the rest, b < 0,
    /// by the certified cutting planes or the full set). Mutations that this
    /// catches: the far bound r(R) doubled in `Cull::reach` (far robots then
    /// count as unable to be violated when they are); the active-set path
    /// returning its near optimum without the ‖w‖ < r(R) certificate.
    #[test]
    fn the_culled_filter_is_the_full_filter_to_the_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(300);
        let (mut qps, mut culled) = (0, 0);
        for case in 0..300 {
            let (p, robots, target, tv, cmds) = random_swarm(&mut rng);
            let (mut fast, mut full) = (cmds.clone(), cmds.clone());
            CULLED.with(|c| c.set(0));
            ACTIVE.with(|c| c.set(0));
            let a = filter(&p, &robots, target, tv, 0.055, 0.05, &mut fast, &mut Vec::new());
            culled += CULLED.with(|c| c.get()) + ACTIVE.with(|c| c.get());
            let b = filter_full(&p, &robots, target, tv, 0.055, 0.05, &mut full);
            qps += robots.len();
            assert_eq!(a, b, "case {case}: stats");
            for (k, (x, y)) in fast.iter().zip(&full).enumerate() {
                assert_eq!(
                    x.map(f64::to_bits),
                    y.map(f64::to_bits),
                    "case {case}, robot {k}: {x} vs {y}"
                );
            }
        }
        assert!(
            culled * 2 > qps,
            "{culled} of {qps} robot-QPs decided by the pre-cull or the active-set path"
        );
    }

    /// The active-set path's commands satisfy the KKT conditions of every
    /// robot's full QP, checked independently of the solver: on 40 seeded
    /// swarms of 64–400 robots (no overlaps, commands up to 20 m/s, so that
    /// hundreds of constraints are violated at û), every constraint holds
    /// within 1e-8 (1 + ‖w‖ + ‖û‖) m/s, and û − w = Σ λ_k a_k with λ ≥ 0
    /// over the constraints tight at w (least squares on their normals,
    /// residual and negative λ within 1e-6 of the scale). Most robot-QPs
    /// go through the active-set path (counted), and most of those are
    /// projected (w ≠ û) onto one to three planes.
    #[test]
    fn the_active_set_path_meets_the_kkt_conditions_of_the_full_qp() {
        let mut rng = ChaCha8Rng::seed_from_u64(303);
        let (mut qps, mut active, mut projected) = (0, 0, 0);
        for case in 0..40 {
            let n = rng.random_range(64..400);
            let half = (n as f64).cbrt() * rng.random_range(0.5..2.0);
            let mut robots: Vec<Vector3<f64>> = Vec::new();
            while robots.len() < n {
                let p = Vector3::from_fn(|_, _| rng.random_range(-half..half));
                if robots.iter().all(|q| (p - q).norm() > 0.3) {
                    robots.push(p);
                }
            }
            let speed = 10f64.powf(rng.random_range(-1.0..1.3));
            let cmds: Vec<Vector3<f64>> = (0..n)
                .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * speed)
                .collect();
            let target = rng.random_bool(0.5).then(|| Vector3::new(0.0, 0.0, half + 1.0));
            let p = CbfParams {
                gamma: 10f64.powf(rng.random_range(-0.5..0.5)),
                margin: 0.05,
                ellipsoid: rng.random_bool(0.3).then_some((0.125, 0.375)),
                order: CbfOrder::First,
            };
            let mut out = cmds.clone();
            ACTIVE.with(|c| c.set(0));
            filter(&p, &robots, target, None, 0.055, 0.05, &mut out, &mut Vec::new());
            active += ACTIVE.with(|c| c.get());
            let (metric, offset) = pair_metric(&p, 2.0 * 0.055 + p.margin);
            let d_rt = 0.055 + 0.05 + p.margin;
            for i in 0..n {
                let (u_hat, w) = (cmds[i], out[i]);
                let mut cons: Vec<(Vector3<f64>, f64)> = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| {
                        let q = robots[i] - robots[j];
                        let eq = metric.component_mul(&q);
                        (-2.0 * eq, 0.5 * p.gamma * (q.dot(&eq) - offset))
                    })
                    .collect();
                if let Some(t) = target {
                    let q = robots[i] - t;
                    cons.push((-2.0 * q, p.gamma * (q.norm_squared() - d_rt * d_rt)));
                }
                let scale = 1.0 + w.norm() + u_hat.norm();
                let slack: Vec<f64> = cons.iter().map(|(a, b)| (a.dot(&w) - b) / a.norm()).collect();
                let worst = slack.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert!(worst <= 1e-8 * scale, "case {case}, robot {i}: violation {worst}");
                let tight: Vec<Vector3<f64>> = cons
                    .iter()
                    .zip(&slack)
                    .filter(|(_, s)| s.abs() <= 1e-7 * scale)
                    .map(|(c, _)| c.0)
                    .collect();
                let r = u_hat - w;
                if tight.is_empty() {
                    assert!(
                        r.norm() <= 1e-12 * scale,
                        "case {case}, robot {i}: moved with no tight constraint"
                    );
                    continue;
                }
                projected += usize::from(tight.len() <= 3);
                // Least squares for λ on the tight normals (normal equations).
                let a = nalgebra::DMatrix::from_fn(3, tight.len(), |row, col| tight[col][row]);
                let lambda = (a.transpose() * &a).pseudo_inverse(1e-14).expect("pseudo-inverse")
                    * a.transpose()
                    * nalgebra::DVector::from_column_slice(r.as_slice());
                let fit = &a * &lambda;
                let residual = (nalgebra::DVector::from_column_slice(r.as_slice()) - fit).norm();
                let norm_scale: f64 = tight.iter().map(|t| t.norm()).fold(0.0, f64::max);
                assert!(
                    residual <= 1e-6 * scale,
                    "case {case}, robot {i}: stationarity residual {residual}"
                );
                assert!(
                    lambda.iter().all(|&l| l * norm_scale >= -1e-6 * scale),
                    "case {case}, robot {i}: negative multiplier {lambda}"
                );
            }
            qps += n;
        }
        assert!(
            active * 10 > qps * 9,
            "{active} of {qps} robot-QPs by the active-set path"
        );
        assert!(projected * 2 > qps, "{projected} of {qps} projected");
    }

    /// The bound behind the pre-cull (docs/avoidance.md): a robot farther
    /// than R = (2‖ŵ‖ + √(4‖ŵ‖² + γ²D²))/γ from robot i (spheres) has a
    /// plane at least ‖ŵ‖ from the origin, so it can never be active at
    /// robot i's projection w*, which lies in the ball on [0, ŵ]: brute
    /// force on seeded swarms (every robot's full QP), each such constraint
    /// holds strictly at w*, with slack (b − aᵀw*)/‖a‖ ≥ r(d) − ‖w*‖ > 0.
    /// And the bound is not vacuous: some robots just inside R are active.
    #[test]
    fn a_robot_beyond_the_cull_radius_is_never_active() {
        let mut rng = ChaCha8Rng::seed_from_u64(301);
        let (mut beyond, mut active_inside) = (0, 0);
        for _ in 0..60 {
            let (mut p, robots, _, _, cmds) = random_swarm(&mut rng);
            p.ellipsoid = None;
            let d = 2.0 * 0.055 + p.margin;
            for i in 0..robots.len() {
                let u_hat = cmds[i];
                let cons: Vec<_> = (0..robots.len())
                    .filter(|&j| j != i)
                    .map(|j| {
                        let q = robots[i] - robots[j];
                        (-2.0 * q, 0.5 * p.gamma * (q.norm_squared() - d * d))
                    })
                    .collect();
                if cons.iter().any(|c| c.1 < 0.0) {
                    continue; // overlapping: no ball, nothing is culled
                }
                let (w, ok) = project(&u_hat, &cons);
                assert!(ok);
                assert!(
                    w.norm() <= u_hat.norm() * (1.0 + 1e-9) + 1e-12,
                    "w* in the ball on [0, ŵ]"
                );
                let s = u_hat.norm();
                let radius = (2.0 * s + (4.0 * s * s + p.gamma * p.gamma * d * d).sqrt()) / p.gamma;
                for (c, j) in cons.iter().zip((0..robots.len()).filter(|&j| j != i)) {
                    let dist = (robots[i] - robots[j]).norm();
                    let slack = (c.1 - c.0.dot(&w)) / c.0.norm();
                    if dist > radius {
                        beyond += 1;
                        assert!(slack > 0.0, "robot {j} at {dist} > R = {radius} active: slack {slack}");
                    } else if dist > 0.5 * radius && slack.abs() < 1e-9 * (1.0 + s) {
                        active_inside += 1;
                    }
                }
            }
        }
        assert!(
            beyond > 10_000 && active_inside > 0,
            "{beyond} beyond, {active_inside} active inside"
        );
    }

    /// The two-pass enumeration is the previous single pass to the bit on
    /// ill-conditioned sets: up to 14 constraints, many nearly parallel or
    /// nearly coplanar (triples with normalised determinants down to the
    /// 1e-12 threshold), û near and far from the feasible set.
    #[test]
    fn the_enumeration_is_the_previous_one_to_the_bit_on_ill_conditioned_sets() {
        let mut rng = ChaCha8Rng::seed_from_u64(302);
        let mut feasible = 0;
        for case in 0..4000 {
            let m = rng.random_range(1..15);
            let u_hat = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * 10f64.powf(rng.random_range(-2.0..1.5));
            let base = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let cons: Vec<(Vector3<f64>, f64)> = (0..m)
                .map(|_| {
                    let tilt = 10f64.powf(rng.random_range(-7.0..0.0));
                    let a = if rng.random_bool(0.5) {
                        base + Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * tilt
                    } else {
                        Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0))
                    } * 10f64.powf(rng.random_range(-2.0..2.0));
                    (a, rng.random_range(0.0..2.0) * a.norm())
                })
                .collect();
            let new = enumerate(&u_hat, &cons);
            let old = reference::enumerate(&u_hat, &cons);
            assert_eq!(new.0.map(f64::to_bits), old.0.map(f64::to_bits), "case {case}");
            assert_eq!(new.1, old.1, "case {case}");
            feasible += usize::from(new.1);
        }
        assert!(feasible > 3000, "{feasible}");
    }

    /// `project` and the sizes of the enumerations it ran.
    fn project_counting(u_hat: &Vector3<f64>, cons: &[(Vector3<f64>, f64)]) -> ((Vector3<f64>, bool), Vec<usize>) {
        ENUMERATED.with(|sizes| sizes.borrow_mut().clear());
        let result = project(u_hat, cons);
        (result, ENUMERATED.with(|sizes| sizes.take()))
    }

    /// The feasibility tolerance is FEAS_TOL (1 + ‖u‖ + ‖û‖) on the signed
    /// distance (the normal's length does not count): û = (1, 0, 0) and the
    /// plane 10 x = 10 (1 − δ), tolerance 3e-9. At δ = 0.9 of it û stands; at
    /// 1.1 it is projected onto the plane. A tolerance two thirds as large
    /// (any one term dropped) or a distance not divided by ‖a‖ fails.
    #[test]
    fn violations_within_the_tolerance_leave_the_command_alone() {
        let u_hat = Vector3::new(1.0, 0.0, 0.0);
        let tol = FEAS_TOL * 3.0;
        let plane = |delta: f64| (Vector3::new(10.0, 0.0, 0.0), 10.0 * (1.0 - delta));
        assert_eq!(project(&u_hat, &[plane(0.9 * tol)]), (u_hat, true));
        let (a, b) = plane(1.1 * tol);
        let (u, ok) = project(&u_hat, &[(a, b)]);
        assert!(ok && u != u_hat, "{u}");
        assert!((u.x - b / 10.0).abs() < 1e-15 && u.y == 0.0 && u.z == 0.0, "{u}");
    }

    /// Near-parallel planes (ε·x + z ≤ 1 and −ε·x + z ≤ 1, ε = 1e-6, û =
    /// (0, 0, 10)): each plane's own candidate violates the other by 1.8e-11,
    /// within the tolerance, and both are equally near û (mirror images). The
    /// first considered wins, x < 0, within 1e-5 of the exact projection
    /// (0, 0, 1): the tolerance's error grows like 1/ε on such planes.
    #[test]
    fn equally_near_candidates_go_to_the_first_considered() {
        let eps = 1e-6;
        let cons = [(Vector3::new(eps, 0.0, 1.0), 1.0), (Vector3::new(-eps, 0.0, 1.0), 1.0)];
        let (u, ok) = project(&Vector3::new(0.0, 0.0, 10.0), &cons);
        assert!(ok && u.x < 0.0, "{u}");
        assert!((u - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-5, "{u}");
    }

    /// Pruning keeps every plane within ρ = ‖û‖ of û (the ball that holds
    /// the projection when the origin is feasible), including the one that
    /// touches it at the origin, and drops those beyond; with some b < 0
    /// it knows no ball and keeps all. û = (1, 0, 0): the plane −x ≤ 0 is at
    /// exactly 1, −2x ≤ 1 at 1.5, x ≤ 0.5 is violated.
    #[test]
    fn pruning_drops_only_planes_beyond_the_ball_that_holds_the_projection() {
        let u_hat = Vector3::new(1.0, 0.0, 0.0);
        let touching = (Vector3::new(-1.0, 0.0, 0.0), 0.0);
        let beyond = (Vector3::new(-2.0, 0.0, 0.0), 1.0);
        let cut = (Vector3::new(1.0, 0.0, 0.0), 0.5);
        assert_eq!(
            possibly_active(&u_hat, &[touching, beyond, cut]),
            Some(vec![touching, cut])
        );
        assert_eq!(possibly_active(&u_hat, &[cut, beyond, (Vector3::y(), -0.1)]), None);
        assert_eq!(
            project(&u_hat, &[touching, beyond, cut]),
            (Vector3::new(0.5, 0.0, 0.0), true)
        );
    }

    /// Two coincident robots: the pair's normal −2q is zero and b = γh/2 < 0,
    /// a constraint 0 ≤ b no command meets. The QP is infeasible and the
    /// command stays finite: the other constraint's plane (a zero normal
    /// has no plane of its own; taking one would give NaN).
    #[test]
    fn coincident_robots_give_an_infeasible_but_finite_command() {
        let cons = [(Vector3::zeros(), -0.01), (Vector3::new(1.0, 0.0, 0.0), 0.5)];
        let (u, ok) = project(&Vector3::new(1.0, 0.0, 0.0), &cons);
        assert!(!ok);
        assert_eq!(u, Vector3::new(0.5, 0.0, 0.0));
    }

    /// The least worst violation wins over the first candidate, and among
    /// equal ones the first considered: with z ≤ 10 first, û = (0.3, 5, −0.2)
    /// and the contradictory 2y ≤ −1, −2y ≤ −1, the plane z = 10 alone is
    /// 5.5 off, then the pair (z = 10, y = −0.5) is 1 off, as are three later
    /// candidates: (0.3, −0.5, 10) is returned.
    #[test]
    fn an_infeasible_projection_takes_the_first_least_violating_candidate() {
        let a = Vector3::new(0.0, 2.0, 0.0);
        let cons = [(Vector3::z(), 10.0), (a, -1.0), (-a, -1.0)];
        let (u, ok) = project(&Vector3::new(0.3, 5.0, -0.2), &cons);
        assert!(!ok);
        assert_eq!(u, Vector3::new(0.3, -0.5, 10.0));
    }

    /// The cutting planes' path, seen through the sizes of the enumerations
    /// (24 constraints, none pruned). Feasible: û = (0, 0, 10), eight planes
    /// z ≤ 1 + 0.01k are the most violated; their optimum (0, 0, 1) breaks
    /// the four z ± x ≤ 0.5, z ± y ≤ 0.5, which join the working set (12),
    /// whose optimum (0, 0, 0.5) is the projection; twelve x ≤ 2 + 0.1k
    /// never matter. Nothing enumerates all 24. Infeasible: x ≤ −1 and
    /// −x ≤ −1 among the eight most violated of 20: the working set is
    /// infeasible, so the whole set is, and it is enumerated once (20 ≤ 24)
    /// for its least violation.
    #[test]
    fn the_cutting_planes_grow_the_working_set_by_what_its_optimum_violates() {
        let mut cons: Vec<(Vector3<f64>, f64)> = (0..8).map(|k| (Vector3::z(), 1.0 + 0.01 * k as f64)).collect();
        for n in [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y()] {
            cons.push((Vector3::z() + n, 0.5));
        }
        cons.extend((0..12).map(|k| (Vector3::x(), 2.0 + 0.1 * k as f64)));
        let u_hat = Vector3::new(0.0, 0.0, 10.0);
        assert_eq!(possibly_active(&u_hat, &cons).map(|kept| kept.len()), Some(24));
        let ((u, ok), sizes) = project_counting(&u_hat, &cons);
        assert!(ok && (u - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12, "{u}");
        assert_eq!(sizes, [8, 12]);

        let mut cons = vec![(Vector3::x(), -1.0), (-Vector3::x(), -1.0)];
        cons.extend((0..18).map(|k| (Vector3::y(), 1.0 + 0.1 * k as f64)));
        let ((u, ok), sizes) = project_counting(&Vector3::zeros(), &cons);
        assert!(!ok && u.iter().all(|c| c.is_finite()), "{u}");
        assert_eq!(sizes, [8, 20]);
        assert!((worst_violation(&cons, &u) - 1.0).abs() < 1e-12, "{u}");
    }

    #[test]
    fn one_constraint_is_a_plane_projection() {
        let (u, ok) = project(&Vector3::new(1.0, 1.0, 0.0), &[(Vector3::new(1.0, 0.0, 0.0), 0.25)]);
        assert!(ok);
        assert_eq!(u, Vector3::new(0.25, 1.0, 0.0));
    }

    /// The enumeration is the optimum: no feasible random point is closer to
    /// û (1,000 seeded random QPs with 1–8 constraints, u = 0 feasible).
    #[test]
    fn pruned_cutting_plane_projection_equals_full_enumeration() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for case in 0..300 {
            let m = rng.random_range(9..40);
            let mut v = || Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let u_hat = v() * 4.0;
            let cons: Vec<_> = (0..m).map(|_| (v(), 0.0)).collect();
            let cons: Vec<_> = cons.into_iter().map(|(a, _)| (a, rng.random_range(0.0..2.0))).collect();
            let (fast, ok_fast) = project(&u_hat, &cons);
            // The reference: û itself when feasible, else every active set.
            let feasible = cons.iter().all(|(a, b)| a.dot(&u_hat) <= *b);
            let (full, ok_full) = if feasible {
                (u_hat, true)
            } else {
                enumerate(&u_hat, &cons)
            };
            assert_eq!(ok_fast, ok_full, "case {case}");
            let viol = |u: &Vector3<f64>| cons.iter().map(|(a, b)| a.dot(u) - b).fold(f64::NEG_INFINITY, f64::max);
            assert!(
                (fast - full).norm() <= 1e-9 * (1.0 + full.norm()),
                "case {case}: fast d {} viol {}, full d {} viol {}",
                (fast - u_hat).norm(),
                viol(&fast),
                (full - u_hat).norm(),
                viol(&full)
            );
        }
    }

    #[test]
    fn projection_beats_random_feasible_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for case in 0..1000 {
            let m = rng.random_range(1..9);
            let mut v = || Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let u_hat = v() * 3.0;
            let cons: Vec<_> = (0..m).map(|_| (v(), 0.0)).collect::<Vec<_>>();
            let cons: Vec<_> = cons.into_iter().map(|(a, _)| (a, rng.random_range(0.0..0.5))).collect();
            let (u, ok) = project(&u_hat, &cons);
            assert!(ok, "case {case}");
            for (a, b) in &cons {
                assert!(a.dot(&u) <= b + 1e-8, "case {case}");
            }
            let d = (u - u_hat).norm();
            for _ in 0..300 {
                let p = u + Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * 0.3;
                if cons.iter().all(|(a, b)| a.dot(&p) <= *b) {
                    assert!((p - u_hat).norm() >= d - 1e-9, "case {case}: a closer feasible point");
                }
            }
        }
    }

    /// Dykstra's alternating projections onto the half-spaces: an
    /// independent (iterative) route to the same Euclidean projection.
    fn dykstra(u_hat: &Vector3<f64>, cons: &[(Vector3<f64>, f64)]) -> Vector3<f64> {
        let mut x = *u_hat;
        let mut incr = vec![Vector3::zeros(); cons.len()];
        for _ in 0..20_000 {
            for (k, (a, b)) in cons.iter().enumerate() {
                let y = x + incr[k];
                let viol = a.dot(&y) - b;
                let p = if viol > 0.0 {
                    y - a * (viol / a.norm_squared())
                } else {
                    y
                };
                incr[k] = y - p;
                x = p;
            }
        }
        x
    }

    /// A feasible QP (w = 0 satisfies all): `m` planes a·w ≤ b with a near
    /// +z, b ∈ [0, 0.3), and û above them at height ≥ `z_min`, so several
    /// planes cut it.
    fn cone_qp(rng: &mut ChaCha8Rng, m: usize, z_min: f64) -> (Vec<(Vector3<f64>, f64)>, Vector3<f64>) {
        let cons = (0..m)
            .map(|_| {
                let a = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) + Vector3::new(0.0, 0.0, 1.5);
                (a, rng.random_range(0.0..0.3))
            })
            .collect();
        let u_hat = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(z_min..4.0),
        );
        (cons, u_hat)
    }

    /// Scaling a constraint (a, b) by s > 0 leaves its half-space, hence the
    /// projection, unchanged: on 600 seeded QPs of the Dykstra test (one to
    /// three active constraints), each constraint scaled by its own s in
    /// [1e-12, 1e12] gives the unscaled answer. The pair and triple
    /// degeneracy tests must be relative to the normals' lengths for that.
    #[test]
    fn scaling_a_constraint_does_not_move_the_projection() {
        let mut rng = ChaCha8Rng::seed_from_u64(47);
        for case in 0..600 {
            let m = rng.random_range(2..7);
            let (cons, u_hat) = cone_qp(&mut rng, m, 1.0);
            let scaled: Vec<_> = cons
                .iter()
                .map(|&(a, b)| {
                    let s = 10f64.powf(rng.random_range(-12.0..12.0));
                    (a * s, b * s)
                })
                .collect();
            let (u, ok) = project(&u_hat, &cons);
            let (v, ok_scaled) = project(&u_hat, &scaled);
            assert!(ok && ok_scaled, "case {case}");
            assert!(
                (u - v).norm() < 1e-9 * (1.0 + u.norm()),
                "case {case}: {u} vs scaled {v}"
            );
        }
    }

    /// Against Dykstra's algorithm on 600 seeded feasible QPs with 2–6
    /// constraints, built so that the optimum has one, two or three active
    /// constraints (û far outside a cone of planes through points near the
    /// origin): the enumeration's answer is the projection to 1e-6 (Dykstra's
    /// own convergence).
    #[test]
    fn projection_matches_dykstra_with_several_active_constraints() {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        let mut active = [0usize; 4];
        for case in 0..600 {
            let m = rng.random_range(2..7);
            let (cons, u_hat) = cone_qp(&mut rng, m, 1.0);
            let (u, ok) = project(&u_hat, &cons);
            assert!(ok, "case {case}");
            let reference = dykstra(&u_hat, &cons);
            assert!((u - reference).norm() < 1e-6, "case {case}: {u} vs Dykstra {reference}");
            let tight = cons
                .iter()
                .filter(|(a, b)| (a.dot(&u) - b).abs() < 1e-9 * a.norm())
                .count();
            active[tight.min(3)] += 1;
        }
        assert!(
            active[1] > 20 && active[2] > 20 && active[3] > 20,
            "active-set sizes seen: {active:?}"
        );
    }

    /// A swarm's robot: 40–200 constraints, most of them violated by û, so
    /// the cutting planes pass the exact enumeration's 24-constraint limit
    /// and grow the working set instead. The answer is still the projection
    /// (feasible, no farther from û than Dykstra's point, within 1e-4 of
    /// it), and the 512-robot case that took minutes per step
    /// with the O(m⁴) fallback is one call here.
    #[test]
    fn many_constraints_still_give_the_projection() {
        let mut rng = ChaCha8Rng::seed_from_u64(43);
        for case in 0..30 {
            let m = rng.random_range(40..200);
            let (cons, u_hat) = cone_qp(&mut rng, m, 2.0);
            let violated = cons.iter().filter(|(a, b)| a.dot(&u_hat) > *b).count();
            assert!(violated > 3 * WORKING_SET, "case {case}: only {violated} violated");
            let (u, ok) = project(&u_hat, &cons);
            assert!(ok, "case {case}");
            // Near a vertex where many planes nearly meet Dykstra converges
            // slowly: ours must be feasible, no farther from û than
            // Dykstra's point, and next to it.
            let reference = dykstra(&u_hat, &cons);
            let worst = cons
                .iter()
                .map(|(a, b)| (a.dot(&u) - b) / a.norm())
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(worst <= 1e-12, "case {case}: violates by {worst}");
            assert!((u - u_hat).norm() <= (reference - u_hat).norm() + 1e-9, "case {case}");
            assert!((u - reference).norm() < 1e-4, "case {case}: {u} vs Dykstra {reference}");
        }
    }

    /// The KKT certificate of a projection, independent of how it was
    /// found: u is the Euclidean projection of û onto {aᵀu ≤ b} iff u is
    /// feasible and û − u = Σ λ_k a_k with every λ_k ≥ 0 over the
    /// constraints active at u. On 300 seeded QPs, half with at most
    /// WORKING_SET constraints (enumeration) and half with more (cutting
    /// planes), feasible by construction around a random point so that
    /// many have some b < 0 (no pruning) and many all b ≥ 0 (pruned).
    #[test]
    fn projection_satisfies_the_kkt_conditions() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let (mut pruned, mut unpruned, mut cut) = (0, 0, 0);
        for case in 0..300 {
            let m = if case % 2 == 0 {
                rng.random_range(1..=WORKING_SET)
            } else {
                rng.random_range(WORKING_SET + 1..40)
            };
            let p = Vector3::from_fn(|_, _| rng.random_range(-0.5..0.5));
            let cons: Vec<(Vector3<f64>, f64)> = (0..m)
                .map(|_| {
                    let a = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
                    (a, a.dot(&p) + rng.random_range(0.01..0.5))
                })
                .collect();
            let u_hat = Vector3::from_fn(|_, _| rng.random_range(-4.0..4.0));
            let (u, ok) = project(&u_hat, &cons);
            assert!(ok, "case {case}");
            let scale = 1.0 + u_hat.norm();
            let mut active = Vec::new();
            for (a, b) in &cons {
                let s = (a.dot(&u) - b) / a.norm();
                assert!(s <= 1e-8 * scale, "case {case}: violated by {s}");
                if s > -1e-8 * scale {
                    active.push(*a);
                }
            }
            let r = u_hat - u;
            if active.is_empty() {
                assert!(r.norm() < 1e-12, "case {case}: moved with nothing active");
                continue;
            }
            if cons.iter().all(|(_, b)| *b >= 0.0) {
                pruned += 1;
            } else {
                unpruned += 1;
            }
            cut += usize::from(m > WORKING_SET);
            let n = nalgebra::DMatrix::from_fn(3, active.len(), |i, k| active[k][i]);
            let rv = nalgebra::DVector::from_column_slice(r.as_slice());
            let lambda = n.clone().svd(true, true).solve(&rv, 1e-12).unwrap();
            let resid = (&n * &lambda - &rv).norm();
            assert!(
                resid < 1e-7 * scale,
                "case {case}: û − u off the active normals' span ({resid})"
            );
            assert!(
                lambda.iter().all(|&l| l > -1e-7 * scale),
                "case {case}: a negative multiplier {lambda}"
            );
        }
        assert!(pruned > 20 && unpruned > 20 && cut > 50, "{pruned} {unpruned} {cut}");
    }

    /// Two robots 1 m apart closing head-on at 1 m/s each, with the default
    /// γ and margin: each is slowed to exactly its half of the bound,
    /// u₀ₓ = γ h / 4 (h = 1 − D², D = 2·0.1 + margin), not stopped (a filter
    /// that zeroes commands fails) and not left alone (ḣ would be −4 < −γh).
    #[test]
    fn head_on_pair_is_slowed_to_the_bound_not_stopped() {
        let p = CbfParams::default();
        let robots = [Vector3::new(-0.5, 0.0, 0.0), Vector3::new(0.5, 0.0, 0.0)];
        let mut cmds = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        let mut scratch = Vec::new();
        let s = filter(&p, &robots, None, None, 0.1, 0.05, &mut cmds, &mut scratch);
        assert_eq!((s.modified, s.infeasible), (2, 0));
        let h = 1.0 - (0.2 + p.margin).powi(2);
        let bound = p.gamma * h / 4.0;
        assert!(bound > 0.05 && bound < 1.0, "the case must cut, not stop: {bound}");
        assert!((cmds[0] - Vector3::new(bound, 0.0, 0.0)).norm() < 1e-12, "{}", cmds[0]);
        assert!((cmds[1] + Vector3::new(bound, 0.0, 0.0)).norm() < 1e-12, "{}", cmds[1]);
        // ḣ = 2 q₀₁ᵀ(u₀ − u₁) = −γ h: the barrier shrinks at exactly the allowed rate.
        let q = robots[0] - robots[1];
        assert!((2.0 * q.dot(&(cmds[0] - cmds[1])) + p.gamma * h).abs() < 1e-12);
    }

    /// Forward invariance for the model it is written for: two robots with
    /// v̇ = K_v (u − v) (K_v = 4), at rest 2 m apart (so ψ(0) = γh ≥ 0),
    /// nominal commands closing at 1 m/s each. With the second-order filter
    /// h = ‖q‖² − D² stays ≥ 0 (measured min 7.9e-6; Euler at 1 ms, filter
    /// every step); the first-order filter, which takes u for the velocity,
    /// lets the lag carry them through the barrier (measured min h
    /// −6.8e-3 m², 1.4 cm inside D).
    #[test]
    fn the_second_order_filter_keeps_a_lagged_pair_outside_the_barrier() {
        let p = params();
        let (kv, dt, r) = (4.0, 1e-3, 0.1);
        let d = 2.0 * r + p.margin;
        let run = |second_order: bool| {
            let mut q = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
            let mut v = [Vector3::zeros(); 2];
            let mut scratch = Vec::new();
            let mut min_h = f64::INFINITY;
            for _ in 0..8000 {
                let mut u = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
                if second_order {
                    filter_second_order(&p, kv, &q, &v, None, None, r, 0.05, &mut u, &mut scratch);
                } else {
                    filter(&p, &q, None, None, r, 0.05, &mut u, &mut scratch);
                }
                for k in 0..2 {
                    v[k] += kv * (u[k] - v[k]) * dt;
                    q[k] += v[k] * dt;
                }
                min_h = min_h.min((q[0] - q[1]).norm_squared() - d * d);
            }
            min_h
        };
        let (second, first) = (run(true), run(false));
        eprintln!("min h: second-order {second:e}, first-order {first:e}");
        assert!(second >= -1e-6, "second-order filter: min h {second}");
        assert!(first < -3e-3, "first-order filter under lag: min h {first}");
    }

    /// A pair translating with the target at its velocity is left alone by
    /// the second-order filter too, however close.
    #[test]
    fn the_second_order_filter_leaves_a_common_translation() {
        let v = Vector3::new(0.0, 0.7, 0.0);
        let robots = [Vector3::new(-0.13, 0.0, 0.0), Vector3::new(0.13, 0.0, 0.0)];
        let mut cmds = [v, v];
        let s = filter_second_order(
            &params(),
            4.0,
            &robots,
            &[v, v],
            Some(Vector3::new(0.0, 1.0, 0.0)),
            Some(v),
            0.1,
            0.05,
            &mut cmds,
            &mut Vec::new(),
        );
        assert_eq!(cmds, [v, v]);
        assert_eq!((s.modified, s.infeasible), (0, 0));
    }

    /// The second-order filter honours the tall-ellipsoid metric: a pair at
    /// rest stacked 0.4 m apart vertically, commanded to close, is well
    /// outside the spheres' barrier (D = 0.25 m) but inside the
    /// ellipsoid's (c = 0.375 + margin = 0.425 m > 0.4 m, so h < 0): the
    /// ellipsoid filter pushes them apart, the sphere one only slows them.
    #[test]
    fn the_second_order_filter_honours_the_ellipsoid() {
        let robots = [Vector3::new(0.0, 0.0, 0.4), Vector3::zeros()];
        let closing = [Vector3::new(0.0, 0.0, -0.5), Vector3::new(0.0, 0.0, 0.5)];
        let still = [Vector3::zeros(); 2];
        let run = |p: &CbfParams, cmds: &mut [Vector3<f64>; 2]| {
            filter_second_order(p, 4.0, &robots, &still, None, None, 0.1, 0.05, cmds, &mut Vec::new())
        };
        let mut sphere = closing;
        run(&params(), &mut sphere);
        assert!(
            sphere[0].z < 0.0 && sphere[0].z > closing[0].z,
            "slowed, still closing: {sphere:?}"
        );
        let ellipsoid = CbfParams {
            ellipsoid: Some((0.125, 0.375)),
            ..params()
        };
        let mut cut = closing;
        let s = run(&ellipsoid, &mut cut);
        assert_eq!(s.modified, 2);
        assert!(cut[0].z > 0.0 && cut[1].z < 0.0, "pushed apart: {cut:?}");
    }

    fn params() -> CbfParams {
        CbfParams {
            order: CbfOrder::Auto,
            gamma: 2.0,
            margin: 0.05,
            ellipsoid: None,
        }
    }

    /// Two robots 0.5 m apart, one straight above the other, the upper one
    /// commanded down at 1 m/s: each metric cuts its half of ḣ ≥ −γh to the
    /// bound −2 (Eq)ᵀw = γh/2, i.e. w_z = −γh / (4 (Eq)_z): the sphere
    /// (E = I, h = 0.5² − 0.16²) to −0.2244 m/s, the tall ellipsoid
    /// (a, c) = (0.125, 0.375) + 0.05 (h = (0.5/0.425)² − 1) to −0.069 m/s.
    /// Beside each other at 0.5 m a slow approach is left alone.
    #[test]
    fn the_ellipsoid_slows_a_vertical_approach_more_than_the_sphere() {
        let robots = [Vector3::new(0.0, 0.0, 1.5), Vector3::new(0.0, 0.0, 1.0)];
        let down = [Vector3::new(0.0, 0.0, -1.0), Vector3::zeros()];
        let mut scratch = Vec::new();
        let mut cmds = down;
        filter(&params(), &robots, None, None, 0.055, 0.05, &mut cmds, &mut scratch);
        let sphere = -params().gamma * (0.25 - 0.16f64.powi(2)) / (4.0 * 0.5);
        assert!((cmds[0].z - sphere).abs() < 1e-12, "{} vs {sphere}", cmds[0].z);
        let tall = CbfParams {
            ellipsoid: Some((0.125, 0.375)),
            ..params()
        };
        let mut cmds = down;
        let s = filter(&tall, &robots, None, None, 0.055, 0.05, &mut cmds, &mut scratch);
        let h = (0.5f64 / 0.425).powi(2) - 1.0;
        let eq_z = 0.5 / 0.425f64.powi(2);
        let bound = -tall.gamma * h / (4.0 * eq_z);
        assert!((cmds[0].z - bound).abs() < 1e-12, "{} vs {bound}", cmds[0].z);
        assert!(
            bound.abs() < sphere.abs() / 3.0,
            "over three times slower: {bound} vs {sphere}"
        );
        assert_eq!((cmds[0].x, cmds[0].y), (0.0, 0.0));
        assert_eq!(cmds[1], Vector3::zeros(), "a robot at rest already satisfies its half");
        assert_eq!(s.modified, 1);
        let beside = [Vector3::new(0.5, 0.0, 1.0), Vector3::new(0.0, 0.0, 1.0)];
        let toward = [Vector3::new(-0.1, 0.0, 0.0), Vector3::zeros()];
        let mut cmds = toward;
        filter(&tall, &beside, None, None, 0.055, 0.05, &mut cmds, &mut scratch);
        assert_eq!(cmds, toward);
    }

    /// Robot–target: the robot takes the whole constraint,
    /// −2 q_iNᵀ w ≤ γ h_iN with h = ‖q_iN‖² − (r + r_N + margin)², and a
    /// command straight at the target is cut to exactly that bound.
    #[test]
    fn the_robot_takes_the_whole_target_constraint() {
        let robots = [Vector3::new(1.0, 0.0, 0.0)];
        let target = Some(Vector3::zeros());
        let mut cmds = [Vector3::new(-5.0, 0.0, 0.0)];
        let s = filter(&params(), &robots, target, None, 0.1, 0.2, &mut cmds, &mut Vec::new());
        let h = 1.0 - (0.1f64 + 0.2 + 0.05).powi(2);
        // −2 q·w ≤ γ h with q = (1,0,0): w_x ≥ −γ h / 2.
        assert!((cmds[0].x + 2.0 * h / 2.0).abs() < 1e-12, "{}", cmds[0]);
        assert_eq!((s.modified, s.infeasible), (1, 0));
    }

    /// Robot–robot: each robot of a pair takes half, −2 q_ijᵀ w_i ≤ γ h_ij / 2,
    /// so two robots closing head-on are each cut to half the allowed rate.
    #[test]
    fn each_robot_of_a_pair_takes_half() {
        let robots = [Vector3::new(-0.5, 0.0, 0.0), Vector3::new(0.5, 0.0, 0.0)];
        let mut cmds = [Vector3::new(3.0, 0.0, 0.0), Vector3::new(-3.0, 0.0, 0.0)];
        filter(&params(), &robots, None, None, 0.1, 0.1, &mut cmds, &mut Vec::new());
        let h = 1.0 - (0.25f64).powi(2);
        // Robot 0: q_01 = (−1,0,0): 2 w_x ≤ γ h/2 → w_x ≤ γ h / 4.
        assert!((cmds[0].x - 2.0 * h / 4.0).abs() < 1e-12, "{}", cmds[0]);
        assert!((cmds[1].x + 2.0 * h / 4.0).abs() < 1e-12, "{}", cmds[1]);
        // Together: ḣ = 2 q_01ᵀ(u_0 − u_1) = −γ h exactly at the bound.
        let hdot = 2.0 * (robots[0] - robots[1]).dot(&(cmds[0] - cmds[1]));
        assert!((hdot + 2.0 * h).abs() < 1e-12, "{hdot}");
    }

    /// Constraints are on w = u − v_N: robots translating with a moving
    /// target (u = v_N for all) are left alone however close they are,
    /// since the common velocity cannot change any h.
    #[test]
    fn a_common_translation_with_the_target_is_not_filtered() {
        let robots = [
            Vector3::new(-0.16, 0.0, 0.0),
            Vector3::new(0.16, 0.0, 0.0),
            Vector3::new(0.0, 0.5, 0.0),
        ];
        // Along the pair's axis: filtering u instead of w would cut robot 0.
        let v = Vector3::new(4.0, 0.0, 0.0);
        let mut cmds = [v; 3];
        let s = filter(
            &params(),
            &robots,
            Some(Vector3::new(0.0, -0.5, 0.0)),
            Some(v),
            0.05,
            0.05,
            &mut cmds,
            &mut Vec::new(),
        );
        assert_eq!(cmds, [v; 3]);
        assert_eq!((s.modified, s.infeasible), (0, 0));
    }

    /// Robots already overlapping (h < 0 on both sides of a robot) can make
    /// the QP infeasible: the least-violating command is used and counted.
    #[test]
    fn infeasible_qps_are_counted() {
        // Robot 1 squeezed between robots 0 and 2, all overlapping: no w
        // of robot 1 can increase both barriers at the demanded rate.
        let robots = [
            Vector3::new(-0.05, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::new(0.05, 0.0, 0.0),
        ];
        let mut cmds = [Vector3::zeros(); 3];
        let s = filter(&params(), &robots, None, None, 0.1, 0.1, &mut cmds, &mut Vec::new());
        assert!(s.infeasible >= 1, "{s:?}");
        assert!(cmds.iter().all(|c| c.iter().all(|x| x.is_finite())));
    }
    /// Forward invariance against the target, for the model the
    /// second-order filter is written for (v̇ = K_v (u − v), Euler at 1 ms):
    /// a robot commanded straight through a target moving at v_N keeps
    /// h = ‖q_iN‖² − (r + r_N + margin)² ≥ 0, whether the target is still
    /// or moving (its constraint carries 2K_v q_iNᵀv_N, and the robot's
    /// velocity enters relative to v_N); the unfiltered robot would hit it.
    #[test]
    fn the_second_order_filter_keeps_a_robot_off_a_moving_target() {
        let p = params();
        let (kv, dt, r, rn) = (4.0, 1e-3, 0.1, 0.05);
        let d = r + rn + p.margin;
        for vn in [Vector3::zeros(), Vector3::new(0.6, 0.2, 0.0)] {
            let run = |filtered: bool| {
                let mut q = Vector3::new(-1.5, 0.0, 0.0);
                let mut qn = Vector3::zeros();
                let mut v = vn;
                let mut min_h = f64::INFINITY;
                for _ in 0..4000 {
                    let mut u = [vn + (qn - q).normalize()];
                    if filtered {
                        let s =
                            filter_second_order(&p, kv, &[q], &[v], Some(qn), Some(vn), r, rn, &mut u, &mut Vec::new());
                        assert_eq!(s.infeasible, 0);
                    }
                    v += kv * (u[0] - v) * dt;
                    q += v * dt;
                    qn += vn * dt;
                    min_h = min_h.min((q - qn).norm_squared() - d * d);
                }
                min_h
            };
            let (safe, free) = (run(true), run(false));
            assert!(safe >= -1e-6, "v_N {vn}: min h {safe}");
            assert!(
                free < -0.01,
                "v_N {vn}: the unfiltered robot must reach the target ({free})"
            );
        }
    }

    /// First order against a moving target: the robot takes the whole
    /// constraint on w = u − v_N, so a robot at rest relative to the target
    /// (u = v_N) is left alone, and one closing on it is cut to
    /// w_x = −γ h / 2 (q = (1, 0, 0)), its command to v_N + w.
    #[test]
    fn the_target_constraint_is_on_the_velocity_relative_to_the_target() {
        let robots = [Vector3::new(1.0, 0.0, 0.0)];
        let (target, vn) = (Some(Vector3::zeros()), Vector3::new(0.0, 0.8, -0.3));
        let run =
            |cmd: &mut [Vector3<f64>; 1]| filter(&params(), &robots, target, Some(vn), 0.1, 0.2, cmd, &mut Vec::new());
        let mut along = [vn];
        let s = run(&mut along);
        assert_eq!((along[0], s.modified), (vn, 0));
        let mut closing = [vn + Vector3::new(-5.0, 0.0, 0.0)];
        let s = run(&mut closing);
        let h = 1.0 - (0.1f64 + 0.2 + 0.05).powi(2);
        let expected = vn + Vector3::new(-params().gamma * h / 2.0, 0.0, 0.0);
        assert!((closing[0] - expected).norm() < 1e-12, "{} vs {expected}", closing[0]);
        assert_eq!(s.modified, 1);
        // The target's velocity counts only with a target.
        let mut free = [vn];
        filter(&params(), &robots, None, Some(vn), 0.1, 0.2, &mut free, &mut Vec::new());
        assert_eq!(free[0], vn);
    }
    /// The second-order barrier in closed form: with a_i = K_v (u_i − v_i)
    /// and the target unaccelerated, ψ̇ + γψ = ḧ + 2γḣ + γ²h where
    /// ḣ = 2 (Eq)ᵀv and ḧ = 2 vᵀEv + 2 (Eq)ᵀ(a_i − a_j) (q, v relative).
    /// Commands that violate it are cut to exactly ψ̇ + γψ = 0: for a robot
    /// pair with unequal velocities (each robot meets its half, so the
    /// halves add up to the equality), in both metrics, and for one robot
    /// closing on a moving target.
    #[test]
    fn the_second_order_filter_cuts_to_equality_in_the_barrier_condition() {
        let (kv, g) = (4.0, params().gamma);
        let psi = |metric: Vector3<f64>, c: f64, q: Vector3<f64>, v: Vector3<f64>, da: Vector3<f64>| {
            let eq = metric.component_mul(&q);
            let h = q.dot(&eq) - c;
            let hd = 2.0 * eq.dot(&v);
            let hdd = 2.0 * v.dot(&metric.component_mul(&v)) + 2.0 * eq.dot(&da);
            hdd + 2.0 * g * hd + g * g * h
        };
        let robots = [Vector3::new(-0.3, 0.05, 0.0), Vector3::new(0.3, -0.05, 0.02)];
        let v = [Vector3::new(0.6, 0.1, 0.0), Vector3::new(-0.2, 0.0, 0.1)];
        let nominal = [Vector3::new(2.0, 0.3, 0.0), Vector3::new(-1.5, 0.0, -0.2)];
        // The metrics by hand: spheres E = I, c = D² (D = 2r + margin); the
        // tall ellipsoid E = diag(1/a², 1/a², 1/c²), c = 1, margin on a and c.
        let m = params().margin;
        let (a, c) = (0.125 + m, 0.375 + m);
        for (ellipsoid, metric, c) in [
            (None, Vector3::repeat(1.0), (0.2 + m).powi(2)),
            (
                Some((0.125, 0.375)),
                Vector3::new(1.0 / (a * a), 1.0 / (a * a), 1.0 / (c * c)),
                1.0,
            ),
        ] {
            let p = CbfParams { ellipsoid, ..params() };
            let condition = |u: &[Vector3<f64>; 2]| {
                let da = kv * (u[0] - v[0]) - kv * (u[1] - v[1]);
                psi(metric, c, robots[0] - robots[1], v[0] - v[1], da)
            };
            assert!(condition(&nominal) < -1.0, "{ellipsoid:?}: the nominal must violate");
            let mut u = nominal;
            let s = filter_second_order(&p, kv, &robots, &v, None, None, 0.1, 0.05, &mut u, &mut Vec::new());
            assert_eq!((s.modified, s.infeasible), (2, 0));
            assert!(condition(&u).abs() < 1e-9, "{ellipsoid:?}: ψ̇ + γψ = {}", condition(&u));
            // First order, same metric: cut to ḣ + γh = 2 (Eq)ᵀ(u₀ − u₁) + γh = 0.
            let q = robots[0] - robots[1];
            let eq = metric.component_mul(&q);
            let h = q.dot(&eq) - c;
            let mut u = nominal;
            filter(&p, &robots, None, None, 0.1, 0.05, &mut u, &mut Vec::new());
            assert!(2.0 * eq.dot(&(nominal[0] - nominal[1])) + g * h < -1.0);
            let first = 2.0 * eq.dot(&(u[0] - u[1])) + g * h;
            assert!(first.abs() < 1e-9, "{ellipsoid:?}: ḣ + γh = {first}");
        }
        // One robot and a target moving at v_N: the robot takes it whole.
        let (q, vi, qn, vn) = (
            Vector3::new(0.8, 0.2, -0.1),
            Vector3::new(-0.5, 0.3, 0.0),
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(0.2, 0.4, -0.1),
        );
        let d = 0.1 + 0.05 + params().margin;
        let condition = |u: Vector3<f64>| psi(Vector3::repeat(1.0), d * d, q - qn, vi - vn, kv * (u - vi));
        let mut u = [Vector3::new(-3.0, 0.0, 0.0)];
        assert!(condition(u[0]) < -1.0);
        let s = filter_second_order(
            &params(),
            kv,
            &[q],
            &[vi],
            Some(qn),
            Some(vn),
            0.1,
            0.05,
            &mut u,
            &mut Vec::new(),
        );
        assert_eq!(s.modified, 1);
        assert!(condition(u[0]).abs() < 1e-9, "ψ̇ + γψ = {}", condition(u[0]));
    }
}
