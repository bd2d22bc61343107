//! `trainer experiment`: the paper's Fig. 5 protocol (SPEC §4) for the SVM
//! method and the [`baselines`], side by side.
//!
//! For every method, R runs of T trials learn from scratch; run `r` uses
//! seed `seed + r` for the same world ([`ValidParams::nav_config`]) and
//! trial cap. Runs are executed in parallel with rayon, each with its own
//! generator; the per-run results are collected and aggregated in run
//! order, so every output except timings is independent of the thread
//! count. After its last trial each run's final policy is evaluated
//! greedily ([`crate::evaluate`]) on `greedy_episodes` fresh start states
//! with seed `seed + r + 1_000_000`.
//!
//! Files written (atomically) into `--out-dir`:
//!
//! * `curve.csv` — per method and trial: mean, median, p25, p75 of the
//!   steps over runs, and the success rate over runs;
//! * `summary.json` — one object per method ([`MethodSummary`]);
//! * `runs.csv` — every trial record of every run (raw data);
//! * `curve.svg`, `curve.png` — the mean curves with interquartile bands
//!   ([`crate::plot::plot_curves`]);
//! * `models/svm-seed<S>.bin` — the final model of each SVM run (for
//!   `trainer plot-policy`).
//!
//! **Definitions.** Percentiles interpolate linearly between order
//! statistics (the "linear" rule of NumPy, R's type 7). The *mean curve*
//! `m_t` is the mean over runs of the steps of trial `t`. The *plateau* is
//! the mean of `m_t` over the last 50 trials (all trials if fewer). The
//! *moving average* is trailing: `a_t = (m_{t−9} + … + m_t) / 10`, defined
//! for `t ≥ 10`. The *convergence trial* is the first `t ≥ 10` such that
//! `a_u ≤ 1.2 × plateau` for every `u ≥ t`; `null` if `a_T` itself exceeds
//! that bound or `T < 10`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::baselines::{
    self, Agent, BaselineError, QGrid, QGridParams, RandomAgent, TileSarsa, TileSarsaParams,
};
use crate::evaluate::{self, EvalError, EvalReport};
use crate::io::{WriteError, write_atomic, write_atomic_with};
use crate::learn::{self, LearnError};
use crate::params::{LearnParams, ParamError, ValidParams};
use crate::plot::{self, PlotError};
use crate::record::TrialRecord;

/// Trailing moving-average window of the convergence criterion (10 trials).
pub const MA_WINDOW: usize = 10;
/// Convergence bound as a multiple of the plateau (1.2).
pub const CONVERGENCE_FACTOR: f64 = 1.2;
/// Trials at the end of the mean curve that define the plateau (50).
pub const PLATEAU_TRIALS: usize = 50;
/// Offset of the greedy evaluation's seed from the run's seed (1 000 000).
pub const GREEDY_SEED_OFFSET: u64 = 1_000_000;

/// A learning method the experiment can run: the paper's ([`crate::learn`])
/// or a baseline ([`baselines::qlearn_grid`], [`baselines::tile_sarsa`],
/// [`baselines::random`]). (Variant docs are the CLI's help text.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's method (SPEC §2): staged value estimation and per-action
    /// generalization SVMs
    Svm,
    /// Tabular Q-learning on a uniform grid of the observation (6 bins per
    /// dimension)
    QlearnGrid,
    /// Linear Sarsa(λ) with tile coding (8 tilings of 6 tiles per dimension)
    TileSarsa,
    /// The uniformly random policy
    Random,
}

