//! Bad input gives one clear line and a non-zero exit, never a panic; a
//! failed or interrupted run leaves an existing model as it was.

use std::process::Command;

use svrl_tests::{assert_clean_failure, bin, run};

use crate::learn;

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

/// Learning interrupted by each signal docs/bad-input.md lists ends by that signal
/// and leaves the existing model. (Signals during the write itself, while
/// the temporary file exists: svrl-io's `tests/signals.rs`, and firmware-sim's
/// trace in `outputs_and_limits`.)
#[cfg(unix)]
#[test]
fn interrupting_learn_keeps_the_previous_model() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.bin");
    // (Linux's signal numbers.)
    for (signal, number) in [("INT", 2), ("TERM", 15), ("HUP", 1)] {
        std::fs::write(&model, b"previous model").unwrap();
        let mut child = Command::new(bin("trainer"))
            .args(["learn", "--quiet", "--trials", "100000", "--out"])
            .arg(&model)
            .spawn()
            .unwrap();
        // While it learns (the run takes minutes; this is no timing limit).
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let status = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let exit = child.wait().unwrap();
        assert_eq!(exit.signal(), Some(number), "{signal}: {exit:?}");
        assert_eq!(
            std::fs::read(&model).unwrap(),
            b"previous model",
            "{signal}"
        );
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{signal}: {names:?}");
    }
}
