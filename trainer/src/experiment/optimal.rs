//! The optimum of the navigation task (SPEC §1): an exact shortest-path
//! planner on the world's own moves, and the optimality gap of a deployed
//! evaluation (mean steps ÷ optimal steps on the same start states).
//!
//! [`plan`] runs A* over the robot's poses. Successors are computed by
//! svrl-core's [`NavWorld::step`] itself (the same f32 arithmetic, the same
//! collision, arena and goal tests): a move that meets the obstacle is a
//! wasted step and is never expanded, a move that leaves the arena (the
//! world re-draws a start) is excluded, and a pose is a goal when the world
//! says so after the move.
//!
//! **Exactness.** Every pose reachable from a start `p0` with heading `θ0`
//! is `p0 + step · Σ nᵢ·(cos, sin)(θ0 + i·0.2π)` with integer `nᵢ` and a
//! heading index `k` in `0..10`. The ten unit vectors are the tenth roots of
//! unity turned by `θ0`; over the integers they are spanned by the first
//! four (`u₄ = −u₀ + u₁ − u₂ + u₃`, `u₅₊ᵢ = −uᵢ`), and those four are
//! linearly independent over the rationals (the cyclotomic field of order
//! ten has degree four). So a pose is identified exactly by four integers
//! and `k`: two paths to the same place give the same key, whatever f32
//! rounding did to their coordinates, and the search space stays small.
//! Each node keeps the f32 pose of the best path found to it, so the
//! returned plan, replayed in a [`NavWorld`] from the start, takes exactly
//! the planned steps (the tests check this).
//!
//! The heuristic is admissible and consistent: `⌈(d − r)/step⌉` moves to
//! the goal disk (`d` the length of the shortest curve around the obstacle
//! to its centre, `r` its radius; a path of moves that never meet the
//! obstacle is such a curve), plus one turn when the line through the robot
//! along its heading misses the disk (with zero turns every later position
//! lies on that line). Both terms carry a small tolerance for f32 rounding.
//!
//! On the SPEC's world a plan takes about 0.2 ms, so the optimum of a
//! thousand deployed episodes costs a fraction of a second.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, HashSet};

use rand::SeedableRng;
use svrl_core::world::{NavAction, Pose, World};
use svrl_core::{NavConfig, NavWorld, SvrlRng};

/// Slack of the heuristic's comparisons, in arena units (f32 rounding of a
/// path of a few hundred moves stays far below it).
const TOLERANCE: f64 = 1e-5;

/// Lattice key of a pose: four integer coordinates and the heading index.
type Key = ([i32; 4], u8);

/// The lattice displacement of one step along heading index `k`.
fn direction(k: u8) -> [i32; 4] {
    let base = match k % 5 {
        4 => [-1, 1, -1, 1],
        i => {
            let mut e = [0; 4];
            e[usize::from(i)] = 1;
            e
        }
    };
    if k < 5 { base } else { base.map(|v| -v) }
}

/// One node of the search.
struct Node {
    key: Key,
    pose: Pose,
    g: u32,
    parent: usize,
    action: NavAction,
}

