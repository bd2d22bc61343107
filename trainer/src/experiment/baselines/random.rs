//! The uniformly random policy: every action, while "learning" and when
//! deployed, is one [`below`]`(rng, n_actions)` draw. It learns nothing; its curve is
//! the floor every learner should beat (and what the SVM method does before
//! its first success).

use svrl_core::SvrlRng;
use svrl_core::rng::below;

use super::{Agent, Step};
use crate::task::{Obs, Transition};

/// Parameters of [`RandomAgent`]: none.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct RandomParams {}

/// The uniformly random policy (no memory).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RandomAgent {
    n_actions: u32,
}

impl RandomAgent {
    /// The policy of the navigation task (4 actions).
    pub fn new(params: RandomParams) -> Self {
        Self::for_task(params, 4)
    }

    /// The policy over `n_actions` actions.
    pub fn for_task(_params: RandomParams, n_actions: usize) -> Self {
        Self {
            n_actions: u32::try_from(n_actions).unwrap_or(u32::MAX),
        }
    }

    fn action(&self, rng: &mut SvrlRng) -> usize {
        below(rng, self.n_actions) as usize
    }
}

impl Agent for RandomAgent {
    fn start(&mut self, _s: &Obs, rng: &mut SvrlRng) -> usize {
        self.action(rng)
    }

    fn learn(&mut self, _t: &Transition, step: Step, rng: &mut SvrlRng) -> Option<usize> {
        (!step.terminated).then(|| self.action(rng))
    }

    /// The random policy has no greedy form: it stays random.
    fn greedy(&mut self, _s: &Obs, rng: &mut SvrlRng) -> usize {
        self.action(rng)
    }

    fn size(&self) -> usize {
        0
    }
}
