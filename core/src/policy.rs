//! Action selection (SPEC §2, paper §4.4).
//!
//! * [`Policy::Paper`]: with probability ε a uniformly random action;
//!   otherwise one of the actions with `g_k(x) > 0`, uniformly; if there is
//!   none, a uniformly random action. Before a model exists, every action is
//!   random.
//! * [`Policy::Greedy`]: the action with the largest `g_k(x)`, ties to the
//!   lowest index; no randomness at all (deployment).
//! * [`Policy::EpsilonGreedy`]: with probability ε a uniformly random
//!   action, otherwise the greedy one.
//! * [`Policy::Guarded`]: greedy with a [`Memory`] of the last [`MEMORY`]
//!   observations and the actions taken there, so that it never repeats an
//!   action at an observation it has just seen: deterministic, and it
//!   cannot loop within the memory. [`ControlLoop`](crate::control::ControlLoop)
//!   keeps the memory of its episode; [`decide`] takes one.
//!
//! [`Policy::RECOMMENDED`] (ε-greedy, ε = 0.1) is the rule to deploy a
//! trained model with: the default of `firmware-sim replay`, the first rule
//! of the firmware and the rule of its deployable image, the default of the
//! Cortex-M example; the C API names it `SVRL_POLICY_EPSILON_GREEDY`.
//!
//! Random draws happen in a fixed order (first the ε draw, then the choice),
//! from the caller's generator, so host and chip make the same choices.

use core::fmt;

use rand::Rng;

use crate::kernel::{self, ObservationError};
use crate::model::{DecisionValues, Model};
use crate::rng::{below, unit_f32};
use crate::{MAX_ACTIONS, MAX_DIM};

/// How actions are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Policy {
    /// The paper's rule with exploration probability `epsilon` ∈ [0, 1].
    Paper {
        /// Probability of a uniformly random action.
        epsilon: f32,
    },
    /// The largest decision value, ties to the lowest index.
    Greedy,
    /// With probability `epsilon` ∈ [0, 1] a uniformly random action,
    /// otherwise the largest decision value (ties to the lowest index).
    EpsilonGreedy {
        /// Probability of a uniformly random action.
        epsilon: f32,
    },
    /// The largest decision value among the actions not yet taken at a
    /// remembered observation within `radius` of this one (Euclidean, in
    /// observation units; 0 = the same observation, bit for bit), or the greedy action
    /// if every action was taken there. No randomness. With an empty
    /// memory (a single decision, [`select`]) it is the greedy rule.
    Guarded {
        /// How close a remembered observation must be to count as this
        /// one (finite, ≥ 0).
        radius: f32,
    },
}

/// A rejected policy parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PolicyError {
    /// ε is NaN or outside [0, 1].
    BadEpsilon {
        /// The value given.
        epsilon: f32,
    },
    /// The guard's radius is negative, NaN or infinite.
    BadRadius {
        /// The value given.
        radius: f32,
    },
}

impl fmt::Display for PolicyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadEpsilon { epsilon } => {
                write!(f, "epsilon must be within [0, 1], got {epsilon}")
            }
            Self::BadRadius { radius } => {
                write!(f, "the guard radius must be finite and >= 0, got {radius}")
            }
        }
    }
}

impl core::error::Error for PolicyError {}

impl Policy {
    /// The paper's exploration probability ε (§5.2): the default of the
    /// learning loop and of a deployed `paper` policy.
    pub const PAPER_EPSILON: f32 = 0.3;

    /// ε of [`Policy::RECOMMENDED`]: one action in ten at random.
    pub const RECOMMENDED_EPSILON: f32 = 0.1;

    /// The recommended deploy rule: ε-greedy with ε = 0.1
    /// ([`Policy::RECOMMENDED_EPSILON`]).
    ///
    /// Why (docs/results/ablation.md, "The deploy rule"): on the final
    /// models of the `svm-q` mode (the trainer's default), 10 runs × 1000
    /// fresh starts each, this rule succeeds in 100 % of the episodes of
    /// every run, where greedy succeeds in 98.79 % on average and 94.7 %
    /// in the worst run. Greedy's failures are episodes caught in a loop to
    /// the trial cap; the random tenth of the actions breaks every one of
    /// them, for a few steps more in the successful episodes. It draws from
    /// the caller's generator, so host and chip still decide the same with
    /// the same seed.
    pub const RECOMMENDED: Policy = Policy::EpsilonGreedy {
        epsilon: Self::RECOMMENDED_EPSILON,
    };

