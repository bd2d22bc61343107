//! State generalization (SPEC §2, paper §4.3): one SVM `g_k` per action on
//! "does the value rise after this action", from the value indices of
//! [`super::value`]. The four `g_k` are the deployed policy model
//! ([`model_spec`] turns them into the model file's contents).
//!
//! For a transition of action `k` with `v = v(s)` and `v' = v(s')`
//! (`v' = −1` for a goal):
//! positive if both exist and `v > v'`, or `v` is none and `v'` exists;
//! negative if both exist and `v ≤ v'`, or `v` exists and `v'` is none;
//! left out if both are none. An action with no data, or with one class only,
//! gets the constant decision ±1 (SPEC §3).

use rayon::prelude::*;
use svrl_core::model::{ModelSpec, ProvenanceSpec, TrainParams};

use super::fit_log::FitProblem;
use super::kernel_cache::KernelCache;
use super::value::Values;
use super::warm_start::WarmStart;
use crate::learn::dataset::Dataset;
use crate::learn::deployable::deployable_spec;
use crate::svm::{SvmError, SvmModel, SvmParams, solve, solve_subset};
use crate::task::TaskInfo;

/// The generalization label of one transition (`None`: left out).
pub fn label(v: Option<u32>, v2: Option<i32>) -> Option<i8> {
    match (v, v2) {
        (Some(v), Some(v2)) => Some(if i64::from(v) > i64::from(v2) { 1 } else { -1 }),
        (None, Some(_)) => Some(1),
        (Some(_), None) => Some(-1),
        (None, None) => None,
    }
}

/// The trained `g_k` with their alphas by position in `D_k` (0 for
/// transitions left out; `None` for an action without training data), for
/// [`WarmStart::gen_`].
#[derive(Debug, Clone, PartialEq)]
pub struct Generalized {
    /// `g_k` per action.
    pub gens: Vec<SvmModel>,
    /// Their alphas.
    pub alphas: Vec<Option<Vec<f64>>>,
}

/// Trains every `g_k`, warm-started from `warm.gen_` where it has one.
pub fn generalize(
    data: &Dataset,
    cache: &KernelCache,
    values: &Values,
    svm: &SvmParams,
    warm: &WarmStart,
    log: Option<&mut Vec<FitProblem>>,
) -> Result<Generalized, SvmError> {
    let all = data.transitions();
    let dim = cache.dim();
    let problems: Vec<FitProblem> = (0..data.n_actions())
        .map(|k| {
            let mut points = Vec::new();
            let mut labels = Vec::new();
            for (c, &i) in data.of_action(k).iter().enumerate() {
                if let Some(y) = label(values.v_s[i], values.v_s2[i]) {
                    points.push(c);
                    labels.push(y);
                }
            }
            FitProblem {
                action: k,
                stage: None,
                points,
                labels,
            }
        })
        .collect();
    let gens = problems
        .par_iter()
        .map(|p| {
            let k = p.action;
            let ids = data.of_action(k);
            let (local, labels) = (&p.points, &p.labels);
            if labels.is_empty() {
                return Ok((SvmModel::constant(dim, svm.gamma, -1.0), None));
            }
            let prev = WarmStart::extended(warm.gen_.get(k).and_then(Option::as_ref), ids.len());
            let start: Option<Vec<f64>> = prev.map(|a| local.iter().map(|&c| a[c]).collect());
            let start = start.as_deref();
            // Usually every transition has a label (the stages end when no
            // state is left without a value); then the whole matrix is the
            // problem and its rows need no gathering. Same rows, same bits.
            let kernel = cache.gen_kernel(k);
            let whole =
                local.len() == kernel.len() && local.iter().enumerate().all(|(t, &c)| t == c);
            let sol = if whole {
                solve(kernel, labels, svm, start)?
            } else {
                solve_subset(kernel, local, labels, svm, start)?
            };
            let mut alpha = vec![0.0; ids.len()];
            for (&c, &a) in local.iter().zip(&sol.alpha) {
                alpha[c] = a;
            }
            let mut support_vectors = Vec::with_capacity(sol.n_sv * dim);
            let mut coef = Vec::with_capacity(sol.n_sv);
            for ((&c, &a), &y) in local.iter().zip(&sol.alpha).zip(labels) {
                if a > 0.0 {
                    support_vectors.extend(all[ids[c]].s.iter().map(|&x| f64::from(x)));
                    coef.push(a * f64::from(y));
                }
            }
            let gen_ = SvmModel {
                dim,
                gamma: svm.gamma,
                support_vectors,
                coef,
                bias: sol.bias,
            };
            Ok((gen_, Some(alpha)))
        })
        .collect::<Result<Vec<_>, SvmError>>()?;
    if let Some(log) = log {
        log.extend(problems.into_iter().filter(|p| !p.labels.is_empty()));
    }
    let (gens, alphas) = gens.into_iter().unzip();
    Ok(Generalized { gens, alphas })
}

/// The deployable model file's contents for trained `g_k`: each in f32,
/// the task's world, its observation and action names, and the paper
/// mode's parameters (`trials` 0, as `fit` records it, means no trials were
/// run: seed and trials are then unknown).
pub fn model_spec(gens: &[SvmModel], params: TrainParams, task: &TaskInfo) -> ModelSpec {
    let mut provenance = ProvenanceSpec::paper(&params);
    if params.trials == 0 {
        provenance.seed = None;
        provenance.trials = None;
    }
    deployable_spec(gens, provenance, task)
}

#[cfg(test)]
mod tests {
    use super::label;

    #[test]
    fn labels_follow_the_spec_table() {
        assert_eq!(label(Some(3), Some(2)), Some(1));
        assert_eq!(label(Some(0), Some(-1)), Some(1));
        assert_eq!(label(Some(2), Some(2)), Some(-1));
        assert_eq!(label(Some(1), Some(4)), Some(-1));
        assert_eq!(label(None, Some(5)), Some(1));
        assert_eq!(label(None, Some(-1)), Some(1));
        assert_eq!(label(Some(0), None), Some(-1));
        assert_eq!(label(None, None), None);
    }
}
