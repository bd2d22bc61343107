//! [`Learner`]: the state of one learning run of the paper's method (SPEC
//! §2) and its step after a successful trial: collection, then retraining
//! (value estimation + generalization) from all data so far.
//!
//! A learner holds the data, the grown kernel caches, the current model
//! and the solutions of the last retraining that starts the next ones
//! ([`WarmStart`]); [`super::learning_loop`] drives it through trials
//! (`trainer learn`) or through a transition log (`trainer fit`).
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
//! log of a `learn` run gives the same decision functions, bit for bit.

use std::time::Instant;

use super::fit_log::FitProblem;
use super::generalize::{self, Generalized};
use super::kernel_cache::KernelCache;
use super::value;
use super::warm_start::WarmStart;
use crate::learn::dataset::Dataset;
use crate::learn::error::LearnError;
use crate::learn::params::ValidParams;
use crate::svm::SvmModel;
use crate::task::{TaskInfo, Transition};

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
    task: TaskInfo,
    data: Dataset,
    cache: KernelCache,
    gens: Vec<SvmModel>,
    model: Option<Vec<u8>>,
    warm: WarmStart,
}

impl Learner {
    /// An empty learner for `task` (its dimension, actions and names).
    pub fn new(params: ValidParams, task: TaskInfo) -> Result<Self, LearnError> {
        let cache = KernelCache::new(
            task.dim(),
            task.n_actions(),
            ValidParams::gamma(params.sigma_value),
            ValidParams::gamma(params.sigma_gen),
        )?;
        Ok(Self {
            params,
            data: Dataset::new(task.n_actions()),
            task,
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

    /// The task learned.
    pub fn task(&self) -> &TaskInfo {
        &self.task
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

    /// The current `g_k` in f64 (none before the first retraining).
    pub fn gens(&self) -> &[SvmModel] {
        &self.gens
    }

    /// Support vectors of the current `g_k`, per action.
    pub fn support_vectors(&self) -> Vec<usize> {
        self.gens.iter().map(SvmModel::n_sv).collect()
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
        mut log: Option<&mut Vec<FitProblem>>,
    ) -> Result<Retrain, LearnError> {
        let t0 = Instant::now();
        self.cache.update(&self.data)?;
        let t1 = Instant::now();
        let mut values = value::estimate(
            &self.data,
            &self.cache,
            self.params.m,
            &self.params.svm_params(self.params.sigma_value),
            &self.warm,
            log.as_deref_mut(),
        )?;
        let t2 = Instant::now();
        let Generalized { gens, alphas } = generalize::generalize(
            &self.data,
            &self.cache,
            &values,
            &self.params.svm_params(self.params.sigma_gen),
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
        let tp = self.params.train_params(seed, trials, self.data.len());
        let bytes = generalize::model_spec(&gens, tp, &self.task).to_bytes()?;
        self.gens = gens;
        self.model = Some(bytes);
        let support_vectors = self.support_vectors();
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
