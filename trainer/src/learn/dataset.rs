//! Collected transitions `(s, a, s', goal)` and the collection rule (SPEC §2
//! "Collection").
//!
//! [`Dataset`] keeps transitions in the order they were collected, with the
//! per-action index lists `D_k`, and applies the collection rule: a new
//! transition is skipped when `D_k` already holds one with the same goal flag
//! whose `s` and `s'` are both closer than `d_th` (Euclidean, raw observation
//! space).
//!
//! The test is sub-quadratic: kept transitions are filed in a hash grid of
//! cubic cells of side `d_th` over (up to) the first [`GRID_AXES`]
//! components of `s`, per action and goal flag. A transition whose `s` is
//! closer than `d_th` differs by less than `d_th` in every component, so it
//! lies in the cell of the new `s` or a neighbouring one (3^axes cells); only
//! those are tested, with the same exact distance test, so the kept
//! transitions are exactly those of the test against every transition.

use std::collections::HashMap;

use crate::task::{Obs, Transition};

/// Components of `s` the duplicate grid is laid over.
pub const GRID_AXES: usize = 3;

fn dist2(a: &Obs, b: &Obs, scale: &[f64]) -> f64 {
    if scale.is_empty() {
        return a
            .as_slice()
            .iter()
            .zip(b.as_slice())
            .map(|(x, y)| {
                let d = f64::from(*x) - f64::from(*y);
                d * d
            })
            .sum();
    }
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .zip(scale)
        .map(|((x, y), u)| {
            let d = (f64::from(*x) - f64::from(*y)) * u;
            d * d
        })
        .sum()
}

/// A cell of the duplicate grid: action, goal flag, cell coordinates.
type Cell = (usize, bool, [i64; GRID_AXES]);

/// The duplicate grid of one `d_th`.
#[derive(Debug, Clone, PartialEq, Default)]
struct Grid {
    d_th: f64,
    cells: HashMap<Cell, Vec<usize>>,
}

impl Grid {
    fn coords(&self, s: &Obs, scale: &[f64]) -> [i64; GRID_AXES] {
        let mut c = [0i64; GRID_AXES];
        for (i, (c, &x)) in c.iter_mut().zip(s.as_slice()).enumerate() {
            let x = f64::from(x) * scale.get(i).copied().unwrap_or(1.0);
            // Saturating (and NaN to 0): far-out values share the end cells,
            // which only adds candidates.
            *c = (x / self.d_th).floor() as i64;
        }
        c
    }
}

/// The collected data `D`, split by action into `D_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    n_actions: usize,
    transitions: Vec<Transition>,
    by_action: Vec<Vec<usize>>,
    grid: Grid,
    /// Per component, the multiplier of the distance unit (empty: raw
    /// observation units).
    scale: Vec<f64>,
}

impl Dataset {
    /// An empty data set for `n_actions` actions.
    pub fn new(n_actions: usize) -> Self {
        Self {
            n_actions,
            transitions: Vec::new(),
            by_action: vec![Vec::new(); n_actions],
            grid: Grid::default(),
            scale: Vec::new(),
        }
    }

    /// An empty data set whose collection rule measures component `i` in
    /// units of `1 / scale[i]` (the metric of a task whose components
    /// have different ranges).
    pub fn with_scale(n_actions: usize, scale: Vec<f64>) -> Self {
        let raw = scale.iter().all(|&u| u == 1.0);
        Self {
            scale: if raw { Vec::new() } else { scale },
            ..Self::new(n_actions)
        }
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// All transitions in collection order.
    pub fn transitions(&self) -> &[Transition] {
        &self.transitions
    }

    /// Indices (into [`Dataset::transitions`]) of the transitions of action `k`.
    pub fn of_action(&self, k: usize) -> &[usize] {
        self.by_action.get(k).map_or(&[], Vec::as_slice)
    }

    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.transitions.len()
    }

    /// Whether no transition was collected.
    pub fn is_empty(&self) -> bool {
        self.transitions.is_empty()
    }

    /// Files every transition in a grid for `d_th` (when `d_th` changes).
    fn regrid(&mut self, d_th: f64) {
        self.grid = Grid {
            d_th,
            cells: HashMap::new(),
        };
        for (i, t) in self.transitions.iter().enumerate() {
            let key = (t.action, t.goal, self.grid.coords(&t.s, &self.scale));
            self.grid.cells.entry(key).or_default().push(i);
        }
    }

