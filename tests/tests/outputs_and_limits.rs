//! Outputs, resources and limits, through the real binaries: outputs on
//! devices, FIFOs and symbolic links (created in a temp directory, never the
//! system's), the same file as input and output, closed pipes and full
//! devices, outputs checked before work, the memory budget (also under
//! `ulimit -v`), thread counts, interrupts, and errors printed once.

use std::io::Read;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use svrl_tests::{assert_clean_failure, bin, run, stdout_ok};

use crate::{json, learn};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `dir/model.bin` and `dir/log.csv` from a 20-trial run of the paper
/// mode.
fn model_and_log(dir: &Path) -> (PathBuf, PathBuf) {
    let log = dir.join("log.csv");
    learn(dir, &["--method", "paper", "--transitions", s(&log)]);
    (dir.join("model.bin"), log)
}

fn mkfifo(path: &Path) {
    let st = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(st.success(), "mkfifo failed");
}

/// Reads a FIFO to its end on a thread.
fn drain(fifo: &Path) -> std::thread::JoinHandle<Vec<u8>> {
    let fifo = fifo.to_path_buf();
    std::thread::spawn(move || std::fs::read(fifo).unwrap())
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn no_temp_files(dir: &Path) {
    let left: Vec<String> = files_in(dir)
        .into_iter()
        .filter(|n| n.starts_with(".svrl-") || n.starts_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temp files left: {left:?}");
}

#[test]
fn devices_fifos_and_symlinks_are_written_through_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (model, log) = model_and_log(d);
    let before = files_in(d);

    // The system's /dev/null is written through (as root it used to be
    // replaced by a regular file): still a character device afterwards.
    let out = run(
        "trainer",
        &["fit", "--transitions", s(&log), "--out", "/dev/null"],
    );
    stdout_ok(&out);
    let null = std::fs::metadata("/dev/null").unwrap();
    assert!(null.file_type().is_char_device());

    // A FIFO gets the model through it, and stays a FIFO.
    let fifo = d.join("model.fifo");
    mkfifo(&fifo);
    let reader = drain(&fifo);
    stdout_ok(&run(
        "trainer",
        &["fit", "--transitions", s(&log), "--out", s(&fifo)],
    ));
    let through = reader.join().unwrap();
    assert_eq!(&through[..4], b"SVRL");
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    // And firmware-sim's trace.
    let reader = drain(&fifo);
    let out = run(
        "firmware-sim",
        &[
            "replay",
            "--model",
            s(&model),
            "--episodes",
            "2",
            "--trace",
            s(&fifo),
        ],
    );
    stdout_ok(&out);
    let trace = String::from_utf8(reader.join().unwrap()).unwrap();
    assert!(trace.starts_with("episode,step,"), "{trace}");

    // A device node made here (the null device's numbers) is written
    // through and stays a device; skipped where mknod is not permitted
    // (unless SVRL_REQUIRE_ALL is set).
    let dev = d.join("null-node");
    if Command::new("mknod")
        .args([s(&dev), "c", "1", "3"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success())
    {
        stdout_ok(&run(
            "trainer",
            &["fit", "--transitions", s(&log), "--out", s(&dev)],
        ));
        assert!(
            std::fs::symlink_metadata(&dev)
                .unwrap()
                .file_type()
                .is_char_device()
        );
        let curve = run(
            "trainer",
            &[
                "learn",
                "--trials",
                "3",
                "--out",
                s(&dev),
                "--curve",
                s(&dev),
                "-q",
            ],
        );
        // Two outputs may share only the system's null device itself; this
        // node is another file, so two outputs into it are refused.
        assert_clean_failure(&curve, "two outputs");
        std::fs::remove_file(&dev).unwrap();
    } else {
        svrl_tests::skip("`mknod` is not permitted here (the device-node case)");
    }

    // A symbolic link to a regular file: the file is replaced, the link
    // stays a link.
    let target = d.join("runs-7.bin");
    std::fs::write(&target, b"old").unwrap();
    let link = d.join("latest.bin");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    stdout_ok(&run(
        "trainer",
        &["fit", "--transitions", s(&log), "--out", s(&link)],
    ));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(&std::fs::read(&target).unwrap()[..4], b"SVRL");
    // A dangling one is refused before any work.
    let dangling = d.join("dangling.bin");
    std::os::unix::fs::symlink(d.join("nowhere/x.bin"), &dangling).unwrap();
    assert_clean_failure(
        &run(
            "trainer",
            &["fit", "--transitions", s(&log), "--out", s(&dangling)],
        ),
        "does not exist",
    );
    // /dev/stdout is written through (here a pipe).
    let out = run(
        "firmware-sim",
        &[
            "replay",
            "--model",
            s(&model),
            "--episodes",
            "1",
            "--trace",
            "/dev/stdout",
        ],
    );
    assert!(stdout_ok(&out).starts_with("episode,step,"));
    for f in before {
        assert!(d.join(&f).exists(), "{f} is gone");
    }
    no_temp_files(d);
}

#[test]
fn an_output_that_is_an_input_or_another_output_is_refused_before_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (model, log) = model_and_log(d);
    let log_bytes = std::fs::read(&log).unwrap();
    let model_bytes = std::fs::read(&model).unwrap();
    let link = d.join("link.csv");
    std::os::unix::fs::symlink(&log, &link).unwrap();
    let hard = d.join("hard.bin");
    std::fs::hard_link(&model, &hard).unwrap();
    let config = d.join("c.toml");
    std::fs::write(&config, "m = 5\n").unwrap();
    let dotted = format!("{}/./log.csv", s(d));
    let data = d.join("d");
    std::fs::write(&data, "1 1:0.5\n-1 1:-0.5\n").unwrap();
    stdout_ok(&run(
        "trainer",
        &["svm-train", s(&data), &format!("{}.model", s(&data))],
    ));
    let dmodel = format!("{}.model", s(&data));
    let m2 = d.join("m2.bin");
    let cases: Vec<(Vec<&str>, &str, &str)> = vec![
        (
            vec!["fit", "--transitions", s(&log), "--out", s(&log)],
            "--out",
            "--transitions",
        ),
        (
            vec!["fit", "--transitions", s(&log), "--out", s(&link)],
            "--out",
            "--transitions",
        ),
        (
            vec!["fit", "--transitions", s(&log), "--out", &dotted],
            "--out",
            "--transitions",
        ),
        (
            vec!["fit", "--transitions", s(&link), "--out", s(&log)],
            "--out",
            "--transitions",
        ),
        (
            vec![
                "learn",
                "--trials",
                "3",
                "--config",
                s(&config),
                "--out",
                s(&config),
            ],
            "--out",
            "--config",
        ),
        (
            vec![
                "learn",
                "--trials",
                "3",
                "--out",
                s(&log),
                "--curve",
                s(&log),
            ],
            "--curve",
            "--out",
        ),
        (
            vec![
                "learn",
                "--trials",
                "3",
                "--out",
                s(&m2),
                "--curve",
                s(&log),
                "--transitions",
                s(&log),
            ],
            "--transitions",
            "--curve",
        ),
        (
            vec!["svm-predict", s(&data), &dmodel, s(&data)],
            "OUT",
            "DATA",
        ),
        (
            vec!["svm-predict", s(&data), &dmodel, &dmodel],
            "OUT",
            "MODEL",
        ),
        (vec!["svm-train", s(&data), s(&data)], "MODEL", "DATA"),
        (
            vec!["quantize", s(&model), "--out", s(&hard)],
            "--out",
            "MODEL",
        ),
        (
            vec!["plot-policy", "--model", s(&model), "--out", s(&model)],
            "--out",
            "--model",
        ),
    ];
    for (args, out_flag, in_flag) in cases {
        let o = run("trainer", &args);
        let line = assert_clean_failure(&o, "the same file");
        assert!(
            line.contains(out_flag) && line.contains(in_flag),
            "{args:?}: {line}"
        );
    }
    let o = run(
        "firmware-sim",
        &["replay", "--model", s(&model), "--trace", s(&model)],
    );
    let line = assert_clean_failure(&o, "the same file");
    assert!(
        line.contains("--trace") && line.contains("--model"),
        "{line}"
    );
    let o = run(
        "firmware-sim",
        &["replay", "--model", s(&model), "--trace", s(&hard)],
    );
    assert_clean_failure(&o, "the same file");
    // export: NAME.c would be the model.
    let as_c = d.join("x.c");
    std::fs::copy(&model, &as_c).unwrap();
    let o = run(
        "trainer",
        &[
            "export",
            "--model",
            s(&as_c),
            "--format",
            "c-array",
            "--out-dir",
            s(d),
            "--name",
            "x",
        ],
    );
    assert_clean_failure(&o, "the same file");
    assert_eq!(std::fs::read(&log).unwrap(), log_bytes);
    assert_eq!(std::fs::read(&model).unwrap(), model_bytes);
    assert_eq!(std::fs::read(&as_c).unwrap(), model_bytes);
    assert!(!m2.exists());
    no_temp_files(d);
}

/// Runs `bin args` with stdout a pipe whose reading end is closed before
/// the program writes.
fn closed_stdout(name: &str, args: &[&str]) -> Output {
    let mut child = Command::new(bin(name))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = Vec::new();
    child.stderr.take().unwrap().read_to_end(&mut err).unwrap();
    let status = child.wait().unwrap();
    Output {
        status,
        stdout: Vec::new(),
        stderr: err,
    }
}

fn with_stdout_full(name: &str, args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    Command::new(bin(name))
        .args(args)
        .stdout(full)
        .output()
        .unwrap()
}

fn with_stderr_full(name: &str, args: &[&str]) -> std::process::ExitStatus {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    Command::new(bin(name))
        .args(args)
        .stdout(Stdio::null())
        .stderr(full)
        .status()
        .unwrap()
}

#[test]
fn closed_pipes_end_quietly_and_full_devices_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (model, log) = model_and_log(d);
    let fit_out = d.join("fit.bin");
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("trainer", vec!["inspect", s(&model)]),
        ("trainer", vec!["inspect", "--json", s(&model)]),
        (
            "trainer",
            vec!["fit", "--transitions", s(&log), "--out", s(&fit_out)],
        ),
        (
            "trainer",
            vec![
                "learn",
                "--trials",
                "20",
                "--seed",
                "1",
                "--out",
                s(&fit_out),
                "--json",
            ],
        ),
        (
            "firmware-sim",
            vec!["replay", "--model", s(&model), "--episodes", "3"],
        ),
    ];
    for (name, args) in &cases {
        let o = closed_stdout(name, args);
        assert_eq!(o.status.signal(), Some(13), "{args:?}: {:?}", o.status);
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let o = with_stdout_full(name, args);
        let line = assert_clean_failure(&o, "No space left on device");
        assert!(line.contains("stdout"), "{line}");
        // A full stderr: the error cannot be shown, the status says it.
        let st = with_stderr_full(name, &[args.as_slice(), &["--no-such-flag"]].concat());
        assert_eq!(st.code(), Some(2), "{args:?}: {st:?}");
    }
    // Help to a full stdout is a failure, not status 0.
    let o = with_stdout_full("trainer", &["learn", "--help"]);
    assert_eq!(o.status.code(), Some(1), "{:?}", o.status);
    let st = with_stderr_full("trainer", &["inspect", "/nonexistent.bin"]);
    assert_eq!(st.code(), Some(1));
    let st = with_stderr_full("firmware-sim", &["replay", "--model", "/nonexistent.bin"]);
    assert_eq!(st.code(), Some(1));
    // A full output device: the error names the flag and the device.
    let o = run(
        "trainer",
        &["fit", "--transitions", s(&log), "--out", "/dev/full"],
    );
    let line = assert_clean_failure(&o, "/dev/full");
    assert!(line.contains("No space left on device"), "{line}");
}

