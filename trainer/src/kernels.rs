//! Kernel caches that grow with the data set, so a retraining after a trial
//! only computes kernel values that involve the new transitions.
//!
//! Per action `k` (points: the `s` of `D_k`):
//! * a σ_v [`KernelMatrix`] for the value-estimation SVMs `f_{j,k}`,
//! * a σ_g [`KernelMatrix`] for the generalization SVM `g_k`,
//! * the σ_v cross kernel from every evaluation point to the points of `D_k`,
//!   row per evaluation point, where the evaluation points are all `s` and all
//!   `s'` of the data set (`X[2i] = s_i`, `X[2i+1] = s'_i`). The stages need
//!   `f_{j,k}` at exactly these points. It is the largest structure
//!   (`2N × N` entries for `N` transitions) and is read once per stage, so it
//!   is stored in f32 (half the memory traffic; sums are taken in f64).
//!
//! Every entry is computed by the same expression whether it was added now or
//! many trials ago, so a cache grown trial by trial equals one built at once
//! from the same data (tested), and `trainer fit` reproduces `trainer learn`.

use rayon::prelude::*;

use crate::data::{DIM, Dataset};
use crate::svm::{KernelMatrix, Points, SvmError, rbf};

fn to_f64(x: &[f32; DIM]) -> [f64; DIM] {
    x.map(f64::from)
}

/// Grown-on-demand kernels for one data set.
#[derive(Debug, Clone)]
pub struct KernelCache {
    gamma_value: f64,
    gamma_gen: f64,
    /// Transitions already incorporated.
    seen: usize,
    value: Vec<KernelMatrix>,
    gen_: Vec<KernelMatrix>,
    /// `eval[k][x][c] = K_v(X_x, s_{D_k[c]})`.
    eval: Vec<Vec<Vec<f32>>>,
}

impl KernelCache {
    /// An empty cache for `n_actions` actions.
    pub fn new(n_actions: usize, gamma_value: f64, gamma_gen: f64) -> Result<Self, SvmError> {
        let empty = Points::empty(DIM)?;
        Ok(Self {
            gamma_value,
            gamma_gen,
            seen: 0,
            value: (0..n_actions)
                .map(|_| KernelMatrix::rbf(&empty, gamma_value))
                .collect::<Result<_, _>>()?,
            gen_: (0..n_actions)
                .map(|_| KernelMatrix::rbf(&empty, gamma_gen))
                .collect::<Result<_, _>>()?,
            eval: vec![Vec::new(); n_actions],
        })
    }

    /// Incorporates the transitions of `data` added since the last update.
    /// `data` must be the same data set, only grown.
    pub fn update(&mut self, data: &Dataset) -> Result<(), SvmError> {
        let all = data.transitions();
        let old = self.seen;
        if all.len() == old {
            return Ok(());
        }
        let gamma = self.gamma_value;
        for k in 0..data.n_actions() {
            let ids = data.of_action(k);
            let old_cols = ids.partition_point(|&i| i < old);
            let new_ids = &ids[old_cols..];
            let mut new_pts = Points::empty(DIM)?;
            for &i in new_ids {
                new_pts.push(&to_f64(&all[i].s))?;
            }
            self.value[k].grow(&new_pts)?;
            self.gen_[k].grow(&new_pts)?;
            let cols: Vec<[f64; DIM]> = ids.iter().map(|&i| to_f64(&all[i].s)).collect();
            let eval = &mut self.eval[k];
            // New columns on the old rows.
            let new_cols = &cols[old_cols..];
            eval.par_iter_mut().enumerate().for_each(|(x, row)| {
                let p = eval_point(all, x);
                row.extend(new_cols.iter().map(|c| rbf(&p, c, gamma) as f32));
            });
            // New rows (full width).
            let new_rows: Vec<Vec<f32>> = (2 * old..2 * all.len())
                .into_par_iter()
                .map(|x| {
                    let p = eval_point(all, x);
                    cols.iter().map(|c| rbf(&p, c, gamma) as f32).collect()
                })
                .collect();
            eval.extend(new_rows);
        }
        self.seen = all.len();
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

    /// Row `x` of action `k`'s evaluation cross kernel.
    pub fn eval_row(&self, k: usize, x: usize) -> &[f32] {
        &self.eval[k][x]
    }

    /// Number of evaluation points (twice the transitions).
    pub fn n_eval(&self) -> usize {
        2 * self.seen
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

/// Evaluation point `x`: `s` of transition `x/2` if `x` is even, else `s'`.
fn eval_point(all: &[crate::data::Transition], x: usize) -> [f64; DIM] {
    let t = &all[x / 2];
    if x.is_multiple_of(2) {
        to_f64(&t.s)
    } else {
        to_f64(&t.s2)
    }
}
