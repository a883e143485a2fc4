//! Sensing noise: Gaussian, per axis, on every position the controller
//! reads (robots and target), from a seeded ChaCha8 stream so runs repeat.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub struct SensorNoise {
    dist: Normal<f64>,
    rng: ChaCha8Rng,
}

impl SensorNoise {
    /// `std` (m) is finite and ≥ 0 (validated by the scenario layer); a
    /// non-finite one gives no noise rather than a panic.
    pub fn new(std: f64, seed: u64) -> Self {
        Self {
            dist: Normal::new(0.0, std).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("σ = 0 is valid")),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Adds an independent N(0, σ²) draw to each coordinate.
    pub fn perturb(&mut self, p: &mut Vector3<f64>) {
        for x in p.iter_mut() {
            *x += self.dist.sample(&mut self.rng);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 3·10⁵ draws: mean 0 and standard deviation σ per axis (standard
    /// errors 0.002σ and 0.0013σ, so 1 % bounds a wrong σ or a shared draw),
    /// and the axes uncorrelated; the same seed repeats the stream.
    #[test]
    fn noise_has_the_asked_standard_deviation_per_axis() {
        let sigma = 0.03;
        let mut n = SensorNoise::new(sigma, 11);
        let samples: Vec<Vector3<f64>> = (0..100_000)
            .map(|_| {
                let mut p = Vector3::zeros();
                n.perturb(&mut p);
                p
            })
            .collect();
        let m = samples.len() as f64;
        for axis in 0..3 {
            let mean = samples.iter().map(|p| p[axis]).sum::<f64>() / m;
            let sd = (samples.iter().map(|p| (p[axis] - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
            assert!(mean.abs() < 0.01 * sigma, "axis {axis}: mean {mean}");
            assert!((sd / sigma - 1.0).abs() < 0.01, "axis {axis}: sd {sd}");
        }
        let cov_xy = samples.iter().map(|p| p.x * p.y).sum::<f64>() / m;
        assert!(cov_xy.abs() < 0.02 * sigma * sigma, "{cov_xy}");
        let (mut a, mut b) = (SensorNoise::new(sigma, 11), SensorNoise::new(sigma, 11));
        let (mut pa, mut pb) = (Vector3::zeros(), Vector3::zeros());
        a.perturb(&mut pa);
        b.perturb(&mut pb);
        assert_eq!(pa, pb);
    }
}
