//! The parameters of the `svm-q` mode, their defaults and validation.
//!
//! They live in their own TOML table (`[svm_q]` of a `--config` file) and
//! have their own flags (`--q-…`), apart from the paper-exact mode's, so
//! that neither mode's defaults move the other's. The world and the run
//! (`trials`, `seed`, `step`, `trial_cap`, `start_heading`) are shared.
//! The measurements behind the defaults are in `docs/extension.md` and
//! `docs/results/ablation.md`.

use serde::Deserialize;

use crate::learn::error::ParamError;

/// What the per-action regressions are trained on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Targets {
    /// `−min(A_k(x), cap)` with `A_k = Q_k − min_j Q_j`: how much worse
    /// action `k` is than the best, capped. The common part `V(x)` is left
    /// out (the greedy rule does not depend on it) and the cap keeps the
    /// clearly bad actions from dominating the least-squares fit.
    Advantage,
    /// `−Q_k(x)`: the cost-to-go itself.
    Q,
}

impl Targets {
    /// Every choice, in the order the help lists them.
    pub const ALL: [Targets; 2] = [Targets::Advantage, Targets::Q];

    /// The name in flags and config files (`advantage`, `q`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Advantage => "advantage",
            Self::Q => "q",
        }
    }

    /// A one-line description.
    pub fn description(self) -> &'static str {
        match self {
            Self::Advantage => "−min(Q_k − min_j Q_j, cap): the capped advantage",
            Self::Q => "−Q_k: the cost-to-go itself, in steps",
        }
    }
}

impl std::fmt::Display for Targets {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Every parameter of the `svm-q` mode. [`Default`] is the mode's setting.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct QParams {
    /// Measure every distance (the collection rule, the neighbour metric,
    /// the support set and the deployed kernel) in units of each
    /// component's declared range `high − low`, so that one set of widths
    /// suits components of different sizes; `false`: raw observation
    /// units. A component without declared bounds is in raw units.
    pub normalize: bool,
    /// Duplicate threshold of the collection rule (Euclidean on `s` and
    /// `s'`, same action and goal flag).
    pub d_th: f64,
    /// Collect the transitions of trials that did not reach the goal too.
    pub collect_failures: bool,
    /// Nearest samples of each action a state's value averages over.
    pub neighbors: usize,
    /// Kernel width σ_v of the averaging weights, in the neighbour metric.
    pub sigma_value: f64,
    /// Weight of a periodic component's difference (an angle) against
    /// the other components' in the neighbour metric.
    pub angle_scale: f64,
    /// Compare periodic components on the circle in the neighbour metrics.
    pub wrap_angles: bool,
    /// Per-step discount γ of the cost-to-go, in (0, 1).
    pub discount: f64,
    /// η: extra cost of a move that left the observation unchanged (a
    /// blocked move), in steps.
    pub noop_penalty: f64,
    /// ρ: extra cost per step at a state, times its proximity to blocked
    /// moves, in steps.
    pub proximity_cost: f64,
    /// Kernel width σ_b of the proximity to blocked moves.
    pub blocked_sigma: f64,
    /// Weight of periodic components in the proximity metric (0: by the
    /// other components alone; in the navigation task, by the distances
    /// `d1`, `d2`, i.e. by position).
    pub blocked_angle_scale: f64,
    /// Optimism in the face of the unknown: per state and action, the
    /// weight of one virtual sample whose backup is the best cost-to-go of
    /// the task, against the neighbour samples' kernel weights (each at
    /// most 1). A state far from every sample of an action looks good for
    /// it until it is tried, so that exploration goes where the data are
    /// not (0: off, and learning waits for the first terminal state).
    pub optimism: f64,
    /// Shifted successors: a neighbour sample `(s_j, k, s'_j)` of a state
    /// `x` predicts the successor `x + (s'_j − s_j)` (the state moves as the
    /// sample moved), whose value is interpolated from this many nodes
    /// nearest to it; 0: the sample's own successor `s'_j` (plain
    /// kernel-based RL, whose values blur by the distance between `x` and
    /// its samples at every step).
    pub shift_neighbors: usize,
    /// Value iteration stops when no value changes by more than this.
    pub value_tol: f64,
    /// Value iteration sweeps per retraining at most.
    pub max_sweeps: usize,
    /// Regression targets.
    pub targets: Targets,
    /// Largest advantage fitted, in steps.
    pub advantage_cap: f64,
    /// Kernel width σ_g of the deployed regressions.
    pub sigma_gen: f64,
    /// A visited state farther than this (Euclidean) from every support
    /// vector becomes one.
    pub net_radius: f64,
    /// Support vectors at most: rows of the shared basis, each with one
    /// coefficient per action (the net stops growing at this size).
    pub max_support_vectors: usize,
    /// Ridge λ of the least-squares fit.
    pub ridge: f64,
    /// Probability of a uniformly random action while learning.
    pub epsilon: f32,
    /// A trial still running after this many steps is learned from so far
    /// and goes on with the new model (and so on; 0: only after trials).
    pub retrain_steps: u32,
}

