//! [`SvmModel`]: a trained C-SVC's decision function on the host, in f64.
//! The SVMs of the method ([`crate::paper`]), `trainer svm-train` /
//! `svm-predict` and LIBSVM's model files ([`super::libsvm_format`]) all
//! hold their models as one.

use rayon::prelude::*;

use super::error::SvmError;
use super::points::Points;
use super::rbf::{dist2, rbf_row_with};
use super::solution::Solution;

/// A trained model: `f(x) = Σ_i coef_i exp(−gamma ‖sv_i − x‖²) + bias`,
/// positive side = label +1.
#[derive(Debug, Clone, PartialEq)]
pub struct SvmModel {
    /// Dimension of the points.
    pub dim: usize,
    /// RBF width.
    pub gamma: f64,
    /// Support vectors, flat row-major (`n_sv · dim`).
    pub support_vectors: Vec<f64>,
    /// `α_i y_i` per support vector.
    pub coef: Vec<f64>,
    /// `b` (LIBSVM's `−rho`). For a constant model, ±1.
    pub bias: f64,
}

impl SvmModel {
    /// Keep the support vectors (`α_i > 0`) of `sol`, in index order.
    /// `points` and `labels` are the training set `sol` was solved on.
    pub fn from_solution(points: &Points, labels: &[i8], sol: &Solution, gamma: f64) -> SvmModel {
        let mut support_vectors = Vec::with_capacity(sol.n_sv * points.dim());
        let mut coef = Vec::with_capacity(sol.n_sv);
        for ((x, &a), &y) in points.rows().zip(&sol.alpha).zip(labels) {
            if a > 0.0 {
                support_vectors.extend_from_slice(x);
                coef.push(a * f64::from(y));
            }
        }
        SvmModel {
            dim: points.dim(),
            gamma,
            support_vectors,
            coef,
            bias: sol.bias,
        }
    }

    /// The constant model `f ≡ bias`.
    pub fn constant(dim: usize, gamma: f64, bias: f64) -> SvmModel {
        SvmModel {
            dim,
            gamma,
            support_vectors: Vec::new(),
            coef: Vec::new(),
            bias,
        }
    }

    /// The decision value `f(x)`; its sign is the predicted label (`f > 0`
    /// → +1, else −1, as LIBSVM). A point with fewer or more coordinates than
    /// `dim` is treated as padded with zeros (LIBSVM's sparse semantics).
    pub fn decision(&self, x: &[f64]) -> f64 {
        if x.len() == self.dim && self.dim > 0 {
            // Kernel values for a block of SVs at a time (one vectorised
            // pass), then the sum in SV order.
            const BLOCK: usize = 256;
            let mut buf = [0.0f64; BLOCK];
            let isa = crate::simd::best_isa();
            let mut s = 0.0;
            for (svs, coef) in self
                .support_vectors
                .chunks(BLOCK * self.dim)
                .zip(self.coef.chunks(BLOCK))
            {
                let k = &mut buf[..coef.len()];
                rbf_row_with(isa, x, svs, self.dim, self.gamma, k);
                for (&c, &kv) in coef.iter().zip(k.iter()) {
                    s += c * kv;
                }
            }
            return s + self.bias;
        }
        let svs = self.support_vectors.chunks_exact(self.dim.max(1));
        let m = x.len().min(self.dim);
        let x_extra: f64 = x[m..].iter().map(|v| v * v).sum();
        let s: f64 = svs
            .zip(&self.coef)
            .map(|(sv, &c)| {
                let d =
                    dist2(&sv[..m], &x[..m]) + sv[m..].iter().map(|v| v * v).sum::<f64>() + x_extra;
                c * (-self.gamma * d).exp()
            })
            .sum();
        s + self.bias
    }

    /// The predicted label of `x`: `1` if `decision(x) > 0`, else `-1`.
    pub fn predict(&self, x: &[f64]) -> i8 {
        if self.decision(x) > 0.0 { 1 } else { -1 }
    }

    /// Decision values at many points, in parallel (deterministic: each value
    /// is computed exactly as [`decision`](Self::decision) does).
    pub fn decision_batch(&self, points: &Points) -> Vec<f64> {
        let dim = points.dim();
        if points.len() * self.n_sv() < 4096 {
            return points.rows().map(|x| self.decision(x)).collect();
        }
        points
            .as_flat()
            .par_chunks_exact(dim)
            .map(|x| self.decision(x))
            .collect()
    }

    /// Number of support vectors.
    pub fn n_sv(&self) -> usize {
        self.coef.len()
    }

    /// True for a model without support vectors (`f ≡ bias`).
    pub fn is_constant(&self) -> bool {
        self.coef.is_empty()
    }

    /// The support vectors as [`Points`] (none for a constant model). Fails
    /// only for a hand-built model whose fields disagree (`dim` 0, or a
    /// buffer that is not `n_sv · dim` long).
    pub fn support_vector_points(&self) -> Result<Points, SvmError> {
        Points::new(self.dim, self.support_vectors.clone())
    }
}
