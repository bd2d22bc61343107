//! The methods an experiment compares, and one run of each.
//!
//! [`Method`] names a method; [`MethodSpec`] is a method with its resolved
//! parameters, and [`MethodSpec::run`] runs it once from scratch: every
//! arm of its match builds its own learner (the paper's [`Learner`] loop,
//! the `svm-q` mode's [`QLearner`] loop, or a baseline [`Agent`]) and
//! evaluates its final policy greedily ([`GreedyEval`]) and as deployed
//! ([`DeployEval`], SPEC §6).
//!
//! [`Learner`]: crate::paper::Learner
//! [`QLearner`]: crate::svm_q::QLearner

use svrl_core::rng::{below, unit_f32};
use svrl_core::world::World;
use svrl_core::{Policy, SvrlRng};

use super::baselines::tiles::task_dims;
use super::baselines::{
    self, Agent, BaselineError, QGrid, QGridParams, RandomAgent, RandomParams, Reward, TileSarsa,
    TileSarsaParams,
};
use super::optimal::{self, Episode, Optimality};
use crate::evaluate::protocol::{self as evaluate, EvalError, EvalReport};
use crate::learn::{self, LearnError, LearnMethod, ValidParams};
use crate::task::TaskInfo;
use crate::trial_record::TrialRecord;
use crate::world::{OpenError, WorldSource, WorldSpec};

/// A learning method the experiment can run: the paper's
/// ([`crate::paper`]) or a baseline ([`baselines::qlearn_grid`],
/// [`baselines::tile_sarsa`], [`baselines::random`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's method.
    Svm,
    /// The `svm-q` mode, the extension of the paper's method.
    SvmQ,
    /// Tabular Q-learning on a grid.
    QlearnGrid,
    /// Linear Sarsa(λ) with tile coding.
    TileSarsa,
    /// The uniformly random policy.
    Random,
}

impl Method {
    /// Every method, in the order the help lists them.
    pub const ALL: [Method; 5] = [
        Method::Svm,
        Method::SvmQ,
        Method::QlearnGrid,
        Method::TileSarsa,
        Method::Random,
    ];

    /// The name used on the command line and in the output files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Svm => "svm",
            Self::SvmQ => "svm-q",
            Self::QlearnGrid => "qlearn-grid",
            Self::TileSarsa => "tile-sarsa",
            Self::Random => "random",
        }
    }

    /// A one-line description.
    pub fn description(self) -> &'static str {
        match self {
            Self::Svm => {
                "The paper's method (SPEC §2): staged value estimation and per-action \
                 generalization SVMs"
            }
            Self::SvmQ => {
                "The extension (`trainer learn`'s default mode): value iteration on every \
                 collected transition, per-action LS-SVM regressions, deployed ε-greedy (ε = 0.1)"
            }
            Self::QlearnGrid => {
                "Tabular Q-learning on a uniform grid of the observation (6 bins per dimension)"
            }
            Self::TileSarsa => {
                "Linear Sarsa(λ) with tile coding (8 tilings of 6 tiles per dimension)"
            }
            Self::Random => "The uniformly random policy",
        }
    }

    /// Whether its policy is a set of SVMs, whose support vectors the
    /// summary reports.
    pub fn trains_svms(self) -> bool {
        match self {
            Self::Svm | Self::SvmQ => true,
            Self::QlearnGrid | Self::TileSarsa | Self::Random => false,
        }
    }

    /// The method named `name` ([`Method::name`]), if any.
    pub fn from_name(name: &str) -> Option<Method> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A method with its parameters, resolved from the experiment's learning
/// parameters: the paper's method runs with them; each learning baseline
/// takes its exploration probability ε from them and keeps its own
/// defaults otherwise.
#[derive(Debug, Clone)]
pub enum MethodSpec {
    /// The paper's method.
    Svm(ValidParams),
    /// The `svm-q` mode (its `[svm_q]` parameters and the run's).
    SvmQ(ValidParams),
    /// Tabular Q-learning on a grid.
    QlearnGrid(QGridParams),
    /// Linear Sarsa(λ) with tile coding.
    TileSarsa(TileSarsaParams),
    /// The uniformly random policy.
    Random(RandomParams),
}

/// What one run of a method yields.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// One record per trial.
    pub records: Vec<TrialRecord>,
    /// Greedy evaluation of the final policy; `None` for an SVM run that
    /// never reached the goal (no model).
    pub greedy: Option<EvalReport>,
    /// The deployed evaluation of the final policy (SPEC §6); `None` for
    /// an SVM run without a model.
    pub deployed: Option<EvalReport>,
    /// The final model file (SVM runs that produced one).
    pub model: Option<Vec<u8>>,
    /// The deployed evaluation's optimality gap (navigation runs with a
    /// final policy; [`optimal`]).
    pub deployed_optimality: Option<Optimality>,
}

/// The optimality gap of a deployed evaluation's `episodes` on the world
/// of `source` (the built-in navigation task only).
fn gap(source: &WorldSource, episodes: Option<&[Episode]>) -> Option<Optimality> {
    match (source.builtin(), episodes) {
        (Some(WorldSpec::Navigation(c)), Some(e)) => optimal::optimality(c, e),
        _ => None,
    }
}

