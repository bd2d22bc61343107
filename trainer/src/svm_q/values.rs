//! Value estimation of the `svm-q` mode: value iteration on the collected
//! transitions, treated as a sample model of the task (kernel-based RL,
//! Ormoneit & Sen 2002).
//!
//! States are the distinct observations among every `s` and `s'` of the
//! data (*nodes*, interned by their exact bits). For a node `x` and an
//! action `k`, `N_k(x)` are the `neighbors` samples of `D_k` whose `s` is
//! nearest to `x` in the neighbour metric, with weights
//! `w_j = exp(−d(x, s_j)² / (2σ_v²))`. The discounted cost-to-go of taking
//! `k` at `x` is the weighted average of their one-step backups:
//!
//! ```text
//! Q_k(x) = ρ·b(x) + Σ_{j ∈ N_k(x)} w_j (1 + η·[s'_j = s_j] + γ·V(s'_j)) / Σ w_j
//! V(x)   = min_k Q_k(x),      V(goal) = 0
//! ```
//!
//! * With shifted successors (`shift_neighbors` > 0), `V(s'_j)` is replaced
//!   by `V̂(x + (s'_j − s_j))`: the sample predicts that `x` moves as `s_j`
//!   moved, and the value there is interpolated from the `shift_neighbors`
//!   nodes nearest to it (kernel weights of width σ_v, summing to one),
//!   looked for among `s'_j` and its nearest nodes (a node graph kept
//!   beside the neighbour lists). Plain successors are off by the distance
//!   between `x` and `s_j` at every step; shifted ones are exact for a
//!   task whose moves change smoothly with the state. The weights stay
//!   positive and sum to one, so the operator below stays a contraction.
//! * `η` (`noop_penalty`) is added to a sample whose observation did not
//!   change: a blocked move. A blocked move is never part of a shortest
//!   path, so `η` does not change which paths are shortest; it makes one
//!   blocked sample weigh against the free ones around it, so the estimate
//!   does not average a wall away.
//! * `b(x) = max_j exp(−d_b(x, s_j)² / (2σ_b²))` over the blocked samples
//!   `j` is the state's proximity to where moves were blocked, in a metric
//!   `d_b` of its own (by default the distances `d1`, `d2` alone, so by
//!   position); `ρ` (`proximity_cost`) makes states there dearer, so that
//!   paths keep a margin from the obstacle instead of grazing the shell
//!   where blocked and free moves lie side by side, which no smooth model
//!   of the deployed kind resolves.
//!
//! The weights are positive and sum to one and `γ < 1`, so the operator is
//! a contraction with one fixed point, found by Gauss–Seidel sweeps in
//! order of increasing value, warm-started from the previous values.
//!
//! The neighbour metric weighs angle differences (taken on the circle) by
//! `angle_scale` against distance differences. Neighbour lists grow with
//! the data: after new samples arrive, each old node only checks the new
//! ones, each new node all of them. Lists are ordered by (distance, sample
//! index), so they do not depend on the order candidates were offered in;
//! the per-node work is split over threads but each node's result is
//! computed alone, so nothing depends on the thread count. The data's part
//! of each (node, action) backup is kept between value iterations and
//! recomputed only where the neighbours or their interpolation nodes
//! changed.

use std::collections::HashMap;

use rayon::prelude::*;

use svrl_core::MAX_DIM;

use crate::method::Dataset;

/// A node's coordinates: the observation in the metric's units, zero past
/// the dimension.
pub type Point = [f64; MAX_DIM];

/// Wraps a difference of a component with period `p` into [−p/2, p/2].
#[inline]
fn wrap(d: f64, p: f64) -> f64 {
    let half = 0.5 * p;
    if d > half {
        d - p
    } else if d < -half {
        d + p
    } else {
        d
    }
}

/// A squared distance on points: per component a weight and, for a
/// periodic component, its period (0: not periodic), in the points' units.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Metric {
    dim: usize,
    weight: Point,
    period: Point,
}

impl Metric {
    #[inline]
    fn dist2(&self, a: &Point, b: &Point) -> f64 {
        let mut s = 0.0;
        for i in 0..self.dim {
            let mut d = a[i] - b[i];
            if self.period[i] > 0.0 {
                d = wrap(d, self.period[i]);
            }
            d *= self.weight[i];
            s += d * d;
        }
        s
    }
}

