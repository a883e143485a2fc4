//! The `comms` section → [`CommsParams`] (docs/communication.md): ranges,
//! loss, latencies and rates checked and located, and the delayed model's
//! stability (`theory::delay`): a sampled controller acting on
//! measurements m whole periods old diverges when K h ≥ 2 sin(π/(4m+2))
//! (rejected, as K h ≥ 2 is without delay) and rings when K d > 1/e.

use super::validate::Checker;
use crate::avoidance::strategy::Strategy;
use crate::comms::params::{CommsParams, KnowledgeLaw, Loss, Radio, Relay};
use crate::config::comms::{CommsFile, KnowledgeLawFile, LossFile, RelayFile};
use crate::control::enclosing::{ControllerParams, Law};
use crate::error::{compact, num, InputError};
use crate::theory::delay;

/// What the rest of the world decided that `comms` depends on.
pub struct Context<'a> {
    /// Physics step (s).
    pub dt: f64,
    /// Physics steps per control update (`None`: continuous control).
    pub control_stride: Option<usize>,
    /// The validated controller (its gain bounds the delay).
    pub controller: &'a ControllerParams,
    /// Law (6) or (23).
    pub law: Law,
    /// The world's avoidance (some are not modelled with comms).
    pub avoidance: &'a Strategy,
    /// `controller.law` is the paper's (the one `comms` implements).
    pub paper_law: bool,
}

