//! The fixed-step control loop `observe → decide → act`, shared by the
//! trainer (while learning), `firmware-sim` and the firmware, so that all of
//! them run the same code.
//!
//! [`ControlLoop`] advances one tick at a time (what a timer interrupt on the
//! chip would call); [`run_episode`] drives it to the end of an episode.
//! Each tick yields a [`StepRecord`] with the transition and the decision, and
//! the time the decision took on the caller's [`Clock`].
//! [`ActionHash`] fingerprints an action sequence (64-bit FNV-1a) so host and
//! chip runs can be compared with one number.

use core::fmt;

use rand::Rng;

use crate::kernel::ObservationError;
use crate::model::Model;
use crate::policy::{self, Decision, Memory, Policy};
use crate::world::{World, WorldError};

/// A monotonic tick counter the loop uses to time decisions.
pub trait Clock {
    /// The current count (any unit; only differences are used).
    fn now(&mut self) -> u64;
}

/// A clock that always reads 0 (no timing).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoClock;

impl Clock for NoClock {
    fn now(&mut self) -> u64 {
        0
    }
}

/// Why the control loop stopped with an error.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ControlError {
    /// The observation could not be fed to the model.
    Observation(ObservationError),
    /// The world rejected the action.
    World(WorldError),
    /// The model was trained on another world (its recorded world name is
    /// not this world's).
    WrongWorld,
    /// The model's dimension or action count does not match the world's.
    ModelMismatch {
        /// Model observation dimension.
        model_dim: usize,
        /// World observation dimension.
        world_dim: usize,
        /// Model action count.
        model_actions: usize,
        /// World action count.
        world_actions: usize,
    },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Observation(e) => e.fmt(f),
            Self::World(e) => e.fmt(f),
            Self::WrongWorld => f.write_str("the model was trained on another world"),
            Self::ModelMismatch {
                model_dim,
                world_dim,
                model_actions,
                world_actions,
            } => write!(
                f,
                "model does not fit the world: model has dimension {model_dim} and {model_actions} actions, the world {world_dim} and {world_actions}"
            ),
        }
    }
}

impl core::error::Error for ControlError {}

impl From<ObservationError> for ControlError {
    fn from(e: ObservationError) -> Self {
        Self::Observation(e)
    }
}

impl From<WorldError> for ControlError {
    fn from(e: WorldError) -> Self {
        Self::World(e)
    }
}

/// Checks that `model` fits `world`: trained on a world of the same name,
/// with the same observation dimension and action count.
pub fn check_model<W: World>(world: &W, model: &Model<'_>) -> Result<(), ControlError> {
    if model.world() != world.name() {
        return Err(ControlError::WrongWorld);
    }
    if model.dim() != world.obs_dim() || model.n_actions() != world.n_actions() {
        return Err(ControlError::ModelMismatch {
            model_dim: model.dim(),
            world_dim: world.obs_dim(),
            model_actions: model.n_actions(),
            world_actions: world.n_actions(),
        });
    }
    Ok(())
}

/// One tick: the transition `(s, a, s')` and how `a` was chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord<O> {
    /// Step number within the episode, from 1.
    pub step: u32,
    /// Observation before the action (s).
    pub observation: O,
    /// The decision.
    pub decision: Decision,
    /// What happened (s', goal, collision, reset).
    pub outcome: crate::world::StepOutcome<O>,
    /// Clock ticks the decision took.
    pub decision_ticks: u64,
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSummary {
    /// Steps taken (the cap if the episode ran to it).
    pub steps: u32,
    /// The goal was reached.
    pub success: bool,
    /// The episode ended in a terminal state (the goal, or a failure).
    pub terminated: bool,
    /// The world cut the episode without a terminal state (its own time
    /// limit; the loop's cap is not counted here).
    pub truncated: bool,
    /// The return: the sum of the step rewards, in f32 in step order.
    pub total_reward: f32,
    /// Times the robot left the arena and was put back at a start.
    pub resets: u32,
    /// Moves blocked by the obstacle.
    pub collisions: u32,
}