impl Default for QParams {
    fn default() -> Self {
        Self {
            normalize: false,
            d_th: 0.15,
            collect_failures: true,
            neighbors: 8,
            sigma_value: 0.2,
            angle_scale: 0.5,
            wrap_angles: true,
            discount: 0.99,
            noop_penalty: 30.0,
            proximity_cost: 2.0,
            blocked_sigma: 0.2,
            blocked_angle_scale: 0.0,
            value_tol: 0.05,
            max_sweeps: 100,
            targets: Targets::Advantage,
            advantage_cap: 2.0,
            sigma_gen: 0.5,
            net_radius: 0.55,
            max_support_vectors: 1500,
            ridge: 1e-3,
            epsilon: 0.25,
            retrain_steps: 50,
            optimism: 0.0,
            shift_neighbors: 0,
        }
    }
}

impl QParams {
    /// The defaults of the navigation task (SPEC §1): distances in the
    /// arena's units and radians, the values [`Default`] gives.
    pub fn navigation() -> Self {
        Self::default()
    }

    /// The defaults of every other world: distances in units of each
    /// component's declared range, widths for that unit, no obstacle
    /// margin, and optimism (so that a task whose goal a random walk does
    /// not find, or that has no goal, is explored and learned). Measured on
    /// Gymnasium's CartPole-v1 (`docs/results/gymnasium/`); a world whose
    /// values change on a finer scale brings finer widths
    /// ([`QParams::mountain_car`]).
    pub fn generic() -> Self {
        Self {
            normalize: true,
            d_th: 0.02,
            sigma_value: 0.05,
            angle_scale: 1.0,
            proximity_cost: 0.0,
            sigma_gen: 0.1,
            net_radius: 0.1,
            epsilon: 0.1,
            optimism: 0.1,
            shift_neighbors: 4,
            ..Self::default()
        }
    }

    /// The defaults of Mountain Car (built in, and Gymnasium's
    /// MountainCar-v0 through the adapter's declaration): [`QParams::generic`]
    /// with the finer widths its value function needs (the boundary
    /// between "push on" and "swing back once more" is a thin spiral in
    /// the position–velocity plane) and less random exploration.
    pub fn mountain_car() -> Self {
        Self {
            d_th: 0.01,
            sigma_value: 0.02,
            sigma_gen: 0.03,
            net_radius: 0.03,
            epsilon: 0.05,
            ..Self::generic()
        }
    }
}

fn bad(name: &'static str, value: impl ToString, rule: &'static str) -> ParamError {
    ParamError::OutOfRange {
        name,
        value: value.to_string(),
        rule,
    }
}

impl QParams {
    /// Bytes the mode holds per collected transition, an estimate: two
    /// nodes, each with a neighbour list of `neighbors` (distance, index,
    /// weight) entries per action and, per neighbour, its backup's entries
    /// (one, or `shift_neighbors` interpolation nodes) twice (kept and in
    /// the flat table); with shifted successors a node graph of
    /// `2 · max(shift_neighbors, neighbors)` entries; and the transition
    /// itself.
    pub fn bytes_per_transition(&self, n_actions: usize) -> u64 {
        let k = self.neighbors as u64;
        let shift = self.shift_neighbors as u64;
        let per_slot = k
            .saturating_mul(24)
            .saturating_add(k.saturating_mul(shift.max(1)).saturating_mul(2 * 16));
        let graph = if shift > 0 {
            2 * shift.max(k).saturating_mul(24)
        } else {
            0
        };
        2 * (n_actions as u64)
            .saturating_mul(per_slot)
            .saturating_add(graph)
            + 256
    }

