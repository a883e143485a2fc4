//! What a collision is, once for every dynamics: one touch criterion, one
//! encounter latch and one contact log, used by the run loop, the summary
//! and the benchmark.
//!
//! **Criterion.** Two agents (robot–robot or robot–target, both spheres)
//! touch when their surface gap g = ‖p_a − p_b‖ − r_a − r_b, computed from
//! the current centres, is ≤ 0, or is ≤ [`TOUCH_GAP`] while a contact
//! solver pushes them apart. The second clause exists for rapier: its
//! speculative contacts stop two closing spheres a fraction of a millimetre
//! apart (seen: centres 0.1096–0.1100 m apart at 2r = 0.110 m), so "g ≤ 0"
//! alone misses real collisions; near-misses get no impulse and do not
//! count. A dynamics without a solver (the single integrator, where robots
//! pass through each other) never pushes, so there a touch is an overlap.
//!
//! **Candidates** come from the dynamics ([`ContactSource`]): the engine's
//! narrow phase for rigid bodies (with the solver's impulse), a
//! sort-and-sweep over positions for the integrator. The criterion is
//! applied here, to exact centre gaps (rapier's manifold distances can be
//! stale for persistent ball–ball manifolds, so they are not used).
//!
//! **Encounters.** A pair that touches is latched and counts once; it can
//! count again only after its surfaces have been more than [`REARM_GAP`]
//! apart, so bounces and controllers pushing back into contact are one
//! encounter.

use crate::agent::Agent;
use serde::Serialize;
use std::collections::HashSet;

/// Surface gap (m) within which a pair that the solver pushes apart counts
/// as touching (see the module docs).
pub const TOUCH_GAP: f64 = 1e-3;

/// Surface gap (m) a counted pair must exceed before it can count again.
/// Larger than the millimetre separations of a bounce at rapier's default
/// restitution (0), smaller than any deliberate fly-apart-and-return.
pub const REARM_GAP: f64 = 0.05;

/// The touch criterion: surface gap `gap` (m), and whether a contact solver
/// is pushing the pair apart.
pub fn is_touch(gap: f64, pushed: bool) -> bool {
    gap <= 0.0 || (pushed && gap <= TOUCH_GAP)
}

/// Surface gap (m) of two spheres from their centres and radii.
pub fn surface_gap(centre_distance: f64, radius_a: f64, radius_b: f64) -> f64 {
    centre_distance - radius_a - radius_b
}

/// A dynamics' view of its contacts.
pub trait ContactSource {
    /// "engine" (rigid bodies) or "overlap" (spheres from positions), for
    /// the summary.
    fn contact_label(&self) -> &'static str;
    /// Calls `f(a, b, gap, pushed)` for every pair that may touch now (a
    /// superset of the touching pairs; any order of a and b).
    fn for_each_candidate(&self, f: &mut dyn FnMut(Agent, Agent, f64, bool));
    /// Current surface gap of a pair (m).
    fn gap(&self, a: Agent, b: Agent) -> f64;
    /// Robot `i`'s velocity at the start of the last step (m/s), before
    /// any contact impulse of that step; `None` where the source does not
    /// keep it (then the current velocity is the one to use).
    fn velocity_before_step(&self, _robot: usize) -> Option<nalgebra::Vector3<f64>> {
        None
    }
}

/// A newly counted encounter; `a < b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Time of the state in which the touch was seen (s).
    pub t: f64,
    pub a: Agent,
    pub b: Agent,
    /// Surface gap then (m).
    pub gap: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactPair {
    pub a: Agent,
    pub b: Agent,
    /// Encounters (a pair that stays in contact counts once).
    pub count: usize,
    pub first_time: f64,
}

/// The contact log of a run (`summary.json`'s `contacts`).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Contacts {
    /// "engine" (Rigid: the solver's contacts, criterion above) or
    /// "overlap" (Integrator: spheres overlapping, from positions).
    pub source: &'static str,
    pub robot_robot: usize,
    pub robot_target: usize,
    pub first_contact_time: Option<f64>,
    pub pairs: Vec<ContactPair>,
}

impl Contacts {
    /// Adds one encounter of (a, b) at time t.
    fn record(&mut self, t: f64, a: Agent, b: Agent) {
        let (a, b) = Agent::ordered(a, b);
        if b == Agent::Target {
            self.robot_target += 1;
        } else {
            self.robot_robot += 1;
        }
        self.first_contact_time.get_or_insert(t);
        match self.pairs.iter_mut().find(|p| p.a == a && p.b == b) {
            Some(p) => p.count += 1,
            None => self.pairs.push(ContactPair {
                a,
                b,
                count: 1,
                first_time: t,
            }),
        }
    }
}

/// Counts encounters over a run: the criterion plus the latch.
#[derive(Debug)]
pub struct EncounterCounter {
    latched: HashSet<(Agent, Agent)>,
    fresh: Vec<ContactEvent>,
    log: Contacts,
    first: Option<ContactEvent>,
}

impl EncounterCounter {
    pub fn new(source: &'static str) -> Self {
        Self {
            latched: HashSet::new(),
            fresh: Vec::new(),
            log: Contacts {
                source,
                ..Default::default()
            },
            first: None,
        }
    }

