//! How good the collision predictions were: every pair a predictor
//! predicted to collide at an update is followed over the window its
//! prediction speaks for, and its predicted closest approach (distance
//! between centres, and when) is compared with the flown one, observed at
//! the loop's observation instants (every control update or step).
//! Both predictors are audited where both apply: (20) on every dynamics,
//! the rigid path model on rigid robots.

use super::predict::Prediction;
use crate::agent::Agent;
use nalgebra::Vector3;
use serde::Serialize;

/// Open windows kept at most (older ones are closed early, at what they
/// have seen, so a long crowded run stays bounded).
pub const MAX_OPEN: usize = 20_000;

/// Errors of one predictor over a run (predicted − flown).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AuditStats {
    /// "straight" ((20)) or "rigid" (the rigid path model).
    pub predictor: &'static str,
    /// Predictions followed to the end of their window.
    pub predictions: usize,
    /// Mean and standard deviation of predicted − flown closest approach (m).
    pub distance_bias: Option<f64>,
    pub distance_sd: Option<f64>,
    /// The same for the time of closest approach (s).
    pub time_bias: Option<f64>,
    pub time_sd: Option<f64>,
}

#[derive(Clone, Copy)]
struct Open {
    predictor: usize,
    a: Agent,
    b: Agent,
    end: f64,
    predicted_distance: f64,
    predicted_time: f64,
    best: (f64, f64),
}

/// Running sums of the two errors.
#[derive(Default, Clone, Copy)]
struct Sums {
    n: usize,
    d: f64,
    d2: f64,
    t: f64,
    t2: f64,
}

pub struct Audit {
    labels: Vec<&'static str>,
    open: Vec<Open>,
    sums: Vec<Sums>,
}

