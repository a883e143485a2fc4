//! `WorldFile` (the serde mirror) → [`Scenario`]: the one place a
//! scenario is built, for world files and benchmark trials alike.

use super::validate::{Checker, Locate};
use super::{DynamicsModel, Scenario};
use crate::aero::field::AeroConfig;
use crate::avoidance::strategy::Strategy;
use crate::config::defaults;
use crate::config::world::*;
use crate::control::enclosing::{ControllerParams, Law};
use crate::error::{compact, InputError};
use crate::physics::rigid_world::{EngineSettings, DEFAULT_PREDICTION_DISTANCE, DEFAULT_SOLVER_ITERATIONS};

/// Longest world name (bytes): it names a directory, and file systems
/// allow 255 bytes per name (the staging directory adds a suffix).
pub const MAX_NAME_BYTES: usize = 200;

/// Validates a world; errors are located by `loc`. The steps run in a
/// fixed order (the first failing one names the error), one job each.
pub fn validate(f: &WorldFile, loc: &dyn Locate) -> Result<Scenario, InputError> {
    let c = Checker { loc };
    check_name(&c, &f.name)?;
    let (duration, dt) = c.duration_and_dt(f.duration, f.dt)?;
    let (dynamics, engine) = dynamics(&c, &f.dynamics, dt)?;
    let control_stride = control_stride(&c, f.control_rate, &dynamics, dt)?;
    let mut controller = c.controller(&f.controller, matches!(f.target, TargetFile::None))?;
    let robots = c.robots(&f.robots)?;
    let target = c.target(&f.target)?;
    let law = if target.exists() {
        Law::Enclosing
    } else {
        Law::FormationOnly
    };
    let (offsets, shape) = c.formation(&f.formation, robots.len(), target.exists())?;
    controller.pursuit_order = c.pursuit_order(&f.controller.pursuit_order, &shape, offsets.len())?;
    let control_law = c.law(&f.controller, &offsets, target.exists())?;
    let record_stride = record_stride(&c, f.record.every, dt)?;
    let comm_radius = match f.comm_radius {
        Some(r) => Some(c.positive(&["comm_radius"], "comm_radius", "m", r)?),
        None => None,
    };
    let robot_radius = robot_radius(&c, &dynamics, f.robot_radius)?;
    let target_radius = c.positive(&["target_radius"], "target_radius", "m", f.target_radius)?;
    let noise = sensing_noise(&c, f.sensing.noise_std, control_stride)?;
    let aero = recording_and_aero(&c, f, &dynamics, dt)?;
    let expect = c.expectations(&f.expect, robot_radius.is_some(), target.exists())?;
    let avoidance = c.avoidance(&f.avoidance, robot_radius.is_some(), control_stride.is_some())?;
    let flown = Flown {
        dynamics: &dynamics,
        controller: &controller,
        law,
        control_law: &control_law,
        robots: offsets.len(),
        control_period: control_stride.map(|k| k as f64 * dt),
        avoidance: &avoidance,
    };
    let mut warnings = stability_warnings(&c, f.control_rate.is_some(), &flown)?;
    warnings.extend(aero_warning(&c, aero.as_ref()));
    let on_contact = on_contact(f.on_contact, &dynamics);
    let comms_ctx = super::comms::Context {
        dt,
        control_stride,
        controller: &controller,
        law,
        avoidance: &avoidance,
        paper_law: matches!(control_law, crate::control::classical::LawChoice::Aranda),
    };
    let comms = super::comms::validate(&c, f.comms.as_ref(), &comms_ctx, &mut warnings)?;
    let golden_tolerance = match f.golden.tolerance {
        Some(t) => Some(c.non_negative(&["golden", "tolerance"], "golden.tolerance", "", t)?),
        None => None,
    };
    Ok(Scenario {
        name: f.name.clone(),
        duration,
        dt,
        control_stride,
        dynamics,
        controller,
        law,
        control_law,
        assume_common_frame: matches!(
            f.controller.law,
            LawFile::Consensus {
                assume_common_frame: true
            }
        ),
        offsets,
        target,
        target_radius,
        robot_radius,
        robots,
        record_stride,
        record_attitude: f.record.attitude,
        replay: f.record.replay,
        comm_radius,
        sensing_noise: (noise > 0.0).then_some((noise, f.sensing.seed)),
        stop_on_collision: f.stop_on_collision || on_contact == super::OnContact::Crash,
        on_contact,
        expect,
        avoidance,
        count_predictions: f.count_predictions,
        warnings,
        golden_tolerance,
        aero,
        engine,
        record_aero: f.record.aero,
        overrides: Vec::new(),
        comms,
    })
}

