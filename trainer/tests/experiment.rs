//! The experiment harness through the library: a tiny experiment of every
//! method writes every file with the documented columns and keys, and its
//! results do not depend on the number of worker threads.

use std::path::Path;

use svrl_tests::assert_keys;
use svrl_tests::keys::{DEPLOYED_RUN, DEPLOYED_SUMMARY, EXPERIMENT_SUMMARY};
use svrl_trainer::experiment::output::{CURVE_CSV_HEADER, read_curve_csv};
use svrl_trainer::experiment::{self, ExperimentConfig, ExperimentOutput, Method};
use svrl_trainer::learn::LearnParams;

const ALL: [Method; 5] = Method::ALL;

/// A small experiment into `dir/out`: `runs` runs of `trials` trials from
/// seed 1, a 1500-step cap, 10 greedy episodes.
fn tiny(
    dir: &Path,
    methods: &[Method],
    runs: u32,
    trials: u32,
    threads: usize,
) -> ExperimentOutput {
    let params = LearnParams {
        trials,
        seed: 1,
        trial_cap: 1500,
        ..LearnParams::default()
    }
    .validate()
    .unwrap();
    let config = ExperimentConfig::new(params, runs, methods, 10, Some(threads))
        .unwrap()
        .with_deploy_episodes(20)
        .unwrap();
    experiment::run(&config, &dir.join("out"), &()).unwrap()
}

fn non_empty(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len() > 1000,
        "{} has {} bytes",
        path.display(),
        bytes.len()
    );
    bytes
}

#[test]
fn every_method_writes_curve_summary_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    // With seed 1 one SVM run reaches the goal and trains a model and the
    // other does not, so both paths are exercised (checked below).
    let (runs, trials) = (2, 5);
    let out = tiny(dir.path(), &ALL, runs, trials, 2);
    let out_dir = dir.path().join("out");

    // curve.csv: the header, then one row per method and trial, in order.
    let csv = std::fs::read_to_string(out_dir.join("curve.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("method,trial,mean,median,p25,p75,success_rate")
    );
    assert_eq!(CURVE_CSV_HEADER.split(',').count(), 7);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), ALL.len() * trials as usize);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 7, "{row:?}");
        assert_eq!(row[0], ALL[i / trials as usize].name());
        assert_eq!(row[1], (i % trials as usize + 1).to_string());
        let v: Vec<f64> = row[2..].iter().map(|x| x.parse().unwrap()).collect();
        let (mean, median, p25, p75, rate) = (v[0], v[1], v[2], v[3], v[4]);
        assert!(p25 <= median && median <= p75, "{row:?}");
        assert!((1.0..=1500.0).contains(&mean), "{row:?}");
        assert!((0.0..=1.0).contains(&rate), "{row:?}");
    }

    // summary.json: one object per method with the documented keys.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).unwrap()).unwrap();
    let arr = summary.as_array().unwrap();
    assert_eq!(arr.len(), ALL.len());
    for (obj, method) in arr.iter().zip(ALL) {
        assert_keys(obj, EXPERIMENT_SUMMARY, method.name());
        assert_eq!(obj["method"], method.name());
        assert_eq!(obj["runs"], runs);
        assert_eq!(obj["trials"], trials);
        assert_eq!(obj["trial_cap"], 1500);
        assert_eq!(obj["paper_reference"]["plateau_steps"], 50.0);
        assert_eq!(obj["paper_reference"]["convergence_trial"], 80);
        let rate = obj["greedy_success_rate"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate));
        let d = &obj["deployed"];
        assert_keys(d, DEPLOYED_SUMMARY, "deployed");
        // The deploy rule firmware-sim and the firmware use by default.
        assert_eq!(d["rule"], "epsilon-greedy 0.1");
        assert_eq!(d["episodes"], 20);
        let per_run = d["per_run"].as_array().unwrap();
        assert_eq!(per_run.len(), runs as usize);
        for (r, run) in per_run.iter().enumerate() {
            assert_keys(run, DEPLOYED_RUN, "deployed.per_run");
            assert_eq!(run["seed"], 1 + r as u64);
            assert_eq!(run["eval_seed"], 1_000_001 + r as u64);
            let rate = run["success_rate"].as_f64().unwrap();
            assert!(rate >= d["success_rate_worst"].as_f64().unwrap());
            // The optimum on the same starts: no episode beats it.
            let opt = &run["optimality"];
            if run["has_model"] == true {
                let optimal = opt["optimal_mean_steps"].as_f64().unwrap();
                assert!((15.0..=23.0).contains(&optimal), "{optimal}");
                assert!(opt["gap"].as_f64().unwrap() >= 1.0, "{opt}");
            } else {
                assert!(opt.is_null());
            }
        }
        if method.trains_svms() {
            assert!(obj["support_vectors_mean"].as_f64().unwrap() >= 0.0);
        } else {
            assert!(obj["support_vectors_mean"].is_null(), "{method}");
            assert_eq!(obj["runs_without_model"], 0);
        }
    }

    // The figures exist, are non-empty and have text.
    let svg = String::from_utf8(non_empty(&out_dir.join("curve.svg"))).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
    for text in [
        "svm",
        "svm-q",
        "qlearn-grid",
        "tile-sarsa",
        "random",
        "trial",
        "paper",
    ] {
        assert!(svg.contains(text), "curve.svg lacks {text:?}");
    }
    let png = non_empty(&out_dir.join("curve.png"));
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    // runs.csv holds every trial of every run; SVM models are saved.
    let runs_csv = std::fs::read_to_string(out_dir.join("runs.csv")).unwrap();
    assert_eq!(
        runs_csv.lines().count(),
        1 + ALL.len() * (runs * trials) as usize
    );
    let svm = &out.methods[0];
    assert_eq!(svm.runs.len(), runs as usize);
    for r in &svm.runs {
        let saved = out_dir
            .join("models")
            .join(format!("svm-seed{}.bin", r.seed));
        assert_eq!(r.model.is_some(), saved.exists(), "{}", saved.display());
        // A run has a model exactly when one of its trials reached the goal.
        assert_eq!(r.model.is_some(), r.records.iter().any(|t| t.success));
    }
    let with_model = svm.runs.iter().filter(|r| r.model.is_some()).count();
    assert_eq!(with_model, 1, "one SVM run with a model and one without");
    let models: usize = out
        .methods
        .iter()
        .map(|m| m.runs.iter().filter(|r| r.model.is_some()).count())
        .sum();
    assert_eq!(out.files.len(), 6 + models);
    // deployed.csv: one row per method and run, with the summary's figures.
    let deployed = std::fs::read_to_string(out_dir.join("deployed.csv")).unwrap();
    let mut lines = deployed.lines();
    assert_eq!(lines.next(), Some(experiment::output::DEPLOYED_CSV_HEADER));
    assert_eq!(lines.count(), ALL.len() * runs as usize);

    // --replot redraws the figures from curve.csv alone, which holds the curves.
    let curves = read_curve_csv(&out_dir.join("curve.csv")).unwrap();
    assert_eq!(curves.len(), ALL.len());
    for ((name, points), m) in curves.iter().zip(&out.methods) {
        assert_eq!(name, m.summary.method.name());
        assert_eq!(points.len(), m.curve.len());
        for (p, q) in points.iter().zip(&m.curve) {
            assert_eq!(p.trial, q.trial);
            assert!((p.mean - q.mean).abs() <= 5e-4 && (p.p75 - q.p75).abs() <= 5e-4);
        }
    }
    std::fs::remove_file(out_dir.join("curve.png")).unwrap();
    let redrawn = experiment::replot(&out_dir).unwrap();
    assert_eq!(redrawn.len(), 2);
    assert_eq!(&non_empty(&out_dir.join("curve.png"))[1..4], b"PNG");
    std::fs::write(out_dir.join("curve.csv"), "trial,steps\n1,2\n").unwrap();
    let e = experiment::replot(&out_dir).unwrap_err().to_string();
    assert!(e.contains("curve.csv:1"), "{e}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let methods = [Method::QlearnGrid, Method::TileSarsa, Method::Random];
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    let a = tiny(one.path(), &methods, 3, 5, 1);
    let b = tiny(two.path(), &methods, 3, 5, 2);
    let read = |d: &Path, f: &str| std::fs::read(d.join("out").join(f)).unwrap();
    assert_eq!(read(one.path(), "curve.csv"), read(two.path(), "curve.csv"));
    assert_eq!(read(one.path(), "runs.csv"), read(two.path(), "runs.csv"));
    for (x, y) in a.methods.iter().zip(&b.methods) {
        assert_eq!(x.curve, y.curve);
        assert_eq!(x.summary.greedy_per_run, y.summary.greedy_per_run);
        assert_eq!(x.summary.deployed, y.summary.deployed);
        assert_eq!(x.summary.plateau_steps, y.summary.plateau_steps);
        assert_eq!(x.summary.threads + 1, y.summary.threads);
    }
    // Run r used seed 1 + r.
    let seeds: Vec<u64> = a.methods[0].runs.iter().map(|r| r.seed).collect();
    assert_eq!(seeds, [1, 2, 3]);
}