/// A fixed-step controller over world `W`.
///
/// [`ControlLoop::tick`] is one control period (what a timer interrupt would
/// run): observe, decide, act.
///
/// ```
/// use rand::SeedableRng;
/// use svrl_core::control::{ControlLoop, NoClock};
/// use svrl_core::{Model, NavConfig, NavWorld, Policy, SvrlRng};
///
/// static MODEL: &[u8] =
///     include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/nav-model.bin"));
/// let model = Model::from_bytes(MODEL)?;
/// let mut world = NavWorld::new(NavConfig::default())?;
/// let mut rng = SvrlRng::seed_from_u64(1);
/// let policy = Policy::paper(0.3)?;
///
/// let mut lp = ControlLoop::start(&mut world, &mut rng, 3000)?;
/// while let Some(rec) = lp.tick(Some(&model), policy, &mut rng, &mut NoClock)? {
///     assert!(rec.decision.action < 4);
/// }
/// let summary = lp.summary();
/// assert!(summary.success || summary.steps == 3000);
/// # Ok::<(), Box<dyn core::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct ControlLoop<'w, W: World> {
    world: &'w mut W,
    obs: W::Obs,
    cap: u32,
    summary: EpisodeSummary,
    done: bool,
    /// The episode's observations and actions, for [`Policy::Guarded`].
    memory: Memory,
}

impl<'w, W: World> ControlLoop<'w, W> {
    /// Starts an episode: resets the world (drawing a start state from `rng`).
    /// The episode ends in a terminal state (the goal or a failure), when
    /// the world truncates it, or after `cap` steps.
    pub fn start<R: Rng + ?Sized>(
        world: &'w mut W,
        rng: &mut R,
        cap: u32,
    ) -> Result<Self, ControlError> {
        let obs = world.reset(rng)?;
        Ok(Self {
            world,
            obs,
            cap,
            summary: EpisodeSummary {
                steps: 0,
                success: false,
                terminated: false,
                truncated: false,
                total_reward: 0.0,
                resets: 0,
                collisions: 0,
            },
            done: cap == 0,
            memory: Memory::new(),
        })
    }

    /// The current observation.
    pub fn observation(&self) -> &W::Obs {
        &self.obs
    }

    /// The world (e.g. to read the robot's pose for a trace).
    pub fn world(&self) -> &W {
        self.world
    }

    /// The episode so far.
    pub fn summary(&self) -> EpisodeSummary {
        self.summary
    }

    /// Whether the episode has ended.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// One tick: observe, decide, act. `Ok(None)` once the episode is over.
    pub fn tick<R: Rng + ?Sized, C: Clock + ?Sized>(
        &mut self,
        model: Option<&Model<'_>>,
        policy: Policy,
        rng: &mut R,
        clock: &mut C,
    ) -> Result<Option<StepRecord<W::Obs>>, ControlError> {
        if self.done {
            return Ok(None);
        }
        if let Some(m) = model {
            check_model(&*self.world, m)?;
        }
        let s = self.obs;
        let t0 = clock.now();
        let decision = policy::decide(
            policy,
            model,
            self.world.n_actions(),
            s.as_ref(),
            rng,
            &mut self.memory,
        )?;
        let decision_ticks = clock.now().wrapping_sub(t0);
        let outcome = self.world.step(decision.action, rng)?;
        self.obs = outcome.observation;
        self.summary.steps += 1;
        self.summary.resets += u32::from(outcome.reset);
        self.summary.collisions += u32::from(outcome.collided);
        self.summary.total_reward += outcome.reward;
        if outcome.goal {
            self.summary.success = true;
        }
        if outcome.goal || outcome.terminated {
            self.summary.terminated = true;
            self.done = true;
        } else if outcome.truncated {
            self.summary.truncated = true;
            self.done = true;
        } else if self.summary.steps >= self.cap {
            self.done = true;
        }
        Ok(Some(StepRecord {
            step: self.summary.steps,
            observation: s,
            decision,
            outcome,
            decision_ticks,
        }))
    }
}

