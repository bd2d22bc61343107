//! The `svm-q` learning mode: an extension of the paper's method (SPEC §2)
//! that learns a cost-to-go from every collected transition by value
//! iteration on the data, and deploys per-action RBF regressions of it
//! that svrl-core runs with the largest-value (greedy or ε-greedy) rule. `docs/extension.md` says what
//! it changes against the paper and why.
//!
//! It learns any world: its metric comes from the world's declared
//! bounds ([`values::Geometry`]: units from the ranges, periodic
//! components on the circle), its costs from the world's rewards, and a
//! terminal state (the goal, or a failure) has no value beyond it. It
//! shares with the paper's method the learning core [`crate::learn`]: the
//! run's parameters, the data set and collection rule
//! ([`crate::learn::Dataset`]), the model file's contents
//! ([`crate::learn::deployable_spec`]) and the errors; and the
//! decision-function type ([`crate::svm::SvmModel`]).
//!
//! | file | what |
//! |---|---|
//! | `params.rs` | [`QParams`]: the mode's parameters (`[svm_q]` of a config file), defaults and validation |
//! | `values/` | value iteration on the collected transitions as a sample model |
//! | `lssvm.rs` | the fixed-size least-squares SVM regression (nalgebra's Cholesky) |
//! | `learner.rs` | [`QLearner`]: one run's state and its step (collection, retraining) |
//! | `learning_loop.rs` | [`run`] (`trainer learn`) and [`fit`] (`trainer fit`) |
//! | `log.rs` | the transition log with trial and part numbers |

pub mod learner;
pub mod learning_loop;
pub mod log;
pub mod lssvm;
pub mod params;
pub mod values;

pub use learner::{METHOD_NAME, QLearner, QRetrain};
pub use learning_loop::{QRunOutput, fit, run};
pub use params::{QParams, Targets};
