//! C-SVC with the RBF kernel, trained by SMO the way LIBSVM does it (spec §3).
//!
//! * [`train`] — points + labels in, [`SvmModel`] out. The convenience entry
//!   point: it builds a full [`KernelMatrix`] when it fits in
//!   `cache_mb`, and otherwise computes kernel rows on the fly through an LRU
//!   row cache of `cache_mb`.
//! * [`solve`] — the precomputed path: one [`KernelMatrix`] reused for many
//!   label sets (the value-estimation stages train the same points ~30
//!   times). Accepts a warm start (alpha seeding). [`solve_subset`] does the
//!   same for a subset of the matrix's points.
//! * [`decision_on_training`] — `f` at every training point, from the matrix,
//!   without a single `exp`. [`SvmModel::decision`] /
//!   [`SvmModel::decision_batch`] evaluate a model anywhere.
//! * [`libsvm_format`] reads and writes LIBSVM's data and model files;
//!   [`cli`] has the `svm-train` / `svm-predict` commands; [`mod@bench`] times
//!   the solver against LIBSVM's `svm-train`.
//!
//! The solver (the private `smo` module) reproduces LIBSVM's algorithm:
//! WSS 2 working-set selection, LIBSVM's update, stopping rule, `rho` and
//! objective. It does **not** shrink (there is little to shrink on this
//! task's problems, see the `smo` module source; the `smo` bench times it
//! against `svm-train` with shrinking) and keeps everything in f64 (LIBSVM stores `Q` in
//! f32), so results agree with LIBSVM to the stopping tolerance, not
//! bitwise: on the committed fixtures the objective to 1e-7 relative, the
//! SV count exactly, held-out decision values to 7.3e-5 of their scale.
//!
//! A warm start ([`solve`] with `warm_start`) saves iterations in
//! proportion to how close the seed is: 15–21 % over 30 nested stage label
//! sets (measured, n = 500 and 2000); seeding with the exact solution takes
//! at most one iteration.
//!
//! ```
//! use svrl_trainer::svm::{train, Points, SvmParams};
//! let pts = Points::from_rows(&[[0.0, 0.0], [0.1, 0.0], [1.0, 1.0], [1.1, 1.0]])?;
//! let model = train(&pts, &[1, 1, -1, -1], &SvmParams::default())?;
//! assert!(model.decision(&[0.05, 0.0]) > 0.0);
//! assert!(model.decision(&[1.05, 1.0]) < 0.0);
//! # Ok::<(), svrl_trainer::svm::SvmError>(())
//! ```

pub mod bench;
pub mod cli;
mod kernel;
pub mod libsvm_format;
mod params;
mod smo;

use rayon::prelude::*;

pub use kernel::{KernelMatrix, Points, cross_kernel, rbf};
pub use params::{
    DEFAULT_CACHE_MB, DEFAULT_GAMMA, StopReason, SvmError, SvmParams, ValidatedParams,
};

use kernel::{CachedRbf, KernelRows, SubsetRows};
pub(crate) use kernel::{rbf_row_with, with_headroom};
use params::check_labels;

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
    /// that a later warm start can continue it ([`solve_continued`]).
    pub gradient: Vec<f64>,
}

