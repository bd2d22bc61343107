//! Kernel caches that grow with the data set, so a retraining after a trial
//! only computes kernel values that involve the new transitions.
//!
//! Per action `k` (points: the `s` of `D_k`):
//! * a σ_v [`KernelMatrix`] for the value-estimation SVMs `f_{j,k}`,
//! * a σ_g [`KernelMatrix`] for the generalization SVM `g_k`,
//! * the σ_v cross kernel from every evaluation point to the points of `D_k`,
//!   where the evaluation points are the distinct states among all `s` and
//!   all `s'` of the data set. The stages need `f_{j,k}` at exactly these
//!   points. Along a trajectory `s'_i` is the next transition's `s`, so
//!   interning them (by exact bits) roughly halves this structure. It is
//!   the largest structure (`2N × N` entries for `N` transitions) and is
//!   streamed once per stage, so it is stored in f32 (half the memory
//!   traffic; sums are taken in f64) and by column (one column per point of
//!   `D_k`), so that a decision function over all evaluation points is a sum
//!   of contiguous columns of its support vectors only. Positions in the columns follow an order of
//!   the points ([`KernelCache::order`]) that [`KernelCache::refresh_order`]
//!   sets from the last retraining's value indices, so that the points a
//!   stage still has to test are, nearly, a prefix.
//!
//! Matrices and new columns keep a quarter of spare capacity, so a
//! retraining after a trial usually grows them in place.
//!
//! The caches hold a [`Reservation`] of the memory budget
//! ([`crate::budget`]), grown before each update allocates, from the
//! estimate [`estimate_bytes`]; [`check_log`] applies the same estimate to a
//! whole transition log before any work.
//!
//! Every entry is computed by the same expression whether it was added now or
//! many trials ago, so a cache grown trial by trial equals one built at once
//! from the same data (tested), and `trainer fit` reproduces `trainer learn`'s decision functions.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::budget::{self, BudgetError, Reservation};
use crate::learn::dataset::Dataset;
use crate::simd::{Isa, best_isa};
use crate::svm::{KernelMatrix, Points, SvmError, rbf_row_with, with_headroom};
use crate::task::{Obs, Transition};
use svrl_core::MAX_DIM;

fn to_f64(x: &Obs) -> Vec<f64> {
    x.iter().map(|&v| f64::from(v)).collect()
}

/// Appends `K_v(x, p)` as f32 for every point `x` of `xs` (flat, `dim` per
/// point) to `col`: the vectorised kernel row (bitwise the same as
/// `svm::rbf(x, p)` per entry), in blocks so the f64 scratch stays small.
fn extend_column(isa: Isa, col: &mut Vec<f32>, p: &[f64], xs: &[f64], gamma: f64) {
    const BLOCK: usize = 512;
    let dim = p.len();
    let mut buf = [0.0f64; BLOCK];
    for xb in xs.chunks(BLOCK * dim) {
        let out = &mut buf[..xb.len() / dim];
        rbf_row_with(isa, p, xb, dim, gamma, out);
        col.extend(out.iter().map(|&k| k as f32));
    }
}

/// Grown-on-demand kernels for one data set.
#[derive(Debug, Clone)]
pub struct KernelCache {
    dim: usize,
    gamma_value: f64,
    gamma_gen: f64,
    value: Vec<KernelMatrix>,
    gen_: Vec<KernelMatrix>,
    /// Distinct evaluation points, in first-seen order (flat, `dim` each).
    points: Vec<f64>,
    /// Point id by the exact bits of the f32 observation (zero-padded).
    ids: HashMap<[u32; MAX_DIM], usize>,
    /// Per transition: ids of its `s` and `s'`.
    point_of: Vec<(usize, usize)>,
    /// Point id at each position of the evaluation columns.
    order: Vec<usize>,
    /// Number of points when the columns were last rearranged.
    ordered_points: usize,
    /// `eval[k][c][p] = K_v(point_{order[p]}, s_{D_k[c]})`: column `c` of
    /// action `k`, by position.
    eval: Vec<Vec<Vec<f32>>>,
    reservation: Reservation,
}

/// The bytes the caches take for `per_action[k]` transitions of action
/// `k` and `points` evaluation points (distinct states): the σ_v and σ_g
/// matrices (`n_k × n_k` f64 each, a quarter of headroom per side) and the
/// evaluation columns (`n_k × points` f32, a quarter of headroom).
#[must_use]
pub fn estimate_bytes(per_action: &[usize], points: usize) -> u64 {
    let h = |n: usize| n as u64 + n as u64 / 4;
    per_action
        .iter()
        .map(|&n| {
            let matrices = 2 * 8 * h(n).saturating_mul(h(n));
            let eval = 4 * (n as u64).saturating_mul(h(points));
            matrices.saturating_add(eval)
        })
        .fold(0u64, u64::saturating_add)
}

