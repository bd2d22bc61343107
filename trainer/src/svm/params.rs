//! Solver parameters and their validated form.
//!
//! Parameters are checked once, up front, into [`ValidatedParams`]; the solver
//! only ever sees the checked type, so it never has to guard against a
//! non-positive `C` or a NaN tolerance in its loops.

use super::error::SvmError;

/// `gamma` for the spec's value-estimation kernel width σ = 0.3:
/// `1 / (2 σ²)` ≈ 5.5556.
pub const DEFAULT_GAMMA: f64 = 1.0 / (2.0 * 0.3 * 0.3);

/// The smallest stopping tolerance (10^-12): the KKT violation comes from f64
/// gradients, whose rounding is about 10^-16 times their magnitude; a
/// smaller tolerance is never reached and the solver runs to its cap.
pub const MIN_EPS: f64 = 1e-12;

/// LIBSVM's default kernel cache size in MB (`svm-train -m`).
pub const DEFAULT_CACHE_MB: f64 = 100.0;

/// Raw, unchecked solver parameters. Turn them into [`ValidatedParams`] with
/// [`SvmParams::validate`]; every training entry point does that first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SvmParams {
    /// Box constraint `C` (> 0). By default 10 (spec §3).
    pub c: f64,
    /// RBF width: `K(x, y) = exp(-gamma ‖x − y‖²)` (> 0). By default
    /// `1/(2·0.3²)`, see [`DEFAULT_GAMMA`].
    pub gamma: f64,
    /// Stopping tolerance on the maximal KKT violation (LIBSVM's `-e`, > 0).
    /// By default 1e-3.
    pub eps: f64,
    /// Iteration cap. `None` (the default) means LIBSVM's
    /// `max(10_000_000, 100·n)`.
    pub max_iter: Option<usize>,
    /// Size of the kernel row cache in MB, used when the kernel is computed on
    /// the fly (LIBSVM's `-m`). By default 100.
    pub cache_mb: f64,
}

impl Default for SvmParams {
    fn default() -> Self {
        SvmParams {
            c: 10.0,
            gamma: DEFAULT_GAMMA,
            eps: 1e-3,
            max_iter: None,
            cache_mb: DEFAULT_CACHE_MB,
        }
    }
}

impl SvmParams {
    /// Check every parameter; the first one out of range is reported.
    pub fn validate(&self) -> Result<ValidatedParams, SvmError> {
        if !(self.c.is_finite() && self.c > 0.0) {
            return Err(SvmError::InvalidC(self.c));
        }
        check_gamma(self.gamma)?;
        if !(self.eps.is_finite() && self.eps >= MIN_EPS) {
            return Err(SvmError::InvalidEps(self.eps));
        }
        if self.max_iter == Some(0) {
            return Err(SvmError::InvalidMaxIter);
        }
        if !(self.cache_mb.is_finite() && self.cache_mb > 0.0) {
            return Err(SvmError::InvalidCacheSize(self.cache_mb));
        }
        Ok(ValidatedParams(*self))
    }
}

/// Reject a gamma that is not positive and finite.
pub(crate) fn check_gamma(gamma: f64) -> Result<(), SvmError> {
    if gamma.is_finite() && gamma.is_normal() && gamma > 0.0 {
        Ok(())
    } else {
        Err(SvmError::InvalidGamma(gamma))
    }
}

/// Parameters that passed [`SvmParams::validate`]. Read-only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidatedParams(SvmParams);

impl ValidatedParams {
    /// `C`.
    pub fn c(&self) -> f64 {
        self.0.c
    }
    /// `gamma`.
    pub fn gamma(&self) -> f64 {
        self.0.gamma
    }
    /// Stopping tolerance.
    pub fn eps(&self) -> f64 {
        self.0.eps
    }
    /// Kernel cache size in MB.
    pub fn cache_mb(&self) -> f64 {
        self.0.cache_mb
    }
    /// The iteration cap for a problem with `n` points: the explicit one, or
    /// LIBSVM's `max(10_000_000, 100·n)`.
    pub fn max_iter(&self, n: usize) -> usize {
        self.0
            .max_iter
            .unwrap_or_else(|| n.saturating_mul(100).max(10_000_000))
    }
    /// The parameters as given.
    pub fn raw(&self) -> &SvmParams {
        &self.0
    }
}

/// Check that every label is ±1 and that there is one per point.
pub(crate) fn check_labels(labels: &[i8], n: usize) -> Result<(), SvmError> {
    if labels.len() != n {
        return Err(SvmError::LengthMismatch {
            what: "labels",
            expected: n,
            found: labels.len(),
        });
    }
    if let Some((index, &value)) = labels.iter().enumerate().find(|&(_, &l)| l != 1 && l != -1) {
        return Err(SvmError::InvalidLabel { index, value });
    }
    Ok(())
}