impl Method {
    /// The name used on the command line and in the output files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Svm => "svm",
            Self::QlearnGrid => "qlearn-grid",
            Self::TileSarsa => "tile-sarsa",
            Self::Random => "random",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Arguments of `trainer experiment`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExperimentArgs {
    /// Runs per method; run r learns from scratch with seed `seed + r`.
    #[arg(long, default_value_t = 10)]
    pub runs: u32,
    /// Trials per run [default: `trials` of the config, 200].
    #[arg(long)]
    pub trials: Option<u32>,
    /// Seed of the first run [default: `seed` of the config, 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Method to run; repeat for several (they share one figure).
    #[arg(long = "method", value_enum, default_values_t = [Method::Svm])]
    pub methods: Vec<Method>,
    /// Learning and world parameters (TOML, as for `trainer learn`);
    /// SPEC defaults otherwise.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Directory for curve.csv, summary.json, runs.csv, curve.svg,
    /// curve.png and models/ (created if missing).
    #[arg(long)]
    pub out_dir: PathBuf,
    /// Fresh start states of the greedy evaluation of each final policy.
    #[arg(long, default_value_t = 100)]
    pub greedy_episodes: u32,
    /// Worker threads [default: one per core]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run nothing: redraw curve.svg and curve.png from the curve.csv (and
    /// summary.json) already in --out-dir.
    #[arg(long)]
    pub replot: bool,
}

impl ExperimentArgs {
    /// Arguments with the CLI defaults, writing to `out_dir`.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            runs: 10,
            trials: None,
            seed: None,
            methods: vec![Method::Svm],
            config: None,
            out_dir: out_dir.into(),
            greedy_episodes: 100,
            threads: None,
            quiet: false,
            replot: false,
        }
    }
}

/// Why an experiment failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The learning parameters or config file are invalid.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// `--runs` is 0.
    #[error("--runs must be at least 1")]
    NoRuns,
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

/// The result of one run of one method.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Run index r (seed `seed + r`).
    pub run: u32,
    /// The run's seed.
    pub seed: u64,
    /// One record per trial.
    pub records: Vec<TrialRecord>,
    /// Greedy evaluation of the final policy; `None` for an SVM run that
    /// never reached the goal (no model: counted as all failures).
    pub greedy: Option<EvalReport>,
    /// The final model file (SVM runs that produced one).
    pub model: Option<Vec<u8>>,
    /// Wall time of the run (learning and evaluation), seconds.
    pub wall_s: f64,
}

/// Statistics of one trial over the runs of a method.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CurvePoint {
    /// Trial number, from 1.
    pub trial: u32,
    /// Mean steps.
    pub mean: f64,
    /// Median steps.
    pub median: f64,
    /// 25th percentile of the steps.
    pub p25: f64,
    /// 75th percentile of the steps.
    pub p75: f64,
    /// Fraction of runs that reached the goal in this trial.
    pub success_rate: f64,
}

/// What the paper reports for its method (Fig. 5, §5.3).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PaperReference {
    /// Steps the curve converges to (about 50).
    pub plateau_steps: f64,
    /// Trial by which it has converged (80).
    pub convergence_trial: u32,
    /// Support vectors for generalization, mean over 10 experiments (4476).
    pub support_vectors_mean: f64,
    /// Where the numbers come from.
    pub source: &'static str,
}

impl Default for PaperReference {
    fn default() -> Self {
        Self {
            plateau_steps: 50.0,
            convergence_trial: 80,
            support_vectors_mean: 4476.0,
            source: "Goto, Matsui, Matsuo: State generalization with support vector machines \
                     in reinforcement learning, Fig. 5 and §5.3 (steps converge to about 50 by \
                     the 80th trial; 4476 support vectors on average over 10 experiments)",
        }
    }
}

/// Per-run greedy result in [`MethodSummary::greedy_per_run`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GreedyRun {
    /// The run's seed.
    pub seed: u64,
    /// The evaluation's seed.
    pub eval_seed: u64,
    /// Success rate (0 without a model).
    pub success_rate: f64,
    /// Mean steps (the cap without a model).
    pub mean_steps: f64,
    /// The run had a final policy (always true for baselines).
    pub has_model: bool,
}