/// The hint of a budget error: the caches grow with the square of the
/// transitions, so `n` transitions needing `need` bytes where `fits` bytes
/// fit means about `n·√(fits/need)` transitions fit.
fn fit_hint(n: usize, need: u64, fits: u64) -> Option<String> {
    let m = (n as f64 * (fits as f64 / need.max(1) as f64).sqrt()).floor();
    Some(format!(
        "at most about {m} transitions fit (raise --memory, or use a shorter log)"
    ))
}

/// About how many rows of a log with its actions evenly used fit in what is
/// left of the memory budget (the caches take about 16.25 N² bytes then).
#[must_use]
pub fn max_log_rows() -> u64 {
    let left = budget::get().saturating_sub(budget::in_use());
    (left as f64 / 16.25).sqrt() as u64
}

/// Checks, before any work, that the caches for every row of a
/// transition log fit in the memory budget (as if the collection rule kept
/// them all, each with two evaluation points).
///
/// # Errors
///
/// A [`BudgetError`] naming the log's rows and how many fit.
pub fn check_log(rows: &[Transition], n_actions: usize) -> Result<(), BudgetError> {
    let mut per_action = vec![0usize; n_actions.max(1)];
    for t in rows {
        if let Some(c) = per_action.get_mut(t.action) {
            *c += 1;
        }
    }
    let n = rows.len();
    let need = estimate_bytes(&per_action, 2 * n);
    budget::check(
        || format!("the kernel caches of a log of {n} rows"),
        need,
        |left| {
            let m = (n as f64 * (left as f64 / need.max(1) as f64).sqrt()).floor();
            Some(format!(
                "a log of at most about {m} rows fits (raise --memory, or use a shorter log)"
            ))
        },
    )
}

impl KernelCache {
    /// An empty cache for observations of dimension `dim` and `n_actions`
    /// actions.
    pub fn new(
        dim: usize,
        n_actions: usize,
        gamma_value: f64,
        gamma_gen: f64,
    ) -> Result<Self, SvmError> {
        let empty = Points::empty(dim)?;
        Ok(Self {
            dim,
            gamma_value,
            gamma_gen,
            value: (0..n_actions)
                .map(|_| KernelMatrix::rbf(&empty, gamma_value))
                .collect::<Result<_, _>>()?,
            gen_: (0..n_actions)
                .map(|_| KernelMatrix::rbf(&empty, gamma_gen))
                .collect::<Result<_, _>>()?,
            points: Vec::new(),
            ids: HashMap::new(),
            point_of: Vec::new(),
            order: Vec::new(),
            ordered_points: 0,
            eval: vec![Vec::new(); n_actions],
            reservation: Reservation::new(),
        })
    }

    /// Incorporates the transitions of `data` added since the last update.
    /// `data` must be the same data set, only grown.
    pub fn update(&mut self, data: &Dataset) -> Result<(), SvmError> {
        let all = data.transitions();
        let old = self.point_of.len();
        if all.len() == old {
            return Ok(());
        }
        // Reserve before anything grows (at most two new points per new
        // transition), so a refusal leaves the caches as they were.
        let per_action: Vec<usize> = (0..data.n_actions())
            .map(|k| data.of_action(k).len())
            .collect();
        let need = estimate_bytes(&per_action, self.n_points() + 2 * (all.len() - old));
        let n = all.len();
        self.reservation.resize(
            need,
            || format!("the kernel caches for {n} transitions"),
            |fits| fit_hint(n, need, fits),
        )?;
        let gamma = self.gamma_value;
        let isa = best_isa();
        let dim = self.dim;
        let old_points = self.n_points();
        for t in &all[old..] {
            let a = self.intern(&t.s);
            let b = self.intern(&t.s2);
            self.point_of.push((a, b));
        }
        // New points take the next positions, in id order.
        self.order.extend(old_points..self.n_points());
        let new_x = &self.points[old_points * dim..];
        let by_position: Vec<f64> = self
            .order
            .iter()
            .flat_map(|&id| &self.points[id * dim..(id + 1) * dim])
            .copied()
            .collect();
        let points = &by_position;
        for k in 0..data.n_actions() {
            let ids = data.of_action(k);
            let old_cols = ids.partition_point(|&i| i < old);
            let new_ids = &ids[old_cols..];
            let mut new_pts = Points::empty(dim)?;
            for &i in new_ids {
                new_pts.push(&to_f64(&all[i].s))?;
            }
            self.value[k].grow(&new_pts)?;
            self.gen_[k].grow(&new_pts)?;
            let eval = &mut self.eval[k];
            // The old columns get the new evaluation points.
            eval.par_iter_mut().enumerate().for_each(|(c, col)| {
                let p = to_f64(&all[ids[c]].s);
                extend_column(isa, col, &p, new_x, gamma);
            });
            // The new columns get every evaluation point.
            let new_cols: Vec<Vec<f32>> = new_ids
                .par_iter()
                .map(|&i| {
                    let p = to_f64(&all[i].s);
                    let mut col = Vec::with_capacity(with_headroom(points.len() / dim));
                    extend_column(isa, &mut col, &p, points, gamma);
                    col
                })
                .collect();
            eval.extend(new_cols);
        }
        Ok(())
    }

