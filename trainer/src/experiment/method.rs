//! The methods an experiment compares, and one run of each.
//!
//! [`Method`] names a method; [`MethodSpec`] is a method with its resolved
//! parameters, and [`MethodSpec::run`] runs it once from scratch: every
//! arm of its match builds its own learner (the paper's [`Learner`] loop, or
//! a baseline [`Agent`]) and evaluates its final policy greedily.
//!
//! [`Learner`]: crate::method::Learner

use super::baselines::tiles::task_dims;
use super::baselines::{
    self, Agent, BaselineError, QGrid, QGridParams, RandomAgent, RandomParams, TileSarsa,
    TileSarsaParams,
};
use super::evaluate::{self, EvalError, EvalReport};
use crate::method::{self, LearnError, ValidParams};
use crate::trial_record::TrialRecord;
use crate::world::WorldSpec;

/// A learning method the experiment can run: the paper's
/// ([`crate::method`]) or a baseline ([`baselines::qlearn_grid`],
/// [`baselines::tile_sarsa`], [`baselines::random`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's method.
    Svm,
    /// Tabular Q-learning on a grid.
    QlearnGrid,
    /// Linear Sarsa(λ) with tile coding.
    TileSarsa,
    /// The uniformly random policy.
    Random,
}

impl Method {
    /// Every method, in the order the help lists them.
    pub const ALL: [Method; 4] = [
        Method::Svm,
        Method::QlearnGrid,
        Method::TileSarsa,
        Method::Random,
    ];

    /// The name used on the command line and in the output files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Svm => "svm",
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
            Self::Svm => true,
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
    /// The final model file (SVM runs that produced one).
    pub model: Option<Vec<u8>>,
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

impl MethodSpec {
    /// `method` with its parameters resolved from `params`.
    pub fn new(method: Method, params: &ValidParams) -> MethodSpec {
        match method {
            Method::Svm => MethodSpec::Svm(params.clone()),
            Method::QlearnGrid => MethodSpec::QlearnGrid(QGridParams {
                epsilon: params.epsilon,
                ..QGridParams::default()
            }),
            Method::TileSarsa => MethodSpec::TileSarsa(TileSarsaParams {
                epsilon: params.epsilon,
                ..TileSarsaParams::default()
            }),
            Method::Random => MethodSpec::Random(RandomParams::default()),
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        match self {
            MethodSpec::Svm(_) => Method::Svm,
            MethodSpec::QlearnGrid(_) => Method::QlearnGrid,
            MethodSpec::TileSarsa(_) => Method::TileSarsa,
            MethodSpec::Random(_) => Method::Random,
        }
    }

    /// The parameters as JSON (`summary.json`'s `method_params`).
    pub fn params_json(&self) -> serde_json::Result<serde_json::Value> {
        match self {
            MethodSpec::Svm(p) => serde_json::to_value(&**p),
            MethodSpec::QlearnGrid(p) => serde_json::to_value(p),
            MethodSpec::TileSarsa(p) => serde_json::to_value(p),
            MethodSpec::Random(p) => serde_json::to_value(p),
        }
    }

    /// One run from scratch: `trials` trials on the world `spec`,
    /// everything drawn from `seed`, `on_trial` after each; then the greedy
    /// evaluation `eval` of the final policy. `spec` and `trials` are the
    /// experiment's; the paper's method reads the same from its parameters,
    /// which are the experiment's.
    pub fn run(
        &self,
        spec: &WorldSpec,
        trials: u32,
        seed: u64,
        eval: GreedyEval,
        on_trial: impl FnMut(&TrialRecord),
    ) -> Result<RunOutcome, RunError> {
        let task = spec.task().map_err(LearnError::from)?;
        let n = task.n_actions();
        let dims = |d_max| task_dims(&task, d_max).ok_or(BaselineError::NoBounds);
        match self {
            MethodSpec::Svm(p) => run_svm(&p.with_seed(seed), spec, eval, on_trial),
            MethodSpec::QlearnGrid(p) => {
                let agent = QGrid::for_task(p.clone(), &dims(p.d_max)?, n);
                run_agent(agent, spec, trials, seed, eval, on_trial)
            }
            MethodSpec::TileSarsa(p) => {
                let agent = TileSarsa::for_task(p.clone(), &dims(p.d_max)?, n);
                run_agent(agent, spec, trials, seed, eval, on_trial)
            }
            MethodSpec::Random(p) => {
                let agent = RandomAgent::for_task(*p, n);
                run_agent(agent, spec, trials, seed, eval, on_trial)
            }
        }
    }
}

/// The paper's method: its learning loop ([`method::run`], whose world and
/// trial count are in `params`), then the final model file evaluated
/// exactly as a deployed controller runs it.
fn run_svm(
    params: &ValidParams,
    spec: &WorldSpec,
    eval: GreedyEval,
    on_trial: impl FnMut(&TrialRecord),
) -> Result<RunOutcome, RunError> {
    let out = method::run(params, on_trial)?;
    let model = out.model_bytes().map(<[u8]>::to_vec);
    let greedy = model
        .as_deref()
        .map(|bytes| evaluate::greedy_eval(bytes, spec, eval.episodes, eval.seed))
        .transpose()?;
    Ok(RunOutcome {
        records: out.records,
        greedy,
        model,
    })
}

/// A baseline: [`baselines::run_agent`], then its greedy policy evaluated
/// under the same protocol.
fn run_agent(
    mut agent: impl Agent,
    spec: &WorldSpec,
    trials: u32,
    seed: u64,
    eval: GreedyEval,
    on_trial: impl FnMut(&TrialRecord),
) -> Result<RunOutcome, RunError> {
    let mut world = spec.build().map_err(BaselineError::from)?;
    let records = baselines::run_agent(&mut agent, &mut world, trials, seed, on_trial)?;
    let greedy = evaluate::eval_policy(spec, eval.episodes, eval.seed, |s, rng| {
        agent.greedy(s, rng)
    })?;
    Ok(RunOutcome {
        records,
        greedy: Some(greedy),
        model: None,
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
        assert_eq!(Method::from_name("svm-q"), None);
    }

    #[test]
    fn a_spec_names_its_method_and_the_random_policy_has_no_parameters() {
        let params = crate::method::LearnParams::default().validate().unwrap();
        for m in Method::ALL {
            assert_eq!(MethodSpec::new(m, &params).method(), m);
        }
        let random = MethodSpec::new(Method::Random, &params);
        assert_eq!(random.params_json().unwrap(), serde_json::json!({}));
    }
}
