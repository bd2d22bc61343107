//! The staged value estimation (SPEC §2 "Value estimation") on a data set
//! small enough to follow on paper.
//!
//! States are points on a line, one unit apart, so that with σ_v = 0.3 a
//! neighbour's kernel value is `exp(−1/0.18) ≈ 0.004`: each SVM fits its
//! training points' labels, and away from them its sign is that of its
//! bias. With the kernel about the identity and every point on the margin,
//! `α_i = 1 − y_i b` and `Σ α_i y_i = 0` give `b = (n₊ − n₋)/n`, negative
//! while an action has more negative labels than positive ones; the island
//! far from the goal keeps it so.
//!
//! Action 0 moves right, action 1 left; `4` is the goal, reached from `3`
//! by action 0. The chain `0..=4` and the island `100..=105` (which never
//! reaches the goal):
//!
//! ```text
//! action 0: 0→1, 1→2, 2→3, 3→4 (goal), 100→101, …, 104→105
//! action 1: 1→0, 2→1, 3→2, 101→100, …, 104→103
//! ```
//!
//! By hand (`+` a positive label, `v(x)` the first stage whose set holds x):
//!
//! | stage | action 0 positives | action 1 positives | new in S_j |
//! |---|---|---|---|
//! | 0 | 3→4 (goal) | none (one class: f ≡ −1) | 3: v(3) = 0 |
//! | 1 | + 2→3 | none (unchanged: not refitted) | 2: v(2) = 1 |
//! | 2 | + 1→2 | 3→2 | 1: v(1) = 2 |
//! | 3 | + 0→1 | + 2→1 | 0: v(0) = 3 |
//! | 4 | (unchanged: not refitted) | + 1→0 | none |
//!
//! At stage 5 no label changes, so the estimation stops after 5 stages
//! (of m = 30) and 8 fits (2 + 1 + 2 + 2 + 1). The goal `4` and the island
//! are in no set.
//!
//! Generalization (SPEC §2, `v > v'` positive, `v ≤ v'` negative, both
//! unknown left out): every chain move of action 0 lowers the value index
//! (3→2, 2→1, 1→0, 0→−1 at the goal), so all four are positive; every one
//! of action 1 raises it (2→3, 1→2, 0→1), so all three are negative; the
//! island is left out. `g_0` is positive on the chain, `g_1` negative.

use svrl_trainer::learn::{Dataset, ValidParams};
use svrl_trainer::paper::KernelCache;
use svrl_trainer::paper::fit_log::FitProblem;
use svrl_trainer::paper::generalize::generalize;
use svrl_trainer::paper::value::estimate;
use svrl_trainer::paper::warm_start::WarmStart;
use svrl_trainer::task::Transition;
use svrl_trainer::task::obs;

use crate::util::params;

fn t(s: f32, action: usize, s2: f32, goal: bool) -> Transition {
    Transition {
        s: obs(&[s]),
        action,
        s2: obs(&[s2]),
        goal,
    }
}

/// The data set of the module doc, in collection order: the chain, then
/// the island.
fn transitions() -> Vec<Transition> {
    let mut ts = vec![
        t(0.0, 0, 1.0, false),
        t(1.0, 0, 2.0, false),
        t(2.0, 0, 3.0, false),
        t(3.0, 0, 4.0, true),
        t(1.0, 1, 0.0, false),
        t(2.0, 1, 1.0, false),
        t(3.0, 1, 2.0, false),
    ];
    for x in 100..105 {
        ts.push(t(x as f32, 0, (x + 1) as f32, false));
    }
    for x in 101..105 {
        ts.push(t(x as f32, 1, (x - 1) as f32, false));
    }
    ts
}

/// The labels of every fit of `log` as `(stage, action, positive s)`.
fn positives(data: &Dataset, log: &[FitProblem]) -> Vec<(usize, usize, Vec<f32>)> {
    log.iter()
        .map(|p| {
            let of_k = data.of_action(p.action);
            let pos = p
                .points
                .iter()
                .zip(&p.labels)
                .filter(|(_, l)| **l > 0)
                .map(|(&i, _)| data.transitions()[of_k[i]].s.as_slice()[0])
                .collect();
            (p.stage.expect("a value stage"), p.action, pos)
        })
        .collect()
}

