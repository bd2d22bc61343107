//! The SPEC §4 evaluation protocol of a final policy (the experiment's,
//! `quantize`'s fidelity check): run it on fresh start states and report
//! success rate, mean steps and mean return.
//!
//! [`greedy_eval`] evaluates a model file exactly as a deployed controller
//! runs it: the bytes are loaded with [`Model::from_bytes`] and driven by
//! svrl-core's [`replay`] protocol with [`Policy::Greedy`], so the result is
//! the one `firmware-sim` and the firmware report for the same model, seed
//! and episode count. [`eval_policy`] runs the same protocol for any other
//! policy (the baselines' greedy policies).
//!
//! Protocol: one [`SvrlRng::seed_from_u64`]`(seed)` for the whole
//! evaluation; `episodes` consecutive episodes, each starting at a fresh
//! start state drawn from it (the world also draws from it when the robot
//! leaves the arena), each capped at the world's `trial_cap` steps; a capped
//! episode is a failure and counts with the cap's steps in the mean.
//!
//! [`policy_eval_recorded`] and [`eval_policy_recorded`] run the same
//! protocols and also return, on the navigation task, every episode's start
//! pose and steps ([`RecordedEpisode`]), as drawn in that very evaluation (a rule's
//! own random draws interleave with the start draws, so the starts of one
//! method's evaluation are not those of another's): what the optimality gap
//! of the experiment's exact planner is taken on.

use rand::{Rng, SeedableRng};
use svrl_core::control::{ActionHash, NoClock, ReplayReport, replay};
use svrl_core::world::{Bounds, ConfigError, Pose, StepOutcome, World, WorldError};
use svrl_core::{ControlError, Model, ModelError, Observation, Policy, SvrlRng};

use crate::task::Obs;
use crate::world::{AnyWorld, OpenError, SourceWorld, WorldSource};

/// One episode of an evaluation in the navigation task: its start pose
/// and how it went (what the optimality gap is taken on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordedEpisode {
    /// The pose the episode started at.
    pub start: Pose,
    /// Steps taken (the cap for a failure).
    pub steps: u32,
    /// The goal was reached.
    pub success: bool,
}

/// Outcome of a greedy evaluation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EvalReport {
    /// Episodes run.
    pub episodes: u32,
    /// Episodes that reached the goal.
    pub successes: u32,
    /// `successes / episodes` (0 for no episode).
    pub success_rate: f64,
    /// Mean steps per episode, failures counted with the cap (0 for no episode).
    pub mean_steps: f64,
    /// Mean steps over the successful episodes only (`None` if none succeeded).
    pub mean_steps_success: Option<f64>,
    /// Longest episode in steps.
    pub max_steps: u32,
    /// FNV-1a hash of every action taken ([`ActionHash`]), the number
    /// `firmware-sim` and the firmware print for the same model and seed.
    pub action_hash: u64,
    /// Mean return per episode (the sum of its rewards; in a goal-reaching
    /// task minus its steps).
    pub mean_return: f64,
}

