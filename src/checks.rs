//! Scenario assertions (`expect: (...)` in a world file), checked against a
//! finished run: this is how a user's CI gates on a world
//! (`dronesim worlds/my_case.ron` exits 1 when one fails).

use crate::contacts::Contacts;
use crate::error::compact;
use crate::metrics::tracker::Metrics;
use crate::scenario::Expectations;
use serde::Serialize;

/// One checked expectation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The world-file field name.
    pub name: &'static str,
    /// Evaluated and met; an expectation that could not be evaluated has
    /// not passed.
    pub passed: bool,
    /// What was required and what was measured (or why nothing could be).
    pub detail: String,
    /// `false`: the run gave nothing to evaluate it on (it ended non-finite,
    /// or the measure does not exist, e.g. a separation with one robot).
    pub evaluated: bool,
}

/// What a run produced that expectations look at.
#[derive(Debug, Clone)]
pub struct Observed<'a> {
    pub metrics: &'a Metrics,
    pub contacts: Option<&'a Contacts>,
    /// s
    pub simulated_time: f64,
    /// Why the run's state cannot be trusted (it ended non-finite at
    /// some t): then no expectation is evaluated.
    pub diverged: Option<String>,
}

/// Checks every set expectation against the run (measured numbers printed
/// compactly, 6 significant digits).
pub fn evaluate(e: &Expectations, r: &Observed) -> Vec<Verdict> {
    let mut unmeasured: Vec<(&'static str, &'static str)> = Vec::new();
    let s = r.metrics;
    let mut out = Vec::new();
    let mut push = |name, passed, detail: String| {
        out.push(Verdict {
            name,
            passed,
            detail,
            evaluated: true,
        })
    };
    if let Some(t) = e.converged_by {
        let detail = match s.time_to_converge {
            Some(tc) => format!(
                "settle (γ < 1e-6 γ₀ from then to the end) by {t} s: settled at {} s",
                compact(tc)
            ),
            None => format!(
                "settle (γ < 1e-6 γ₀ from then to the end) by {t} s: did not settle in {} s (final γ/γ₀ = {})",
                compact(r.simulated_time),
                compact(if s.gamma_initial > 0.0 {
                    s.gamma_final / s.gamma_initial
                } else {
                    0.0
                })
            ),
        };
        push("converged_by", s.time_to_converge.is_some_and(|tc| tc <= t), detail);
    }
    if let Some(ratio) = e.final_gamma_ratio_below {
        let got = if s.gamma_initial > 0.0 {
            s.gamma_final / s.gamma_initial
        } else {
            0.0
        };
        push(
            "final_gamma_ratio_below",
            got <= ratio,
            format!("γ_final/γ₀ ≤ {ratio}: got {}", compact(got)),
        );
    }
    if let Some(d) = e.min_separation_above {
        match s.min_inter_robot_distance {
            Some(got) => push(
                "min_separation_above",
                got > d,
                format!("min robot–robot distance > {d} m: got {} m", compact(got)),
            ),
            None => unmeasured.push((
                "min_separation_above",
                "no robot–robot distance was measured (fewer than two robots, or no recorded row)",
            )),
        }
    }
    if let Some(d) = e.min_target_distance_above {
        match s.min_robot_target_distance {
            Some(got) => push(
                "min_target_distance_above",
                got > d,
                format!("min robot–target distance > {d} m: got {} m", compact(got)),
            ),
            None => unmeasured.push((
                "min_target_distance_above",
                "no robot–target distance was measured (no recorded row)",
            )),
        }
    }
    if e.no_contacts {
        let (rr, rt) = r.contacts.map_or((0, 0), |c| (c.robot_robot, c.robot_target));
        push(
            "no_contacts",
            rr + rt == 0,
            format!("no contacts: got {rr} robot–robot and {rt} robot–target"),
        );
    }
    if let Some(t) = e.target_inside_hull_after {
        let outside = s.hull_first_outside;
        let detail = match outside {
            Some(at) => format!(
                "target inside the robots' convex hull from {t} s: outside at t = {} s",
                compact(at)
            ),
            None => format!("target inside the robots' convex hull from {t} s: inside at every recorded row"),
        };
        push("target_inside_hull_after", outside.is_none(), detail);
    }
    if let Some(v) = e.max_peak_speed {
        push(
            "max_peak_speed",
            s.peak_speed <= v,
            format!("peak speed ≤ {v} m/s: got {} m/s", compact(s.peak_speed)),
        );
    }
    out.extend(
        unmeasured
            .into_iter()
            .map(|(name, why)| not_evaluated(name, why.to_string())),
    );
    if let Some(why) = &r.diverged {
        // Whatever was measured before the state went bad is not the run's.
        for v in &mut out {
            *v = not_evaluated(v.name, format!("the run {why}"));
        }
    }
    out
}

fn not_evaluated(name: &'static str, why: String) -> Verdict {
    Verdict {
        name,
        passed: false,
        detail: format!("not evaluated: {why}"),
        evaluated: false,
    }
}