/// The length of the shortest curve from `p` to `q` that does not enter
/// the disk of centre `o` and radius `radius` (both points outside it):
/// the straight segment if it is clear, else the two tangents and the arc
/// between them.
fn around_disk(p: (f64, f64), q: (f64, f64), o: (f64, f64), radius: f64) -> f64 {
    let (px, py) = (p.0 - o.0, p.1 - o.1);
    let (qx, qy) = (q.0 - o.0, q.1 - o.1);
    let (dx, dy) = (qx - px, qy - py);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (-(px * dx + py * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let straight = len2.sqrt();
    if (px + t * dx).hypot(py + t * dy) >= radius {
        return straight;
    }
    let (dp, dq) = (px.hypot(py), qx.hypot(qy));
    if dp <= radius || dq <= radius {
        return straight;
    }
    let angle = (px * qy - py * qx).atan2(px * qx + py * qy).abs();
    let arc = angle - (radius / dp).acos() - (radius / dq).acos();
    (dp * dp - radius * radius).sqrt() + (dq * dq - radius * radius).sqrt() + radius * arc.max(0.0)
}

/// A lower bound on the steps from `pose` to the goal of `c`: the moves
/// along the shortest curve around the obstacle to the goal disk, plus a
/// turn when the line along the heading misses that disk.
fn heuristic(c: &NavConfig, pose: Pose) -> u32 {
    let goal = (f64::from(c.goal[0]), f64::from(c.goal[1]));
    let obstacle = (f64::from(c.obstacle[0]), f64::from(c.obstacle[1]));
    let p = (f64::from(pose.x), f64::from(pose.y));
    let r = f64::from(c.goal_radius);
    // When the goal disk and the obstacle are apart, every point of the
    // goal disk is within `r` of its centre by a clear straight line, so the
    // curve to the disk is at least the curve to the centre minus `r`;
    // otherwise the straight distance to the centre is the bound.
    let apart = (goal.0 - obstacle.0).hypot(goal.1 - obstacle.1) > r + f64::from(c.obstacle_radius);
    let d = if apart {
        around_disk(p, goal, obstacle, f64::from(c.obstacle_radius))
    } else {
        (goal.0 - p.0).hypot(goal.1 - p.1)
    };
    let moves = ((d - r) / f64::from(c.step) - TOLERANCE).ceil().max(0.0);
    if moves == 0.0 {
        return 0;
    }
    let h = f64::from(pose.heading);
    let (dx, dy) = (goal.0 - p.0, goal.1 - p.1);
    // Distance from the goal centre to the line along the heading.
    let off_line = (dx * h.sin() - dy * h.cos()).abs();
    moves as u32 + u32::from(off_line > r + TOLERANCE)
}

/// A shortest action sequence from `start` to the goal of the world `c`,
/// or `None` if the goal cannot be reached within the trial cap (an empty
/// plan if `start` is already a goal).
pub fn plan(c: &NavConfig, start: Pose) -> Option<Vec<NavAction>> {
    let mut world = NavWorld::new(*c).ok()?;
    world.set_pose(start);
    let start = world.pose();
    if world.is_goal(&world.observe()) {
        return Some(Vec::new());
    }
    // The generator is only drawn from when a move leaves the arena, and
    // those moves are discarded.
    let mut rng = SvrlRng::seed_from_u64(0);
    let mut nodes = vec![Node {
        key: ([0; 4], 0),
        pose: start,
        g: 0,
        parent: 0,
        action: NavAction::Advance,
    }];
    let mut index: HashMap<Key, usize> = HashMap::from([(nodes[0].key, 0)]);
    // Lowest f first; among equal f the deepest node (closest to the goal).
    let mut open = BinaryHeap::from([(Reverse(heuristic(c, start)), 0u32, 0usize)]);
    let mut goals = HashSet::new();
    while let Some((Reverse(f), g, i)) = open.pop() {
        if g != nodes[i].g {
            continue; // a stale entry
        }
        if goals.contains(&i) {
            return Some(path(&nodes, i));
        }
        if g >= c.trial_cap || f > c.trial_cap {
            return None;
        }
        let (lattice, k) = nodes[i].key;
        for action in NavAction::ALL {
            world.set_pose(nodes[i].pose);
            let Ok(out) = world.step(action as usize, &mut rng) else {
                return None;
            };
            if out.collided || out.reset {
                continue;
            }
            let key = match action {
                NavAction::Advance | NavAction::Retreat => {
                    let sign = if action == NavAction::Advance { 1 } else { -1 };
                    let d = direction(k);
                    (core::array::from_fn(|j| lattice[j] + sign * d[j]), k)
                }
                NavAction::Left => (lattice, (k + 1) % 10),
                NavAction::Right => (lattice, (k + 9) % 10),
            };
            let g2 = g + 1;
            let j = match index.get(&key) {
                Some(&j) if nodes[j].g <= g2 => continue,
                Some(&j) => j,
                None => {
                    nodes.push(Node {
                        key,
                        pose: world.pose(),
                        g: g2,
                        parent: i,
                        action,
                    });
                    index.insert(key, nodes.len() - 1);
                    nodes.len() - 1
                }
            };
            let node = &mut nodes[j];
            (node.pose, node.g, node.parent, node.action) = (world.pose(), g2, i, action);
            let h = if out.goal {
                goals.insert(j);
                0
            } else {
                heuristic(c, node.pose)
            };
            open.push((Reverse(g2 + h), g2, j));
        }
    }
    None
}

/// The actions from the start to node `i`.
fn path(nodes: &[Node], mut i: usize) -> Vec<NavAction> {
    let mut actions = Vec::new();
    while i != 0 {
        actions.push(nodes[i].action);
        i = nodes[i].parent;
    }
    actions.reverse();
    actions
}

/// The fewest steps from `start` to the goal of `c` (see [`plan`]).
pub fn optimal_steps(c: &NavConfig, start: Pose) -> Option<u32> {
    plan(c, start).map(|p| p.len() as u32)
}

pub use crate::evaluate::protocol::RecordedEpisode as Episode;

/// The optimality gap of a deployed evaluation: the optimum on the same
/// start states and the ratio of the policy's steps to it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Optimality {
    /// Mean optimal steps over the episodes' start states.
    pub optimal_mean_steps: f64,
    /// Mean steps (failures at the cap) ÷ mean optimal steps.
    pub gap: f64,
    /// Mean steps of the successful episodes ÷ mean optimal steps of their
    /// starts (`None` if none succeeded).
    pub gap_success: Option<f64>,
    /// Episodes whose steps exceed twice their start's optimum plus 10.
    pub beyond_twice_plus_10: u32,
}

/// The optimality of `episodes` on the world `c` (`None` for no episode or
/// a start the planner cannot solve).
pub fn optimality(c: &NavConfig, episodes: &[Episode]) -> Option<Optimality> {
    let mut sum = (0u64, 0u64, 0u64, 0u64); // all steps, all optimum, successful both
    let mut beyond = 0;
    for e in episodes {
        let opt = optimal_steps(c, e.start)?;
        sum.0 += u64::from(e.steps);
        sum.1 += u64::from(opt);
        if e.success {
            sum.2 += u64::from(e.steps);
            sum.3 += u64::from(opt);
        }
        beyond += u32::from(e.steps > 2 * opt + 10);
    }
    if episodes.is_empty() || sum.1 == 0 {
        return None;
    }
    Some(Optimality {
        optimal_mean_steps: sum.1 as f64 / episodes.len() as f64,
        gap: sum.0 as f64 / sum.1 as f64,
        gap_success: (sum.3 > 0).then(|| sum.2 as f64 / sum.3 as f64),
        beyond_twice_plus_10: beyond,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::PI;

    /// Replays `actions` from `start` in the world: the steps to the goal.
    fn replay(c: &NavConfig, start: Pose, actions: &[NavAction]) -> Option<usize> {
        let mut w = NavWorld::new(*c).unwrap();
        w.set_pose(start);
        let mut rng = SvrlRng::seed_from_u64(0);
        for (n, a) in actions.iter().enumerate() {
            let out = w.step(*a as usize, &mut rng).unwrap();
            assert!(!out.collided && !out.reset);
            if out.goal {
                return Some(n + 1);
            }
        }
        None
    }

    /// Whether some position `p + a·step·u(h1) + b·step·u(h2)` with
    /// `|a| + |b| ≤ moves` lies in the goal disk (obstacle ignored): the
    /// paths with at most one turn, relaxed.
    fn one_turn_reaches(c: &NavConfig, p: (f64, f64), h1: f64, h2: f64, moves: i32) -> bool {
        let s = f64::from(c.step);
        let (gx, gy) = (f64::from(c.goal[0]), f64::from(c.goal[1]));
        (-moves..=moves).any(|a| {
            let rest = moves - a.abs();
            (-rest..=rest).any(|b| {
                let (a, b) = (f64::from(a), f64::from(b));
                let x = p.0 + s * (a * h1.cos() + b * h2.cos());
                let y = p.1 + s * (a * h1.sin() + b * h2.sin());
                (x - gx).hypot(y - gy) <= f64::from(c.goal_radius) + 1e-9
            })
        })
    }

    fn pose(x: f32, y: f32, heading: f32) -> Pose {
        Pose { x, y, heading }
    }

    #[test]
    fn the_curve_around_the_obstacle() {
        let o = (0.0, 0.0);
        // A clear segment is its own length.
        assert!((around_disk((1.0, -1.0), (1.0, 1.0), o, 0.5) - 2.0).abs() < 1e-12);
        // Through the centre of a unit disk from (−2, 0) to (2, 0): two
        // tangents of √3 and an arc of π − 2·π/3.
        let d = around_disk((-2.0, 0.0), (2.0, 0.0), o, 1.0);
        let by_hand = 2.0 * 3f64.sqrt() + core::f64::consts::PI / 3.0;
        assert!((d - by_hand).abs() < 1e-12, "{d} {by_hand}");
    }

    #[test]
    fn lattice_directions_close_up() {
        // u0 − u1 + u2 − u3 + u4 = 0 and opposite headings cancel.
        let sum = (0..10u8).fold([0; 4], |s, k| {
            let d = direction(k);
            core::array::from_fn(|j| s[j] + d[j])
        });
        assert_eq!(sum, [0; 4]);
        for k in 0..5 {
            let (a, b) = (direction(k), direction(k + 5));
            assert_eq!(a.map(|v| -v), b);
        }
    }

    #[test]
    fn from_0_45_facing_north_the_optimum_is_17() {
        let c = NavConfig::default();
        let north = PI / 2.0;
        let p = plan(&c, pose(0.45, -0.7, north)).unwrap();
        assert_eq!(p.len(), 17);
        assert_eq!(replay(&c, pose(0.45, -0.7, north), &p), Some(17));
        // By hand: the goal is 1.566 away, so at least 15 moves; the line
        // x = 0.45 misses the goal disk, so at least one turn; and no path
        // of 15 moves with one turn (±0.2π) gets there, nor 16 moves on the
        // line: 16 steps are impossible, so 17 is the optimum.
        let (h, t) = (f64::from(north), f64::from(c.turn));
        let start = (0.45, -0.7);
        assert!(!one_turn_reaches(&c, start, h, h, 16));
        assert!(!one_turn_reaches(&c, start, h, h + t, 15));
        assert!(!one_turn_reaches(&c, start, h, h - t, 15));
        // The mirror image, and the same line walked backwards.
        assert_eq!(optimal_steps(&c, pose(-0.45, -0.7, north)), Some(17));
        assert_eq!(optimal_steps(&c, pose(0.45, -0.7, -north)), Some(17));
    }

    #[test]
    fn facing_the_goal_on_a_clear_line_it_is_the_distance() {
        let c = NavConfig::default();
        // 0.55 west of the goal centre: 5 moves leave 0.05, 4 leave 0.15.
        assert_eq!(optimal_steps(&c, pose(0.55, 0.8, PI)), Some(5));
        // Backwards works as well.
        assert_eq!(optimal_steps(&c, pose(0.55, 0.8, 0.0)), Some(5));
        // One step short of the disk, and already in it.
        assert_eq!(optimal_steps(&c, pose(0.0, 0.95, -PI / 2.0)), Some(1));
        assert_eq!(optimal_steps(&c, pose(0.0, 0.85, 0.3)), Some(0));
    }

    #[test]
    fn the_start_distribution_averages_about_19_76() {
        let c = NavConfig::default();
        let mut w = NavWorld::new(c).unwrap();
        let mut rng = SvrlRng::seed_from_u64(1_000_001);
        let mut opts = Vec::new();
        let mut planning = std::time::Duration::ZERO;
        for _ in 0..1000 {
            w.reset(&mut rng).unwrap();
            let start = w.pose();
            let t0 = std::time::Instant::now();
            let p = plan(&c, start).unwrap();
            planning += t0.elapsed();
            // Feasible in the world, and never below the distance bound.
            assert_eq!(replay(&c, start, &p), Some(p.len()));
            let d = f64::from(w.observe()[0]);
            let bound = ((d - 0.1) / 0.1 - 1e-6).ceil() as usize;
            assert!(p.len() >= bound, "{start:?}: {} < {bound}", p.len());
            opts.push(p.len() as f64);
        }
        let n = opts.len() as f64;
        let mean = opts.iter().sum::<f64>() / n;
        let sd = (opts.iter().map(|o| (o - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        // The SPEC's figure comes from other random starts: agree within
        // four standard errors.
        assert!(
            (mean - 19.76).abs() <= 4.0 * sd / n.sqrt(),
            "mean {mean}, sd {sd}"
        );
        opts.sort_by(f64::total_cmp);
        eprintln!(
            "optimum over 1000 starts: mean {mean:.3} (sd {sd:.3}), median {}, max {}; \
             planned in {planning:.2?}",
            opts[500], opts[999]
        );
        assert_eq!(opts[500], 20.0);
        assert!(opts[999] <= 23.0, "max {}", opts[999]);
    }

    /// The figure over 100 000 starts (about 20 s; `--ignored`).
    #[test]
    #[ignore]
    fn the_mean_over_100_000_starts() {
        let c = NavConfig::default();
        let mut w = NavWorld::new(c).unwrap();
        let mut rng = SvrlRng::seed_from_u64(7);
        let n = 100_000;
        let mut total = 0u64;
        let mut max = 0;
        for _ in 0..n {
            w.reset(&mut rng).unwrap();
            let o = optimal_steps(&c, w.pose()).unwrap();
            total += u64::from(o);
            max = max.max(o);
        }
        let mean = total as f64 / f64::from(n);
        eprintln!("optimum over {n} starts: mean {mean:.3}, max {max}");
        assert!((mean - 19.75).abs() < 0.02, "{mean}");
    }

    #[test]
    fn the_gap_is_the_ratio_of_the_means() {
        let c = NavConfig::default();
        let e = |x: f32, steps, success| Episode {
            start: pose(x, 0.8, PI),
            steps,
            success,
        };
        // Optima 5 and 5.
        let o = optimality(&c, &[e(0.55, 10, true), e(-0.55, 3000, false)]).unwrap();
        assert_eq!(o.optimal_mean_steps, 5.0);
        assert_eq!(o.gap, 3010.0 / 10.0);
        assert_eq!(o.gap_success, Some(2.0));
        assert_eq!(o.beyond_twice_plus_10, 1);
    }
}
