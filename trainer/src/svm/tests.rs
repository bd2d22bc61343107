//! Unit tests of the public API: validation, one-class sets, warm starts,
//! providers agreeing with each other, decision helpers.

use super::row_cache::CachedRbf;
use super::train::run;
use super::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;

/// Two overlapping blobs in 4-D.
fn blobs(n: usize, seed: u64) -> (Points, Vec<i8>) {
    let mut rng = Pcg32::seed_from_u64(seed);
    let mut data = Vec::with_capacity(4 * n);
    let mut labels = Vec::with_capacity(n);
    for i in 0..n {
        let y: i8 = if i % 3 == 0 { 1 } else { -1 };
        for _ in 0..4 {
            data.push(0.3 * f64::from(y) + rng.random_range(-0.8..0.8));
        }
        labels.push(y);
    }
    (Points::new(4, data).unwrap(), labels)
}

/// The maximal KKT violation of a solution, recomputed from scratch.
fn kkt_violation(k: &KernelMatrix, labels: &[i8], sol: &Solution, c: f64) -> f64 {
    let n = k.len();
    let mut up = f64::NEG_INFINITY;
    let mut low = f64::NEG_INFINITY;
    for t in 0..n {
        let yt = f64::from(labels[t]);
        let g: f64 = (0..n)
            .map(|j| sol.alpha[j] * f64::from(labels[j]) * k.get(t, j))
            .sum::<f64>()
            * yt
            - 1.0;
        let f = yt * g;
        let a = sol.alpha[t];
        let in_up = (yt > 0.0 && a < c) || (yt < 0.0 && a > 0.0);
        let in_low = (yt > 0.0 && a > 0.0) || (yt < 0.0 && a < c);
        if in_up {
            up = up.max(-f);
        }
        if in_low {
            low = low.max(f);
        }
    }
    up + low
}

#[test]
fn solution_satisfies_kkt_and_constraints() {
    let (pts, labels) = blobs(300, 1);
    let p = SvmParams::default();
    let k = KernelMatrix::rbf(&pts, p.gamma).unwrap();
    let sol = solve(&k, &labels, &p, None).unwrap();
    assert_eq!(sol.stop, StopReason::Converged);
    assert!(sol.iterations > 0);
    assert!(kkt_violation(&k, &labels, &sol, p.c) < p.eps * 1.0001);
    let s: f64 = sol.coefficients(&labels).iter().sum();
    assert!(s.abs() < 1e-9, "sum y alpha = {s}");
    assert!(sol.alpha.iter().all(|&a| (0.0..=p.c).contains(&a)));
    assert_eq!(sol.n_sv, sol.alpha.iter().filter(|&&a| a > 0.0).count());
    // The objective is ½ αᵀQα − eᵀα.
    let coef = sol.coefficients(&labels);
    let quad: f64 = (0..pts.len())
        .map(|i| coef[i] * (0..pts.len()).map(|j| coef[j] * k.get(i, j)).sum::<f64>())
        .sum();
    let obj = 0.5 * quad - sol.alpha.iter().sum::<f64>();
    assert!((obj - sol.objective).abs() < 1e-9 * obj.abs());
}

#[test]
fn warm_start_matches_cold_start() {
    let (pts, labels) = blobs(400, 2);
    let p = SvmParams::default();
    let k = KernelMatrix::rbf(&pts, p.gamma).unwrap();
    let cold = solve(&k, &labels, &p, None).unwrap();
    // Seeds: the exact solution, another label set's solution, junk.
    let other: Vec<i8> = labels
        .iter()
        .enumerate()
        .map(|(i, &l)| if i % 7 == 0 { -l } else { l })
        .collect();
    let other_sol = solve(&k, &other, &p, None).unwrap();
    let mut rng = Pcg32::seed_from_u64(9);
    let junk: Vec<f64> = (0..pts.len())
        .map(|_| rng.random_range(-5.0..20.0))
        .collect();
    let cold_f = decision_on_training(&k, &labels, &cold);
    let scale = cold_f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for seed in [&cold.alpha, &other_sol.alpha, &junk] {
        let warm = solve(&k, &labels, &p, Some(seed)).unwrap();
        assert_eq!(warm.stop, StopReason::Converged);
        assert!(kkt_violation(&k, &labels, &warm, p.c) < p.eps * 1.0001);
        assert!(
            (warm.objective - cold.objective).abs() <= 1e-3 * cold.objective.abs(),
            "{} vs {}",
            warm.objective,
            cold.objective
        );
        let f = decision_on_training(&k, &labels, &warm);
        let worst = f
            .iter()
            .zip(&cold_f)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            worst <= 1e-2 * scale,
            "decision differs by {worst} (scale {scale})"
        );
        let same_sign = f
            .iter()
            .zip(&cold_f)
            .filter(|(a, b)| (**a > 0.0) == (**b > 0.0))
            .count();
        assert!(same_sign as f64 >= 0.995 * f.len() as f64);
    }
    // Seeding with the solution itself needs (almost) no iterations.
    let again = solve(&k, &labels, &p, Some(&cold.alpha)).unwrap();
    assert!(again.iterations <= 1, "{}", again.iterations);
}

