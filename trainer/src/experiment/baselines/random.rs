//! The uniformly random policy: every action, while "learning" and when
//! deployed, is one [`below`]`(rng, 4)` draw. It learns nothing; its curve is
//! the floor every learner should beat (and what the SVM method does before
//! its first success).

use svrl_core::SvrlRng;
use svrl_core::rng::below;

use super::Agent;
use crate::task::{N_ACTIONS, Obs, Transition};

/// Parameters of [`RandomAgent`]: none.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct RandomParams {}

/// The uniformly random policy (no memory).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RandomAgent;

impl RandomAgent {
    /// The policy.
    pub fn new(_params: RandomParams) -> Self {
        RandomAgent
    }
}

fn random_action(rng: &mut SvrlRng) -> usize {
    below(rng, N_ACTIONS as u32) as usize
}

impl Agent for RandomAgent {
    fn start(&mut self, _s: &Obs, rng: &mut SvrlRng) -> usize {
        random_action(rng)
    }

    fn learn(&mut self, t: &Transition, rng: &mut SvrlRng) -> Option<usize> {
        (!t.goal).then(|| random_action(rng))
    }

    /// The random policy has no greedy form: it stays random.
    fn greedy(&mut self, _s: &Obs, rng: &mut SvrlRng) -> usize {
        random_action(rng)
    }

    fn size(&self) -> usize {
        0
    }
}