#[test]
fn outputs_are_checked_before_work_and_a_failed_side_output_keeps_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let new = d.join("new.bin");
    for (flag, bad, needle) in [
        ("--out", "/nonexistent-svrl/m.bin", "does not exist"),
        ("--curve", "/nonexistent-svrl/c.csv", "does not exist"),
        ("--transitions", s(d), "is a directory"),
    ] {
        let mut args = vec!["learn", "--trials", "100000", "-q"];
        if flag != "--out" {
            args.extend(["--out", s(&new)]);
        }
        args.extend([flag, bad]);
        // 100 000 trials would run for hours: the refusal comes first.
        let line = assert_clean_failure(&run("trainer", &args), needle);
        assert!(line.contains(flag), "{line}");
        assert!(!new.exists());
    }
    // The curve cannot be written at the end (a full device): the model
    // is written all the same, and the error says which output failed.
    let o = run(
        "trainer",
        &[
            "learn",
            "--trials",
            "20",
            "--seed",
            "1",
            "--out",
            s(&new),
            "--curve",
            "/dev/full",
            "-q",
        ],
    );
    let line = assert_clean_failure(&o, "--curve");
    assert!(line.contains("the model was written"), "{line}");
    assert_eq!(&std::fs::read(&new).unwrap()[..4], b"SVRL");
    let o = run(
        "trainer",
        &[
            "experiment",
            "--runs",
            "1",
            "--trials",
            "2",
            "--out-dir",
            s(&new),
        ],
    );
    assert_clean_failure(&o, "--out-dir");
}

