//! The paper's method (SPEC §2, paper §4): state generalization with SVMs.
//!
//! After each trial that reaches the goal, its last `L` transitions are
//! collected; value estimation trains `m` stages of SVMs per action on them
//! and gives every state a value index; generalization trains one SVM `g_k`
//! per action on "does the value rise after this action"; the four `g_k`
//! are the deployed model. What it shares with mode `svm-q` (the run's
//! parameters, the data set and collection rule, the transition log, the
//! model file's contents, the errors) is the learning core, [`crate::learn`].
//!
//! | file | what |
//! |---|---|
//! | `kernel_cache.rs` | [`KernelCache`]: the kernel matrices and evaluation columns, grown trial by trial |
//! | `value.rs` | staged value estimation (paper §4.2) |
//! | `generalize.rs` | the generalization SVMs `g_k` (paper §4.3) and the model file's contents |
//! | `warm_start.rs` | the solutions one retraining hands to the next |
//! | `fit_log.rs` | the log of a retraining's SVM fits (for benchmarks against LIBSVM) |
//! | `learner.rs` | [`Learner`]: one run's state and its step after a success (collection, retraining) |
//! | `learning_loop.rs` | [`run`] (`trainer learn`) and [`fit`] (`trainer fit`) |

pub mod fit_log;
pub mod generalize;
pub mod kernel_cache;
pub mod learner;
pub mod learning_loop;
pub mod value;
pub mod warm_start;

pub use kernel_cache::KernelCache;
pub use learner::{Chain, Learner, Retrain};
pub use learning_loop::{RunOutput, fit, run};
