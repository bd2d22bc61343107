//! Points, the RBF kernel and the kernel-row providers the solver reads.
//!
//! The solver needs one thing from a kernel: row `i` of `K` (the labels are
//! applied on the fly, see [`super::smo`]). Three providers give it, behind
//! the internal [`KernelRows`] trait:
//!
//! * [`KernelMatrix`] — the full `n × n` matrix, built once (in parallel) and
//!   reused by any number of trainings on the same points with different
//!   labels; it can grow as points are appended.
//! * [`CachedRbf`] — rows computed on demand from the points, kept in an LRU
//!   cache of a fixed size in MB, for sets too large for a full matrix.
//! * [`SubsetRows`] — rows of a sub-problem (a subset of a [`KernelMatrix`]'s
//!   points), gathered on demand into the same kind of cache.
//!
//! Every kernel value is computed as `exp(-gamma · Σ_d (x_d − y_d)²)` with the
//! sum in coordinate order, so `K_ij` and `K_ji` are bitwise equal and a grown
//! matrix is bitwise equal to one built from scratch.

use rayon::prelude::*;

use super::params::{SvmError, check_gamma};
use crate::simd::{best_isa, multiversion};

/// `n` points of dimension `dim`, stored row-major. Every coordinate is
/// finite: the constructors check it.
#[derive(Debug, Clone, PartialEq)]
pub struct Points {
    dim: usize,
    data: Vec<f64>,
}

impl Points {
    /// Points of dimension `dim` from a row-major buffer of `n·dim`
    /// coordinates.
    ///
    /// ```
    /// use svrl_trainer::svm::Points;
    /// let p = Points::new(2, vec![0.0, 1.0, 2.0, 3.0])?;
    /// assert_eq!((p.len(), p.dim()), (2, 2));
    /// assert_eq!(p.row(1), &[2.0, 3.0]);
    /// # Ok::<(), svrl_trainer::svm::SvmError>(())
    /// ```
    pub fn new(dim: usize, data: Vec<f64>) -> Result<Points, SvmError> {
        if dim == 0 {
            return Err(SvmError::ZeroDimension);
        }
        if !data.len().is_multiple_of(dim) {
            return Err(SvmError::RaggedData {
                len: data.len(),
                dim,
            });
        }
        check_finite(&data, dim, 0)?;
        Ok(Points { dim, data })
    }

    /// An empty set of points of dimension `dim`, to [`push`](Self::push) to.
    pub fn empty(dim: usize) -> Result<Points, SvmError> {
        Points::new(dim, Vec::new())
    }

    /// Points from rows; all rows must have the same (non-zero) length. An
    /// empty slice has no dimension and is rejected as
    /// [`SvmError::EmptyTrainingSet`].
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Points, SvmError> {
        let dim = rows
            .first()
            .map(|r| r.as_ref().len())
            .ok_or(SvmError::EmptyTrainingSet)?;
        if dim == 0 {
            return Err(SvmError::ZeroDimension);
        }
        let mut data = Vec::with_capacity(dim * rows.len());
        for (index, r) in rows.iter().enumerate() {
            let r = r.as_ref();
            if r.len() != dim {
                return Err(SvmError::DimensionMismatch {
                    index,
                    expected: dim,
                    found: r.len(),
                });
            }
            data.extend_from_slice(r);
        }
        check_finite(&data, dim, 0)?;
        Ok(Points { dim, data })
    }

    /// Append one point.
    pub fn push(&mut self, x: &[f64]) -> Result<(), SvmError> {
        if x.len() != self.dim {
            return Err(SvmError::DimensionMismatch {
                index: self.len(),
                expected: self.dim,
                found: x.len(),
            });
        }
        check_finite(x, self.dim, self.len())?;
        self.data.extend_from_slice(x);
        Ok(())
    }

    /// Append all points of `other` (same dimension).
    pub fn extend(&mut self, other: &Points) -> Result<(), SvmError> {
        if other.dim != self.dim {
            return Err(SvmError::DimensionMismatch {
                index: self.len(),
                expected: self.dim,
                found: other.dim,
            });
        }
        self.data.extend_from_slice(&other.data);
        Ok(())
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.data.len() / self.dim
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Dimension of every point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Point `i`. Panics if `i >= len()`, like slice indexing.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// The row-major coordinate buffer.
    pub fn as_flat(&self) -> &[f64] {
        &self.data
    }

    /// Iterate over the points.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.data.chunks_exact(self.dim)
    }

