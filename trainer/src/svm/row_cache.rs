//! Kernel rows computed on demand into an LRU row cache, for problems whose
//! full matrix is not kept: [`CachedRbf`] (rows from the points) and
//! [`SubsetRows`] (rows of a subset of a [`KernelMatrix`]'s points).

use super::kernel_matrix::{KernelMatrix, KernelRows};
use super::points::Points;
use super::rbf::rbf_row_into;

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
    use crate::test_support::random_points;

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
}
