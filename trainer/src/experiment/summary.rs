//! The headline numbers of each method (one object of `summary.json` per
//! method), computed from its runs: the curve statistics of [`super::stats`],
//! the support vectors of the final models, the greedy evaluations and the
//! deployed ones ([`super::deployed`]).

use super::config::ExperimentConfig;
use super::deployed::{DeployedRun, DeployedSummary};
use super::method::Method;
use super::runner::{MethodRuns, RunResult};
use super::stats::{
    CONVERGENCE_FACTOR, CurvePoint, MA_WINDOW, PLATEAU_TRIALS, convergence_trial, curve_stats,
    mean_std, plateau,
};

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
    /// The world of the runs (a built-in world's name, or the one a
    /// simulator declares).
    pub world: String,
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
    /// The deployed evaluation (SPEC §6): per run and over runs.
    pub deployed: DeployedSummary,
    /// Wall time of this method's R runs (in parallel), seconds.
    pub wall_time_s: f64,
    /// Mean wall time of one run, seconds.
    pub run_wall_time_mean_s: f64,
    /// Worker threads used.
    pub threads: usize,
    /// The method's parameters.
    pub method_params: serde_json::Value,
    /// What the paper reports for its method (navigation only; `null` for
    /// another world).
    pub paper_reference: Option<PaperReference>,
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

/// Summarizes the runs of one method of `config`: the curve, the headline
/// figures and the greedy results.
pub fn summarize(
    config: &ExperimentConfig,
    method_runs: MethodRuns,
) -> serde_json::Result<MethodResult> {
    let MethodRuns {
        spec,
        runs,
        wall_s: wall_time_s,
        threads,
    } = method_runs;
    let method = spec.method();
    let params = &config.params();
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
    // The last trials of each run (a run cut by an environment-step
    // budget may have fewer than the others).
    let tails: Vec<&[bool]> = success
        .iter()
        .map(|r| &r[r.len() - r.len().min(PLATEAU_TRIALS)..])
        .collect();
    let tail_ok: usize = tails.iter().map(|t| t.iter().filter(|&&s| s).count()).sum();
    let tail_n: usize = tails.iter().map(|t| t.len()).sum();
    let final_success_rate = tail_ok as f64 / tail_n.max(1) as f64;
    let last = |r: &RunResult| r.records.last().copied();
    let (support_vectors_mean, support_vectors_std) = if method.trains_svms() {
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
    let cap = f64::from(params.trial_cap);
    let greedy_per_run: Vec<GreedyRun> = runs
        .iter()
        .map(|r| GreedyRun {
            seed: r.seed,
            eval_seed: r.eval_seed,
            success_rate: r.greedy.map_or(0.0, |g| g.success_rate),
            mean_steps: r.greedy.map_or(cap, |g| g.mean_steps),
            has_model: r.greedy.is_some(),
        })
        .collect();
    let n = runs.len() as f64;
    let deployed = DeployedSummary::new(
        config.deploy_policy(),
        config.deploy_episodes(),
        runs.iter()
            .map(|r| {
                DeployedRun::new(
                    r.seed,
                    r.eval_seed,
                    config.deploy_episodes(),
                    params.trial_cap,
                    r.deployed.as_ref(),
                    r.deployed_optimality,
                )
            })
            .collect(),
    );
    let summary = MethodSummary {
        method,
        runs: config.runs(),
        world: config.world_name().to_string(),
        trials: params.trials,
        seed: params.seed,
        trial_cap: params.trial_cap,
        plateau_steps,
        convergence_trial: convergence,
        final_success_rate,
        support_vectors_mean,
        support_vectors_std,
        transitions_mean: mean_std(&transitions).0,
        greedy_episodes: config.greedy_episodes(),
        greedy_success_rate: greedy_per_run.iter().map(|g| g.success_rate).sum::<f64>() / n,
        greedy_mean_steps: greedy_per_run.iter().map(|g| g.mean_steps).sum::<f64>() / n,
        runs_without_model: greedy_per_run.iter().filter(|g| !g.has_model).count() as u32,
        greedy_per_run,
        deployed,
        wall_time_s,
        run_wall_time_mean_s: runs.iter().map(|r| r.wall_s).sum::<f64>() / n,
        threads,
        method_params: spec.params_json()?,
        paper_reference: config.is_navigation().then(PaperReference::default),
    };
    Ok(MethodResult {
        summary,
        curve,
        runs,
    })
}