    /// The points with the given indices, in that order. Panics on an index
    /// out of range.
    pub fn select(&self, indices: &[usize]) -> Points {
        let mut data = Vec::with_capacity(indices.len() * self.dim);
        for &i in indices {
            data.extend_from_slice(self.row(i));
        }
        Points {
            dim: self.dim,
            data,
        }
    }
}

fn check_finite(data: &[f64], dim: usize, first_index: usize) -> Result<(), SvmError> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(p) => Err(SvmError::NonFinitePoint {
            index: first_index + p / dim,
            coord: p % dim,
            value: data[p],
        }),
    }
}

/// Squared Euclidean distance, summed in coordinate order.
#[inline]
pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// `exp(x)` for `x ≤ 0`, branch-free so that loops over it vectorise.
///
/// Range reduction `x = k ln2 + r`, `|r| ≤ ln2/2` (Cody–Waite, fdlibm's
/// split of ln 2), the degree-13 Taylor polynomial of `exp(r)` (truncation
/// error below 1e-17) evaluated by Estrin's scheme (a short dependency
/// chain), and `2^k` assembled in the exponent bits. Relative error below
/// 1e-15 (tested against `f64::exp`; measured 4.3e-16). Results below
/// `exp(-708)` ≈ 3e-308 are flushed to 0. Only IEEE multiplies and adds in a
/// fixed order, no FMA: the same bits whatever vector width the loop is
/// compiled for.
#[inline(always)]
pub(crate) fn exp_neg(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    const LN2_HI: f64 = 0.693_147_180_369_123_8; // 0x3fe62e42fee00000, low 32 bits zero
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10; // 0x3dea39ef35793c76
    const C: [f64; 14] = {
        let mut c = [1.0; 14];
        let mut k = 1;
        while k < 14 {
            c[k] = c[k - 1] / k as f64;
            k += 1;
        }
        c
    };
    let xc = if x < -708.0 { -708.0 } else { x };
    let t = xc * std::f64::consts::LOG2_E + SHIFT;
    let kf = t - SHIFT;
    let r = (xc - kf * LN2_HI) - kf * LN2_LO;
    let (r2, r4) = (r * r, r * r * (r * r));
    let r8 = r4 * r4;
    let q0 = (C[0] + C[1] * r) + r2 * (C[2] + C[3] * r);
    let q1 = (C[4] + C[5] * r) + r2 * (C[6] + C[7] * r);
    let q2 = (C[8] + C[9] * r) + r2 * (C[10] + C[11] * r);
    let q3 = C[12] + C[13] * r;
    let p = (q0 + r4 * q1) + r8 * (q2 + r4 * q3);
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let scale = f64::from_bits((k.wrapping_add(1023) as u64) << 52);
    if x < -708.0 { 0.0 } else { p * scale }
}

/// `exp(-gamma ‖a − b‖²)`.
#[inline]
pub fn rbf(a: &[f64], b: &[f64], gamma: f64) -> f64 {
    exp_neg(-gamma * dist2(a, b))
}

/// The body of [`rbf_row_into`]; inlined into one copy per instruction set.
#[inline(always)]
fn rbf_row_body(x: &[f64], points: &[f64], dim: usize, gamma: f64, out: &mut [f64]) {
    if let &[x0, x1, x2, x3] = x {
        for (o, p) in out.iter_mut().zip(points.chunks_exact(4)) {
            let (d0, d1, d2, d3) = (x0 - p[0], x1 - p[1], x2 - p[2], x3 - p[3]);
            // Same order as `dist2`'s sum: ((0 + d0²) + d1²) + ...
            *o = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3;
        }
    } else {
        for (o, p) in out.iter_mut().zip(points.chunks_exact(dim)) {
            *o = dist2(x, p);
        }
    }
    for o in out.iter_mut() {
        *o = exp_neg(-gamma * *o);
    }
}

multiversion! {
    /// [`rbf_row_into`] with an explicit instruction set (one the CPU lacks
    /// falls back to the baseline copy).
    pub(crate) fn rbf_row_with(
        isa: Isa,
        x: &[f64],
        points: &[f64],
        dim: usize,
        gamma: f64,
        out: &mut [f64],
    ) => rbf_row_body;
}

