//! The deployed evaluation of SPEC §6 in an experiment's summary: what a
//! user would ship. Each run's final policy is run with the deploy rule
//! (by default svrl-core's recommended one, ε-greedy with ε = 0.1, the
//! default of `firmware-sim replay` and the firmware; `--deploy-epsilon`
//! sets ε, 0 for greedy) on
//! [`DEFAULT_DEPLOY_EPISODES`](super::DEFAULT_DEPLOY_EPISODES) fresh start
//! states, evaluation seed `1_000_000 + run seed`, the trial cap of SPEC
//! §1, through the replay protocol of [`crate::evaluate::protocol`].
//!
//! Per run ([`DeployedRun`]): success rate, mean steps (a failure counts at
//! the cap), mean steps of the successful episodes, worst steps; over runs
//! ([`DeployedSummary`]): the mean and the worst run's success rate and
//! mean steps. On the navigation task each run also has its optimality gap
//! ([`Optimality`]): the exact optimum of [`super::optimal`] on the very
//! start states of that run's evaluation, and the run's mean steps ÷ it;
//! over runs, its mean and worst.

use svrl_core::Policy;

use super::optimal::Optimality;
use crate::evaluate::protocol::EvalReport;

/// The deploy rule's name in the outputs: `greedy`, `epsilon-greedy 0.1`.
pub fn rule_label(policy: Policy) -> String {
    match policy {
        Policy::Greedy => policy.name().to_string(),
        Policy::Guarded { radius } => format!("{} {radius}", policy.name()),
        Policy::EpsilonGreedy { epsilon } | Policy::Paper { epsilon } => {
            format!("{} {epsilon}", policy.name())
        }
    }
}

/// The deployed figures of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DeployedRun {
    /// The run's seed.
    pub seed: u64,
    /// The evaluation's seed.
    pub eval_seed: u64,
    /// Episodes run.
    pub episodes: u32,
    /// Fraction that reached the goal (0 without a model).
    pub success_rate: f64,
    /// Mean steps, a failure counted at the cap (the cap without a model).
    pub mean_steps: f64,
    /// Mean steps of the successful episodes (`null` if none).
    pub mean_steps_success: Option<f64>,
    /// Longest episode, steps.
    pub worst_steps: u32,
    /// The run had a final policy.
    pub has_model: bool,
    /// Mean return per episode (`null` without a final policy).
    pub mean_return: Option<f64>,
    /// The optimum on the same start states and the gap to it
    /// (navigation runs with a final policy; `null` otherwise).
    pub optimality: Option<Optimality>,
}

impl DeployedRun {
    /// The figures of `report` with its `optimality`, or of no model
    /// (every episode a failure at `cap`).
    pub fn new(
        seed: u64,
        eval_seed: u64,
        episodes: u32,
        cap: u32,
        report: Option<&EvalReport>,
        optimality: Option<Optimality>,
    ) -> Self {
        match report {
            Some(r) => Self {
                seed,
                eval_seed,
                episodes: r.episodes,
                success_rate: r.success_rate,
                mean_steps: r.mean_steps,
                mean_steps_success: r.mean_steps_success,
                worst_steps: r.max_steps,
                has_model: true,
                mean_return: Some(r.mean_return),
                optimality,
            },
            None => Self {
                seed,
                eval_seed,
                episodes,
                success_rate: 0.0,
                mean_steps: f64::from(cap),
                mean_steps_success: None,
                worst_steps: cap,
                has_model: false,
                mean_return: None,
                optimality: None,
            },
        }
    }
}

/// The deployed figures over the runs of a method.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DeployedSummary {
    /// The deploy rule (`greedy`, `epsilon-greedy 0.1`).
    pub rule: String,
    /// Start states per run.
    pub episodes: u32,
    /// Success rate, mean over runs.
    pub success_rate_mean: f64,
    /// The worst run's success rate.
    pub success_rate_worst: f64,
    /// Mean steps (failures at the cap), mean over runs.
    pub mean_steps: f64,
    /// The worst run's mean steps.
    pub mean_steps_worst: f64,
    /// Mean return, mean over the runs with a final policy (`null` if
    /// none has one).
    pub mean_return: Option<f64>,
    /// The worst of those runs' mean returns.
    pub mean_return_worst: Option<f64>,
    /// Per run, in run order.
    pub per_run: Vec<DeployedRun>,
    /// Optimal steps on the runs' start states, mean over the runs with an
    /// optimality figure (`null` if none has one).
    pub optimal_mean_steps: Option<f64>,
    /// Optimality gap (mean steps ÷ optimal steps), mean over those runs.
    pub gap_mean: Option<f64>,
    /// The worst of those runs' gaps.
    pub gap_worst: Option<f64>,
    /// The gap of the successful episodes, mean over the runs that have one.
    pub gap_success_mean: Option<f64>,
    /// Runs with an optimality figure.
    pub gap_runs: u32,
}