/// A log of `rows` rows with states spread over the arena, a goal row
/// every 50 (as a real robot's log would be, but larger).
fn big_log(path: &Path, rows: usize) {
    let mut next = svrl_tests_rng(7);
    let mut text = String::from("s_d1,s_th1,s_d2,s_th2,action,t_d1,t_th1,t_d2,t_th2,goal\n");
    for i in 0..rows {
        let mut v = || (next() % 10_000) as f64 / 10_000.0;
        let r = format!(
            "{:.4},{:.4},{:.4},{:.4},{},{:.4},{:.4},{:.4},{:.4},{}\n",
            0.1 + 1.8 * v(),
            -3.0 + 6.0 * v(),
            0.1 + 1.8 * v(),
            -3.0 + 6.0 * v(),
            i % 4,
            0.1 + 1.8 * v(),
            -3.0 + 6.0 * v(),
            0.1 + 1.8 * v(),
            -3.0 + 6.0 * v(),
            u8::from(i % 50 == 49)
        );
        text.push_str(&r);
    }
    std::fs::write(path, text).unwrap();
}

fn svrl_tests_rng(seed: u64) -> impl FnMut() -> u64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

#[test]
fn svm_q_learning_stops_at_the_memory_budget_and_keeps_the_old_model() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.bin");
    std::fs::write(&out, b"old model").unwrap();
    // 40 MiB holds the mode's regressions (about 36 MB for 1500 support
    // vectors) and a few thousand transitions: the data of the first
    // trials outgrow it, and learning stops with how many fit.
    let o = run(
        "trainer",
        &["--memory", "40MiB", "learn", "--out", s(&out), "--quiet"],
    );
    let line = assert_clean_failure(&o, "--memory");
    assert!(line.contains("svm-q values of"), "{line}");
    assert!(line.contains("transitions fit"), "{line}");
    assert_eq!(std::fs::read(&out).unwrap(), b"old model");
}

