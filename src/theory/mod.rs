//! The theory each run is compared with, named by model (derivations in
//! docs/theory.md). Every number here is a prediction from the scenario
//! alone (plus, for the rigid model, the run's own fit window and how long
//! its actuators were saturated); where no model applies the prediction is
//! null and `reason` says why.
//!
//! Models, with κ the per-error rate (κ = K for law (6), K(N−1) for law (23)):
//! * integrator, continuous control: γ = γ₀ e^{−2κt};
//! * integrator, zero-order hold at period h: each error × (1 − κh) per
//!   period, so γ decays at −2 ln|1 − κh| / h;
//! * rigid: the vehicle's own linearisation at hover (`vehicle::linearisation`: the
//!   Jacobian of its inner loop, per axis — horizontal [p, v, θ, ω, τ],
//!   vertical [p, v, T] — closed by κ through the zero-order hold of the
//!   control period, discretised exactly); its slowest eigenvalue gives
//!   the rate, compared with the run's tail rate, and its whole γ(t) (the
//!   linear vehicles flown by the actual law) is compared with the run's;
//!   (T2′) stays as the documented approximation (`t2_prime`);
//! * moving target without feed-forward: the errors settle to the target
//!   velocity filtered by the loop, and γ to a floor 2M‖e_ss‖² (M robots).

pub mod delay;
mod floor;
mod integrator;
pub mod laws;
pub mod pursuit;
mod rigid;
mod t2_prime;

use crate::avoidance::strategy::Strategy;
use crate::control::enclosing::{Controller, Law};
use crate::control::kabsch;
use crate::metrics::tracker::Metrics;
use crate::scenario::{DynamicsModel, Scenario};
use crate::target::TargetMotion;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeMap;

/// How long the actuators of a rigid run were at a limit (where the
/// linearised model stops holding), as fractions of physics steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Saturation {
    /// Steps in which any rotor command was clamped to its thrust range.
    pub rotor_fraction: f64,
    /// Steps in which any drone's requested tilt was capped at max_tilt.
    pub tilt_fraction: f64,
}

/// `summary.json`'s `theory`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Theory {
    /// Which model the numbers come from; `None` when none applies.
    pub model: Option<String>,
    /// Predicted asymptotic decay rate of γ (1/s).
    pub gamma_rate: Option<f64>,
    /// Deprecated: the prediction fitted like `fitted_gamma_rate` over the
    /// run's own fit window. Kept for the integrator (where it equals
    /// `gamma_rate`); null for rigid runs, where such a fit mixes the
    /// transient's modes into the rate and changes with the window:
    /// compare `gamma_rate` with the run's `tail_gamma_rate` instead.
    pub gamma_rate_over_fit_window: Option<f64>,
    /// Moving target: predicted time-mean of γ once the transient has
    /// decayed (the floor the centroid's lag leaves).
    pub gamma_floor_mean: Option<f64>,
    /// The same floor averaged over the last third of this run: what the
    /// measured `gamma_mean_last_third` is compared with.
    pub gamma_floor_mean_last_third: Option<f64>,
    /// Rigid: damping ratio and natural frequency (rad/s) of every
    /// relative error, and its predicted overshoot past the goal (fraction).
    pub damping_ratio: Option<f64>,
    pub natural_frequency: Option<f64>,
    pub overshoot: Option<f64>,
    /// Rigid: how long the actuators were at a limit.
    pub saturation: Option<Saturation>,
    /// Rigid: the per-axis eigenvalues of the vehicle's linearised closed
    /// loop (horizontal first, then vertical).
    pub axes: Option<Vec<rigid::AxisTheory>>,
    /// Rigid: the run's tail rate of γ (`tail_gamma_rate.rate`) relative to
    /// `gamma_rate`, minus 1.
    pub tail_rate_error: Option<f64>,
    /// Rigid: the whole-curve error, √(mean (ln γ_model − ln γ_run)²) over
    /// the recorded rows with γ ≥ 1e-12 γ₀, the model being the linearised
    /// vehicles flown by the actual law (R solved at every control update).
    pub ln_gamma_rms_error: Option<f64>,
    /// Rigid: (T2′)'s rate, the documented approximation (one attitude lag
    /// τ = K_d/K_p on every axis, no rotor lag, no hold), for comparison.
    pub t2_prime_gamma_rate: Option<f64>,
    /// Why a comparison field (`tail_rate_error`, `ln_gamma_rms_error`,
    /// `t2_prime_gamma_rate`) is null, by field name: only the null ones
    /// are listed. Null when no model applies (`reason` says why).
    pub null_reasons: Option<BTreeMap<&'static str, String>>,
    /// Cyclic pursuit: the settled shape and turn rate (integrator,
    /// continuous control, static target, no avoidance; otherwise null).
    pub pursuit: Option<pursuit::PursuitEquilibrium>,
    /// Why there is no prediction, or what it does not cover.
    pub reason: Option<String>,
}

