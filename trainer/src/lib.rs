//! svrl-trainer: everything that runs on the host to turn trials into a
//! deployable model, and the experiments that compare it with baselines.
//!
//! * [`learn`]: the learning core: the learning modes behind one interface
//!   ([`learn::Mode`], [`learn::learn_in`]), what the binary, the
//!   experiment and the Python package call to learn in any world, and what
//!   both modes share (the run's parameters [`learn::LearnParams`], the data
//!   set, the transition log, the model file's contents, the errors).
//! * [`paper`]: the paper's method (SPEC §2): kernel caches, value
//!   estimation, generalization, the learner and the learning loop
//!   (`trainer learn --method paper`, `trainer fit`).
//! * [`svm_q`]: the `svm-q` learning mode, an extension of the paper's
//!   method (value iteration on the collected transitions, per-action
//!   least-squares SVM regressions, the greedy deploy rule); the default
//!   of `trainer learn`.
//! * [`svm`]: C-SVC with the RBF kernel trained by SMO (LIBSVM's
//!   algorithm), with precomputed, growable kernel matrices for repeated
//!   fits, and LIBSVM's file formats.
//! * [`experiment`]: the paper's experiments (SPEC §4): runs of the method
//!   and of the [`experiment::baselines`], statistics, output files,
//!   figures.
//! * [`task`]: the task the trainer learns (its shape and names, from any
//!   world)
//!   and the transition every learner learns from.
//! * [`trial_record`]: the per-trial record every learner reports.
//! * [`io`]: file output (atomic for regular files, through for devices).
//! * [`budget`]: the memory budget every input-sized structure is checked
//!   against before it is allocated.
//! * [`evaluate`]: a model scored closed loop (mean ± std of return and
//!   length over seeded episodes, `trainer evaluate`).
//! * [`deploy`]: deployment, the model transforms for the chip: int16
//!   models from f32 ones, their fidelity, footprints, and a model as C
//!   source (byte array, or CMSIS-DSP SVMs).
//! * [`external`]: a world simulated by another process (`learn --env-cmd`).
//!
//! The `trainer` binary (`src/bin/trainer/`) is the command line over these
//! modules: it parses and resolves flags into the validated configurations
//! ([`learn::ValidParams`], [`experiment::ExperimentConfig`], …) that the
//! library's entry points take.
#![warn(missing_docs)]

pub mod budget;
pub mod deploy;
pub mod evaluate;
pub mod experiment;
pub mod external;
pub mod io;
pub mod learn;
pub mod names;
pub mod paper;
mod simd;
pub mod svm;
pub mod svm_q;
pub mod task;
#[cfg(test)]
mod test_support;
pub mod trial_record;
pub mod world;