impl EvalReport {
    /// A report from the replay totals, the steps of the successful
    /// episodes and the mean return.
    pub(crate) fn new(r: &ReplayReport, success_steps: u64, mean_return: f64) -> Self {
        let ratio = |a: f64, b: u32| if b == 0 { 0.0 } else { a / f64::from(b) };
        Self {
            episodes: r.episodes,
            successes: r.successes,
            success_rate: ratio(f64::from(r.successes), r.episodes),
            mean_steps: ratio(r.total_steps as f64, r.episodes),
            mean_steps_success: (r.successes > 0)
                .then(|| success_steps as f64 / f64::from(r.successes)),
            max_steps: r.max_steps,
            action_hash: r.action_hash,
            mean_return,
        }
    }
}

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The model bytes are not a valid model file.
    #[error("invalid model: {0}")]
    Model(#[from] ModelError),
    /// The world's parameters are invalid.
    #[error("invalid world parameters: {0}")]
    World(#[from] ConfigError),
    /// The control loop failed (e.g. the model does not fit the world).
    #[error("control loop failed: {0}")]
    Control(#[from] ControlError),
    /// The world rejected an action.
    #[error("world step failed: {0}")]
    Step(#[from] WorldError),
    /// The world could not be opened, or its simulator failed.
    #[error(transparent)]
    Open(#[from] OpenError),
}

impl EvalError {
    /// The error with a simulator's failure in full in place of the
    /// control loop's or the world's bare [`WorldError::External`] (a
    /// simulator keeps a failure only when it ends the run with one).
    fn with_simulator_failure(self, world: &mut SourceWorld) -> Self {
        world
            .take_error()
            .map_or(self, |e| Self::Open(OpenError::Simulator(e)))
    }
}

/// Runs the model in `model_bytes` greedily for `episodes` episodes in a
/// world of `source` (cap: its trial cap), drawing start states from
/// `SvrlRng::seed_from_u64(seed)`.
///
/// ```no_run
/// # use svrl_trainer::evaluate::protocol::{greedy_eval, EvalError};
/// # use svrl_trainer::world::WorldSpec;
/// let bytes = std::fs::read("model.bin").unwrap();
/// let nav = WorldSpec::Navigation(svrl_core::NavConfig::default()).into();
/// let report = greedy_eval(&bytes, &nav, 100, 7)?;
/// println!("{:.0} % in {:.1} steps", 100.0 * report.success_rate, report.mean_steps);
/// # Ok::<(), EvalError>(())
/// ```
pub fn greedy_eval(
    model_bytes: &[u8],
    source: &WorldSource,
    episodes: u32,
    seed: u64,
) -> Result<EvalReport, EvalError> {
    policy_eval(model_bytes, source, episodes, seed, Policy::Greedy)
}

/// [`greedy_eval`] with any svrl-core policy: its random draws come from
/// the evaluation's one generator, in the control loop's order, as on the
/// chip.
pub fn policy_eval(
    model_bytes: &[u8],
    source: &WorldSource,
    episodes: u32,
    seed: u64,
    policy: Policy,
) -> Result<EvalReport, EvalError> {
    policy_eval_recorded(model_bytes, source, episodes, seed, policy).map(|(r, _)| r)
}

/// [`policy_eval`], and on the navigation task every episode's start pose
/// and steps, in episode order (`None` for another world).
pub fn policy_eval_recorded(
    model_bytes: &[u8],
    source: &WorldSource,
    episodes: u32,
    seed: u64,
    policy: Policy,
) -> Result<(EvalReport, Option<Vec<RecordedEpisode>>), EvalError> {
    let model = Model::from_bytes(model_bytes)?;
    replay_recorded(Some(&model), source, episodes, seed, policy)
}

/// svrl-core's [`replay`] of `model` (uniformly random actions without
/// one), noting every episode's start and end.
fn replay_recorded(
    model: Option<&Model<'_>>,
    source: &WorldSource,
    episodes: u32,
    seed: u64,
    policy: Policy,
) -> Result<(EvalReport, Option<Vec<RecordedEpisode>>), EvalError> {
    let mut world = StartRecorder {
        world: source.open()?,
        starts: Vec::new(),
        total_reward: 0.0,
    };
    let cap = world.trial_cap();
    let mut rng = SvrlRng::seed_from_u64(seed);
    let mut success_steps = 0u64;
    let mut ends = vec![(0u32, false); episodes as usize];
    let report = replay(
        &mut world,
        model,
        policy,
        &mut rng,
        &mut NoClock,
        episodes,
        cap,
        |episode, rec, _| {
            if rec.outcome.goal {
                success_steps += u64::from(rec.step);
            }
            if let Some(end) = ends.get_mut(episode as usize) {
                *end = (rec.step, rec.outcome.goal);
            }
        },
    )
    .map_err(|e| EvalError::from(e).with_simulator_failure(&mut world.world))?;
    let mean_return = world.total_reward / f64::from(episodes.max(1));
    world.world.close()?;
    let recorded = (world.starts.len() == ends.len()).then(|| {
        world
            .starts
            .iter()
            .zip(&ends)
            .map(|(&start, &(steps, success))| RecordedEpisode {
                start,
                steps,
                success,
            })
            .collect()
    });
    Ok((
        EvalReport::new(&report, success_steps, mean_return),
        recorded,
    ))
}

/// A world that notes the pose of every start state drawn by
/// [`World::reset`] (navigation only; a re-drawn start after leaving the
/// arena is part of the same episode and is not noted).
struct StartRecorder {
    world: SourceWorld,
    starts: Vec<Pose>,
    /// The sum of every step's reward, in f64.
    total_reward: f64,
}

impl World for StartRecorder {
    type Obs = Observation;

    fn name(&self) -> &str {
        self.world.name()
    }

    fn obs_dim(&self) -> usize {
        self.world.obs_dim()
    }

    fn n_actions(&self) -> usize {
        self.world.n_actions()
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        self.world.observation_name(i)
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        self.world.action_name(k)
    }

    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        self.world.observation_bounds(i)
    }

    fn trial_cap(&self) -> u32 {
        self.world.trial_cap()
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Observation, WorldError> {
        let obs = self.world.reset(rng)?;
        if let Some(AnyWorld::Navigation(w)) = self.world.builtin() {
            self.starts.push(w.pose());
        }
        Ok(obs)
    }

    fn observe(&self) -> Observation {
        self.world.observe()
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        rng: &mut R,
    ) -> Result<StepOutcome<Observation>, WorldError> {
        let out = self.world.step(action, rng)?;
        self.total_reward += f64::from(out.reward);
        Ok(out)
    }

    fn is_goal(&self, obs: &Observation) -> bool {
        self.world.is_goal(obs)
    }
}

/// Runs `act` (observation and the evaluation's generator → action) under
/// the same protocol as [`greedy_eval`]; a deterministic policy should not
/// draw from the generator, so that start states match the model's
/// evaluation with the same seed.
pub fn eval_policy(
    source: &WorldSource,
    episodes: u32,
    seed: u64,
    act: impl FnMut(&Obs, &mut SvrlRng) -> usize,
) -> Result<EvalReport, EvalError> {
    eval_policy_recorded(source, episodes, seed, act).map(|(r, _)| r)
}

/// [`eval_policy`], and on the navigation task every episode's start pose
/// and steps, in episode order (`None` for another world).
pub fn eval_policy_recorded(
    source: &WorldSource,
    episodes: u32,
    seed: u64,
    mut act: impl FnMut(&Obs, &mut SvrlRng) -> usize,
) -> Result<(EvalReport, Option<Vec<RecordedEpisode>>), EvalError> {
    let mut world = source.open()?;
    let run = episodes_of(&mut world, episodes, seed, &mut act);
    let (report, success_steps, total_reward, recorded) =
        run.map_err(|e| EvalError::from(e).with_simulator_failure(&mut world))?;
    world.close()?;
    let mean_return = total_reward / f64::from(episodes.max(1));
    Ok((
        EvalReport::new(&report, success_steps, mean_return),
        recorded,
    ))
}

/// The episodes of [`eval_policy_recorded`]: the replay totals, the steps
/// of the successes, the sum of the rewards and the navigation episodes.
type Episodes = (ReplayReport, u64, f64, Option<Vec<RecordedEpisode>>);

fn episodes_of(
    world: &mut SourceWorld,
    episodes: u32,
    seed: u64,
    act: &mut impl FnMut(&Obs, &mut SvrlRng) -> usize,
) -> Result<Episodes, WorldError> {
    let navigation = |w: &SourceWorld| match w.builtin() {
        Some(AnyWorld::Navigation(w)) => Some(w.pose()),
        _ => None,
    };
    let mut recorded = navigation(world).map(|_| Vec::new());
    let cap = world.trial_cap();
    let mut rng = SvrlRng::seed_from_u64(seed);
    let mut hash = ActionHash::new();
    let mut report = ReplayReport::start(&hash);
    let mut success_steps = 0u64;
    let mut total_reward = 0.0f64;
    for _ in 0..episodes {
        let mut s = world.reset(&mut rng)?;
        let start = navigation(world);
        let mut steps = 0u32;
        let mut success = false;
        while steps < cap {
            let a = act(&s, &mut rng);
            hash.push(a);
            let out = world.step(a, &mut rng)?;
            steps += 1;
            total_reward += f64::from(out.reward);
            s = out.observation;
            if out.goal {
                success = true;
                break;
            }
            if out.terminated || out.truncated {
                break;
            }
        }
        report.add_episode(steps, success);
        if success {
            success_steps += u64::from(steps);
        }
        if let (Some(rec), Some(start)) = (recorded.as_mut(), start) {
            rec.push(RecordedEpisode {
                start,
                steps,
                success,
            });
        }
    }
    report.action_hash = hash.value();
    Ok((report, success_steps, total_reward, recorded))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::WorldSpec;
    use svrl_core::{NavConfig, NavWorld};

    #[test]
    fn bad_bytes_are_a_model_error() {
        let nav = WorldSpec::Navigation(NavConfig::default()).into();
        let e = greedy_eval(b"SVRL", &nav, 1, 0).unwrap_err();
        assert!(matches!(e, EvalError::Model(_)), "{e}");
    }

    #[test]
    fn eval_policy_counts_failures_at_the_cap() {
        let nav = NavConfig {
            trial_cap: 20,
            ..NavConfig::default()
        };
        // Always turning left never reaches the goal.
        let r = eval_policy(&WorldSpec::Navigation(nav).into(), 5, 1, |_, _| 2).unwrap();
        assert_eq!((r.episodes, r.successes, r.max_steps), (5, 0, 20));
        assert_eq!(r.mean_steps, 20.0);
        assert_eq!(r.success_rate, 0.0);
        assert_eq!(r.mean_steps_success, None);
    }

    #[test]
    fn eval_policy_hashes_like_replay_without_a_model() {
        // With no model the control loop acts uniformly at random from the
        // generator, exactly as `below(rng, 4)` does: both protocols must
        // then agree action for action.
        let nav = NavConfig {
            trial_cap: 200,
            ..NavConfig::default()
        };
        let mut world = NavWorld::new(nav).unwrap();
        let mut rng = SvrlRng::seed_from_u64(9);
        let r = replay(
            &mut world,
            None,
            Policy::Greedy,
            &mut rng,
            &mut NoClock,
            10,
            nav.trial_cap,
            |_, _, _| (),
        )
        .unwrap();
        let mine = eval_policy(&WorldSpec::Navigation(nav).into(), 10, 9, |_, rng| {
            svrl_core::rng::below(rng, 4) as usize
        })
        .unwrap();
        assert_eq!(mine.action_hash, r.action_hash);
        assert_eq!(mine.successes, r.successes);
        assert_eq!(mine.max_steps, r.max_steps);
    }

    #[test]
    fn both_protocols_record_the_same_starts_and_ends() {
        let nav = NavConfig {
            trial_cap: 200,
            ..NavConfig::default()
        };
        let spec = WorldSpec::Navigation(nav).into();
        let (r, theirs) = replay_recorded(None, &spec, 10, 9, Policy::Greedy).unwrap();
        let (_, mine) = eval_policy_recorded(&spec, 10, 9, |_, rng| {
            svrl_core::rng::below(rng, 4) as usize
        })
        .unwrap();
        let (theirs, mine) = (theirs.unwrap(), mine.unwrap());
        assert_eq!(theirs, mine);
        assert_eq!(theirs.len(), 10);
        let total: u64 = theirs.iter().map(|e| u64::from(e.steps)).sum();
        assert_eq!(total as f64 / 10.0, r.mean_steps);
        // The first start is the generator's first draw.
        let mut w = NavWorld::new(nav).unwrap();
        w.reset(&mut SvrlRng::seed_from_u64(9)).unwrap();
        assert_eq!(theirs[0].start, w.pose());
    }
}
