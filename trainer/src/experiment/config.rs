//! [`ExperimentConfig`]: a checked experiment, what the library's
//! [`run`](super::run) takes, and the protocol's defaults.

use super::error::ExperimentError;
use super::method::Method;
use crate::learn::ValidParams;
use crate::world::WorldSource;
use svrl_core::Policy;

/// Runs per method of SPEC §4's protocol (10).
pub const DEFAULT_RUNS: u32 = 10;
/// Fresh start states of each final policy's greedy evaluation (100).
pub const DEFAULT_GREEDY_EPISODES: u32 = 100;
/// Fresh start states of each final policy's deployed evaluation (SPEC §6:
/// 1000).
pub const DEFAULT_DEPLOY_EPISODES: u32 = 1000;
/// The most worker threads an experiment starts (256): more cannot help
/// (an experiment has one task per run) and thousands would exhaust the
/// process's threads.
pub const MAX_THREADS: usize = 256;

/// The worker threads of the environment: `RAYON_NUM_THREADS` when set (0
/// or empty meaning one per core, as rayon reads it), checked against
/// [`MAX_THREADS`].
///
/// # Errors
///
/// [`ExperimentError::Threads`] for a value that is not a count in range.
pub fn env_threads() -> Result<Option<usize>, ExperimentError> {
    let Some(v) = std::env::var_os("RAYON_NUM_THREADS") else {
        return Ok(None);
    };
    let text = v.to_string_lossy().trim().to_string();
    if text.is_empty() {
        return Ok(None);
    }
    match text.parse::<usize>() {
        Ok(0) => Ok(None),
        Ok(n) if n <= MAX_THREADS => Ok(Some(n)),
        _ => Err(ExperimentError::Threads {
            what: "RAYON_NUM_THREADS",
            value: text,
            max: MAX_THREADS,
        }),
    }
}

/// A checked experiment: what to run, and how. Made by
/// [`ExperimentConfig::new`], the only way to one.
#[derive(Debug, Clone)]
pub struct ExperimentConfig {
    params: ValidParams,
    source: WorldSource,
    world_name: String,
    runs: u32,
    methods: Vec<Method>,
    greedy_episodes: u32,
    deploy_episodes: u32,
    deploy_policy: Policy,
    threads: Option<usize>,
}

impl ExperimentConfig {
    /// A configuration, checked: at least one run, one method and one
    /// greedy episode, `threads` in `1..=MAX_THREADS` (`None`:
    /// `RAYON_NUM_THREADS`, checked the same way, or one per core); a
    /// method given twice runs once, at its first place.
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
        if greedy_episodes == 0 {
            return Err(ExperimentError::NoGreedyEpisodes);
        }
        let threads = match threads {
            Some(n) if (1..=MAX_THREADS).contains(&n) => Some(n),
            Some(n) => {
                return Err(ExperimentError::Threads {
                    what: "--threads",
                    value: n.to_string(),
                    max: MAX_THREADS,
                });
            }
            None => env_threads()?,
        };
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
            source: params.world_spec().into(),
            world_name: params.world.name().to_string(),
            params,
            runs,
            methods: unique,
            greedy_episodes,
            deploy_episodes: DEFAULT_DEPLOY_EPISODES,
            deploy_policy: Policy::RECOMMENDED,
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

    /// The same experiment in the worlds of `source` (by default the
    /// built-in world of the parameters); e.g. a simulator, started anew
    /// for every run's learning and for each of its evaluations. The
    /// parameters should be the ones resolved for that world (its trial
    /// cap, its defaults); `world_name` is the world's name as the
    /// simulator declares it.
    pub fn with_source(mut self, source: WorldSource, world_name: &str) -> Self {
        self.source = source;
        self.world_name = world_name.to_string();
        self
    }

    /// The name of the runs' world (a built-in world's, or the one a
    /// simulator declares).
    pub fn world_name(&self) -> &str {
        &self.world_name
    }

    /// Whether the runs are in the built-in navigation task (SPEC §1),
    /// whose figures carry the paper's reference.
    pub fn is_navigation(&self) -> bool {
        matches!(
            self.source.builtin(),
            Some(crate::world::WorldSpec::Navigation(_))
        )
    }

    /// Where the runs' worlds come from.
    pub fn source(&self) -> &WorldSource {
        &self.source
    }

    /// Fresh start states of each final policy's deployed evaluation.
    pub fn deploy_episodes(&self) -> u32 {
        self.deploy_episodes
    }

    /// The same experiment with the deploy rule ε-greedy with `epsilon`
    /// (0: greedy) in the deployed evaluation; the default is svrl-core's
    /// [`Policy::RECOMMENDED`], the rule `firmware-sim replay` and the
    /// firmware use by default (SPEC §6).
    pub fn with_deploy_epsilon(mut self, epsilon: f32) -> Result<Self, ExperimentError> {
        self.deploy_policy = if epsilon == 0.0 {
            Policy::Greedy
        } else {
            Policy::epsilon_greedy(epsilon).map_err(ExperimentError::DeployRule)?
        };
        Ok(self)
    }

    /// The deploy rule of the deployed evaluation.
    pub fn deploy_policy(&self) -> Policy {
        self.deploy_policy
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
