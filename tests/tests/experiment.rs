//! `trainer experiment` through the binary: the table of headline figures,
//! the files it names, and `--replot`.

use svrl_tests::{assert_clean_failure, run, stdout_ok};

#[test]
fn a_small_experiment_prints_its_table_and_files_and_replots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("exp");
    let o = out.to_str().unwrap();
    let args = [
        "experiment",
        "--runs",
        "2",
        "--trials",
        "4",
        "--method",
        "tile-sarsa",
        "--method",
        "random",
        "--greedy-episodes",
        "3",
        "--out-dir",
        o,
        "--quiet",
    ];
    let text = stdout_ok(&run("trainer", &args));
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("method") && lines[0].contains("plateau"),
        "{text}"
    );
    assert!(lines[1].starts_with("tile-sarsa"), "{text}");
    assert!(lines[2].starts_with("random"), "{text}");
    let wrote: Vec<&str> = lines
        .iter()
        .filter_map(|l| l.strip_prefix("wrote "))
        .collect();
    assert_eq!(wrote.len(), 6, "{text}");
    for f in [
        "curve.csv",
        "runs.csv",
        "deployed.csv",
        "summary.json",
        "curve.svg",
        "curve.png",
    ] {
        assert!(wrote.iter().any(|w| w.ends_with(f)), "{f} in {text}");
        assert!(out.join(f).exists(), "{f}");
    }
    let again = stdout_ok(&run("trainer", &["experiment", "--out-dir", o, "--replot"]));
    assert_eq!(
        again.lines().filter(|l| l.starts_with("wrote ")).count(),
        2,
        "{again}"
    );
    assert_clean_failure(
        &run("trainer", &["experiment", "--out-dir", o, "--runs", "0"]),
        "at least 1 run",
    );
}

/// `trainer experiment --env-cmd`: the SVM mode and the baselines in one
/// figure on a simulator (the Python example, a goal task of reward −1 per
/// step): every method's summary names the simulator's world, the
/// deployed return is minus the deployed steps, the run is the same when
/// repeated (each run starts its own processes), and a simulator that
/// does not start ends it in one line before any run.
#[test]
fn an_experiment_runs_every_method_in_a_simulator() {
    let dir = tempfile::tempdir().unwrap();
    let sim = svrl_tests::workspace_root().join("examples/env/point_world.py");
    let cmd = format!("python3 '{}' --dim 2 --actions 2", sim.display());
    let go = |name: &str| {
        let out = dir.path().join(name);
        let args = [
            "experiment",
            "--env-cmd",
            &cmd,
            "--runs",
            "2",
            "--trials",
            "12",
            "--method",
            "svm-q",
            "--method",
            "tile-sarsa",
            "--method",
            "random",
            "--greedy-episodes",
            "5",
            "--deploy-episodes",
            "10",
            "--out-dir",
            out.to_str().unwrap(),
            "--quiet",
        ];
        let text = stdout_ok(&run("trainer", &args));
        assert!(text.lines().nth(1).unwrap().starts_with("svm-q"), "{text}");
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        (
            summary,
            std::fs::read(out.join("models/svm-q-seed1.bin")).unwrap(),
        )
    };
    let (a, model_a) = go("a");
    let methods = a.as_array().unwrap();
    assert_eq!(methods.len(), 3);
    for m in methods {
        assert_eq!(m["world"], "point-world", "{m}");
        assert_eq!(m["runs"], 2);
        assert!(m["paper_reference"].is_null(), "{m}");
        let d = &m["deployed"];
        for r in d["per_run"].as_array().unwrap() {
            let steps = r["mean_steps"].as_f64().unwrap();
            let ret = r["mean_return"].as_f64().unwrap();
            assert!((ret + steps).abs() < 1e-9, "{r}");
        }
    }
    // The simulator's model records its world.
    let model = svrl_core::Model::from_bytes(&model_a).unwrap();
    assert_eq!(model.world(), "point-world");
    let (b, model_b) = go("b");
    let strip = |v: &serde_json::Value| {
        let mut v = v.clone();
        for m in v.as_array_mut().unwrap() {
            let m = m.as_object_mut().unwrap();
            for k in ["wall_time_s", "run_wall_time_mean_s", "threads"] {
                m.remove(k);
            }
        }
        v
    };
    assert_eq!(strip(&a), strip(&b));
    assert_eq!(model_a, model_b);
    let bad = run(
        "trainer",
        &[
            "experiment",
            "--env-cmd",
            "/nonexistent/simulator",
            "--out-dir",
            dir.path().join("c").to_str().unwrap(),
            "--quiet",
        ],
    );
    assert_clean_failure(&bad, "/nonexistent/simulator");
    assert!(!dir.path().join("c").exists());
    // A simulator is the world: a built-in world's flag is refused.
    let both = run(
        "trainer",
        &[
            "experiment",
            "--env-cmd",
            &cmd,
            "--world",
            "mountain-car",
            "--out-dir",
            dir.path().join("d").to_str().unwrap(),
        ],
    );
    assert!(!both.status.success());
}
