//! Collected transitions `(s, a, s', goal)` and the collection rule (SPEC §2
//! "Collection").
//!
//! [`Dataset`] keeps transitions in the order they were collected, with the
//! per-action index lists `D_k`, and applies the collection rule: a new
//! transition is skipped when `D_k` already holds one with the same goal flag
//! whose `s` and `s'` are both closer than `d_th` (Euclidean, raw observation
//! space).

use crate::task::Obs;
pub use crate::task::Transition;

fn dist2(a: &Obs, b: &Obs) -> f64 {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .map(|(x, y)| {
            let d = f64::from(*x) - f64::from(*y);
            d * d
        })
        .sum()
}

/// The collected data `D`, split by action into `D_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    n_actions: usize,
    transitions: Vec<Transition>,
    by_action: Vec<Vec<usize>>,
}

impl Dataset {
    /// An empty data set for `n_actions` actions.
    pub fn new(n_actions: usize) -> Self {
        Self {
            n_actions,
            transitions: Vec::new(),
            by_action: vec![Vec::new(); n_actions],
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

    /// Applies the collection rule to `t`: returns whether it was added.
    /// Transitions with an action outside `0..n_actions` are not added.
    pub fn offer(&mut self, t: Transition, d_th: f64) -> bool {
        let Some(list) = self.by_action.get(t.action) else {
            return false;
        };
        let th2 = d_th * d_th;
        let duplicate = list.iter().any(|&i| {
            let c = &self.transitions[i];
            c.goal == t.goal && dist2(&c.s, &t.s) < th2 && dist2(&c.s2, &t.s2) < th2
        });
        if duplicate {
            return false;
        }
        self.by_action[t.action].push(self.transitions.len());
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
}
