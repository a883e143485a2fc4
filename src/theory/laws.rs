//! Closed forms for the classical laws (docs/theory.md §"Classical laws"):
//! the consensus law's slowest error rate, and why the distance law has none.

use super::{Saturation, Theory};
use crate::avoidance::strategy::Strategy;
use crate::control::classical::LawChoice;
use crate::control::enclosing::{Frames, Law};
use crate::scenario::{DynamicsModel, Scenario};
use crate::target::TargetMotion;

/// The theory of a world flown by a classical law; `None` for the paper's
/// law (the rest of `theory` covers it).
pub fn classical(s: &Scenario, saturation: Option<Saturation>) -> Option<Theory> {
    let none = |reason: String| Theory {
        saturation,
        ..Theory::none(reason)
    };
    match &s.control_law {
        LawChoice::Aranda => None,
        LawChoice::Distance { .. } => Some(none(
            "distance law: locally exponentially stable near an infinitesimally rigid shape only, with undesired equilibria (reflections, collapsed shapes); no closed-form rate (the bench measures how often it ends in a wrong shape)".into(),
        )),
        LawChoice::Consensus => Some(consensus(s).map_or_else(none, |(model, rate)| Theory {
            model: Some(model),
            gamma_rate: Some(rate),
            saturation,
            ..Theory::none("γ mixes the modes of the Laplacian: the rate is the slowest one's, reached once the faster have decayed")
        })),
    }
}

/// Consensus over the complete graph on M robots: with a target the errors
/// e_i = q_i − q_N − c_i obey ė = −K (L + I) e (eigenvalues K and K(M+1)),
/// without one the relative errors obey the same with L alone (λ₂ = M);
/// γ, a sum of squared errors, decays at twice the slowest rate.
fn consensus(s: &Scenario) -> Result<(String, f64), String> {
    if s.avoidance != Strategy::None {
        return Err(format!(
            "avoidance ({}) changes gains or commands, so no closed-form rate applies",
            s.avoidance.label()
        ));
    }
    if !matches!(s.dynamics, DynamicsModel::Integrator) {
        return Err("consensus law on rigid bodies: no closed-form rate is derived".into());
    }
    if matches!(s.controller.frames, Frames::Local { .. }) {
        return Err("consensus law in frames that disagree: it does not reach the shape".into());
    }
    if s.controller.max_speed.is_some() || s.sensing_noise.is_some() {
        return Err("max_speed or sensing noise: the linear model does not hold".into());
    }
    let moving = !matches!(s.target, TargetMotion::Static(_) | TargetMotion::None);
    if moving && !s.controller.target_feedforward {
        return Err("a moving target without feed-forward leaves a lag the rate does not describe".into());
    }
    let m = s.robot_count() as f64;
    // The error modes' eigenvalues: L + I has 1 and M + 1 (with a target),
    // the relative errors' L has M (without one).
    let (lambdas, what, slowest): (&[f64], &str, &str) = match s.law {
        Law::Enclosing => (&[1.0, m + 1.0], "λ(L + I) ∈ {1, M + 1}", "λ_min(L + I) = 1"),
        Law::FormationOnly => (&[m], "λ₂(L) = M", "λ₂(L) = M"),
    };
    let k = s.controller.gain;
    Ok(match s.control_stride {
        None => (
            format!("integrator, continuous control, consensus law over the complete graph: slowest error rate K·{slowest}, γ ~ e^(−2K·λ·t)"),
            2.0 * k * lambdas[0],
        ),
        Some(stride) => {
            let h = stride as f64 * s.dt;
            // Each mode is multiplied by 1 − K·λ·h per held period; the
            // slowest is the one of largest modulus (the fast mode K(M+1)
            // overtakes the slow one once K·h·(M + 2) > 2).
            let rho = lambdas.iter().map(|l| (1.0 - k * l * h).abs()).fold(0.0, f64::max);
            if rho == 0.0 {
                return Err(format!("consensus law, zero-order hold at h = {h} s: deadbeat (K·λ·h = 1), every error vanishes in one period; no exponential rate"));
            }
            if rho >= 1.0 {
                return Err(format!("consensus law, zero-order hold at h = {h} s: a mode is multiplied by {rho} ≥ 1 per period, the sampled loop does not converge"));
            }
            (
                format!("integrator, zero-order hold at h = {h} s, consensus law over the complete graph: each mode × (1 − K·λ·h) per period, {what}; the slowest is the largest |1 − K·λ·h|"),
                -2.0 * rho.ln() / h,
            )
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The consensus octahedron (integrator, K = 1, 6 robots, law (6),
    /// static target): a rate of 2K·λ_min(L + I) = 2, and the run's
    /// saturation is passed through, as on the branch with no rate
    /// (the distance law).
    #[test]
    fn classical_laws_keep_the_saturation() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/laws/octahedron_consensus.ron");
        let mut s = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let sat = Saturation {
            rotor_fraction: 0.25,
            tilt_fraction: 0.5,
        };
        let th = classical(&s, Some(sat)).expect("a classical law");
        assert_eq!(th.gamma_rate, Some(2.0));
        assert_eq!(th.saturation, Some(sat));
        s.control_law = LawChoice::Distance { edges: vec![(0, 1)] };
        let th = classical(&s, Some(sat)).expect("a classical law");
        assert_eq!((th.gamma_rate, th.saturation), (None, Some(sat)));
    }
}
