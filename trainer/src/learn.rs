//! The learning loop of SPEC §2: trials through svrl-core's control loop and
//! policy on the f32 model that would ship, collection after each success,
//! retraining (value estimation + generalization) from all data so far.
//!
//! [`Learner`] holds the data, the grown kernel caches and the solutions
//! of the last retraining that starts the next ones ([`WarmStart`]); [`run`]
//! is `trainer learn`, [`fit`] is `trainer fit`.
//!
//! Each retraining is warm-started from an earlier one, which changes its
//! SVM solutions within the solver's tolerance but not bit for bit, so the
//! chain of warm starts is part of what a model is. It is fixed so that
//! the transition log alone determines it: the retraining after a trial
//! whose goal transition was collected (a goal row of the log) starts the
//! next ones ([`Chain::Extend`]); the retraining after a successful trial
//! whose goal transition was dropped as a duplicate uses the chain without
//! extending it ([`Chain::Leave`]); a successful trial that collects
//! nothing leaves the data, and so the model, as it was. `fit` replays the
//! loop on the log, trial by trial (split at its goal rows), so `fit` on the
//! log of a `learn` run writes the same model bits.

use std::time::Instant;

use rand::SeedableRng;
use svrl_core::control::{NoClock, run_episode};
use svrl_core::model::{Model, ModelError, TrainParams};
use svrl_core::world::{NavWorld, World};
use svrl_core::{Policy, SvrlRng};

use crate::data::{Dataset, Transition};
use crate::generalize::{self, GenSvm};
use crate::kernels::KernelCache;
use crate::params::ValidParams;
use crate::record::TrialRecord;
use crate::svm::{SvmError, SvmParams};
use crate::value::{self, WarmStart};

