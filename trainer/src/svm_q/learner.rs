//! [`QLearner`]: the state of one `svm-q` learning run and its step after
//! a trial or a part of one.
//!
//! The transitions of every trial, reached the goal or not, are offered to
//! the data (the collection rule, [`QParams::d_th`]). After a step that
//! kept a transition, once the data hold a goal transition, a retraining:
//!
//! 1. value iteration on the sample model ([`super::values`]);
//! 2. every new visited state becomes a training point, and a support
//!    vector if it is farther than [`QParams::net_radius`] from every
//!    support vector (up to the budget);
//! 3. one least-squares regression per action ([`super::lssvm`], one
//!    support set shared by the actions) of the targets
//!    ([`super::params::Targets`]) at the training points: the deployed
//!    model, run by the greedy rule.
//!
//! The optimism ([`QParams::optimism`]) is for exploring: after the last
//! step, [`QLearner::finish`] estimates the values once more without it
//! and refits the regressions, and that is the model written.
//!
//! Every step is a fixed sequence of operations given the sequence of
//! steps, so the model is a function of the transition log with its trial
//! and part numbers ([`super::log`]), whatever the thread count.

use std::time::Instant;

use rayon::prelude::*;
use svrl_core::model::{Layout, ProvenanceSpec};

use super::QParams;
use super::log::LogRow;
use super::lssvm::LsSvm;
use super::params::Targets;
use super::values::{Costs, Geometry, ModelSettings, Outcome, Point, SampleModel};
use crate::learn::dataset::Dataset;
use crate::learn::deployable::deployable_spec;
use crate::learn::error::LearnError;
use crate::learn::params::ValidParams;
use crate::svm::SvmModel;
use crate::task::{TaskInfo, Transition};

/// The method name an `svm-q` model file records in its provenance.
pub const METHOD_NAME: &str = "svm-q";

/// What one retraining did.
#[derive(Debug, Clone, PartialEq)]
pub struct QRetrain {
    /// Value-iteration sweeps.
    pub sweeps: usize,
    /// Training points of the regressions.
    pub points: usize,
    /// Support vectors per action.
    pub support_vectors: Vec<usize>,
    /// Wall time, milliseconds.
    pub ms: f64,
    /// Of which: value estimation.
    pub value_ms: f64,
    /// Of which: the regressions.
    pub fit_ms: f64,
}

/// Data, sample model and deployed model of one `svm-q` run.
#[derive(Debug, Clone)]
pub struct QLearner {
    params: ValidParams,
    task: TaskInfo,
    geometry: Geometry,
    data: Dataset,
    /// Reward and terminal flag of each collected transition.
    outcomes: Vec<Outcome>,
    /// Trial and part of each collected transition (for the log).
    trial_of: Vec<(u32, u32)>,
    sm: SampleModel,
    /// Transitions whose `s` has been offered to the training points.
    seen: usize,
    /// Distinct states `s`, first-seen order: the training points.
    states: Vec<usize>,
    /// Per node: it is in `states`.
    is_state: Vec<bool>,
    /// Support vectors (node ids), in the order they joined.
    net: Vec<usize>,
    ls: LsSvm,
    /// The deployed per-action regressions (none before the first
    /// retraining).
    fits: Vec<SvmModel>,
    model: Option<Vec<u8>>,
    /// The trial of the last retraining (the model's provenance).
    last_trial: u32,
}

impl QLearner {
    /// An empty learner for `task`: its metric comes from the task's
    /// declared bounds ([`Geometry::of`]).
    pub fn new(params: ValidParams, task: TaskInfo) -> Result<Self, LearnError> {
        let q = params.svm_q.clone();
        let n = task.n_actions();
        let geometry = Geometry::of(&task.bounds, task.dim(), q.normalize);
        let gamma = ValidParams::gamma(q.sigma_gen);
        let sm = SampleModel::new(
            n,
            &geometry,
            ModelSettings {
                neighbors: q.neighbors,
                sigma: q.sigma_value,
                wrap: q.wrap_angles,
                angle_scale: q.angle_scale,
                blocked_sigma: q.blocked_sigma,
                blocked_angle_scale: q.blocked_angle_scale,
                optimism: q.optimism,
                shift_neighbors: q.shift_neighbors,
            },
        );
        Ok(Self {
            params,
            data: Dataset::with_scale(n, geometry.scale.clone()),
            outcomes: Vec::new(),
            ls: LsSvm::new(task.dim(), gamma, q.ridge),
            task,
            geometry,
            trial_of: Vec::new(),
            sm,
            seen: 0,
            states: Vec::new(),
            is_state: Vec::new(),
            net: Vec::new(),
            fits: Vec::new(),
            model: None,
            last_trial: 0,
        })
    }