impl Solution {
    /// The constant solution for a one-class label set.
    fn constant(n: usize, label: i8) -> Solution {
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

/// Checks shared by every entry point. Returns `Some(label)` when only one
/// class is present.
fn check_problem(n: usize, labels: &[i8], warm: Option<&[f64]>) -> Result<Option<i8>, SvmError> {
    if n == 0 {
        return Err(SvmError::EmptyTrainingSet);
    }
    check_labels(labels, n)?;
    if let Some(w) = warm
        && w.len() != n
    {
        return Err(SvmError::LengthMismatch {
            what: "warm start",
            expected: n,
            found: w.len(),
        });
    }
    let first = labels[0];
    Ok(labels.iter().all(|&l| l == first).then_some(first))
}

fn run<R: KernelRows>(
    rows: &mut R,
    labels: &[i8],
    params: &ValidatedParams,
    warm: Option<&[f64]>,
    earlier: Option<smo::Earlier<'_>>,
) -> Solution {
    let y: Vec<f64> = labels.iter().map(|&l| f64::from(l)).collect();
    let c = params.c();
    let alpha0 = match warm {
        Some(w) => smo::repair_warm_start(w, &y, c),
        None => vec![0.0; y.len()],
    };
    let max_iter = params.max_iter(y.len());
    let isa = crate::simd::best_isa();
    let raw = smo::solve_with(isa, rows, &y, c, params.eps(), max_iter, alpha0, earlier);
    let n_sv = raw.alpha.iter().filter(|&&a| a > 0.0).count();
    Solution {
        alpha: raw.alpha,
        bias: -raw.rho,
        iterations: raw.iterations,
        objective: raw.objective,
        stop: raw.stop,
        n_sv,
        gradient: raw.f,
    }
}

/// Validates `params` for training on `kernel` (same gamma).
fn validate_for(kernel: &KernelMatrix, params: &SvmParams) -> Result<ValidatedParams, SvmError> {
    let p = params.validate()?;
    if p.gamma() != kernel.gamma() {
        return Err(SvmError::GammaMismatch {
            kernel: kernel.gamma(),
            params: p.gamma(),
        });
    }
    Ok(p)
}

/// Train on a precomputed kernel matrix with the given labels (±1, one per
/// point of the matrix). `params.gamma` must equal `kernel.gamma()`;
/// `params.cache_mb` is not used.
///
/// `warm_start`, if given, is an initial alpha per point (e.g. the
/// [`Solution::alpha`] of a previous training on the same points with other
/// labels). It is made feasible first — non-finite entries to 0, clipped to
/// `[0, C]`, then the heavier class scaled down until `Σ y_i α_i = 0` — and
/// the solver then runs to the same stopping rule as a cold start, so the
/// result agrees with a cold start to the tolerance.
///
/// A one-class label set gives the constant solution (bias ±1, no SVs,
/// [`StopReason::SingleClass`]) without solving.
pub fn solve(
    kernel: &KernelMatrix,
    labels: &[i8],
    params: &SvmParams,
    warm_start: Option<&[f64]>,
) -> Result<Solution, SvmError> {
    let p = validate_for(kernel, params)?;
    let n = kernel.len();
    if let Some(label) = check_problem(n, labels, warm_start)? {
        return Ok(Solution::constant(n, label));
    }
    Ok(run(&mut &*kernel, labels, &p, warm_start, None))
}

/// Like [`solve`], warm-started from `earlier`, a solution (with labels
/// `earlier_labels`) on the first `earlier.alpha.len() ≤ n` points of the
/// same `kernel`: its alphas, extended with zeros and made feasible for
/// `labels`, are the start, and its gradient is updated for what changed
/// instead of being recomputed from every support vector. The result is a
/// solution to the same tolerance; it differs from a [`solve`] with the
/// same warm start only by rounding, and is a function of its inputs.
pub fn solve_continued(
    kernel: &KernelMatrix,
    labels: &[i8],
    params: &SvmParams,
    earlier: &Solution,
    earlier_labels: &[i8],
) -> Result<Solution, SvmError> {
    let p = validate_for(kernel, params)?;
    let n = kernel.len();
    let np = earlier.alpha.len();
    if np > n {
        return Err(SvmError::LengthMismatch {
            what: "earlier solution (at most the kernel's points)",
            expected: n,
            found: np,
        });
    }
    if earlier.gradient.len() != np {
        return Err(SvmError::LengthMismatch {
            what: "earlier gradient",
            expected: np,
            found: earlier.gradient.len(),
        });
    }
    check_labels(earlier_labels, np)?;
    let mut warm = earlier.alpha.clone();
    warm.resize(n, 0.0);
    if let Some(label) = check_problem(n, labels, Some(&warm))? {
        return Ok(Solution::constant(n, label));
    }
    let y0: Vec<f64> = earlier_labels.iter().map(|&l| f64::from(l)).collect();
    let e = smo::Earlier {
        y: &y0,
        alpha: &earlier.alpha,
        f: &earlier.gradient,
    };
    Ok(run(&mut &*kernel, labels, &p, Some(&warm), Some(e)))
}

/// Like [`solve`], on the sub-problem made of the points `indices` of
/// `kernel` (distinct, in range; `labels` and `warm_start` are per index).
/// Kernel rows of the subset are gathered on demand into a row cache of
/// `params.cache_mb`. The returned [`Solution`] is indexed like `indices`.
pub fn solve_subset(
    kernel: &KernelMatrix,
    indices: &[usize],
    labels: &[i8],
    params: &SvmParams,
    warm_start: Option<&[f64]>,
) -> Result<Solution, SvmError> {
    let p = validate_for(kernel, params)?;
    let mut seen = vec![false; kernel.len()];
    for &i in indices {
        if i >= kernel.len() || seen[i] {
            return Err(SvmError::InvalidSubset {
                index: i,
                len: kernel.len(),
            });
        }
        seen[i] = true;
    }
    let n = indices.len();
    if let Some(label) = check_problem(n, labels, warm_start)? {
        return Ok(Solution::constant(n, label));
    }
    let mut rows = SubsetRows::new(kernel, indices, p.cache_mb());
    Ok(run(&mut rows, labels, &p, warm_start, None))
}

/// Decision values `f_i = Σ_j α_j y_j K_ij + b` at every training point of
/// `kernel`, from the matrix (no kernel evaluations). `labels` and `sol`
/// must be those of a [`solve`] on this matrix; mismatched lengths give an
/// empty vector.
pub fn decision_on_training(kernel: &KernelMatrix, labels: &[i8], sol: &Solution) -> Vec<f64> {
    let n = kernel.len();
    if labels.len() != n || sol.alpha.len() != n {
        return Vec::new();
    }
    let mut f = vec![sol.bias; n];
    for (j, (&a, &y)) in sol.alpha.iter().zip(labels).enumerate() {
        if a > 0.0 {
            let s = a * f64::from(y);
            // K is symmetric: column j is row j.
            for (fi, &k) in f.iter_mut().zip(kernel.row(j)) {
                *fi += s * k;
            }
        }
    }
    f
}

/// Problems up to this many points always use a precomputed matrix in
/// [`train`], whatever `cache_mb` says.
const ALWAYS_PRECOMPUTE: usize = 2048;

/// Train a model on `points` with `labels` (±1). Validates everything first.
///
/// Kernel: a precomputed [`KernelMatrix`] if `n ≤ 2048` or the `n × n`
/// matrix fits in `params.cache_mb`; otherwise rows computed on the fly with
/// an LRU cache of `params.cache_mb`.
pub fn train(points: &Points, labels: &[i8], params: &SvmParams) -> Result<SvmModel, SvmError> {
    let p = params.validate()?;
    let n = points.len();
    let sol = if let Some(label) = check_problem(n, labels, None)? {
        Solution::constant(n, label)
    } else if n <= ALWAYS_PRECOMPUTE
        || n.saturating_mul(n).saturating_mul(8) as f64 <= p.cache_mb() * 1024.0 * 1024.0
    {
        let k = KernelMatrix::rbf(points, p.gamma())?;
        run(&mut &k, labels, &p, None, None)
    } else {
        let mut rows = CachedRbf::new(points, p.gamma(), p.cache_mb());
        run(&mut rows, labels, &p, None, None)
    };
    Ok(SvmModel::from_solution(points, labels, &sol, p.gamma()))
}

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
    /// SMO iterations of the training.
    pub iterations: usize,
    /// Dual objective of the training.
    pub objective: f64,
    /// Why the training stopped.
    pub stop: StopReason,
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
            iterations: sol.iterations,
            objective: sol.objective,
            stop: sol.stop,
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
            iterations: 0,
            objective: 0.0,
            stop: StopReason::SingleClass,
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
                kernel::rbf_row_with(isa, x, svs, self.dim, self.gamma, k);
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
                let d = kernel::dist2(&sv[..m], &x[..m])
                    + sv[m..].iter().map(|v| v * v).sum::<f64>()
                    + x_extra;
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

#[cfg(test)]
mod tests;
