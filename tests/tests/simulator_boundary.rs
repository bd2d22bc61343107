//! The simulator boundary of `trainer learn --env-cmd`: protocol 2's
//! rewards, episode ends, sequence numbers and declared defaults; replies
//! that cannot belong to the message they answer; and protocol 1 still
//! working. Each bad reply ends the run with one line naming the trial and
//! step, and leaves an existing model as it was.

use std::path::PathBuf;
use std::process::Output;

use svrl_tests::{assert_clean_failure, run, stdout_ok, workspace_root};

use crate::json;

/// `python3 'tests/sims/boundary_env.py' ARGS` as an `--env-cmd` value,
/// each whitespace-separated word of `args` single-quoted.
fn sim(args: &str) -> String {
    let script: PathBuf = workspace_root().join("tests/sims/boundary_env.py");
    let words: Vec<String> = args.split_whitespace().map(|w| format!("'{w}'")).collect();
    format!("python3 '{}' {}", script.display(), words.join(" "))
}

/// `trainer learn --env-cmd CMD --out DIR/m.bin --curve DIR/curve.csv
/// ARGS`, with `--trials 4` and `--env-timeout 20` unless `ARGS` has them.
fn learn(dir: &std::path::Path, cmd: &str, extra: &[&str]) -> Output {
    let model = dir.join("m.bin");
    let curve = dir.join("curve.csv");
    let mut args = vec![
        "learn",
        "--env-cmd",
        cmd,
        "--out",
        model.to_str().unwrap(),
        "--curve",
        curve.to_str().unwrap(),
    ];
    for (flag, value) in [("--trials", "4"), ("--env-timeout", "20")] {
        if !extra.contains(&flag) {
            args.extend([flag, value]);
        }
    }
    args.extend_from_slice(extra);
    run("trainer", &args)
}

/// A run in which no trial reached the goal: the paper's method writes no
/// model then (an error), `svm-q` its model; either way the curve.
fn no_goal_run(out: &Output) {
    if !out.status.success() {
        assert_clean_failure(out, "no trial reached the goal");
    }
}

