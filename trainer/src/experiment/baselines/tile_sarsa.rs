//! Linear Sarsa(λ) with tile coding and replacing traces, the standard
//! function-approximation learner for low-dimensional continuous control
//! (the paper's "approximating the value function with a continuous
//! function", §1).
//!
//! Algorithm: Sutton & Barto, *Reinforcement Learning: An Introduction*,
//! 2nd ed., §12.7, "Sarsa(λ) with binary features and linear function
//! approximation", with replacing traces (`z_i ← 1` for the active features
//! of `(S, A)`): `q(s, a) = Σ_{i ∈ F(s)} w_{a,i}`;
//! `δ = R − q(S,A)`, then (unless `S'` is the goal) choose `A'` ε-greedy on
//! `q(S', ·)` (ties at random) and `δ ← δ + γ q(S',A')`; `w ← w + α δ z`;
//! `z ← γλ z`. Features are [`TileCoder`] tiles (8 tilings of 6 tiles per
//! dimension, asymmetric offsets, angles wrapped; S&B §9.5.4), one weight
//! vector per action, initialised to 0. Traces are zeroed at the start of an
//! episode; a trace that has decayed below
//! [`TileSarsaParams::trace_min`] is dropped (it would change a weight by
//! less than `α · trace_min · |δ|`), which keeps each step's work bounded.

use svrl_core::{MAX_ACTIONS, SvrlRng};

use super::tiles::{Dim, TileCoder, nav_dims};
use super::{Agent, Reward, Step, argmax_first, epsilon_greedy};
use crate::task::{Obs, Transition};

/// Parameters of [`TileSarsa`]. [`Default`] gives the values used in the
/// experiment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TileSarsaParams {
    /// Tilings (8; S&B §9.5.4 suggest at least 4·dims = 16 for a 4-D input,
    /// 8 keeps the baseline cheap and is the common default).
    pub tilings: usize,
    /// Tiles per dimension in each tiling (6).
    pub tiles: usize,
    /// Navigation only: upper end of the distance ranges (5.7 ≈ 4√2, the
    /// arena's diagonal); other worlds use the ranges they declare.
    pub d_max: f32,
    /// Step size per weight, α = 0.1 / tilings (0.0125): S&B's rule so that
    /// one update moves `q(s, a)` by 0.1 of the error.
    pub alpha: f64,
    /// Trace decay λ (0.9).
    pub lambda: f64,
    /// Discount γ (0.99).
    pub gamma: f64,
    /// Exploration probability ε (0.3, the paper's ε; the experiment sets
    /// it from the run's parameters).
    pub epsilon: f32,
    /// Traces below this are dropped (1e-4).
    pub trace_min: f64,
    /// Reward signal ([`Reward::GoalOnly`]).
    pub reward: Reward,
}

impl Default for TileSarsaParams {
    fn default() -> Self {
        Self {
            tilings: 8,
            tiles: 6,
            d_max: 5.7,
            alpha: 0.1 / 8.0,
            lambda: 0.9,
            gamma: 0.99,
            epsilon: 0.3,
            trace_min: 1e-4,
            reward: Reward::GoalOnly,
        }
    }
}

/// A linear Sarsa(λ) learner on tile-coded features.
#[derive(Debug, Clone)]
pub struct TileSarsa {
    n_actions: usize,
    params: TileSarsaParams,
    coder: TileCoder,
    n_features: usize,
    /// Weights, action-major: `w[a · n_features + i]`.
    w: Vec<f64>,
    /// Eligibility traces, same layout as `w`.
    z: Vec<f64>,
    /// Indices of the non-zero traces.
    live: Vec<usize>,
    /// Weights ever changed (for [`Agent::size`]).
    touched: Vec<bool>,
    n_touched: usize,
    feats: Vec<usize>,
    feats2: Vec<usize>,
}

impl TileSarsa {
    /// A fresh learner (all weights 0) for the navigation task.
    pub fn new(params: TileSarsaParams) -> Self {
        let dims = nav_dims(params.d_max);
        Self::for_task(params, &dims, 4)
    }