impl Theory {
    pub(crate) fn none(reason: impl Into<String>) -> Self {
        Self {
            model: None,
            gamma_rate: None,
            gamma_rate_over_fit_window: None,
            gamma_floor_mean: None,
            gamma_floor_mean_last_third: None,
            damping_ratio: None,
            natural_frequency: None,
            overshoot: None,
            saturation: None,
            axes: None,
            tail_rate_error: None,
            ln_gamma_rms_error: None,
            t2_prime_gamma_rate: None,
            null_reasons: None,
            pursuit: None,
            reason: Some(reason.into()),
        }
    }
}

/// The pursuit equilibrium's model holds: integrator, continuous control,
/// a static target, law (6), nothing else acting on the commands.
fn pursuit_applies(s: &Scenario) -> bool {
    s.controller.cyclic_pursuit != 0.0
        && matches!(s.dynamics, DynamicsModel::Integrator)
        && s.control_stride.is_none()
        && matches!(s.target, TargetMotion::Static(_))
        && s.law == Law::Enclosing
        && s.avoidance == Strategy::None
        && s.controller.max_speed.is_none()
        && !s.controller.target_feedforward
}

/// Why the paper's models do not apply to this scenario, if they do not.
fn inapplicable(s: &Scenario) -> Option<String> {
    if s.avoidance != Strategy::None {
        return Some(format!(
            "avoidance ({}) changes gains or commands, so no closed-form rate applies",
            s.avoidance.label()
        ));
    }
    if s.controller.cyclic_pursuit != 0.0 {
        let settled = if pursuit_applies(s) {
            "theory.pursuit gives the settled shape and turn rate"
        } else {
            "theory.pursuit (the settled shape) is derived only for the integrator under continuous control around a static target"
        };
        return Some(format!(
            "cyclic pursuit keeps the robots gyrating: γ is not a decaying exponential; {settled}"
        ));
    }
    if s.controller.max_speed.is_some() {
        return Some("commands may saturate at max_speed: the rate holds only once none does".into());
    }
    // Remark 1: a degenerate start (A1 fails) with a non-collinear layout
    // leaves R ambiguous at t = 0.
    let target = s.target.position(0.0);
    let ctl = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
    let mut layout = s.offsets.clone();
    if s.law == Law::Enclosing {
        layout.push(Vector3::zeros());
    }
    let own = kabsch::rotation(&kabsch::cross_covariance(&layout, &layout)).singular_values;
    let collinear_layout = own[1] <= 1e-9 * own[0].max(f64::MIN_POSITIVE);
    if !collinear_layout && !ctl.rotation(&s.robots, target).satisfies_a1(1e-9) {
        return Some("degenerate start (assumption A1 fails at t = 0): R is not unique".into());
    }
    None
}

