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
//!
//! Random draws happen in a fixed order (first the ε draw, then the choice),
//! from the caller's generator, so host and chip make the same choices.

use core::fmt;

use rand::Rng;

use crate::MAX_ACTIONS;
use crate::kernel::{self, ObservationError};
use crate::model::{DecisionValues, Model};
use crate::rng::{below, unit_f32};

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
}

impl fmt::Display for PolicyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadEpsilon { epsilon } => {
                write!(f, "epsilon must be within [0, 1], got {epsilon}")
            }
        }
    }
}

impl core::error::Error for PolicyError {}

impl Policy {
    /// The paper's exploration probability ε (§5.2): the default of the
    /// learning loop and of a deployed `paper` policy.
    pub const PAPER_EPSILON: f32 = 0.3;

    /// The policy's name in reports and on the command line: `greedy`,
    /// `paper` or `epsilon-greedy`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Greedy => "greedy",
            Self::Paper { .. } => "paper",
            Self::EpsilonGreedy { .. } => "epsilon-greedy",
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
        Policy::Greedy => Ok(Decision {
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
