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
//!   so only points whose value is still unknown are ever evaluated (the
//!   evaluation columns are laid out so that these are, nearly, a prefix,
//!   and each chunk is summed only over the span of its unknown points;
//!   every value is summed in the same order whatever the layout);
//! * an action whose labels did not change keeps its SVM (same labels, same
//!   solution), and when no label changes at all every later stage would be
//!   identical, so the stages stop;
//! * an action whose labels changed is warm-started, and still solved to
//!   the same KKT tolerance: from the same stage of the previous retraining
//!   ([`WarmStart`]; the data grew by one trial, most labels are the same),
//!   else from its previous stage's alphas (positives only grow).
//!
//! A warm start changes the solution only within the solver's tolerance,
//! but it does change its bits, so a model depends on the retraining it
//! was warm-started from. [`super::learner`] fixes that chain so that a
//! transition log determines it (`trainer fit` replays it).

use rayon::prelude::*;

use super::fit_log::FitProblem;
use super::kernel_cache::KernelCache;
use super::warm_start::{Trained, WarmStart};
use crate::learn::dataset::Dataset;
use crate::simd::{Isa, best_isa, multiversion};
use crate::svm::{Solution, SvmError, SvmParams, solve, solve_continued};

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
    /// `v` of every distinct evaluation point, by point id (the key of
    /// [`KernelCache::reorder`]).
    pub v_points: Vec<Option<u32>>,
    /// Every stage's SVMs ([`WarmStart::value`]).
    pub trained: Vec<Vec<Option<Trained>>>,
}

struct ActionState {
    labels: Vec<i8>,
    solution: Option<Solution>,
    /// `α_i y_i` per point of `D_k` (0 for non-support vectors).
    coef: Vec<f64>,
    bias: f64,
}

impl ActionState {
    /// The state after training on `labels` (`None`: no data, `f ≡ −1`).
    fn trained(labels: &[i8], solution: Option<Solution>) -> Self {
        let (coef, bias) = match &solution {
            Some(sol) => (sol.coefficients(labels), sol.bias),
            None => (Vec::new(), -1.0),
        };
        ActionState {
            labels: labels.to_vec(),
            solution,
            coef,
            bias,
        }
    }
}

/// One action's share of a stage: its new state if its labels changed
/// (`None` keeps the previous one), and the still unknown points (ids)
/// where its SVM is positive.
struct ActionStage {
    k: usize,
    fresh: Option<Result<ActionState, SvmError>>,
    inside: Vec<usize>,
}

/// Runs up to `m` stages on `data` (whose kernels are in `cache`, updated),
/// warm-started from `warm` where it has a stage (an empty [`WarmStart`]
/// for none).
pub fn estimate(
    data: &Dataset,
    cache: &KernelCache,
    m: usize,
    svm: &SvmParams,
    warm: &WarmStart,
    mut log: Option<&mut Vec<FitProblem>>,
) -> Result<Values, SvmError> {
    let all = data.transitions();
    let n = all.len();
    let n_actions = data.n_actions();
    // v of every distinct evaluation point.
    let n_points = cache.n_points();
    let mut v: Vec<Option<u32>> = vec![None; n_points];
    let mut states: Vec<ActionState> = (0..n_actions)
        .map(|_| ActionState::trained(&[], None))
        .collect();
    let mut stages = 0;
    let mut fits = 0;
    let mut iterations = 0;
    let mut trained = Vec::new();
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
        // Per action, in parallel: its SVM (trained again only if its
        // labels changed), then the unknown points inside `{f_{j,k} > 0}`,
        // itself split into chunks, so a thread that is done with a small
        // action takes over chunks of a large one.
        let isa = best_isa();
        let (states_ref, v_ref, labels_ref, todo_ref) = (&states, &v, &new_labels, &todo);
        let per_action: Vec<ActionStage> = (0..n_actions)
            .into_par_iter()
            .map(|k| {
                let labels = &labels_ref[k];
                let fresh = todo_ref.contains(&k).then(|| {
                    if labels.is_empty() {
                        return Ok(ActionState::trained(labels, None));
                    }
                    // The same stage of the previous retraining, else the
                    // previous stage.
                    let kernel = cache.value_kernel(k);
                    let before = states_ref[k].solution.as_ref();
                    let sol = match warm.value_at(j, k, labels.len()) {
                        Some(t) => solve_continued(kernel, labels, svm, &t.solution, &t.labels)?,
                        None => match before {
                            Some(b) => {
                                solve_continued(kernel, labels, svm, b, &states_ref[k].labels)?
                            }
                            None => solve(kernel, labels, svm, None)?,
                        },
                    };
                    Ok(ActionState::trained(labels, Some(sol)))
                });
                let st = match &fresh {
                    Some(Ok(st)) => st,
                    Some(Err(_)) => {
                        return ActionStage {
                            k,
                            fresh,
                            inside: Vec::new(),
                        };
                    }
                    None => &states_ref[k],
                };
                let (coef, bias) = (st.coef.as_slice(), st.bias);
                let inside = (0..n_points)
                    .into_par_iter()
                    .step_by(CHUNK)
                    .flat_map_iter(|start| {
                        let end = (start + CHUNK).min(n_points);
                        members(isa, k, coef, bias, cache, v_ref, start, end)
                    })
                    .collect();
                ActionStage { k, fresh, inside }
            })
            .collect();
        let mut hits = Vec::new();
        for st in per_action {
            hits.extend(st.inside);
            if let Some(fresh) = st.fresh {
                let fresh = fresh?;
                fits += 1;
                iterations += fresh.solution.as_ref().map_or(0, |s| s.iterations);
                states[st.k] = fresh;
            }
        }
        stages = j + 1;
        trained.push(
            states
                .iter()
                .map(|st| {
                    st.solution.as_ref().map(|s| Trained {
                        solution: s.clone(),
                        labels: st.labels.clone(),
                    })
                })
                .collect(),
        );
        // Membership in S_j: inside for some action (the union does not
        // depend on the order).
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
        v_points: v,
        trained,
    })
}

