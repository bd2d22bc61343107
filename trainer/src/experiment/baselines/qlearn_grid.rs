//! Tabular Q-learning on a uniform discretization of the observation, the
//! textbook way to handle a continuous state that the paper argues against
//! (§1: the table grows exponentially with the dimension).
//!
//! Algorithm: one-step Q-learning, Watkins & Dayan, "Q-learning", *Machine
//! Learning* 8 (1992), as in Sutton & Barto, *Reinforcement Learning: An
//! Introduction*, 2nd ed., §6.5: after each step
//! `Q(s,a) ← Q(s,a) + α (r + γ max_b Q(s',b) − Q(s,a))` (no bootstrap at the
//! goal), then the next action is ε-greedy on the updated table, ties broken
//! uniformly at random. The state is the cell of a uniform grid of
//! [`QGridParams::bins`] cells per dimension over the observation box
//! ([`super::tiles::Grid`]); for the navigation task `d1 ∈ [0, d_max]`,
//! `θ1 ∈ (−π, π]`, `d2 ∈ [0, d_max]`, `θ2 ∈ (−π, π]`.

use svrl_core::{MAX_ACTIONS, SvrlRng};

use super::tiles::{Dim, Grid, nav_dims};
use super::{Agent, Reward, Step, argmax_first, epsilon_greedy};
use crate::task::{Obs, Transition};

/// Parameters of [`QGrid`]. [`Default`] gives the values used in the
/// experiment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct QGridParams {
    /// Cells per observation dimension (6, so 6⁴ = 1296 states).
    pub bins: usize,
    /// Navigation only: upper end of the distance ranges (5.7 ≈ 4√2, the
    /// arena's diagonal, the largest distance two points of the arena can
    /// have); other worlds use the ranges they declare.
    pub d_max: f32,
    /// Step size α (0.1).
    pub alpha: f64,
    /// Discount γ (0.99).
    pub gamma: f64,
    /// Exploration probability ε (0.3, the paper's ε; the experiment sets
    /// it from the run's parameters).
    pub epsilon: f32,
    /// Initial action value (0).
    pub q_init: f64,
    /// Reward signal ([`Reward::GoalOnly`]).
    pub reward: Reward,
}

impl Default for QGridParams {
    fn default() -> Self {
        Self {
            bins: 6,
            d_max: 5.7,
            alpha: 0.1,
            gamma: 0.99,
            epsilon: 0.3,
            q_init: 0.0,
            reward: Reward::GoalOnly,
        }
    }
}

/// A tabular Q-learner over grid cells.
#[derive(Debug, Clone)]
pub struct QGrid {
    params: QGridParams,
    grid: Grid,
    n_actions: usize,
    /// `q[cell · n_actions + a]`.
    q: Vec<f64>,
    visited: Vec<bool>,
    n_visited: usize,
}

impl QGrid {
    /// A fresh table (every entry `q_init`) for the navigation task.
    pub fn new(params: QGridParams) -> Self {
        let dims = nav_dims(params.d_max);
        Self::for_task(params, &dims, 4)
    }

    /// A fresh table over the observation box `dims` for `n_actions`
    /// actions (at most [`MAX_ACTIONS`]).
    pub fn for_task(params: QGridParams, dims: &[Dim], n_actions: usize) -> Self {
        let n_actions = n_actions.clamp(1, MAX_ACTIONS);
        let grid = Grid::new(dims, params.bins);
        let n = grid.len();
        Self {
            n_actions,
            q: vec![params.q_init; n * n_actions],
            visited: vec![false; n],
            n_visited: 0,
            grid,
            params,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &QGridParams {
        &self.params
    }

    /// The action values at observation `s`.
    pub fn values(&self, s: &Obs) -> &[f64] {
        self.row(self.grid.index(s))
    }

    fn row(&self, cell: usize) -> &[f64] {
        &self.q[cell * self.n_actions..(cell + 1) * self.n_actions]
    }
}

impl Agent for QGrid {
    fn start(&mut self, s: &Obs, rng: &mut SvrlRng) -> usize {
        epsilon_greedy(self.values(s), self.params.epsilon, rng)
    }

    fn learn(&mut self, t: &Transition, step: Step, rng: &mut SvrlRng) -> Option<usize> {
        let p = &self.params;
        let i = self.grid.index(&t.s);
        let j = self.grid.index(&t.s2);
        let r = p.reward.of(t.goal, step.reward);
        let target = if step.terminated {
            r
        } else {
            let next = self
                .row(j)
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            r + p.gamma * next
        };
        let q = &mut self.q[i * self.n_actions + t.action];
        *q += p.alpha * (target - *q);
        if !self.visited[i] {
            self.visited[i] = true;
            self.n_visited += 1;
        }
        let epsilon = p.epsilon;
        (!step.terminated).then(|| epsilon_greedy(self.row(j), epsilon, rng))
    }

    fn greedy(&mut self, s: &Obs, _rng: &mut SvrlRng) -> usize {
        argmax_first(self.values(s))
    }

    /// Grid cells visited so far (of `bins⁴`).
    fn size(&self) -> usize {
        self.n_visited
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::baselines::testing::chain_steps_after_learning;

    #[test]
    fn q_learning_converges_on_a_chain() {
        let mut agent = QGrid::new(QGridParams::default());
        // Six cells along d1; the shortest path from the far end is 6 steps.
        assert_eq!(chain_steps_after_learning(&mut agent, 300, 11), 6);
    }

    #[test]
    fn table_counts_visited_cells() {
        let mut agent = QGrid::new(QGridParams::default());
        assert_eq!(agent.size(), 0);
        let e = Transition {
            s: [1.0, 0.0, 1.0, 0.0].into(),
            action: 2,
            s2: [0.05, 0.0, 1.0, 0.0].into(),
            goal: true,
        };
        let mut rng = <SvrlRng as rand::SeedableRng>::seed_from_u64(1);
        assert_eq!(agent.learn(&e, Step::goal_task(true), &mut rng), None);
        assert_eq!(agent.size(), 1);
        let v = agent.values(&e.s);
        assert!((v[2] - 0.1).abs() < 1e-12 && v[0] == 0.0, "{v:?}");
        assert_eq!(agent.greedy(&e.s, &mut rng), 2);
    }
}