/// The theory for a scenario, given what its run measured.
/// `end` is the time of the run's last recorded row (s).
pub fn predict(s: &Scenario, m: &Metrics, saturation: Option<Saturation>, end: f64) -> Theory {
    if let Some(t) = laws::classical(s, saturation) {
        return t;
    }
    if let Some(reason) = inapplicable(s) {
        return Theory {
            saturation,
            pursuit: pursuit(s),
            ..Theory::none(reason)
        };
    }
    let ctx = Context::of(s);
    match &s.dynamics {
        DynamicsModel::Integrator => integrator::predict(s, &ctx, m, end),
        DynamicsModel::Rigid { vehicle, .. } => rigid::predict(s, &ctx, vehicle, m, saturation, end),
    }
}

/// The comparisons of a model with the run, completed once the model is
/// final (after `comms::stats::adjust_theory`): the tail rate against
/// `gamma_rate` wherever both exist (every model, not only the rigid one),
/// and for every comparison left null the reason, in `null_reasons`.
pub fn compare(mut t: Theory, s: &Scenario, m: &Metrics) -> Theory {
    if t.model.is_none() {
        return t;
    }
    if t.tail_rate_error.is_none() {
        t.tail_rate_error = t.gamma_rate.zip(m.tail_fit).map(|(rate, tail)| tail.rate / rate - 1.0);
    }
    let rigid = matches!(s.dynamics, DynamicsModel::Rigid { .. });
    let no_rate = || "no theory rate to compare with (theory.reason says why)".to_string();
    let mut why = BTreeMap::new();
    if t.tail_rate_error.is_none() {
        why.insert(
            "tail_rate_error",
            if t.gamma_rate.is_none() {
                no_rate()
            } else {
                format!(
                    "no tail rate: γ did not span {} decades between {:e} γ₀ and {:e} γ₀",
                    crate::metrics::tail::MIN_DECADES,
                    crate::metrics::tail::TAIL_START_RATIO,
                    crate::metrics::tail::TAIL_FLOOR_RATIO
                )
            },
        );
    }
    if t.ln_gamma_rms_error.is_none() {
        why.insert(
            "ln_gamma_rms_error",
            if t.gamma_floor_mean.is_some() {
                "γ settles at a floor: compare gamma_floor_mean_last_third with gamma_mean_last_third".to_string()
            } else if t.gamma_rate.is_none() {
                no_rate()
            } else if s.comms.is_some() {
                "no whole-curve model under limited knowledge (only the rate is predicted)".to_string()
            } else if rigid {
                "the linearised vehicles' curve is not computed for this run (moving target, or more than 2e6 robot-updates)".to_string()
            } else {
                "no recorded row with 1e-12 γ₀ ≤ γ to compare".to_string()
            },
        );
    }
    if t.t2_prime_gamma_rate.is_none() {
        why.insert(
            "t2_prime_gamma_rate",
            if rigid {
                "(T2′) is given only with the per-axis rigid model".to_string()
            } else {
                "(T2′) is the rigid-vehicle approximation (an attitude lag on a velocity loop); the integrator has no vehicle loop".to_string()
            },
        );
    }
    t.null_reasons = (!why.is_empty()).then_some(why);
    t
}

/// The settled pursuit shape, where its model applies.
fn pursuit(s: &Scenario) -> Option<pursuit::PursuitEquilibrium> {
    pursuit_applies(s)
        .then(|| {
            let ctl = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
            pursuit::equilibrium(
                &s.offsets,
                ctl.pursuit_next(),
                s.controller.gain,
                s.controller.cyclic_pursuit,
                s.controller.pursuit_tangent,
            )
        })
        .flatten()
}

/// What every model needs from the scenario.
struct Context {
    robots: f64,
    /// The per-error rate κ.
    kappa: f64,
    /// "law (6)" or "law (23)".
    law: &'static str,
    feedforward: bool,
    moving: bool,
    /// Sensing noise's note, when on.
    noise: Option<String>,
}