/// The headline numbers of one method (one object of `summary.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MethodSummary {
    /// Method name.
    pub method: Method,
    /// Runs.
    pub runs: u32,
    /// Trials per run.
    pub trials: u32,
    /// Seed of run 0 (run r has `seed + r`).
    pub seed: u64,
    /// Trial cap in steps.
    pub trial_cap: u32,
    /// Mean of the mean curve over the last 50 trials.
    pub plateau_steps: f64,
    /// First trial from which the trailing 10-trial moving average of the
    /// mean curve stays ≤ 1.2 × plateau (`null` if never).
    pub convergence_trial: Option<u32>,
    /// Fraction of successful trials over the last 50 trials of all runs.
    pub final_success_rate: f64,
    /// Support vectors over the four `g_k` at the end of a run, mean over
    /// runs (`null` for baselines).
    pub support_vectors_mean: Option<f64>,
    /// Their sample standard deviation (`null` for baselines or one run).
    pub support_vectors_std: Option<f64>,
    /// Training data (SVM: transitions; baselines: visited cells / touched
    /// weights / 0) at the end of a run, mean over runs.
    pub transitions_mean: f64,
    /// Start states per greedy evaluation.
    pub greedy_episodes: u32,
    /// Greedy success rate, mean over runs.
    pub greedy_success_rate: f64,
    /// Greedy mean steps (failures at the cap), mean over runs.
    pub greedy_mean_steps: f64,
    /// SVM runs without any model at the end (0 for baselines).
    pub runs_without_model: u32,
    /// Greedy results per run.
    pub greedy_per_run: Vec<GreedyRun>,
    /// Wall time of this method's R runs (in parallel), seconds.
    pub wall_time_s: f64,
    /// Mean wall time of one run, seconds.
    pub run_wall_time_mean_s: f64,
    /// Worker threads used.
    pub threads: usize,
    /// The method's parameters.
    pub method_params: serde_json::Value,
    /// What the paper reports for its method.
    pub paper_reference: PaperReference,
}

/// Everything one method produced.
#[derive(Debug, Clone)]
pub struct MethodResult {
    /// Headline numbers.
    pub summary: MethodSummary,
    /// Per-trial statistics.
    pub curve: Vec<CurvePoint>,
    /// The runs, in run order.
    pub runs: Vec<RunResult>,
}

/// The result of [`run_experiment`].
#[derive(Debug, Clone)]
pub struct ExperimentOutput {
    /// One entry per method, in the order given.
    pub methods: Vec<MethodResult>,
    /// The files written.
    pub files: Vec<PathBuf>,
}

impl ExperimentOutput {
    /// A plain-text table of the headline numbers (empty for `--replot`).
    pub fn summary_table(&self) -> String {
        let mut s = String::new();
        if self.methods.is_empty() {
            return s;
        }
        let _ = writeln!(
            s,
            "{:<12} {:>8} {:>11} {:>14} {:>14} {:>12} {:>10}",
            "method", "plateau", "converged", "SVs", "greedy succ.", "greedy steps", "wall s"
        );
        for m in &self.methods {
            let m = &m.summary;
            let conv = m
                .convergence_trial
                .map_or("never".into(), |t| t.to_string());
            let svs = match (m.support_vectors_mean, m.support_vectors_std) {
                (Some(mean), Some(sd)) => format!("{mean:.0} ± {sd:.0}"),
                (Some(mean), None) => format!("{mean:.0}"),
                _ => "-".into(),
            };
            let _ = writeln!(
                s,
                "{:<12} {:>8.1} {:>11} {:>14} {:>13.1}% {:>12.1} {:>10.1}",
                m.method.name(),
                m.plateau_steps,
                conv,
                svs,
                100.0 * m.greedy_success_rate,
                m.greedy_mean_steps,
                m.wall_time_s
            );
        }
        s
    }
}

/// Percentile `p` ∈ [0, 100] of ascending `sorted` values, interpolating
/// linearly between order statistics (NumPy's default, R type 7); NaN for
/// an empty slice.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * (p / 100.0).clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// Per-trial statistics over runs; `steps[r][t]` are the steps of run r in
/// trial t+1, `success[r][t]` likewise. All runs must have the same length.
pub fn curve_stats(steps: &[Vec<u32>], success: &[Vec<bool>]) -> Vec<CurvePoint> {
    let trials = steps.first().map_or(0, Vec::len);
    let runs = steps.len() as f64;
    (0..trials)
        .map(|t| {
            let mut v: Vec<f64> = steps.iter().map(|r| f64::from(r[t])).collect();
            v.sort_by(f64::total_cmp);
            let ok = success.iter().filter(|r| r[t]).count() as f64;
            CurvePoint {
                trial: t as u32 + 1,
                mean: v.iter().sum::<f64>() / runs,
                median: percentile(&v, 50.0),
                p25: percentile(&v, 25.0),
                p75: percentile(&v, 75.0),
                success_rate: ok / runs,
            }
        })
        .collect()
}