/// `name` names a directory (out/<name>/): a plain file name.
fn check_name(c: &Checker, name: &str) -> Result<(), InputError> {
    if name.is_empty()
        || name.contains(['/', '\\'])
        || name == "."
        || name == ".."
        || name.chars().any(char::is_control)
        || name.len() > MAX_NAME_BYTES
    {
        return Err(c.err(
            &["name"],
            format!(
                "`name` must be a plain file name of at most {MAX_NAME_BYTES} bytes without control characters (it names out/<name>/), got \"{}\"",
                name.escape_debug()
            ),
            "use letters, digits, '-' or '_'",
        ));
    }
    Ok(())
}

/// `dynamics`: the integrator, or a rigid vehicle whose drag fits the step,
/// with the engine settings it chose.
fn dynamics(c: &Checker, d: &DynamicsFile, dt: f64) -> Result<(DynamicsModel, EngineSettings), InputError> {
    Ok(match d {
        DynamicsFile::Integrator => (DynamicsModel::Integrator, EngineSettings::default()),
        DynamicsFile::Rigid {
            vehicle,
            solver_iterations,
            ccd,
            prediction_distance,
        } => {
            let (vehicle_path, vehicle) = c.vehicle(&["dynamics", "vehicle"], vehicle)?;
            c.drag_fits_step(&["dynamics", "vehicle"], &vehicle_path, &vehicle, dt)?;
            let engine = engine_settings(c, *solver_iterations, *ccd, *prediction_distance)?;
            (DynamicsModel::Rigid { vehicle_path, vehicle }, engine)
        }
    })
}

/// Largest `dynamics.solver_iterations`: a generous cap (the step's cost
/// grows with it: 8 was +19–23 % whole-process time on 64–512 drones,
/// docs/performance.md, "Engine settings").
pub const MAX_SOLVER_ITERATIONS: u64 = 64;

/// Largest `dynamics.prediction_distance` (m).
pub const MAX_PREDICTION_DISTANCE: f64 = 1.0;

/// `Rigid(solver_iterations, ccd, prediction_distance)`: each optional, in range.
fn engine_settings(
    c: &Checker,
    solver_iterations: Option<u64>,
    ccd: Option<bool>,
    prediction_distance: Option<f64>,
) -> Result<EngineSettings, InputError> {
    if let Some(n) = solver_iterations {
        if !(1..=MAX_SOLVER_ITERATIONS).contains(&n) {
            return Err(c.err(
                &["dynamics", "solver_iterations"],
                format!("`dynamics.solver_iterations` must be a whole number from 1 to {MAX_SOLVER_ITERATIONS}, got {n}"),
                &format!(
                    "rapier's default is {DEFAULT_SOLVER_ITERATIONS} (remove the field to keep it); fewer is cheaper but integrates the flight more coarsely (docs/performance.md)"
                ),
            ));
        }
    }
    if let Some(d) = prediction_distance {
        if !(d.is_finite() && d > 0.0 && d <= MAX_PREDICTION_DISTANCE) {
            return Err(c.err(
                &["dynamics", "prediction_distance"],
                format!(
                    "`dynamics.prediction_distance` must be a number > 0 and ≤ {MAX_PREDICTION_DISTANCE} m, got {}",
                    crate::error::num(d)
                ),
                &format!(
                    "rapier's default is {DEFAULT_PREDICTION_DISTANCE} m (remove the field to keep it); 0.002 m builds contacts only near touch"
                ),
            ));
        }
    }
    Ok(EngineSettings {
        solver_iterations: solver_iterations.map(|n| n as usize),
        ccd,
        prediction_distance,
    })
}

/// The control period in physics steps; `None`: continuous control (the
/// integrator without `control_rate`). Rigid worlds default to
/// `defaults::RIGID_CONTROL_RATE`.
fn control_stride(
    c: &Checker,
    control_rate: Option<f64>,
    dynamics: &DynamicsModel,
    dt: f64,
) -> Result<Option<usize>, InputError> {
    Ok(match (control_rate, dynamics) {
        (None, DynamicsModel::Integrator) => None,
        (rate, _) => {
            let hz = rate.unwrap_or(defaults::RIGID_CONTROL_RATE);
            c.positive(&["control_rate"], "control_rate", "Hz", hz)?;
            Some(c.stride(&["control_rate"], "control period 1/control_rate", 1.0 / hz, dt)?)
        }
    })
}