#[test]
fn inputs_that_pass_the_memory_budget_are_refused_before_they_are_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let log = d.join("big.csv");
    big_log(&log, 200_000);
    let out = d.join("m.bin");
    // 200 000 rows: refused under the default budget, before any O(n²)
    // work, with how many rows fit.
    let o = run(
        "trainer",
        &[
            "fit",
            "--method",
            "paper",
            "--transitions",
            s(&log),
            "--out",
            s(&out),
        ],
    );
    let line = assert_clean_failure(&o, "--memory");
    // (On a machine with less memory the read stops before the end of the
    // log, with the same budget named.)
    assert!(line.contains("rows"), "{line}");
    // Under an address-space limit the default budget shrinks with it: a
    // refusal, not an abort on a failed allocation.
    let small = d.join("small.csv");
    big_log(&small, 8_000);
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 2000000 && exec {} fit --method paper --transitions {} --out {}",
            bin("trainer").display(),
            s(&small),
            s(&out)
        ))
        .output()
        .unwrap();
    assert_clean_failure(&o, "--memory");
    // An explicit budget.
    let o = run(
        "trainer",
        &[
            "--memory",
            "64MiB",
            "fit",
            "--method",
            "paper",
            "--transitions",
            s(&small),
            "--out",
            s(&out),
        ],
    );
    assert_clean_failure(&o, "64.0 MiB");
    // Records preallocated from --trials.
    let o = run(
        "trainer",
        &["learn", "--trials", "4294967295", "--out", s(&out)],
    );
    assert_clean_failure(&o, "trials fit");
    // Learning grows its caches within the budget, or stops with the error.
    let o = run(
        "trainer",
        &[
            "learn",
            "--method",
            "paper",
            "--memory",
            "4MiB",
            "--trials",
            "60",
            "--seed",
            "1",
            "--out",
            s(&out),
            "-q",
        ],
    );
    assert_clean_failure(&o, "transitions fit");
    // An endless input as the log: refused after the longest log that
    // could fit has been read, not read into memory.
    let o = run(
        "trainer",
        &["fit", "--transitions", "/dev/zero", "--out", s(&out)],
    );
    assert_clean_failure(&o, "the most a log may have");
    // Model files: header first, never past the declared length.
    let t0 = Instant::now();
    assert_clean_failure(&run("trainer", &["inspect", "/dev/zero"]), "SVRL");
    assert_clean_failure(
        &run("firmware-sim", &["replay", "--model", "/dev/zero"]),
        "SVRL",
    );
    let sparse = d.join("huge.bin");
    let mut header = b"SVRL\x02\x00\x00\x00".to_vec();
    header.extend(0x7fff_fff0u32.to_le_bytes());
    header.extend([0; 4]);
    std::fs::write(&sparse, &header).unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&sparse)
        .unwrap()
        .set_len(0x8000_0000)
        .unwrap();
    for (name, args) in [
        ("trainer", vec!["--memory", "1GiB", "inspect", s(&sparse)]),
        (
            "trainer",
            vec!["--memory", "1GiB", "quantize", s(&sparse), "--out", s(&out)],
        ),
    ] {
        assert_clean_failure(&run(name, &args), "memory budget");
    }
    assert!(
        t0.elapsed() < Duration::from_secs(60),
        "a 2 GiB model must not be read"
    );
    assert!(!out.exists());
}

