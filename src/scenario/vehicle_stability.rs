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
