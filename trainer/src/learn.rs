//! The learning loop of SPEC §2: trials through svrl-core's control loop and
//! policy on the f32 model that would ship, collection after each success,
//! retraining (value estimation + generalization) from all data so far.
//!
//! [`Learner`] holds the data and the grown kernel caches; [`run`] is
//! `trainer learn`, [`fit`] is `trainer fit` (the same retraining on a
//! transition log). Both end in the same [`Learner::retrain`], so `fit` on
//! the log of a `learn` run writes the same decision functions.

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
use crate::value;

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

/// Data, kernel caches and the current model of one learning run.
#[derive(Debug, Clone)]
pub struct Learner {
    params: ValidParams,
    data: Dataset,
    cache: KernelCache,
    gens: Vec<GenSvm>,
    model: Option<Vec<u8>>,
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

    fn svm(&self, sigma: f64) -> SvmParams {
        SvmParams {
            c: self.params.c,
            gamma: ValidParams::gamma(sigma),
            eps: self.params.svm_eps,
            ..SvmParams::default()
        }
    }

    /// Recomputes value estimation and generalization from all data, and
    /// the model file (recording `seed` and `trials` in it).
    pub fn retrain(&mut self, seed: u64, trials: u32) -> Result<Retrain, LearnError> {
        self.retrain_logged(seed, trials, None)
    }

    /// [`Learner::retrain`], appending every SVM training it performs to
    /// `log` (in order: value stages, then generalization).
    pub fn retrain_logged(
        &mut self,
        seed: u64,
        trials: u32,
        mut log: Option<&mut Vec<crate::value::FitProblem>>,
    ) -> Result<Retrain, LearnError> {
        let t0 = Instant::now();
        self.cache.update(&self.data)?;
        let t1 = Instant::now();
        let values = value::estimate(
            &self.data,
            &self.cache,
            self.params.m,
            &self.svm(self.params.sigma_value),
            log.as_deref_mut(),
        )?;
        let t2 = Instant::now();
        let gens = generalize::generalize(
            &self.data,
            &self.cache,
            &values,
            &self.svm(self.params.sigma_gen),
            log,
        )?;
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
            learner.collect(tail);
            let r = learner.retrain(params.seed, trial)?;
            stages = r.stages;
            retrain_ms = r.ms;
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

/// `trainer fit`: applies the collection rule to a transition log in order,
/// then one retraining. If the log holds no transition there is nothing to
/// train and [`Learner::model_bytes`] stays `None`.
pub fn fit(params: &ValidParams, transitions: &[Transition]) -> Result<Learner, LearnError> {
    let mut learner = Learner::new(params.clone())?;
    learner.collect(transitions.iter().copied());
    if !learner.data.is_empty() {
        learner.retrain(params.seed, 0)?;
    }
    Ok(learner)
}