/// The robots' radius: the vehicle's for rigid bodies, `robot_radius` (if
/// given) for the integrator.
fn robot_radius(c: &Checker, dynamics: &DynamicsModel, given: Option<f64>) -> Result<Option<f64>, InputError> {
    Ok(match (dynamics, given) {
        (DynamicsModel::Rigid { .. }, Some(_)) => {
            return Err(c.err(
                &["robot_radius"],
                "`robot_radius` is for the Integrator; rigid robots take `radius` from their vehicle file".into(),
                "remove robot_radius or edit the vehicle file",
            ))
        }
        (DynamicsModel::Rigid { vehicle, .. }, None) => Some(vehicle.radius),
        (DynamicsModel::Integrator, Some(r)) => Some(c.positive(&["robot_radius"], "robot_radius", "m", r)?),
        (DynamicsModel::Integrator, None) => None,
    })
}

/// `sensing.noise_std` (m): finite, ≥ 0, and only with a sampled controller.
fn sensing_noise(c: &Checker, noise: f64, control_stride: Option<usize>) -> Result<f64, InputError> {
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(c.err(
            &["sensing", "noise_std"],
            format!(
                "`sensing.noise_std` must be a finite number ≥ 0 m, got {}",
                crate::error::num(noise)
            ),
            "use 0 for exact sensing",
        ));
    }
    if noise > 0.0 && control_stride.is_none() {
        return Err(c.err(
            &["sensing", "noise_std"],
            "sensing noise needs a sampled controller, but `control_rate` is unset (continuous RK4 control)".into(),
            "set e.g. `control_rate: 100.0`",
        ));
    }
    Ok(noise)
}

/// `aero` (rigid only) and the recording options that need rigid bodies or
/// an `aero` section.
fn recording_and_aero(
    c: &Checker,
    f: &WorldFile,
    dynamics: &DynamicsModel,
    dt: f64,
) -> Result<Option<AeroConfig>, InputError> {
    if f.record.attitude && matches!(dynamics, DynamicsModel::Integrator) {
        return Err(c.err(
            &["record", "attitude"],
            "`record.attitude` needs `dynamics: Rigid(...)`: a point integrator has no attitude".into(),
            "remove it or switch to rigid dynamics",
        ));
    }
    let aero = match (&f.aero, dynamics) {
        (None, _) => None,
        (Some(_), DynamicsModel::Integrator) => {
            return Err(c.err(
                &["aero"],
                "`aero` needs `dynamics: Rigid(...)`: a point integrator has no rotors, so there is no thrust to make a wake and no drag for wind to act through".into(),
                "remove `aero` or switch to rigid dynamics (e.g. a *_rigid.ron world)",
            ))
        }
        (Some(a), DynamicsModel::Rigid { vehicle_path, vehicle }) => Some(c.aero(a, vehicle_path, vehicle, dt)?),
    };
    if f.record.aero && aero.is_none() {
        return Err(c.err(
            &["record", "aero"],
            "`record.aero` needs an `aero` section (rigid dynamics with downwash or wind)".into(),
            "remove it or add e.g. `aero: (downwash: true)`",
        ));
    }
    Ok(aero)
}

/// What flies, as the stability checks need it.
struct Flown<'a> {
    dynamics: &'a DynamicsModel,
    controller: &'a ControllerParams,
    law: Law,
    control_law: &'a crate::control::classical::LawChoice,
    robots: usize,
    /// s; `None`: continuous control.
    control_period: Option<f64>,
    avoidance: &'a Strategy,
}

/// The sampled law's stability (when sampled), then the vehicle's loop at
/// that load: errors for what diverges, warnings for what is worth knowing.
fn stability_warnings(c: &Checker, rate_set: bool, w: &Flown) -> Result<Vec<String>, InputError> {
    let mut warnings = match w.control_period {
        Some(h) => sampled_stability(c, rate_set, w.controller, w.law, w.robots, h, w.avoidance)?,
        None => Vec::new(),
    };
    warnings.extend(super::vehicle_stability::check(
        c,
        w.control_law,
        w.dynamics,
        w.controller,
        w.law,
        w.robots,
        w.control_period,
        w.avoidance,
    )?);
    Ok(warnings)
}

/// `record.every` (s) in physics steps.
fn record_stride(c: &Checker, every: f64, dt: f64) -> Result<usize, InputError> {
    c.stride(
        &["record", "every"],
        "`record.every`",
        c.positive(&["record", "every"], "record.every", "s", every)?,
        dt,
    )
}

/// With downwash or wind on: the rigid theory neglects them.
fn aero_warning(c: &Checker, aero: Option<&AeroConfig>) -> Option<String> {
    let a = aero?;
    (a.downwash.is_some() || a.wind != crate::aero::wind::WindModel::None).then(|| {
        format!(
            "{}: aerodynamics on: `theory` (the rigid linearised loop) neglects downwash and wind, so γ can settle on a floor set by the sag they cause (docs/aero.md)",
            c.loc.locate(&["aero"])
        )
    })
}

