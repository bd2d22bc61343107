//! [`EnvWorld`]: a Gymnasium environment as an svrl-core [`World`], the
//! in-process twin of `ExternalWorld` over `examples/gymnasium_adapter.py`.
//!
//! The environment is driven through `svrl.gym.Simulator` (the module the
//! adapter uses too), its world is the declaration that module builds
//! (checked by the protocol's own `Declaration::parse`), the trainer's
//! seed of each trial goes to `env.reset(seed=…)`, and each observation
//! and reward is rounded to f32 and checked by the protocol's own checks,
//! as the adapter's JSON replies are: the same environment gives the same
//! transitions either way.
//!
//! The learning loop runs with the GIL released; every reset and step
//! attaches to the interpreter, checks for signals first (Ctrl-C raises
//! `KeyboardInterrupt` between steps) and calls the environment. A Python
//! exception (from the environment, the progress callback or a signal)
//! is kept with where it happened and ends the run as
//! [`WorldError::External`]; the caller raises it.

use std::sync::{Arc, Mutex};

use pyo3::prelude::*;
use rand::Rng;
use svrl_core::world::{Bounds, Observation, StepOutcome, World, WorldError};
use svrl_trainer::external::protocol::{checked_observation, checked_reward};
use svrl_trainer::external::{Declaration, Failure, Stage};

use crate::errors::{Kind, error};
use crate::obs;

/// Where a Python exception that ends a run is kept until the run returns
/// (shared with the progress callback).
pub type Pending = Arc<Mutex<Option<PyErr>>>;

/// A Gymnasium environment as a [`World`] (see the [module](self) doc).
pub struct EnvWorld {
    sim: Py<PyAny>,
    label: String,
    decl: Declaration,
    obs: Observation,
    goal_obs: Option<Observation>,
    trial: u32,
    step: u32,
    pending: Pending,
}

impl EnvWorld {
    /// The world of `sim` (an `svrl.gym.Simulator`) with the checked
    /// declaration `decl`; `label` names the environment in messages.
    pub fn new(sim: Py<PyAny>, label: String, decl: Declaration, pending: Pending) -> Self {
        Self {
            sim,
            label,
            decl,
            obs: Observation::default(),
            goal_obs: None,
            trial: 0,
            step: 0,
            pending,
        }
    }

    /// Keeps `e` (the first error of a run wins) and returns the error the
    /// learning loop sees.
    fn fail(&self, e: PyErr) -> WorldError {
        if let Ok(mut slot) = self.pending.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
        WorldError::External
    }

    /// A failure of the protocol's checks at `stage`, as `svrl.EnvError`.
    fn failure(&self, stage: Stage, f: &Failure) -> PyErr {
        error(
            Kind::Env,
            format!("environment `{}` {stage}: {f}", self.label),
        )
    }

    /// Whether an exception is already pending (the callback raised).
    fn pending(&self) -> bool {
        self.pending.lock().map_or(true, |p| p.is_some())
    }

    /// Calls `sim.<method>(arg)` attached to the interpreter, after
    /// checking for signals; an exception gets a note naming `stage`.
    fn call<T>(
        &self,
        stage: Stage,
        method: &str,
        arg: impl for<'py> IntoPyObject<'py>,
        read: impl FnOnce(&Bound<'_, PyAny>) -> Result<T, PyErr>,
    ) -> Result<T, PyErr> {
        Python::attach(|py| {
            py.check_signals()?;
            let r = self
                .sim
                .bind(py)
                .call_method1(method, (arg,))
                .inspect_err(|e| {
                    let op = if method == "reset" {
                        "env.reset"
                    } else {
                        "env.step"
                    };
                    let note = format!("raised by {op} of `{}` {stage}", self.label);
                    let _ = e.value(py).call_method1("add_note", (note,));
                })?;
            read(&r)
        })
    }

    fn observation(&self, stage: Stage, obj: &Bound<'_, PyAny>) -> Result<Observation, PyErr> {
        let values = obs::env_values(obj).map_err(|e| {
            error(
                Kind::Env,
                format!(
                    "environment `{}` {stage}: the observation is not a list of numbers: {e}",
                    self.label
                ),
            )
        })?;
        let dim = self.obs_dim();
        if values.len() != dim {
            return Err(self.failure(
                stage,
                &Failure::WrongDimension {
                    got: values.len(),
                    want: dim,
                },
            ));
        }
        checked_observation(&values).map_err(|f| self.failure(stage, &f))
    }
}

impl World for EnvWorld {
    type Obs = Observation;

    fn name(&self) -> &str {
        &self.decl.world
    }

    fn obs_dim(&self) -> usize {
        self.decl.obs_dim()
    }

    fn n_actions(&self) -> usize {
        self.decl.n_actions()
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        self.decl.observation_name(i)
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        self.decl.action_name(k)
    }

    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        self.decl.observation_bounds(i)
    }

    /// The declared cap (the registered time limit), else the navigation
    /// task's default, as for a simulator.
    fn trial_cap(&self) -> u32 {
        self.decl.cap()
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Observation, WorldError> {
        self.trial += 1;
        self.step = 0;
        let seed = rng.next_u32();
        if self.pending() {
            return Err(WorldError::External);
        }
        let stage = Stage::Reset { trial: self.trial };
        let r = self.call(stage, "reset", seed, |r| self.observation(stage, r));
        match r {
            Ok(o) => {
                self.obs = o;
                Ok(o)
            }
            Err(e) => Err(self.fail(e)),
        }
    }

    fn observe(&self) -> Observation {
        self.obs
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        _rng: &mut R,
    ) -> Result<StepOutcome<Observation>, WorldError> {
        if action >= self.n_actions() {
            return Err(WorldError::InvalidAction {
                action,
                n_actions: self.n_actions(),
            });
        }
        if self.pending() {
            return Err(WorldError::External);
        }
        self.step += 1;
        let stage = Stage::Step {
            trial: self.trial,
            step: self.step,
            action,
        };
        let r = self.call(stage, "step", action, |r| {
            let (o, reward, terminated, truncated, goal): (
                Bound<'_, PyAny>,
                f64,
                bool,
                bool,
                bool,
            ) = r.extract()?;
            let o = self.observation(stage, &o)?;
            let reward = checked_reward(reward).map_err(|f| self.failure(stage, &f))?;
            // The protocol's rules: a goal is terminal, a terminal state
            // is not truncated.
            let terminated = terminated || goal;
            Ok(StepOutcome {
                observation: o,
                reward,
                terminated,
                truncated: truncated && !terminated,
                goal,
                collided: false,
                reset: false,
            })
        });
        match r {
            Ok(out) => {
                self.obs = out.observation;
                self.goal_obs = out.goal.then_some(out.observation);
                Ok(out)
            }
            Err(e) => Err(self.fail(e)),
        }
    }

    /// Whether `obs` is the observation last reported as a goal.
    fn is_goal(&self, obs: &Observation) -> bool {
        self.goal_obs.as_ref() == Some(obs)
    }
}
