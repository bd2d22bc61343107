//! `trainer experiment`: the paper's Fig. 5 protocol (SPEC §4) for the SVM
//! method and the [`baselines`], side by side.
//!
//! For every method, R runs of T trials learn from scratch; run `r` uses
//! seed `seed + r` for the same world ([`ValidParams::nav_config`]) and
//! trial cap ([`runner`]). After its last trial each run's final policy is
//! evaluated greedily ([`evaluate`]) on `greedy_episodes` fresh start states
//! with seed `seed + r + 1_000_000`. The per-trial records give the curves
//! and headline figures ([`stats`], [`summary`]), written to files
//! ([`output`]) and drawn ([`plot`]).
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | [`ExperimentConfig`], [`run`], the error type |
//! | `method.rs` | [`Method`], its resolved parameters and one run of it |
//! | `runner.rs` | the parallel runs of every method |
//! | `stats.rs` | percentiles, plateau, moving average, convergence trial |
//! | `summary.rs` | the headline numbers per method (`summary.json`) |
//! | `output.rs` | `curve.csv`, `runs.csv`, `summary.json`, figures, models; `--replot` |
//! | `evaluate.rs` | the greedy evaluation of a final policy |
//! | `baselines/` | the comparison learners |
//! | `plot.rs` | the figures: learning curves (Fig. 5), policy maps (Fig. 7) |

pub mod baselines;
pub mod evaluate;
pub mod method;
pub mod output;
pub mod plot;
pub mod runner;
pub mod stats;
pub mod summary;

use std::path::{Path, PathBuf};

pub use method::{Method, MethodSpec};
pub use output::replot;
pub use runner::{Progress, RunResult};
pub use stats::CurvePoint;
pub use summary::{MethodResult, MethodSummary};

use crate::io::WriteError;
use crate::method::{LearnError, ValidParams};
use baselines::BaselineError;
use evaluate::EvalError;
use plot::PlotError;

/// Runs per method of SPEC §4's protocol (10).
pub const DEFAULT_RUNS: u32 = 10;
/// Fresh start states of each final policy's greedy evaluation (100).
pub const DEFAULT_GREEDY_EPISODES: u32 = 100;

/// A checked experiment: what to run, and how.
#[derive(Debug, Clone)]
pub struct ExperimentConfig {
    /// Learning and world parameters of every run (`trials`, the seed of
    /// run 0, the world, the paper's method's parameters, ε).
    pub params: ValidParams,
    /// Runs per method (≥ 1).
    pub runs: u32,
    /// The methods, in order, each once (at least one).
    pub methods: Vec<Method>,
    /// Fresh start states of each final policy's greedy evaluation.
    pub greedy_episodes: u32,
    /// Worker threads (`None`: one per core); results do not depend on it.
    pub threads: Option<usize>,
}

impl ExperimentConfig {
    /// A configuration, checked: at least one run and one method; a method
    /// given twice runs once, at its first place.
    pub fn new(
        params: ValidParams,
        runs: u32,
        methods: &[Method],
        greedy_episodes: u32,
        threads: Option<usize>,
    ) -> Result<Self, ExperimentError> {
        if runs == 0 {
            return Err(ExperimentError::NoRuns);
        }
        let mut unique = Vec::new();
        for &m in methods {
            if !unique.contains(&m) {
                unique.push(m);
            }
        }
        if unique.is_empty() {
            return Err(ExperimentError::NoMethods);
        }
        Ok(Self {
            params,
            runs,
            methods: unique,
            greedy_episodes,
            threads,
        })
    }
}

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
    /// The SVM method failed.
    #[error("svm run {run} (seed {seed}): {source}")]
    Learn {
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

/// What [`run`] did.
#[derive(Debug, Clone)]
pub struct ExperimentOutput {
    /// One entry per method, in the configuration's order.
    pub methods: Vec<MethodResult>,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// Runs the experiment `config` and writes its files into `out` (created
/// if missing, before anything runs), reporting to `progress`.
pub fn run(
    config: &ExperimentConfig,
    out: &Path,
    progress: &dyn Progress,
) -> Result<ExperimentOutput, ExperimentError> {
    output::create_dir(out)?;
    let methods = runner::run_methods(config, progress)?;
    let files = output::write_all(out, config, &methods)?;
    Ok(ExperimentOutput { methods, files })
}
