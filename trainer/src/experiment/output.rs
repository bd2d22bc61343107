//! The files of an experiment, written atomically into its output
//! directory:
//!
//! * `curve.csv`: per method and trial, mean, median, p25, p75 of the steps
//!   over runs, and the success rate over runs;
//! * `summary.json`: one object per method ([`MethodSummary`]);
//! * `runs.csv`: every trial record of every run (raw data);
//! * `deployed.csv`: the deployed evaluation (SPEC §6) of every run;
//! * `curve.svg`, `curve.png`: the mean curves with interquartile bands
//!   ([`plot::plot_curves`]);
//! * `models/<method>-seed<S>.bin`: the final model of each run that has
//!   one (`svm-seed1.bin`, …; for `trainer plot-policy`).
//!
//! [`replot`] redraws the figures from a `curve.csv` alone.

use std::path::{Path, PathBuf};

/// The files [`write_all`] writes, in its order (model files come after
/// them, one per run that has one).
pub const FILES: [&str; 6] = [
    "curve.csv",
    "runs.csv",
    "deployed.csv",
    "summary.json",
    "curve.svg",
    "curve.png",
];

use super::config::ExperimentConfig;
use super::error::ExperimentError;
use super::plot;
use super::stats::CurvePoint;
use super::summary::{MethodResult, MethodSummary};
use crate::io::{WriteError, write_atomic, write_atomic_with};

/// Creates `path` and its parents if missing.
pub fn create_dir(path: &Path) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(path).map_err(|source| ExperimentError::CreateDir {
        path: path.to_path_buf(),
        source,
    })
}

/// The header of `curve.csv`.
pub const CURVE_CSV_HEADER: &str = "method,trial,mean,median,p25,p75,success_rate";
/// The header of `runs.csv`.
pub const RUNS_CSV_HEADER: &str =
    "method,run,seed,trial,steps,success,transitions,support_vectors,stages,retrain_ms,return";

fn write_curve_csv(path: &Path, methods: &[MethodResult]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| {
        writeln!(w, "{CURVE_CSV_HEADER}")?;
        for m in methods {
            for c in &m.curve {
                writeln!(
                    w,
                    "{},{},{:.3},{:.3},{:.3},{:.3},{:.3}",
                    m.summary.method, c.trial, c.mean, c.median, c.p25, c.p75, c.success_rate
                )?;
            }
        }
        Ok(())
    })
}

/// The header of `deployed.csv`.
pub const DEPLOYED_CSV_HEADER: &str = "method,run,seed,eval_seed,rule,episodes,success_rate,mean_steps,mean_steps_success,worst_steps,optimal_mean_steps,optimality_gap,optimality_gap_success,beyond_twice_optimal_plus_10";

fn write_deployed_csv(path: &Path, methods: &[MethodResult]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| {
        writeln!(w, "{DEPLOYED_CSV_HEADER}")?;
        for m in methods {
            let d = &m.summary.deployed;
            for (run, r) in d.per_run.iter().enumerate() {
                let opt = r.optimality.as_ref();
                writeln!(
                    w,
                    "{},{run},{},{},{},{},{:.4},{:.2},{},{},{},{},{},{}",
                    m.summary.method,
                    r.seed,
                    r.eval_seed,
                    d.rule,
                    r.episodes,
                    r.success_rate,
                    r.mean_steps,
                    r.mean_steps_success
                        .map_or(String::new(), |v| format!("{v:.2}")),
                    r.worst_steps,
                    opt.map_or(String::new(), |o| format!("{:.2}", o.optimal_mean_steps)),
                    opt.map_or(String::new(), |o| format!("{:.4}", o.gap)),
                    opt.and_then(|o| o.gap_success)
                        .map_or(String::new(), |v| format!("{v:.4}")),
                    opt.map_or(String::new(), |o| o.beyond_twice_plus_10.to_string()),
                )?;
            }
        }
        Ok(())
    })
}

fn write_runs_csv(path: &Path, methods: &[MethodResult]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| {
        writeln!(w, "{RUNS_CSV_HEADER}")?;
        for m in methods {
            for r in &m.runs {
                for t in &r.records {
                    writeln!(
                        w,
                        "{},{},{},{},{},{},{},{},{},{:.3},{}",
                        m.summary.method,
                        r.run,
                        r.seed,
                        t.trial,
                        t.steps,
                        u8::from(t.success),
                        t.transitions,
                        t.support_vectors,
                        t.stages,
                        t.retrain_ms,
                        t.total_reward
                    )?;
                }
            }
        }
        Ok(())
    })
}

/// The subtitle of the curve figure.
fn subtitle(runs: u32, trials: u32, seed: u64, cap: u32) -> String {
    format!("{runs} runs × {trials} trials, seed {seed}, cap {cap} steps")
}

/// Draws curve.svg and curve.png into `out`.
fn write_figures(
    out: &Path,
    curves: &[(&str, &[CurvePoint])],
    subtitle: &str,
    paper: bool,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let series: Vec<plot::CurveSeries<'_>> = curves
        .iter()
        .map(|&(label, points)| plot::CurveSeries { label, points })
        .collect();
    let mut files = Vec::new();
    for name in ["curve.svg", "curve.png"] {
        let path = out.join(name);
        plot::plot_curves(&series, subtitle, paper, &path)?;
        files.push(path);
    }
    Ok(files)
}

