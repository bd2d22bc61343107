//! The collection rule on a long log: `Dataset::offer` (hash grid) against
//! the rule tested against every kept transition of the same action (its
//! definition), on the same transitions, checking that both keep the same
//! ones.
//!
//! ```sh
//! cargo bench -p svrl-trainer --bench collect -- [ROWS]   # default 200000
//! ```
//!
//! The log is a random walk in the navigation task's observation space
//! (4-D, 4 actions, one goal row per 300), so consecutive rows are near
//! each other as in a robot's log; `d_th` is the paper's 0.2. The
//! definition is quadratic, so it runs on the first 20 000 rows only and
//! the grid's time on those rows is the ratio's baseline; the grid's time
//! on all rows is printed beside it.

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use svrl_core::SvrlRng;
use svrl_trainer::learn::Dataset;
use svrl_trainer::task::Obs;
use svrl_trainer::task::Transition;

fn walk(rows: usize) -> Vec<Transition> {
    let mut rng = SvrlRng::seed_from_u64(1);
    let mut s = [2.0f32, 0.0, 1.0, 0.0];
    (0..rows)
        .map(|i| {
            let mut s2 = s;
            for v in &mut s2 {
                *v = (*v + rng.random_range(-0.08f32..0.08)).clamp(-3.0, 3.0);
            }
            let t = Transition {
                s: Obs::from(s),
                action: rng.random_range(0..4),
                s2: Obs::from(s2),
                goal: i % 300 == 299,
            };
            s = s2;
            t
        })
        .collect()
}

fn naive(ts: &[Transition], d_th: f64) -> Vec<usize> {
    let th2 = d_th * d_th;
    let d2 = |a: &Obs, b: &Obs| -> f64 {
        a.iter()
            .zip(b.iter())
            .map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2))
            .sum()
    };
    let mut by_action: Vec<Vec<usize>> = vec![Vec::new(); 4];
    let mut kept = Vec::new();
    for (i, t) in ts.iter().enumerate() {
        let dup = by_action[t.action].iter().any(|&j| {
            let c = &ts[j];
            c.goal == t.goal && d2(&c.s, &t.s) < th2 && d2(&c.s2, &t.s2) < th2
        });
        if !dup {
            by_action[t.action].push(i);
            kept.push(i);
        }
    }
    kept
}

fn grid(ts: &[Transition], d_th: f64) -> Vec<usize> {
    let mut d = Dataset::new(4);
    ts.iter()
        .enumerate()
        .filter(|(_, t)| d.offer(**t, d_th))
        .map(|(i, _)| i)
        .collect()
}

fn main() {
    let rows: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(200_000);
    let d_th = 0.2;
    let ts = walk(rows);
    let small = &ts[..rows.min(20_000)];
    let t0 = Instant::now();
    let reference = naive(small, d_th);
    let naive_s = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let ours = grid(small, d_th);
    let grid_small_s = t0.elapsed().as_secs_f64();
    assert_eq!(
        ours, reference,
        "the grid must keep what the definition keeps"
    );
    let t0 = Instant::now();
    let all = grid(&ts, d_th);
    let grid_s = t0.elapsed().as_secs_f64();
    println!(
        "{} rows: the definition {:.3} s, the grid {:.4} s ({} kept, same): {:.0}x",
        small.len(),
        naive_s,
        grid_small_s,
        ours.len(),
        naive_s / grid_small_s
    );
    println!("{rows} rows: the grid {grid_s:.3} s ({} kept)", all.len());
}