    fn q(&self) -> &QParams {
        &self.params.svm_q
    }

    /// The parameters.
    pub fn params(&self) -> &ValidParams {
        &self.params
    }

    /// The task learned.
    pub fn task(&self) -> &TaskInfo {
        &self.task
    }

    /// The task's metric.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The reward and terminal flag of each collected transition.
    pub fn outcomes(&self) -> &[Outcome] {
        &self.outcomes
    }

    /// The collected data.
    pub fn data(&self) -> &Dataset {
        &self.data
    }

    /// The trial and part each collected transition came from.
    pub fn trial_of(&self) -> &[(u32, u32)] {
        &self.trial_of
    }

    /// The collected transitions as log rows.
    pub fn log_rows(&self) -> Vec<LogRow> {
        self.data
            .transitions()
            .iter()
            .zip(&self.trial_of)
            .zip(&self.outcomes)
            .map(|((t, &(trial, part)), &outcome)| LogRow {
                transition: *t,
                outcome,
                trial,
                part,
            })
            .collect()
    }

    /// The current model file bytes (`None` before the first retraining).
    pub fn model_bytes(&self) -> Option<&[u8]> {
        self.model.as_deref()
    }

    /// The deployed per-action regressions in f64 (none before the first
    /// retraining).
    pub fn fits(&self) -> &[SvmModel] {
        &self.fits
    }

    /// Support vectors per action of the current model.
    pub fn support_vectors(&self) -> Vec<usize> {
        self.fits.iter().map(SvmModel::n_sv).collect()
    }

    /// Whether the data can be learned from: with optimism, as soon as
    /// there are any; without, once they hold a terminal transition
    /// (before it every state looks the same).
    pub fn has_signal(&self) -> bool {
        !self.outcomes.is_empty()
            && (self.q().optimism > 0.0 || self.outcomes.iter().any(|o| o.terminated))
    }

    /// Offers the transitions of part `part` of trial `trial` to the data
    /// (collection rule, in order); returns how many were kept.
    pub fn collect(
        &mut self,
        trial: u32,
        part: u32,
        transitions: impl IntoIterator<Item = (Transition, Outcome)>,
    ) -> usize {
        let d_th = self.q().d_th;
        let mut kept = 0;
        for (t, o) in transitions {
            if self.data.offer(t, d_th) {
                self.trial_of.push((trial, part));
                self.outcomes.push(o);
                kept += 1;
            }
        }
        kept
    }

    /// The loop's step after a trial or a part of one: collects its
    /// transitions and, if any was kept and the data hold a goal
    /// transition, retrains.
    pub fn learn_from_trial(
        &mut self,
        seed: u64,
        trial: u32,
        part: u32,
        transitions: impl IntoIterator<Item = (Transition, Outcome)>,
    ) -> Result<Option<QRetrain>, LearnError> {
        if self.collect(trial, part, transitions) == 0 || !self.has_signal() {
            return Ok(None);
        }
        self.retrain(seed, trial).map(Some)
    }

    fn costs(&self) -> Costs {
        let q = self.q();
        Costs {
            discount: q.discount,
            noop: q.noop_penalty,
            proximity: q.proximity_cost,
            optimistic: self.scale().optimistic(q.discount),
        }
    }