/// Reads a `curve.csv` written by [`write_all`]: the curves per
/// method, in file order.
pub fn read_curve_csv(path: &Path) -> Result<Vec<(String, Vec<CurvePoint>)>, ExperimentError> {
    let limit = crate::budget::get() / 8;
    let text = svrl_io::read::read_to_string_limited(path, limit, "an eighth of the memory budget")
        .map_err(|source| ExperimentError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    let bad = |line: usize, message: String| ExperimentError::BadCurve {
        path: path.to_path_buf(),
        line,
        message,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == CURVE_CSV_HEADER => {}
        _ => return Err(bad(1, format!("the header must be `{CURVE_CSV_HEADER}`"))),
    }
    let mut curves: Vec<(String, Vec<CurvePoint>)> = Vec::new();
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 7 {
            return Err(bad(n, format!("expected 7 fields, found {}", f.len())));
        }
        let num = |k: usize| {
            f[k].trim()
                .parse::<f64>()
                .map_err(|e| bad(n, format!("field {}: {e}", k + 1)))
        };
        let trial = f[1]
            .trim()
            .parse::<u32>()
            .map_err(|e| bad(n, format!("trial: {e}")))?;
        let point = CurvePoint {
            trial,
            mean: num(2)?,
            median: num(3)?,
            p25: num(4)?,
            p75: num(5)?,
            success_rate: num(6)?,
        };
        match curves.last_mut() {
            Some((m, points)) if m == f[0] => points.push(point),
            _ => curves.push((f[0].to_string(), vec![point])),
        }
    }
    Ok(curves)
}

/// `--replot`: redraws the figures from `out/curve.csv` (the subtitle from
/// `out/summary.json` when it is there).
pub fn replot(out: &Path) -> Result<Vec<PathBuf>, ExperimentError> {
    let curves = read_curve_csv(&out.join("curve.csv"))?;
    let summary: Option<serde_json::Value> = svrl_io::read::read_limited(
        &out.join("summary.json"),
        crate::budget::get() / 8,
        "an eighth of the memory budget",
    )
    .ok()
    .and_then(|b| serde_json::from_slice(&b).ok());
    let first = summary.as_ref().and_then(|v| v.get(0));
    let field = |k: &str| {
        first
            .and_then(|o| o.get(k))
            .and_then(serde_json::Value::as_u64)
    };
    let sub = match (
        field("runs"),
        field("trials"),
        field("seed"),
        field("trial_cap"),
    ) {
        (Some(r), Some(t), Some(s), Some(c)) => subtitle(r as u32, t as u32, s, c as u32),
        _ => "redrawn from curve.csv".to_string(),
    };
    let refs: Vec<(&str, &[CurvePoint])> = curves
        .iter()
        .map(|(m, p)| (m.as_str(), p.as_slice()))
        .collect();
    // The paper's reference lines belong to the navigation task only.
    let paper = first
        .and_then(|o| o.get("paper_reference"))
        .is_none_or(|r| !r.is_null());
    write_figures(out, &refs, &sub, paper)
}

/// Writes every file of an experiment's `methods` into `out` (which must
/// exist); returns their paths, in the order of the module doc.
pub fn write_all(
    out: &Path,
    config: &ExperimentConfig,
    methods: &[MethodResult],
) -> Result<Vec<PathBuf>, ExperimentError> {
    let mut files = Vec::new();
    let curve_csv = out.join("curve.csv");
    write_curve_csv(&curve_csv, methods)?;
    files.push(curve_csv);
    let runs_csv = out.join("runs.csv");
    write_runs_csv(&runs_csv, methods)?;
    files.push(runs_csv);
    let deployed_csv = out.join("deployed.csv");
    write_deployed_csv(&deployed_csv, methods)?;
    files.push(deployed_csv);
    let summary_path = out.join("summary.json");
    let summaries: Vec<&MethodSummary> = methods.iter().map(|m| &m.summary).collect();
    let mut json = serde_json::to_vec_pretty(&summaries)?;
    json.push(b'\n');
    write_atomic(&summary_path, &json)?;
    files.push(summary_path);
    let curves: Vec<(&str, &[CurvePoint])> = methods
        .iter()
        .map(|m| (m.summary.method.name(), m.curve.as_slice()))
        .collect();
    let p = &config.params();
    let sub = subtitle(config.runs(), p.trials, p.seed, p.trial_cap);
    let paper = config.is_navigation();
    files.extend(write_figures(out, &curves, &sub, paper)?);
    let models: Vec<(String, &[u8])> = methods
        .iter()
        .flat_map(|m| {
            let name = m.summary.method.name();
            m.runs.iter().filter_map(move |r| {
                let bytes = r.model.as_deref()?;
                Some((format!("{name}-seed{}.bin", r.seed), bytes))
            })
        })
        .collect();
    if !models.is_empty() {
        let dir = out.join("models");
        create_dir(&dir)?;
        for (name, bytes) in models {
            let path = dir.join(name);
            write_atomic(&path, bytes)?;
            files.push(path);
        }
    }
    Ok(files)
}
