//! The load-time stability check of a rigid world's vehicle loop
//! (`vehicle::stability`), located at `controller.gain`: rejected when the
//! linearised closed loop diverges, warned within the gain margin.

use super::validate::Checker;
use super::DynamicsModel;
use crate::avoidance::strategy::Strategy;
use crate::control::classical::LawChoice;
use crate::control::enclosing::{ControllerParams, Law};
use crate::error::InputError;
use crate::vehicle::stability::{check as check_loop, Finding};

/// The consensus law with a target held over periods h: its error modes
/// (eigenvalues K and K(M + 1) of K(L + I)) are multiplied by 1 − K·h and
/// 1 − K(M + 1)·h per period; `world`'s sampled check covers the first,
/// this one the fast mode, which diverges at K(M + 1)·h ≥ 2 (for the single
/// integrator exactly; a rigid vehicle only adds lag).
fn consensus_fast_mode(c: &Checker, controller: &ControllerParams, robots: usize, h: f64) -> Result<(), InputError> {
    let lambda = robots as f64 + 1.0;
    let f = controller.gain * lambda * h;
    if f >= 2.0 {
        return Err(c.err(
            &["controller", "gain"],
            format!(
                "the sampled consensus law diverges: its fast error mode (eigenvalue K(M + 1) of the complete graph's L + I, M = {robots}) is multiplied by 1 − K(M + 1)·h = {} each control period (h = {} s)",
                crate::error::compact(1.0 - f),
                crate::error::compact(h)
            ),
            &format!(
                "use controller.gain < {} 1/s or control_rate > {} Hz",
                crate::error::compact(2.0 / (lambda * h)),
                crate::error::compact(controller.gain * lambda / 2.0)
            ),
        ));
    }
    Ok(())
}

/// `Ok(Some(warning))` near the limit, `Err` when unstable; nothing for
/// the integrator (its sampled limit is checked in `world`) or for the
/// classical laws (whose per-error rate is not κ; see `theory::laws`).
#[allow(clippy::too_many_arguments)]
pub fn check(
    c: &Checker,
    control_law: &LawChoice,
    dynamics: &DynamicsModel,
    controller: &ControllerParams,
    law: Law,
    robots: usize,
    h: Option<f64>,
    avoidance: &Strategy,
) -> Result<Option<String>, InputError> {
    if let (LawChoice::Consensus, Some(h), Law::Enclosing) = (control_law, h, law) {
        consensus_fast_mode(c, controller, robots, h)?;
    }
    let (DynamicsModel::Rigid { vehicle, .. }, Some(h), LawChoice::Aranda) = (dynamics, h, control_law) else {
        return Ok(None);
    };
    let per_error = match law {
        Law::Enclosing => 1.0,
        Law::FormationOnly => robots as f64,
    };
    let raise = match avoidance {
        Strategy::GainModulation(g) if g.factor > 1.0 => g.factor,
        _ => 1.0,
    };
    let field = ["controller", "gain"];
    match check_loop(vehicle, controller.gain * raise, per_error, h) {
        Finding::Stable => Ok(None),
        Finding::NearLimit(msg) => Ok(Some(format!("{}: {msg}", c.loc.locate(&field)))),
        Finding::Unstable(msg, help) => Err(c.err(&field, msg, &help)),
    }
}

#[cfg(test)]
mod tests {
    //! Issue 29 item 4 (round 6): gain modulation's raise in the vehicle check.
    use super::*;
    use crate::avoidance::gain_modulation::GainModulation;
    use crate::scenario::validate::InFile;
    use std::path::{Path, PathBuf};

    /// The Crazyflie under law (6) at 100 Hz: its loop's limit is
    /// κ ≈ 12.9 1/s (`vehicle::stability`'s doc), so K = 5 is stable with
    /// margin (1.25·5 < 12.9) and κ = 20 diverges, reported as "K = 20 1/s".
    fn crazyflie_check(gain: f64, avoidance: &Strategy) -> Result<Option<String>, String> {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("vehicles/crazyflie.ron");
        let vehicle = crate::vehicle::params::load_vehicle(&path).expect("crazyflie");
        let dynamics = DynamicsModel::Rigid {
            vehicle_path: path,
            vehicle,
        };
        let src = "(\n controller: (gain: 1.0),\n)";
        let loc = InFile {
            path: Path::new("w.ron"),
            source: src,
        };
        let c = Checker { loc: &loc };
        check(
            &c,
            &LawChoice::Aranda,
            &dynamics,
            &ControllerParams::law_only(gain),
            Law::Enclosing,
            6,
            Some(0.01),
            avoidance,
        )
        .map_err(|e| e.to_string())
    }

    fn gm(factor: f64) -> Strategy {
        Strategy::GainModulation(GainModulation {
            factor,
            sidestep: 0.0,
            ..GainModulation::default()
        })
    }

    /// A factor 4 > 1 raises K = 5 to the diverging κ = 20; a factor 0.25
    /// < 1 leaves K = 20 diverging (it does not lower the largest gain).
    /// Kills 64:40 (guard → true, → false), 64:49 (`>` → `==`, `<`),
    /// 68:47 (`*` → `/`).
    #[test]
    fn gain_modulation_raises_but_never_lowers_the_vehicle_loop_gain() {
        assert_eq!(crazyflie_check(5.0, &Strategy::None), Ok(None));
        for (gain, avoidance) in [(5.0, gm(4.0)), (20.0, gm(0.25)), (20.0, Strategy::None)] {
            let e = crazyflie_check(gain, &avoidance).unwrap_err();
            assert!(e.starts_with("w.ron:2:"), "{e}");
            assert!(
                e.contains("cannot fly this gain") && e.contains("K = 20 1/s gives a per-period eigenvalue"),
                "{e}"
            );
        }
    }
}
