//! The precomputed, growable kernel matrix, and [`KernelRows`]: what the
//! solver reads from any kernel (LIBSVM's `QMatrix`: size, diagonal, rows).
//!
//! [`KernelMatrix`] holds the full `n × n` matrix, built once (in parallel)
//! and reused by any number of trainings on the same points with different
//! labels; it can grow as points are appended. The other providers of
//! [`KernelRows`], computing rows on demand into an LRU cache, are in
//! [`super::row_cache`].

use rayon::prelude::*;

use super::error::SvmError;
use super::params::check_gamma;
use super::points::Points;
use super::rbf::rbf_row_into;

/// Capacity for `n` entries that are about to grow: a quarter more, so a
/// retraining after a trial usually finds room for its new points (kernel
/// matrices here, evaluation columns in `kernels`).
pub(crate) fn with_headroom(n: usize) -> usize {
    n + n / 4
}

/// A precomputed RBF kernel matrix `K_ij = exp(-gamma ‖x_i − x_j‖²)` over a
/// point set, reusable across trainings with any labels (the solver applies
/// `y_i y_j` on the fly) and growable by appending points.
///
/// Memory is `8·cap²` bytes for a capacity `cap` of `1.25·n` after a
/// growth (50 MB at n = 2000). Rows are stored with that stride so that
/// [`grow`](Self::grow) only computes the new rows and columns and seldom
/// moves the old ones.
///
/// ```
/// use svrl_trainer::svm::{KernelMatrix, Points};
/// let mut pts = Points::from_rows(&[[0.0, 0.0], [1.0, 0.0]])?;
/// let mut k = KernelMatrix::rbf(&pts, 0.5)?;
/// k.grow(&Points::from_rows(&[[0.0, 2.0]])?)?; // only the new point
/// pts.push(&[0.0, 2.0])?;
/// assert_eq!(k, KernelMatrix::rbf(&pts, 0.5)?);
/// assert_eq!(k.get(0, 2), (-0.5f64 * 4.0).exp());
/// # Ok::<(), svrl_trainer::svm::SvmError>(())
/// ```
#[derive(Debug, Clone)]
pub struct KernelMatrix {
    gamma: f64,
    points: Points,
    /// Row stride; `cap >= n`.
    cap: usize,
    /// `cap × cap` buffer; entries outside `n × n` are unused.
    data: Vec<f64>,
    /// `K_ii`, apart: the solver reads the whole diagonal at every solve,
    /// one cache line per row in `data`.
    diag: Vec<f64>,
}

impl PartialEq for KernelMatrix {
    /// Same gamma, same points, same `n × n` entries (capacity is ignored).
    fn eq(&self, other: &Self) -> bool {
        self.gamma == other.gamma
            && self.points == other.points
            && (0..self.len()).all(|i| self.row(i) == other.row(i))
    }
}

impl KernelMatrix {
    /// Build the matrix for `points` (in parallel with rayon).
    pub fn rbf(points: &Points, gamma: f64) -> Result<KernelMatrix, SvmError> {
        check_gamma(gamma)?;
        let mut k = KernelMatrix {
            gamma,
            points: Points::empty(points.dim())?,
            cap: 0,
            data: Vec::new(),
            diag: Vec::new(),
        };
        k.grow(points)?;
        Ok(k)
    }

