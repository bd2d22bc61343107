//! Mountain Car (Moore 1990; Sutton & Barto, *Reinforcement Learning*, 2nd
//! ed., §10.1), in f32 with `libm`: an underpowered car in a valley must
//! rock back and forth to reach the flag on the right hill.
//!
//! The observation is `(position, velocity)`; the three actions push left,
//! do nothing, push right. One step, in the order of Gymnasium's
//! `MountainCarEnv.step` (`classic_control/mountain_car.py`):
//!
//! ```text
//! v ← clip(v + 0.001·(a − 1) − 0.0025·cos(3x), −0.07, 0.07)
//! x ← clip(x + v, −1.2, 0.5)
//! v ← 0 if x = −1.2 and v < 0          (the car stops at the left wall)
//! goal: x ≥ 0.5 and v ≥ 0
//! ```
//!
//! A start is `x ~ U[−0.6, −0.4)`, `v = 0`. The reward is Gymnasium's: −1
//! per step, the episode terminated at the goal; the car never leaves the
//! state box, so a step never resets the world.

use rand::Rng;

use crate::rng::uniform_f32;
use crate::world::{Bounds, STEP_REWARD, StepOutcome, World, WorldError};

/// The world's name in model files.
pub const MOUNTAIN_CAR: &str = "mountain-car";

/// Leftmost position.
pub const MIN_POSITION: f32 = -1.2;
/// Rightmost position.
pub const MAX_POSITION: f32 = 0.5;
/// Speed limit (both directions).
pub const MAX_SPEED: f32 = 0.07;
/// Position of the flag: a state at or past it (moving right) is the goal.
pub const GOAL_POSITION: f32 = 0.5;
/// Force of a push.
pub const FORCE: f32 = 0.001;
/// Gravity's coefficient.
pub const GRAVITY: f32 = 0.0025;

/// The mountain car.
#[derive(Debug, Clone)]
pub struct MountainCar {
    position: f32,
    velocity: f32,
    trial_cap: u32,
}

impl MountainCar {
    /// Short names of the observation's components, in order.
    pub const OBSERVATION_NAMES: [&'static str; 2] = ["position", "velocity"];
    /// Names of the actions, in index order.
    pub const ACTION_NAMES: [&'static str; 3] = ["left", "none", "right"];
    /// Observation dimension.
    pub const OBS_DIM: usize = 2;
    /// Number of actions.
    pub const N_ACTIONS: usize = 3;
    /// The default trial cap in steps.
    pub const DEFAULT_TRIAL_CAP: u32 = 10_000;

    /// A car at rest at the bottom of the valley (call [`World::reset`]
    /// before an episode); trials end after `trial_cap` steps.
    pub fn new(trial_cap: u32) -> Self {
        Self {
            position: -0.5,
            velocity: 0.0,
            trial_cap,
        }
    }

    /// Places the car at an exact state (tests, plots).
    pub fn set_state(&mut self, position: f32, velocity: f32) {
        self.position = position;
        self.velocity = velocity;
    }
}

impl Default for MountainCar {
    fn default() -> Self {
        Self::new(Self::DEFAULT_TRIAL_CAP)
    }
}

impl World for MountainCar {
    type Obs = [f32; 2];

    fn name(&self) -> &str {
        MOUNTAIN_CAR
    }

    fn obs_dim(&self) -> usize {
        Self::OBS_DIM
    }

    fn n_actions(&self) -> usize {
        Self::N_ACTIONS
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        Self::OBSERVATION_NAMES.get(i).copied()
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        Self::ACTION_NAMES.get(k).copied()
    }

    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        let (low, high) = match i {
            0 => (MIN_POSITION, MAX_POSITION),
            1 => (-MAX_SPEED, MAX_SPEED),
            _ => return None,
        };
        Some(Bounds {
            low,
            high,
            periodic: false,
        })
    }

    fn trial_cap(&self) -> u32 {
        self.trial_cap
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<[f32; 2], WorldError> {
        self.position = uniform_f32(rng, -0.6, -0.4);
        self.velocity = 0.0;
        Ok(self.observe())
    }

    fn observe(&self) -> [f32; 2] {
        [self.position, self.velocity]
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        _rng: &mut R,
    ) -> Result<StepOutcome<[f32; 2]>, WorldError> {
        if action >= Self::N_ACTIONS {
            return Err(WorldError::InvalidAction {
                action,
                n_actions: Self::N_ACTIONS,
            });
        }
        let push = action as f32 - 1.0;
        let v = self.velocity + push * FORCE + libm::cosf(3.0 * self.position) * (-GRAVITY);
        let v = v.clamp(-MAX_SPEED, MAX_SPEED);
        let x = (self.position + v).clamp(MIN_POSITION, MAX_POSITION);
        let v = if x == MIN_POSITION && v < 0.0 { 0.0 } else { v };
        self.position = x;
        self.velocity = v;
        let observation = self.observe();
        let goal = self.is_goal(&observation);
        Ok(StepOutcome {
            observation,
            reward: STEP_REWARD,
            terminated: goal,
            truncated: false,
            goal,
            collided: false,
            reset: false,
        })
    }

    fn is_goal(&self, obs: &[f32; 2]) -> bool {
        obs[0] >= GOAL_POSITION && obs[1] >= 0.0
    }
}
