//! The learning loop of SPEC §2 (`trainer learn`) and its replay on a
//! transition log (`trainer fit`).
//!
//! [`run`]: trials through svrl-core's control loop and policy on the f32
//! model that would ship (so what was learned is exactly what deploys),
//! and after each successful trial the [`Learner`]'s step: its last `L`
//! transitions collected (resets left out), then a retraining. [`fit`]:
//! the same step for each trial of a log.

use rand::SeedableRng;
use svrl_core::control::{NoClock, run_episode};
use svrl_core::model::Model;
use svrl_core::world::World;
use svrl_core::{Policy, SvrlRng};

use super::learner::Learner;
use crate::learn::error::LearnError;
use crate::learn::params::ValidParams;
use crate::task::{TaskInfo, Transition, obs};
use crate::trial_record::TrialRecord;

/// The result of a learning run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// One record per trial.
    pub records: Vec<TrialRecord>,
    /// The learner at the end (data, model).
    pub learner: Learner,
}

impl RunOutput {
    /// The final model bytes, if any trial reached the goal.
    pub fn model_bytes(&self) -> Option<&[u8]> {
        self.learner.model_bytes()
    }
}

/// Runs `params.trials` trials of learning from scratch with `params.seed`
/// in the world of `params` ([`ValidParams::world_spec`]), calling
/// `on_trial` after each.
pub fn run(
    params: &ValidParams,
    on_trial: impl FnMut(&TrialRecord),
) -> Result<RunOutput, LearnError> {
    let mut world = params.world_spec().build()?;
    run_in(&mut world, params, on_trial)
}

/// [`run`] in `world` (any [`World`]; the trial cap is `params.trial_cap`):
/// the dimension, actions and names of the model come from the world.
pub fn run_in<W: World>(
    world: &mut W,
    params: &ValidParams,
    mut on_trial: impl FnMut(&TrialRecord),
) -> Result<RunOutput, LearnError> {
    let mut learner = Learner::new(params.clone(), TaskInfo::of(&*world))?;
    let mut rng = SvrlRng::seed_from_u64(params.seed);
    let policy = Policy::paper(params.epsilon)?;
    let mut records = Vec::with_capacity(params.trials as usize);
    let mut trial_steps: Vec<(Transition, bool)> = Vec::new();
    for trial in 1..=params.trials {
        trial_steps.clear();
        // The model borrows the learner's bytes only for this trial.
        let summary = {
            let model = learner.model_bytes().map(Model::from_bytes).transpose()?;
            run_episode(
                &mut *world,
                model.as_ref(),
                policy,
                &mut rng,
                &mut NoClock,
                params.trial_cap,
                |rec, _| {
                    trial_steps.push((
                        Transition {
                            s: obs(rec.observation.as_ref()),
                            action: rec.decision.action,
                            s2: obs(rec.outcome.observation.as_ref()),
                            goal: rec.outcome.goal,
                        },
                        rec.outcome.reset,
                    ));
                },
            )?
        };
        let mut stages = 0;
        let mut retrain_ms = 0.0;
        if summary.success {
            let start = trial_steps.len().saturating_sub(params.l);
            let tail = trial_steps[start..]
                .iter()
                .filter(|(_, reset)| !reset)
                .map(|(t, _)| *t);
            if let Some(r) = learner.learn_from_success(params.seed, trial, tail)? {
                stages = r.stages;
                retrain_ms = r.ms;
            }
        }
        let rec = TrialRecord {
            trial,
            steps: summary.steps,
            success: summary.success,
            transitions: learner.data().len(),
            support_vectors: learner.gens().iter().map(|g| g.n_sv()).sum(),
            stages,
            retrain_ms,
            total_reward: summary.total_reward,
        };
        let total: u64 = records
            .iter()
            .map(|r: &TrialRecord| u64::from(r.steps))
            .sum();
        let out_of_budget =
            params.max_steps > 0 && total + u64::from(rec.steps) >= params.max_steps;
        on_trial(&rec);
        records.push(rec);
        if out_of_budget {
            break;
        }
    }
    Ok(RunOutput { records, learner })
}

/// `trainer fit`: replays the learning loop on a transition log (see the
/// [`Learner`] doc). The log is split into trials at its goal rows (a
/// trial ends with its goal row; rows after the last one form a last,
/// unfinished piece), and each goes through the loop's step after a
/// success, [`Learner::learn_from_success`]: the collection rule in order,
/// then a retraining if anything was collected, extending the warm-start
/// chain if the goal row was kept. If the log holds no transition there is
/// nothing to train and [`Learner::model_bytes`] stays `None`. Returns the
/// learner and the number of retrainings. `task` names the world,
/// observations and actions of the log (its dimension and action count).
pub fn fit(
    params: &ValidParams,
    task: TaskInfo,
    transitions: &[Transition],
) -> Result<(Learner, usize), LearnError> {
    let mut learner = Learner::new(params.clone(), task)?;
    let mut retrainings = 0;
    for trial in transitions.split_inclusive(|t| t.goal) {
        if learner
            .learn_from_success(params.seed, 0, trial.iter().copied())?
            .is_some()
        {
            retrainings += 1;
        }
    }
    Ok((learner, retrainings))
}
