//! The one definition of "converged", used by the summary, the
//! expectations and the benchmark: the first observed time at which
//! γ < ratio · γ₀, with γ₀ the first observed γ. Callers choose the
//! threshold and which instants they observe.

/// The run summary's threshold: γ < 1e-6 γ₀.
pub const CONVERGED_RATIO: f64 = 1e-6;

/// Watches γ(t) for its first drop below `ratio` · γ₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    ratio: f64,
    gamma0: Option<f64>,
    time: Option<f64>,
}

impl Convergence {
    pub fn new(ratio: f64) -> Self {
        Self {
            ratio,
            gamma0: None,
            time: None,
        }
    }

    /// Observes γ at time t (instants in increasing t; the first is γ₀).
    pub fn observe(&mut self, t: f64, gamma: f64) {
        let gamma0 = *self.gamma0.get_or_insert(gamma);
        if self.time.is_none() && gamma < self.ratio * gamma0 {
            self.time = Some(t);
        }
    }

    /// When γ first dropped below the threshold; `None`: not (yet).
    pub fn time(&self) -> Option<f64> {
        self.time
    }

    /// The first time in a sampled series (t, γ) — e.g. a recorded
    /// trajectory — with the same definition.
    pub fn of_samples(ratio: f64, samples: impl IntoIterator<Item = (f64, f64)>) -> Option<f64> {
        let mut c = Self::new(ratio);
        for (t, gamma) in samples {
            c.observe(t, gamma);
            if c.time.is_some() {
                break;
            }
        }
        c.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_strict_drop_below_the_threshold() {
        let samples = [(0.0, 4.0), (1.0, 0.5), (2.0, 0.004), (3.0, 0.0039), (4.0, 1.0)];
        assert_eq!(Convergence::of_samples(1e-3, samples), Some(3.0));
        assert_eq!(Convergence::of_samples(1e-4, samples), None);
        // γ₀ = 0 never converges by a strict inequality.
        assert_eq!(Convergence::of_samples(1e-3, [(0.0, 0.0), (1.0, 0.0)]), None);
    }
}