    /// A fresh learner over the observation box `dims` for `n_actions`
    /// actions (at most [`MAX_ACTIONS`]).
    pub fn for_task(params: TileSarsaParams, dims: &[Dim], n_actions: usize) -> Self {
        let n_actions = n_actions.clamp(1, MAX_ACTIONS);
        let coder = TileCoder::new(dims, params.tiles, params.tilings);
        let n_features = coder.n_features();
        let n = n_features * n_actions;
        Self {
            n_actions,
            params,
            coder,
            n_features,
            w: vec![0.0; n],
            z: vec![0.0; n],
            live: Vec::new(),
            touched: vec![false; n],
            n_touched: 0,
            feats: Vec::new(),
            feats2: Vec::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &TileSarsaParams {
        &self.params
    }

    /// The action values for active features `feats` (the first
    /// `n_actions` entries).
    fn q_of(&self, feats: &[usize]) -> [f64; MAX_ACTIONS] {
        core::array::from_fn(|a| {
            if a >= self.n_actions {
                return 0.0;
            }
            let base = a * self.n_features;
            feats.iter().map(|&i| self.w[base + i]).sum()
        })
    }

    /// The action values at observation `s`.
    pub fn values(&self, s: &Obs) -> Vec<f64> {
        self.q_at(s)[..self.n_actions].to_vec()
    }

    fn q_at(&self, s: &Obs) -> [f64; MAX_ACTIONS] {
        let mut feats = Vec::with_capacity(self.coder.n_tilings());
        self.coder.active(s, &mut feats);
        self.q_of(&feats)
    }

    fn clear_traces(&mut self) {
        for &i in &self.live {
            self.z[i] = 0.0;
        }
        self.live.clear();
    }

    /// `w ← w + α δ z`, then (if `decay`) `z ← γλ z`, dropping small traces.
    fn apply(&mut self, delta: f64, decay: bool) {
        let step = self.params.alpha * delta;
        let factor = self.params.gamma * self.params.lambda;
        let min = self.params.trace_min;
        let mut k = 0;
        while k < self.live.len() {
            let i = self.live[k];
            self.w[i] += step * self.z[i];
            if !self.touched[i] && step != 0.0 {
                self.touched[i] = true;
                self.n_touched += 1;
            }
            if decay {
                self.z[i] *= factor;
                if self.z[i] < min {
                    self.z[i] = 0.0;
                    self.live.swap_remove(k);
                    continue;
                }
            }
            k += 1;
        }
    }
}

impl Agent for TileSarsa {
    fn start(&mut self, s: &Obs, rng: &mut SvrlRng) -> usize {
        self.clear_traces();
        let q = self.q_at(s);
        epsilon_greedy(&q[..self.n_actions], self.params.epsilon, rng)
    }

    fn learn(&mut self, t: &Transition, step: Step, rng: &mut SvrlRng) -> Option<usize> {
        let mut feats = core::mem::take(&mut self.feats);
        self.coder.active(&t.s, &mut feats);
        let base = t.action * self.n_features;
        let mut delta = self.params.reward.of(t.goal, step.reward);
        for &i in &feats {
            let j = base + i;
            delta -= self.w[j];
            if self.z[j] == 0.0 {
                self.live.push(j);
            }
            self.z[j] = 1.0;
        }
        self.feats = feats;
        if step.terminated {
            self.apply(delta, false);
            self.clear_traces();
            return None;
        }
        let mut feats2 = core::mem::take(&mut self.feats2);
        self.coder.active(&t.s2, &mut feats2);
        let q2 = self.q_of(&feats2);
        self.feats2 = feats2;
        let a2 = epsilon_greedy(&q2[..self.n_actions], self.params.epsilon, rng);
        delta += self.params.gamma * q2[a2];
        self.apply(delta, true);
        Some(a2)
    }

    fn greedy(&mut self, s: &Obs, _rng: &mut SvrlRng) -> usize {
        argmax_first(&self.q_at(s)[..self.n_actions])
    }

    /// Weights changed so far (of `tilings · tiles-per-tiling · 4`).
    fn size(&self) -> usize {
        self.n_touched
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::baselines::testing::chain_steps_after_learning;

    #[test]
    fn sarsa_lambda_converges_on_a_chain() {
        let mut agent = TileSarsa::new(TileSarsaParams::default());
        assert_eq!(chain_steps_after_learning(&mut agent, 300, 11), 6);
    }

    #[test]
    fn a_goal_update_moves_q_by_alpha_times_tilings() {
        let mut agent = TileSarsa::new(TileSarsaParams::default());
        let mut rng = <SvrlRng as rand::SeedableRng>::seed_from_u64(2);
        let s: Obs = [1.0, 0.2, 1.5, -1.0].into();
        agent.start(&s, &mut rng);
        let e = Transition {
            s,
            action: 1,
            s2: [0.05, 0.0, 0.8, 0.0].into(),
            goal: true,
        };
        assert_eq!(agent.learn(&e, Step::goal_task(true), &mut rng), None);
        let q = agent.values(&s);
        // 8 active weights, each moved by α·δ = 0.0125: q = 0.1.
        assert!((q[1] - 0.1).abs() < 1e-12, "{q:?}");
        assert_eq!(agent.size(), 8);
        assert!(agent.live.is_empty());
        assert_eq!(agent.greedy(&s, &mut rng), 1);
    }
}
