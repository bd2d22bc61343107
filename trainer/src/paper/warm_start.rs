//! The solutions one retraining hands to the next: every value stage's SVM
//! and every `g_k`, by position in `D_k`, so that a retraining on grown data
//! starts from the previous one (points appended since start at 0).

use crate::svm::Solution;

/// One value SVM of a retraining, to warm-start a later one: its solution
/// (alphas and gradient, by position in `D_k`) and its labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Trained {
    /// The solution.
    pub solution: Solution,
    /// Its labels.
    pub labels: Vec<i8>,
}

/// The solutions of one retraining's SVMs, to warm-start the next.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WarmStart {
    /// `value[j][k]`: the SVM of action `k` at stage `j` (`None`: not
    /// trained, no data).
    pub value: Vec<Vec<Option<Trained>>>,
    /// `gen_[k]`: the alphas of `g_k` by position in `D_k`, zero for
    /// transitions left out of its training set.
    pub gen_: Vec<Option<Vec<f64>>>,
}

impl WarmStart {
    /// `alpha` extended with zeros to `n` points (a warm start for a data
    /// set that grew), or `None` if there is none or it is longer.
    pub(super) fn extended(alpha: Option<&Vec<f64>>, n: usize) -> Option<Vec<f64>> {
        let a = alpha?;
        (a.len() <= n).then(|| {
            let mut w = a.clone();
            w.resize(n, 0.0);
            w
        })
    }

    /// The SVM of stage `j`, action `k`, if it has at most `n` points.
    pub(super) fn value_at(&self, j: usize, k: usize, n: usize) -> Option<&Trained> {
        self.value
            .get(j)?
            .get(k)?
            .as_ref()
            .filter(|t| t.labels.len() <= n)
    }
}