impl Context {
    fn of(s: &Scenario) -> Self {
        let robots = s.robot_count() as f64;
        let (kappa, law) = match s.law {
            Law::Enclosing => (s.controller.gain, "law (6)"),
            Law::FormationOnly => (s.controller.gain * robots, "law (23)"),
        };
        Self {
            robots,
            kappa,
            law,
            feedforward: s.controller.target_feedforward,
            moving: matches!(s.target, TargetMotion::Sinusoid { .. } | TargetMotion::Waypoints { .. }),
            noise: s
                .sensing_noise
                .map(|(std, _)| format!("sensing noise (σ = {std} m) sets a floor the rate does not describe")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::tail::TailFit;

    fn world(name: &str) -> Scenario {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("worlds")
            .join(name);
        Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The octahedron world (integrator, continuous control, static
    /// target, law (6), no avoidance, no max_speed, no feed-forward) has
    /// the pursuit model only once it has a pursuit gain: without one there
    /// is nothing to settle into a gyrating shape.
    #[test]
    fn the_pursuit_model_needs_a_pursuit_gain() {
        let mut s = world("octahedron.ron");
        assert_eq!(s.controller.cyclic_pursuit, 0.0);
        assert!(!pursuit_applies(&s));
        assert_eq!(pursuit(&s), None);
        s.controller.cyclic_pursuit = 0.5;
        assert!(pursuit_applies(&s));
    }

    /// A law-(6) layout collinear to 1e-9 relative is collinear: offsets
    /// (10, 0, 0), (20, 0, 0), (30, 1e-4, 0) and the target's (0, 0, 0)
    /// have, centred, Σx² = 500, Σy² = 7.5e-9, Σxy = 1.5e-3, so by hand
    /// σ₁ ≈ 500 and σ₂ ≈ det/σ₁ = (500 · 7.5e-9 − 1.5e-3²)/500 = 3e-9
    /// ≤ 1e-9 σ₁. R about that line does not matter, so robots starting on
    /// a line through the target (A1 fails) are not a degenerate start.
    #[test]
    fn a_layout_collinear_to_1e_9_relative_is_collinear() {
        let mut s = world("octahedron.ron");
        s.offsets = vec![
            Vector3::new(10.0, 0.0, 0.0),
            Vector3::new(20.0, 0.0, 0.0),
            Vector3::new(30.0, 1e-4, 0.0),
        ];
        let t = s.target.position(0.0).unwrap();
        s.robots = (0..3).map(|i| t + Vector3::new(1.0 + i as f64, 0.0, 0.0)).collect();
        assert_eq!(inapplicable(&s), None);
        // Off the line by 1e-2 (σ₂/σ₁ ≈ 6e-8): the same start is degenerate.
        s.offsets[2].y = 1e-2;
        assert!(
            inapplicable(&s).unwrap().contains("degenerate start"),
            "{:?}",
            inapplicable(&s)
        );
    }

    /// `compare` fills a missing tail error from the run's tail rate:
    /// 1.8 against a model rate of 2 is 1.8/2 − 1 = −0.1.
    #[test]
    fn compare_fills_the_tail_rate_error() {
        let mut s = world("octahedron.ron");
        s.duration = 0.05;
        let mut m = crate::sim::run::run(&s).metrics;
        m.tail_fit = Some(TailFit {
            rate: 1.8,
            t_first: 0.0,
            t_last: 0.05,
            samples: 5,
            method: "least squares",
        });
        let t = Theory {
            model: Some("a model".into()),
            gamma_rate: Some(2.0),
            ..Theory::none("")
        };
        let done = compare(t.clone(), &s, &m);
        let e = done.tail_rate_error.unwrap();
        assert!((e + 0.1).abs() < 1e-15, "{e}");
        // The comparisons left null are listed with their reasons; with
        // none left null there is no list.
        let why = done.null_reasons.expect("two comparisons are null");
        assert_eq!(
            why.keys().copied().collect::<Vec<_>>(),
            ["ln_gamma_rms_error", "t2_prime_gamma_rate"]
        );
        let full = Theory {
            ln_gamma_rms_error: Some(0.1),
            t2_prime_gamma_rate: Some(1.0),
            ..t
        };
        assert_eq!(compare(full, &s, &m).null_reasons, None);
    }
}