    /// Append `new_points` (only the new ones, not the old set again):
    /// computes the new rows and columns, keeps the old entries. The result
    /// equals, bitwise, a matrix built from scratch on old + new points.
    pub fn grow(&mut self, new_points: &Points) -> Result<(), SvmError> {
        if new_points.dim() != self.points.dim() {
            return Err(SvmError::DimensionMismatch {
                index: self.len(),
                expected: self.points.dim(),
                found: new_points.dim(),
            });
        }
        let old_n = self.len();
        let n = old_n + new_points.len();
        if n == old_n {
            return Ok(());
        }
        if n > self.cap {
            // Grow the capacity by half again (amortised O(n²) copying in
            // total) and move the old rows to the new stride. Nothing is
            // changed if the allocation fails.
            // Spare capacity, so that a matrix built at once (as `trainer
            // fit` and a first retraining do) takes the next few growths
            // without moving.
            let new_cap = with_headroom(n).max(self.cap + self.cap / 2);
            let too_large = || SvmError::KernelTooLarge { n };
            let len = new_cap.checked_mul(new_cap).ok_or_else(too_large)?;
            let mut data = Vec::new();
            data.try_reserve_exact(len).map_err(|_| too_large())?;
            data.resize(len, 0.0);
            if old_n > 0 {
                data.par_chunks_mut(new_cap)
                    .zip(self.data.par_chunks(self.cap))
                    .take(old_n)
                    .for_each(|(dst, src)| dst[..old_n].copy_from_slice(&src[..old_n]));
            }
            self.data = data;
            self.cap = new_cap;
        }
        self.points.extend(new_points)?;
        let (dim, gamma, cap) = (self.points.dim(), self.gamma, self.cap);
        let pts = self.points.as_flat();
        // New rows, full width (old and new columns).
        self.data[old_n * cap..n * cap]
            .par_chunks_mut(cap)
            .zip(pts[old_n * dim..].par_chunks_exact(dim))
            .for_each(|(row, x)| rbf_row_into(x, pts, dim, gamma, &mut row[..n]));
        let data = &self.data;
        self.diag.extend((old_n..n).map(|t| data[t * cap + t]));
        // New columns of the old rows: copy from the new rows (symmetric).
        let (old_rows, new_rows) = self.data.split_at_mut(old_n * cap);
        old_rows
            .par_chunks_mut(cap)
            .enumerate()
            .for_each(|(i, row)| {
                for (t, v) in row[old_n..n].iter_mut().enumerate() {
                    *v = new_rows[t * cap + i];
                }
            });
        Ok(())
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the matrix has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The kernel width it was built with.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The points it was built on (old and grown ones, in order).
    pub fn points(&self) -> &Points {
        &self.points
    }

    /// Row `i` (`n` entries). Panics if `i >= len()`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.len();
        assert!(i < n, "kernel row {i} out of range (n = {n})");
        &self.data[i * self.cap..i * self.cap + n]
    }

    /// Entry `K_ij`. Panics if out of range.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.row(i)[j]
    }

    /// `K_ii`. Panics if `i >= len()`.
    pub fn diag(&self, i: usize) -> f64 {
        self.diag[i]
    }
}

/// What the solver needs from a kernel: its size, its diagonal and its rows.
pub(crate) trait KernelRows {
    /// Number of points.
    fn n(&self) -> usize;
    /// `K_ii`.
    fn diag(&self, i: usize) -> f64;
    /// Row `i`.
    fn row(&mut self, i: usize) -> &[f64];
    /// Rows `i` and `j` at once (`i != j`).
    fn two_rows(&mut self, i: usize, j: usize) -> (&[f64], &[f64]);
}

impl KernelRows for &KernelMatrix {
    fn n(&self) -> usize {
        self.len()
    }
    fn diag(&self, i: usize) -> f64 {
        KernelMatrix::diag(self, i)
    }
    fn row(&mut self, i: usize) -> &[f64] {
        KernelMatrix::row(self, i)
    }
    fn two_rows(&mut self, i: usize, j: usize) -> (&[f64], &[f64]) {
        (KernelMatrix::row(self, i), KernelMatrix::row(self, j))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::svm::rbf::rbf;
    use crate::test_support::random_points;

    #[test]
    fn grown_matrix_equals_one_built_from_scratch() {
        let all = random_points(157, 4, 1);
        let full = KernelMatrix::rbf(&all, 5.5).unwrap();
        let mut k = KernelMatrix::rbf(&all.select(&(0..3).collect::<Vec<_>>()), 5.5).unwrap();
        let mut start = 3;
        for step in [1, 10, 2, 40, 100, 1] {
            let end = (start + step).min(all.len());
            let idx: Vec<usize> = (start..end).collect();
            k.grow(&all.select(&idx)).unwrap();
            start = end;
        }
        assert_eq!(k.len(), all.len());
        assert_eq!(k, full);
        for i in 0..k.len() {
            assert_eq!(k.get(i, i), 1.0);
            for j in 0..k.len() {
                assert_eq!(k.get(i, j).to_bits(), k.get(j, i).to_bits());
                assert_eq!(k.get(i, j), rbf(all.row(i), all.row(j), 5.5));
            }
        }
    }

    #[test]
    fn grow_rejects_other_dimension_and_empty_grow_is_noop() {
        let a = random_points(5, 4, 2);
        let mut k = KernelMatrix::rbf(&a, 1.0).unwrap();
        let before = k.clone();
        k.grow(&Points::empty(4).unwrap()).unwrap();
        assert_eq!(k, before);
        assert!(matches!(
            k.grow(&random_points(2, 3, 3)),
            Err(SvmError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            KernelMatrix::rbf(&a, -1.0),
            Err(SvmError::InvalidGamma(_))
        ));
    }
}