#[test]
fn thread_counts_are_bounded_and_zero_episodes_is_not_a_success_rate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = d.join("m.bin");
    let o = Command::new(bin("trainer"))
        .args(["learn", "--trials", "3", "--out", s(&m)])
        .env("RAYON_NUM_THREADS", "3000")
        .output()
        .unwrap();
    assert_clean_failure(&o, "RAYON_NUM_THREADS");
    let e = d.join("e");
    for (flag, value, needle) in [
        ("--threads", "10000", "--threads"),
        ("--threads", "0", "--threads"),
        ("--greedy-episodes", "0", "--greedy-episodes"),
    ] {
        let o = run(
            "trainer",
            &[
                "experiment",
                "--runs",
                "1",
                "--trials",
                "2",
                "--out-dir",
                s(&e),
                flag,
                value,
            ],
        );
        assert_clean_failure(&o, needle);
    }
}

#[test]
fn an_interrupted_trace_leaves_no_temp_file_and_the_previous_trace() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (model, _) = model_and_log(d);
    let trace = d.join("trace.csv");
    // The trace's temporary file exists for the whole replay, so each
    // signal arrives while it is being written.
    // SIGINT with no trace before (none after), SIGTERM and SIGHUP with
    // one (kept as it was).
    // (Linux's signal numbers.)
    for (signal, number, previous) in [
        ("INT", 2, None),
        ("TERM", 15, Some(&b"previous trace"[..])),
        ("HUP", 1, Some(&b"an older trace"[..])),
    ] {
        if let Some(p) = previous {
            std::fs::write(&trace, p).unwrap();
        }
        let mut child = Command::new(bin("firmware-sim"))
            .args([
                "replay",
                "--model",
                s(&model),
                "--episodes",
                "1000000",
                "--trace",
                s(&trace),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while !files_in(d).iter().any(|n| n.starts_with(".svrl-")) {
            assert!(
                t0.elapsed() < Duration::from_secs(300),
                "no temp file appeared"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let st = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(number), "{signal}: {status:?}");
        no_temp_files(d);
        assert_eq!(std::fs::read(&trace).ok().as_deref(), previous, "{signal}");
    }
}

#[test]
fn errors_are_printed_once_and_a_non_utf8_json_output_works() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = run("trainer", &["learn", "--trials", "3", "--out", s(d)]);
    let line = assert_clean_failure(&o, "is a directory");
    assert_eq!(line.matches("directory").count(), 1, "{line}");
    let o = run(
        "trainer",
        &[
            "fit",
            "--transitions",
            "/nonexistent.csv",
            "--out",
            s(&d.join("m.bin")),
        ],
    );
    let line = assert_clean_failure(&o, "No such file");
    assert_eq!(line.matches("No such file").count(), 1, "{line}");
    // A model path that is not UTF-8, with --json: written, and the JSON
    // is printed (the name with replacement characters).
    let name = std::ffi::OsStr::from_bytes(b"m\xff.bin");
    let out = d.join(name);
    let o = Command::new(bin("trainer"))
        .arg("learn")
        .args(["--trials", "20", "--seed", "1", "--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let v = json(&stdout_ok(&o));
    assert!(v["model"].as_str().unwrap().contains('\u{fffd}'));
    assert!(std::fs::metadata(&out).unwrap().size() > 16);
}

#[test]
fn parameters_outside_what_f32_and_f64_hold_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (_, log) = model_and_log(d);
    let out = d.join("m.bin");
    for (flag, value) in [
        ("--c", "1e39"),
        ("--c", "1e32"),
        ("--d-th", "1e39"),
        ("--sigma-value", "1e39"),
        ("--sigma-value", "1e-200"),
        ("--sigma-gen", "1e-20"),
        ("--sigma-gen", "1e25"),
        ("--svm-eps", "1e-300"),
    ] {
        for cmd in [
            vec!["learn", "--trials", "100000", "--out", s(&out), flag, value],
            vec![
                "fit",
                "--transitions",
                s(&log),
                "--out",
                s(&out),
                flag,
                value,
            ],
        ] {
            assert_clean_failure(&run("trainer", &cmd), flag);
        }
    }
    assert!(!out.exists());
    let data = d.join("d");
    std::fs::write(&data, "1 1:0.5\n-1 1:-0.5\n").unwrap();
    let model = d.join("d.model");
    assert_clean_failure(
        &run(
            "trainer",
            &["svm-train", "-e", "1e-300", s(&data), s(&model)],
        ),
        "1e-12",
    );
}

#[test]
fn no_answer_from_nothing_and_no_overflowing_decisions() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (_, log) = model_and_log(d);
    // A log without a goal row.
    let text = std::fs::read_to_string(&log).unwrap();
    let no_goal: String = text
        .lines()
        .filter(|l| !l.ends_with(",1"))
        .map(|l| format!("{l}\n"))
        .collect();
    let ng = d.join("no-goal.csv");
    std::fs::write(&ng, no_goal).unwrap();
    let out = d.join("m.bin");
    assert_clean_failure(
        &run(
            "trainer",
            &[
                "fit",
                "--method",
                "paper",
                "--transitions",
                s(&ng),
                "--out",
                s(&out),
            ],
        ),
        "no row reaches the goal",
    );
    assert!(!out.exists());
    // A LIBSVM model whose coefficients sum past f64.
    let data = d.join("d");
    std::fs::write(&data, "1 1:0.5\n-1 1:-0.5\n").unwrap();
    let model = d.join("d.model");
    stdout_ok(&run("trainer", &["svm-train", s(&data), s(&model)]));
    let text = std::fs::read_to_string(&model).unwrap();
    let (head, svs) = text.split_once("SV\n").unwrap();
    let huge: String = svs
        .lines()
        .map(|l| format!("1e308 {}\n", l.split_once(' ').unwrap().1))
        .collect();
    let bad = d.join("overflow.model");
    std::fs::write(&bad, format!("{head}SV\n{huge}")).unwrap();
    let pred = d.join("pred");
    assert_clean_failure(
        &run("trainer", &["svm-predict", s(&data), s(&bad), s(&pred)]),
        "overflow",
    );
    assert!(!pred.exists());
    // Fits stopped at the iteration cap are warned about on stderr.
    let xor = d.join("xor");
    std::fs::write(
        &xor,
        "1 1:0 2:0\n1 1:1 2:1\n-1 1:0 2:1\n-1 1:1 2:0\n1 1:0.1 2:0.1\n-1 1:0.9 2:0.1\n",
    )
    .unwrap();
    let o = run(
        "trainer",
        &[
            "svm-train",
            "--max-iter",
            "1",
            s(&xor),
            s(&d.join("xor.model")),
        ],
    );
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("iteration cap"), "{err}");
}