/// Why learning stopped with an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError {
    /// An SVM training failed.
    #[error("SVM training failed: {0}")]
    Svm(#[from] SvmError),
    /// The trained model could not be encoded.
    #[error("model encoding failed: {0}")]
    Model(#[from] ModelError),
    /// The world's parameters are invalid.
    #[error("invalid world parameters: {0}")]
    World(#[from] svrl_core::world::ConfigError),
    /// The exploration probability is invalid.
    #[error("invalid policy: {0}")]
    Policy(#[from] svrl_core::PolicyError),
    /// The control loop failed.
    #[error("control loop failed: {0}")]
    Control(#[from] svrl_core::ControlError),
}

/// What one retraining produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Retrain {
    /// Value stages trained.
    pub stages: usize,
    /// SVM fits in value estimation.
    pub value_fits: usize,
    /// SMO iterations in value estimation.
    pub value_iterations: usize,
    /// Support vectors per action of the deployed `g_k`.
    pub support_vectors: Vec<usize>,
    /// Wall time in milliseconds.
    pub ms: f64,
    /// Of which: growing the kernel caches.
    pub kernel_ms: f64,
    /// Of which: value estimation.
    pub value_ms: f64,
    /// Of which: generalization.
    pub gen_ms: f64,
}

/// Whether a retraining's solutions become the warm start of the later
/// ones (see the [module](self) doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chain {
    /// They do: the retraining after a trial whose goal transition was
    /// collected, or at a goal row of a log.
    Extend,
    /// They do not: the retraining is warm-started from the chain and
    /// leaves it as it was.
    Leave,
}

/// Data, kernel caches and the current model of one learning run.
#[derive(Debug, Clone)]
pub struct Learner {
    params: ValidParams,
    data: Dataset,
    cache: KernelCache,
    gens: Vec<GenSvm>,
    model: Option<Vec<u8>>,
    warm: WarmStart,
}

impl Learner {
    /// An empty learner.
    pub fn new(params: ValidParams) -> Result<Self, LearnError> {
        let n = NavWorld::N_ACTIONS;
        let cache = KernelCache::new(
            n,
            ValidParams::gamma(params.sigma_value),
            ValidParams::gamma(params.sigma_gen),
        )?;
        Ok(Self {
            params,
            data: Dataset::new(n),
            cache,
            gens: Vec::new(),
            model: None,
            warm: WarmStart::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ValidParams {
        &self.params
    }

    /// The collected data.
    pub fn data(&self) -> &Dataset {
        &self.data
    }

    /// The current model file bytes (`None` before the first retraining).
    pub fn model_bytes(&self) -> Option<&[u8]> {
        self.model.as_deref()
    }

    /// The solutions that warm-start the next retraining (those of the
    /// last [`Chain::Extend`] retraining; empty before it).
    pub fn warm_start(&self) -> &WarmStart {
        &self.warm
    }

    /// The current `g_k` in f64.
    pub fn gens(&self) -> &[GenSvm] {
        &self.gens
    }

    /// Offers transitions to the data set (collection rule); returns how many
    /// were added.
    pub fn collect(&mut self, transitions: impl IntoIterator<Item = Transition>) -> usize {
        let d_th = self.params.d_th;
        transitions
            .into_iter()
            .filter(|t| self.data.offer(*t, d_th))
            .count()
    }

    /// The learning loop's step after a trial that reached the goal:
    /// collects its `transitions` (the last `L`, resets left out) and, if
    /// any was collected, retrains, extending the warm-start chain if the
    /// last one collected is a goal transition (only a trial's last
    /// transition is). Returns the retraining, if there was one.
    pub fn learn_from_success(
        &mut self,
        seed: u64,
        trial: u32,
        transitions: impl IntoIterator<Item = Transition>,
    ) -> Result<Option<Retrain>, LearnError> {
        if self.collect(transitions) == 0 {
            return Ok(None);
        }
        let kept_goal = self.data.transitions().last().is_some_and(|t| t.goal);
        let chain = if kept_goal {
            Chain::Extend
        } else {
            Chain::Leave
        };
        self.retrain(seed, trial, chain).map(Some)
    }

    fn svm(&self, sigma: f64) -> SvmParams {
        SvmParams {
            c: self.params.c,
            gamma: ValidParams::gamma(sigma),
            eps: self.params.svm_eps,
            ..SvmParams::default()
        }
    }

    /// Recomputes value estimation and generalization from all data,
    /// warm-started from the chain, and the model file (recording `seed`
    /// and `trials` in it); `chain` says whether its solutions start the
    /// later retrainings.
    pub fn retrain(&mut self, seed: u64, trials: u32, chain: Chain) -> Result<Retrain, LearnError> {
        self.retrain_logged(seed, trials, chain, None)
    }

    /// [`Learner::retrain`], appending every SVM training it performs to
    /// `log` (in order: value stages, then generalization).
    pub fn retrain_logged(
        &mut self,
        seed: u64,
        trials: u32,
        chain: Chain,
        mut log: Option<&mut Vec<crate::value::FitProblem>>,
    ) -> Result<Retrain, LearnError> {
        let t0 = Instant::now();
        self.cache.update(&self.data)?;
        let t1 = Instant::now();
        let mut values = value::estimate(
            &self.data,
            &self.cache,
            self.params.m,
            &self.svm(self.params.sigma_value),
            &self.warm,
            log.as_deref_mut(),
        )?;
        let t2 = Instant::now();
        let generalize::Generalized { gens, alphas } = generalize::generalize(
            &self.data,
            &self.cache,
            &values,
            &self.svm(self.params.sigma_gen),
            &self.warm,
            log,
        )?;
        if chain == Chain::Extend {
            self.warm = WarmStart {
                value: std::mem::take(&mut values.trained),
                gen_: alphas,
            };
        }
        // Lay the evaluation columns out for the next retraining: by this
        // one's value indices (layout only; results do not depend on it).
        self.cache.refresh_order(&values.v_points);
        let t3 = Instant::now();
        let p = &self.params;
        let tp = TrainParams {
            sigma_value: p.sigma_value as f32,
            sigma_gen: p.sigma_gen as f32,
            c: p.c as f32,
            epsilon: p.epsilon,
            d_th: p.d_th as f32,
            l: u32::try_from(p.l).unwrap_or(u32::MAX),
            m: u32::try_from(p.m).unwrap_or(u32::MAX),
            seed,
            trials,
            transitions: u32::try_from(self.data.len()).unwrap_or(u32::MAX),
        };
        let spec = generalize::model_spec(&gens, self.cache.gamma_gen(), tp);
        let bytes = spec.to_bytes()?;
        let support_vectors = gens.iter().map(|g| g.coefs.len()).collect();
        self.gens = gens;
        self.model = Some(bytes);
        Ok(Retrain {
            stages: values.stages,
            value_fits: values.fits,
            value_iterations: values.iterations,
            support_vectors,
            ms: t0.elapsed().as_secs_f64() * 1e3,
            kernel_ms: (t1 - t0).as_secs_f64() * 1e3,
            value_ms: (t2 - t1).as_secs_f64() * 1e3,
            gen_ms: (t3 - t2).as_secs_f64() * 1e3,
        })
    }
}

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

/// Runs `params.trials` trials of learning from scratch with `params.seed`,
/// calling `on_trial` after each.
pub fn run(
    params: &ValidParams,
    mut on_trial: impl FnMut(&TrialRecord),
) -> Result<RunOutput, LearnError> {
    let mut learner = Learner::new(params.clone())?;
    let mut world = NavWorld::new(params.nav_config())?;
    let mut rng = SvrlRng::seed_from_u64(params.seed);
    let policy = Policy::paper(params.epsilon)?;
    let mut records = Vec::with_capacity(params.trials as usize);
    let mut trial_steps: Vec<(Transition, bool)> = Vec::new();
    for trial in 1..=params.trials {
        trial_steps.clear();
        // The model borrows the learner's bytes only for this trial.
        let summary = {
            let model = learner
                .model
                .as_deref()
                .map(Model::from_bytes)
                .transpose()?;
            run_episode(
                &mut world,
                model.as_ref(),
                policy,
                &mut rng,
                &mut NoClock,
                params.trial_cap,
                |rec, _| {
                    trial_steps.push((
                        Transition {
                            s: rec.observation,
                            action: rec.decision.action,
                            s2: rec.outcome.observation,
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
            transitions: learner.data.len(),
            support_vectors: learner.gens.iter().map(|g| g.coefs.len()).sum(),
            stages,
            retrain_ms,
        };
        on_trial(&rec);
        records.push(rec);
    }
    Ok(RunOutput { records, learner })
}

/// `trainer fit`: replays the learning loop on a transition log (see the
/// [module](self) doc). The log is split into trials at its goal rows (a
/// trial ends with its goal row; rows after the last one form a last,
/// unfinished piece), and each goes through the loop's step after a
/// success, [`Learner::learn_from_success`]: the collection rule in order,
/// then a retraining if anything was collected, extending the warm-start
/// chain if the goal row was kept. If the log holds no transition there is
/// nothing to train and [`Learner::model_bytes`] stays `None`. Returns the
/// learner and the number of retrainings.
pub fn fit(
    params: &ValidParams,
    transitions: &[Transition],
) -> Result<(Learner, usize), LearnError> {
    let mut learner = Learner::new(params.clone())?;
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