/// `solve_continued` from a solution on a prefix of the points (a data set
/// that grew) with some labels flipped (a later stage): a solution to the
/// same tolerance, the gradient it keeps equal to the direct one up to
/// rounding, fewer iterations than cold, and the same bits when repeated.
#[test]
fn a_continued_solve_solves_the_grown_problem() {
    let (pts, labels) = blobs(450, 4);
    let p = SvmParams::default();
    let k = KernelMatrix::rbf(&pts, p.gamma).unwrap();
    let np = 400;
    let prefix = Points::new(4, pts.as_flat()[..4 * np].to_vec()).unwrap();
    let earlier_labels: Vec<i8> = labels[..np].to_vec();
    let earlier = solve(
        &KernelMatrix::rbf(&prefix, p.gamma).unwrap(),
        &earlier_labels,
        &p,
        None,
    )
    .unwrap();
    let flipped: Vec<i8> = labels
        .iter()
        .enumerate()
        .map(|(i, &l)| if i % 37 == 5 && l < 0 { 1 } else { l })
        .collect();
    for now in [&labels, &flipped] {
        let cold = solve(&k, now, &p, None).unwrap();
        let cont = solve_continued(&k, now, &p, &earlier, &earlier_labels).unwrap();
        assert_eq!(cont.stop, StopReason::Converged);
        assert!(kkt_violation(&k, now, &cont, p.c) < p.eps * 1.0001);
        assert!(
            cont.iterations < cold.iterations,
            "{} vs {}",
            cont.iterations,
            cold.iterations
        );
        assert!((cont.objective - cold.objective).abs() <= 1e-3 * cold.objective.abs());
        // The kept gradient F = K(y∘α) − y, against the direct sum.
        let direct = decision_on_training(
            &k,
            now,
            &Solution {
                bias: 0.0,
                ..cont.clone()
            },
        );
        for (t, (&g, &d)) in cont.gradient.iter().zip(&direct).enumerate() {
            let want = d - f64::from(now[t]);
            assert!((g - want).abs() < 1e-9, "F_{t}: {g} vs {want}");
        }
        let again = solve_continued(&k, now, &p, &earlier, &earlier_labels).unwrap();
        assert_eq!(again, cont, "a function of its inputs");
    }
    // Its own solution continued needs (almost) no iterations.
    let cont = solve_continued(&k, &labels, &p, &earlier, &earlier_labels).unwrap();
    let again = solve_continued(&k, &labels, &p, &cont, &labels).unwrap();
    assert!(again.iterations <= 1, "{}", again.iterations);
    // An earlier solution on more points, or with a gradient or labels of
    // another length, is an error naming it.
    let big = solve(&k, &labels, &p, None).unwrap();
    let small_k = KernelMatrix::rbf(&prefix, p.gamma).unwrap();
    let e = solve_continued(&small_k, &earlier_labels, &p, &big, &labels).unwrap_err();
    assert!(e.to_string().contains("earlier solution"), "{e}");
    let mut bad = earlier.clone();
    bad.gradient.pop();
    let e = solve_continued(&k, &labels, &p, &bad, &earlier_labels).unwrap_err();
    assert!(e.to_string().contains("earlier gradient"), "{e}");
    let e = solve_continued(&k, &labels, &p, &earlier, &labels[..10]).unwrap_err();
    assert!(e.to_string().contains("labels"), "{e}");
}