#[test]
fn a_byte_order_mark_is_accepted_by_every_csv_reader() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (model, log) = model_and_log(d);
    let bom = |name: &str, text: &[u8]| {
        let p = d.join(name);
        let mut b = b"\xef\xbb\xbf".to_vec();
        b.extend_from_slice(text);
        std::fs::write(&p, b).unwrap();
        p
    };
    let log_bom = bom("log.csv", &std::fs::read(&log).unwrap());
    let out = d.join("fit.bin");
    stdout_ok(&run(
        "trainer",
        &["fit", "--transitions", s(&log_bom), "--out", s(&out)],
    ));
    let obs = bom("obs.csv", b"d1,th1,d2,th2\n1.0,0.5,1.0,0.5\n");
    let csv = stdout_ok(&run(
        "firmware-sim",
        &["replay", "--model", s(&model), "--observations", s(&obs)],
    ));
    assert_eq!(csv.lines().count(), 2, "{csv}");
    let data = bom("d", b"1 1:0.5\n-1 1:-0.5\n");
    stdout_ok(&run(
        "trainer",
        &["svm-train", s(&data), s(&d.join("d.model"))],
    ));
}

#[test]
fn unwritable_and_directory_like_outputs_are_refused_before_work() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (_, log) = model_and_log(d);
    let o = run(
        "trainer",
        &[
            "learn",
            "--trials",
            "100000",
            "--out",
            &format!("{}/new/", s(d)),
        ],
    );
    assert_clean_failure(&o, "names a directory");
    // A directory this user cannot write to (as root, the check runs as
    // `nobody`, for whom the permissions hold).
    let ro = d.join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    std::fs::set_permissions(d, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::set_permissions(&log, std::fs::Permissions::from_mode(0o644)).unwrap();
    let trainer = bin("trainer");
    let cmd = format!(
        "{} fit --transitions {} --out {}/x.bin",
        trainer.display(),
        s(&log),
        s(&ro)
    );
    let root = String::from_utf8(Command::new("id").arg("-u").output().unwrap().stdout)
        .unwrap()
        .trim()
        == "0";
    let o = if root {
        Command::new("su")
            .args(["nobody", "-s", "/bin/sh", "-c", &cmd])
            .output()
            .unwrap()
    } else {
        Command::new("sh").args(["-c", &cmd]).output().unwrap()
    };
    if root && String::from_utf8_lossy(&o.stderr).contains("su:") {
        svrl_tests::skip("there is no user `nobody` to run the read-only directory case as");
        return;
    }
    let line = assert_clean_failure(&o, "Permission denied");
    assert!(line.contains("--out") && !line.contains(".svrl-"), "{line}");
}
