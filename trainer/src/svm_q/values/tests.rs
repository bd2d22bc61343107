//! Tests of the sample model: exact values on chains and lines, shifted
//! successors (also across the seam of a periodic component), the metric
//! on the circle, and a model grown in steps against one built at once.

use super::*;
use crate::learn::dataset::Dataset;
use crate::task::Transition;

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
