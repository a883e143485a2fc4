//! The formation cost γ (2) and its minimising rotation R (5): what the
//! metrics measure, whichever law flies the robots. Built from the world's
//! desired offsets alone (plus the target as agent N when the world has one),
//! so swapping the control law never changes how a run is scored.

use super::kabsch::{self, Kabsch};
use nalgebra::{Matrix3, Vector3};

/// Which agents the formation is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Law {
    /// Law (6): enclose the target (agent N).
    Enclosing,
    /// Law (23): reach the formation with no target. Its relative vectors
    /// decay at rate K·(N−1): q̇_i = K(N−1)[(q̄ − q_i) − R(c̄ − c_i)] over the
    /// N−1 robots gives q̇_ij = −K(N−1)(q_ij − R c_ij) (see `theory`).
    FormationOnly,
}

/// γ and R for one layout: the robots' desired offsets c_i and, for
/// [`Law::Enclosing`], the target at the layout's origin.
#[derive(Debug, Clone)]
pub struct FormationCost {
    law: Law,
    offsets: Vec<Vector3<f64>>,
    /// Desired positions of the agents that enter A (robots, then the target
    /// for law (6)), centred on their centroid: the rows of C_o.
    desired_centred: Vec<Vector3<f64>>,
}

impl FormationCost {
    /// The cost of `offsets` (one per robot), with the target as an agent
    /// when `law` is [`Law::Enclosing`].
    pub fn new(law: Law, offsets: Vec<Vector3<f64>>) -> Self {
        let mut layout = offsets.clone();
        if law == Law::Enclosing {
            layout.push(Vector3::zeros());
        }
        let mean = layout.iter().sum::<Vector3<f64>>() / layout.len().max(1) as f64;
        let desired_centred = layout.iter().map(|c| c - mean).collect();
        Self {
            law,
            offsets,
            desired_centred,
        }
    }

    /// Whether the target is one of the formation's agents.
    pub fn law(&self) -> Law {
        self.law
    }

    /// The desired offsets c_i.
    pub fn offsets(&self) -> &[Vector3<f64>] {
        &self.offsets
    }

    /// The target when it is an agent of the formation, else `None`.
    pub fn law_target(&self, target: Option<Vector3<f64>>) -> Option<Vector3<f64>> {
        match self.law {
            Law::Enclosing => target,
            Law::FormationOnly => None,
        }
    }

    /// The Kabsch rotation for the given positions in their own frame (one
    /// SVD, O(N)).
    pub fn rotation(&self, robots: &[Vector3<f64>], target: Option<Vector3<f64>>) -> Kabsch {
        kabsch::rotation(&self.cross_covariance(robots, target))
    }

    /// A = C_oᵀ Q_o over the agents of the formation.
    fn cross_covariance(&self, robots: &[Vector3<f64>], target: Option<Vector3<f64>>) -> Matrix3<f64> {
        let target = self.law_target(target);
        let count = robots.len() + usize::from(target.is_some());
        let mean = (robots.iter().sum::<Vector3<f64>>() + target.unwrap_or_default()) / count as f64;
        let mut a = Matrix3::zeros();
        for (c, q) in self.desired_centred.iter().zip(robots.iter().chain(target.iter())) {
            kabsch::accumulate(&mut a, c, &(q - mean));
        }
        a
    }

    /// The cost γ (2) for these positions with rotation `r`: the double sum
    /// Σ_i Σ_j ‖q_ij − R c_ij‖² over all agents of the formation, computed in
    /// O(N) as 2n Σ_k ‖x_k − x̄‖² with x_k = q_k − R c_k.
    pub fn cost(&self, robots: &[Vector3<f64>], target: Option<Vector3<f64>>, r: &Matrix3<f64>) -> f64 {
        let target = self.law_target(target);
        let n = robots.len() + usize::from(target.is_some());
        let xs = || {
            robots
                .iter()
                .zip(&self.offsets)
                .map(|(q, c)| q - r * c)
                .chain(target.iter().copied())
        };
        // Two passes (mean first): the one-pass Σ‖x‖² − ‖Σx‖²/n cancels
        // badly when the formation sits far from the origin.
        let mean = xs().sum::<Vector3<f64>>() / n as f64;
        2.0 * n as f64 * xs().map(|x| (x - mean).norm_squared()).sum::<f64>()
    }

    /// The minimum of γ over rotations, and the minimising R.
    pub fn min_cost(&self, robots: &[Vector3<f64>], target: Option<Vector3<f64>>) -> (f64, Kabsch) {
        let k = self.rotation(robots, target);
        (self.cost(robots, target, &k.rotation), k)
    }
}
