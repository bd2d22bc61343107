//! End to end: `trainer learn` → `model.bin` → `firmware-sim replay`, the
//! `fit` reproduction of a learning run, determinism across runs and thread
//! counts, and the bad-input and no-data-loss behaviour of the binaries.

use std::path::Path;
use std::process::Command;

use svrl_core::Model;
use svrl_tests::{assert_clean_failure, bin, run, stdout_ok};

fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

fn learn(dir: &Path, extra: &[&str]) -> serde_json::Value {
    let model = dir.join("model.bin");
    let mut args = vec![
        "learn",
        "--out",
        model.to_str().unwrap(),
        "--trials",
        "20",
        "--seed",
        "1",
        "--json",
    ];
    args.extend_from_slice(extra);
    json(&stdout_ok(&run("trainer", &args)))
}

#[test]
fn learn_then_replay_on_the_firmware_path() {
    let dir = tempfile::tempdir().unwrap();
    let s = learn(dir.path(), &[]);
    for key in [
        "trials",
        "first_success_trial",
        "last50_mean_steps",
        "support_vectors",
        "model_bytes",
        "wall_time_s",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}: {s}");
    }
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
    for key in [
        "episodes",
        "successes",
        "success_rate",
        "mean_steps",
        "max_steps",
        "decision_us_mean",
        "decision_us_max",
        "action_hash",
    ] {
        assert!(r.get(key).is_some(), "report lacks {key}: {r}");
    }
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
    learn(dir.path(), &["--transitions", log.to_str().unwrap()]);
    let refit = dir.path().join("refit.bin");
    stdout_ok(&run(
        "trainer",
        &[
            "fit",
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
fn corrupt_models_are_rejected_with_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    learn(dir.path(), &[]);
    let good = std::fs::read(dir.path().join("model.bin")).unwrap();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "flipped.bin",
            {
                let mut b = good.clone();
                let i = b.len() / 2;
                b[i] ^= 0x40;
                b
            },
            "CRC",
        ),
        ("truncated.bin", good[..good.len() - 7].to_vec(), "length"),
        (
            "magic.bin",
            {
                let mut b = good.clone();
                b[0] = b'X';
                b
            },
            "SVRL",
        ),
        (
            "version.bin",
            {
                let mut b = good.clone();
                b[4] = 9;
                b
            },
            "version 9",
        ),
        ("empty.bin", Vec::new(), "too short"),
    ];
    for (name, bytes, needle) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let p = path.to_str().unwrap();
        assert_clean_failure(&run("trainer", &["inspect", p]), needle);
        assert_clean_failure(&run("firmware-sim", &["replay", "--model", p]), needle);
    }
    let missing = dir.path().join("missing.bin");
    let p = missing.to_str().unwrap();
    assert_clean_failure(&run("trainer", &["inspect", p]), "missing.bin");
    assert_clean_failure(
        &run("firmware-sim", &["replay", "--model", p]),
        "missing.bin",
    );
}

#[test]
fn bad_parameters_config_and_logs_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.bin");
    let o = out.to_str().unwrap();
    for (flag, value, needle) in [
        ("--epsilon", "1.5", "epsilon"),
        ("--sigma-value", "0", "sigma_value"),
        ("--sigma-gen", "-1", "sigma_gen"),
        ("--c", "0", "`c`"),
        ("--l", "0", "`l`"),
        ("--m", "0", "`m`"),
        ("--trial-cap", "0", "trial_cap"),
        ("--step", "NaN", "step"),
        ("--d-th", "-0.5", "d_th"),
    ] {
        let r = run("trainer", &["learn", "--out", o, flag, value]);
        assert_clean_failure(&r, needle);
    }
    let cfg = dir.path().join("learn.toml");
    std::fs::write(&cfg, "m = 5\nsigmaa = 0.3\n").unwrap();
    assert_clean_failure(
        &run(
            "trainer",
            &["learn", "--out", o, "--config", cfg.to_str().unwrap()],
        ),
        "sigmaa",
    );
    let csv = dir.path().join("bad.csv");
    std::fs::write(
        &csv,
        "s_d1,s_th1,s_d2,s_th2,action,t_d1,t_th1,t_d2,t_th2,goal\n\
         1,0,1,0,0,1,0,1,0,0\n\
         1,0,1,0,5,1,0,1,0,0\n",
    )
    .unwrap();
    let msg = assert_clean_failure(
        &run(
            "trainer",
            &["fit", "--transitions", csv.to_str().unwrap(), "--out", o],
        ),
        "bad.csv:3",
    );
    assert!(msg.contains("action"), "{msg}");
    assert!(!out.exists(), "a failed fit wrote a model");
}

#[test]
fn no_success_or_failed_write_leaves_the_existing_model_intact() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.bin");
    std::fs::write(&model, b"previous model").unwrap();
    let m = model.to_str().unwrap();
    // A one-step cap can never reach the goal.
    let r = run(
        "trainer",
        &[
            "learn",
            "--out",
            m,
            "--trials",
            "3",
            "--trial-cap",
            "1",
            "--quiet",
        ],
    );
    assert_clean_failure(&r, "no trial reached the goal");
    assert_eq!(std::fs::read(&model).unwrap(), b"previous model");
    // An output whose directory cannot exist.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let bad = blocker.join("model.bin");
    let r = run(
        "trainer",
        &[
            "learn",
            "--out",
            bad.to_str().unwrap(),
            "--trials",
            "10",
            "--quiet",
        ],
    );
    assert_clean_failure(&r, "cannot write");
    // Only the files we made are there: no temp files left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[cfg(unix)]
#[test]
fn interrupting_learn_keeps_the_previous_model() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.bin");
    std::fs::write(&model, b"previous model").unwrap();
    let mut child = Command::new(bin("trainer"))
        .args(["learn", "--quiet", "--trials", "100000", "--out"])
        .arg(&model)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let exit = child.wait().unwrap();
    assert!(!exit.success());
    assert_eq!(std::fs::read(&model).unwrap(), b"previous model");
}