/// Mean of the last `min(50, len)` values of the mean curve (NaN if empty).
pub fn plateau(mean: &[f64]) -> f64 {
    let n = mean.len().min(PLATEAU_TRIALS);
    if n == 0 {
        return f64::NAN;
    }
    mean[mean.len() - n..].iter().sum::<f64>() / n as f64
}

/// Trailing moving average: element `i` is the mean of
/// `values[i + 1 − window ..= i]`, for `i ≥ window − 1` (so the result has
/// `len − window + 1` elements, none if `len < window`).
pub fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    if window == 0 {
        return Vec::new();
    }
    values
        .windows(window)
        .map(|w| w.iter().sum::<f64>() / window as f64)
        .collect()
}

/// The convergence trial of a mean curve (index 0 = trial 1): the first
/// trial `t ≥ window` whose trailing moving average, and every later one,
/// is ≤ `factor × plateau`; `None` if even the last one is above.
pub fn convergence_trial(mean: &[f64], window: usize, factor: f64, plateau: f64) -> Option<u32> {
    let ma = moving_average(mean, window);
    let bound = factor * plateau;
    // ma[i] ends at trial i + window.
    let last_above = ma.iter().rposition(|&a| a > bound || a.is_nan());
    let first_ok = last_above.map_or(0, |i| i + 1);
    (first_ok < ma.len()).then(|| (first_ok + window) as u32)
}

fn mean_std(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.len() > 1)
        .then(|| (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt());
    (mean, sd)
}

/// The resolved configuration of an experiment.
#[derive(Debug, Clone)]
struct Plan {
    params: ValidParams,
    runs: u32,
    methods: Vec<Method>,
    greedy_episodes: u32,
}

impl Plan {
    fn from_args(args: &ExperimentArgs) -> Result<Self, ExperimentError> {
        let mut p = match &args.config {
            Some(path) => LearnParams::from_toml_file(path)?,
            None => LearnParams::default(),
        };
        if let Some(t) = args.trials {
            p.trials = t;
        }
        if let Some(s) = args.seed {
            p.seed = s;
        }
        let params = p.validate()?;
        if args.runs == 0 {
            return Err(ExperimentError::NoRuns);
        }
        let mut methods = Vec::new();
        for &m in &args.methods {
            if !methods.contains(&m) {
                methods.push(m);
            }
        }
        if methods.is_empty() {
            methods.push(Method::Svm);
        }
        Ok(Self {
            params,
            runs: args.runs,
            methods,
            greedy_episodes: args.greedy_episodes,
        })
    }

    fn run_seed(&self, run: u32) -> u64 {
        self.params.seed.wrapping_add(u64::from(run))
    }

    fn qgrid_params(&self) -> QGridParams {
        QGridParams {
            epsilon: self.params.epsilon,
            ..QGridParams::default()
        }
    }

    fn tile_params(&self) -> TileSarsaParams {
        TileSarsaParams {
            epsilon: self.params.epsilon,
            ..TileSarsaParams::default()
        }
    }

    fn method_params(&self, method: Method) -> Result<serde_json::Value, ExperimentError> {
        Ok(match method {
            Method::Svm => serde_json::to_value(&*self.params)?,
            Method::QlearnGrid => serde_json::to_value(self.qgrid_params())?,
            Method::TileSarsa => serde_json::to_value(self.tile_params())?,
            Method::Random => serde_json::json!({}),
        })
    }

