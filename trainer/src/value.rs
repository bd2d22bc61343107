//! Staged value estimation (SPEC §2, paper §4.2).
//!
//! Stage 0 labels `s_i` positive iff `s'_i` is a goal and trains `f_{0,k}`
//! per action; `S_0 = ∪_k {f_{0,k} > 0}`. Stage `j` labels `s_i` positive if
//! it was positive before (labels are sticky) or `s'_i ∈ S_{j−1}`, trains
//! `f_{j,k}` and forms `S_j`. The value index of a state is the first stage
//! whose set holds it.
//!
//! Exact shortcuts, none of which changes the result:
//! * a label is positive at stage `j` iff `s'_i` is a goal or `v(s'_i) < j`,
//!   so only points whose value is still unknown are ever evaluated;
//! * an action whose labels did not change keeps its SVM (same labels, same
//!   solution), and when no label changes at all every later stage would be
//!   identical, so the stages stop;
//! * an action whose labels changed is warm-started from its previous
//!   stage's alphas (positives only grow), and still solved to the same
//!   KKT tolerance.

use rayon::prelude::*;

use crate::data::Dataset;
use crate::kernels::KernelCache;
use crate::svm::{Solution, SvmError, SvmParams, solve};

/// One SVM training of a retraining, as data: which action, which stage
/// (`None` for generalization), which points of `D_k` and their labels. A
/// retraining can log these so that a benchmark can hand the very same fits
/// to another solver (LIBSVM).
#[derive(Debug, Clone, PartialEq)]
pub struct FitProblem {
    /// Action k.
    pub action: usize,
    /// Value stage j, or `None` for the generalization SVM `g_k`.
    pub stage: Option<usize>,
    /// Indices into `D_k` (`Dataset::of_action(k)`) of the training points.
    pub points: Vec<usize>,
    /// Their labels (±1).
    pub labels: Vec<i8>,
}

/// The value indices of all evaluation points.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    /// `v(s_i)` per transition (`None`: in no set).
    pub v_s: Vec<Option<u32>>,
    /// `v(s'_i)` per transition; `Some(-1)` for a goal `s'`.
    pub v_s2: Vec<Option<i32>>,
    /// Stages actually trained (≤ m).
    pub stages: usize,
    /// SVM trainings performed (actions × stages, minus the ones reused).
    pub fits: usize,
    /// SMO iterations over all fits.
    pub iterations: usize,
}

struct ActionState {
    labels: Vec<i8>,
    solution: Option<Solution>,
    /// `α_i y_i` per point of `D_k` (0 for non-support vectors).
    coef: Vec<f64>,
    bias: f64,
}

/// Runs up to `m` stages on `data` (whose kernels are in `cache`, updated).
pub fn estimate(
    data: &Dataset,
    cache: &KernelCache,
    m: usize,
    svm: &SvmParams,
    mut log: Option<&mut Vec<FitProblem>>,
) -> Result<Values, SvmError> {
    let all = data.transitions();
    let n = all.len();
    let n_actions = data.n_actions();
    // v of every distinct evaluation point.
    let n_points = cache.n_points();
    let mut v: Vec<Option<u32>> = vec![None; n_points];
    let mut states: Vec<ActionState> = (0..n_actions)
        .map(|_| ActionState {
            labels: Vec::new(),
            solution: None,
            coef: Vec::new(),
            bias: -1.0,
        })
        .collect();
    let mut stages = 0;
    let mut fits = 0;
    let mut iterations = 0;
    for j in 0..m {
        let new_labels: Vec<Vec<i8>> = (0..n_actions)
            .map(|k| {
                data.of_action(k)
                    .iter()
                    .map(|&i| {
                        let pos = all[i].goal || v[cache.point_ids(i).1].is_some();
                        if pos { 1 } else { -1 }
                    })
                    .collect()
            })
            .collect();
        let todo: Vec<usize> = (0..n_actions)
            .filter(|&k| j == 0 || new_labels[k] != states[k].labels)
            .collect();
        if j > 0 && todo.is_empty() {
            break;
        }
        if let Some(log) = log.as_deref_mut() {
            for &k in &todo {
                log.push(FitProblem {
                    action: k,
                    stage: Some(j),
                    points: (0..new_labels[k].len()).collect(),
                    labels: new_labels[k].clone(),
                });
            }
        }
        let solved: Vec<(usize, Result<Option<Solution>, SvmError>)> = todo
            .par_iter()
            .map(|&k| {
                let labels = &new_labels[k];
                if labels.is_empty() {
                    return (k, Ok(None));
                }
                let warm = states[k].solution.as_ref().map(|s| s.alpha.as_slice());
                (k, solve(cache.value_kernel(k), labels, svm, warm).map(Some))
            })
            .collect();
        fits += solved.len();
        for (k, sol) in solved {
            let st = &mut states[k];
            st.labels = new_labels[k].clone();
            match sol? {
                Some(sol) => {
                    iterations += sol.iterations;
                    st.coef = sol.coefficients(&st.labels);
                    st.bias = sol.bias;
                    st.solution = Some(sol);
                }
                None => {
                    st.coef.clear();
                    st.bias = -1.0;
                    st.solution = None;
                }
            }
        }
        stages = j + 1;
        // Membership in S_j of every point whose value is still unknown:
        // f_{j,k} over all evaluation points as a sum of the columns of its
        // support vectors, in cache-sized chunks of points.
        let states_ref = &states;
        let v_ref = &v;
        let hits: Vec<usize> = (0..n_points)
            .into_par_iter()
            .step_by(CHUNK)
            .flat_map_iter(|start| {
                let end = (start + CHUNK).min(n_points);
                let mut inside = vec![false; end - start];
                let mut f = vec![0.0f64; end - start];
                for (k, st) in states_ref.iter().enumerate() {
                    f.fill(st.bias);
                    for (c, &a) in st.coef.iter().enumerate() {
                        if a != 0.0 {
                            let col = &cache.eval_column(k, c)[start..end];
                            for (fx, &kx) in f.iter_mut().zip(col) {
                                *fx += a * f64::from(kx);
                            }
                        }
                    }
                    for (i, fx) in inside.iter_mut().zip(&f) {
                        *i |= *fx > 0.0;
                    }
                }
                (start..end).filter(move |&x| inside[x - start] && v_ref[x].is_none())
            })
            .collect();
        for x in hits {
            v[x] = Some(j as u32);
        }
    }
    let v_s = (0..n).map(|i| v[cache.point_ids(i).0]).collect();
    let v_s2 = (0..n)
        .map(|i| {
            if all[i].goal {
                Some(-1)
            } else {
                v[cache.point_ids(i).1].map(|j| j as i32)
            }
        })
        .collect();
    Ok(Values {
        v_s,
        v_s2,
        stages,
        fits,
        iterations,
    })
}

/// Evaluation points per work item of the membership test (fits in L1/L2).
const CHUNK: usize = 1024;