#[test]
fn one_class_gives_the_constant_model() {
    let (pts, _) = blobs(20, 3);
    for label in [1i8, -1] {
        let labels = vec![label; pts.len()];
        let t = train(&pts, &labels, &SvmParams::default()).unwrap();
        assert_eq!(t.solution.stop, StopReason::SingleClass);
        let m = t.model;
        assert!(m.is_constant());
        assert_eq!(m.n_sv(), 0);
        assert_eq!(m.bias, f64::from(label));
        assert_eq!(m.decision(pts.row(3)), f64::from(label));
        let k = KernelMatrix::rbf(&pts, DEFAULT_GAMMA).unwrap();
        let s = solve(&k, &labels, &SvmParams::default(), None).unwrap();
        assert_eq!((s.iterations, s.n_sv, s.bias), (0, 0, f64::from(label)));
        assert_eq!(
            decision_on_training(&k, &labels, &s),
            vec![f64::from(label); pts.len()]
        );
    }
}

#[test]
fn every_validation_error_is_reported() {
    let ok = SvmParams::default();
    let bad = |f: fn(&mut SvmParams)| {
        let mut p = ok;
        f(&mut p);
        p.validate().unwrap_err()
    };
    assert!(matches!(bad(|p| p.c = 0.0), SvmError::InvalidC(_)));
    assert!(matches!(bad(|p| p.c = f64::NAN), SvmError::InvalidC(_)));
    assert!(matches!(
        bad(|p| p.c = f64::INFINITY),
        SvmError::InvalidC(_)
    ));
    assert!(matches!(bad(|p| p.gamma = -1.0), SvmError::InvalidGamma(_)));
    assert!(matches!(
        bad(|p| p.gamma = f64::NAN),
        SvmError::InvalidGamma(_)
    ));
    assert!(matches!(bad(|p| p.eps = 0.0), SvmError::InvalidEps(_)));
    assert!(matches!(
        bad(|p| p.eps = f64::INFINITY),
        SvmError::InvalidEps(_)
    ));
    assert!(matches!(
        bad(|p| p.max_iter = Some(0)),
        SvmError::InvalidMaxIter
    ));
    assert!(matches!(
        bad(|p| p.cache_mb = -1.0),
        SvmError::InvalidCacheSize(_)
    ));
    let v = ok.validate().unwrap();
    assert_eq!(v.max_iter(10), 10_000_000);
    assert_eq!(v.max_iter(1_000_000), 100_000_000);
    assert_eq!(v.raw(), &ok);

    let (pts, labels) = blobs(10, 4);
    let empty = Points::empty(4).unwrap();
    assert!(matches!(
        train(&empty, &[], &ok),
        Err(SvmError::EmptyTrainingSet)
    ));
    assert!(matches!(
        train(&pts, &labels[..9], &ok),
        Err(SvmError::LengthMismatch {
            what: "labels",
            expected: 10,
            found: 9
        })
    ));
    let mut zero = labels.clone();
    zero[4] = 0;
    assert!(matches!(
        train(&pts, &zero, &ok),
        Err(SvmError::InvalidLabel { index: 4, value: 0 })
    ));
    let k = KernelMatrix::rbf(&pts, ok.gamma).unwrap();
    assert!(matches!(
        solve(&k, &labels, &ok, Some(&[0.0; 3])),
        Err(SvmError::LengthMismatch {
            what: "warm start",
            ..
        })
    ));
    let other_gamma = SvmParams { gamma: 2.0, ..ok };
    assert!(matches!(
        solve(&k, &labels, &other_gamma, None),
        Err(SvmError::GammaMismatch { .. })
    ));
    assert!(matches!(
        solve(&k, &labels, &SvmParams { c: -1.0, ..ok }, None),
        Err(SvmError::InvalidC(_))
    ));
    assert!(matches!(
        solve_subset(&k, &[1, 1], &[1, -1], &ok, None),
        Err(SvmError::InvalidSubset { index: 1, .. })
    ));
    assert!(matches!(
        solve_subset(&k, &[10], &[1], &ok, None),
        Err(SvmError::InvalidSubset { index: 10, .. })
    ));
    // Messages are readable.
    assert_eq!(
        SvmError::InvalidC(-1.0).to_string(),
        "C must be positive and finite, got -1"
    );
}

#[test]
fn iteration_cap_is_reported() {
    let (pts, labels) = blobs(200, 5);
    let p = SvmParams {
        max_iter: Some(5),
        ..SvmParams::default()
    };
    let t = train(&pts, &labels, &p).unwrap();
    assert_eq!(t.solution.stop, StopReason::MaxIterations);
    assert_eq!(t.solution.iterations, 5);
}

