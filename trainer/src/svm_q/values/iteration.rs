//! Value iteration on the sample model: Gauss–Seidel sweeps over the
//! backup table in order of increasing value, to a tolerance or a sweep
//! cap ([`SampleModel::iterate`]), and the `Q` values they leave.

use super::{Costs, Iteration, SampleModel};

impl SampleModel {
    /// `Q_k(x)` for every action at node `x` with the current values
    /// (`f64::INFINITY` for an action without samples). Valid after
    /// [`SampleModel::iterate`].
    pub fn q_all(&self, x: usize, c: &Costs) -> Vec<f64> {
        (0..self.n_actions)
            .map(|a| self.q(x, a, c.discount))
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
