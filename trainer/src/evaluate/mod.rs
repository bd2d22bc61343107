//! Scoring a model closed loop, the way the task's community scores it:
//! `N` seeded episodes through svrl-core's policy and control loop (what
//! the chip runs), reported as mean ± standard deviation of the return
//! and of the episode length, the success rate and the worst episode —
//! the figures of Stable-Baselines3's `evaluate_policy` and of
//! Gymnasium's leaderboards (`trainer evaluate`).
//!
//! Protocol: one [`SvrlRng::seed_from_u64`]`(seed)` for the whole
//! evaluation; `episodes` consecutive episodes, each from a fresh start
//! drawn from it (a simulator gets a seed drawn from it with each
//! `reset`), each ended by a terminal state, the world's own truncation
//! (a simulator's time limit), or the cap. The deploy rule draws its
//! random numbers from the same generator, in the control loop's order.
//!
//! [`protocol`] is the SPEC §4 protocol the experiment and `quantize`'s
//! fidelity check evaluate by (success rate and mean steps, any policy,
//! the navigation episodes' start poses for the optimality gap).

pub mod protocol;

use rand::SeedableRng;
use svrl_core::control::{ActionHash, ControlLoop, NoClock};
use svrl_core::world::World;
use svrl_core::{ControlError, Model, Policy, SvrlRng};

/// How one episode went.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Episode {
    /// Steps taken.
    pub length: u32,
    /// The return: the sum of the step rewards (f32, in step order).
    pub total_reward: f32,
    /// The goal was reached.
    pub success: bool,
    /// It ended in a terminal state (goal or failure).
    pub terminated: bool,
    /// The world cut it (its time limit).
    pub truncated: bool,
}

/// A mean and a (population) standard deviation, with the extremes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Mean.
    pub mean: f64,
    /// Standard deviation (`np.std`'s: over `n`, not `n − 1`).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// The statistics of `v` (all zero for no value).
    pub fn of(v: impl IntoIterator<Item = f64>) -> Self {
        let v: Vec<f64> = v.into_iter().collect();
        if v.is_empty() {
            return Self {
                mean: 0.0,
                std: 0.0,
                min: 0.0,
                max: 0.0,
            };
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
        Self {
            mean,
            std: var.sqrt(),
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// The score of a model over some episodes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Score {
    /// Episodes run.
    pub episodes: u32,
    /// The return per episode.
    pub total_reward: Stats,
    /// The length per episode, in steps.
    pub length: Stats,
    /// Share of the episodes that reached the goal.
    pub success_rate: f64,
    /// Episodes that ended in a terminal state.
    pub terminated: u32,
    /// Episodes the world cut (its time limit).
    pub truncated: u32,
    /// Episodes that ran to the cap.
    pub capped: u32,
    /// The episode with the lowest return (the first of equals).
    pub worst: Option<Episode>,
    /// FNV-1a hash of every action taken (`firmware-sim`'s and the
    /// firmware's for the same model, world and seed).
    pub action_hash: u64,
    /// Every episode, in order.
    #[serde(skip)]
    pub per_episode: Vec<Episode>,
}

/// Runs `model` in `world` with `policy` for `episodes` episodes of at
/// most `cap` steps, drawing from `SvrlRng::seed_from_u64(seed)`.
///
/// # Errors
///
/// The control loop's: a model that does not fit the world, an invalid
/// observation, a world (simulator) that failed.
pub fn score<W: World>(
    world: &mut W,
    model: &Model<'_>,
    policy: Policy,
    episodes: u32,
    seed: u64,
    cap: u32,
) -> Result<Score, ControlError> {
    let mut rng = SvrlRng::seed_from_u64(seed);
    let mut hash = ActionHash::new();
    let mut per_episode = Vec::with_capacity(episodes as usize);
    for _ in 0..episodes {
        let mut lp = ControlLoop::start(&mut *world, &mut rng, cap)?;
        while let Some(rec) = lp.tick(Some(model), policy, &mut rng, &mut NoClock)? {
            hash.push(rec.decision.action);
        }
        let s = lp.summary();
        per_episode.push(Episode {
            length: s.steps,
            total_reward: s.total_reward,
            success: s.success,
            terminated: s.terminated,
            truncated: s.truncated,
        });
    }
    let n = per_episode.len().max(1) as f64;
    let worst = per_episode.iter().copied().reduce(|w, e| {
        if e.total_reward < w.total_reward {
            e
        } else {
            w
        }
    });
    Ok(Score {
        episodes,
        total_reward: Stats::of(per_episode.iter().map(|e| f64::from(e.total_reward))),
        length: Stats::of(per_episode.iter().map(|e| f64::from(e.length))),
        success_rate: per_episode.iter().filter(|e| e.success).count() as f64 / n,
        terminated: per_episode.iter().filter(|e| e.terminated).count() as u32,
        truncated: per_episode.iter().filter(|e| e.truncated).count() as u32,
        capped: per_episode
            .iter()
            .filter(|e| !e.terminated && !e.truncated)
            .count() as u32,
        worst,
        action_hash: hash.value(),
        per_episode,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use svrl_core::mountain_car::MountainCar;

    #[test]
    fn stats_are_numpys_mean_and_std() {
        let s = Stats::of([1.0, 2.0, 3.0, 4.0]);
        assert_eq!((s.mean, s.min, s.max), (2.5, 1.0, 4.0));
        assert!((s.std - 1.25f64.sqrt()).abs() < 1e-15);
        assert_eq!(Stats::of([]).mean, 0.0);
    }

    /// A constant model (always "right" on Mountain Car) scored twice with
    /// one seed gives the same figures; the return of a goal-reaching task
    /// is minus its length.
    #[test]
    fn a_score_is_seeded_and_its_return_is_minus_the_steps() {
        let spec = svrl_core::model::ModelSpec {
            world: svrl_core::mountain_car::MOUNTAIN_CAR.into(),
            ..svrl_core::model::ModelSpec::new(
                2,
                [-1.0f32, -1.0, 1.0]
                    .iter()
                    .map(|&b| svrl_core::model::ActionSpec {
                        gamma: 1.0,
                        bias: b,
                        support_vectors: vec![],
                        coefs: vec![],
                    })
                    .collect(),
            )
        };
        let bytes = spec.to_bytes().unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let mut w = MountainCar::new(500);
        let a = score(&mut w, &model, Policy::Greedy, 5, 3, 500).unwrap();
        let b = score(&mut w, &model, Policy::Greedy, 5, 3, 500).unwrap();
        assert_eq!(a, b);
        for e in &a.per_episode {
            assert_eq!(e.total_reward, -(e.length as f32));
        }
        assert_eq!(a.capped + a.terminated + a.truncated, 5);
    }
}
