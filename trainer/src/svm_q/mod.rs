//! The `svm-q` learning mode: an extension of the paper's method (SPEC §2)
//! that learns a cost-to-go from every collected transition by value
//! iteration on the data, and deploys per-action RBF regressions of it
//! that svrl-core runs with the greedy rule. `docs/extension.md` says what
//! it changes against the paper and why.
//!
//! It learns the navigation task only (its sample model's metric wraps
//! the bearings); for another world `trainer learn` and `fit` refuse it.
//! It shares the paper mode's data set and collection rule
//! ([`crate::method::Dataset`]), its model-file contents
//! ([`crate::method::generalize::deployable_spec`]) and decision-function
//! type ([`crate::svm::SvmModel`]).
//!
//! | file | what |
//! |---|---|
//! | `params.rs` | [`QParams`]: the mode's parameters (`[svm_q]` of a config file), defaults and validation |
//! | `values.rs` | value iteration on the collected transitions as a sample model |
//! | `lssvm.rs` | the fixed-size least-squares SVM regression (nalgebra's Cholesky) |
//! | `learner.rs` | [`QLearner`]: one run's state and its step (collection, retraining) |
//! | `learning_loop.rs` | [`run`] (`trainer learn`) and [`fit`] (`trainer fit`) |
//! | `log.rs` | the transition log with trial and part numbers |

/// The observation dimension of the task the mode learns (navigation).
pub(crate) const DIM: usize = svrl_core::world::NavWorld::OBS_DIM;
/// The action count of the task the mode learns (navigation).
pub(crate) const N_ACTIONS: usize = svrl_core::world::NavWorld::N_ACTIONS;

/// The first [`DIM`] components of `x` as an array (zero-padded; the
/// mode's observations are the navigation task's, of exactly [`DIM`]).
pub(crate) fn fixed(x: &[f32]) -> [f32; DIM] {
    let mut a = [0.0; DIM];
    for (d, &v) in a.iter_mut().zip(x) {
        *d = v;
    }
    a
}

pub mod learner;
pub mod learning_loop;
pub mod log;
pub mod lssvm;
pub mod params;
pub mod values;

pub use learner::{METHOD_NAME, QLearner, QRetrain};
pub use learning_loop::{QRunOutput, fit, run};
pub use params::{QParams, Targets};
