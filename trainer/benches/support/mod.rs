//! What the benches share: LIBSVM's `svm-train` as the baseline process,
//! and the load and time readings every bench prints next to its results.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// What one `svm-train` run reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LibsvmRun {
    /// Wall seconds of the process.
    pub secs: f64,
    /// The dual objective it prints (`obj = …`).
    pub objective: f64,
    /// Its support vectors (`nSV = …`).
    pub n_sv: usize,
}

/// One `svm-train -s 0 -t 2 -c 10 -g gamma -e 0.001 -h 1|0 data model`
/// run.
pub fn run_libsvm(
    bin: &Path,
    data: &Path,
    model: &Path,
    shrinking: bool,
    gamma: f64,
) -> Result<LibsvmRun, String> {
    let gamma = format!("{gamma:.17}");
    let t = Instant::now();
    let out = Command::new(bin)
        .args([
            "-s", "0", "-t", "2", "-c", "10", "-g", &gamma, "-e", "0.001",
        ])
        .args(["-h", if shrinking { "1" } else { "0" }])
        .arg(data)
        .arg(model)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", bin.display()))?;
    let secs = t.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(format!(
            "{} failed: {}",
            bin.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let after = |key: &str| {
        text.split(key)
            .nth(1)
            .and_then(|s| s.split(',').next())
            .map(str::trim)
            .map(str::to_owned)
    };
    let objective = after("obj = ")
        .and_then(|s| s.parse().ok())
        .ok_or("no `obj =` in svm-train's output")?;
    let n_sv = after("nSV = ")
        .and_then(|s| s.parse().ok())
        .ok_or("no `nSV =` in svm-train's output")?;
    Ok(LibsvmRun {
        secs,
        objective,
        n_sv,
    })
}

/// The best (smallest) of repeated timings: on a shared machine the
/// minimum is the least disturbed by other load (used for both sides
/// alike).
pub fn best(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The load average line of `/proc/loadavg` (empty elsewhere).
pub fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .trim()
        .to_owned()
}
