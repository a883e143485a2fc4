//! The one definition of "converged", used by the summary, the
//! expectations and the benchmark: γ has **settled** below ratio · γ₀ — the
//! earliest observed time from which every later observed γ stays below
//! the threshold until the end of the run (γ₀ the first observed γ). A run
//! whose γ dips below and rises again is not converged at the dip; a run
//! that ends non-finite is not converged at all (the caller says so with
//! [`Convergence::settled`]). Callers choose the threshold and which
//! instants they observe.

/// The run summary's threshold: γ < 1e-6 γ₀.
pub const CONVERGED_RATIO: f64 = 1e-6;

/// Watches γ(t) for the time it settles below `ratio` · γ₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    ratio: f64,
    gamma0: Option<f64>,
    /// Start of the current run of samples below the threshold.
    since: Option<f64>,
    /// Largest γ observed since `since`.
    max_since: f64,
}

impl Convergence {
    pub fn new(ratio: f64) -> Self {
        Self {
            ratio,
            gamma0: None,
            since: None,
            max_since: 0.0,
        }
    }

    /// Observes γ at time t (instants in increasing t; the first is γ₀).
    pub fn observe(&mut self, t: f64, gamma: f64) {
        let gamma0 = *self.gamma0.get_or_insert(gamma);
        if gamma < self.ratio * gamma0 {
            if self.since.is_none() {
                self.since = Some(t);
                self.max_since = gamma;
            }
            self.max_since = self.max_since.max(gamma);
        } else {
            self.since = None;
        }
    }

    /// When γ settled below the threshold, if it is still below at the last
    /// observation and the run `ended_finite`; `None` otherwise.
    pub fn settled(&self, ended_finite: bool) -> Option<f64> {
        self.since.filter(|_| ended_finite)
    }

    /// The largest γ from the settled time to the end (how close to the
    /// threshold it stayed); `None` when not settled.
    pub fn gamma_max_after(&self, ended_finite: bool) -> Option<f64> {
        self.settled(ended_finite).map(|_| self.max_since)
    }

    /// The settled time of a complete, finite series (t, γ) — e.g. a
    /// recorded trajectory — by the same definition.
    pub fn of_samples(ratio: f64, samples: impl IntoIterator<Item = (f64, f64)>) -> Option<f64> {
        let mut c = Self::new(ratio);
        for (t, gamma) in samples {
            c.observe(t, gamma);
        }
        c.settled(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dip_that_rises_again_is_not_convergence() {
        let dip = [
            (0.0, 4.0),
            (1.0, 0.5),
            (2.0, 0.003),
            (3.0, 0.5),
            (4.0, 0.0039),
            (5.0, 0.001),
        ];
        assert_eq!(Convergence::of_samples(1e-3, dip), Some(4.0));
        // Rising above at the very end: never settled.
        assert_eq!(
            Convergence::of_samples(1e-3, [(0.0, 4.0), (1.0, 0.001), (2.0, 5.0)]),
            None
        );
        assert_eq!(Convergence::of_samples(1e-4, dip), None);
        // γ₀ = 0 never converges by a strict inequality.
        assert_eq!(Convergence::of_samples(1e-3, [(0.0, 0.0), (1.0, 0.0)]), None);
    }

    #[test]
    fn settled_needs_a_finite_end_and_reports_the_largest_gamma_after() {
        let mut c = Convergence::new(1e-3);
        for (t, g) in [(0.0, 10.0), (1.0, 0.009), (2.0, 0.002), (3.0, 0.0001)] {
            c.observe(t, g);
        }
        assert_eq!(c.settled(true), Some(1.0));
        assert_eq!(c.gamma_max_after(true), Some(0.009));
        assert_eq!(c.settled(false), None);
        assert_eq!(c.gamma_max_after(false), None);
    }
}