/// Fill `out[j] = K(x, points[j])` for every point: the squared distances
/// first (a fixed-width loop for the task's 4-D points), then one
/// vectorised pass of [`exp_neg`], compiled for the widest vector unit the
/// CPU has (AVX-512, AVX2 or the baseline; no FMA, so every copy gives the
/// same bits). Bitwise the same as [`rbf`] per entry.
#[inline]
pub(crate) fn rbf_row_into(x: &[f64], points: &[f64], dim: usize, gamma: f64, out: &mut [f64]) {
    rbf_row_with(best_isa(), x, points, dim, gamma, out)
}

/// The cross-kernel `K(a_i, b_j)` as an `a.len() × b.len()` row-major matrix
/// (computed in parallel; deterministic). Dimensions must agree.
pub fn cross_kernel(a: &Points, b: &Points, gamma: f64) -> Result<Vec<f64>, SvmError> {
    check_gamma(gamma)?;
    if a.dim() != b.dim() {
        return Err(SvmError::DimensionMismatch {
            index: 0,
            expected: a.dim(),
            found: b.dim(),
        });
    }
    let nb = b.len();
    let mut out = vec![0.0; a.len() * nb];
    if nb == 0 {
        return Ok(out);
    }
    out.par_chunks_mut(nb)
        .zip(a.as_flat().par_chunks_exact(a.dim()))
        .for_each(|(row, x)| rbf_row_into(x, b.as_flat(), b.dim(), gamma, row));
    Ok(out)
}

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
            points: Points {
                dim: points.dim(),
                data: Vec::new(),
            },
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

const NONE: u32 = u32::MAX;

/// An LRU cache of full kernel rows (`n` f64 each) in a fixed number of
/// slots, at least two.
#[derive(Debug)]
pub(crate) struct RowCache {
    n: usize,
    slots: Vec<f64>,
    /// Slot of each row, or `NONE`.
    slot_of: Vec<u32>,
    /// Row held by each slot, or `NONE`.
    row_of: Vec<u32>,
    /// Doubly linked LRU list over slots; `head` is the least recently used.
    prev: Vec<u32>,
    next: Vec<u32>,
    head: u32,
    tail: u32,
}

impl RowCache {
    /// A cache for rows of length `n` within about `mb` megabytes.
    pub(crate) fn new(n: usize, mb: f64) -> RowCache {
        let bytes_per_row = (n.max(1) * 8) as f64;
        let fit = (mb * 1024.0 * 1024.0 / bytes_per_row).floor();
        let n_slots = if fit.is_finite() { fit as usize } else { n };
        let n_slots = n_slots.clamp(2.min(n.max(1)), n.max(1));
        let s = n_slots as u32;
        RowCache {
            n,
            slots: Vec::new(),
            slot_of: vec![NONE; n],
            row_of: vec![NONE; n_slots],
            prev: (0..s).map(|k| if k == 0 { NONE } else { k - 1 }).collect(),
            next: (0..s)
                .map(|k| if k + 1 == s { NONE } else { k + 1 })
                .collect(),
            head: 0,
            tail: s - 1,
        }
    }

    fn unlink(&mut self, s: u32) {
        let (p, nx) = (self.prev[s as usize], self.next[s as usize]);
        if p == NONE {
            self.head = nx;
        } else {
            self.next[p as usize] = nx;
        }
        if nx == NONE {
            self.tail = p;
        } else {
            self.prev[nx as usize] = p;
        }
    }

    fn push_back(&mut self, s: u32) {
        self.prev[s as usize] = self.tail;
        self.next[s as usize] = NONE;
        if self.tail == NONE {
            self.head = s;
        } else {
            self.next[self.tail as usize] = s;
        }
        self.tail = s;
    }

    /// Make row `i` present (filling it with `fill` if it is not) and most
    /// recently used; return its slot.
    fn fetch(&mut self, i: usize, fill: &mut impl FnMut(usize, &mut [f64])) -> usize {
        let s = self.slot_of[i];
        if s != NONE {
            self.unlink(s);
            self.push_back(s);
            return s as usize;
        }
        let s = self.head;
        self.unlink(s);
        self.push_back(s);
        let old = self.row_of[s as usize];
        if old != NONE {
            self.slot_of[old as usize] = NONE;
        }
        self.row_of[s as usize] = i as u32;
        self.slot_of[i] = s;
        let n = self.n;
        let need = (s as usize + 1) * n;
        if self.slots.len() < need {
            self.slots.resize(need, 0.0);
        }
        fill(i, &mut self.slots[s as usize * n..(s as usize + 1) * n]);
        s as usize
    }

