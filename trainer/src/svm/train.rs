//! The training entry points, LIBSVM's `svm_train` for one C-SVC: checks,
//! then the SMO solver ([`super::smo`]) on a kernel-row provider.
//!
//! * [`train`]: points and labels in, an [`SvmModel`] (and the dual
//!   [`Solution`]) out; builds a full [`KernelMatrix`] when it fits in
//!   `cache_mb`, and otherwise computes kernel rows on the fly through an LRU
//!   row cache of `cache_mb`.
//! * [`solve`]: one precomputed [`KernelMatrix`] reused for many label sets
//!   (the value-estimation stages train the same points ~30 times), with an
//!   optional warm start (alpha seeding); [`solve_continued`] also continues
//!   an earlier solve's gradient; [`solve_subset`] solves on a subset of the
//!   matrix's points.
//! * [`decision_on_training`]: `f` at every training point, from the matrix,
//!   without a single `exp`.

use super::error::SvmError;
use super::kernel_matrix::{KernelMatrix, KernelRows};
use super::model::SvmModel;
use super::params::{SvmParams, ValidatedParams, check_labels};
use super::points::Points;
use super::row_cache::{CachedRbf, SubsetRows};
use super::smo;
use super::solution::Solution;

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

/// Fits that stopped at the iteration cap, in this process.
static CAP_HITS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// How many fits in this process (all threads) stopped at the iteration cap
/// instead of converging (their solutions are the best found, not optimal).
pub fn iteration_cap_hits() -> u64 {
    CAP_HITS.load(std::sync::atomic::Ordering::Relaxed)
}

pub(super) fn run<R: KernelRows>(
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
    if raw.stop == smo::StopReason::MaxIterations {
        CAP_HITS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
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
/// [`StopReason::SingleClass`](super::StopReason::SingleClass)) without solving.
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
pub fn train(points: &Points, labels: &[i8], params: &SvmParams) -> Result<Trained, SvmError> {
    let p = params.validate()?;
    let n = points.len();
    let solution = if let Some(label) = check_problem(n, labels, None)? {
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
    let model = SvmModel::from_solution(points, labels, &solution, p.gamma());
    Ok(Trained { model, solution })
}

/// What [`train`] returns: the model and the dual solution it keeps the
/// support vectors of (iterations, objective and why the solver stopped).
#[derive(Debug, Clone, PartialEq)]
pub struct Trained {
    /// The decision function.
    pub model: SvmModel,
    /// The solution it came from.
    pub solution: Solution,
}