    /// Looks at the source's state at time `t`: re-arms latched pairs that
    /// have separated, then counts the pairs that touch and are not latched.
    /// Returns the encounters that began, in canonical (a, b) order.
    pub fn update(&mut self, t: f64, source: &dyn ContactSource) -> &[ContactEvent] {
        if !self.latched.is_empty() {
            self.latched.retain(|&(a, b)| source.gap(a, b) <= REARM_GAP);
        }
        self.fresh.clear();
        let (latched, fresh) = (&self.latched, &mut self.fresh);
        source.for_each_candidate(&mut |x, y, gap, pushed| {
            let (a, b) = Agent::ordered(x, y);
            if is_touch(gap, pushed) && !latched.contains(&(a, b)) && !fresh.iter().any(|e| (e.a, e.b) == (a, b)) {
                fresh.push(ContactEvent { t, a, b, gap });
            }
        });
        self.fresh.sort_by_key(|e| (e.a, e.b));
        for e in &self.fresh {
            self.latched.insert((e.a, e.b));
            self.log.record(t, e.a, e.b);
        }
        if self.first.is_none() {
            // The deepest of the first encounters is the one reported.
            self.first = self.fresh.iter().copied().min_by(|x, y| x.gap.total_cmp(&y.gap));
        }
        &self.fresh
    }

    /// The first encounter of the run (for `stop_on_collision`).
    pub fn first(&self) -> Option<ContactEvent> {
        self.first
    }

    pub fn log(&self) -> &Contacts {
        &self.log
    }

    pub fn into_log(self) -> Contacts {
        self.log
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two robots on the x axis at a scripted distance, radius 0.05 each.
    struct Pair {
        distance: f64,
        pushed: bool,
    }

    impl ContactSource for Pair {
        fn contact_label(&self) -> &'static str {
            "test"
        }
        fn for_each_candidate(&self, f: &mut dyn FnMut(Agent, Agent, f64, bool)) {
            f(
                Agent::Robot(1),
                Agent::Robot(0),
                self.gap(Agent::Robot(0), Agent::Robot(1)),
                self.pushed,
            );
        }
        fn gap(&self, _: Agent, _: Agent) -> f64 {
            surface_gap(self.distance, 0.05, 0.05)
        }
    }

    #[test]
    fn criterion_is_overlap_or_a_pushed_millimetre() {
        assert!(is_touch(0.0, false) && is_touch(-1e-9, false));
        assert!(!is_touch(1e-9, false));
        assert!(is_touch(TOUCH_GAP, true) && !is_touch(TOUCH_GAP * 1.01, true));
    }

    #[test]
    fn one_encounter_until_rearmed() {
        let mut c = EncounterCounter::new("test");
        let mut run = |d: f64, pushed: bool, t: f64| c.update(t, &Pair { distance: d, pushed }).len();
        assert_eq!(run(0.2, false, 0.0), 0);
        assert_eq!(run(0.099, false, 0.1), 1);
        // Still touching, a 1 cm bounce, touching again: one encounter.
        assert_eq!(run(0.0995, true, 0.2), 0);
        assert_eq!(run(0.11, false, 0.3), 0);
        assert_eq!(run(0.099, false, 0.4), 0);
        // Apart by more than REARM_GAP, then back: a second encounter.
        assert_eq!(run(0.1 + REARM_GAP + 0.01, false, 0.5), 0);
        assert_eq!(run(0.0995, true, 0.6), 1);
        let log = c.log();
        assert_eq!(
            (log.robot_robot, log.robot_target, log.first_contact_time),
            (2, 0, Some(0.1))
        );
        assert_eq!(log.pairs.len(), 1);
        assert_eq!((log.pairs[0].a, log.pairs[0].b), (Agent::Robot(0), Agent::Robot(1)));
        assert_eq!(c.first().map(|e| e.t), Some(0.1));
    }

    /// A scripted source: these candidate pairs (in this order), all
    /// touching, and a fixed gap for the re-arm check.
    struct Script {
        pairs: Vec<(Agent, Agent)>,
        gap: f64,
    }

    impl ContactSource for Script {
        fn contact_label(&self) -> &'static str {
            "script"
        }
        fn for_each_candidate(&self, f: &mut dyn FnMut(Agent, Agent, f64, bool)) {
            for &(a, b) in &self.pairs {
                f(a, b, -0.01, false);
            }
        }
        fn gap(&self, _: Agent, _: Agent) -> f64 {
            self.gap
        }
    }

    /// The log counts robot–robot and robot–target encounters apart, each
    /// pair under its own entry with its count and first time; a pair
    /// offered twice in one update (both orders) is one encounter.
    #[test]
    fn the_log_counts_each_pair_and_kind() {
        let (r0, r1, r2, t) = (Agent::Robot(0), Agent::Robot(1), Agent::Robot(2), Agent::Target);
        let mut c = EncounterCounter::new("script");
        let both_orders = Script {
            pairs: vec![(r1, r0), (r0, r1), (r2, t)],
            gap: -0.01,
        };
        assert_eq!(c.update(0.5, &both_orders).len(), 2);
        // Apart (re-armed), then r0–r1 again and a new pair sharing r0.
        c.update(
            0.6,
            &Script {
                pairs: vec![],
                gap: 1.0,
            },
        );
        c.update(
            0.7,
            &Script {
                pairs: vec![(r0, r1), (r0, r2)],
                gap: -0.01,
            },
        );
        let log = c.into_log();
        assert_eq!(log.source, "script");
        assert_eq!((log.robot_robot, log.robot_target), (3, 1));
        assert_eq!(log.first_contact_time, Some(0.5));
        let count = |a, b| {
            log.pairs
                .iter()
                .find(|p| (p.a, p.b) == (a, b))
                .map(|p| (p.count, p.first_time))
        };
        assert_eq!(count(r0, r1), Some((2, 0.5)));
        assert_eq!(count(r2, t), Some((1, 0.5)));
        assert_eq!(count(r0, r2), Some((1, 0.7)));
        assert_eq!(log.pairs.len(), 3);
    }
}