    fn slot(&self, s: usize) -> &[f64] {
        &self.slots[s * self.n..(s + 1) * self.n]
    }

    fn get(&mut self, i: usize, fill: &mut impl FnMut(usize, &mut [f64])) -> &[f64] {
        let s = self.fetch(i, fill);
        self.slot(s)
    }

    fn get_two(
        &mut self,
        i: usize,
        j: usize,
        fill: &mut impl FnMut(usize, &mut [f64]),
    ) -> (&[f64], &[f64]) {
        // Fetching j after i cannot evict i: i is then the most recently
        // used and there are at least two slots.
        let si = self.fetch(i, fill);
        let sj = self.fetch(j, fill);
        (self.slot(si), self.slot(sj))
    }
}

/// RBF rows computed on demand from the points, with an LRU row cache.
#[derive(Debug)]
pub(crate) struct CachedRbf<'a> {
    points: &'a Points,
    gamma: f64,
    cache: RowCache,
}

impl<'a> CachedRbf<'a> {
    pub(crate) fn new(points: &'a Points, gamma: f64, cache_mb: f64) -> CachedRbf<'a> {
        CachedRbf {
            points,
            gamma,
            cache: RowCache::new(points.len(), cache_mb),
        }
    }
}

impl KernelRows for CachedRbf<'_> {
    fn n(&self) -> usize {
        self.points.len()
    }
    fn diag(&self, _i: usize) -> f64 {
        1.0
    }
    fn row(&mut self, i: usize) -> &[f64] {
        let (p, g) = (self.points, self.gamma);
        self.cache.get(i, &mut |r, out| {
            rbf_row_into(p.row(r), p.as_flat(), p.dim(), g, out)
        })
    }
    fn two_rows(&mut self, i: usize, j: usize) -> (&[f64], &[f64]) {
        let (p, g) = (self.points, self.gamma);
        self.cache.get_two(i, j, &mut |r, out| {
            rbf_row_into(p.row(r), p.as_flat(), p.dim(), g, out)
        })
    }
}

/// Rows of the sub-problem on `indices` of a [`KernelMatrix`], gathered on
/// demand into an LRU row cache.
#[derive(Debug)]
pub(crate) struct SubsetRows<'a> {
    kernel: &'a KernelMatrix,
    indices: &'a [usize],
    cache: RowCache,
}

impl<'a> SubsetRows<'a> {
    /// `indices` must be in range and distinct (checked by the caller).
    pub(crate) fn new(kernel: &'a KernelMatrix, indices: &'a [usize], cache_mb: f64) -> Self {
        SubsetRows {
            kernel,
            indices,
            cache: RowCache::new(indices.len(), cache_mb),
        }
    }
}

fn gather(kernel: &KernelMatrix, indices: &[usize], r: usize, out: &mut [f64]) {
    let row = kernel.row(indices[r]);
    for (o, &c) in out.iter_mut().zip(indices) {
        *o = row[c];
    }
}

