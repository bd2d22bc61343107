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
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | [`SampleModel`] and its state, its settings and costs, what a transition gave |
//! | `geometry.rs` | [`Geometry`]: the points and the neighbour metric |
//! | `neighbors.rs` | a sorted list of the nearest samples |
//! | `graph.rs` | the nodes, neighbour lists, node graph and proximities, grown with the data |
//! | `backup.rs` | the (node, action) backups, shifted successors, the table |
//! | `iteration.rs` | the value iteration ([`SampleModel::iterate`]) |

mod backup;
mod geometry;
mod graph;
mod iteration;
mod neighbors;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use svrl_core::MAX_DIM;

use geometry::Metric;
pub use geometry::{Geometry, Point};
use neighbors::Nbr;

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
}