    /// The cost scale of the data: a constant cost per step (a
    /// goal-reaching task), or the largest cost magnitude.
    fn scale(&self) -> CostScale {
        let mut costs = self.outcomes.iter().map(|o| -f64::from(o.reward));
        let Some(first) = costs.next() else {
            return CostScale::Steps(1.0);
        };
        let (mut lo, mut hi) = (first, first);
        for c in costs {
            lo = lo.min(c);
            hi = hi.max(c);
        }
        if lo == hi && lo != 0.0 {
            CostScale::Steps(lo)
        } else {
            CostScale::Value {
                lo,
                hi,
                unit: lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE),
            }
        }
    }

    /// The regression targets of every action at node `x`. The value
    /// iteration's discounted costs `q = Σ_{t<T} γ^t` are turned back into
    /// steps `T = ln(1 − (1 − γ) q) / ln γ` first, so that an action one
    /// step worse than the best is 1 worse however far the goal is (in
    /// discounted terms the difference shrinks as `γ^T`).
    fn targets_at(&self, x: usize, costs: &Costs, scale: CostScale) -> Vec<f64> {
        let q = self.q();
        let qx = self.sm.q_all(x, costs);
        let steps: Vec<f64> = qx.iter().map(|&c| scale.steps(c, q.discount)).collect();
        let v = steps.iter().copied().fold(f64::INFINITY, f64::min);
        steps
            .iter()
            .map(|&t| match q.targets {
                Targets::Q => -t.min(STEPS_CAP),
                Targets::Advantage => -(t - v).min(q.advantage_cap),
            })
            .collect()
    }

    /// The model to deploy, after the last step: values and regressions
    /// once more, without the optimism (which is for exploring; the
    /// deployed values are the data's alone). `None` if there is no model
    /// or nothing to change.
    pub fn finish(&mut self, seed: u64) -> Result<Option<QRetrain>, LearnError> {
        if self.model.is_none() || self.q().optimism == 0.0 {
            return Ok(None);
        }
        self.sm.set_optimism(0.0);
        self.retrain(seed, self.last_trial).map(Some)
    }

    /// Value estimation and the regressions from all data so far; writes
    /// the model (recording `seed` and `trial`).
    pub fn retrain(&mut self, seed: u64, trial: u32) -> Result<QRetrain, LearnError> {
        let t0 = Instant::now();
        self.last_trial = trial;
        let q = self.q().clone();
        let v_init = self.scale().pessimistic(q.discount);
        self.sm
            .update(&self.data, &self.outcomes, &self.geometry, v_init);
        let costs = self.costs();
        let it = self.sm.iterate(&costs, q.value_tol, q.max_sweeps);
        let t1 = Instant::now();
        // New states: training points, and support vectors where the net
        // does not cover them yet.
        let r2 = q.net_radius * q.net_radius;
        let budget = q.max_support_vectors;
        let old_net = self.net.len();
        let mut new_states = Vec::new();
        self.is_state.resize(self.sm.n_nodes(), false);
        for i in self.seen..self.data.len() {
            let x = self.sm.node_of_s(i);
            if self.is_state[x] {
                continue;
            }
            self.is_state[x] = true;
            self.states.push(x);
            new_states.push(x);
            if self.net.len() < budget {
                let p = self.sm.node(x);
                let dim = self.geometry.dim();
                let covered = self.net.iter().any(|&y| {
                    let c = self.sm.node(y);
                    (0..dim).map(|d| (p[d] - c[d]) * (p[d] - c[d])).sum::<f64>() <= r2
                });
                if !covered {
                    self.net.push(x);
                }
            }
        }
        self.seen = self.data.len();
        let gamma = ValidParams::gamma(q.sigma_gen);
        self.fits = self.fit_ls(&new_states, old_net, &costs, gamma)?;
        let t2 = Instant::now();
        let provenance = ProvenanceSpec {
            method: METHOD_NAME.to_string(),
            params: q.named(),
            seed: Some(seed),
            trials: Some(trial),
            transitions: Some(u32::try_from(self.data.len()).unwrap_or(u32::MAX)),
        };
        // The regressions share their support set: written once, with a
        // coefficient per action (the same decisions as per action).
        self.model = Some(
            self.deployable(provenance)
                .with_layout(Layout::SharedBasis)
                .to_bytes()?,
        );
        Ok(QRetrain {
            sweeps: it.sweeps,
            points: self.states.len(),
            support_vectors: self.support_vectors(),
            ms: t0.elapsed().as_secs_f64() * 1e3,
            value_ms: (t1 - t0).as_secs_f64() * 1e3,
            fit_ms: (t2 - t1).as_secs_f64() * 1e3,
        })
    }

    /// The deployable model of the current fits: their support vectors
    /// are in the metric's units, so a task measured in other than raw
    /// units records its input scale.
    fn deployable(&self, provenance: ProvenanceSpec) -> svrl_core::model::ModelSpec {
        let mut spec = deployable_spec(&self.fits, provenance, &self.task);
        if !self.geometry.is_raw() {
            spec.input_scale = Some(self.geometry.scale.iter().map(|&u| u as f32).collect());
        }
        spec
    }

    /// The least-squares fit on every state, one support set.
    fn fit_ls(
        &mut self,
        new_states: &[usize],
        old_net: usize,
        costs: &Costs,
        gamma: f64,
    ) -> Result<Vec<SvmModel>, LearnError> {
        let n_actions = self.data.n_actions();
        let dim = self.geometry.dim();
        let pts: Vec<Point> = new_states.iter().map(|&x| *self.sm.node(x)).collect();
        self.ls.add_points(&pts);
        let cs: Vec<Point> = self.net[old_net..]
            .iter()
            .map(|&x| *self.sm.node(x))
            .collect();
        self.ls.add_centers(&cs);
        let scale = self.scale();
        let per_state: Vec<Vec<f64>> = self
            .states
            .par_iter()
            .map(|&x| self.targets_at(x, costs, scale))
            .collect();
        let z: Vec<Vec<f64>> = (0..n_actions)
            .map(|a| per_state.iter().map(|t| t[a]).collect())
            .collect();
        let fits = self.ls.fit(&z)?;
        let svs: Vec<f64> = self
            .ls
            .centers()
            .iter()
            .flat_map(|c| c[..dim].iter().copied())
            .collect();
        Ok(fits
            .into_iter()
            .map(|f| SvmModel {
                dim,
                gamma,
                support_vectors: svs.clone(),
                coef: f.coefs,
                bias: f.bias,
            })
            .collect())
    }

    /// The sample model's targets `Q_k` at every training point, with
    /// whether it is a support vector (for inspection).
    pub fn state_values(&self) -> Vec<(Point, Vec<f64>, bool)> {
        let costs = self.costs();
        let net: std::collections::HashSet<usize> = self.net.iter().copied().collect();
        self.states
            .iter()
            .map(|&x| (*self.sm.node(x), self.sm.q_all(x, &costs), net.contains(&x)))
            .collect()
    }
}

