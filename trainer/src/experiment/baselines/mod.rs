//! Standard reinforcement-learning baselines for the experiment harness,
//! run on the same world, seeds and trial cap as the SVM method:
//!
//! * [`qlearn_grid`] — tabular Q-learning on a uniform grid of the
//!   observation;
//! * [`tile_sarsa`] — linear Sarsa(λ) on tile-coded features ([`tiles`]);
//! * [`random`] — the uniformly random policy.
//!
//! Every baseline is an [`Agent`]; [`run_agent`] drives it through trials of
//! any [`World`] exactly as the SVM method's learning loop drives its policy:
//! one [`SvrlRng`] per run, seeded with the run's seed, from which the world
//! draws start states and the agent its random choices (through
//! [`svrl_core::rng::unit_f32`] and [`svrl_core::rng::below`] only, so runs
//! are portable and deterministic). A trial ends at the goal or at the cap
//! (a failure, recorded with the cap's steps). Learning is online, so every
//! [`TrialRecord`] has `support_vectors = 0`, `stages = 0`,
//! `retrain_ms = 0`, and `transitions` = the agent's [`Agent::size`].
//!
//! **Modelling choices shared by the learners** (all documented parameters):
//! each learner turns a transition's goal flag into its reward by its own
//! [`Reward`], by default [`Reward::GoalOnly`] (1 on reaching the goal, 0
//! otherwise, the paper's "reward only at the goal"); reaching the goal is
//! terminal (no bootstrap); hitting the trial cap is a time limit, not a
//! terminal state (the last update bootstraps as usual); leaving the arena
//! is an ordinary transition to the fresh start state the world put the
//! robot at (it is the task's dynamics as the agent sees them).

pub mod qlearn_grid;
pub mod random;
pub mod tile_sarsa;
pub mod tiles;

use rand::SeedableRng;
use svrl_core::rng::{below, unit_f32};
use svrl_core::world::{ConfigError, World, WorldError};
use svrl_core::{MAX_ACTIONS, SvrlRng};

use crate::task::{Obs, Transition, obs};
use crate::trial_record::TrialRecord;

pub use qlearn_grid::{QGrid, QGridParams};
pub use random::{RandomAgent, RandomParams};
pub use tile_sarsa::{TileSarsa, TileSarsaParams};

/// The reward signal the learning baselines are trained on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reward {
    /// 1 on the step that reaches the goal, 0 on every other step (the
    /// paper's task: "the reward is generated only when the robot reaches
    /// the goal"); with γ < 1 shorter paths are worth more.
    #[default]
    GoalOnly,
    /// −1 on every step, including the one that reaches the goal; with
    /// `q_init = 0` this is optimistic and explores systematically.
    StepPenalty,
    /// The world's own reward (a simulator's, e.g. CartPole's +1 per step
    /// until the pole falls).
    Environment,
}

impl Reward {
    /// The reward of a step that did (`goal`) or did not reach the goal
    /// and that the world rewarded with `world`.
    pub fn of(self, goal: bool, world: f32) -> f64 {
        match self {
            Self::GoalOnly => {
                if goal {
                    1.0
                } else {
                    0.0
                }
            }
            Self::StepPenalty => -1.0,
            Self::Environment => f64::from(world),
        }
    }

    /// The signal the learners use in a world of this kind: the paper's
    /// goal-only reward in a built-in world, the world's own reward in a
    /// simulator (whose task may have no goal).
    pub fn for_world(simulator: bool) -> Self {
        if simulator {
            Self::Environment
        } else {
            Self::GoalOnly
        }
    }
}

/// What a step gave besides its transition: the world's reward and
/// whether the state reached is terminal (the goal, or a failure: no
/// value beyond it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The world's reward of the step.
    pub reward: f32,
    /// The state reached is terminal.
    pub terminated: bool,
}

impl Step {
    /// A goal-reaching task's step: reward −1, terminal at the goal.
    pub fn goal_task(goal: bool) -> Self {
        Self {
            reward: svrl_core::world::STEP_REWARD,
            terminated: goal,
        }
    }
}

/// An online learner (or fixed policy) the harness can drive.
///
/// The trait is object-safe so the experiment can keep any baseline behind
/// a `Box<dyn Agent>`.
pub trait Agent {
    /// Begins an episode at observation `s` and returns its first action
    /// (with exploration).
    fn start(&mut self, s: &Obs, rng: &mut SvrlRng) -> usize;

