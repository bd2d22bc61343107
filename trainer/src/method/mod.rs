//! The paper's method (SPEC §2, paper §4): state generalization with SVMs.
//!
//! After each trial that reaches the goal, its last `L` transitions are
//! collected; value estimation trains `m` stages of SVMs per action on them
//! and gives every state a value index; generalization trains one SVM `g_k`
//! per action on "does the value rise after this action"; the four `g_k`
//! are the deployed model.
//!
//! | file | what |
//! |---|---|
//! | `params.rs` | [`LearnParams`]: every parameter of the method and the task, their defaults (the SPEC) and validation into [`ValidParams`] |
//! | `dataset.rs` | [`Transition`], [`Dataset`]: the collected data `D_k` and the collection rule |
//! | `transition_csv.rs` | the transition log of SPEC §5 (`learn --transitions`, `fit`) |
//! | `kernel_cache.rs` | [`KernelCache`]: the kernel matrices and evaluation columns, grown trial by trial |
//! | `value.rs` | staged value estimation (paper §4.2) |
//! | `generalize.rs` | the generalization SVMs `g_k` (paper §4.3) and the model file's contents |
//! | `warm_start.rs` | the solutions one retraining hands to the next |
//! | `fit_log.rs` | the log of a retraining's SVM fits (for benchmarks against LIBSVM) |
//! | `learner.rs` | [`Learner`]: one run's state and its step after a success (collection, retraining) |
//! | `learning_loop.rs` | [`run`] (`trainer learn`) and [`fit`] (`trainer fit`) |

pub mod dataset;
pub mod fit_log;
pub mod generalize;
pub mod kernel_cache;
pub mod learner;
pub mod learning_loop;
pub mod params;
pub mod transition_csv;
pub mod value;
pub mod warm_start;

pub use dataset::{Dataset, Transition};
pub use kernel_cache::KernelCache;
pub use learner::{Chain, LearnError, Learner, Retrain};
pub use learning_loop::{RunOutput, fit, run};
pub use params::{HeadingChoice, LearnMethod, LearnParams, ParamError, ValidParams};
