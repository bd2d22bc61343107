//! svrl-tests: the end-to-end tests in `tests/` (one test binary, `e2e`),
//! which drive the real `trainer` and `firmware-sim` binaries and the crates
//! together, and the assertion helpers every crate's tests share.
//!
//! [`bin`] makes sure the binaries are built from the current sources (one
//! `cargo build` per test process, a no-op when up to date) and returns
//! their path; [`run`] runs one and captures its output. [`keys`] lists the
//! documented keys of each JSON output, [`assert_keys`] checks them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn target_profile_dir() -> PathBuf {
    // .../target/<profile>/deps/<test-exe>
    let exe = std::env::current_exe().unwrap_or_default();
    exe.parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| workspace_root().join("target").join("debug"))
}

fn build_bins() -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace_root()).args([
        "build",
        "--quiet",
        "--bins",
        "-p",
        "svrl-trainer",
        "-p",
        "firmware-sim",
    ]);
    if target_profile_dir().file_name().and_then(|s| s.to_str()) == Some("release") {
        cmd.arg("--release");
    }
    let out = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

/// Path of a workspace binary (`trainer` or `firmware-sim`), built if needed.
pub fn bin(name: &str) -> PathBuf {
    static BUILT: OnceLock<Result<(), String>> = OnceLock::new();
    if let Err(e) = BUILT.get_or_init(build_bins) {
        panic!("building the binaries failed:\n{e}");
    }
    target_profile_dir().join(name)
}

/// Runs `name` with `args` and returns its output.
pub fn run(name: &str, args: &[&str]) -> Output {
    Command::new(bin(name))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {name}: {e}"))
}

/// Runs `cmd` to its end and returns its output, unless it is still
/// running after `limit`: then it is killed and this panics. A guard
/// against a hang, not a speed check: `limit` is minutes where the command
/// takes seconds, so a loaded machine does not fail it.
///
/// # Panics
///
/// When the command cannot start or outlives `limit`.
pub fn output_within(cmd: &mut Command, limit: std::time::Duration) -> Output {
    use std::process::Stdio;
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let drain = |r: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            if let Some(mut r) = r {
                let _ = r.read_to_end(&mut buf);
            }
            buf
        })
    };
    let out = drain(child.stdout.take().map(|r| Box::new(r) as _));
    let err = drain(child.stderr.take().map(|r| Box::new(r) as _));
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait for the child") {
            break st;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} still ran after {limit:?}: killed");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    Output {
        status,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
    }
}

/// Asserts that a run failed cleanly: non-zero exit, no panic, and a
/// one-line error on stderr that contains `needle`. Returns the message.
pub fn assert_clean_failure(out: &Output, needle: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "expected failure, got success; stderr: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    assert_eq!(
        out.status.code().map(|c| c > 0 && c < 100),
        Some(true),
        "bad exit status {:?}: {stderr}",
        out.status
    );
    let line = stderr.trim();
    assert_eq!(line.lines().count(), 1, "expected one line, got: {stderr}");
    assert!(
        line.contains(needle),
        "error does not mention `{needle}`: {line}"
    );
    line.to_string()
}

/// Stdout of a successful run (panics with stderr otherwise).
pub fn stdout_ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "command failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A case that cannot run on this machine (`why`, e.g. `mknod` refused):
/// a notice on stderr, or a failure where `SVRL_REQUIRE_ALL` is set, as
/// `.ci/run` sets it, so no check is skipped silently in CI.
///
/// # Panics
///
/// When `SVRL_REQUIRE_ALL` is set.
pub fn skip(why: &str) {
    assert!(
        std::env::var_os("SVRL_REQUIRE_ALL").is_none(),
        "SVRL_REQUIRE_ALL is set, but {why}"
    );
    eprintln!("notice: skipping a case: {why}");
}

/// Whether `python3` can import gymnasium. Without it a Gymnasium test is
/// skipped with a notice, or fails where `SVRL_REQUIRE_GYMNASIUM` is set,
/// as `.ci/run` sets it.
///
/// # Panics
///
/// When gymnasium is missing and `SVRL_REQUIRE_GYMNASIUM` is set.
pub fn gymnasium() -> bool {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import gymnasium"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("SVRL_REQUIRE_GYMNASIUM").is_none(),
            "SVRL_REQUIRE_GYMNASIUM is set but gymnasium cannot be imported"
        );
        eprintln!("notice: skipping a Gymnasium test: python3 -m pip install gymnasium");
    }
    ok
}

/// The documented keys of the JSON outputs (docs/commands.md).
pub mod keys {
    /// `trainer learn --json`.
    pub const LEARN_SUMMARY: &[&str] = &[
        "trials",
        "seed",
        "first_success_trial",
        "successes",
        "last50_mean_steps",
        "support_vectors",
        "support_vectors_per_action",
        "transitions",
        "model_bytes",
        "model",
        "wall_time_s",
        "iteration_cap_hits",
    ];

    /// `firmware-sim replay --json` (closed loop).
    pub const REPLAY_REPORT: &[&str] = &[
        "episodes",
        "successes",
        "success_rate",
        "mean_steps",
        "max_steps",
        "decision_us_mean",
        "decision_us_max",
        "deadline_misses",
        "hz",
        "policy",
        "seed",
        "action_hash",
        "support_vectors",
    ];

    /// One method's object in `trainer experiment`'s `summary.json`.
    pub const EXPERIMENT_SUMMARY: &[&str] = &[
        "method",
        "runs",
        "trials",
        "plateau_steps",
        "convergence_trial",
        "support_vectors_mean",
        "support_vectors_std",
        "greedy_success_rate",
        "greedy_mean_steps",
        "wall_time_s",
        "paper_reference",
        "deployed",
    ];

    /// Keys of `deployed` in each `summary.json` object (SPEC §6).
    pub const DEPLOYED_SUMMARY: &[&str] = &[
        "rule",
        "episodes",
        "success_rate_mean",
        "success_rate_worst",
        "mean_steps",
        "mean_steps_worst",
        "per_run",
        "optimal_mean_steps",
        "gap_mean",
        "gap_worst",
        "gap_success_mean",
        "gap_runs",
        "mean_return",
        "mean_return_worst",
    ];

    /// Keys of each entry of `deployed.per_run`.
    pub const DEPLOYED_RUN: &[&str] = &[
        "seed",
        "eval_seed",
        "episodes",
        "success_rate",
        "mean_steps",
        "mean_steps_success",
        "worst_steps",
        "has_model",
        "mean_return",
        "optimality",
    ];
}

/// Asserts that the JSON object `v` has every key of `keys` (e.g. a list of
/// [`keys`]); `what` names the object in the failure message.
pub fn assert_keys(v: &serde_json::Value, keys: &[&str], what: &str) {
    let missing: Vec<&str> = keys
        .iter()
        .copied()
        .filter(|k| v.get(k).is_none())
        .collect();
    assert!(missing.is_empty(), "{what} lacks {missing:?}: {v}");
}