/// Validates `comms` (absent: `None`, the all-to-all instantaneous
/// knowledge of today); warnings go to `warnings`.
pub fn validate(
    c: &Checker,
    file: Option<&CommsFile>,
    ctx: &Context,
    warnings: &mut Vec<String>,
) -> Result<Option<CommsParams>, InputError> {
    let Some(f) = file else { return Ok(None) };
    let Some(stride) = ctx.control_stride else {
        return Err(c.err(
            &["comms"],
            "`comms` needs a sampled controller (robots exchange messages at control updates), but `control_rate` is unset (continuous RK4 control)".into(),
            "set e.g. `control_rate: 100.0`",
        ));
    };
    if ctx.law != Law::Enclosing {
        return Err(c.err(
            &["comms"],
            "`comms` is implemented for the enclosing law (6), but this world has `target: None` (law 23)".into(),
            "give the world a target, or remove `comms`",
        ));
    }
    if !ctx.paper_law {
        return Err(c.err(
            &["comms"],
            "`comms` runs the paper's law (or its neighbour-only variant, `comms.law`) on what each robot knows; another `controller.law` is not modelled with it".into(),
            "remove `controller.law`, or `comms`",
        ));
    }
    if *ctx.avoidance != Strategy::None {
        return Err(c.err(
            &["comms"],
            "`comms` with collision avoidance is not modelled: the avoidance layer reads every robot's true position, which the robots do not know here".into(),
            "use `avoidance: None` with `comms`",
        ));
    }
    if ctx.controller.cyclic_pursuit != 0.0 {
        return Err(c.err(
            &["comms"],
            "`comms` with cyclic pursuit is not modelled (the pursued robot may be unknown)".into(),
            "set `controller.cyclic_pursuit: 0.0` with `comms`",
        ));
    }
    let h = stride as f64 * ctx.dt;
    let sensing_range = c.positive(&["comms", "sensing_range"], "comms.sensing_range", "m", f.sensing_range)?;
    let latency = c.non_negative(
        &["comms", "sensing_latency"],
        "comms.sensing_latency",
        "s",
        f.sensing_latency,
    )?;
    let delay_updates = if latency == 0.0 {
        0
    } else {
        periods(c, &["comms", "sensing_latency"], "`comms.sensing_latency`", latency, h)?
    };
    let radio = match &f.radio {
        None => None,
        Some(r) => {
            let range = c.positive(&["comms", "radio", "range"], "comms.radio.range", "m", r.range)?;
            let loss = match r.loss {
                LossFile::Bernoulli(p) => Loss::Bernoulli(probability(c, "Bernoulli(p)", p)?),
                LossFile::Distance(p0, p1) => Loss::Distance {
                    p0: probability(c, "Distance(p0, …)", p0)?,
                    at_range: probability(c, "Distance(…, p_at_range)", p1)?,
                },
            };
            let field = ["comms", "radio", "latency", "fixed"];
            let fixed = c.non_negative(&field, "comms.radio.latency.fixed", "s", r.latency.fixed)?;
            if fixed < ctx.dt * (1.0 - 1e-9) {
                return Err(c.err(
                    &field,
                    format!(
                        "`comms.radio.latency.fixed` = {} s is below the physics step dt = {} s: no message can arrive faster than one step",
                        num(fixed),
                        num(ctx.dt)
                    ),
                    &format!("use a latency ≥ {} s (Crazyswarm measured 8–26 ms)", num(ctx.dt)),
                ));
            }
            let jitter = c.non_negative(
                &["comms", "radio", "latency", "jitter"],
                "comms.radio.latency.jitter",
                "s",
                r.latency.jitter,
            )?;
            let rate = c.positive(&["comms", "radio", "rate"], "comms.radio.rate", "Hz", r.rate)?;
            let broadcast_stride = periods(
                c,
                &["comms", "radio", "rate"],
                "the broadcast period 1/comms.radio.rate",
                1.0 / rate,
                h,
            )?;
            Some(Radio {
                range,
                loss,
                latency_fixed: fixed,
                latency_jitter: jitter,
                broadcast_stride,
                seed: r.seed,
            })
        }
    };
    let relay = match f.relay {
        RelayFile::None => {
            if radio.is_some() {
                warnings.push(format!(
                    "{}: a radio with `relay: None` carries nothing: each robot uses only what it senses (G_c is still measured); use `relay: Flood()` to forward",
                    c.loc.locate(&["comms", "radio"])
                ));
            }
            Relay::None
        }
        RelayFile::Flood { max_age } => {
            if radio.is_none() {
                return Err(c.err(
                    &["comms", "relay"],
                    "`relay: Flood` needs a radio to forward over, but `comms.radio` is unset".into(),
                    "add e.g. `radio: Some((range: 4.0))`, or use `relay: None`",
                ));
            }
            let max_age = c.positive(&["comms", "relay", "max_age"], "comms.relay.max_age", "s", max_age)?;
            // Entries older than max_age are forgotten: a sensed one is
            // already `sensing_latency` old, a relayed one at least one hop
            // (the radio's fixed latency) older.
            let hop = radio.as_ref().map_or(0.0, |r| r.latency_fixed);
            if max_age < latency + hop {
                return Err(c.err(
                    &["comms", "relay", "max_age"],
                    format!(
                        "`max_age` = {} s forgets every relayed entry on arrival: a relayed position is at least sensing_latency + one hop = {} s old",
                        num(max_age),
                        compact(latency + hop)
                    ),
                    &format!(
                        "use max_age ≥ {} s (a few hops: e.g. {} s), or `relay: None` to use only what each robot senses",
                        compact(latency + hop),
                        compact(latency + 4.0 * hop)
                    ),
                ));
            }
            Relay::Flood { max_age }
        }
    };
    if delay_updates > 0 {
        let k = ctx.controller.gain;
        let kh = k * h;
        let limit = delay::sampled_limit(delay_updates);
        let field = ["comms", "sensing_latency"];
        if kh >= limit {
            return Err(c.err(
                &field,
                format!(
                    "the delayed sampled controller diverges: with measurements m = {delay_updates} control periods old, e[k+1] = e[k] − K·h·e[k−m] needs K·h < 2 sin(π/(4m+2)) = {}, but K·h = {}",
                    compact(limit),
                    compact(kh)
                ),
                &format!(
                    "lower controller.gain below {} 1/s, or the latency (continuous limit: K·d < π/2)",
                    compact(limit / h)
                ),
            ));
        }
        let d = delay_updates as f64 * h;
        if k * d > 1.0 / std::f64::consts::E {
            warnings.push(format!(
                "{}: K·d = {} > 1/e: with measurements {} s old every error oscillates as it decays (the rightmost root of s + K e^(−sd) = 0 is complex); K·d < π/2 = 1.571 keeps it stable",
                c.loc.locate(&field),
                compact(k * d),
                compact(d)
            ));
        }
    }
    Ok(Some(CommsParams {
        sensing_range,
        sensing_delay_updates: delay_updates,
        radio,
        relay,
        law: match f.law {
            KnowledgeLawFile::Known => KnowledgeLaw::Known,
            KnowledgeLawFile::Neighbours => KnowledgeLaw::Neighbours,
        },
    }))
}