/// What a contact does: `on_contact`, by default a crash for rigid bodies
/// and nothing for the integrator.
fn on_contact(given: Option<OnContactFile>, dynamics: &DynamicsModel) -> super::OnContact {
    match (given, dynamics) {
        (Some(OnContactFile::Crash), _) | (None, DynamicsModel::Rigid { .. }) => super::OnContact::Crash,
        (Some(OnContactFile::Continue), _) | (None, DynamicsModel::Integrator) => super::OnContact::Continue,
    }
}

/// Stability of the sampled law (docs/theory.md §2). Between control
/// updates the command is held, so with a period h each error of law (6)
/// is multiplied by 1 − K h per period (law (23): 1 − K(N−1) h): that is
/// exact for the single integrator, and a rigid vehicle only adds lag. A
/// factor K h ≥ 2 diverges and is rejected; K h = 1 is deadbeat (noted);
/// 1 < K h < 2 converges with every error changing sign each period, and is
/// a warning: R's constancy then depends on the start, (21) may be lost.
/// The largest gain counts: gain modulation with `factor` > 1 raises it;
/// sidestep turns the multiplier complex, 1 − K_i h (1 ± iλ); cyclic
/// pursuit adds K_p h (e^{iθ_k} − 1) on the pursuit modes θ_k = 2πk/M.
fn sampled_stability(
    c: &Checker,
    rate_set: bool,
    controller: &ControllerParams,
    law: Law,
    robots: usize,
    h: f64,
    avoidance: &Strategy,
) -> Result<Vec<String>, InputError> {
    let (m, what) = match law {
        Law::Enclosing => (1.0, "K"),
        Law::FormationOnly => (robots as f64, "K(N−1)"),
    };
    let k = controller.gain;
    let raise = match avoidance {
        Strategy::GainModulation(g) if g.factor > 1.0 => g.factor,
        _ => 1.0,
    };
    let f = k * raise * m * h;
    let field: &[&str] = if rate_set {
        &["control_rate"]
    } else {
        &["controller", "gain"]
    };
    let raised = if raise > 1.0 {
        format!(" (with gain modulation raising K by {raise})")
    } else {
        String::new()
    };
    if f >= 2.0 {
        return Err(c.err(
            field,
            format!(
                "the sampled controller diverges: {what}·h = {} ≥ 2{raised}, so every error is multiplied by 1 − {what}·h = {} each control period (h = {} s)",
                compact(f),
                compact(1.0 - f),
                compact(h)
            ),
            &format!(
                "use control_rate > {} Hz (≥ {} Hz for errors that do not alternate in sign), or controller.gain < {} 1/s",
                compact(k * raise * m / 2.0),
                compact(k * raise * m),
                compact(2.0 / (raise * m * h))
            ),
        ));
    }
    if let Strategy::GainModulation(g) = avoidance {
        let fy = k * g.factor * m * h;
        let modulus = ((1.0 - fy).powi(2) + (fy * g.sidestep).powi(2)).sqrt();
        if g.sidestep > 0.0 && modulus >= 1.0 {
            return Err(c.err(
                &["avoidance", "sidestep"],
                format!(
                    "the sampled sidestep diverges: a yielding robot's error is multiplied by 1 − K_i·h·(1 ± iλ), of modulus {} ≥ 1 (K_i·h = {}, λ = {})",
                    compact(modulus),
                    compact(fy),
                    g.sidestep
                ),
                &format!(
                    "stable needs K_i·h·(1 + λ²) < 2: lower sidestep below {} or raise control_rate",
                    compact((2.0 / fy - 1.0).max(0.0).sqrt())
                ),
            ));
        }
    }
    let kp = controller.cyclic_pursuit;
    if kp != 0.0 {
        // The pursuit modes θ_j = 2πj/N, j = 1 … N − 1 (θ = 0 is 1 − K m h
        // alone, checked above; law (23) has no such mode): mode θ is
        // multiplied by 1 + h (q + i r), q = −K m − K_p (1 − cos θ),
        // r = K_p sin θ, and decays iff |·|² < 1, i.e. 2q + h (q² + r²) < 0.
        // Decided in that form, not on the modulus, which rounds near 1 (K h,
        // K_p h below ε; a K_p < 0 nearly cancelling K m): this form does not.
        let modes: Vec<(f64, f64)> = (1..robots)
            .map(|j| {
                let theta = std::f64::consts::TAU * j as f64 / robots as f64;
                let q = -k * m - 2.0 * kp * (theta / 2.0).sin().powi(2);
                let r = kp * theta.sin();
                (2.0 * q + h * (q * q + r * r), (1.0 + h * q).hypot(h * r))
            })
            .collect();
        let rho = modes.iter().map(|&(_, rho)| rho).fold(0.0, f64::max);
        // NaN (K_p near +f64::MAX: q = −∞, growth −∞ + ∞) is refused too.
        if modes.iter().any(|&(growth, _)| growth.is_nan() || growth >= 0.0) {
            return Err(c.err(
                &["controller", "cyclic_pursuit"],
                format!(
                    "the sampled controller with cyclic pursuit diverges: its slowest error mode is multiplied by {} ≥ 1 each control period (h = {} s)",
                    compact(rho),
                    compact(h)
                ),
                "raise control_rate or lower |cyclic_pursuit| or controller.gain",
            ));
        }
    }
    let mut warnings = Vec::new();
    if f == 1.0 {
        warnings.push(format!(
            "{}: {what}·h = 1{raised}: deadbeat — for the single integrator every error vanishes in one control period (1 − {what}·h = 0), R stays constant and (21) holds",
            c.loc.locate(field),
        ));
    } else if f > 1.0 {
        warnings.push(format!(
            "{}: {what}·h = {}{raised}: every error is multiplied by 1 − {what}·h = {} each control period, so it changes sign every period. Whether R stays constant then depends on the start (it can flip by 180°), and inequality (21) and connectivity may be lost; {what}·h ≤ 1 (control_rate ≥ {} Hz) keeps R provably constant and (21); summary.json's rotation_stayed_constant says what happened",
            c.loc.locate(field),
            compact(f),
            compact(1.0 - f),
            compact(k * raise * m)
        ));
    }
    Ok(warnings)
}

