//! The backups of the sample model: the data's part of each (node,
//! action) backup, kept between value iterations and recomputed where its
//! neighbours or their interpolation nodes changed; shifted successors and
//! their interpolation; the optimism's weighting; the flat table the
//! sweeps read; and, for the tests, the backup at any point.

use rayon::prelude::*;

use super::geometry::{Point, wrap};
use super::neighbors::Nbr;
#[cfg(test)]
use super::neighbors::insert;
use super::{Costs, SampleModel, SlotBackup};
#[cfg(test)]
use crate::learn::dataset::Dataset;

impl SampleModel {
    /// The successor sample `j` predicts for the point `p`: `p` moved as
    /// `s_j` moved (periodic components on the circle).
    pub(super) fn shifted(&self, p: &Point, j: usize) -> Point {
        let (from, to) = self.ends[j];
        let (a, b) = (&self.nodes[from as usize], &self.nodes[to as usize]);
        let mut y = *p;
        for i in 0..self.metric.dim {
            let mut d = b[i] - a[i];
            if self.metric.period[i] > 0.0 {
                d = wrap(d, self.metric.period[i]);
            }
            y[i] += d;
        }
        y
    }

    /// Appends to `out` the entries `(w·u_m, m)` of the value at `y`, a
    /// shifted successor of node `to`: the `shift` nodes `m` nearest to
    /// `y` among `to` and its graph neighbours (ties by node id), with
    /// kernel weights `u_m` summing to one (`to` alone if every weight
    /// vanishes). `scratch` is reused between calls.
    fn interpolate(
        &self,
        y: &Point,
        to: u32,
        w: f64,
        scratch: &mut Vec<(f64, u32)>,
        out: &mut Vec<(f64, u32)>,
    ) {
        scratch.clear();
        scratch.push((self.metric.dist2(y, &self.nodes[to as usize]), to));
        for e in &self.graph[to as usize] {
            scratch.push((
                self.metric.dist2(y, &self.nodes[e.sample as usize]),
                e.sample,
            ));
        }
        let by = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        let n = self.shift.min(scratch.len());
        if n < scratch.len() {
            scratch.select_nth_unstable_by(n - 1, by);
            scratch.truncate(n);
        }
        scratch.sort_unstable_by(by);
        let start = out.len();
        let mut sw = 0.0;
        for &(d2, m) in scratch.iter() {
            let u = libm::exp(-self.gamma * d2);
            sw += u;
            out.push((u, m));
        }
        if sw > 0.0 {
            for e in &mut out[start..] {
                e.0 *= w / sw;
            }
        } else {
            out.truncate(start);
            out.push((w, to));
        }
    }

    /// The data's part of the backup at the point `p` from its neighbour
    /// samples `list` (of one action).
    fn backup(&self, p: &Point, list: &[Nbr]) -> SlotBackup {
        let sw: f64 = list.iter().map(|e| e.w).sum();
        if list.is_empty() || sw <= 0.0 {
            return SlotBackup::default();
        }
        let mut b = SlotBackup {
            sw,
            entries: Vec::with_capacity(list.len() * self.shift.max(1)),
            ..SlotBackup::default()
        };
        let mut scratch = Vec::new();
        for e in list {
            let j = e.sample as usize;
            let (from, to) = self.ends[j];
            let wn = e.w / sw;
            b.cost += wn * self.cost[j];
            if from == to {
                b.blocked += wn;
            }
            if self.terminal[j] {
                b.entries.push((wn, u32::MAX));
            } else if self.shift > 0 {
                let y = self.shifted(p, j);
                self.interpolate(&y, to, wn, &mut scratch, &mut b.entries);
            } else {
                b.entries.push((wn, to));
            }
        }
        b
    }

