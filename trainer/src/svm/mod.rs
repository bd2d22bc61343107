//! C-SVC with the RBF kernel, trained by SMO the way LIBSVM does it (SPEC §3).
//!
//! The files follow LIBSVM's seams:
//!
//! | file | what | LIBSVM |
//! |---|---|---|
//! | `train.rs` | the entry points [`train`], [`solve`], [`solve_continued`], [`solve_subset`], [`decision_on_training`] | `svm_train` |
//! | `solution.rs` | the dual [`Solution`] of a training | `SolutionInfo` |
//! | `smo.rs` | the solver loop: update of a pair, stopping rule, `rho`, objective, warm-start repair | `Solver::Solve`, `calculate_rho` |
//! | `working_set.rs` | second-order working-set selection over the gradient as the solver keeps it | `Solver::select_working_set` |
//! | `kernel_matrix.rs` | the precomputed, growable [`KernelMatrix`] and the interface the solver reads kernels through | `QMatrix`, `SVC_Q` |
//! | `row_cache.rs` | kernel rows computed on demand into an LRU cache | `Cache` |
//! | `rbf.rs` | the RBF kernel and its portable, vectorised `exp` | `Kernel::kernel_rbf` |
//! | `model.rs` | [`SvmModel`], a trained decision function | `svm_model`, `svm_predict` |
//! | `params.rs`, `error.rs` | [`SvmParams`] and their validated form, [`SvmError`] | `svm_check_parameter` |
//! | `points.rs` | [`Points`], the checked point sets | `svm_node` |
//! | `libsvm_format.rs` | LIBSVM's data and model files, with their own [`FormatError`](libsvm_format::FormatError) | `svm-train.c`, `svm_save_model` |
//!
//! The solver reproduces LIBSVM's algorithm (WSS 2 working-set selection,
//! LIBSVM's update, stopping rule, `rho` and objective). It does **not**
//! shrink and keeps everything in f64 (LIBSVM stores `Q` in f32), so results
//! agree with LIBSVM to the stopping tolerance, not bitwise; the tests hold
//! them to SPEC §3 on committed LIBSVM fixtures (`trainer/fixtures/libsvm/`).
//! A warm start ([`solve`] with `warm_start`) saves iterations in
//! proportion to how close the seed is; seeding with the exact solution
//! takes at most one iteration.
//!
//! ```
//! use svrl_trainer::svm::{train, Points, SvmParams};
//! let pts = Points::from_rows(&[[0.0, 0.0], [0.1, 0.0], [1.0, 1.0], [1.1, 1.0]])?;
//! let model = train(&pts, &[1, 1, -1, -1], &SvmParams::default())?.model;
//! assert!(model.decision(&[0.05, 0.0]) > 0.0);
//! assert!(model.decision(&[1.05, 1.0]) < 0.0);
//! # Ok::<(), svrl_trainer::svm::SvmError>(())
//! ```

mod error;
mod kernel_matrix;
pub mod libsvm_format;
mod model;
mod params;
mod points;
mod rbf;
mod row_cache;
mod smo;
mod solution;
mod train;
mod working_set;

pub use error::SvmError;
pub use kernel_matrix::KernelMatrix;
pub use model::SvmModel;
pub use params::{DEFAULT_CACHE_MB, DEFAULT_GAMMA, SvmParams, ValidatedParams};
pub use points::Points;
pub use rbf::rbf;
pub use smo::StopReason;
pub use solution::Solution;
pub use train::{
    Trained, decision_on_training, iteration_cap_hits, solve, solve_continued, solve_subset, train,
};

pub(crate) use kernel_matrix::with_headroom;
pub(crate) use rbf::rbf_row_with;

#[cfg(test)]
mod tests;