#[cfg(test)]
mod tests {
    //! Issue 29 item 4 (round 6): the load-time checks of this file called
    //! directly, each against a hand-derived expectation.
    use super::*;
    use crate::aero::downwash::DownwashParams;
    use crate::aero::wind::WindModel;
    use crate::avoidance::gain_modulation::GainModulation;
    use crate::scenario::validate::InFile;
    use nalgebra::Vector3;
    use std::path::Path;

    /// Every field the checks locate is on its own line (1-based):
    /// control_rate 2, controller 3, avoidance 4, aero 5, sensing 6.
    const SRC: &str = "(name: \"w\",\n control_rate: 10.0,\n controller: (gain: 1.0, cyclic_pursuit: 1.0),\n avoidance: GainModulation(sidestep: 1.0),\n aero: (downwash: true),\n sensing: (noise_std: 0.1),\n)";

    fn checked<R>(f: impl FnOnce(&Checker) -> R) -> R {
        let loc = InFile {
            path: Path::new("w.ron"),
            source: SRC,
        };
        f(&Checker { loc: &loc })
    }

    fn gm(factor: f64, sidestep: f64) -> Strategy {
        Strategy::GainModulation(GainModulation {
            factor,
            sidestep,
            ..GainModulation::default()
        })
    }

    fn pursuit(gain: f64, kp: f64) -> ControllerParams {
        ControllerParams {
            cyclic_pursuit: kp,
            ..ControllerParams::law_only(gain)
        }
    }

    /// `sampled_stability` (rate not set: located at `controller.gain`, line 3).
    fn sampled(
        gain: f64,
        kp: f64,
        law: Law,
        robots: usize,
        h: f64,
        avoidance: &Strategy,
    ) -> Result<Vec<String>, String> {
        checked(|c| sampled_stability(c, false, &pursuit(gain, kp), law, robots, h, avoidance))
            .map_err(|e| e.to_string())
    }

    /// `sampled` refused at `controller` (line 3) by the cyclic-pursuit
    /// check; the message, for the caller's own checks.
    fn pursuit_refusal(gain: f64, kp: f64, law: Law, robots: usize, h: f64) -> String {
        let e = sampled(gain, kp, law, robots, h, &Strategy::None).expect_err("refused by the cyclic-pursuit check");
        assert!(e.starts_with("w.ron:3:"), "{e}");
        assert!(
            e.contains("the sampled controller with cyclic pursuit diverges: its slowest error mode is multiplied by "),
            "K {gain}, K_p {kp:e}, {law:?}, N {robots}: {e}"
        );
        e
    }

