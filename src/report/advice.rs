//! What to try next, printed after a run's summary: advice the summary's
//! numbers support, each with the number that supports it.

use super::summary::Summary;
use crate::error::compact;
use crate::scenario::Scenario;
use crate::target::TargetMotion;

/// Advice for a finished run of `s` (empty when there is none).
pub fn advice(s: &Scenario, sum: &Summary) -> Vec<String> {
    let mut out = Vec::new();
    let moving = matches!(s.target, TargetMotion::Sinusoid { .. } | TargetMotion::Waypoints { .. });
    if moving && !s.controller.target_feedforward && sum.time_to_converge.is_none() {
        let floor = match sum.theory.gamma_floor_mean {
            Some(f) => format!(
                "the predicted floor of γ is {} on average{}",
                compact(f),
                sum.gamma_mean_last_third.map_or(String::new(), |m| format!(
                    " (measured over the last third: {})",
                    compact(m)
                ))
            ),
            None => "no model of this run predicts the floor".to_string(),
        };
        out.push(format!(
            "γ did not converge: the target moves and law (6) only chases its position, so γ settles on a floor ({floor}); set `controller.target_feedforward: true` (or --set controller.target_feedforward=true) to add the target's velocity to every command, and γ decays at 2K again"
        ));
    }
    out
}