impl KernelRows for SubsetRows<'_> {
    fn n(&self) -> usize {
        self.indices.len()
    }
    fn diag(&self, i: usize) -> f64 {
        self.kernel.diag(self.indices[i])
    }
    fn row(&mut self, i: usize) -> &[f64] {
        let (k, idx) = (self.kernel, self.indices);
        self.cache.get(i, &mut |r, out| gather(k, idx, r, out))
    }
    fn two_rows(&mut self, i: usize, j: usize) -> (&[f64], &[f64]) {
        let (k, idx) = (self.kernel, self.indices);
        self.cache
            .get_two(i, j, &mut |r, out| gather(k, idx, r, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Isa;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg32;

    fn random_points(n: usize, dim: usize, seed: u64) -> Points {
        let mut rng = Pcg32::seed_from_u64(seed);
        let data = (0..n * dim).map(|_| rng.random_range(-2.0..2.0)).collect();
        Points::new(dim, data).unwrap()
    }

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

    #[test]
    fn cached_and_subset_rows_match_the_full_matrix() {
        let pts = random_points(60, 4, 4);
        let k = KernelMatrix::rbf(&pts, 2.0).unwrap();
        // A tiny cache (a few rows) forces evictions.
        let mut c = CachedRbf::new(&pts, 2.0, 60.0 * 8.0 * 3.0 / (1024.0 * 1024.0));
        let idx: Vec<usize> = (0..60).rev().step_by(2).collect();
        let mut s = SubsetRows::new(&k, &idx, 1e-6);
        for (i, j) in [(0, 1), (5, 7), (0, 59), (33, 2), (0, 1), (12, 12 + 1)] {
            let (a, b) = c.two_rows(i, j);
            assert_eq!(a, k.row(i));
            assert_eq!(b, k.row(j));
            assert_eq!(c.row(j), k.row(j));
            let (i, j) = (i % 30, (j + 3) % 30);
            let want: Vec<f64> = idx.iter().map(|&c| k.get(idx[i], c)).collect();
            assert_eq!(s.row(i), want.as_slice());
            if i != j {
                let (a, _) = s.two_rows(i, j);
                assert_eq!(a, want.as_slice());
            }
        }
    }

    #[test]
    fn points_constructors_check_their_input() {
        assert!(matches!(
            Points::new(0, vec![]),
            Err(SvmError::ZeroDimension)
        ));
        assert!(matches!(
            Points::new(3, vec![1.0; 4]),
            Err(SvmError::RaggedData { len: 4, dim: 3 })
        ));
        assert!(matches!(
            Points::new(2, vec![0.0, 1.0, f64::NAN, 0.0]),
            Err(SvmError::NonFinitePoint {
                index: 1,
                coord: 0,
                ..
            })
        ));
        assert!(matches!(
            Points::from_rows(&[vec![0.0, 1.0], vec![1.0]]),
            Err(SvmError::DimensionMismatch {
                index: 1,
                expected: 2,
                found: 1
            })
        ));
        assert!(matches!(
            Points::from_rows::<Vec<f64>>(&[]),
            Err(SvmError::EmptyTrainingSet)
        ));
        let mut p = Points::empty(2).unwrap();
        assert!(p.is_empty());
        p.push(&[1.0, 2.0]).unwrap();
        assert!(matches!(
            p.push(&[f64::INFINITY, 0.0]),
            Err(SvmError::NonFinitePoint {
                index: 1,
                coord: 0,
                ..
            })
        ));
        assert!(p.push(&[1.0]).is_err());
        assert_eq!(p.len(), 1);
    }

    #[test]
    fn exp_neg_is_accurate() {
        let mut rng = Pcg32::seed_from_u64(7);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let x: f64 = match k % 3 {
                0 => rng.random_range(-1.0..0.0),
                1 => rng.random_range(-50.0..0.0),
                _ => rng.random_range(-708.0..0.0),
            };
            let (a, b) = (exp_neg(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-15, "max relative error {worst}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-0.0), 1.0);
        assert_eq!(exp_neg(-709.0), 0.0);
        assert_eq!(exp_neg(f64::NEG_INFINITY), 0.0);
        assert!((exp_neg(-1.0) - std::f64::consts::E.recip()).abs() < 1e-16);
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let pts = random_points(1003, 4, 8);
        let p5 = random_points(301, 5, 9);
        let mut isas = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        isas.extend([Isa::Avx2, Isa::Avx512]);
        for (p, gamma) in [(&pts, 5.5), (&p5, 0.01), (&pts, 1e6)] {
            let mut want = vec![0.0; p.len()];
            for (j, o) in want.iter_mut().enumerate() {
                *o = rbf(p.row(7), p.row(j), gamma);
            }
            for &isa in &isas {
                let mut got = vec![0.0; p.len()];
                rbf_row_with(isa, p.row(7), p.as_flat(), p.dim(), gamma, &mut got);
                assert_eq!(got, want, "{isa:?}");
            }
        }
    }

    #[test]
    fn cross_kernel_matches_pointwise() {
        let a = random_points(7, 4, 5);
        let b = random_points(9, 4, 6);
        let k = cross_kernel(&a, &b, 3.0).unwrap();
        for i in 0..7 {
            for j in 0..9 {
                assert_eq!(k[i * 9 + j], rbf(a.row(i), b.row(j), 3.0));
            }
        }
    }
}