/// Steps-to-go beyond which a state counts as not reaching the goal.
const STEPS_CAP: f64 = 3000.0;

/// How the discounted costs of the data are put into the regression
/// targets' units.
#[derive(Debug, Clone, Copy, PartialEq)]
enum CostScale {
    /// Every step costs this: a goal-reaching task (> 0: −1 per step to
    /// the goal) or a survival task (< 0: +1 per step until a failure).
    /// Costs turn back into steps to the terminal state ([`to_steps`]),
    /// exactly, whatever the distance to it, so that one step more or less
    /// weighs the same near and far.
    Steps(f64),
    /// Anything else (e.g. +1 per step until a failure): the discounted
    /// cost in units of the largest step cost magnitude `unit`.
    Value {
        /// The smallest step cost.
        lo: f64,
        /// The largest step cost.
        hi: f64,
        /// The largest step cost magnitude.
        unit: f64,
    },
}

impl CostScale {
    /// The discounted cost `q` in the targets' units.
    fn steps(self, q: f64, discount: f64) -> f64 {
        match self {
            Self::Steps(c) => {
                if !q.is_finite() {
                    return STEPS_CAP;
                }
                let t = to_steps(q / c, discount);
                // Steps to the goal cost; steps until a failure are won.
                if c > 0.0 { t } else { -t }
            }
            Self::Value { unit, .. } => {
                if q.is_finite() {
                    (q / unit).min(STEPS_CAP)
                } else {
                    STEPS_CAP
                }
            }
        }
    }

    /// The cost-to-go a new state starts at, the worst there can be: never
    /// reaching the goal; for other costs the largest one forever, or (if
    /// it is a reward) once before a terminal state.
    fn pessimistic(self, discount: f64) -> f64 {
        match self {
            Self::Steps(c) => c.max(c / (1.0 - discount)),
            Self::Value { hi, .. } => hi.max(hi / (1.0 - discount)),
        }
    }

    /// The best cost-to-go there can be: the goal at once for a
    /// goal-reaching task; for other costs the smallest one forever, or (if
    /// it is a cost) once before a terminal state.
    fn optimistic(self, discount: f64) -> f64 {
        match self {
            Self::Steps(c) => c.min(c / (1.0 - discount)).min(0.0),
            Self::Value { lo, .. } => lo.min(lo / (1.0 - discount)),
        }
    }
}

/// The steps `T` of a discounted cost `q = (1 − γ^T) / (1 − γ)`, at most
/// [`STEPS_CAP`] (a cost at or past `1 / (1 − γ)`, or `∞`, is the cap).
fn to_steps(q: f64, discount: f64) -> f64 {
    let r = 1.0 - (1.0 - discount) * q;
    if r.is_nan() || r <= 0.0 || !q.is_finite() {
        return STEPS_CAP;
    }
    (r.ln() / discount.ln()).min(STEPS_CAP)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discounted_costs_turn_back_into_steps() {
        let g: f64 = 0.99;
        for t in [0.0, 1.0, 25.0, 300.0] {
            let q = (1.0 - g.powf(t)) / (1.0 - g);
            assert!((to_steps(q, g) - t).abs() < 1e-6 * t.max(1.0), "{t}");
        }
        assert_eq!(to_steps(1.0 / (1.0 - g), g), STEPS_CAP);
        assert_eq!(to_steps(f64::INFINITY, g), STEPS_CAP);
        assert_eq!(to_steps(1e9, g), STEPS_CAP);
    }
}
