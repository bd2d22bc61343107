//! The worlds the trainer can run: the built-in ones of svrl-core behind one
//! type, so the learning loop, the baselines and the evaluations are written
//! once for any of them.
//!
//! [`WorldSpec`] is a world's description (kind and constants, what an
//! experiment or a parameter set carries); [`WorldSpec::build`] makes the
//! [`AnyWorld`], which implements [`World`] with the run-time sized
//! [`Observation`] and forwards every call to the world inside, so each
//! world's dynamics, and its random draws, are exactly its own.

use rand::Rng;
use svrl_core::mountain_car::MountainCar;
use svrl_core::world::{
    Bounds, ConfigError, NavConfig, NavWorld, Observation, StepOutcome, World, WorldError,
};

use crate::task::{TaskInfo, WorldKind};

/// A built-in world with its constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorldSpec {
    /// The navigation task (SPEC §1).
    Navigation(NavConfig),
    /// Mountain Car, trials capped at `trial_cap` steps.
    MountainCar {
        /// Trial cap in steps.
        trial_cap: u32,
    },
}

impl WorldSpec {
    /// The built-in world `kind` with its default constants (the SPEC's
    /// for navigation, a trial cap of
    /// [`MountainCar::DEFAULT_TRIAL_CAP`] for Mountain Car).
    pub fn default_of(kind: WorldKind) -> Self {
        match kind {
            WorldKind::Navigation => Self::Navigation(NavConfig::default()),
            WorldKind::MountainCar => Self::MountainCar {
                trial_cap: MountainCar::DEFAULT_TRIAL_CAP,
            },
        }
    }

    /// Which world this is.
    pub fn kind(&self) -> WorldKind {
        match self {
            Self::Navigation(_) => WorldKind::Navigation,
            Self::MountainCar { .. } => WorldKind::MountainCar,
        }
    }

    /// The trial cap.
    pub fn trial_cap(&self) -> u32 {
        match self {
            Self::Navigation(c) => c.trial_cap,
            Self::MountainCar { trial_cap } => *trial_cap,
        }
    }

    /// The world, at its first start state.
    pub fn build(&self) -> Result<AnyWorld, ConfigError> {
        Ok(match self {
            Self::Navigation(c) => AnyWorld::Navigation(NavWorld::new(*c)?),
            Self::MountainCar { trial_cap } => {
                if *trial_cap == 0 {
                    return Err(ConfigError::NotPositive { field: "trial_cap" });
                }
                AnyWorld::MountainCar(MountainCar::new(*trial_cap))
            }
        })
    }

    /// The task of this world (dimension, actions, names, bounds).
    pub fn task(&self) -> Result<TaskInfo, ConfigError> {
        Ok(TaskInfo::of(&self.build()?))
    }
}

/// One of the built-in worlds.
#[derive(Debug, Clone)]
pub enum AnyWorld {
    /// The navigation task.
    Navigation(NavWorld),
    /// Mountain Car.
    MountainCar(MountainCar),
}

/// Calls `$body` with `$w` bound to the world inside.
macro_rules! each {
    ($self:expr, $w:ident => $body:expr) => {
        match $self {
            AnyWorld::Navigation($w) => $body,
            AnyWorld::MountainCar($w) => $body,
        }
    };
}

fn widen<O: AsRef<[f32]>>(o: StepOutcome<O>) -> StepOutcome<Observation> {
    StepOutcome {
        observation: crate::task::obs(o.observation.as_ref()),
        reward: o.reward,
        terminated: o.terminated,
        truncated: o.truncated,
        goal: o.goal,
        collided: o.collided,
        reset: o.reset,
    }
}

impl World for AnyWorld {
    type Obs = Observation;

    fn name(&self) -> &str {
        each!(self, w => w.name())
    }

    fn obs_dim(&self) -> usize {
        each!(self, w => w.obs_dim())
    }

    fn n_actions(&self) -> usize {
        each!(self, w => w.n_actions())
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        each!(self, w => w.observation_name(i))
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        each!(self, w => w.action_name(k))
    }

    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        each!(self, w => w.observation_bounds(i))
    }

    fn trial_cap(&self) -> u32 {
        each!(self, w => w.trial_cap())
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Observation, WorldError> {
        each!(self, w => w.reset(rng).map(|o| crate::task::obs(o.as_ref())))
    }

    fn observe(&self) -> Observation {
        each!(self, w => crate::task::obs(w.observe().as_ref()))
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        rng: &mut R,
    ) -> Result<StepOutcome<Observation>, WorldError> {
        each!(self, w => w.step(action, rng).map(widen))
    }

    fn is_goal(&self, obs: &Observation) -> bool {
        match self {
            AnyWorld::Navigation(w) => {
                <[f32; 4]>::try_from(obs.as_slice()).is_ok_and(|o| w.is_goal(&o))
            }
            AnyWorld::MountainCar(w) => {
                <[f32; 2]>::try_from(obs.as_slice()).is_ok_and(|o| w.is_goal(&o))
            }
        }
    }
}

