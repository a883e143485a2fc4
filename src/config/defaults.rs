//! Every default of the file formats (worlds, suites), in one place: the
//! serde mirrors name these functions, and the validated types (avoidance
//! parameters, scenario) take their `Default`s from the same constants.
//! docs/reference.md's world-file reference lists the same numbers.

/// s, integration / physics step.
pub const DT: f64 = 1e-3;
/// m, the target's collision sphere.
pub const TARGET_RADIUS: f64 = 0.05;
/// 1/s, K_c.
pub const GAIN: f64 = 1.0;
/// s between trajectory rows.
pub const RECORD_EVERY: f64 = 0.01;
/// Hz, the controller rate of Rigid dynamics when a world names none.
pub const RIGID_CONTROL_RATE: f64 = 100.0;

/// Gain modulation: × nominal gain for the yielding robot (slows to a quarter).
pub const GM_FACTOR: f64 = 0.25;
/// Gain modulation: s the modulation lasts after the last prediction.
pub const GM_HOLD: f64 = 0.5;
/// Gain modulation: m added to 2r (robot–target: r + r_target) when predicting.
pub const GM_MARGIN: f64 = 0.05;
/// Gain modulation: sidestep λ; 0 is the paper's plain scalar modulation.
pub const GM_SIDESTEP: f64 = 0.0;
/// CBF: γ (1/s) of α(h) = γ h.
pub const CBF_GAMMA: f64 = 1.0;
/// CBF: m added to every safety distance.
pub const CBF_MARGIN: f64 = 0.05;

/// Aero: kg/m³, air density (ISA sea level).
pub const AIR_DENSITY: f64 = 1.225;
/// Aero: m, axial length of a rotor wake; beyond it the downwash force is
/// taken as zero (for a Crazyflie about 2 % of the upper drone's thrust
/// there, docs/aero.md).
pub const DOWNWASH_RANGE: f64 = 1.5;

/// Suites: m between any two agents of a drawn start (Box, Plane).
pub const START_MIN_DISTANCE: f64 = 0.5;
/// Suites: pairs swapped by a `Swap` start.
pub const SWAP_PAIRS: usize = 1;

// serde's `default = "…"` needs functions.
pub fn dt() -> f64 {
    DT
}
pub fn target_radius() -> f64 {
    TARGET_RADIUS
}
pub fn gain() -> f64 {
    GAIN
}
pub fn record_every() -> f64 {
    RECORD_EVERY
}
pub fn record_replay() -> bool {
    true
}
pub fn gm_factor() -> f64 {
    GM_FACTOR
}
pub fn gm_hold() -> f64 {
    GM_HOLD
}
pub fn gm_margin() -> f64 {
    GM_MARGIN
}
pub fn gm_sidestep() -> f64 {
    GM_SIDESTEP
}
pub fn cbf_gamma() -> f64 {
    CBF_GAMMA
}
pub fn cbf_margin() -> f64 {
    CBF_MARGIN
}
pub fn start_min_distance() -> f64 {
    START_MIN_DISTANCE
}
pub fn swap_pairs() -> usize {
    SWAP_PAIRS
}
pub fn air_density() -> f64 {
    AIR_DENSITY
}
pub fn downwash_range() -> f64 {
    DOWNWASH_RANGE
}
