//! [`SvmError`]: everything that can be wrong with a training problem or
//! its parameters. No function of the solver panics on bad input; it
//! returns one of these.

/// A training problem or solver parameter that cannot be used.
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
    #[error(
        "the stopping tolerance eps must be finite and at least 1e-12 (below it f64 rounding keeps the solver from stopping), got {0}"
    )]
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
    /// A kernel structure would pass the memory budget.
    #[error(transparent)]
    Budget(#[from] crate::budget::BudgetError),
}