/// Runs one episode to its end, calling `on_step` after every tick.
///
/// ```
/// use rand::SeedableRng;
/// use svrl_core::control::{self, NoClock};
/// use svrl_core::{Model, NavConfig, NavWorld, Policy, SvrlRng};
///
/// static MODEL: &[u8] =
///     include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/nav-model.bin"));
/// let model = Model::from_bytes(MODEL)?;
/// let mut world = NavWorld::new(NavConfig::default())?;
/// let mut rng = SvrlRng::seed_from_u64(1);
/// let mut actions = 0;
/// let summary = control::run_episode(
///     &mut world,
///     Some(&model),
///     Policy::paper(0.3)?,
///     &mut rng,
///     &mut NoClock,
///     3000,
///     |_rec, _world| actions += 1,
/// )?;
/// assert_eq!(summary.steps, actions);
/// # Ok::<(), Box<dyn core::error::Error>>(())
/// ```
pub fn run_episode<W, R, C, F>(
    world: &mut W,
    model: Option<&Model<'_>>,
    policy: Policy,
    rng: &mut R,
    clock: &mut C,
    cap: u32,
    mut on_step: F,
) -> Result<EpisodeSummary, ControlError>
where
    W: World,
    R: Rng + ?Sized,
    C: Clock + ?Sized,
    F: FnMut(&StepRecord<W::Obs>, &W),
{
    let mut lp = ControlLoop::start(world, rng, cap)?;
    while let Some(rec) = lp.tick(model, policy, rng, clock)? {
        on_step(&rec, lp.world());
    }
    Ok(lp.summary())
}

/// Totals of [`replay`]: what firmware and `firmware-sim` both report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplayReport {
    /// Episodes run.
    pub episodes: u32,
    /// Episodes that reached the goal.
    pub successes: u32,
    /// Steps over all episodes.
    pub total_steps: u64,
    /// Longest episode in steps.
    pub max_steps: u32,
    /// [`ActionHash`] of every action of every episode, in order.
    pub action_hash: u64,
}

impl ReplayReport {
    /// The totals of no episode, with `hash`'s value (the hash the
    /// episodes' actions will be pushed into).
    pub fn start(hash: &ActionHash) -> Self {
        ReplayReport {
            episodes: 0,
            successes: 0,
            total_steps: 0,
            max_steps: 0,
            action_hash: hash.value(),
        }
    }

    /// Counts one episode of `steps` steps that reached the goal or not.
    pub fn add_episode(&mut self, steps: u32, success: bool) {
        self.episodes += 1;
        self.successes += u32::from(success);
        self.total_steps += u64::from(steps);
        self.max_steps = self.max_steps.max(steps);
    }

    /// This replay's report line with `policy` ([`ReportLine`]).
    pub fn line(&self, policy: Policy) -> ReportLine<'_> {
        ReportLine {
            policy,
            report: self,
        }
    }
}

/// The one-line report of a replay that the firmware prints and the host
/// must reproduce byte for byte (CI compares them):
/// `policy=… episodes=… successes=… total_steps=… max_steps=… action_hash=…`,
/// integers only, the hash as 16 lowercase hex digits. Its `Display`
/// allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReportLine<'a> {
    policy: Policy,
    report: &'a ReplayReport,
}

impl fmt::Display for ReportLine<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = self.report;
        write!(
            f,
            "policy={} episodes={} successes={} total_steps={} max_steps={} action_hash={:016x}",
            self.policy.name(),
            r.episodes,
            r.successes,
            r.total_steps,
            r.max_steps,
            r.action_hash
        )
    }
}