/// A simulator as a world source: the command that starts it and how long
/// each of its replies may take (`--env-cmd`, `--env-timeout`).
#[derive(Debug, Clone, PartialEq)]
pub struct Simulator {
    /// The command line (split into words like a shell, without
    /// expansions).
    pub command: String,
    /// How long the declaration and each reply may take.
    pub timeout: std::time::Duration,
}

/// Where the worlds of an experiment or an evaluation come from: a
/// built-in world, or a simulator started anew for every world opened (a
/// run's learning, each of its evaluations), so that runs in parallel do
/// not share a process.
#[derive(Debug, Clone, PartialEq)]
pub enum WorldSource {
    /// A built-in world.
    Builtin(WorldSpec),
    /// A simulator process.
    Simulator(Simulator),
}

/// Why a world could not be opened, or failed while running.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OpenError {
    /// A built-in world's parameters are invalid.
    #[error("invalid world parameters: {0}")]
    Config(#[from] ConfigError),
    /// The simulator failed (to start, to declare itself, or later).
    #[error(transparent)]
    Simulator(#[from] crate::external::ExternalError),
}

impl WorldSource {
    /// A world from this source, at its first start state (a simulator:
    /// started, its declaration read).
    ///
    /// # Errors
    ///
    /// [`OpenError`]: invalid parameters, or a simulator that does not
    /// start or declare itself.
    pub fn open(&self) -> Result<SourceWorld, OpenError> {
        Ok(match self {
            Self::Builtin(spec) => SourceWorld::Builtin(spec.build()?),
            Self::Simulator(s) => SourceWorld::Simulator(Box::new(
                crate::external::ExternalWorld::spawn(&s.command, s.timeout, None)?,
            )),
        })
    }

    /// The built-in world, if this is one.
    pub fn builtin(&self) -> Option<&WorldSpec> {
        match self {
            Self::Builtin(spec) => Some(spec),
            Self::Simulator(_) => None,
        }
    }
}

impl From<WorldSpec> for WorldSource {
    fn from(spec: WorldSpec) -> Self {
        Self::Builtin(spec)
    }
}

/// A world of a [`WorldSource`]: a built-in one or a simulator process.
#[derive(Debug)]
pub enum SourceWorld {
    /// A built-in world.
    Builtin(AnyWorld),
    /// A simulator process (killed when dropped).
    Simulator(Box<crate::external::ExternalWorld>),
}

impl SourceWorld {
    /// The built-in world inside, if it is one.
    pub fn builtin(&self) -> Option<&AnyWorld> {
        match self {
            Self::Builtin(w) => Some(w),
            Self::Simulator(_) => None,
        }
    }

    /// A simulator's failure behind the last [`WorldError::External`]
    /// (taken once; `None` for a built-in world).
    pub fn take_error(&mut self) -> Option<crate::external::ExternalError> {
        match self {
            Self::Builtin(_) => None,
            Self::Simulator(w) => w.take_error(),
        }
    }

    /// Ends the world: a simulator is sent `close` and must exit cleanly.
    ///
    /// # Errors
    ///
    /// A simulator that wrote a stray line or failed to close.
    pub fn close(self) -> Result<(), OpenError> {
        match self {
            Self::Builtin(_) => Ok(()),
            Self::Simulator(w) => Ok(w.close()?),
        }
    }
}

/// Calls `$body` with `$w` bound to the world inside a [`SourceWorld`].
macro_rules! each_source {
    ($self:expr, $w:ident => $body:expr) => {
        match $self {
            SourceWorld::Builtin($w) => $body,
            SourceWorld::Simulator($w) => $body,
        }
    };
}

impl World for SourceWorld {
    type Obs = Observation;

    fn name(&self) -> &str {
        each_source!(self, w => w.name())
    }

    fn obs_dim(&self) -> usize {
        each_source!(self, w => w.obs_dim())
    }

    fn n_actions(&self) -> usize {
        each_source!(self, w => w.n_actions())
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        each_source!(self, w => w.observation_name(i))
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        each_source!(self, w => w.action_name(k))
    }

    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        each_source!(self, w => w.observation_bounds(i))
    }

    fn trial_cap(&self) -> u32 {
        each_source!(self, w => w.trial_cap())
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Observation, WorldError> {
        each_source!(self, w => w.reset(rng))
    }

    fn observe(&self) -> Observation {
        each_source!(self, w => w.observe())
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        rng: &mut R,
    ) -> Result<StepOutcome<Observation>, WorldError> {
        each_source!(self, w => w.step(action, rng))
    }

    fn is_goal(&self, obs: &Observation) -> bool {
        each_source!(self, w => w.is_goal(obs))
    }
}