    /// One run of one method, from scratch.
    fn run_one(
        &self,
        method: Method,
        run: u32,
        progress: &ProgressBar,
    ) -> Result<RunResult, ExperimentError> {
        let t0 = Instant::now();
        let seed = self.run_seed(run);
        let nav = self.params.nav_config();
        let eval_seed = seed.wrapping_add(GREEDY_SEED_OFFSET);
        let eval_err = |source| ExperimentError::Eval {
            method,
            run,
            source,
        };
        let tick = |_: &TrialRecord| progress.inc(1);
        let (records, greedy, model) = if method == Method::Svm {
            let params = LearnParams {
                seed,
                ..(*self.params).clone()
            }
            .validate()?;
            let out = learn::run(&params, tick).map_err(|source| ExperimentError::Learn {
                run,
                seed,
                source,
            })?;
            let model = out.model_bytes().map(<[u8]>::to_vec);
            let greedy = model
                .as_deref()
                .map(|bytes| evaluate::greedy_eval(bytes, nav, self.greedy_episodes, eval_seed))
                .transpose()
                .map_err(eval_err)?;
            (out.records, greedy, model)
        } else {
            let mut agent: Box<dyn Agent> = match method {
                Method::QlearnGrid => Box::new(QGrid::new(self.qgrid_params())),
                Method::TileSarsa => Box::new(TileSarsa::new(self.tile_params())),
                _ => Box::new(RandomAgent),
            };
            let reward = match method {
                Method::QlearnGrid => self.qgrid_params().reward,
                _ => self.tile_params().reward,
            };
            let records =
                baselines::run_agent(agent.as_mut(), nav, self.params.trials, seed, reward, tick)
                    .map_err(|source| ExperimentError::Baseline {
                    method,
                    run,
                    seed,
                    source,
                })?;
            let greedy = evaluate::eval_policy(nav, self.greedy_episodes, eval_seed, |s, rng| {
                agent.greedy(s, rng)
            })
            .map_err(eval_err)?;
            (records, Some(greedy), None)
        };
        Ok(RunResult {
            run,
            seed,
            records,
            greedy,
            model,
            wall_s: t0.elapsed().as_secs_f64(),
        })
    }

    fn summarize(
        &self,
        method: Method,
        runs: Vec<RunResult>,
        wall_time_s: f64,
        threads: usize,
    ) -> Result<MethodResult, ExperimentError> {
        let steps: Vec<Vec<u32>> = runs
            .iter()
            .map(|r| r.records.iter().map(|t| t.steps).collect())
            .collect();
        let success: Vec<Vec<bool>> = runs
            .iter()
            .map(|r| r.records.iter().map(|t| t.success).collect())
            .collect();
        let curve = curve_stats(&steps, &success);
        let mean: Vec<f64> = curve.iter().map(|c| c.mean).collect();
        let plateau_steps = plateau(&mean);
        let convergence = convergence_trial(&mean, MA_WINDOW, CONVERGENCE_FACTOR, plateau_steps);
        let tail = (self.params.trials as usize).min(PLATEAU_TRIALS);
        let tail_ok: usize = success
            .iter()
            .map(|r| r[r.len() - tail..].iter().filter(|&&s| s).count())
            .sum();
        let final_success_rate = tail_ok as f64 / (tail * runs.len()) as f64;
        let last = |r: &RunResult| r.records.last().copied();
        let (support_vectors_mean, support_vectors_std) = if method == Method::Svm {
            let svs: Vec<f64> = runs
                .iter()
                .map(|r| last(r).map_or(0.0, |t| t.support_vectors as f64))
                .collect();
            let (m, sd) = mean_std(&svs);
            (Some(m), sd)
        } else {
            (None, None)
        };
        let transitions: Vec<f64> = runs
            .iter()
            .map(|r| last(r).map_or(0.0, |t| t.transitions as f64))
            .collect();
        let cap = f64::from(self.params.trial_cap);
        let greedy_per_run: Vec<GreedyRun> = runs
            .iter()
            .map(|r| GreedyRun {
                seed: r.seed,
                eval_seed: r.seed.wrapping_add(GREEDY_SEED_OFFSET),
                success_rate: r.greedy.map_or(0.0, |g| g.success_rate),
                mean_steps: r.greedy.map_or(cap, |g| g.mean_steps),
                has_model: r.greedy.is_some(),
            })
            .collect();
        let n = runs.len() as f64;
        let summary = MethodSummary {
            method,
            runs: self.runs,
            trials: self.params.trials,
            seed: self.params.seed,
            trial_cap: self.params.trial_cap,
            plateau_steps,
            convergence_trial: convergence,
            final_success_rate,
            support_vectors_mean,
            support_vectors_std,
            transitions_mean: mean_std(&transitions).0,
            greedy_episodes: self.greedy_episodes,
            greedy_success_rate: greedy_per_run.iter().map(|g| g.success_rate).sum::<f64>() / n,
            greedy_mean_steps: greedy_per_run.iter().map(|g| g.mean_steps).sum::<f64>() / n,
            runs_without_model: greedy_per_run.iter().filter(|g| !g.has_model).count() as u32,
            greedy_per_run,
            wall_time_s,
            run_wall_time_mean_s: runs.iter().map(|r| r.wall_s).sum::<f64>() / n,
            threads,
            method_params: self.method_params(method)?,
            paper_reference: PaperReference::default(),
        };
        Ok(MethodResult {
            summary,
            curve,
            runs,
        })
    }
}

