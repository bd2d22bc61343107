//! The `svm-q` learning loop (`trainer learn`) and its replay on a
//! transition log with trial and part numbers (`trainer fit`).
//!
//! [`run`]: trials through svrl-core's control loop with
//! [`Policy::EpsilonGreedy`] on the f32 model that would ship (uniformly
//! random before a model exists), the [`QLearner`]'s step after every part
//! of a trial. [`fit`]: the same step for each part of a log, which gives
//! the same model bytes.

use rand::SeedableRng;
use svrl_core::control::{ControlLoop, NoClock};
use svrl_core::model::Model;
use svrl_core::world::World;
use svrl_core::{Policy, SvrlRng};

use super::learner::QLearner;
use super::log::LogRow;
use super::values::Outcome;
use crate::budget::Reservation;
use crate::learn::error::LearnError;
use crate::learn::params::ValidParams;
use crate::task::{TaskInfo, Transition};
use crate::trial_record::TrialRecord;

/// The result of an `svm-q` learning run.
#[derive(Debug, Clone)]
pub struct QRunOutput {
    /// One record per trial.
    pub records: Vec<TrialRecord>,
    /// The learner at the end.
    pub learner: QLearner,
}

impl QRunOutput {
    /// The final model bytes, if the data ever held a goal transition.
    pub fn model_bytes(&self) -> Option<&[u8]> {
        self.learner.model_bytes()
    }
}

/// Runs `params.trials` trials of `svm-q` learning with `params.seed`,
/// calling `on_trial` after each.
///
/// A trial still running after [`super::QParams::retrain_steps`] steps has what
/// it did so far collected and learned from (its *part* 0), and goes on
/// with the new model; and so on every `retrain_steps` steps: a loop the
/// model is caught in becomes data, and the next model leaves it, instead
/// of the trial running to its cap on a model it cannot change. The rest
/// of the trial is its last part.
pub fn run(
    params: &ValidParams,
    on_trial: impl FnMut(&TrialRecord),
) -> Result<QRunOutput, LearnError> {
    let mut world = params.world_spec().build()?;
    run_in(&mut world, params, on_trial)
}

/// [`run`] in the world `world` (a built-in one, or a simulator), whose
/// declared bounds give the mode its metric.
pub fn run_in<W: World>(
    world: &mut W,
    params: &ValidParams,
    mut on_trial: impl FnMut(&TrialRecord),
) -> Result<QRunOutput, LearnError> {
    let mut learner = QLearner::new(params.clone(), TaskInfo::of(&*world))?;
    let mut rng = SvrlRng::seed_from_u64(params.seed);
    let q = params.svm_q.clone();
    let mut records = Vec::with_capacity(params.trials as usize);
    let mut part: Vec<(Transition, Outcome)> = Vec::new();
    // What the collected data will hold, reserved against the memory
    // budget before each part is learned from.
    let per_transition = q.bytes_per_transition(learner.data().n_actions());
    let regressions = q.regression_bytes();
    let mut held = Reservation::new();
    // Without failed trials' data a part cannot be learned from before the
    // trial has reached the goal: one part per trial.
    let chunk = if q.collect_failures {
        q.retrain_steps
    } else {
        0
    };
    // Environment steps so far, against `params.max_steps`.
    let mut env_steps = 0u64;
    let budget = |steps: u64| params.max_steps == 0 || steps < params.max_steps;
    for trial in 1..=params.trials {
        let policy = Policy::epsilon_greedy(q.epsilon)?;
        let mut bytes = learner.model_bytes().map(<[u8]>::to_vec);
        let mut lp = ControlLoop::start(&mut *world, &mut rng, params.trial_cap)?;
        let (mut sweeps, mut ms) = (0, 0.0);
        let mut p = 0u32;
        loop {
            part.clear();
            {
                let model = bytes.as_deref().map(Model::from_bytes).transpose()?;
                while (chunk == 0 || part.len() < chunk as usize) && budget(env_steps) {
                    let Some(rec) = lp.tick(model.as_ref(), policy, &mut rng, &mut NoClock)? else {
                        break;
                    };
                    env_steps += 1;
                    let o = &rec.outcome;
                    part.push((
                        Transition {
                            s: crate::task::obs(rec.observation.as_ref()),
                            action: rec.decision.action,
                            s2: crate::task::obs(o.observation.as_ref()),
                            goal: o.goal,
                        },
                        Outcome {
                            reward: o.reward,
                            terminated: o.terminated || o.goal,
                        },
                    ));
                }
            }
            let done = lp.is_done() || !budget(env_steps);
            let offered: &[(Transition, Outcome)] =
                if q.collect_failures || (done && lp.summary().success) {
                    &part
                } else {
                    &[]
                };
            let n = (learner.data().len() + offered.len()) as u64;
            held.resize(
                n.saturating_mul(per_transition).saturating_add(regressions),
                || format!("the svm-q values of {n} transitions (trial {trial})"),
                |reach| {
                    Some(format!(
                        "about {} transitions fit (raise --memory, or learn fewer trials)",
                        reach.saturating_sub(regressions) / per_transition
                    ))
                },
            )?;
            if let Some(r) =
                learner.learn_from_trial(params.seed, trial, p, offered.iter().copied())?
            {
                sweeps += r.sweeps;
                ms += r.ms;
                bytes = learner.model_bytes().map(<[u8]>::to_vec);
            }
            if done {
                break;
            }
            p += 1;
        }
        let summary = lp.summary();
        let rec = TrialRecord {
            trial,
            steps: summary.steps,
            success: summary.success,
            transitions: learner.data().len(),
            support_vectors: learner.support_vectors().iter().sum(),
            stages: sweeps,
            retrain_ms: ms,
            total_reward: summary.total_reward,
        };
        on_trial(&rec);
        records.push(rec);
        if !budget(env_steps) {
            break;
        }
    }
    learner.finish(params.seed)?;
    Ok(QRunOutput { records, learner })
}

/// `trainer fit` for the mode: replays the loop on a transition log whose
/// rows carry their trial and part numbers (in order, see
/// [`super::log`]), one [`QLearner::learn_from_trial`] per part. On the log
/// of a `learn` run with the same parameters and seed this gives that
/// run's model bytes. Returns the learner and the number of retrainings
/// (with [`QLearner::finish`]'s).
pub fn fit(
    params: &ValidParams,
    task: TaskInfo,
    rows: &[LogRow],
) -> Result<(QLearner, usize), LearnError> {
    let mut learner = QLearner::new(params.clone(), task)?;
    let mut retrainings = 0;
    for chunk in rows.chunk_by(|a, b| (a.trial, a.part) == (b.trial, b.part)) {
        let (trial, part) = (chunk[0].trial, chunk[0].part);
        if learner
            .learn_from_trial(
                params.seed,
                trial,
                part,
                chunk.iter().map(|r| (r.transition, r.outcome)),
            )?
            .is_some()
        {
            retrainings += 1;
        }
    }
    if learner.finish(params.seed)?.is_some() {
        retrainings += 1;
    }
    Ok((learner, retrainings))
}
