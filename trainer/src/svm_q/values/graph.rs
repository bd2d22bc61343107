//! The neighbour structure of the sample model, grown as data arrives
//! ([`SampleModel::update`]): the nodes, interned by their exact bits; per
//! (node, action) the sorted list of the nearest samples; with shifted
//! successors the node graph (each node's nearest other nodes); and each
//! node's proximity to blocked moves.

use rayon::prelude::*;

use svrl_core::MAX_DIM;

use super::geometry::Geometry;
use super::neighbors::insert;
use super::{Outcome, SampleModel};
use crate::learn::dataset::Dataset;

impl SampleModel {
    fn intern(&mut self, x: &[f32], g: &Geometry) -> u32 {
        let mut key = [0u32; MAX_DIM];
        for (k, v) in key.iter_mut().zip(x) {
            *k = v.to_bits();
        }
        if let Some(&id) = self.ids.get(&key) {
            return id;
        }
        let id = self.nodes.len() as u32;
        self.nodes.push(g.point(x));
        self.ids.insert(key, id);
        self.is_goal.push(false);
        self.nbrs
            .extend((0..self.n_actions).map(|_| Vec::with_capacity(self.k)));
        if self.shift > 0 {
            self.graph.push(Vec::with_capacity(self.graph_size()));
        }
        self.prox.push(0.0);
        self.v.push(f64::NAN);
        id
    }

    /// Incorporates the transitions of `data` added since the last update
    /// (`data` must be the same data set, only grown; `outcomes` holds the
    /// reward and the terminal flag of each of its transitions). New nodes
    /// start at the cost-to-go `v_init` (terminal nodes at 0).
    pub fn update(&mut self, data: &Dataset, outcomes: &[Outcome], g: &Geometry, v_init: f64) {
        let all = data.transitions();
        let old_t = self.ends.len();
        if all.len() == old_t {
            return;
        }
        let old_nodes = self.nodes.len();
        for (t, o) in all[old_t..].iter().zip(&outcomes[old_t..]) {
            let a = self.intern(&t.s, g);
            let b = self.intern(&t.s2, g);
            self.ends.push((a, b));
            self.cost.push(-f64::from(o.reward));
            self.terminal.push(o.terminated);
            if o.terminated {
                self.is_goal[b as usize] = true;
            }
            if a == b {
                self.blocked.push(self.ends.len() as u32 - 1);
            }
        }
        for (v, &g) in self.v[old_nodes..]
            .iter_mut()
            .zip(&self.is_goal[old_nodes..])
        {
            *v = if g { 0.0 } else { v_init };
        }
        let n_actions = self.n_actions;
        let samples: Vec<&[usize]> = (0..n_actions).map(|k| data.of_action(k)).collect();
        let firsts: Vec<usize> = samples
            .iter()
            .map(|ids| ids.partition_point(|&i| i < old_t))
            .collect();
        let (k, gamma, metric) = (self.k, self.gamma, self.metric);
        let (nodes, ends) = (&self.nodes, &self.ends);
        self.stale.resize(self.nbrs.len(), true);
        self.nbrs
            .par_chunks_mut(n_actions)
            .zip(self.stale.par_chunks_mut(n_actions))
            .enumerate()
            .for_each(|(x, (lists, stale))| {
                let p = &nodes[x];
                for (a, (list, stale)) in lists.iter_mut().zip(stale).enumerate() {
                    let from = if x >= old_nodes { 0 } else { firsts[a] };
                    for &j in &samples[a][from..] {
                        let s = &nodes[ends[j].0 as usize];
                        *stale |= insert(list, k, metric.dist2(p, s), j as u32, gamma);
                    }
                }
            });
        if self.shift > 0 {
            // The node graph: old nodes see the new nodes, new nodes all.
            let kg = self.graph_size();
            let moved: Vec<bool> = self
                .graph
                .par_iter_mut()
                .enumerate()
                .map(|(x, list)| {
                    let from = if x >= old_nodes { 0 } else { old_nodes };
                    let p = &nodes[x];
                    let mut moved = x >= old_nodes;
                    for (m, q) in nodes.iter().enumerate().skip(from) {
                        if m != x {
                            moved |= insert(list, kg, metric.dist2(p, q), m as u32, gamma);
                        }
                    }
                    moved
                })
                .collect();
            // A slot whose samples' successors have new graph neighbours
            // interpolates from other nodes now.
            let (nbrs, terminal) = (&self.nbrs, &self.terminal);
            self.stale
                .par_iter_mut()
                .enumerate()
                .for_each(|(slot, stale)| {
                    if !*stale {
                        *stale = nbrs[slot].iter().any(|e| {
                            let j = e.sample as usize;
                            !terminal[j] && moved[ends[j].1 as usize]
                        });
                    }
                });
        }
        // Proximity: old nodes see the new blocked samples, new nodes all.
        let old_blocked = self.blocked.partition_point(|&j| (j as usize) < old_t);
        let (near, ng, blocked) = (self.near, self.near_gamma, &self.blocked);
        self.prox.par_iter_mut().enumerate().for_each(|(x, p)| {
            let from = if x >= old_nodes { 0 } else { old_blocked };
            for &j in &blocked[from..] {
                let s = &nodes[ends[j as usize].0 as usize];
                let b = libm::exp(-ng * near.dist2(&nodes[x], s));
                if b > *p {
                    *p = b;
                }
            }
        });
    }

    /// Nodes in a node's graph list: the candidates of an interpolation.
    fn graph_size(&self) -> usize {
        2 * self.shift.max(self.k)
    }
}