    /// The σ_v kernel matrix of action `k`.
    pub fn value_kernel(&self, k: usize) -> &KernelMatrix {
        &self.value[k]
    }

    /// The σ_g kernel matrix of action `k`.
    pub fn gen_kernel(&self, k: usize) -> &KernelMatrix {
        &self.gen_[k]
    }

    /// Column `c` of action `k`'s evaluation cross kernel: `K_v(x, s_c)`
    /// for every evaluation point `x`, by position (see [`Self::order`]).
    pub fn eval_column(&self, k: usize, c: usize) -> &[f32] {
        &self.eval[k][c]
    }

    /// The point id at each position of the evaluation columns.
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// Rearranges the evaluation columns so that points with a larger `key`
    /// come first (`None`, a point in no set, first of all; ties in id
    /// order). With the value indices of the last retraining as the key,
    /// the points still unknown at stage `j` of the next one are, nearly, a
    /// prefix, so the membership test skips most of the rest. Only the
    /// layout changes: every entry keeps its bits, and each decision value
    /// is summed in the same order, so results do not depend on it. `key`
    /// is indexed by point id; ids beyond it count as `None`.
    pub fn reorder(&mut self, key: &[Option<u32>]) {
        let rank = |id: usize| key.get(id).copied().flatten().map_or(u64::MAX, u64::from);
        let mut order: Vec<usize> = (0..self.n_points()).collect();
        order.sort_by(|&a, &b| rank(b).cmp(&rank(a)).then(a.cmp(&b)));
        if order == self.order {
            return;
        }
        let mut position = vec![0usize; self.n_points()];
        for (p, &id) in self.order.iter().enumerate() {
            position[id] = p;
        }
        let from: Vec<usize> = order.iter().map(|&id| position[id]).collect();
        // In place through a scratch buffer per thread: each column keeps
        // its spare capacity for the next growth.
        for cols in &mut self.eval {
            cols.par_iter_mut()
                .for_each_init(Vec::new, |buf: &mut Vec<f32>, col| {
                    buf.clear();
                    buf.extend(from.iter().map(|&p| col[p]));
                    col.copy_from_slice(buf);
                });
        }
        self.order = order;
    }

    /// [`Self::reorder`], but only once the points have grown by a tenth
    /// since the last time: rearranging costs a pass over every column,
    /// while the value indices, and so the best order, change little from
    /// one retraining to the next (the new points wait at the end).
    pub fn refresh_order(&mut self, key: &[Option<u32>]) {
        let n = self.n_points();
        if self.ordered_points == 0 || n >= self.ordered_points + self.ordered_points / 10 {
            self.reorder(key);
            self.ordered_points = n;
        }
    }

    /// Number of distinct evaluation points.
    pub fn n_points(&self) -> usize {
        self.points.len() / self.dim.max(1)
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Ids of the evaluation points of transition `i`'s `s` and `s'`.
    pub fn point_ids(&self, i: usize) -> (usize, usize) {
        self.point_of[i]
    }

    fn intern(&mut self, x: &Obs) -> usize {
        let mut key = [0u32; MAX_DIM];
        for (k, v) in key.iter_mut().zip(x.iter()) {
            *k = v.to_bits();
        }
        let next = self.n_points();
        let id = *self.ids.entry(key).or_insert(next);
        if id == next {
            self.points.extend(x.iter().map(|&v| f64::from(v)));
        }
        id
    }

    /// The σ_g kernel's gamma.
    pub fn gamma_gen(&self) -> f64 {
        self.gamma_gen
    }

    /// The σ_v kernel's gamma.
    pub fn gamma_value(&self) -> f64 {
        self.gamma_value
    }
}