/// `runs.csv` without its wall-time column `retrain_ms`.
fn runs_without_times(bytes: &[u8]) -> Vec<String> {
    let text = String::from_utf8(bytes.to_vec()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let ms = header.iter().position(|c| *c == "retrain_ms").unwrap();
    text.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| *i != ms)
                .map(|(_, c)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn the_svm_methods_results_do_not_depend_on_the_thread_count() {
    // The paper's method (`svm`) and `svm-q`, whose runs share the thread
    // pool with their own parallel retrainings.
    let methods = [Method::Svm, Method::SvmQ];
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    let a = tiny(one.path(), &methods, 2, 8, 1);
    let b = tiny(two.path(), &methods, 2, 8, 2);
    let read = |d: &Path, f: &str| std::fs::read(d.join("out").join(f)).unwrap();
    assert_eq!(read(one.path(), "curve.csv"), read(two.path(), "curve.csv"));
    let runs = runs_without_times(&read(one.path(), "runs.csv"));
    assert_eq!(runs, runs_without_times(&read(two.path(), "runs.csv")));
    assert_eq!(
        read(one.path(), "deployed.csv"),
        read(two.path(), "deployed.csv")
    );
    for (x, y) in a.methods.iter().zip(&b.methods) {
        assert_eq!(x.curve, y.curve);
        assert_eq!(x.summary.deployed, y.summary.deployed);
        assert_eq!(x.summary.threads + 1, y.summary.threads);
    }
    // Both methods reached the goal (the `success` column) in some trial.
    for m in ["svm,", "svm-q,"] {
        assert!(
            runs.iter()
                .any(|l| l.starts_with(m) && l.split(',').nth(5) == Some("1")),
            "{m} {runs:?}"
        );
    }
}