    /// The policy's name in reports and on the command line: `greedy`,
    /// `paper`, `epsilon-greedy` or `guarded`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Greedy => "greedy",
            Self::Paper { .. } => "paper",
            Self::EpsilonGreedy { .. } => "epsilon-greedy",
            Self::Guarded { .. } => "guarded",
        }
    }

    /// The guarded greedy rule with a checked radius.
    pub fn guarded(radius: f32) -> Result<Self, PolicyError> {
        if radius.is_finite() && radius >= 0.0 {
            Ok(Self::Guarded { radius })
        } else {
            Err(PolicyError::BadRadius { radius })
        }
    }

    /// The paper's rule with a checked ε.
    pub fn paper(epsilon: f32) -> Result<Self, PolicyError> {
        if (0.0..=1.0).contains(&epsilon) {
            Ok(Self::Paper { epsilon })
        } else {
            Err(PolicyError::BadEpsilon { epsilon })
        }
    }

    /// The ε-greedy rule with a checked ε.
    pub fn epsilon_greedy(epsilon: f32) -> Result<Self, PolicyError> {
        if (0.0..=1.0).contains(&epsilon) {
            Ok(Self::EpsilonGreedy { epsilon })
        } else {
            Err(PolicyError::BadEpsilon { epsilon })
        }
    }
}

/// One choice of action and how it was made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The chosen action index.
    pub action: usize,
    /// The decision values `g_k(x)` (empty before a model exists).
    pub values: DecisionValues,
    /// The action was drawn at random (ε, no positive action, or no model).
    pub random: bool,
}

/// Chooses an action for observation `x`.
///
/// `n_actions` is the task's action count; with a model, the model's count
/// is used (they must agree; the control loop checks). The observation is
/// validated even when the choice ends up random, so a broken sensor never
/// yields an action silently.
///
/// ```
/// use rand::SeedableRng;
/// use svrl_core::policy::{self, Policy};
/// use svrl_core::{Model, ObservationError, SvrlRng};
///
/// static MODEL: &[u8] =
///     include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/nav-model.bin"));
/// let model = Model::from_bytes(MODEL)?;
/// let x = [1.2_f32, 0.3, 0.7, -1.1]; // (d1, θ1, d2, θ2) from the sensors
/// let mut rng = SvrlRng::seed_from_u64(1);
///
/// // Greedy: the largest g_k, no random draw.
/// let d = policy::select(Policy::Greedy, Some(&model), 4, &x, &mut rng)?;
/// assert_eq!(d.action, policy::argmax(d.values.as_slice()));
///
/// // The paper's rule: ε-random, else uniform among the actions with g_k > 0.
/// let d = policy::select(Policy::paper(0.3)?, Some(&model), 4, &x, &mut rng)?;
/// assert!(d.random || d.values.as_slice()[d.action] > 0.0);
///
/// // A broken sensor gives an error, not an action.
/// let bad = [f32::NAN, 0.3, 0.7, -1.1];
/// assert_eq!(
///     policy::select(Policy::Greedy, Some(&model), 4, &bad, &mut rng),
///     Err(ObservationError::NotFinite { index: 0 })
/// );
/// # Ok::<(), Box<dyn core::error::Error>>(())
/// ```
pub fn select<R: Rng + ?Sized>(
    policy: Policy,
    model: Option<&Model<'_>>,
    n_actions: usize,
    x: &[f32],
    rng: &mut R,
) -> Result<Decision, ObservationError> {
    let Some(model) = model else {
        kernel::validate_observation(x, x.len())?;
        return Ok(Decision {
            action: random_action(rng, n_actions),
            values: DecisionValues::EMPTY,
            random: true,
        });
    };
    let values = model.decisions(x)?;
    let n = model.n_actions();
    match policy {
        Policy::Greedy | Policy::Guarded { .. } => Ok(Decision {
            action: argmax(values.as_slice()),
            values,
            random: false,
        }),
        Policy::EpsilonGreedy { epsilon } => {
            if unit_f32(rng) < epsilon {
                return Ok(Decision {
                    action: random_action(rng, n),
                    values,
                    random: true,
                });
            }
            Ok(Decision {
                action: argmax(values.as_slice()),
                values,
                random: false,
            })
        }
        Policy::Paper { epsilon } => {
            if unit_f32(rng) < epsilon {
                return Ok(Decision {
                    action: random_action(rng, n),
                    values,
                    random: true,
                });
            }
            let mut positive = heapless::Vec::<u8, MAX_ACTIONS>::new();
            for (k, v) in values.as_slice().iter().enumerate() {
                if *v > 0.0 {
                    // At most MAX_ACTIONS values exist, so this cannot fail.
                    let _ = positive.push(k as u8);
                }
            }
            if positive.is_empty() {
                return Ok(Decision {
                    action: random_action(rng, n),
                    values,
                    random: true,
                });
            }
            let pick = below(rng, positive.len() as u32) as usize;
            let action = positive.get(pick).map_or(0, |&k| usize::from(k));
            Ok(Decision {
                action,
                values,
                random: false,
            })
        }
    }
}

/// Observations remembered by [`Policy::Guarded`].
pub const MEMORY: usize = 16;

/// The last [`MEMORY`] observations of an episode and the action taken at
/// each: what [`Policy::Guarded`] does not repeat. Fixed arrays (no heap),
/// about `MEMORY × (4·MAX_DIM + 1)` bytes; start each episode with a new
/// one.
#[derive(Debug, Clone)]
pub struct Memory {
    obs: [[f32; MAX_DIM]; MEMORY],
    actions: [u8; MEMORY],
    len: usize,
    next: usize,
}