    /// Gain modulation with factor 2 doubles the K that counts: law (6),
    /// K = 1 1/s, h = 0.75 s gives K·h = 2·0.75 = 1.5 ∈ (1, 2): the
    /// sign-alternating warning, naming the raise, with 1 − K·h = −0.5 and
    /// the deadbeat rate K_raised = 2 Hz. Unraised (factor ignored) K·h
    /// would be 0.75: no warning.
    /// Kills 381:40 (guard → false), 381:49 (`>` → `==`, `<`), 390:27 (`>` → `<`).
    #[test]
    fn gain_modulation_above_one_raises_the_sampled_gain() {
        let w = sampled(1.0, 0.0, Law::Enclosing, 6, 0.75, &gm(2.0, 0.0)).unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].starts_with("w.ron:3:"), "{}", w[0]);
        assert!(
            w[0].contains("K·h = 1.5 (with gain modulation raising K by 2): every error is multiplied by 1 − K·h = -0.5 each control period"),
            "{}",
            w[0]
        );
        assert!(w[0].contains("(control_rate ≥ 2 Hz)"), "{}", w[0]);
    }

    /// A factor below 1 slows the yielding robot and does not lower the K
    /// that counts: K = 1, h = 1.5 gives K·h = 1.5 (warned, no "raising");
    /// taking the factor 0.5 would give 0.75 (no warning).
    /// Kills 381:40 (guard → true).
    #[test]
    fn gain_modulation_below_one_does_not_lower_the_sampled_gain() {
        let w = sampled(1.0, 0.0, Law::Enclosing, 6, 1.5, &gm(0.5, 0.0)).unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("K·h = 1.5: every error"), "{}", w[0]);
        assert!(!w[0].contains("raising"), "{}", w[0]);
    }

    /// Law (23) with M = 3 robots: K(N−1)·h = K·factor·M·h. K = 1, factor 2,
    /// h = 0.25: 1·2·3·0.25 = 1.5 (warned; deadbeat at K·2·3 = 6 Hz);
    /// h = 0.5: 3 ≥ 2, rejected with 1 − 3 = −2, help control_rate > 3 Hz
    /// (≥ 6 Hz) or gain < 2/(2·3·0.5) = 0.666667. Dividing by the factor
    /// (0.375, 0.75) or by M (0.1667, 0.333) gives neither.
    /// Kills 384:15 and 384:23 (`*` → `/`).
    #[test]
    fn formation_only_sampled_gain_is_k_times_factor_times_robots() {
        let w = sampled(1.0, 0.0, Law::FormationOnly, 3, 0.25, &gm(2.0, 0.0)).unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("K(N−1)·h = 1.5 (with gain modulation raising K by 2): every error is multiplied by 1 − K(N−1)·h = -0.5"),
            "{}",
            w[0]
        );
        assert!(w[0].contains("(control_rate ≥ 6 Hz)"), "{}", w[0]);
        let e = sampled(1.0, 0.0, Law::FormationOnly, 3, 0.5, &gm(2.0, 0.0)).unwrap_err();
        assert!(e.starts_with("w.ron:3:"), "{e}");
        assert!(
            e.contains("K(N−1)·h = 3 ≥ 2 (with gain modulation raising K by 2), so every error is multiplied by 1 − K(N−1)·h = -2 each control period (h = 0.5 s)"),
            "{e}"
        );
        assert!(
            e.contains("use control_rate > 3 Hz (≥ 6 Hz for errors that do not alternate in sign), or controller.gain < 0.666667 1/s"),
            "{e}"
        );
    }

    /// Sidestep: a yielding robot's error is multiplied by
    /// 1 − K_i h (1 ± iλ), |·|² = 1 − 2 K_i h + (K_i h)²(1 + λ²), < 1 iff
    /// K_i h (1 + λ²) < 2. Law (23), M = 4, K = 0.25, factor 0.5, h = 0.5:
    /// K_i h = 0.25·0.5·4·0.5 = 0.25, so the limit is λ < √7 = 2.645751:
    /// λ = 2.6 loads (K·h = 0.5, no warning), λ = 2.7 is refused at
    /// `avoidance` (line 4) with modulus √(0.75² + 0.675²) = 1.009022.
    /// Kills 413:20 (`*` → `+`: K_i h = 1.25), 413:31 (`*` → `+`: 2.125;
    /// `/`: 0.015625), 414:43 (`+` → `-`, `*`), 414:49 (`*` → `/`),
    /// 415:23 (`>` → `==`, `<`).
    #[test]
    fn sampled_sidestep_is_stable_below_k_h_one_plus_lambda_squared_two() {
        assert_eq!(
            sampled(0.25, 0.0, Law::FormationOnly, 4, 0.5, &gm(0.5, 2.6)),
            Ok(vec![])
        );
        let e = sampled(0.25, 0.0, Law::FormationOnly, 4, 0.5, &gm(0.5, 2.7)).unwrap_err();
        assert!(e.starts_with("w.ron:4:"), "{e}");
        assert!(
            e.contains("the sampled sidestep diverges: a yielding robot's error is multiplied by 1 − K_i·h·(1 ± iλ), of modulus 1.009022 ≥ 1 (K_i·h = 0.25, λ = 2.7)"),
            "{e}"
        );
        assert!(e.contains("lower sidestep below 2.645751 or raise control_rate"), "{e}");
    }

    /// Cyclic pursuit, law (6), N = 4 robots, K = 1, h = 0.1: mode θ_k =
    /// 2πk/4 is multiplied by 1 − K h + h K_p (e^{iθ_k} − 1). θ = π gives
    /// 0.9 − 0.2 K_p, θ = ±π/2 gives |0.9 − 0.1 K_p ± 0.1 i K_p| (< 1 for
    /// K_p < 9.95), θ = 0 gives 0.9; so the limit is K_p < 9.5: 9.4 loads
    /// (ρ = 0.98), 9.6 is refused with ρ = |0.9 − 1.92| = 1.02 at
    /// `controller` (line 3). Law (23) with M = 4, K = 0.25 has the same
    /// K·M·h = 0.1 and the same modes θ = π/2, π, 3π/2 (k ≥ 1): same limit.
    /// Round 6 (the lines before c8a51cd): kills 432:11 (`!=` → `==`),
    /// 432:28 (`>` → `==`, `<`), 433:20 (`*` → `+`, `/`), 437:51 (`*` → `+`,
    /// `/`), 437:62 (`/` → `%`, `*`), 438:35 (`+` → `*`), 438:39 (`*` → `+`, `/`).
    #[test]
    fn sampled_cyclic_pursuit_limit_is_set_by_the_alternating_mode() {
        for (law, gain) in [(Law::Enclosing, 1.0), (Law::FormationOnly, 0.25)] {
            assert_eq!(sampled(gain, 9.4, law, 4, 0.1, &Strategy::None), Ok(vec![]), "{law:?}");
            let e = pursuit_refusal(gain, 9.6, law, 4, 0.1);
            assert!(
                e.contains("multiplied by 1.02 ≥ 1 each control period (h = 0.1 s)"),
                "{law:?}: {e}"
            );
        }
    }

    /// Three robots, law (6), K = 1, h = 0.1: the pursuit modes θ = ±2π/3
    /// are complex, 1 − K h + h K_p (e^{iθ} − 1) = 0.9 − 0.15 K_p ± 0.0866 i K_p,
    /// so their imaginary part decides: |·|² < 1 iff 0.3 K_p² − 2.7 K_p − 1.9
    /// < 0, i.e. K_p < (2.7 + √9.57)/0.6 = 9.656. 9.6 loads; 9.7 is refused
    /// with the modulus |−0.555 + 0.840 i| = 1.0068 (without the imaginary
    /// part, 0.555, it would load).
    #[test]
    fn sampled_cyclic_pursuit_complex_modes_decide_with_three_robots() {
        assert_eq!(sampled(1.0, 9.6, Law::Enclosing, 3, 0.1, &Strategy::None), Ok(vec![]));
        let e = pursuit_refusal(1.0, 9.7, Law::Enclosing, 3, 0.1);
        let (re, im) = (0.9 - 0.15 * 9.7, 0.1 * 9.7 * (3.0f64.sqrt() / 2.0));
        assert_eq!(format!("{:.4}", (re * re + im * im).sqrt()), "1.0068");
        assert!(e.contains("its slowest error mode is multiplied by 1.0068"), "{e}");
    }

    /// A K_p so large that 2 K_p sin²(θ/2) overflows to ∞ makes the growth
    /// NaN (−∞ + ∞): refused, as its modulus (∞) says. (From c8a51cd to this
    /// fix a `max` over the modes dropped the NaN and accepted it; the old
    /// modulus check refused it.) Laws (6) and (23).
    #[test]
    fn a_cyclic_pursuit_gain_whose_modes_overflow_is_refused() {
        for (kp, law, n) in [(1e308, Law::Enclosing, 2), (1.5e308, Law::FormationOnly, 3)] {
            pursuit_refusal(1.0, kp, law, n, 0.1);
        }
    }

    /// The smallest positive gain (5e-324 1/s, accepted by `controller`)
    /// with h = 0.1 s: every multiplier is 1 − K·h·(…) with K·h > 0 (it
    /// rounds to 0 in f64), so nothing diverges — law (6) with one robot
    /// and pursuit, law (23) with two robots without pursuit, or with
    /// pursuit (its one mode θ = π: 1 − 0.2 = 0.8), and a sidestep of 0.
    /// (Round 6 it killed mutants that checked a mode whose multiplier then
    /// rounds to exactly 1; round 7 removed that rounding from the decision.)
    /// Law (6) with pursuit and two or more robots: the mode θ = 0 is
    /// multiplied by 1 − K h alone and decays for every K h ∈ (0, 2), also
    /// when 1 − K h rounds to 1 (K = 1e-20) or K h underflows (K = 5e-324);
    /// the pursuit modes decay too when K_p h is below ε (K = K_p = 1e-20).
    /// All were refused as diverging (ρ rounded to 1) until the decision
    /// moved to 2q + h (q² + r²) < 0 over the pursuit modes.
    #[test]
    fn the_smallest_positive_gain_is_stable() {
        let k = f64::from_bits(1);
        assert!(k > 0.0 && k * 0.1 == 0.0);
        assert_eq!(1.0 - 1e-20 * 0.1, 1.0, "1 − K h rounds to 1 at K = 1e-20");
        for gain in [k, 1e-20] {
            assert_eq!(
                sampled(gain, 1.0, Law::Enclosing, 2, 0.1, &Strategy::None),
                Ok(vec![]),
                "K {gain:e}"
            );
            assert_eq!(
                sampled(gain, 0.5, Law::Enclosing, 5, 0.1, &Strategy::None),
                Ok(vec![]),
                "K {gain:e}"
            );
        }
        assert_eq!(
            sampled(1e-20, 1e-20, Law::Enclosing, 3, 0.1, &Strategy::None),
            Ok(vec![])
        );
        assert_eq!(
            sampled(1e-20, -1e-20, Law::FormationOnly, 3, 0.1, &Strategy::None),
            Ok(vec![])
        );
        assert_eq!(sampled(k, 1.0, Law::Enclosing, 1, 0.1, &Strategy::None), Ok(vec![]));
        assert_eq!(sampled(k, 0.0, Law::FormationOnly, 2, 0.1, &Strategy::None), Ok(vec![]));
        assert_eq!(sampled(k, 1.0, Law::FormationOnly, 2, 0.1, &Strategy::None), Ok(vec![]));
        assert_eq!(sampled(k, 0.0, Law::Enclosing, 6, 0.1, &gm(0.5, 0.0)), Ok(vec![]));
    }

    fn downwash() -> DownwashParams {
        DownwashParams {
            air_density: 1.225,
            rotor_disk_area: 0.01,
            drag_area: 0.002,
            spread: 0.2,
            range: 1.0,
        }
    }

    /// The theory warning comes with downwash, with wind, with both, and
    /// not with neither or without `aero`; it is located at `aero` (line 5).
    /// Kills 338:5 (→ None), 339:27 (`||` → `&&`), 339:37 (`!=` → `==`).
    #[test]
    fn aero_warning_comes_with_downwash_or_wind() {
        let wind = WindModel::Constant(Vector3::new(1.0, 0.0, 0.0));
        let warn = |downwash: Option<DownwashParams>, wind: WindModel| {
            checked(|c| aero_warning(c, Some(&AeroConfig { downwash, wind })))
        };
        for w in [
            warn(Some(downwash()), WindModel::None),
            warn(None, wind),
            warn(Some(downwash()), wind),
        ] {
            let w = w.expect("warned");
            assert!(w.starts_with("w.ron:5:"), "{w}");
            assert!(
                w.contains("aerodynamics on: `theory` (the rigid linearised loop) neglects downwash and wind"),
                "{w}"
            );
        }
        assert_eq!(warn(None, WindModel::None), None);
        assert_eq!(checked(|c| aero_warning(c, None)), None);
    }

    /// A name is a plain file name of 1..=200 bytes: no separator, not `.`
    /// or `..`, no control character.
    /// Kills 116:9, 117:9, 118:9 (`||` → `&&`), 120:23 (`>` → `==`, `>=`).
    #[test]
    fn check_name_accepts_plain_names_up_to_200_bytes() {
        let ok = |n: &str| checked(|c| check_name(c, n)).is_ok();
        assert!(ok("paper_fig-3"));
        assert!(ok(&"a".repeat(200)));
        assert!(ok("..a"));
        for bad in ["", "a/b", "a\\b", ".", "..", "a\tb", "a\u{7f}"] {
            assert!(!ok(bad), "{bad:?} accepted");
        }
        assert!(!ok(&"a".repeat(201)));
        let e = checked(|c| check_name(c, "a/b")).unwrap_err().to_string();
        assert!(e.contains("at most 200 bytes") && e.contains("got \"a/b\""), "{e}");
    }

    /// Noise needs a sampled controller; zero noise needs nothing.
    /// Kills 248:14 (`>` → `<`).
    #[test]
    fn sensing_noise_needs_a_sampled_controller() {
        let noise = |n: f64, stride: Option<usize>| checked(|c| sensing_noise(c, n, stride)).map_err(|e| e.to_string());
        assert_eq!(noise(0.0, None), Ok(0.0));
        assert_eq!(noise(0.1, Some(10)), Ok(0.1));
        let e = noise(0.1, None).unwrap_err();
        assert!(
            e.starts_with("w.ron:6:") && e.contains("sensing noise needs a sampled controller"),
            "{e}"
        );
        assert!(noise(-0.1, Some(10)).is_err());
    }
}