/// How the observations of a task are compared: the unit of each
/// component and which components are periodic. Derived from the world's
/// declared bounds ([`Geometry::of`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Per component: the multiplier that puts an observation into the
    /// metric's units (1 for raw units).
    pub scale: Vec<f64>,
    /// Per component: its period in raw units, if it is periodic.
    pub period: Vec<Option<f64>>,
}

impl Geometry {
    /// The geometry of a task with these declared bounds (`None`: not
    /// declared) and `dim` components. With `normalize`, each component
    /// with finite bounds is measured in units of its range `high − low`,
    /// so that one set of widths suits every task; otherwise (and for a
    /// component without bounds) in raw units. A periodic component is
    /// compared on the circle of period `high − low`; a period that is 2π
    /// to f32 precision is taken as exactly 2π (angles).
    pub fn of(bounds: &[Option<svrl_core::world::Bounds>], dim: usize, normalize: bool) -> Self {
        let mut scale = vec![1.0; dim];
        let mut period = vec![None; dim];
        for (i, b) in bounds.iter().take(dim).enumerate() {
            let Some(b) = b else { continue };
            let range = f64::from(b.high) - f64::from(b.low);
            if !(range.is_finite() && range > 0.0) {
                continue;
            }
            if normalize {
                // The f32 the model file records, so that the learner's
                // points are the chip's.
                scale[i] = f64::from((1.0 / range) as f32);
            }
            if b.periodic {
                let tau = std::f64::consts::TAU;
                period[i] = Some(if (range - tau).abs() < 1e-6 {
                    tau
                } else {
                    range
                });
            }
        }
        Self { scale, period }
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.scale.len()
    }

    /// `x` in the metric's units.
    pub fn point(&self, x: &[f32]) -> Point {
        let mut p = [0.0; MAX_DIM];
        for ((p, &x), &u) in p.iter_mut().zip(x).zip(&self.scale) {
            // In f32, as the model evaluates it (exact for a scale of 1).
            *p = f64::from(x * u as f32);
        }
        p
    }

    /// Whether every component is in raw units.
    pub fn is_raw(&self) -> bool {
        self.scale.iter().all(|&u| u == 1.0)
    }

    /// The metric that weighs periodic components by `periodic_weight`
    /// (and compares them on the circle if `wrap`), the others by 1.
    fn metric(&self, wrap: bool, periodic_weight: f64) -> Metric {
        let mut m = Metric {
            dim: self.dim(),
            weight: [1.0; MAX_DIM],
            period: [0.0; MAX_DIM],
        };
        for (i, p) in self.period.iter().enumerate() {
            if let Some(p) = p {
                m.weight[i] = periodic_weight;
                if wrap {
                    m.period[i] = p * self.scale[i];
                }
            }
        }
        m
    }
}

/// The settings of a [`SampleModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelSettings {
    /// Neighbour samples per action.
    pub neighbors: usize,
    /// Kernel width σ_v of the weights, in the neighbour metric.
    pub sigma: f64,
    /// Compare periodic components on the circle.
    pub wrap: bool,
    /// Weight of a periodic component's difference against the others'.
    pub angle_scale: f64,
    /// Kernel width σ_b of the proximity to blocked moves.
    pub blocked_sigma: f64,
    /// Weight of periodic components in the proximity metric.
    pub blocked_angle_scale: f64,
    /// Optimism: the weight of one virtual sample per action whose backup
    /// is the best possible cost-to-go, so that a state far from every
    /// sample of an action looks good for it until it is tried (0: off).
    pub optimism: f64,
    /// Shifted successors: a neighbour sample `(s_j, k, s'_j)` predicts the
    /// successor `x + (s'_j − s_j)` of `x`, whose value is interpolated from
    /// this many nodes nearest to it (0: the sample's own successor `s'_j`,
    /// plain kernel-based RL).
    pub shift_neighbors: usize,
}

