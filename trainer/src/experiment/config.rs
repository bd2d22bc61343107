//! [`ExperimentConfig`]: a checked experiment, what the library's
//! [`run`](super::run) takes, and the protocol's defaults.

use super::error::ExperimentError;
use super::method::Method;
use crate::method::ValidParams;

/// Runs per method of SPEC §4's protocol (10).
pub const DEFAULT_RUNS: u32 = 10;
/// Fresh start states of each final policy's greedy evaluation (100).
pub const DEFAULT_GREEDY_EPISODES: u32 = 100;
/// Fresh start states of each final policy's deployed evaluation (SPEC §6:
/// 1000).
pub const DEFAULT_DEPLOY_EPISODES: u32 = 1000;

/// A checked experiment: what to run, and how. Made by
/// [`ExperimentConfig::new`], the only way to one.
#[derive(Debug, Clone)]
pub struct ExperimentConfig {
    params: ValidParams,
    runs: u32,
    methods: Vec<Method>,
    greedy_episodes: u32,
    deploy_episodes: u32,
    threads: Option<usize>,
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
            deploy_episodes: DEFAULT_DEPLOY_EPISODES,
            threads,
        })
    }

    /// The same experiment with `episodes` fresh start states in each
    /// deployed evaluation (at least 1).
    pub fn with_deploy_episodes(mut self, episodes: u32) -> Result<Self, ExperimentError> {
        if episodes == 0 {
            return Err(ExperimentError::NoDeployEpisodes);
        }
        self.deploy_episodes = episodes;
        Ok(self)
    }

    /// Fresh start states of each final policy's deployed evaluation.
    pub fn deploy_episodes(&self) -> u32 {
        self.deploy_episodes
    }

    /// Learning and world parameters of every run (`trials`, the seed of
    /// run 0, the world, the paper's method's parameters, ε).
    pub fn params(&self) -> &ValidParams {
        &self.params
    }

    /// Runs per method (≥ 1).
    pub fn runs(&self) -> u32 {
        self.runs
    }

    /// The methods, in order, each once (at least one).
    pub fn methods(&self) -> &[Method] {
        &self.methods
    }

    /// Fresh start states of each final policy's greedy evaluation.
    pub fn greedy_episodes(&self) -> u32 {
        self.greedy_episodes
    }

    /// Worker threads (`None`: one per core); results do not depend on it.
    pub fn threads(&self) -> Option<usize> {
        self.threads
    }

    /// Trials over all runs of all methods.
    pub fn total_trials(&self) -> u64 {
        u64::from(self.runs) * u64::from(self.params.trials) * self.methods.len() as u64
    }
}
