//! The tail rate of γ: how fast it decays over the last decades before the
//! floor, the number compared with a model's slowest eigenvalue (a fit over
//! the whole run mixes the fast modes of the transient into it).
//!
//! Window: from the first recorded row below [`TAIL_START_RATIO`] γ₀ to the
//! last row at or above [`TAIL_FLOOR_RATIO`] γ₀ (or the run's end). If ln γ
//! has at least three local maxima there (an oscillating slowest mode: γ
//! dips toward zero twice a period), the rate is the least-squares slope
//! through those maxima, which lie on the envelope e^{−2σt}; otherwise it is
//! the least-squares slope of ln γ over the last [`TAIL_DECADES`] decades of
//! the window.

use serde::Serialize;

/// γ/γ₀ below which the transient is taken to be over.
pub const TAIL_START_RATIO: f64 = 1e-2;
/// γ/γ₀ taken as the floor: below it double rounding of the positions
/// (γ ≈ 1e-30 m² at 1 m) is not yet felt.
pub const TAIL_FLOOR_RATIO: f64 = 1e-20;
/// Decades of a monotone tail fitted.
pub const TAIL_DECADES: f64 = 3.0;
/// Decades the fitted points must span.
pub const MIN_DECADES: f64 = 2.0;
/// Rows kept; past it every other one is dropped and the stride doubles.
pub const MAX_SERIES: usize = 100_000;

/// The recorded (t, γ) rows, thinned to at most [`MAX_SERIES`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GammaSeries {
    rows: Vec<(f64, f64)>,
    stride: usize,
    seen: usize,
}

impl GammaSeries {
    pub fn push(&mut self, t: f64, gamma: f64) {
        let stride = self.stride.max(1);
        if self.seen % stride == 0 {
            if self.rows.len() == MAX_SERIES {
                let mut k = 0;
                self.rows.retain(|_| {
                    k += 1;
                    (k - 1) % 2 == 0
                });
                self.stride = stride * 2;
            }
            if self.seen % self.stride.max(1) == 0 {
                self.rows.push((t, gamma));
            }
        }
        self.seen += 1;
    }

    pub fn into_rows(self) -> Vec<(f64, f64)> {
        self.rows
    }
}

/// A tail rate and where it was fitted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TailFit {
    /// −d ln γ/dt over the tail (1/s).
    pub rate: f64,
    pub t_first: f64,
    pub t_last: f64,
    /// Points the line was fitted through.
    pub samples: usize,
    /// "envelope" (through the local maxima of an oscillating γ) or
    /// "least squares" (of a monotone tail).
    pub method: &'static str,
}

/// Least-squares slope of (t, y), negated.
fn slope(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (mt, my) = points.iter().fold((0.0, 0.0), |(a, b), (t, y)| (a + t / n, b + y / n));
    let (num, den) = points.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    (den > 0.0).then(|| -num / den)
}

/// The tail rate of γ from its (t, γ) rows; `None` when γ never falls
/// below [`TAIL_START_RATIO`] γ₀ or the window has fewer than 3 rows.
pub fn tail_rate(rows: &[(f64, f64)]) -> Option<TailFit> {
    let g0 = rows.first()?.1;
    if !(g0 > 0.0 && g0.is_finite()) {
        return None;
    }
    let start = rows.iter().position(|r| r.1 < TAIL_START_RATIO * g0)?;
    let end = rows.iter().rposition(|r| r.1 >= TAIL_FLOOR_RATIO * g0)?;
    if end < start + 2 {
        return None;
    }
    let window: Vec<(f64, f64)> = rows[start..=end]
        .iter()
        .filter(|r| r.1 > 0.0)
        .map(|r| (r.0, r.1.ln()))
        .collect();
    let peaks: Vec<(f64, f64)> = window
        .windows(3)
        .filter(|w| w[1].1 >= w[0].1 && w[1].1 > w[2].1)
        .map(|w| w[1])
        .collect();
    let (points, method) = if peaks.len() >= 3 {
        (peaks, "envelope")
    } else {
        let last = window.last()?.1;
        let from = window
            .iter()
            .rposition(|p| p.1 >= last + TAIL_DECADES * std::f64::consts::LN_10)
            .unwrap_or(0);
        (window[from..].to_vec(), "least squares")
    };
    let span = points.first()?.1 - points.last()?.1;
    if span < MIN_DECADES * std::f64::consts::LN_10 {
        return None;
    }
    Some(TailFit {
        rate: slope(&points)?,
        t_first: points.first()?.0,
        t_last: points.last()?.0,
        samples: points.len(),
        method,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(f: impl Fn(f64) -> f64, end: f64) -> Vec<(f64, f64)> {
        (0..=(end * 100.0) as usize)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, f(t))
            })
            .collect()
    }

    /// Two real modes: the tail reads the slow one, where a fit from t = 0
    /// reads between them (here by 6 %).
    #[test]
    fn a_monotone_tail_reads_the_slowest_mode() {
        let g = |t: f64| (0.7 * (-1.5 * t).exp() + 0.3 * (-6.0 * t).exp()).powi(2);
        let fit = tail_rate(&rows(g, 40.0)).expect("tail");
        assert_eq!(fit.method, "least squares");
        assert!((fit.rate - 3.0).abs() < 1e-6, "{fit:?}");
        let all: Vec<(f64, f64)> = rows(g, 1.0).iter().map(|r| (r.0, r.1.ln())).collect();
        assert!(slope(&all).unwrap() > 3.15);
    }

    /// A damped oscillation: the least-squares slope of ln γ depends on
    /// where the window cuts the dips; the envelope gives 2σ.
    #[test]
    fn an_oscillating_tail_reads_its_envelope() {
        let (sigma, w) = (1.5, 2.1);
        let g = |t: f64| ((-sigma * t).exp() * ((w * t).cos() + sigma / w * (w * t).sin())).powi(2);
        let fit = tail_rate(&rows(g, 40.0)).expect("tail");
        assert_eq!(fit.method, "envelope");
        assert!((fit.rate - 2.0 * sigma).abs() < 2e-3, "{fit:?}");
    }

    /// A constant γ, and one that settles on a floor 1000× below γ₀ after
    /// a fast drop (a moving target), have no tail rate.
    #[test]
    fn no_tail_without_decay() {
        assert_eq!(tail_rate(&rows(|_| 1.0, 5.0)), None);
        let floor = |t: f64| (-5.0 * t).exp() + 1e-3 * (1.0 + 0.5 * (3.0 * t).sin());
        assert_eq!(tail_rate(&rows(floor, 30.0)), None);
    }

    #[test]
    fn the_series_is_thinned_not_truncated() {
        let mut s = GammaSeries::default();
        for k in 0..(MAX_SERIES * 3) {
            s.push(k as f64, 1.0);
        }
        let r = s.into_rows();
        assert!(r.len() <= MAX_SERIES && r.len() > MAX_SERIES / 4);
        assert!(r.last().unwrap().0 > (MAX_SERIES * 3) as f64 * 0.9);
    }
}
