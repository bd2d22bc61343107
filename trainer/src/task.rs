//! The task the trainer learns: svrl-core's navigation world (SPEC §1), and
//! the transition `(s, a, s', goal)` every learner learns from.
//!
//! The trainer names the world's observation type, its dimension and its
//! number of actions through this module, taken from svrl-core's
//! [`World`] implementation, so they have one source.

use svrl_core::world::{NavWorld, World};

/// One observation of the task, `(d1, θ1, d2, θ2)`.
pub type Obs = <NavWorld as World>::Obs;

/// Observation dimension of the task.
pub const OBS_DIM: usize = <NavWorld as World>::OBS_DIM;

/// Number of actions of the task.
pub const N_ACTIONS: usize = <NavWorld as World>::N_ACTIONS;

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