/// The steps of each trial in `DIR/curve.csv`.
fn curve_steps(dir: &std::path::Path) -> Vec<u32> {
    std::fs::read_to_string(dir.join("curve.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn protocol_2_and_protocol_1_simulators_learn() {
    for protocol in ["2", "1"] {
        let dir = tempfile::tempdir().unwrap();
        let cmd = sim(&format!("--protocol {protocol} none"));
        let s = json(&stdout_ok(&learn(dir.path(), &cmd, &["--json"])));
        assert_eq!(s["trials"], 4, "protocol {protocol}: {s}");
        assert!(
            s["successes"].as_u64().unwrap() >= 1,
            "protocol {protocol}: {s}"
        );
        let bytes = std::fs::read(dir.path().join("m.bin")).unwrap();
        let m = svrl_core::Model::from_bytes(&bytes).unwrap();
        assert_eq!(m.world(), "boundary");
    }
}

#[test]
fn every_reply_that_cannot_belong_to_its_message_is_refused_with_one_line() {
    // (simulator arguments, what the line names, where).
    let cases = [
        // A repeated line: protocol 2 sees the sequence number at once.
        (
            "duplicate 1 2",
            "(a stray or repeated line)",
            "at trial 1, step 3",
        ),
        (
            "duplicate 2 1",
            "(a stray or repeated line)",
            "at trial 2, step 2",
        ),
        (
            "seq-behind 1 3",
            "carries seq 3, the message sent was seq 4",
            "at trial 1, step 3",
        ),
        (
            "seq-behind 1 1",
            "carries seq 1, the message sent was seq 2",
            "step 1",
        ),
        ("no-seq 1 2", "has no `seq`", "at trial 1, step 2"),
        // Protocol 1 has no sequence number: the repeated step reply is
        // found when it is read as the next trial's reset reply.
        (
            "--protocol 1 duplicate 1 2",
            "unknown field `goal` in a reset reply",
            "at trial 2, reset",
        ),
        (
            "--protocol 1 reset-extra:\"goal\":false 1 1",
            "unknown field `goal` in a reset reply",
            "at trial 1, reset",
        ),
        (
            "reset-extra:\"collided\":false 2 1",
            "unknown field `collided` in a reset reply",
            "at trial 2, reset",
        ),
        (
            "reset-extra:\"reward\":-1 1 1",
            "unknown field `reward` in a reset reply",
            "at trial 1, reset",
        ),
        // Rewards: NaN and infinities as Python writes them, beyond f32,
        // beyond f64, not a number.
        (
            "extra:\"reward\":NaN 1 2",
            "NaN or Infinity",
            "at trial 1, step 2",
        ),
        (
            "extra:\"reward\":-Infinity 1 2",
            "NaN or Infinity",
            "step 2",
        ),
        (
            "extra:\"reward\":3.5e38 1 3",
            "the reward 3.5e38 is not a finite f32",
            "at trial 1, step 3",
        ),
        (
            "extra:\"reward\":-1e39 1 1",
            "is not a finite f32",
            "at trial 1, step 1",
        ),
        (
            "extra:\"reward\":1e400 1 1",
            "beyond the range of a 64-bit float",
            "step 1",
        ),
        (
            "extra:\"reward\":\"1\" 1 1",
            "`reward` is \"1\", not a number",
            "step 1",
        ),
        // Contradictions.
        (
            "extra:\"goal\":true,\"truncated\":true 1 1",
            "contradictory reply: `goal` with `truncated`",
            "at trial 1, step 1",
        ),
        (
            "extra:\"goal\":true,\"terminated\":false 1 2",
            "`goal` with `terminated: false`",
            "step 2",
        ),
        (
            "extra:\"reset\":true,\"truncated\":true 1 1",
            "`reset` with `terminated` or `truncated`",
            "step 1",
        ),
        ("extra:\"terminated\":1 1 1", "not true or false", "step 1"),
        (
            "extra:\"done\":true 1 1",
            "unknown field `done` in a step reply",
            "step 1",
        ),
        // Protocol-2 fields in a protocol-1 reply.
        (
            "--protocol 1 extra:\"reward\":-1 1 1",
            "`reward` needs protocol 2 (the declaration says 1)",
            "step 1",
        ),
        (
            "--protocol 1 extra:\"truncated\":false 1 2",
            "`truncated` needs protocol 2",
            "step 2",
        ),
    ];
    for (args, needle, at) in cases {
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("m.bin");
        std::fs::write(&model, b"old").unwrap();
        let out = learn(dir.path(), &sim(args), &[]);
        let line = assert_clean_failure(&out, needle);
        assert!(line.contains(at), "{args}: {line}");
        assert!(line.contains("simulator `python3"), "{args}: {line}");
        assert_eq!(std::fs::read(&model).unwrap(), b"old", "{args}");
    }
}

#[test]
fn bad_declarations_of_protocol_2_are_refused_before_any_trial() {
    for (args, needle) in [
        (
            "decl-extra:\"defaults\":[1] none",
            "defaults is [1], not an object",
        ),
        (
            "decl-extra:\"reward_threshold\":NaN none",
            "NaN or Infinity",
        ),
        (
            "decl-extra:\"reward_threshold\":1e999 none",
            "beyond the range",
        ),
        ("decl-extra:\"trial_cap\":-3 none", "not a whole number"),
        (
            "--protocol 1 decl-extra:\"reward_threshold\":1 none",
            "needs protocol 2",
        ),
        (
            "defaults:{\"colour\":1} none",
            "the simulator's defaults (key `colour`): unknown field `colour`",
        ),
        (
            "defaults:{\"svm_q\":{\"sigma\":1}} none",
            "unknown field `sigma`",
        ),
        (
            "defaults:{\"trials\":\"many\"} none",
            "the simulator's defaults (key `trials`): invalid type",
        ),
        (
            "defaults:{\"svm_q\":{\"sigma_gen\":\"wide\"}} none",
            "the simulator's defaults (key `svm_q.sigma_gen`)",
        ),
        (
            "defaults:{\"world\":\"navigation\"} none",
            "the simulator is the world",
        ),
        ("defaults:{\"sigma_gen\":-1} none", "sigma_gen"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let line = assert_clean_failure(&learn(dir.path(), &sim(args), &[]), needle);
        assert!(line.contains("simulator `python3"), "{args}: {line}");
        assert!(!dir.path().join("m.bin").exists(), "{args}");
    }
}

#[test]
fn declared_defaults_apply_under_the_config_file_and_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    let cmd = sim(r#"defaults:{"trials":3,"seed":9} none"#);
    let trials = |extra: &[&str]| {
        let s = json(&stdout_ok(&learn(
            dir.path(),
            &cmd,
            &[&["--json"], extra].concat(),
        )));
        (s["trials"].as_u64().unwrap(), s["seed"].as_u64().unwrap())
    };
    // `learn` passes --trials 4; without it the simulator's 3 applies.
    let no_trials = |extra: &[&str]| {
        let model = dir.path().join("m.bin");
        let mut args = vec![
            "learn",
            "--env-cmd",
            &cmd,
            "--out",
            model.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        let s = json(&stdout_ok(&run("trainer", &args)));
        (s["trials"].as_u64().unwrap(), s["seed"].as_u64().unwrap())
    };
    assert_eq!(no_trials(&[]), (3, 9));
    assert_eq!(trials(&[]), (4, 9), "the flag over the simulator");
    std::fs::write(&config, "trials = 5\n").unwrap();
    let c = config.to_str().unwrap();
    assert_eq!(
        no_trials(&["--config", c]),
        (5, 9),
        "the config over the simulator"
    );
    assert_eq!(no_trials(&["--config", c, "--seed", "2"]), (5, 2));
    // A config's `world` does not apply to a simulator: refused.
    std::fs::write(&config, "world = \"mountain-car\"\n").unwrap();
    assert_clean_failure(
        &learn(dir.path(), &cmd, &["--config", c]),
        "the config's `world`",
    );
}

#[test]
fn protocol_2_episodes_end_at_terminated_and_truncated() {
    // Truncated at step 2 of every trial: the goal (4 steps away) is never
    // reached and no trial is longer than 2 steps.
    let dir = tempfile::tempdir().unwrap();
    let out = learn(dir.path(), &sim("truncate-at:2"), &[]);
    no_goal_run(&out);
    assert_eq!(curve_steps(dir.path()), [2, 2, 2, 2]);
    // Terminated (a failure, no goal) at step 3 of every trial.
    let dir = tempfile::tempdir().unwrap();
    let out = learn(dir.path(), &sim("terminate-at:3"), &[]);
    no_goal_run(&out);
    assert_eq!(curve_steps(dir.path()), [3, 3, 3, 3]);
}

/// Waits (up to a minute) until process `pid` is gone or a zombie about to
/// be reaped; panics if it still runs then.
#[cfg(target_os = "linux")]
fn assert_ends(pid: &str, what: &str) {
    let proc = PathBuf::from(format!("/proc/{pid}"));
    let t0 = std::time::Instant::now();
    while proc.exists()
        && !std::fs::read_to_string(proc.join("stat"))
            .unwrap_or_default()
            .contains(") Z ")
    {
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(60),
            "{what}: pid {pid} still runs"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// The process ids in `file`, one a line, once it holds `n` of them (waits
/// up to a minute).
#[cfg(target_os = "linux")]
fn pids(file: &std::path::Path, n: usize) -> Vec<String> {
    let t0 = std::time::Instant::now();
    loop {
        let text = std::fs::read_to_string(file).unwrap_or_default();
        let ids: Vec<String> = text.lines().map(str::to_string).collect();
        if ids.len() >= n {
            return ids;
        }
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(60),
            "{} holds {ids:?}",
            file.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_simulator_and_what_it_started_are_ended_on_every_exit_path() {
    // Timeout: the simulator forks a child that holds its stdout and then
    // hangs; both are ended.
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pids");
    let cmd = sim(&format!("--pid-file {} fork 1 2", pid_file.display()));
    let out = learn(dir.path(), &cmd, &["--env-timeout", "1"]);
    assert_clean_failure(&out, "at trial 1, step 2");
    for pid in pids(&pid_file, 2) {
        assert_ends(&pid, "after a timeout");
    }
    // Success through `sh -c '…; true'`: the shell's child is ended too.
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pids");
    let inner = sim(&format!("--pid-file {} none", pid_file.display()));
    let cmd = format!("sh -c \"{}; true\"", inner.replace('"', "\\\""));
    stdout_ok(&learn(dir.path(), &cmd, &[]));
    assert_ends(&pids(&pid_file, 1)[0], "after success");
    // A signal to the trainer: it ends, and so does a simulator that does
    // not read its stdin (and would not see it close).
    for signal in ["INT", "TERM", "HUP"] {
        let dir = tempfile::tempdir().unwrap();
        let pid_file = dir.path().join("pids");
        let cmd = sim(&format!("--pid-file {} ignore-stdin", pid_file.display()));
        let mut trainer = std::process::Command::new(svrl_tests::bin("trainer"))
            .args(["learn", "--env-cmd", &cmd, "--env-timeout", "3600", "--out"])
            .arg(dir.path().join("m.bin"))
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let pid = pids(&pid_file, 1).remove(0);
        let status = std::process::Command::new("kill")
            .args([format!("-{signal}"), trainer.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let end = trainer.wait().unwrap();
        assert!(!end.success(), "SIG{signal}: {end:?}");
        assert_ends(&pid, &format!("after SIG{signal}"));
        assert!(!dir.path().join("m.bin").exists());
    }
}

#[test]
fn a_simulator_that_writes_without_reading_ends_within_the_timeout_in_bounded_memory() {
    // Replies a trainer accepts, written without end and without reading a
    // message: the trainer's messages fill the pipe, and the next one
    // waits the timeout.
    let dir = tempfile::tempdir().unwrap();
    let cmd = sim("--protocol 1 blind");
    let t0 = std::time::Instant::now();
    let out = learn(
        dir.path(),
        &cmd,
        &[
            "--env-timeout",
            "2",
            "--trial-cap",
            "100000000",
            "--trials",
            "1",
        ],
    );
    assert_clean_failure(&out, "it has not read its stdin for 2 s (--env-timeout)");
    // Generous: the point is that it ends at all (it used to run on).
    assert!(t0.elapsed() < std::time::Duration::from_secs(120));
    // Lines without end that the trainer refuses end the run at once.
    let out = learn(dir.path(), &sim("flood"), &[]);
    assert_clean_failure(&out, "(a stray or repeated line)");
    // Under a small --memory too: the buffers are bounded.
    let out = learn(
        dir.path(),
        &sim("--protocol 1 blind"),
        &[
            "--env-timeout",
            "1",
            "--trial-cap",
            "100000000",
            "--memory",
            "64MiB",
        ],
    );
    assert_clean_failure(&out, "has not read its stdin");
}

#[cfg(target_os = "linux")]
#[test]
fn an_env_log_fifo_without_a_reader_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("log.fifo");
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(status.success());
    let out = learn(
        dir.path(),
        &sim("none"),
        &["--env-log", fifo.to_str().unwrap()],
    );
    assert_clean_failure(&out, "a FIFO that no process is reading");
}

#[test]
fn a_stray_line_after_the_last_reply_is_refused_in_protocol_1_too() {
    for protocol in ["1", "2"] {
        let dir = tempfile::tempdir().unwrap();
        let out = learn(
            dir.path(),
            &sim(&format!("--protocol {protocol} stray-at-close")),
            &[],
        );
        let line = assert_clean_failure(&out, "answers no message (a stray or repeated line)");
        assert!(line.contains("at close"), "{line}");
        assert!(!dir.path().join("m.bin").exists());
    }
}

#[test]
fn names_are_checked_where_they_enter_by_one_rule() {
    // From a simulator's declaration: C comment delimiters, CSV
    // separators, the log's own columns, colliding prefixes.
    for (args, needle) in [
        (
            "world:w*/int_evil_v=42;/*",
            "world name \"w*/int_evil_v=42;/*\" holds '*'",
        ),
        ("world:a,b", "holds ','"),
        ("names:[\"s_a*/x\",\"y\"]", "holds '*'"),
        (
            "names:[\"action\",\"goal\"]",
            "is a column of the transition log",
        ),
        ("names:[\"x\",\"s_x\"]", "begins with `s_`"),
        ("names:[\"a\",\"a\"]", "appears twice"),
        ("names:[\"a\\\\b\",\"c\"]", "holds '\\\\'"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let line = assert_clean_failure(&learn(dir.path(), &sim(args), &[]), needle);
        assert!(line.contains("at the declaration"), "{args}: {line}");
    }
    // From a log's header, before any row is read.
    let dir = tempfile::tempdir().unwrap();
    for (header, needle) in [
        (
            "s_a*/int evil_v=42;/*,action,t_a*/int evil_v=42;/*,goal",
            "holds '*'",
        ),
        ("s_s_x,s_x,action,t_s_x,t_x,goal", "begins with `s_`"),
        (
            "s_goal,action,t_goal,goal",
            "is a column of the transition log",
        ),
    ] {
        let log = dir.path().join("log.csv");
        std::fs::write(&log, format!("{header}\n")).unwrap();
        let out = run(
            "trainer",
            &[
                "fit",
                "--transitions",
                log.to_str().unwrap(),
                "--out",
                dir.path().join("m.bin").to_str().unwrap(),
            ],
        );
        assert_clean_failure(&out, needle);
    }
    // `fit --world`, at once.
    let log = dir.path().join("log.csv");
    let out = run(
        "trainer",
        &[
            "fit",
            "--transitions",
            log.to_str().unwrap(),
            "--out",
            "m.bin",
            "--world",
            "",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("1 to 32 bytes"),
        "{stderr}"
    );
}

#[test]
fn exports_refuse_names_the_c_cannot_use_and_state_the_models_deploy_rule() {
    let dir = tempfile::tempdir().unwrap();
    let s = crate::learn(dir.path(), &[]);
    assert!(s["successes"].as_u64().unwrap() > 0, "{s}");
    let model = dir.path().join("model.bin");
    let export = |format: &str, name: &str| {
        run(
            "trainer",
            &[
                "export",
                "--model",
                model.to_str().unwrap(),
                "--format",
                format,
                "--out-dir",
                dir.path().to_str().unwrap(),
                "--name",
                name,
            ],
        )
    };
    let long = "x".repeat(300);
    for (name, needle) in [
        ("int", "keyword"),
        ("_Bool", "begins with `_`"),
        ("NULL", "C library"),
        ("size_t", "`_t`"),
        ("main", "C library"),
        ("stdint", "shadows"),
        ("arm_math", "shadows"),
        (long.as_str(), "not a C identifier"),
        ("a*/b", "not a C identifier"),
    ] {
        for format in ["c-array", "cmsis-dsp"] {
            assert_clean_failure(&export(format, name), needle);
        }
    }
    let written: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".h"))
        .collect();
    assert!(written.is_empty(), "{written:?}");
    // The default mode's model: its rule, not the paper's.
    for format in ["c-array", "cmsis-dsp"] {
        stdout_ok(&export(format, "policy"));
        let h = std::fs::read_to_string(dir.path().join("policy.h")).unwrap();
        assert!(
            h.contains("Deploy rule (svm-q model): take the action with the largest"),
            "{h}"
        );
        assert!(
            !h.contains("positive actions") && !h.contains("among the actions"),
            "{h}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    crate::learn(dir.path(), &["--method", "paper"]);
    let model = dir.path().join("model.bin");
    let out = run(
        "trainer",
        &[
            "export",
            "--model",
            model.to_str().unwrap(),
            "--format",
            "cmsis-dsp",
            "--out-dir",
            dir.path().to_str().unwrap(),
        ],
    );
    stdout_ok(&out);
    let header = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "h"))
        .unwrap();
    let h = std::fs::read_to_string(header).unwrap();
    assert!(
        h.contains("Deploy rule (paper model): pick uniformly among"),
        "{h}"
    );
}

#[test]
fn messages_name_the_simulator_and_what_went_wrong() {
    let dir = tempfile::tempdir().unwrap();
    for (args, extra, needle) in [
        // An observation a model would refuse, named at its step.
        ("obs:[2e6,0] 1 2", &[][..], "at trial 1, step 2 (action"),
        ("obs:[0,-1.5e6] 1 1", &[], "beyond ±1e6"),
        // An error in place of the declaration is the simulator's message.
        (
            "decl-error",
            &[],
            "reported an error: no licence for this simulator",
        ),
        // What only a built-in world has is refused, not ignored.
        (
            "none",
            &["--step", "0.2"],
            "--step does not apply to a simulator's world",
        ),
        (
            "none",
            &["--start-heading", "north"],
            "--start-heading does not apply",
        ),
    ] {
        let line = assert_clean_failure(&learn(dir.path(), &sim(args), extra), needle);
        if !needle.contains("apply") {
            assert!(line.contains("simulator `python3"), "{args}: {line}");
        }
    }
    // A negative timeout is a value to refuse, not an unknown flag.
    for t in ["-1", "0", "1e9"] {
        let out = learn(dir.path(), &sim("none"), &["--env-timeout", t]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("`{t}` is not a number of seconds")),
            "{stderr}"
        );
    }
    let config = dir.path().join("c.toml");
    std::fs::write(&config, "step = 0.2\n").unwrap();
    assert_clean_failure(
        &learn(
            dir.path(),
            &sim("none"),
            &["--config", config.to_str().unwrap()],
        ),
        "the config's `step` does not apply",
    );
    // The summary's mean is over the trials there are.
    let text = stdout_ok(&learn(dir.path(), &sim("none"), &[]));
    assert!(text.contains("mean steps over all 4 trials:"), "{text}");
}

#[cfg(target_os = "linux")]
#[test]
fn a_simulator_that_exits_while_its_child_holds_the_output_is_named_and_both_end() {
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pids");
    let cmd = sim(&format!("--pid-file {} orphan 1 2", pid_file.display()));
    let out = learn(dir.path(), &cmd, &["--env-timeout", "600"]);
    let line = assert_clean_failure(&out, "a process it started still holds its stdout");
    assert!(
        line.contains("at trial 1, step 2") && line.contains("status 3"),
        "{line}"
    );
    for pid in pids(&pid_file, 2) {
        assert_ends(&pid, "after the simulator exited");
    }
}

fn adapter() -> PathBuf {
    workspace_root().join("examples/gymnasium_adapter.py")
}

#[test]
fn the_gymnasium_adapter_speaks_protocol_2_with_the_registered_time_limit() {
    if !svrl_tests::gymnasium() {
        return;
    }
    // Its own lines: the declaration and two replies, by hand.
    let mut child = std::process::Command::new("python3")
        .arg(adapter())
        .arg("CartPole-v1")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(
            b"{\"op\":\"reset\",\"seed\":3,\"seq\":1}\n{\"op\":\"step\",\"action\":1,\"seq\":2}\n\
              {\"op\":\"close\",\"seq\":3}\n",
        )
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text.lines().map(json).collect();
    assert_eq!(lines.len(), 3, "{text}");
    let decl = &lines[0];
    assert_eq!(decl["protocol"], 2);
    assert_eq!(decl["max_episode_steps"], 500);
    assert_eq!(decl["reward_threshold"], 475.0);
    // Finite bounds for every component: the space's, and the table's for
    // the unbounded velocities.
    let bounds = decl["bounds"].as_array().unwrap();
    assert!(
        bounds.iter().all(|b| b[0].is_f64() && b[1].is_f64()),
        "{decl}"
    );
    assert_eq!(bounds[1], serde_json::json!([-3.0, 3.0]));
    assert_eq!(bounds[3], serde_json::json!([-3.5, 3.5]));
    assert_eq!(lines[1]["seq"], 1);
    assert_eq!(lines[2]["seq"], 2);
    assert_eq!(lines[2]["reward"], 1.0);
    assert_eq!(lines[2]["terminated"], false);
    assert_eq!(
        lines[2]["goal"], false,
        "CartPole's terminated is a failure"
    );

    // Through the trainer: MountainCar-v0 keeps Gymnasium's 200 steps (no
    // random trial reaches the flag in them); CartPole-v1's pole falls
    // (terminated) long before its 500.
    let dir = tempfile::tempdir().unwrap();
    let mc = format!("python3 '{}' MountainCar-v0", adapter().display());
    let out = learn(dir.path(), &mc, &["--trials", "2"]);
    no_goal_run(&out);
    assert_eq!(curve_steps(dir.path()), [200, 200]);
    let cp = format!("python3 '{}' CartPole-v1", adapter().display());
    let out = learn(dir.path(), &cp, &["--trials", "3"]);
    no_goal_run(&out);
    let steps = curve_steps(dir.path());
    assert_eq!(steps.len(), 3);
    assert!(steps.iter().all(|&s| (1..500).contains(&s)), "{steps:?}");
}

/// The largest resident set of a running `trainer ARGS`, sampled until it
/// exits, in KiB, and its exit status (`None` if it still ran after two
/// minutes or grew past `limit` KiB: then it is killed).
#[cfg(target_os = "linux")]
fn peak_rss_kib(args: &[&str], limit: u64) -> (u64, Option<std::process::ExitStatus>) {
    let mut child = std::process::Command::new(svrl_tests::bin("trainer"))
        .args(args)
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let status_file = PathBuf::from(format!("/proc/{}/status", child.id()));
    let mut peak = 0;
    let t0 = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return (peak, Some(status));
        }
        if peak > limit || t0.elapsed() > std::time::Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            return (peak, None);
        }
        let rss = std::fs::read_to_string(&status_file)
            .unwrap_or_default()
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0);
        peak = peak.max(rss);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_flooding_simulator_does_not_grow_the_trainers_memory() {
    // The simulator writes accepted replies without end and reads nothing
    // for 3 s of timeout: the trainer holds a few lines, not the flood
    // (it used to grow by tens of MB a second).
    let dir = tempfile::tempdir().unwrap();
    let cmd = sim("--protocol 1 blind");
    let model = dir.path().join("m.bin");
    let (peak, status) = peak_rss_kib(
        &[
            "learn",
            "--env-cmd",
            &cmd,
            "--env-timeout",
            "3",
            "--trial-cap",
            "100000000",
            "--trials",
            "1",
            "--out",
            model.to_str().unwrap(),
        ],
        128 * 1024,
    );
    let status = status.expect("the trainer still ran (or grew) after the timeout");
    assert!(!status.success());
    assert!(peak > 0, "no sample of the trainer's memory");
    assert!(peak < 128 * 1024, "peak resident set {peak} KiB");
}

#[test]
fn the_firmwares_runners_count_instructions() {
    // `cargo run` in firmware/ prints "instructions": each QEMU runner must
    // pass -icount, or the figures are host time.
    let config =
        std::fs::read_to_string(workspace_root().join("firmware/.cargo/config.toml")).unwrap();
    let runners: Vec<&str> = config
        .lines()
        .filter(|l| l.trim_start().starts_with("runner") && l.contains("qemu-system-arm"))
        .collect();
    assert!(runners.len() >= 2, "{config}");
    for r in runners {
        assert!(r.contains("-icount shift=0,sleep=off"), "{r}");
    }
}
