//! The runs of an experiment: for every method, `R` runs from scratch in
//! parallel with rayon, run `r` with seed `seed + r`, each with its own
//! generator; the per-run results are collected in run order, so every
//! output except timings is independent of the thread count.

use std::time::Instant;

use rayon::prelude::*;

use super::config::ExperimentConfig;
use super::error::ExperimentError;
use super::method::{DeployEval, GreedyEval, Method, MethodSpec, RunError};
use super::optimal::Optimality;
use crate::evaluate::protocol::EvalReport;
use crate::trial_record::TrialRecord;

/// Offset of the greedy and the deployed evaluations' seed from the run's
/// seed (1 000 000, SPEC §6).
pub const GREEDY_SEED_OFFSET: u64 = 1_000_000;

/// The result of one run of one method.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Run index r (seed `seed + r`).
    pub run: u32,
    /// The run's seed.
    pub seed: u64,
    /// One record per trial.
    pub records: Vec<TrialRecord>,
    /// The seed of the greedy evaluation (`seed + 1_000_000`).
    pub eval_seed: u64,
    /// Greedy evaluation of the final policy; `None` for an SVM run that
    /// never reached the goal (no model: counted as all failures).
    pub greedy: Option<EvalReport>,
    /// The deployed evaluation of the final policy (SPEC §6, seed
    /// `eval_seed`); `None` for an SVM run without a model.
    pub deployed: Option<EvalReport>,
    /// The final model file (SVM runs that produced one).
    pub model: Option<Vec<u8>>,
    /// The deployed evaluation's optimality gap (navigation runs with a
    /// final policy).
    pub deployed_optimality: Option<Optimality>,
    /// Wall time of the run (learning and evaluation), seconds.
    pub wall_s: f64,
}

/// What a running experiment reports, for a progress display. Called from
/// the worker threads.
pub trait Progress: Sync {
    /// The runs of `method` start.
    fn method(&self, _method: Method) {}
    /// A trial of one of the runs ended.
    fn trial(&self) {}
}

/// No progress display.
impl Progress for () {}

/// The runs of one method.
#[derive(Debug, Clone)]
pub struct MethodRuns {
    /// The method with its parameters.
    pub spec: MethodSpec,
    /// Its runs, in run order.
    pub runs: Vec<RunResult>,
    /// Wall time of the runs (in parallel), seconds.
    pub wall_s: f64,
    /// Worker threads used.
    pub threads: usize,
}

/// Runs every method of `config`, in order.
pub fn run_methods(
    config: &ExperimentConfig,
    progress: &dyn Progress,
) -> Result<Vec<MethodRuns>, ExperimentError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads().unwrap_or(0))
        .build()?;
    let threads = pool.current_num_threads();
    let mut methods = Vec::with_capacity(config.methods().len());
    for &method in config.methods() {
        progress.method(method);
        let spec = MethodSpec::new(method, config.params(), config.source());
        let t0 = Instant::now();
        let runs: Vec<RunResult> = pool.install(|| {
            (0..config.runs())
                .into_par_iter()
                .map(|r| run_one(config, &spec, r, progress))
                .collect::<Result<_, _>>()
        })?;
        methods.push(MethodRuns {
            spec,
            runs,
            wall_s: t0.elapsed().as_secs_f64(),
            threads,
        });
    }
    Ok(methods)
}

/// Run `run` of `spec`, from scratch.
fn run_one(
    config: &ExperimentConfig,
    spec: &MethodSpec,
    run: u32,
    progress: &dyn Progress,
) -> Result<RunResult, ExperimentError> {
    let t0 = Instant::now();
    let seed = config.params().seed.wrapping_add(u64::from(run));
    let eval = GreedyEval {
        episodes: config.greedy_episodes(),
        seed: seed.wrapping_add(GREEDY_SEED_OFFSET),
    };
    let deploy = DeployEval {
        episodes: config.deploy_episodes(),
        seed: eval.seed,
        policy: config.deploy_policy(),
    };
    let outcome = spec
        .run(
            config.source(),
            (config.params().trials, config.params().max_steps),
            seed,
            eval,
            deploy,
            |_| progress.trial(),
        )
        .map_err(|source| run_error(spec.method(), run, seed, source))?;
    Ok(RunResult {
        run,
        seed,
        eval_seed: eval.seed,
        records: outcome.records,
        greedy: outcome.greedy,
        deployed: outcome.deployed,
        model: outcome.model,
        deployed_optimality: outcome.deployed_optimality,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The experiment's error for a failed run, naming the method, run and seed.
fn run_error(method: Method, run: u32, seed: u64, source: RunError) -> ExperimentError {
    match source {
        RunError::Learn(source) => ExperimentError::Learn {
            method,
            run,
            seed,
            source,
        },
        RunError::Baseline(source) => ExperimentError::Baseline {
            method,
            run,
            seed,
            source,
        },
        RunError::Eval(source) => ExperimentError::Eval {
            method,
            run,
            source,
        },
        RunError::Open(source) => ExperimentError::World {
            method,
            run,
            source,
        },
    }
}