/// The terms of the backup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Costs {
    /// Discount γ ∈ (0, 1).
    pub discount: f64,
    /// η: added to the backup of a blocked move (one whose observation
    /// did not change).
    pub noop: f64,
    /// ρ: added at a state, times its proximity to blocked moves.
    pub proximity: f64,
    /// The best cost-to-go of the task (the backup of the optimism's
    /// virtual sample).
    pub optimistic: f64,
}

/// What a transition gave: its reward and whether `s'` is terminal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The reward.
    pub reward: f32,
    /// `s'` is a terminal state (the goal or a failure).
    pub terminated: bool,
}

impl Outcome {
    /// A goal-reaching task's step: reward −1, terminal at the goal.
    pub fn goal_task(goal: bool) -> Self {
        Self {
            reward: svrl_core::world::STEP_REWARD,
            terminated: goal,
        }
    }
}

/// One neighbour sample of a node.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Nbr {
    d2: f64,
    sample: u32,
    w: f64,
}

/// The backups in flat form for the sweeps: per node and action a range
/// of `(weight, successor)` entries and the sums that do not change.
#[derive(Debug, Clone, Default)]
struct Table {
    /// Start of each (node, action) range in `w`/`succ`; one more entry.
    start: Vec<u32>,
    /// Normalised weight of each entry.
    w: Vec<f64>,
    /// Successor node (`u32::MAX`: the goal, value 0).
    succ: Vec<u32>,
    /// Per (node, action): the constant part of `Q` (the step, blocked and
    /// proximity costs), `NAN` for an action without samples.
    base: Vec<f64>,
}

/// The sample model: nodes, neighbour lists and values.
#[derive(Debug, Clone)]
pub struct SampleModel {
    n_actions: usize,
    k: usize,
    gamma: f64,
    metric: Metric,
    near: Metric,
    near_gamma: f64,
    optimism: f64,
    shift: usize,
    nodes: Vec<Point>,
    ids: HashMap<[u32; MAX_DIM], u32>,
    /// Per transition: node of `s`, node of `s'`.
    ends: Vec<(u32, u32)>,
    /// Per transition: its cost (minus its reward).
    cost: Vec<f64>,
    /// Per transition: `s'` is terminal (no value beyond it).
    terminal: Vec<bool>,
    /// Per node: the `s'` of a terminal transition (value 0, never iterated).
    is_goal: Vec<bool>,
    /// Per node and action: up to `k` neighbours, sorted.
    nbrs: Vec<Vec<Nbr>>,
    /// With shifted successors, per node: its nearest other nodes, sorted
    /// (`sample` holds the node id); where a shifted successor's
    /// interpolation nodes are looked for.
    graph: Vec<Vec<Nbr>>,
    /// Samples that left the observation unchanged (blocked moves).
    blocked: Vec<u32>,
    /// Per node: proximity to blocked moves, in [0, 1].
    prox: Vec<f64>,
    /// Per node: the cost-to-go estimate.
    v: Vec<f64>,
    /// Per (node, action): its backup's parts that depend on the data
    /// alone, kept between tables.
    slots: Vec<SlotBackup>,
    /// Per (node, action): its neighbours or their interpolation nodes
    /// changed since `slots` was computed.
    stale: Vec<bool>,
    table: Table,
}

/// The parts of one (node, action) backup that depend on the data alone.
#[derive(Debug, Clone, Default)]
struct SlotBackup {
    /// Sum of the neighbours' kernel weights (0: no samples).
    sw: f64,
    /// Weighted mean cost of the samples.
    cost: f64,
    /// Weighted share of blocked samples.
    blocked: f64,
    /// `(weight, successor)` entries, weights summing to one (`u32::MAX`:
    /// a terminal state, value 0).
    entries: Vec<(f64, u32)>,
}

/// What one value iteration did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// Sweeps over the nodes.
    pub sweeps: usize,
    /// Largest change of a value in the last sweep.
    pub last_change: f64,
}