#[test]
fn providers_give_the_same_solution() {
    let (pts, labels) = blobs(250, 6);
    let p = SvmParams::default();
    let k = KernelMatrix::rbf(&pts, p.gamma).unwrap();
    let full = solve(&k, &labels, &p, None).unwrap();
    // A tiny cache forces the on-the-fly path to recompute rows; the
    // arithmetic is identical, so the result is bitwise the same.
    let v = SvmParams {
        cache_mb: 0.05,
        ..p
    }
    .validate()
    .unwrap();
    let mut cached = CachedRbf::new(&pts, p.gamma, v.cache_mb());
    let c = run(&mut cached, &labels, &v, None, None);
    assert_eq!(c, full);
    // The identity subset is the same problem too.
    let all: Vec<usize> = (0..pts.len()).collect();
    let s = solve_subset(
        &k,
        &all,
        &labels,
        &SvmParams {
            cache_mb: 0.05,
            ..p
        },
        None,
    )
    .unwrap();
    assert_eq!(s, full);
    // A proper subset equals solving on a matrix of just those points.
    let idx: Vec<usize> = (0..pts.len()).filter(|i| i % 3 != 1).collect();
    let sub_labels: Vec<i8> = idx.iter().map(|&i| labels[i]).collect();
    let sub = solve_subset(&k, &idx, &sub_labels, &p, None).unwrap();
    let k2 = KernelMatrix::rbf(&pts.select(&idx), p.gamma).unwrap();
    assert_eq!(sub, solve(&k2, &sub_labels, &p, None).unwrap());
}

#[test]
fn model_decisions_agree_with_training_decisions() {
    let (pts, labels) = blobs(200, 7);
    let p = SvmParams::default();
    let k = KernelMatrix::rbf(&pts, p.gamma).unwrap();
    let sol = solve(&k, &labels, &p, None).unwrap();
    let model = SvmModel::from_solution(&pts, &labels, &sol, p.gamma);
    assert_eq!(model.n_sv(), sol.n_sv);
    assert!(!model.is_constant());
    let svs = model.support_vector_points().unwrap();
    assert_eq!((svs.len(), svs.dim()), (sol.n_sv, 4));
    assert!(
        SvmModel {
            dim: 0,
            ..model.clone()
        }
        .support_vector_points()
        .is_err()
    );
    let f = decision_on_training(&k, &labels, &sol);
    let batch = model.decision_batch(&pts);
    for (i, x) in pts.rows().enumerate() {
        assert!((model.decision(x) - f[i]).abs() < 1e-12, "{i}");
        assert_eq!(model.decision(x), batch[i]);
        assert_eq!(model.predict(x), if f[i] > 0.0 { 1 } else { -1 });
    }
    // train() gives the same model as solve + from_solution.
    let t = train(&pts, &labels, &p).unwrap();
    assert_eq!((&t.model, &t.solution), (&model, &sol));
    // Sparse semantics: a shorter point is padded with zeros.
    let x = [0.1, -0.2, 0.0, 0.0];
    assert!((model.decision(&x[..2]) - model.decision(&x)).abs() < 1e-12);
    assert!((model.decision(&[0.1, -0.2, 0.0, 0.0, 0.0]) - model.decision(&x)).abs() < 1e-12);
    assert!(decision_on_training(&k, &labels[..3], &sol).is_empty());
}

#[test]
fn training_accuracy_is_high_on_separable_data() {
    let mut rng = Pcg32::seed_from_u64(8);
    let rows: Vec<[f64; 4]> = (0..300)
        .map(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
        .collect();
    let labels: Vec<i8> = rows
        .iter()
        .map(|r| {
            if r.iter().map(|v| v * v).sum::<f64>() < 1.0 {
                1
            } else {
                -1
            }
        })
        .collect();
    let pts = Points::from_rows(&rows).unwrap();
    let m = train(&pts, &labels, &SvmParams::default()).unwrap().model;
    let correct = pts
        .rows()
        .zip(&labels)
        .filter(|(x, y)| m.predict(x) == **y)
        .count();
    assert!(correct >= 297, "{correct}/300");
}

#[test]
fn fits_that_stop_at_the_iteration_cap_are_counted() {
    let (points, labels) = blobs(200, 5);
    let before = iteration_cap_hits();
    let capped = SvmParams {
        max_iter: Some(1),
        ..SvmParams::default()
    };
    let t = train(&points, &labels, &capped).unwrap();
    assert_eq!(t.solution.stop, StopReason::MaxIterations);
    assert!(iteration_cap_hits() > before);
    let e = SvmParams {
        eps: 1e-300,
        ..SvmParams::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("1e-12"), "{e}");
}
