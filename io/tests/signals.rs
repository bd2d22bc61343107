//! SIGINT, SIGTERM and SIGHUP delivered while an output's temporary file
//! exists: the temporary file is removed, the existing file at the
//! destination is left as it was, and the process ends by that signal.
//!
//! The writer is this test binary itself, run again as a child with
//! `SVRL_IO_SIGNAL_CHILD` naming the destination: it installs the signal
//! thread, opens the output (the `.svrl-*.tmp` file now exists), writes
//! part of the new content, says `ready` on stdout and waits. The parent
//! reads that line, so the signal always arrives in the middle of the
//! write, never before or after it; no sleeping, no timing.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};

const CHILD: &str = "SVRL_IO_SIGNAL_CHILD";
const OLD: &[u8] = b"the previous model, which must survive";

fn temp_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("read the directory")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".svrl-") && n.ends_with(".tmp"))
        .collect()
}

/// The child: opens the output, writes half of it, and waits for a signal.
fn child(dest: &Path) -> ! {
    svrl_io::cleanup::install().expect("signal thread");
    let mut out = svrl_io::OutputFile::create(dest).expect("open the output");
    out.write_all(b"SVRL part of a new model").expect("write");
    out.flush().expect("flush into the temporary file");
    let mut stdout = std::io::stdout();
    writeln!(stdout, "ready").expect("stdout");
    stdout.flush().expect("stdout");
    loop {
        std::thread::park();
    }
}

fn interrupt_during_write(signal: libc::c_int, name: &str) {
    let dir = tempfile::tempdir().expect("temp dir");
    let dest = dir.path().join("model.bin");
    std::fs::write(&dest, OLD).expect("the previous file");
    let mut c = Command::new(std::env::current_exe().expect("this test binary"))
        .env(CHILD, &dest)
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn the writer");
    let mut line = String::new();
    BufReader::new(c.stdout.take().expect("piped"))
        .read_line(&mut line)
        .expect("read the child's stdout");
    assert_eq!(line, "ready\n", "{name}: the writer did not get ready");
    let temps = temp_files(dir.path());
    assert_eq!(temps.len(), 1, "{name}: the temporary file: {temps:?}");
    let pid = libc::pid_t::try_from(c.id()).expect("pid");
    // Safety: sends a signal to the child we spawned and have not reaped.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0, "{name}: kill");
    let status = c.wait().expect("wait for the writer");
    assert_eq!(
        status.signal(),
        Some(signal),
        "{name}: ended by {status:?}, not by the signal"
    );
    assert_eq!(temp_files(dir.path()), Vec::<String>::new(), "{name}");
    assert_eq!(
        std::fs::read(&dest).expect("the destination"),
        OLD,
        "{name}: the existing file changed"
    );
}

fn main() {
    if let Some(dest) = std::env::var_os(CHILD) {
        child(Path::new(&dest));
    }
    for (signal, name) in [
        (libc::SIGINT, "SIGINT"),
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGHUP, "SIGHUP"),
    ] {
        interrupt_during_write(signal, name);
        println!("test {name} during a write: the old file is intact, no temporary file ... ok");
    }
}
