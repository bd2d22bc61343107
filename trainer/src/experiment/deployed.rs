//! The deployed evaluation of SPEC §6 in an experiment's summary: what a
//! user would ship. Each run's final policy is run with the deploy rule
//! (by default greedy, the default of `firmware-sim replay` and the
//! firmware; `--deploy-epsilon` for ε-greedy) on
//! [`DEFAULT_DEPLOY_EPISODES`](super::DEFAULT_DEPLOY_EPISODES) fresh start
//! states, evaluation seed `1_000_000 + run seed`, the trial cap of SPEC
//! §1, through the replay protocol of [`super::evaluate`].
//!
//! Per run ([`DeployedRun`]): success rate, mean steps (a failure counts at
//! the cap), mean steps of the successful episodes, worst steps; over runs
//! ([`DeployedSummary`]): the mean and the worst run's success rate and
//! mean steps.

use svrl_core::Policy;

use super::evaluate::EvalReport;

/// The deploy rule's name in the outputs: `greedy`, `epsilon-greedy 0.1`.
pub fn rule_label(policy: Policy) -> String {
    match policy {
        Policy::Greedy => policy.name().to_string(),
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
}

impl DeployedRun {
    /// The figures of `report`, or of no model (every episode a failure at
    /// `cap`).
    pub fn new(
        seed: u64,
        eval_seed: u64,
        episodes: u32,
        cap: u32,
        report: Option<&EvalReport>,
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
    /// Per run, in run order.
    pub per_run: Vec<DeployedRun>,
}

impl DeployedSummary {
    /// Aggregates `per_run` (no runs: all figures 0).
    pub fn new(policy: Policy, episodes: u32, per_run: Vec<DeployedRun>) -> Self {
        let n = per_run.len().max(1) as f64;
        let worst = |f: fn(&DeployedRun) -> f64, pick: fn(f64, f64) -> f64| {
            per_run.iter().map(f).reduce(pick).unwrap_or(0.0)
        };
        Self {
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
        let none = DeployedRun::new(4, 1_000_004, 1000, 3000, None);
        assert_eq!(
            (none.success_rate, none.mean_steps, none.worst_steps),
            (0.0, 3000.0, 3000)
        );
        assert!(!none.has_model);
        assert_eq!(
            rule_label(Policy::EpsilonGreedy { epsilon: 0.1 }),
            "epsilon-greedy 0.1"
        );
    }
}