impl SampleModel {
    /// An empty model for `n_actions` actions of a task of geometry `g`.
    pub fn new(n_actions: usize, g: &Geometry, s: ModelSettings) -> Self {
        Self {
            n_actions,
            k: s.neighbors,
            gamma: 1.0 / (2.0 * s.sigma * s.sigma),
            metric: g.metric(s.wrap, s.angle_scale),
            near: g.metric(s.wrap, s.blocked_angle_scale),
            near_gamma: 1.0 / (2.0 * s.blocked_sigma * s.blocked_sigma),
            optimism: s.optimism,
            shift: s.shift_neighbors,
            nodes: Vec::new(),
            ids: HashMap::new(),
            ends: Vec::new(),
            cost: Vec::new(),
            terminal: Vec::new(),
            is_goal: Vec::new(),
            nbrs: Vec::new(),
            graph: Vec::new(),
            blocked: Vec::new(),
            prox: Vec::new(),
            v: Vec::new(),
            slots: Vec::new(),
            stale: Vec::new(),
            table: Table::default(),
        }
    }

    /// Sets the optimism's weight (0: off) for the next iteration.
    pub fn set_optimism(&mut self, optimism: f64) {
        self.optimism = optimism;
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// The node of transition `i`'s `s`.
    pub fn node_of_s(&self, i: usize) -> usize {
        self.ends[i].0 as usize
    }

    /// A node's coordinates.
    pub fn node(&self, id: usize) -> &Point {
        &self.nodes[id]
    }

    /// A node's current cost-to-go.
    pub fn value(&self, id: usize) -> f64 {
        self.v[id]
    }

    /// A node's proximity to blocked moves, in [0, 1].
    pub fn proximity(&self, id: usize) -> f64 {
        self.prox[id]
    }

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

    /// The successor sample `j` predicts for the point `p`: `p` moved as
    /// `s_j` moved (periodic components on the circle).
    fn shifted(&self, p: &Point, j: usize) -> Point {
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
    fn build_table(&mut self, c: &Costs) {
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
    fn q(&self, x: usize, a: usize, discount: f64) -> f64 {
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

    /// `Q_k(x)` for every action at node `x` with the current values
    /// (`f64::INFINITY` for an action without samples). Valid after
    /// [`SampleModel::iterate`].
    pub fn q_all(&self, x: usize, c: &Costs) -> Vec<f64> {
        (0..self.n_actions)
            .map(|a| self.q(x, a, c.discount))
            .collect()
    }

    /// `Q_k` at an arbitrary point `p` (not necessarily a node), every
    /// action, from its `k` nearest samples of `data` (the data set the
    /// model was updated with) and the current values: the backup of the
    /// table, without the proximity cost (a node's alone).
    pub fn q_at(&self, p: &Point, data: &Dataset, c: &Costs) -> Vec<f64> {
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

    /// Value iteration to `tol` or `max_sweeps`: Gauss–Seidel in order of
    /// increasing value (re-sorted before every sweep; ties by node id).
    pub fn iterate(&mut self, c: &Costs, tol: f64, max_sweeps: usize) -> Iteration {
        self.build_table(c);
        let mut order: Vec<u32> = (0..self.nodes.len() as u32)
            .filter(|&x| !self.is_goal[x as usize])
            .collect();
        let mut it = Iteration {
            sweeps: 0,
            last_change: 0.0,
        };
        while it.sweeps < max_sweeps {
            order.sort_by(|&a, &b| {
                self.v[a as usize]
                    .total_cmp(&self.v[b as usize])
                    .then(a.cmp(&b))
            });
            let mut change = 0.0f64;
            for &x in &order {
                let x = x as usize;
                let mut best = f64::INFINITY;
                for a in 0..self.n_actions {
                    let q = self.q(x, a, c.discount);
                    if q < best {
                        best = q;
                    }
                }
                if best.is_finite() {
                    change = change.max((best - self.v[x]).abs());
                    self.v[x] = best;
                }
            }
            it.sweeps += 1;
            it.last_change = change;
            if change < tol {
                break;
            }
        }
        it
    }
}

/// Inserts sample `j` at squared distance `d2` into the sorted `list` of
/// at most `k` entries; whether it went in.
#[inline]
fn insert(list: &mut Vec<Nbr>, k: usize, d2: f64, j: u32, gamma: f64) -> bool {
    let before = |n: &Nbr| n.d2 < d2 || (n.d2 == d2 && n.sample < j);
    if list.len() == k {
        match list.last() {
            Some(last) if before(last) => return false,
            _ => {}
        }
        list.pop();
    }
    let at = list.partition_point(before);
    list.insert(
        at,
        Nbr {
            d2,
            sample: j,
            w: libm::exp(-gamma * d2),
        },
    );
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::Transition;

    fn t(s: [f32; 4], action: usize, s2: [f32; 4], goal: bool) -> Transition {
        Transition {
            s: s.into(),
            action,
            s2: s2.into(),
            goal,
        }
    }

    fn settings() -> ModelSettings {
        ModelSettings {
            neighbors: 1,
            sigma: 0.2,
            wrap: true,
            angle_scale: 0.5,
            blocked_sigma: 0.1,
            blocked_angle_scale: 0.0,
            optimism: 0.0,
            shift_neighbors: 0,
        }
    }

    /// The navigation task's geometry: raw units, bearings periodic.
    fn nav() -> Geometry {
        let angle = Some(svrl_core::world::Bounds {
            low: -std::f32::consts::PI,
            high: std::f32::consts::PI,
            periodic: true,
        });
        Geometry::of(&[None, angle, None, angle], 4, false)
    }

    fn outcomes(data: &Dataset) -> Vec<Outcome> {
        data.transitions()
            .iter()
            .map(|t| Outcome::goal_task(t.goal))
            .collect()
    }

    fn costs() -> Costs {
        Costs {
            discount: 0.9,
            noop: 5.0,
            proximity: 0.0,
            optimistic: 0.0,
        }
    }

    /// A line of states 0, 1, …, 12 (first component), one step right per
    /// move, the goal after 11. With three neighbours per action, plain
    /// kernel-based RL averages the successors of `x − 1`, `x`, `x + 1`;
    /// shifted successors move `x` itself one step, so `V(x) = 1 + γ V(x +
    /// 1)` holds exactly wherever no neighbour sample ends at the goal.
    #[test]
    fn shifted_successors_keep_the_state_s_own_step() {
        let at = |x: f32| [x, 0.0, 0.0, 0.0];
        let mut data = Dataset::new(1);
        for i in 0..12 {
            let x = i as f32;
            assert!(data.offer(t(at(x), 0, at(x + 1.0), i == 11), 0.0));
        }
        let line = Geometry {
            scale: vec![1.0; 4],
            period: vec![None; 4],
        };
        let solve = |shift| {
            let s = ModelSettings {
                neighbors: 3,
                sigma: 1.0,
                shift_neighbors: shift,
                ..settings()
            };
            let mut m = SampleModel::new(1, &line, s);
            m.update(&data, &outcomes(&data), &line, 100.0);
            let it = m.iterate(&costs(), 1e-12, 10_000);
            assert!(it.last_change < 1e-12);
            m
        };
        let bellman_gap = |m: &SampleModel| {
            (0..=9)
                .map(|x| (m.value(x) - (1.0 + 0.9 * m.value(x + 1))).abs())
                .fold(0.0, f64::max)
        };
        // Node ids are the positions (interned in order).
        let shifted = solve(1);
        assert!((0..13).all(|x| shifted.node(x)[0] == x as f64));
        assert!(bellman_gap(&shifted) < 1e-9, "{}", bellman_gap(&shifted));
        assert!(bellman_gap(&solve(0)) > 0.05, "{}", bellman_gap(&solve(0)));
        // At a point between the nodes: its successor 4.5 lies halfway
        // between nodes 4 and 5, interpolated from both alike.
        let two = solve(2);
        let q = two.q_at(&line.point(&at(3.5)), &data, &costs())[0];
        let expected = 1.0 + 0.9 * 0.5 * (two.value(4) + two.value(5));
        assert!((q - expected).abs() < 1e-9, "{q} {expected}");
    }

    /// A shifted successor moves a periodic component by the sample's
    /// change taken on the circle, not by the jump across ±π.
    #[test]
    fn a_shift_across_the_seam_is_the_short_way_round() {
        let pi = std::f32::consts::PI;
        let mut data = Dataset::new(1);
        assert!(data.offer(
            t(
                [1.0, pi - 0.1, 1.0, 0.0],
                0,
                [1.0, -pi + 0.1, 1.0, 0.0],
                false
            ),
            0.0
        ));
        let s = ModelSettings {
            shift_neighbors: 2,
            ..settings()
        };
        let mut m = SampleModel::new(1, &nav(), s);
        m.update(&data, &outcomes(&data), &nav(), 100.0);
        let p = nav().point(&[1.0, pi - 0.05, 1.0, 0.0]);
        let y = m.shifted(&p, 0);
        assert!((y[1] - p[1] - 0.2).abs() < 1e-6, "{}", y[1] - p[1]);
        assert_eq!((y[0], y[2], y[3]), (p[0], p[2], p[3]));
    }

    /// A chain a → b → c → goal with one neighbour per action: the values
    /// are the discounted step counts, a blocked move at `a` costs `1 + η`
    /// plus `γ V(a)`.
    #[test]
    fn a_chain_gets_its_discounted_step_counts() {
        let (a, b, c, g) = (
            [3.0, 0.0, 1.0, 0.0],
            [2.0, 0.0, 1.0, 0.0],
            [1.0, 0.0, 1.0, 0.0],
            [0.05, 0.0, 1.0, 0.0],
        );
        let mut data = Dataset::new(2);
        for tr in [
            t(a, 0, b, false),
            t(b, 0, c, false),
            t(c, 0, g, true),
            t(a, 1, a, false),
        ] {
            assert!(data.offer(tr, 0.0));
        }
        let mut m = SampleModel::new(2, &nav(), settings());
        m.update(&data, &outcomes(&data), &nav(), 100.0);
        let it = m.iterate(&costs(), 1e-12, 1000);
        assert!(it.last_change < 1e-12);
        let (va, vb, vc) = (m.value(0), m.value(1), m.value(2));
        assert!((vc - 1.0).abs() < 1e-9);
        assert!((vb - 1.9).abs() < 1e-9);
        assert!((va - 2.71).abs() < 1e-9);
        let q = m.q_all(0, &costs());
        assert!((q[1] - (6.0 + 0.9 * va)).abs() < 1e-9);
        // Proximity to the blocked sample (at a) is 1 at a.
        assert_eq!(m.proximity(0), 1.0);
    }

    #[test]
    fn angles_are_compared_on_the_circle() {
        let m = nav().metric(true, 1.0);
        let p = |v: [f64; 4]| {
            let mut p = [0.0; MAX_DIM];
            p[..4].copy_from_slice(&v);
            p
        };
        let d = m.dist2(&p([1.0, 3.1, 1.0, -3.1]), &p([1.0, -3.1, 1.0, 3.1]));
        let want = 2.0 * (std::f64::consts::TAU - 6.2).powi(2);
        assert!((d - want).abs() < 1e-12, "{d} vs {want}");
    }

    #[test]
    fn a_model_grown_in_steps_equals_one_built_at_once() {
        let pts: Vec<[f32; 4]> = (0..30)
            .map(|i| {
                let f = i as f32;
                [
                    1.0 + 0.03 * f,
                    (0.7 * f).sin() * 3.0,
                    1.0 + 0.02 * f,
                    (0.3 * f).cos(),
                ]
            })
            .collect();
        let mut data = Dataset::new(2);
        let mut grown = SampleModel::new(
            2,
            &nav(),
            ModelSettings {
                neighbors: 4,
                ..settings()
            },
        );
        for i in 0..29 {
            let s2 = if i % 7 == 3 { pts[i] } else { pts[i + 1] };
            data.offer(t(pts[i], i % 2, s2, i == 28), 0.0);
            if i % 5 == 4 {
                grown.update(&data, &outcomes(&data), &nav(), 10.0);
            }
        }
        grown.update(&data, &outcomes(&data), &nav(), 10.0);
        let mut whole = SampleModel::new(
            2,
            &nav(),
            ModelSettings {
                neighbors: 4,
                ..settings()
            },
        );
        whole.update(&data, &outcomes(&data), &nav(), 10.0);
        assert_eq!(grown.nbrs, whole.nbrs);
        assert_eq!(grown.prox, whole.prox);
        grown.iterate(&costs(), 1e-12, 10_000);
        whole.iterate(&costs(), 1e-12, 10_000);
        for x in 0..whole.n_nodes() {
            assert!((grown.value(x) - whole.value(x)).abs() < 1e-9);
        }
    }
}