impl Audit {
    /// One entry per predictor label, in the order `open` is called with.
    pub fn new(labels: &[&'static str]) -> Self {
        Self {
            labels: labels.to_vec(),
            open: Vec::new(),
            sums: vec![Sums::default(); labels.len()],
        }
    }

    /// Follow every predicted collision of `preds` (made by predictor `k`).
    pub fn open(&mut self, k: usize, preds: &[Prediction]) {
        for p in preds.iter().filter(|p| p.collision()) {
            if self.open.len() >= MAX_OPEN {
                let oldest = self.open.remove(0);
                self.close(oldest);
            }
            self.open.push(Open {
                predictor: k,
                a: p.a,
                b: p.b,
                end: p.horizon_end,
                predicted_distance: p.path.min_distance,
                predicted_time: p.time_of_closest,
                best: (f64::INFINITY, f64::NAN),
            });
        }
    }

    /// The flown positions at `t`: update every window, close the ended ones.
    pub fn observe(&mut self, t: f64, robots: &[Vector3<f64>], target: Option<Vector3<f64>>) {
        let pos = |a: Agent| match a {
            Agent::Robot(i) => robots.get(i).copied(),
            Agent::Target => target,
        };
        // Order-preserving, so the front stays the oldest window.
        let mut ended = Vec::new();
        self.open.retain_mut(|w| {
            if let (Some(p), Some(q)) = (pos(w.a), pos(w.b)) {
                let d = (p - q).norm();
                if d < w.best.0 {
                    w.best = (d, t);
                }
            }
            let keep = t < w.end;
            if !keep {
                ended.push(*w);
            }
            keep
        });
        for w in ended {
            self.close(w);
        }
    }

    fn close(&mut self, w: Open) {
        if !w.best.0.is_finite() {
            return;
        }
        let s = &mut self.sums[w.predictor];
        let (dd, dt) = (w.predicted_distance - w.best.0, w.predicted_time - w.best.1);
        s.n += 1;
        s.d += dd;
        s.d2 += dd * dd;
        s.t += dt;
        s.t2 += dt * dt;
    }

    /// Closes what is still open (at what it saw) and reports.
    pub fn finish(mut self) -> Vec<AuditStats> {
        for w in std::mem::take(&mut self.open) {
            self.close(w);
        }
        let moments = |n: usize, x: f64, x2: f64| {
            let nf = n as f64;
            let mean = (n > 0).then(|| x / nf);
            let sd = (n > 1).then(|| ((x2 - x * x / nf) / (nf - 1.0)).max(0.0).sqrt());
            (mean, sd)
        };
        self.labels
            .iter()
            .zip(&self.sums)
            .map(|(label, s)| {
                let (distance_bias, distance_sd) = moments(s.n, s.d, s.d2);
                let (time_bias, time_sd) = moments(s.n, s.t, s.t2);
                AuditStats {
                    predictor: label,
                    predictions: s.n,
                    distance_bias,
                    distance_sd,
                    time_bias,
                    time_sd,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avoidance::predict::PathPrediction;

    fn predicted(min_distance: f64, at: f64, end: f64) -> Prediction {
        Prediction {
            a: Agent::Robot(0),
            b: Agent::Robot(1),
            path: PathPrediction {
                collision: true,
                s_contact: Some(0.5),
                min_distance,
                s_min: 0.5,
            },
            time_of_contact: Some(at),
            time_of_closest: at,
            horizon_end: end,
            start: Vector3::zeros(),
            end: Vector3::zeros(),
        }
    }

    /// Two robots closing then parting (closest 0.3 m at t = 1 s); a forecast
    /// of 0.1 m at 0.8 s is 0.2 m and 0.2 s early; one of 0.5 m at 1.2 s is
    /// 0.2 m late-and-far: bias 0 and sd 0.2√2 for both errors. Observations
    /// after a window's end do not count; non-collisions are not followed.
    #[test]
    fn errors_are_predicted_minus_flown_over_the_window() {
        let mut a = Audit::new(&["straight"]);
        a.open(0, &[predicted(0.1, 0.8, 2.0), predicted(0.5, 1.2, 2.0)]);
        let mut not = predicted(0.0, 0.0, 2.0);
        not.path.collision = false;
        a.open(0, &[not]);
        for k in 0..=30 {
            let t = k as f64 * 0.1;
            // Distance 0.3 + |t − 1|, and after 2 s far closer (must not count).
            let d = if t > 2.0 { 0.01 } else { 0.3 + (t - 1.0).abs() };
            a.observe(t, &[Vector3::zeros(), Vector3::new(d, 0.0, 0.0)], None);
        }
        let s = &a.finish()[0];
        assert_eq!(s.predictions, 2);
        let sd = 0.2 * 2f64.sqrt();
        assert!(
            s.distance_bias.unwrap().abs() < 1e-12 && (s.distance_sd.unwrap() - sd).abs() < 1e-12,
            "{s:?}"
        );
        assert!(
            s.time_bias.unwrap().abs() < 1e-12 && (s.time_sd.unwrap() - sd).abs() < 1e-12,
            "{s:?}"
        );
    }
    /// One robot–target forecast of 0.4 m at 2.5 s (window to 3 s) against
    /// a flown closest approach of 0.25 m at 3 s: biases +0.15 m and
    /// −0.5 s (predicted − flown), no sd from one sample. The observation
    /// at the window's end counts, a later closer one does not; each
    /// predictor keeps its own sums, and a window that never saw both
    /// agents is not counted.
    #[test]
    fn bias_has_the_sign_of_predicted_minus_flown_per_predictor() {
        let mut a = Audit::new(&["rigid", "straight"]);
        let mut p = predicted(0.4, 2.5, 3.0);
        p.b = Agent::Target;
        a.open(1, &[p]);
        // Everything off the origin: only the distance between the two counts.
        let w = Vector3::new(5.0, -2.0, 1.0);
        let robot = |d: f64| [w + Vector3::new(d, 0.0, 0.0)];
        let at = |x: f64| Some(w + Vector3::new(x, 0.0, 0.0));
        a.observe(0.0, &robot(1.0), at(0.0));
        a.observe(1.0, &robot(0.5), at(0.2));
        a.observe(2.0, &robot(0.9), at(0.0));
        a.observe(3.0, &robot(0.25), at(0.0)); // at the end: counts
        a.observe(3.5, &robot(0.0), at(0.0)); // after: closed already
        let blind = predicted(0.1, 4.0, 5.0);
        a.open(1, &[blind]);
        a.observe(4.0, &[], at(0.0)); // robots 0 and 1 unseen
        let s = a.finish();
        assert_eq!(s[0].predictions, 0);
        assert_eq!((s[0].distance_bias, s[0].time_sd), (None, None));
        assert_eq!(s[1].predictor, "straight");
        assert_eq!(s[1].predictions, 1);
        assert!((s[1].distance_bias.unwrap() - 0.15).abs() < 1e-12, "{:?}", s[1]);
        assert!((s[1].time_bias.unwrap() + 0.5).abs() < 1e-12, "{:?}", s[1]);
        assert_eq!((s[1].distance_sd, s[1].time_sd), (None, None));
    }

    /// Past MAX_OPEN windows the oldest is closed at what it has seen: it
    /// keeps the 1 m of the first observation while the others see 0.5 m.
    #[test]
    fn the_oldest_window_is_closed_at_the_cap() {
        let mut a = Audit::new(&["straight"]);
        let two = |d: f64| [Vector3::zeros(), Vector3::new(d, 0.0, 0.0)];
        a.open(0, &vec![predicted(0.0, 1.0, 10.0); MAX_OPEN]);
        a.observe(0.0, &two(1.0), None);
        a.open(0, &[predicted(0.0, 1.0, 10.0)]);
        a.observe(1.0, &two(0.5), None);
        let s = &a.finish()[0];
        let n = MAX_OPEN + 1;
        assert_eq!(s.predictions, n);
        let mut errors = vec![-0.5; MAX_OPEN];
        errors.push(-1.0);
        let mean = errors.iter().sum::<f64>() / n as f64;
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        assert!((s.distance_bias.unwrap() - mean).abs() < 1e-12, "{:?}", s);
        assert!((s.distance_sd.unwrap() / sd - 1.0).abs() < 1e-6, "{:?} vs sd {sd}", s);
    }

    /// The flown closest approach is timed at its first instant: a distance
    /// seen again later at the same value does not move it (the window
    /// closes at its end, t = 2, before the closer observation at 2.5).
    #[test]
    fn the_closest_approach_is_timed_at_its_first_instant() {
        let mut a = Audit::new(&["straight"]);
        a.open(0, &[predicted(0.3, 1.0, 2.0)]);
        let two = |d: f64| [Vector3::new(1.0, 1.0, 1.0), Vector3::new(1.0 + d, 1.0, 1.0)];
        for (t, d) in [(0.0, 1.0), (1.0, 0.3), (1.5, 0.3), (2.0, 0.5), (2.5, 0.0)] {
            a.observe(t, &two(d), None);
        }
        let s = &a.finish()[0];
        assert_eq!(s.predictions, 1);
        assert!(s.time_bias.unwrap().abs() < 1e-12, "{s:?}");
        assert!(s.distance_bias.unwrap().abs() < 1e-12, "{s:?}");
    }
}