/// Positions per work item of the membership test: small enough that the
/// span trimming of [`members`] skips most known points and that the two
/// threads get even shares, large enough to keep each column slice a
/// streaming loop.
const CHUNK: usize = 256;

/// The points at positions `start..end` of the evaluation columns whose
/// value is still unknown and where action `k`'s `f_{j,k}(x) = bias + Σ_c
/// coef_c K(x, s_c)` is positive, summed over the support vectors in index
/// order (f64 sums of the f32 cross kernel). Returns point ids. Only the
/// span from the first to the last unknown point of the range is
/// evaluated; every value is computed by the same operations in the same
/// order whatever the span, the position, the instruction set or the
/// thread, so the result is the same.
#[allow(clippy::too_many_arguments)]
fn members(
    isa: Isa,
    k: usize,
    coef: &[f64],
    bias: f64,
    cache: &KernelCache,
    v: &[Option<u32>],
    start: usize,
    end: usize,
) -> Vec<usize> {
    let order = cache.order();
    let unknown = |p: usize| v[order[p]].is_none();
    let Some(first) = (start..end).find(|&p| unknown(p)) else {
        return Vec::new();
    };
    let last = (first..end).rev().find(|&p| unknown(p)).unwrap_or(first);
    let (lo, hi) = (first, last + 1);
    let mut f = vec![bias; hi - lo];
    // The support vectors' column slices, each a short stream of its own:
    // the next one's cache lines are requested while this one is summed,
    // so its first loads do not wait for memory (a hint; no effect on
    // results).
    let svs: Vec<(f64, &[f32])> = coef
        .iter()
        .enumerate()
        .filter(|&(_, &a)| a != 0.0)
        .map(|(c, &a)| (a, &cache.eval_column(k, c)[lo..hi]))
        .collect();
    // Four support vectors per pass over `f`: each entry still adds them
    // one by one in index order (same bits as one pass each), but `f` is
    // loaded and stored a quarter as often.
    let mut quads = svs.chunks_exact(4);
    for (q, quad) in quads.by_ref().enumerate() {
        for &(_, next) in svs.get(4 * q + 4..).unwrap_or(&[]).iter().take(4) {
            prefetch(next);
        }
        let a = [quad[0].0, quad[1].0, quad[2].0, quad[3].0];
        let cols = [quad[0].1, quad[1].1, quad[2].1, quad[3].1];
        axpy4_f32(isa, &mut f, a, cols);
    }
    for &(a, col) in quads.remainder() {
        axpy_f32(isa, &mut f, a, col);
    }
    (lo..hi)
        .filter(|&p| f[p - lo] > 0.0 && unknown(p))
        .map(|p| order[p])
        .collect()
}

/// Asks for the cache lines of `x` ahead of use (x86-64; elsewhere nothing).
#[inline]
fn prefetch(x: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    for line in x.chunks(16) {
        // Safety: `_mm_prefetch` is a hint that never faults, and the
        // pointer is to live memory of `x`.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                line.as_ptr().cast::<i8>(),
            )
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// `f += a · col`: the f32 column widened to f64, a multiply and an add
/// per entry (no fused multiply-add, so every copy gives the same bits).
#[inline(always)]
fn axpy_body(f: &mut [f64], a: f64, col: &[f32]) {
    for (fx, &kx) in f.iter_mut().zip(col) {
        *fx += a * f64::from(kx);
    }
}

multiversion! {
    /// [`axpy_body`] compiled for the widest vector unit `isa` names.
    fn axpy_f32(isa: Isa, f: &mut [f64], a: f64, col: &[f32]) => axpy_body;
}

/// [`axpy_body`] for four columns in turn, entry by entry: `f += a_0 ·
/// col_0`, then `+= a_1 · col_1`, … (the same operations in the same order
/// per entry as four [`axpy_body`] passes).
#[inline(always)]
fn axpy4_body(f: &mut [f64], a: [f64; 4], cols: [&[f32]; 4]) {
    let n = f.len();
    let [c0, c1, c2, c3] = cols.map(|c| &c[..n]);
    for (t, fx) in f.iter_mut().enumerate() {
        let mut x = *fx;
        x += a[0] * f64::from(c0[t]);
        x += a[1] * f64::from(c1[t]);
        x += a[2] * f64::from(c2[t]);
        x += a[3] * f64::from(c3[t]);
        *fx = x;
    }
}

multiversion! {
    /// [`axpy4_body`] compiled for the widest vector unit `isa` names.
    fn axpy4_f32(isa: Isa, f: &mut [f64], a: [f64; 4], cols: [&[f32]; 4]) => axpy4_body;
}
