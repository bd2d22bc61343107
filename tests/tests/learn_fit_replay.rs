//! Learning, its replay on the firmware's path, `fit` on its log, and
//! determinism.

use std::process::Command;

use svrl_core::Model;
use svrl_tests::keys::{LEARN_SUMMARY, REPLAY_REPORT};
use svrl_tests::{assert_keys, bin, run, stdout_ok};

use crate::{json, learn};

#[test]
fn learn_then_replay_on_the_firmware_path() {
    let dir = tempfile::tempdir().unwrap();
    let s = learn(dir.path(), &["--method", "paper"]);
    assert_keys(&s, LEARN_SUMMARY, "learn --json");
    assert_eq!(s["trials"], 20);
    let model = dir.path().join("model.bin");
    let bytes = std::fs::read(&model).unwrap();
    assert_eq!(s["model_bytes"].as_u64(), Some(bytes.len() as u64));
    let m = Model::from_bytes(&bytes).expect("the written model loads");
    assert_eq!(
        s["support_vectors"].as_u64(),
        Some(m.total_support_vectors() as u64)
    );

    let r = json(&stdout_ok(&run(
        "firmware-sim",
        &[
            "replay",
            "--model",
            model.to_str().unwrap(),
            "--episodes",
            "50",
            "--seed",
            "7",
            "--policy",
            "paper",
            "--json",
        ],
    )));
    assert_keys(&r, REPLAY_REPORT, "replay --json");
    assert_eq!(r["episodes"], 50);
    let rate = r["success_rate"].as_f64().unwrap();
    assert!(
        rate >= 0.8,
        "replay succeeded on only {rate} of the episodes"
    );
    assert_eq!(r["action_hash"].as_str().map(str::len), Some(16));
}

#[test]
fn fit_on_the_log_of_a_learning_run_gives_the_same_decision_functions() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("data.csv");
    learn(
        dir.path(),
        &["--method", "paper", "--transitions", log.to_str().unwrap()],
    );
    let refit = dir.path().join("refit.bin");
    stdout_ok(&run(
        "trainer",
        &[
            "fit",
            "--method",
            "paper",
            "--transitions",
            log.to_str().unwrap(),
            "--out",
            refit.to_str().unwrap(),
        ],
    ));
    let a = std::fs::read(dir.path().join("model.bin")).unwrap();
    let b = std::fs::read(&refit).unwrap();
    let (a, b) = (
        Model::from_bytes(&a).unwrap(),
        Model::from_bytes(&b).unwrap(),
    );
    // The recorded parameters are the run's; the trial count and seed, which
    // a log does not hold, are recorded as unknown by `fit`.
    let (pa, pb) = (a.provenance(), b.provenance());
    assert_eq!(pa.trials(), Some(20));
    assert_eq!(pa.seed(), Some(1));
    assert_eq!(pb.trials(), None);
    assert_eq!(pb.seed(), None);
    assert_eq!(pa.method(), pb.method());
    assert_eq!(
        pa.params().collect::<Vec<_>>(),
        pb.params().collect::<Vec<_>>()
    );
    assert_eq!(pa.transitions(), pb.transitions());
    assert_eq!(a.n_actions(), b.n_actions());
    for (x, y) in a.actions().iter().zip(b.actions()) {
        assert!(x.n_sv() > 0);
        assert_eq!(x.data_bytes(), y.data_bytes());
        assert_eq!(x.bias().to_bits(), y.bias().to_bits());
        assert_eq!(x.gamma().to_bits(), y.gamma().to_bits());
    }
    // And so identical decision values anywhere.
    for i in 0..200 {
        let t = i as f32 * 0.031;
        let obs = [
            0.2 + t,
            (t * 3.0).sin() * 3.0,
            0.5 + t * 0.5,
            (t * 5.0).cos() * 3.0,
        ];
        assert_eq!(a.decisions(&obs).unwrap(), b.decisions(&obs).unwrap());
    }
}

#[test]
fn same_seed_same_model_bytes_across_runs_and_thread_counts() {
    let run_with = |threads: &str| {
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("m.bin");
        let out = Command::new(bin("trainer"))
            .env("RAYON_NUM_THREADS", threads)
            .args(["learn", "--quiet", "--trials", "15", "--seed", "3", "--out"])
            .arg(&model)
            .output()
            .unwrap();
        stdout_ok(&out);
        std::fs::read(model).unwrap()
    };
    let one = run_with("1");
    let two = run_with("2");
    let again = run_with("2");
    assert_eq!(one, two, "thread count changed the model");
    assert_eq!(two, again, "two runs with the same seed differ");
    let other = {
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("m.bin");
        stdout_ok(&run(
            "trainer",
            &[
                "learn",
                "--quiet",
                "--trials",
                "15",
                "--seed",
                "4",
                "--out",
                model.to_str().unwrap(),
            ],
        ));
        std::fs::read(model).unwrap()
    };
    assert_ne!(one, other, "another seed gave the same model");
}

#[test]
fn the_papers_method_gives_the_same_model_bytes_on_one_and_two_threads() {
    let run_with = |threads: &str| {
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("m.bin");
        let out = Command::new(bin("trainer"))
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "learn", "--method", "paper", "--quiet", "--trials", "30", "--seed", "2", "--out",
            ])
            .arg(&model)
            .output()
            .unwrap();
        stdout_ok(&out);
        std::fs::read(model).unwrap()
    };
    let one = run_with("1");
    let two = run_with("2");
    let m = Model::from_bytes(&one).unwrap();
    assert_eq!(m.provenance().method(), "paper");
    assert!(m.total_support_vectors() > 0);
    assert!(
        one == two,
        "the thread count changed the paper-method model"
    );
}