/// Runs `episodes` consecutive episodes from one generator (the world draws
/// each start state from it, the policy its random choices), hashing every
/// action. This is the replay protocol shared by firmware and `firmware-sim`:
/// the same model, seed and episode count give the same report everywhere.
///
/// ```
/// use rand::SeedableRng;
/// use svrl_core::control::{self, NoClock};
/// use svrl_core::{Model, NavConfig, NavWorld, Policy, SvrlRng};
///
/// static MODEL: &[u8] =
///     include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/nav-model.bin"));
/// let model = Model::from_bytes(MODEL)?;
/// let run = || {
///     let mut world = NavWorld::new(NavConfig::default())?;
///     let mut rng = SvrlRng::seed_from_u64(1);
///     let policy = Policy::paper(0.3)?;
///     let (episodes, cap) = (3, 3000);
///     let report = control::replay(
///         &mut world,
///         Some(&model),
///         policy,
///         &mut rng,
///         &mut NoClock,
///         episodes,
///         cap,
///         |_episode, _rec, _world| {},
///     )?;
///     Ok::<_, Box<dyn core::error::Error>>(report)
/// };
/// let report = run()?;
/// assert_eq!(report.episodes, 3);
/// // What `firmware-sim replay --model nav-model.bin --policy paper --episodes 3`
/// // prints as `action_hash`, and a chip running the same replay prints too.
/// assert_eq!(report, run()?);
/// println!("action_hash={:016x}", report.action_hash);
/// # Ok::<(), Box<dyn core::error::Error>>(())
/// ```
#[allow(clippy::too_many_arguments)]
pub fn replay<W, R, C, F>(
    world: &mut W,
    model: Option<&Model<'_>>,
    policy: Policy,
    rng: &mut R,
    clock: &mut C,
    episodes: u32,
    cap: u32,
    mut on_step: F,
) -> Result<ReplayReport, ControlError>
where
    W: World,
    R: Rng + ?Sized,
    C: Clock + ?Sized,
    F: FnMut(u32, &StepRecord<W::Obs>, &W),
{
    let mut hash = ActionHash::new();
    let mut report = ReplayReport::start(&hash);
    for episode in 0..episodes {
        let summary = run_episode(world, model, policy, rng, clock, cap, |rec, w| {
            hash.push(rec.decision.action);
            on_step(episode, rec, w);
        })?;
        report.add_episode(summary.steps, summary.success);
    }
    report.action_hash = hash.value();
    Ok(report)
}

/// 64-bit FNV-1a over a sequence of action indices (one byte each), the
/// fingerprint that firmware and `firmware-sim` both report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActionHash(u64);

impl ActionHash {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The hash of the empty sequence.
    pub const fn new() -> Self {
        Self(Self::OFFSET)
    }

    /// Appends one action.
    pub fn push(&mut self, action: usize) {
        self.0 ^= (action as u64) & 0xff;
        self.0 = self.0.wrapping_mul(Self::PRIME);
    }

    /// The hash value.
    pub fn value(&self) -> u64 {
        self.0
    }
}

impl Default for ActionHash {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_reference_vectors() {
        // FNV-1a 64 of "" and "a" (0x61), from the FNV reference.
        assert_eq!(ActionHash::new().value(), 0xcbf2_9ce4_8422_2325);
        let mut h = ActionHash::new();
        h.push(0x61);
        assert_eq!(h.value(), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn the_report_line_is_the_firmware_format() {
        extern crate std;
        use std::string::ToString;
        let r = ReplayReport {
            episodes: 20,
            successes: 9,
            total_steps: 33244,
            max_steps: 3000,
            action_hash: 0x0076_b50b_1bda_0437,
        };
        assert_eq!(
            r.line(Policy::Greedy).to_string(),
            "policy=greedy episodes=20 successes=9 total_steps=33244 max_steps=3000 \
             action_hash=0076b50b1bda0437"
        );
        let paper = r.line(Policy::Paper { epsilon: 0.3 }).to_string();
        assert!(paper.starts_with("policy=paper episodes=20 "), "{paper}");
    }
}
