//! svrl-trainer: everything that runs on the host to turn trials into a
//! deployable model.
//!
//! * [`svm`] — C-SVC with the RBF kernel trained by SMO (LIBSVM's algorithm),
//!   with precomputed, growable kernel matrices for repeated fits.
//! * [`data`] — collected transitions, the collection rule, the SPEC §5 CSV.
//! * [`kernels`] — kernel caches that grow with the data across trials.
//! * [`value`] — staged value estimation (paper §4.2).
//! * [`generalize`] — the per-action generalization SVMs `g_k` (§4.3).
//! * [`learn`] — the learning loop (`trainer learn`) and `trainer fit`.
//! * [`params`] — the parameters, their defaults and validation.
//! * [`commands`] — the `learn`, `fit` and `inspect` commands.
//! * [`record`], [`io`] — per-trial records and atomic file output.
#![warn(missing_docs)]

pub mod baselines;
pub mod commands;
pub mod data;
pub mod evaluate;
pub mod experiment;
pub mod export;
pub mod generalize;
pub mod io;
pub mod kernels;
pub mod learn;
pub mod params;
pub mod plot;
pub mod record;
mod simd;
pub mod svm;
pub mod value;