impl Default for Memory {
    fn default() -> Self {
        Self::new()
    }
}

impl Memory {
    /// An empty memory.
    pub const fn new() -> Self {
        Self {
            obs: [[0.0; MAX_DIM]; MEMORY],
            actions: [0; MEMORY],
            len: 0,
            next: 0,
        }
    }

    /// Observations remembered (at most [`MEMORY`]).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is remembered.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The actions taken at remembered observations within `radius` of
    /// `x`, as a bit mask (bit `k` = action `k`). Radius 0 means the same
    /// observation bit for bit (integer compares only, cheap on a
    /// soft-float core); a larger radius, Euclidean distance ≤ `radius`.
    pub fn taken_near(&self, x: &[f32], radius: f32) -> u32 {
        let r2 = radius * radius;
        let mut mask = 0u32;
        for (o, &a) in self.obs.iter().zip(&self.actions).take(self.len) {
            let near = if radius == 0.0 {
                o.iter().zip(x).all(|(p, q)| p.to_bits() == q.to_bits())
            } else {
                let mut d2 = 0.0f32;
                for (p, q) in o.iter().zip(x) {
                    let d = p - q;
                    d2 += d * d;
                }
                d2 <= r2
            };
            if near {
                mask |= 1u32 << (u32::from(a) & 31);
            }
        }
        mask
    }

    /// Remembers action `action` at `x` (the oldest entry goes when full;
    /// components beyond [`MAX_DIM`] are not kept).
    pub fn remember(&mut self, x: &[f32], action: usize) {
        let i = self.next;
        if let (Some(o), Some(a)) = (self.obs.get_mut(i), self.actions.get_mut(i)) {
            for (slot, &v) in o.iter_mut().zip(x) {
                *slot = v;
            }
            *a = u8::try_from(action).unwrap_or(u8::MAX);
        }
        self.next = if i + 1 >= MEMORY { 0 } else { i + 1 };
        self.len = (self.len + 1).min(MEMORY);
    }
}

/// Chooses an action for observation `x` as [`select`] does, with the
/// episode's `memory`: [`Policy::Guarded`] skips the actions taken at
/// remembered observations near `x` and remembers its choice; every other
/// policy is [`select`] exactly (the same draws, `memory` untouched).
pub fn decide<R: Rng + ?Sized>(
    policy: Policy,
    model: Option<&Model<'_>>,
    n_actions: usize,
    x: &[f32],
    rng: &mut R,
    memory: &mut Memory,
) -> Result<Decision, ObservationError> {
    let (Policy::Guarded { radius }, Some(model)) = (policy, model) else {
        return select(policy, model, n_actions, x, rng);
    };
    let values = model.decisions(x)?;
    let taken = memory.taken_near(x, radius);
    let all = values.as_slice();
    // The greedy rule over the actions not taken here (taken ones masked
    // to −∞), or over all of them if every one was taken.
    let mut free = [f32::NEG_INFINITY; MAX_ACTIONS];
    let mut any = false;
    for (k, (f, &v)) in free.iter_mut().zip(all).enumerate() {
        if taken & (1u32 << (k & 31)) == 0 {
            *f = v;
            any = true;
        }
    }
    let action = if any {
        argmax(free.get(..all.len()).unwrap_or(all))
    } else {
        argmax(all)
    };
    memory.remember(x, action);
    Ok(Decision {
        action,
        values,
        random: false,
    })
}

fn random_action<R: Rng + ?Sized>(rng: &mut R, n: usize) -> usize {
    below(rng, u32::try_from(n).unwrap_or(u32::MAX)) as usize
}

/// Index of the largest value, ties to the lowest index (0 for an empty slice).
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    let mut best_v = f32::NEG_INFINITY;
    for (k, &v) in values.iter().enumerate() {
        if v > best_v {
            best = k;
            best_v = v;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argmax_ties_go_to_lowest_index() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, -1.0]), 1);
        assert_eq!(argmax(&[-1.0, -1.0]), 0);
        assert_eq!(argmax(&[]), 0);
    }

    #[test]
    fn recommended_is_epsilon_greedy_one_tenth() {
        assert_eq!(
            Policy::epsilon_greedy(Policy::RECOMMENDED_EPSILON),
            Ok(Policy::RECOMMENDED)
        );
        assert_eq!(Policy::RECOMMENDED.name(), "epsilon-greedy");
        assert_eq!(Policy::RECOMMENDED_EPSILON, 0.1);
    }

    #[test]
    fn epsilon_is_checked() {
        assert!(Policy::epsilon_greedy(0.05).is_ok());
        assert!(Policy::epsilon_greedy(-0.1).is_err());
        assert!(Policy::epsilon_greedy(f32::NAN).is_err());
        assert!(Policy::paper(0.0).is_ok());
        assert!(Policy::paper(1.0).is_ok());
        assert!(Policy::paper(-0.1).is_err());
        assert!(Policy::paper(1.5).is_err());
        assert!(Policy::paper(f32::NAN).is_err());
    }
}
