//! [`Solution`]: the result of one SMO training, the dual variables, the
//! bias and how the solver got there.

use super::smo::StopReason;

/// The result of one training on a kernel: the dual solution and the bias.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Dual variables, one per training point, `0 ≤ α_i ≤ C`.
    pub alpha: Vec<f64>,
    /// `b` of `f(x) = Σ α_i y_i K(x_i, x) + b` (LIBSVM's `−rho`).
    pub bias: f64,
    /// SMO iterations performed.
    pub iterations: usize,
    /// Dual objective `½ αᵀQα − eᵀα`, as LIBSVM prints it (`obj = ...`).
    pub objective: f64,
    /// Why the solver stopped.
    pub stop: StopReason,
    /// Number of support vectors (`α_i > 0`).
    pub n_sv: usize,
    /// `F = y∘G = K(y∘α) − y` at the solution as the solver kept it, so
    /// that a later warm start can continue it ([`super::solve_continued`]).
    pub gradient: Vec<f64>,
}

impl Solution {
    /// The constant solution for a one-class label set.
    pub(super) fn constant(n: usize, label: i8) -> Solution {
        Solution {
            alpha: vec![0.0; n],
            bias: f64::from(label),
            iterations: 0,
            objective: 0.0,
            stop: StopReason::SingleClass,
            n_sv: 0,
            gradient: vec![-f64::from(label); n],
        }
    }

    /// The coefficient `α_i y_i` of every training point (0 for non-SVs).
    pub fn coefficients(&self, labels: &[i8]) -> Vec<f64> {
        self.alpha
            .iter()
            .zip(labels)
            .map(|(&a, &y)| a * f64::from(y))
            .collect()
    }
}