    /// Learns from one transition and what the step gave, and returns the
    /// action to take in `t.s2` (with exploration), or `None` when
    /// `step.terminated` (the goal or a failure: no bootstrap, the episode
    /// ends).
    fn learn(&mut self, t: &Transition, step: Step, rng: &mut SvrlRng) -> Option<usize>;

    /// The deployed (greedy) action at `s`: the largest action value, ties
    /// to the lowest index, drawing nothing from `rng` — except for a policy
    /// that is random by nature ([`RandomAgent`]).
    fn greedy(&mut self, s: &Obs, rng: &mut SvrlRng) -> usize;

    /// Memory in use: visited table entries or non-zero weights (0 for a
    /// policy without memory).
    fn size(&self) -> usize;
}

/// Why a baseline run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BaselineError {
    /// The world's parameters are invalid.
    #[error("invalid world parameters: {0}")]
    World(#[from] ConfigError),
    /// The baseline lays a grid over the observation, and the world does
    /// not declare the range of every component.
    #[error(
        "the world does not declare the range of every observation component (the grid baselines need them)"
    )]
    NoBounds,
    /// The world rejected an action (an agent bug).
    #[error("world step failed: {0}")]
    Step(#[from] WorldError),
}

/// Runs `trials` trials of `agent` on `world` (cap: the world's trial
/// cap), drawing everything from `SvrlRng::seed_from_u64(seed)`, calling
/// `on_trial` after each; returns one record per trial. With `max_steps`
/// above 0, learning stops once that many environment steps are taken
/// (the trial running then is its last, cut there), the budget
/// `trainer learn --max-steps` gives the SVM modes.
pub fn run_agent<W: World>(
    agent: &mut dyn Agent,
    world: &mut W,
    trials: u32,
    max_steps: u64,
    seed: u64,
    mut on_trial: impl FnMut(&TrialRecord),
) -> Result<Vec<TrialRecord>, BaselineError> {
    let mut rng = SvrlRng::seed_from_u64(seed);
    let cap = world.trial_cap();
    let mut records = Vec::with_capacity(trials as usize);
    let mut env_steps = 0u64;
    let spent = |n: u64| max_steps > 0 && n >= max_steps;
    for trial in 1..=trials {
        if spent(env_steps) {
            break;
        }
        let mut s = obs(world.reset(&mut rng)?.as_ref());
        let mut a = agent.start(&s, &mut rng);
        let mut steps = 0u32;
        let mut success = false;
        let mut total_reward = 0.0f32;
        loop {
            let out = world.step(a, &mut rng)?;
            steps += 1;
            env_steps += 1;
            total_reward += out.reward;
            let s2 = obs(out.observation.as_ref());
            let t = Transition {
                s,
                action: a,
                s2,
                goal: out.goal,
            };
            let next = agent.learn(
                &t,
                Step {
                    reward: out.reward,
                    terminated: out.terminated,
                },
                &mut rng,
            );
            if out.goal {
                success = true;
                break;
            }
            if out.terminated || out.truncated || steps >= cap || spent(env_steps) {
                break;
            }
            s = s2;
            // A non-terminal `learn` always returns an action; 0 keeps a
            // misbehaving agent from stalling the harness.
            a = next.unwrap_or(0);
        }
        let rec = TrialRecord {
            trial,
            steps,
            success,
            transitions: agent.size(),
            support_vectors: 0,
            stages: 0,
            retrain_ms: 0.0,
            total_reward,
        };
        on_trial(&rec);
        records.push(rec);
    }
    Ok(records)
}

/// ε-greedy over `q`: with probability `epsilon` (one [`unit_f32`] draw) a
/// uniformly random action, else [`argmax_random`].
pub fn epsilon_greedy(q: &[f64], epsilon: f32, rng: &mut SvrlRng) -> usize {
    if unit_f32(rng) < epsilon {
        below(rng, q.len() as u32) as usize
    } else {
        argmax_random(q, rng)
    }
}

/// Index of the largest value, ties broken uniformly at random (one
/// [`below`] draw, only when there is a tie).
pub fn argmax_random(q: &[f64], rng: &mut SvrlRng) -> usize {
    let best = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut ties = [0usize; MAX_ACTIONS];
    let mut n = 0;
    for (k, &v) in q.iter().enumerate() {
        if v == best && n < ties.len() {
            ties[n] = k;
            n += 1;
        }
    }
    match n {
        0 => 0,
        1 => ties[0],
        _ => ties[below(rng, n as u32) as usize],
    }
}