impl DeployedSummary {
    /// Aggregates `per_run` (no runs: all figures 0).
    pub fn new(policy: Policy, episodes: u32, per_run: Vec<DeployedRun>) -> Self {
        let n = per_run.len().max(1) as f64;
        let worst = |f: fn(&DeployedRun) -> f64, pick: fn(f64, f64) -> f64| {
            per_run.iter().map(f).reduce(pick).unwrap_or(0.0)
        };
        let opt: Vec<&Optimality> = per_run
            .iter()
            .filter_map(|r| r.optimality.as_ref())
            .collect();
        let mean_of = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        let gaps: Vec<f64> = opt.iter().map(|o| o.gap).collect();
        let optimal: Vec<f64> = opt.iter().map(|o| o.optimal_mean_steps).collect();
        let success: Vec<f64> = opt.iter().filter_map(|o| o.gap_success).collect();
        let returns: Vec<f64> = per_run.iter().filter_map(|r| r.mean_return).collect();
        Self {
            mean_return: mean_of(&returns),
            mean_return_worst: returns.iter().copied().reduce(f64::min),
            optimal_mean_steps: mean_of(&optimal),
            gap_mean: mean_of(&gaps),
            gap_worst: gaps.iter().copied().reduce(f64::max),
            gap_success_mean: mean_of(&success),
            gap_runs: opt.len() as u32,
            rule: rule_label(policy),
            episodes,
            success_rate_mean: per_run.iter().map(|r| r.success_rate).sum::<f64>() / n,
            success_rate_worst: worst(|r| r.success_rate, f64::min),
            mean_steps: per_run.iter().map(|r| r.mean_steps).sum::<f64>() / n,
            mean_steps_worst: worst(|r| r.mean_steps, f64::max),
            per_run,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_takes_the_worst_run_and_no_model_counts_at_the_cap() {
        let r = |s: f64, m: f64| DeployedRun {
            seed: 1,
            eval_seed: 1_000_001,
            episodes: 10,
            success_rate: s,
            mean_steps: m,
            mean_steps_success: Some(m),
            worst_steps: 3,
            has_model: true,
            mean_return: Some(-m),
            optimality: Some(Optimality {
                optimal_mean_steps: 20.0,
                gap: m / 20.0,
                gap_success: Some(m / 20.0),
                beyond_twice_plus_10: 0,
            }),
        };
        let s = DeployedSummary::new(
            Policy::Greedy,
            10,
            vec![r(1.0, 20.0), r(0.9, 40.0), r(0.95, 30.0)],
        );
        assert!((s.success_rate_mean - 0.95).abs() < 1e-12);
        assert_eq!(s.success_rate_worst, 0.9);
        assert_eq!(s.mean_steps_worst, 40.0);
        assert!((s.mean_steps - 30.0).abs() < 1e-12);
        assert_eq!(s.gap_worst, Some(2.0));
        assert!((s.gap_mean.unwrap() - 1.5).abs() < 1e-12);
        assert_eq!((s.optimal_mean_steps, s.gap_runs), (Some(20.0), 3));
        assert_eq!(s.mean_return_worst, Some(-40.0));
        assert!((s.mean_return.unwrap() + 30.0).abs() < 1e-12);
        let none = DeployedRun::new(4, 1_000_004, 1000, 3000, None, None);
        assert_eq!(
            (none.success_rate, none.mean_steps, none.worst_steps),
            (0.0, 3000.0, 3000)
        );
        assert!(!none.has_model);
        assert_eq!(none.optimality, None);
        assert_eq!(
            rule_label(Policy::EpsilonGreedy { epsilon: 0.1 }),
            "epsilon-greedy 0.1"
        );
    }
}