fn create_dir(path: &Path) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(path).map_err(|source| ExperimentError::CreateDir {
        path: path.to_path_buf(),
        source,
    })
}

/// The header of `curve.csv`.
pub const CURVE_CSV_HEADER: &str = "method,trial,mean,median,p25,p75,success_rate";
/// The header of `runs.csv`.
pub const RUNS_CSV_HEADER: &str =
    "method,run,seed,trial,steps,success,transitions,support_vectors,stages,retrain_ms";

fn write_curve_csv(path: &Path, methods: &[MethodResult]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| {
        writeln!(w, "{CURVE_CSV_HEADER}")?;
        for m in methods {
            for c in &m.curve {
                writeln!(
                    w,
                    "{},{},{:.3},{:.3},{:.3},{:.3},{:.3}",
                    m.summary.method, c.trial, c.mean, c.median, c.p25, c.p75, c.success_rate
                )?;
            }
        }
        Ok(())
    })
}

fn write_runs_csv(path: &Path, methods: &[MethodResult]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| {
        writeln!(w, "{RUNS_CSV_HEADER}")?;
        for m in methods {
            for r in &m.runs {
                for t in &r.records {
                    writeln!(
                        w,
                        "{},{},{},{},{},{},{},{},{},{:.3}",
                        m.summary.method,
                        r.run,
                        r.seed,
                        t.trial,
                        t.steps,
                        u8::from(t.success),
                        t.transitions,
                        t.support_vectors,
                        t.stages,
                        t.retrain_ms
                    )?;
                }
            }
        }
        Ok(())
    })
}

/// The subtitle of the curve figure.
fn subtitle(runs: u32, trials: u32, seed: u64, cap: u32) -> String {
    format!("{runs} runs × {trials} trials, seed {seed}, cap {cap} steps")
}

/// Draws curve.svg and curve.png into `out`.
fn write_figures(
    out: &Path,
    curves: &[(&str, &[CurvePoint])],
    subtitle: &str,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let series: Vec<plot::CurveSeries<'_>> = curves
        .iter()
        .map(|&(label, points)| plot::CurveSeries { label, points })
        .collect();
    let mut files = Vec::new();
    for name in ["curve.svg", "curve.png"] {
        let path = out.join(name);
        plot::plot_curves(&series, subtitle, &path)?;
        files.push(path);
    }
    Ok(files)
}

/// Reads a `curve.csv` written by [`run_experiment`]: the curves per
/// method, in file order.
pub fn read_curve_csv(path: &Path) -> Result<Vec<(String, Vec<CurvePoint>)>, ExperimentError> {
    let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |line: usize, message: String| ExperimentError::BadCurve {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == CURVE_CSV_HEADER => {}
        _ => return Err(bad(1, format!("the header must be `{CURVE_CSV_HEADER}`"))),
    }
    let mut curves: Vec<(String, Vec<CurvePoint>)> = Vec::new();
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 7 {
            return Err(bad(n, format!("expected 7 fields, found {}", f.len())));
        }
        let num = |k: usize| {
            f[k].trim()
                .parse::<f64>()
                .map_err(|e| bad(n, format!("field {}: {e}", k + 1)))
        };
        let trial = f[1]
            .trim()
            .parse::<u32>()
            .map_err(|e| bad(n, format!("trial: {e}")))?;
        let point = CurvePoint {
            trial,
            mean: num(2)?,
            median: num(3)?,
            p25: num(4)?,
            p75: num(5)?,
            success_rate: num(6)?,
        };
        match curves.last_mut() {
            Some((m, points)) if m == f[0] => points.push(point),
            _ => curves.push((f[0].to_string(), vec![point])),
        }
    }
    Ok(curves)
}