    /// Bytes of the regressions, bounded by `max_support_vectors` (the
    /// support set's Gram matrix in f64 and its factor).
    pub fn regression_bytes(&self) -> u64 {
        (self.max_support_vectors as u64 + 1).saturating_pow(2) * 16
    }

    /// The real parameters that must be > 0, by TOML key.
    fn positive_reals(&self) -> [(&'static str, f64); 7] {
        [
            ("svm_q.sigma_value", self.sigma_value),
            ("svm_q.sigma_gen", self.sigma_gen),
            ("svm_q.blocked_sigma", self.blocked_sigma),
            ("svm_q.net_radius", self.net_radius),
            ("svm_q.value_tol", self.value_tol),
            ("svm_q.advantage_cap", self.advantage_cap),
            ("svm_q.ridge", self.ridge),
        ]
    }

    /// The real parameters that must be ≥ 0, by TOML key.
    fn non_negative_reals(&self) -> [(&'static str, f64); 6] {
        [
            ("svm_q.optimism", self.optimism),
            ("svm_q.d_th", self.d_th),
            ("svm_q.angle_scale", self.angle_scale),
            ("svm_q.blocked_angle_scale", self.blocked_angle_scale),
            ("svm_q.noop_penalty", self.noop_penalty),
            ("svm_q.proximity_cost", self.proximity_cost),
        ]
    }

    /// Checks every rule (names are the TOML keys, under `[svm_q]`).
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, v) in self.positive_reals() {
            if !v.is_finite() || v <= 0.0 {
                return Err(bad(name, v, "must be a finite number > 0"));
            }
        }
        for (name, v) in self.non_negative_reals() {
            if !v.is_finite() || v < 0.0 {
                return Err(bad(name, v, "must be a finite number ≥ 0"));
            }
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return Err(bad(
                "svm_q.discount",
                self.discount,
                "must be within (0, 1)",
            ));
        }
        if !(0.0..=1.0).contains(&self.epsilon) {
            return Err(bad("svm_q.epsilon", self.epsilon, "must be within [0, 1]"));
        }
        if self.neighbors == 0 {
            return Err(bad("svm_q.neighbors", self.neighbors, "must be ≥ 1"));
        }
        if self.max_sweeps == 0 {
            return Err(bad("svm_q.max_sweeps", self.max_sweeps, "must be ≥ 1"));
        }
        self.check_representable()?;
        if self.max_support_vectors == 0 {
            return Err(bad(
                "svm_q.max_support_vectors",
                self.max_support_vectors,
                "must be ≥ 1",
            ));
        }
        Ok(())
    }

    /// The ranges the f32 model and the f64 computations hold: every real
    /// parameter is recorded in the model as f32; the deployed regressions'
    /// γ = 1/(2σ_g²) is an f32 of the model, the other kernels' γ are f64;
    /// the value-iteration tolerance is at least 10⁻¹² (below it f64
    /// rounding keeps the sweeps from stopping before `max_sweeps`).
    fn check_representable(&self) -> Result<(), ParamError> {
        if self.value_tol < 1e-12 {
            return Err(bad(
                "svm_q.value_tol",
                format!("{:?}", self.value_tol),
                "must be at least 1e-12 (below it f64 rounding keeps value iteration from converging)",
            ));
        }
        let f32_ok = |v: f64| (v as f32).is_finite() && (v == 0.0 || (v as f32).is_normal());
        for (name, v) in self
            .positive_reals()
            .into_iter()
            .chain(self.non_negative_reals())
        {
            if !f32_ok(v) {
                return Err(bad(
                    name,
                    format!("{v:?}"),
                    "is outside what the model's f32 can hold (about 1.2e-38 to 3.4e38)",
                ));
            }
        }
        let gamma = |sigma: f64| 1.0 / (2.0 * sigma * sigma);
        let g = gamma(self.sigma_gen) as f32;
        if !(g.is_finite() && g.is_normal()) {
            return Err(bad(
                "svm_q.sigma_gen",
                format!("{:?}", self.sigma_gen),
                "gives a kernel γ = 1/(2σ²) outside the model's f32 (σ must be within about 3.9e-20 to 6.5e18)",
            ));
        }
        for (name, sigma) in [
            ("svm_q.sigma_value", self.sigma_value),
            ("svm_q.blocked_sigma", self.blocked_sigma),
        ] {
            let g = gamma(sigma);
            if !(g.is_finite() && g.is_normal()) {
                return Err(bad(
                    name,
                    format!("{sigma:?}"),
                    "gives a kernel γ = 1/(2σ²) outside f64",
                ));
            }
        }
        Ok(())
    }