    /// The factor on a backup's data weights and its constant part for
    /// `c` (without the proximity cost): one virtual sample of weight
    /// `optimism` (in the units of the kernel weights) whose backup is the
    /// best cost-to-go, the data's weights renormalised around it.
    fn weigh(&self, b: &SlotBackup, c: &Costs) -> (f64, f64) {
        let base = b.cost + c.noop * b.blocked;
        if self.optimism > 0.0 {
            let keep = b.sw / (b.sw + self.optimism);
            (keep, keep * base + (1.0 - keep) * c.optimistic)
        } else {
            (1.0, base)
        }
    }

    /// Rebuilds the flat backup table for `c`: the stale slots' data parts
    /// are computed anew (each alone, in parallel, so the table does not
    /// depend on the thread count), the costs applied to every slot.
    pub(super) fn build_table(&mut self, c: &Costs) {
        let n = self.nbrs.len();
        self.slots.resize_with(n, SlotBackup::default);
        let fresh: Vec<(usize, SlotBackup)> = (0..n)
            .into_par_iter()
            .filter(|&slot| self.stale[slot])
            .map(|slot| {
                let x = slot / self.n_actions;
                (slot, self.backup(&self.nodes[x], &self.nbrs[slot]))
            })
            .collect();
        for (slot, b) in fresh {
            self.slots[slot] = b;
            self.stale[slot] = false;
        }
        let mut t = std::mem::take(&mut self.table);
        t.start.clear();
        t.w.clear();
        t.succ.clear();
        t.base.clear();
        for (slot, b) in self.slots.iter().enumerate() {
            t.start.push(t.w.len() as u32);
            if b.sw <= 0.0 {
                t.base.push(f64::NAN);
                continue;
            }
            let (keep, base) = self.weigh(b, c);
            for &(w, y) in &b.entries {
                t.w.push(keep * w);
                t.succ.push(y);
            }
            t.base
                .push(c.proximity * self.prox[slot / self.n_actions] + base);
        }
        t.start.push(t.w.len() as u32);
        self.table = t;
    }

    /// `Q_k(x)` from the table and the current values (`INFINITY` for an
    /// action without samples).
    #[inline]
    pub(super) fn q(&self, x: usize, a: usize, discount: f64) -> f64 {
        let t = &self.table;
        let slot = x * self.n_actions + a;
        let base = t.base[slot];
        if base.is_nan() {
            return f64::INFINITY;
        }
        let (lo, hi) = (t.start[slot] as usize, t.start[slot + 1] as usize);
        let mut s = 0.0;
        for (&w, &y) in t.w[lo..hi].iter().zip(&t.succ[lo..hi]) {
            if y != u32::MAX {
                s += w * self.v[y as usize];
            }
        }
        base + discount * s
    }

    /// `Q_k` at an arbitrary point `p` (not necessarily a node), every
    /// action, from its `k` nearest samples of `data` (the data set the
    /// model was updated with) and the current values: the backup of the
    /// table, without the proximity cost (a node's alone). The tests'
    /// view of the interpolation between nodes.
    #[cfg(test)]
    pub(super) fn q_at(&self, p: &Point, data: &Dataset, c: &Costs) -> Vec<f64> {
        (0..self.n_actions)
            .map(|a| {
                let mut list: Vec<Nbr> = Vec::with_capacity(self.k);
                for &j in data.of_action(a) {
                    let s = &self.nodes[self.ends[j].0 as usize];
                    let _ = insert(
                        &mut list,
                        self.k,
                        self.metric.dist2(p, s),
                        j as u32,
                        self.gamma,
                    );
                }
                let b = self.backup(p, &list);
                if b.sw <= 0.0 {
                    return f64::INFINITY;
                }
                let (keep, base) = self.weigh(&b, c);
                let next: f64 = b
                    .entries
                    .iter()
                    .filter(|&&(_, y)| y != u32::MAX)
                    .map(|&(w, y)| w * self.v[y as usize])
                    .sum();
                base + c.discount * keep * next
            })
            .collect()
    }
}