/// Index of the largest value, ties to the lowest index (the deployed,
/// deterministic rule, as `svrl_core::policy::argmax`).
pub fn argmax_first(q: &[f64]) -> usize {
    let mut best = 0;
    for (k, &v) in q.iter().enumerate() {
        if v > q[best] {
            best = k;
        }
    }
    best
}

/// A tiny deterministic world for the learners' unit tests.
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// Observation of chain position `i`: the centre of grid cell `i` along
    /// `d1` (6 cells over `[0, 5.7]`).
    fn obs(i: usize) -> Obs {
        [(i as f32 + 0.5) * 0.95, 0.5, 2.0, -0.5].into()
    }

    /// A chain of 6 positions: action 0 moves towards the goal (which lies
    /// past position 0), 1 away (clipped at 5), 2 and 3 stay. Learns for
    /// `episodes` episodes from position 5 (cap 200 steps each), then
    /// returns the steps of the greedy policy from position 5 (cap 50):
    /// 6 when it has converged to the shortest path.
    pub(crate) fn chain_steps_after_learning(
        agent: &mut dyn Agent,
        episodes: u32,
        seed: u64,
    ) -> u32 {
        let step = |i: usize, a: usize| -> (Option<usize>, bool) {
            match a {
                0 if i == 0 => (None, true),
                0 => (Some(i - 1), false),
                1 => (Some((i + 1).min(5)), false),
                _ => (Some(i), false),
            }
        };
        let mut rng = SvrlRng::seed_from_u64(seed);
        for _ in 0..episodes {
            let mut i = 5;
            let mut a = agent.start(&obs(i), &mut rng);
            for _ in 0..200 {
                let (next, goal) = step(i, a);
                let j = next.unwrap_or(0);
                let t = Transition {
                    s: obs(i),
                    action: a,
                    s2: if goal {
                        [0.05, 0.5, 2.0, -0.5].into()
                    } else {
                        obs(j)
                    },
                    goal,
                };
                match agent.learn(&t, Step::goal_task(goal), &mut rng) {
                    Some(next_a) => {
                        i = j;
                        a = next_a;
                    }
                    None => break,
                }
            }
        }
        let mut i = 5;
        for steps in 1..=50 {
            let a = agent.greedy(&obs(i), &mut rng);
            match step(i, a) {
                (_, true) => return steps,
                (next, false) => i = next.unwrap_or(0),
            }
        }
        50
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_are_broken_at_random_and_greedy_takes_the_first() {
        let mut rng = SvrlRng::seed_from_u64(5);
        let mut counts = [0u32; 4];
        for _ in 0..4000 {
            counts[argmax_random(&[1.0, 0.0, 1.0, 1.0], &mut rng)] += 1;
        }
        assert_eq!(counts[1], 0);
        for k in [0, 2, 3] {
            assert!((1100..1600).contains(&counts[k]), "{counts:?}");
        }
        assert_eq!(argmax_random(&[0.0, 2.0, 1.0, 1.0], &mut rng), 1);
        assert_eq!(argmax_first(&[1.0, 3.0, 3.0, 0.0]), 1);
        assert_eq!(argmax_first(&[0.0; 4]), 0);
    }

    #[test]
    fn rewards() {
        assert_eq!(Reward::GoalOnly.of(true, -1.0), 1.0);
        assert_eq!(Reward::GoalOnly.of(false, -1.0), 0.0);
        assert_eq!(Reward::StepPenalty.of(true, 5.0), -1.0);
        assert_eq!(Reward::Environment.of(false, 1.0), 1.0);
        assert_eq!(Reward::for_world(true), Reward::Environment);
    }

    #[test]
    fn random_agent_records_every_trial() {
        use svrl_core::NavConfig;
        let nav = NavConfig {
            trial_cap: 50,
            ..NavConfig::default()
        };
        let mut agent = RandomAgent::new(RandomParams::default());
        let mut seen = 0;
        let mut world = svrl_core::NavWorld::new(nav).unwrap();
        let recs = run_agent(&mut agent, &mut world, 7, 0, 3, |_| seen += 1).unwrap();
        assert_eq!(seen, 7);
        assert_eq!(recs.len(), 7);
        for (i, r) in recs.iter().enumerate() {
            assert_eq!(r.trial, i as u32 + 1);
            assert!(r.steps <= 50 && (r.success || r.steps == 50));
        }
        let mut world = svrl_core::NavWorld::new(nav).unwrap();
        let again = run_agent(&mut agent, &mut world, 7, 0, 3, |_| ()).unwrap();
        assert_eq!(recs, again);
    }
}