    /// The parameters as the model file's provenance records them:
    /// `(key, value)` in f32, flags as 0 or 1, [`Targets`] as its index in
    /// [`Targets::ALL`].
    pub fn named(&self) -> Vec<(String, f32)> {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let targets = Targets::ALL
            .iter()
            .position(|&t| t == self.targets)
            .unwrap_or(0);
        [
            ("d_th", self.d_th as f32),
            ("collect_failures", flag(self.collect_failures)),
            ("neighbors", self.neighbors as f32),
            ("sigma_value", self.sigma_value as f32),
            ("angle_scale", self.angle_scale as f32),
            ("wrap_angles", flag(self.wrap_angles)),
            ("discount", self.discount as f32),
            ("noop_penalty", self.noop_penalty as f32),
            ("proximity_cost", self.proximity_cost as f32),
            ("blocked_sigma", self.blocked_sigma as f32),
            ("blocked_angle_scale", self.blocked_angle_scale as f32),
            ("value_tol", self.value_tol as f32),
            ("max_sweeps", self.max_sweeps as f32),
            ("targets", targets as f32),
            ("advantage_cap", self.advantage_cap as f32),
            ("sigma_gen", self.sigma_gen as f32),
            ("net_radius", self.net_radius as f32),
            ("max_support_vectors", self.max_support_vectors as f32),
            ("ridge", self.ridge as f32),
            ("epsilon", self.epsilon),
            ("retrain_steps", self.retrain_steps as f32),
            ("normalize", flag(self.normalize)),
            ("optimism", self.optimism as f32),
            ("shift_neighbors", self.shift_neighbors as f32),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rejects(f: impl FnOnce(&mut QParams), name: &str) {
        let mut p = QParams::default();
        f(&mut p);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("`{name}`")), "{e}");
    }

    #[test]
    fn defaults_are_valid_and_every_rule_is_checked() {
        assert!(QParams::default().validate().is_ok());
        assert!(QParams::generic().validate().is_ok());
        rejects(|p| p.optimism = -0.5, "svm_q.optimism");
        rejects(|p| p.sigma_value = 0.0, "svm_q.sigma_value");
        rejects(|p| p.sigma_gen = f64::NAN, "svm_q.sigma_gen");
        rejects(|p| p.blocked_sigma = -1.0, "svm_q.blocked_sigma");
        rejects(|p| p.net_radius = 0.0, "svm_q.net_radius");
        rejects(|p| p.value_tol = 0.0, "svm_q.value_tol");
        rejects(|p| p.advantage_cap = 0.0, "svm_q.advantage_cap");
        rejects(|p| p.ridge = 0.0, "svm_q.ridge");
        rejects(|p| p.d_th = -0.1, "svm_q.d_th");
        rejects(|p| p.angle_scale = -1.0, "svm_q.angle_scale");
        rejects(
            |p| p.blocked_angle_scale = f64::NAN,
            "svm_q.blocked_angle_scale",
        );
        rejects(|p| p.noop_penalty = -1.0, "svm_q.noop_penalty");
        rejects(|p| p.proximity_cost = -1.0, "svm_q.proximity_cost");
        rejects(|p| p.discount = 1.0, "svm_q.discount");
        rejects(|p| p.discount = 0.0, "svm_q.discount");
        rejects(|p| p.epsilon = 1.5, "svm_q.epsilon");
        rejects(|p| p.epsilon = f32::NAN, "svm_q.epsilon");
        rejects(|p| p.neighbors = 0, "svm_q.neighbors");
        rejects(|p| p.max_sweeps = 0, "svm_q.max_sweeps");
        rejects(|p| p.max_support_vectors = 0, "svm_q.max_support_vectors");
    }
}