fn probability(c: &Checker, what: &str, p: f64) -> Result<f64, InputError> {
    if p.is_finite() && (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err(c.err(
            &["comms", "radio", "loss"],
            format!("the loss probability {what} must be in [0, 1], got {}", num(p)),
            "give a probability between 0 (no loss) and 1 (every message lost)",
        ))
    }
}

/// The longest delay modelled, in control periods (100 s at 100 Hz): the
/// knowledge layer keeps this many updates of history per robot.
pub const MAX_PERIODS: usize = 10_000;

/// A duration as a whole number (≥ 1) of control periods h.
fn periods(c: &Checker, field: &[&str], what: &str, period: f64, h: f64) -> Result<usize, InputError> {
    let k = (period / h).round();
    if !k.is_finite() || k > MAX_PERIODS as f64 {
        return Err(c.err(
            field,
            format!(
                "{what} = {} s is {} control periods of {} s; at most {MAX_PERIODS} are modelled (each robot keeps that many updates of history)",
                num(period),
                compact(period / h),
                compact(h)
            ),
            &format!("use a delay of at most {} s at this control rate", compact(MAX_PERIODS as f64 * h)),
        ));
    }
    if k < 1.0 || (k * h - period).abs() > 1e-9 * period.max(h) {
        return Err(c.err(
            field,
            format!(
                "{what} = {} s is not a whole multiple of the control period {} s",
                num(period),
                num(h)
            ),
            "robots act at control updates: choose k control periods for a whole k ≥ 1",
        ));
    }
    Ok(k as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::validate::InFile;
    use std::path::Path;

    /// `validate` at control period h = 0.01 s (dt 0.01 s, stride 1) and
    /// gain `gain` for the comms section `text`.
    fn check(gain: f64, text: &str) -> Result<Option<CommsParams>, InputError> {
        let source = format!("(comms: {text})");
        let loc = InFile {
            path: Path::new("w.ron"),
            source: &source,
        };
        let c = Checker { loc: &loc };
        let f: CommsFile = ron::from_str(text).unwrap();
        let controller = ControllerParams::law_only(gain);
        let ctx = Context {
            dt: 0.01,
            control_stride: Some(1),
            controller: &controller,
            law: Law::Enclosing,
            avoidance: &Strategy::None,
            paper_law: true,
        };
        let mut warnings = Vec::new();
        let r = validate(&c, Some(&f), &ctx, &mut warnings);
        assert!(warnings.is_empty(), "{warnings:?}");
        r
    }

    /// The delay bound K h < 2 sin(π/(4m+2)) is checked here for delayed
    /// measurements only (m ≥ 1): one period old (m = 1) it is
    /// 2 sin(π/6) = 1, so K h = 150 · 0.01 = 1.5 is refused; undelayed
    /// (m = 0) the sampled law's own K h < 2 is the world's check
    /// (`world::sampled_stability`, which runs first), so even K h = 2.5
    /// passes here without a "measurements m = 0 periods old" error.
    #[test]
    fn the_delay_bound_is_checked_only_for_delayed_measurements() {
        let e = check(150.0, "(sensing_latency: 0.01)").unwrap_err();
        assert!(e.to_string().contains("measurements m = 1 control periods old"), "{e}");
        let p = check(250.0, "(sensing_latency: 0.0)").unwrap().unwrap();
        assert_eq!(p.sensing_delay_updates, 0);
    }
}