/// Why one run of a method failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The paper's method failed.
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// A baseline failed.
    #[error(transparent)]
    Baseline(#[from] BaselineError),
    /// The greedy evaluation of the final policy failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The world could not be opened, or its simulator failed.
    #[error(transparent)]
    Open(#[from] OpenError),
}

/// How a run's final policy is evaluated: `episodes` fresh start states
/// drawn from `seed` (SPEC §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GreedyEval {
    /// Episodes.
    pub episodes: u32,
    /// Seed of the evaluation's generator.
    pub seed: u64,
}

/// How a run's final policy is evaluated as deployed (SPEC §6): with the
/// deploy rule `policy` (by default greedy; ε-greedy with ε = 0.1 is
/// svrl-core's recommended rule and `firmware-sim replay`'s default) on
/// `episodes` fresh start states drawn from `seed`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeployEval {
    /// Episodes (1000).
    pub episodes: u32,
    /// Seed of the evaluation's generator (`1_000_000 + run seed`).
    pub seed: u64,
    /// The deploy rule: [`Policy::Greedy`] or [`Policy::EpsilonGreedy`].
    pub policy: Policy,
}

impl DeployEval {
    /// A baseline's action among `n_actions` under the deploy rule,
    /// drawing from `rng` in the order svrl-core's policy does (the ε draw,
    /// then the random action; the greedy action otherwise).
    fn act(
        &self,
        rng: &mut SvrlRng,
        n_actions: usize,
        greedy: impl FnOnce(&mut SvrlRng) -> usize,
    ) -> usize {
        match self.policy {
            Policy::EpsilonGreedy { epsilon } | Policy::Paper { epsilon } => {
                if unit_f32(rng) < epsilon {
                    return below(rng, n_actions as u32) as usize;
                }
                greedy(rng)
            }
            // The experiment's configuration gives only greedy and
            // ε-greedy rules (`ExperimentConfig`); a baseline has no memory.
            Policy::Greedy | Policy::Guarded { .. } => greedy(rng),
        }
    }
}

