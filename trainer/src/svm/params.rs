//! Solver parameters, their validated form, the error type and the stop
//! reason.
//!
//! Parameters are checked once, up front, into [`ValidatedParams`]; the solver
//! only ever sees the checked type, so it never has to guard against a
//! non-positive `C` or a NaN tolerance in its loops.

use std::path::PathBuf;

/// `gamma` for the spec's value-estimation kernel width σ = 0.3:
/// `1 / (2 σ²)` ≈ 5.5556.
pub const DEFAULT_GAMMA: f64 = 1.0 / (2.0 * 0.3 * 0.3);

/// LIBSVM's default kernel cache size in MB (`svm-train -m`).
pub const DEFAULT_CACHE_MB: f64 = 100.0;

/// Everything that can go wrong in this module. No function of the module
/// panics on bad input; it returns one of these.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SvmError {
    /// The training set has no points.
    #[error("the training set is empty")]
    EmptyTrainingSet,
    /// `C` must be positive and finite.
    #[error("C must be positive and finite, got {0}")]
    InvalidC(f64),
    /// `gamma` must be positive and finite.
    #[error("gamma must be positive and finite, got {0}")]
    InvalidGamma(f64),
    /// The stopping tolerance must be positive and finite.
    #[error("the stopping tolerance eps must be positive and finite, got {0}")]
    InvalidEps(f64),
    /// The kernel cache size must be positive and finite (in MB).
    #[error("the kernel cache size must be positive and finite (MB), got {0}")]
    InvalidCacheSize(f64),
    /// An explicit iteration cap must be at least 1.
    #[error("max_iter must be at least 1 when given, got 0")]
    InvalidMaxIter,
    /// Points must have at least one coordinate.
    #[error("points must have dimension at least 1, got 0")]
    ZeroDimension,
    /// A flat coordinate buffer whose length is not a multiple of the dimension.
    #[error("{len} coordinates do not split into points of dimension {dim}")]
    RaggedData {
        /// Length of the buffer.
        len: usize,
        /// The dimension asked for.
        dim: usize,
    },
    /// A point of the wrong dimension.
    #[error("point {index} has dimension {found}, expected {expected}")]
    DimensionMismatch {
        /// Index of the offending point (within the rows or points passed).
        index: usize,
        /// The dimension of the other points.
        expected: usize,
        /// Its dimension.
        found: usize,
    },
    /// A coordinate that is NaN or infinite.
    #[error("point {index}, coordinate {coord}, is not finite ({value})")]
    NonFinitePoint {
        /// Index of the point.
        index: usize,
        /// Index of the coordinate within the point.
        coord: usize,
        /// The value found.
        value: f64,
    },
    /// A label other than +1 or -1.
    #[error("label {index} is {value}; labels must be +1 or -1")]
    InvalidLabel {
        /// Index of the label.
        index: usize,
        /// The value found.
        value: i8,
    },
    /// Two inputs that must have one entry per point do not.
    #[error("{what} has {found} entries but there are {expected} points")]
    LengthMismatch {
        /// Which input (`"labels"`, `"warm start"`, ...).
        what: &'static str,
        /// The number of points.
        expected: usize,
        /// The number of entries given.
        found: usize,
    },
    /// [`solve`](super::solve) was given parameters whose gamma differs from the
    /// one the kernel matrix was built with.
    #[error(
        "the kernel matrix was built with gamma = {kernel}, but the parameters say gamma = {params}"
    )]
    GammaMismatch {
        /// The kernel matrix's gamma.
        kernel: f64,
        /// The parameters' gamma.
        params: f64,
    },
    /// A subset index that is out of range or repeated.
    #[error("subset index {index} is out of range or repeated (the kernel has {len} points)")]
    InvalidSubset {
        /// The offending index.
        index: usize,
        /// Number of points in the kernel matrix.
        len: usize,
    },
    /// The `n × n` kernel matrix cannot be allocated.
    #[error("a kernel matrix for {n} points does not fit in memory")]
    KernelTooLarge {
        /// Number of points.
        n: usize,
    },
    /// A malformed line in a LIBSVM data or model file.
    #[error("{file}:{line}: {field}: {message}")]
    Parse {
        /// The file (or source name) being read.
        file: String,
        /// 1-based line number.
        line: usize,
        /// Which field of the line (e.g. `"field 3"`, `"label"`, `"rho"`).
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The maximal KKT violation fell below `eps`.
    Converged,
    /// The iteration cap was reached first; the solution is feasible but not
    /// optimal to `eps`.
    MaxIterations,
    /// Only one class was present: the model is the constant ±1 and no
    /// optimisation was run.
    SingleClass,
}

impl StopReason {
    /// A short lowercase name (`converged`, `max_iterations`, `single_class`).
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::MaxIterations => "max_iterations",
            StopReason::SingleClass => "single_class",
        }
    }
}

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
        if !(self.eps.is_finite() && self.eps > 0.0) {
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
    if gamma.is_finite() && gamma > 0.0 {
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
