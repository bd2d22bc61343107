//! [`ExperimentError`]: why an experiment failed, naming the method, run
//! and seed, or the file.

use std::path::PathBuf;

use super::baselines::BaselineError;
use super::method::Method;
use super::plot::PlotError;
use crate::evaluate::protocol::EvalError;
use crate::io::WriteError;
use crate::learn::LearnError;

/// Why an experiment failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The experiment has no run.
    #[error("an experiment needs at least 1 run")]
    NoRuns,
    /// The experiment has no method.
    #[error("an experiment needs at least 1 method")]
    NoMethods,
    /// The final policies would be evaluated on no episode.
    #[error("--greedy-episodes must be at least 1 (a success rate of 0 episodes means nothing)")]
    NoGreedyEpisodes,
    /// A thread count out of range (`--threads` or `RAYON_NUM_THREADS`).
    #[error("{what} is {value}; it must be a number from 1 to {max}")]
    Threads {
        /// Where the count came from.
        what: &'static str,
        /// What was given.
        value: String,
        /// The largest count accepted.
        max: usize,
    },
    /// The deployed evaluation has no episode.
    #[error("--deploy-episodes must be at least 1")]
    NoDeployEpisodes,
    /// The deploy rule's ε is invalid.
    #[error("--deploy-epsilon: {0}")]
    DeployRule(svrl_core::PolicyError),
    /// An SVM method failed.
    #[error("{method} run {run} (seed {seed}): {source}")]
    Learn {
        /// The method.
        method: Method,
        /// Run index.
        run: u32,
        /// The run's seed.
        seed: u64,
        /// The error.
        #[source]
        source: LearnError,
    },
    /// A baseline failed.
    #[error("{method} run {run} (seed {seed}): {source}")]
    Baseline {
        /// The method.
        method: Method,
        /// Run index.
        run: u32,
        /// The run's seed.
        seed: u64,
        /// The error.
        #[source]
        source: BaselineError,
    },
    /// A greedy evaluation failed.
    #[error("{method} run {run}: greedy evaluation: {source}")]
    Eval {
        /// The method.
        method: Method,
        /// Run index.
        run: u32,
        /// The error.
        #[source]
        source: EvalError,
    },
    /// A run's world could not be opened, or its simulator failed.
    #[error("{method} run {run}: {source}")]
    World {
        /// The method.
        method: Method,
        /// Run index.
        run: u32,
        /// The error.
        #[source]
        source: crate::world::OpenError,
    },
    /// An output directory could not be created.
    #[error("cannot create directory {path}: {source}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An output file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// An earlier output file could not be read (`--replot`).
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An earlier curve.csv is malformed (`--replot`).
    #[error("{path}:{line}: {message}")]
    BadCurve {
        /// The file.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The worker thread pool could not be started.
    #[error("cannot start worker threads: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// summary.json could not be encoded.
    #[error("cannot encode summary.json: {0}")]
    Json(#[from] serde_json::Error),
}