impl MethodSpec {
    /// `method` with its parameters resolved from `params`, for the
    /// worlds of `source`: the learning baselines learn from the paper's
    /// goal-only reward in a built-in world and from the world's own in a
    /// simulator ([`Reward::for_world`]).
    pub fn new(method: Method, params: &ValidParams, source: &WorldSource) -> MethodSpec {
        let reward = Reward::for_world(source.builtin().is_none());
        match method {
            Method::Svm => MethodSpec::Svm(params.clone()),
            Method::SvmQ => MethodSpec::SvmQ(params.clone()),
            Method::QlearnGrid => MethodSpec::QlearnGrid(QGridParams {
                epsilon: params.epsilon,
                reward,
                ..QGridParams::default()
            }),
            Method::TileSarsa => MethodSpec::TileSarsa(TileSarsaParams {
                epsilon: params.epsilon,
                reward,
                ..TileSarsaParams::default()
            }),
            Method::Random => MethodSpec::Random(RandomParams::default()),
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        match self {
            MethodSpec::Svm(_) => Method::Svm,
            MethodSpec::SvmQ(_) => Method::SvmQ,
            MethodSpec::QlearnGrid(_) => Method::QlearnGrid,
            MethodSpec::TileSarsa(_) => Method::TileSarsa,
            MethodSpec::Random(_) => Method::Random,
        }
    }

    /// The parameters as JSON (`summary.json`'s `method_params`).
    pub fn params_json(&self) -> serde_json::Result<serde_json::Value> {
        match self {
            MethodSpec::Svm(p) => serde_json::to_value(&**p),
            MethodSpec::SvmQ(p) => Ok(serde_json::json!({
                "trials": p.trials,
                "seed": p.seed,
                "step": p.step,
                "trial_cap": p.trial_cap,
                "start_heading": p.start_heading,
                "svm_q": serde_json::to_value(&p.svm_q)?,
            })),
            MethodSpec::QlearnGrid(p) => serde_json::to_value(p),
            MethodSpec::TileSarsa(p) => serde_json::to_value(p),
            MethodSpec::Random(p) => serde_json::to_value(p),
        }
    }

    /// One run from scratch: `trials` trials (at most `max_steps`
    /// environment steps in all, if above 0) in a world of `source`,
    /// everything drawn from `seed`, `on_trial` after each; then the greedy
    /// evaluation `eval` and the deployed evaluation `deploy` of the final
    /// policy, each in a world of its own from `source`. `source` and
    /// `trials` are the experiment's; the SVM methods read the same from
    /// their parameters, which are the experiment's.
    pub fn run(
        &self,
        source: &WorldSource,
        (trials, max_steps): (u32, u64),
        seed: u64,
        eval: GreedyEval,
        deploy: DeployEval,
        on_trial: impl FnMut(&TrialRecord),
    ) -> Result<RunOutcome, RunError> {
        let mut world = source.open()?;
        let task = TaskInfo::of(&world);
        let n = task.n_actions();
        let dims = |d_max| task_dims(&task, d_max).ok_or(BaselineError::NoBounds);
        let evals = (eval, deploy);
        let agent: Box<dyn Agent> = match self {
            MethodSpec::Svm(p) | MethodSpec::SvmQ(p) => {
                let method = match self {
                    MethodSpec::Svm(_) => LearnMethod::Paper,
                    _ => LearnMethod::SvmQ,
                };
                let out = learn::learn_in(method, &mut world, &p.with_seed(seed), on_trial)
                    .map_err(|e| simulator_failure(e, &mut world))?;
                world.close()?;
                return evaluate_model(out.records, out.model, source, evals);
            }
            MethodSpec::QlearnGrid(p) => Box::new(QGrid::for_task(p.clone(), &dims(p.d_max)?, n)),
            MethodSpec::TileSarsa(p) => {
                Box::new(TileSarsa::for_task(p.clone(), &dims(p.d_max)?, n))
            }
            MethodSpec::Random(p) => Box::new(RandomAgent::for_task(*p, n)),
        };
        run_agent(
            agent,
            world,
            source,
            (trials, max_steps),
            seed,
            evals,
            on_trial,
        )
    }
}

/// A run's error, with a simulator's failure in full in place of the bare
/// [`svrl_core::world::WorldError::External`] it ended the run with (a
/// simulator keeps a failure only then).
fn simulator_failure(e: impl Into<RunError>, world: &mut crate::world::SourceWorld) -> RunError {
    world
        .take_error()
        .map_or_else(|| e.into(), |f| RunError::Open(OpenError::Simulator(f)))
}

/// An SVM method's final model file (if its run made one) evaluated
/// exactly as a deployed controller runs it: greedily, and with the deploy
/// rule.
fn evaluate_model(
    records: Vec<TrialRecord>,
    model: Option<Vec<u8>>,
    source: &WorldSource,
    (eval, deploy): (GreedyEval, DeployEval),
) -> Result<RunOutcome, RunError> {
    let run = |episodes: u32, seed: u64, policy: Policy| {
        model
            .as_deref()
            .map(|bytes| evaluate::policy_eval(bytes, source, episodes, seed, policy))
            .transpose()
    };
    let greedy = run(eval.episodes, eval.seed, Policy::Greedy)?;
    let deployed = model
        .as_deref()
        .map(|bytes| {
            evaluate::policy_eval_recorded(
                bytes,
                source,
                deploy.episodes,
                deploy.seed,
                deploy.policy,
            )
        })
        .transpose()?;
    let deployed_optimality = deployed
        .as_ref()
        .and_then(|(_, e)| gap(source, e.as_deref()));
    Ok(RunOutcome {
        records,
        greedy,
        deployed: deployed.map(|(r, _)| r),
        model,
        deployed_optimality,
    })
}

/// A baseline: [`baselines::run_agent`] in `world` (from `source`), then
/// its greedy policy evaluated under the same protocols.
fn run_agent(
    mut agent: Box<dyn Agent>,
    mut world: crate::world::SourceWorld,
    source: &WorldSource,
    (trials, max_steps): (u32, u64),
    seed: u64,
    (eval, deploy): (GreedyEval, DeployEval),
    on_trial: impl FnMut(&TrialRecord),
) -> Result<RunOutcome, RunError> {
    let n_actions = world.n_actions();
    let records = baselines::run_agent(&mut *agent, &mut world, trials, max_steps, seed, on_trial)
        .map_err(|e| simulator_failure(e, &mut world))?;
    world.close()?;
    let greedy = evaluate::eval_policy(source, eval.episodes, eval.seed, |s, rng| {
        agent.greedy(s, rng)
    })?;
    let (deployed, episodes) =
        evaluate::eval_policy_recorded(source, deploy.episodes, deploy.seed, |s, rng| {
            deploy.act(rng, n_actions, |rng| agent.greedy(s, rng))
        })?;
    Ok(RunOutcome {
        records,
        greedy: Some(greedy),
        deployed: Some(deployed),
        model: None,
        deployed_optimality: gap(source, episodes.as_deref()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_the_json() {
        for m in Method::ALL {
            assert_eq!(Method::from_name(m.name()), Some(m));
            assert_eq!(serde_json::to_value(m).unwrap(), m.name());
            assert_eq!(m.to_string(), m.name());
        }
        assert_eq!(Method::from_name("svm-q"), Some(Method::SvmQ));
        assert_eq!(Method::from_name("svmq"), None);
    }

    #[test]
    fn a_spec_names_its_method_and_the_random_policy_has_no_parameters() {
        let params = crate::learn::LearnParams::default().validate().unwrap();
        let source = params.world_spec().into();
        for m in Method::ALL {
            assert_eq!(MethodSpec::new(m, &params, &source).method(), m);
        }
        let random = MethodSpec::new(Method::Random, &params, &source);
        assert_eq!(random.params_json().unwrap(), serde_json::json!({}));
    }
}
