//! `trainer experiment`: the paper's Fig. 5 protocol (SPEC §4) for the SVM
//! method and the [`baselines`], side by side.
//!
//! For every method, R runs of T trials learn from scratch; run `r` uses
//! seed `seed + r` for the same world and trial cap ([`runner`]). After
//! its last trial each run's final policy is
//! evaluated greedily ([`crate::evaluate::protocol`]) on `greedy_episodes` fresh start states
//! with seed `seed + r + 1_000_000`, and as deployed (SPEC §6,
//! [`deployed`]) on `deploy_episodes` (1000) from the same seed; on the
//! navigation task the deployed episodes' start states are also solved
//! exactly ([`optimal`]) for the run's optimality gap. The per-trial records give the curves
//! and headline figures ([`stats`], [`summary`]), written to files
//! ([`output`]) and drawn ([`plot`]).
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | [`run`]: the runs, their summaries, the files |
//! | `config.rs` | [`ExperimentConfig`], the protocol's defaults |
//! | `error.rs` | [`ExperimentError`] |
//! | `method.rs` | [`Method`], its resolved parameters and one run of it |
//! | `runner.rs` | the parallel runs of every method |
//! | `stats.rs` | percentiles, plateau, moving average, convergence trial |
//! | `summary.rs` | the headline numbers per method (`summary.json`) |
//! | `deployed.rs` | the deployed figures (SPEC §6) per run and over runs |
//! | `output.rs` | `curve.csv`, `runs.csv`, `summary.json`, figures, models; `--replot` |
//! | `optimal.rs` | the navigation optimum (exact A*) and the deployed optimality gap |
//! | `baselines/` | the comparison learners |
//! | `plot.rs` | what the figures share; the learning curves (Fig. 5) |
//! | `policy_map.rs` | `plot-policy` for navigation: the policy maps (Fig. 7) |
//! | `state_map.rs` | `plot-policy` for the other worlds |

pub mod baselines;
pub mod config;
pub mod deployed;
pub mod error;
pub mod method;
pub mod optimal;
pub mod output;
pub mod plot;
pub mod policy_map;
pub mod runner;
pub mod state_map;
pub mod stats;
pub mod summary;

use std::path::{Path, PathBuf};

pub use config::{
    DEFAULT_DEPLOY_EPISODES, DEFAULT_GREEDY_EPISODES, DEFAULT_RUNS, ExperimentConfig, MAX_THREADS,
    env_threads,
};
pub use deployed::{DeployedRun, DeployedSummary};
pub use error::ExperimentError;
pub use method::{Method, MethodSpec};
pub use output::replot;
pub use runner::{Progress, RunResult};
pub use stats::CurvePoint;
pub use summary::{MethodResult, MethodSummary};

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
    let methods = runner::run_methods(config, progress)?
        .into_iter()
        .map(|runs| summary::summarize(config, runs))
        .collect::<Result<Vec<_>, _>>()?;
    let files = output::write_all(out, config, &methods)?;
    Ok(ExperimentOutput { methods, files })
}
