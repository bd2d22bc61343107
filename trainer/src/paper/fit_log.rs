//! The log of a retraining's SVM trainings: each fit as data (which action,
//! which stage, which points and labels), so that a benchmark can hand the
//! very same fits to another solver (LIBSVM's `svm-train`).

/// One SVM training of a retraining, as data: which action, which stage
/// (`None` for generalization), which points of `D_k` and their labels. A
/// retraining can log these so that a benchmark can hand the very same fits
/// to another solver (LIBSVM).
#[derive(Debug, Clone, PartialEq)]
pub struct FitProblem {
    /// Action k.
    pub action: usize,
    /// Value stage j, or `None` for the generalization SVM `g_k`.
    pub stage: Option<usize>,
    /// Indices into `D_k` (`Dataset::of_action(k)`) of the training points.
    pub points: Vec<usize>,
    /// Their labels (±1).
    pub labels: Vec<i8>,
}