    /// Applies the collection rule to `t`: returns whether it was added.
    /// Transitions with an action outside `0..n_actions` are not added.
    pub fn offer(&mut self, t: Transition, d_th: f64) -> bool {
        if t.action >= self.by_action.len() {
            return false;
        }
        let th2 = d_th * d_th;
        let side = d_th.abs();
        // A grid needs a finite cell side > 0; otherwise (d_th 0, infinite
        // or not a number) the rule is tested against every transition.
        let gridded = side > 0.0 && side.is_finite();
        if !gridded {
            let duplicate = self.by_action[t.action].iter().any(|&i| {
                let c = &self.transitions[i];
                c.goal == t.goal
                    && dist2(&c.s, &t.s, &self.scale) < th2
                    && dist2(&c.s2, &t.s2, &self.scale) < th2
            });
            if duplicate {
                return false;
            }
        } else {
            if self.grid.d_th != side {
                self.regrid(side);
            }
            let centre = self.grid.coords(&t.s, &self.scale);
            let axes = t.s.len().min(GRID_AXES);
            let neighbours = 3usize.pow(axes as u32);
            for n in 0..neighbours {
                let mut cell = centre;
                let mut rest = n;
                for c in cell.iter_mut().take(axes) {
                    *c = c.saturating_add((rest % 3) as i64 - 1);
                    rest /= 3;
                }
                let Some(list) = self.grid.cells.get(&(t.action, t.goal, cell)) else {
                    continue;
                };
                let duplicate = list.iter().any(|&i| {
                    let c = &self.transitions[i];
                    dist2(&c.s, &t.s, &self.scale) < th2 && dist2(&c.s2, &t.s2, &self.scale) < th2
                });
                if duplicate {
                    return false;
                }
            }
        }
        let i = self.transitions.len();
        if gridded {
            let key = (t.action, t.goal, self.grid.coords(&t.s, &self.scale));
            self.grid.cells.entry(key).or_default().push(i);
        }
        self.by_action[t.action].push(i);
        self.transitions.push(t);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: [f32; 4], a: usize, s2: [f32; 4], goal: bool) -> Transition {
        Transition {
            s: s.into(),
            action: a,
            s2: s2.into(),
            goal,
        }
    }

    #[test]
    fn duplicates_are_skipped_per_action_and_goal_flag() {
        let mut d = Dataset::new(4);
        assert!(d.offer(t([1.0, 0.0, 1.0, 0.0], 0, [1.1, 0.0, 1.0, 0.0], false), 0.2));
        // Same action, both within d_th: skipped.
        assert!(!d.offer(
            t([1.05, 0.0, 1.0, 0.0], 0, [1.15, 0.0, 1.0, 0.0], false),
            0.2
        ));
        // Other action: kept.
        assert!(d.offer(
            t([1.05, 0.0, 1.0, 0.0], 1, [1.15, 0.0, 1.0, 0.0], false),
            0.2
        ));
        // s' too far: kept.
        assert!(d.offer(
            t([1.05, 0.0, 1.0, 0.0], 0, [1.5, 0.0, 1.0, 0.0], false),
            0.2
        ));
        // Near duplicate but a goal transition: kept.
        assert!(d.offer(t([1.0, 0.0, 1.0, 0.0], 0, [1.1, 0.0, 1.0, 0.0], true), 0.2));
        // Invalid action: not added.
        assert!(!d.offer(t([0.0; 4], 9, [0.0; 4], false), 0.2));
        assert_eq!(d.len(), 4);
        assert_eq!(d.of_action(0), &[0, 2, 3]);
        assert_eq!(d.of_action(1), &[1]);
    }

    /// The rule tested against every transition (the definition).
    fn naive(ts: &[Transition], n_actions: usize, d_th: f64) -> Vec<usize> {
        let th2 = d_th * d_th;
        let mut kept: Vec<usize> = Vec::new();
        for (i, t) in ts.iter().enumerate() {
            if t.action >= n_actions {
                continue;
            }
            let dup = kept.iter().any(|&j| {
                let c = &ts[j];
                c.action == t.action
                    && c.goal == t.goal
                    && dist2(&c.s, &t.s, &[]) < th2
                    && dist2(&c.s2, &t.s2, &[]) < th2
            });
            if !dup {
                kept.push(i);
            }
        }
        kept
    }

    #[test]
    fn the_grid_keeps_exactly_what_the_definition_keeps() {
        use rand::{RngExt, SeedableRng};
        let mut rng = svrl_core::SvrlRng::seed_from_u64(7);
        for (dim, d_th) in [
            (1, 0.05),
            (2, 0.1),
            (4, 0.2),
            (6, 0.3),
            (4, 0.0),
            (3, f64::INFINITY),
        ] {
            let ts: Vec<Transition> = (0..3000)
                .map(|_| {
                    let mut s = [0f32; 6];
                    let mut s2 = [0f32; 6];
                    for v in s.iter_mut().chain(s2.iter_mut()) {
                        *v = rng.random_range(-1.0f32..1.0);
                    }
                    Transition {
                        s: Obs::from_slice(&s[..dim]).unwrap(),
                        action: rng.random_range(0..4),
                        s2: Obs::from_slice(&s2[..dim]).unwrap(),
                        goal: rng.random_range(0..10) == 0,
                    }
                })
                .collect();
            let mut d = Dataset::new(3);
            let kept: Vec<usize> = ts
                .iter()
                .enumerate()
                .filter(|(_, t)| d.offer(**t, d_th))
                .map(|(i, _)| i)
                .collect();
            assert_eq!(kept, naive(&ts, 3, d_th), "dim {dim}, d_th {d_th}");
        }
    }
}