/// `--replot`: redraws the figures from `out/curve.csv` (the subtitle from
/// `out/summary.json` when it is there).
pub fn replot(out: &Path) -> Result<Vec<PathBuf>, ExperimentError> {
    let curves = read_curve_csv(&out.join("curve.csv"))?;
    let summary: Option<serde_json::Value> = std::fs::read(out.join("summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    let first = summary.as_ref().and_then(|v| v.get(0));
    let field = |k: &str| {
        first
            .and_then(|o| o.get(k))
            .and_then(serde_json::Value::as_u64)
    };
    let sub = match (
        field("runs"),
        field("trials"),
        field("seed"),
        field("trial_cap"),
    ) {
        (Some(r), Some(t), Some(s), Some(c)) => subtitle(r as u32, t as u32, s, c as u32),
        _ => "redrawn from curve.csv".to_string(),
    };
    let refs: Vec<(&str, &[CurvePoint])> = curves
        .iter()
        .map(|(m, p)| (m.as_str(), p.as_slice()))
        .collect();
    write_figures(out, &refs, &sub)
}

/// Runs the experiment described by `args` and writes its files (with
/// `args.replot`, only redraws the figures: see [`replot`]).
pub fn run_experiment(args: &ExperimentArgs) -> Result<ExperimentOutput, ExperimentError> {
    if args.replot {
        return Ok(ExperimentOutput {
            methods: Vec::new(),
            files: replot(&args.out_dir)?,
        });
    }
    let plan = Plan::from_args(args)?;
    create_dir(&args.out_dir)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()?;
    let threads = pool.current_num_threads();
    let total = u64::from(plan.runs) * u64::from(plan.params.trials) * plan.methods.len() as u64;
    let progress = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    };
    progress.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{elapsed_precise}] {wide_bar} {pos}/{len} trials (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut methods = Vec::with_capacity(plan.methods.len());
    for &method in &plan.methods {
        progress.set_message(method.name());
        let t0 = Instant::now();
        let runs: Vec<RunResult> = pool.install(|| {
            (0..plan.runs)
                .into_par_iter()
                .map(|r| plan.run_one(method, r, &progress))
                .collect::<Result<_, _>>()
        })?;
        let wall = t0.elapsed().as_secs_f64();
        methods.push(plan.summarize(method, runs, wall, threads)?);
    }
    progress.finish_and_clear();

    let out = &args.out_dir;
    let mut files = Vec::new();
    let curve_csv = out.join("curve.csv");
    write_curve_csv(&curve_csv, &methods)?;
    files.push(curve_csv);
    let runs_csv = out.join("runs.csv");
    write_runs_csv(&runs_csv, &methods)?;
    files.push(runs_csv);
    let summary_path = out.join("summary.json");
    let summaries: Vec<&MethodSummary> = methods.iter().map(|m| &m.summary).collect();
    let mut json = serde_json::to_vec_pretty(&summaries)?;
    json.push(b'\n');
    write_atomic(&summary_path, &json)?;
    files.push(summary_path);
    let curves: Vec<(&str, &[CurvePoint])> = methods
        .iter()
        .map(|m| (m.summary.method.name(), m.curve.as_slice()))
        .collect();
    let sub = subtitle(
        plan.runs,
        plan.params.trials,
        plan.params.seed,
        plan.params.trial_cap,
    );
    files.extend(write_figures(out, &curves, &sub)?);
    let models: Vec<&RunResult> = methods
        .iter()
        .flat_map(|m| &m.runs)
        .filter(|r| r.model.is_some())
        .collect();
    if !models.is_empty() {
        let dir = out.join("models");
        create_dir(&dir)?;
        for r in models {
            if let Some(bytes) = &r.model {
                let path = dir.join(format!("svm-seed{}.bin", r.seed));
                write_atomic(&path, bytes)?;
                files.push(path);
            }
        }
    }
    Ok(ExperimentOutput { methods, files })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_linearly() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 100.0), 4.0);
        assert_eq!(percentile(&v, 50.0), 2.5);
        // NumPy: np.percentile([1, 2, 3, 4], 25) == 1.75, 75 → 3.25.
        assert_eq!(percentile(&v, 25.0), 1.75);
        assert_eq!(percentile(&v, 75.0), 3.25);
        assert_eq!(percentile(&[7.0], 25.0), 7.0);
        assert!(percentile(&[], 50.0).is_nan());
        // Odd length: the median is the middle element.
        assert_eq!(percentile(&[1.0, 10.0, 100.0], 50.0), 10.0);
    }

    #[test]
    fn curve_stats_over_runs() {
        let steps = vec![vec![10, 100], vec![20, 300], vec![30, 200], vec![40, 400]];
        let success = vec![
            vec![true, false],
            vec![true, true],
            vec![false, true],
            vec![true, true],
        ];
        let c = curve_stats(&steps, &success);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].trial, 1);
        assert_eq!(c[0].mean, 25.0);
        assert_eq!(c[0].median, 25.0);
        assert_eq!(c[0].p25, 17.5);
        assert_eq!(c[0].p75, 32.5);
        assert_eq!(c[0].success_rate, 0.75);
        assert_eq!(c[1].mean, 250.0);
        assert_eq!(c[1].success_rate, 0.75);
    }

    #[test]
    fn moving_average_is_trailing() {
        let ma = moving_average(&[1.0, 2.0, 3.0, 4.0, 5.0], 2);
        assert_eq!(ma, vec![1.5, 2.5, 3.5, 4.5]);
        assert!(moving_average(&[1.0], 2).is_empty());
    }

    #[test]
    fn convergence_trial_on_a_hand_made_curve() {
        // 30 trials at 1000 steps, then 70 at 50: the plateau is 50, the
        // bound 60. The trailing 10-window ending at trial t holds
        // (t − 30) trials at 50 and (40 − t) at 1000 for 31 ≤ t ≤ 39, so
        // trial 39 averages 145 > 60 and trial 40 is the first at 50.
        let mut mean = vec![1000.0; 30];
        mean.extend(std::iter::repeat_n(50.0, 70));
        let p = plateau(&mean);
        assert_eq!(p, 50.0);
        assert_eq!(convergence_trial(&mean, 10, 1.2, p), Some(40));

        // A spike of 200 steps at trial 70 (index 69): the plateau becomes
        // (49·50 + 200)/50 = 53, the bound 63.6; windows ending at trials
        // 70..=79 average 65 > 63.6, so convergence moves to trial 80.
        let mut spiky = mean.clone();
        spiky[69] = 200.0;
        let p = plateau(&spiky);
        assert_eq!(p, 53.0);
        assert_eq!(convergence_trial(&spiky, 10, 1.2, p), Some(80));

        // A flat curve has converged as soon as the first window is full.
        assert_eq!(convergence_trial(&[80.0; 60], 10, 1.2, 80.0), Some(10));
        // A curve whose last window is above the bound never converged.
        let mut late = vec![50.0; 60];
        late[59] = 1000.0;
        assert_eq!(convergence_trial(&late, 10, 1.2, 50.0), None);
        // Too short for one window.
        assert_eq!(convergence_trial(&[50.0; 5], 10, 1.2, 50.0), None);
    }

    #[test]
    fn plateau_uses_the_last_50_trials() {
        let mut mean = vec![1000.0; 150];
        mean.extend(std::iter::repeat_n(40.0, 50));
        assert_eq!(plateau(&mean), 40.0);
        assert_eq!(plateau(&[2.0, 4.0]), 3.0);
        assert!(plateau(&[]).is_nan());
    }

    #[test]
    fn sample_std() {
        let (m, sd) = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(m, 5.0);
        assert!((sd.unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(mean_std(&[3.0]).1, None);
    }

    #[test]
    fn method_names_match_the_cli() {
        use clap::ValueEnum;
        for m in Method::value_variants() {
            let pv = m.to_possible_value().unwrap();
            assert_eq!(pv.get_name(), m.name());
            assert_eq!(serde_json::to_value(m).unwrap(), m.name());
        }
    }
}
