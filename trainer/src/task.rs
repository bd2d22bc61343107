//! The task the trainer learns, described by the world it runs in, and the
//! transition `(s, a, s', goal)` every learner learns from.
//!
//! The trainer works on observations of run-time dimension ([`Obs`], at
//! most [`svrl_core::MAX_DIM`] components, stored inline): the dimension,
//! the action count and the names come from the world ([`TaskInfo::of`])
//! or from the data, never from constants.

use svrl_core::model::NAVIGATION;
use svrl_core::mountain_car::MOUNTAIN_CAR;
use svrl_core::world::{Bounds, NavAction, NavWorld, World};

/// One observation of the task.
pub type Obs = svrl_core::world::Observation;

/// One transition: an observation, the action taken, the observation after
/// it, and whether that is a goal state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Observation before the action.
    pub s: Obs,
    /// Action index.
    pub action: usize,
    /// Observation after the action.
    pub s2: Obs,
    /// `s2` is a goal state.
    pub goal: bool,
}

/// The shape and names of a task: what a learner and a model file need to
/// know about the world.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskInfo {
    /// The world's name (recorded in the model).
    pub world: String,
    /// Observation component names (their count is the dimension).
    pub observation_names: Vec<String>,
    /// Action names (their count is the action count).
    pub action_names: Vec<String>,
    /// Declared range of each component, if any.
    pub bounds: Vec<Option<Bounds>>,
}

impl TaskInfo {
    /// The task of `world`.
    pub fn of<W: World>(world: &W) -> Self {
        let names = |n: usize, f: &dyn Fn(usize) -> Option<String>, prefix: &str| {
            (0..n)
                .map(|i| f(i).unwrap_or_else(|| format!("{prefix}{i}")))
                .collect()
        };
        Self {
            world: world.name().to_string(),
            observation_names: names(
                world.obs_dim(),
                &|i| world.observation_name(i).map(String::from),
                "x",
            ),
            action_names: names(
                world.n_actions(),
                &|k| world.action_name(k).map(String::from),
                "a",
            ),
            bounds: (0..world.obs_dim())
                .map(|i| world.observation_bounds(i))
                .collect(),
        }
    }

    /// The navigation task (SPEC §1).
    pub fn navigation() -> Self {
        Self {
            world: NAVIGATION.to_string(),
            observation_names: NavWorld::OBSERVATION_NAMES.map(String::from).to_vec(),
            action_names: NavAction::ALL.map(|a| a.name().to_string()).to_vec(),
            bounds: Vec::new(),
        }
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.observation_names.len()
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.action_names.len()
    }
}

/// The built-in worlds of `trainer learn --world` and `experiment --world`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WorldKind {
    /// The paper's point-robot navigation (SPEC §1).
    #[default]
    Navigation,
    /// Mountain Car (Moore 1990; Sutton & Barto §10.1).
    MountainCar,
}

impl WorldKind {
    /// Every world, in the order the help lists them.
    pub const ALL: [WorldKind; 2] = [Self::Navigation, Self::MountainCar];

    /// The name on the command line and in model files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Navigation => NAVIGATION,
            Self::MountainCar => MOUNTAIN_CAR,
        }
    }

    /// A one-line description.
    pub fn description(self) -> &'static str {
        match self {
            Self::Navigation => "The paper's point robot in a 4 × 4 arena (SPEC §1)",
            Self::MountainCar => "Mountain Car (Moore 1990; Sutton & Barto §10.1)",
        }
    }

    /// The world with this model-file name, if built in.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|w| w.name() == name)
    }
}

impl std::fmt::Display for WorldKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `o` as the trainer's observation (a world's observation has at most
/// [`svrl_core::MAX_DIM`] components; longer ones are cut, which a world
/// cannot produce since the model format refuses them).
pub fn obs(o: &[f32]) -> Obs {
    Obs::from_slice(&o[..o.len().min(svrl_core::MAX_DIM)]).unwrap_or_default()
}