#[test]
fn a_chain_to_the_goal_gets_its_stages_and_labels_as_worked_by_hand() {
    let p = params();
    let ts = transitions();
    let mut data = Dataset::new(2);
    for x in &ts {
        assert!(data.offer(*x, p.d_th), "no duplicates here");
    }
    let mut cache = KernelCache::new(
        1,
        2,
        ValidParams::gamma(p.sigma_value),
        ValidParams::gamma(p.sigma_gen),
    )
    .expect("cache");
    cache.update(&data).expect("kernels");
    let svm = p.svm_params(p.sigma_value);
    let mut log = Vec::new();
    let v = estimate(
        &data,
        &cache,
        p.m,
        &svm,
        &WarmStart::default(),
        Some(&mut log),
    )
    .expect("estimate");

    assert_eq!(p.m, 30);
    assert_eq!(v.stages, 5, "stages");
    assert_eq!(v.fits, 8, "fits");
    assert_eq!(
        positives(&data, &log),
        vec![
            (0, 0, vec![3.0]),
            (0, 1, vec![]),
            (1, 0, vec![2.0, 3.0]),
            (2, 0, vec![1.0, 2.0, 3.0]),
            (2, 1, vec![3.0]),
            (3, 0, vec![0.0, 1.0, 2.0, 3.0]),
            (3, 1, vec![2.0, 3.0]),
            (4, 1, vec![1.0, 2.0, 3.0]),
        ],
        "(stage, action, states labelled positive) of every fit"
    );
    // v(s) and v(s') per transition, in the order of `transitions()`.
    let want_s = [
        Some(3),
        Some(2),
        Some(1),
        Some(0),
        Some(2),
        Some(1),
        Some(0),
    ];
    let want_s2 = [
        Some(2),
        Some(1),
        Some(0),
        Some(-1),
        Some(3),
        Some(2),
        Some(1),
    ];
    let order: Vec<Transition> = data.transitions().to_vec();
    assert_eq!(order, ts, "kept in collection order");
    assert_eq!(&v.v_s[..7], &want_s, "v(s) on the chain");
    assert_eq!(&v.v_s2[..7], &want_s2, "v(s') on the chain");
    assert!(v.v_s[7..].iter().all(Option::is_none), "{:?}", v.v_s);
    assert!(v.v_s2[7..].iter().all(Option::is_none), "{:?}", v.v_s2);

    // Generalization from these values.
    let mut log = Vec::new();
    let g = generalize(
        &data,
        &cache,
        &v,
        &p.svm_params(p.sigma_gen),
        &WarmStart::default(),
        Some(&mut log),
    )
    .expect("generalize");
    let labels: Vec<(usize, Vec<(f32, i8)>)> = log
        .iter()
        .map(|f| {
            let of_k = data.of_action(f.action);
            let l = f
                .points
                .iter()
                .zip(&f.labels)
                .map(|(&i, &y)| (data.transitions()[of_k[i]].s.as_slice()[0], y))
                .collect();
            (f.action, l)
        })
        .collect();
    assert_eq!(
        labels,
        vec![
            (0, vec![(0.0, 1), (1.0, 1), (2.0, 1), (3.0, 1)]),
            (1, vec![(1.0, -1), (2.0, -1), (3.0, -1)]),
        ],
        "the generalization labels (the island left out)"
    );
    // g_0 (all positive) and g_1 (all negative) have one class each: the
    // constant decisions +1 and −1 (SPEC §3).
    let at = |k: usize, x: f64| g.gens[k].decision(&[x]);
    for x in [0.0, 1.0, 2.0, 3.0] {
        assert!(at(0, x) > 0.0 && at(1, x) < 0.0, "x = {x}");
    }
}

#[test]
fn fewer_stages_leave_the_later_values_unknown() {
    // v(x) is the first stage whose set holds x: cut at m stages, the
    // chain's states with v ≥ m have none, the others keep theirs.
    let p = params();
    let ts = transitions();
    let mut data = Dataset::new(2);
    for x in &ts {
        data.offer(*x, p.d_th);
    }
    let mut cache = KernelCache::new(
        1,
        2,
        ValidParams::gamma(p.sigma_value),
        ValidParams::gamma(p.sigma_gen),
    )
    .expect("cache");
    cache.update(&data).expect("kernels");
    let svm = p.svm_params(p.sigma_value);
    // v(s) of the action-0 chain transitions 0→1, 1→2, 2→3, 3→4.
    let chain = |m: usize| {
        let v = estimate(&data, &cache, m, &svm, &WarmStart::default(), None).expect("estimate");
        assert_eq!(v.stages, m.min(5), "m = {m}");
        v.v_s[..4].to_vec()
    };
    assert_eq!(chain(1), [None, None, None, Some(0)]);
    assert_eq!(chain(2), [None, None, Some(1), Some(0)]);
    assert_eq!(chain(3), [None, Some(2), Some(1), Some(0)]);
    assert_eq!(chain(4), [Some(3), Some(2), Some(1), Some(0)]);
    assert_eq!(chain(30), [Some(3), Some(2), Some(1), Some(0)]);
}
