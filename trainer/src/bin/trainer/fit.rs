//! `trainer fit`: a model from a transition log, replaying the selected
//! mode's learning loop on it (the paper mode: one retraining per trial of
//! the log; `svm-q`: one step per trial and part), the model written
//! atomically.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Serialize;
use svrl_trainer::io::write_atomic;
use svrl_trainer::method::{self, LearnMethod, kernel_cache, transition_csv};
use svrl_trainer::quantize::Fidelity;
use svrl_trainer::svm_q;
use svrl_trainer::task::{N_ACTIONS, Transition};

use crate::flags::{MethodFlags, defaults, help, resolve};
use crate::outputs::Paths;
use crate::quantize::{QuantizeFormat, finish_model};
use crate::svm_q_flags::{MethodChoice, SvmQFlags};
use crate::terminal;

/// `trainer fit`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// Transition log (SPEC §5 CSV), e.g. from `trainer learn --transitions`
    /// or a real robot (mode `svm-q` also reads its `trial,part` columns;
    /// a log without them is split into trials at its goal rows).
    #[arg(long, value_name = "FILE")]
    pub transitions: PathBuf,
    /// Where to write the model (atomically).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write the model quantized (`i16`), and print its fidelity against the
    /// f32 model.
    #[arg(long, value_name = "FORMAT")]
    pub quantize: Option<QuantizeFormat>,
    /// TOML file with any of the parameters below (keys as the flag names
    /// with `_`, e.g. `sigma_value = 0.3`; the keys of a learning run's
    /// other parameters are accepted and not used); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[arg(long, allow_negative_numbers = true,
          help = help("Seed of the fidelity check of --quantize (a fitted model records its seed and trials as unknown)", defaults().seed))]
    pub seed: Option<u64>,
    /// The learning mode.
    #[command(flatten)]
    pub mode: MethodChoice,
    /// The paper mode's parameters.
    #[command(flatten)]
    pub method: MethodFlags,
    /// The `svm-q` mode's parameters.
    #[command(flatten)]
    pub svm_q: SvmQFlags,
}

/// What `trainer fit` did.
#[derive(Debug, Clone, Serialize)]
struct FitSummary {
    /// Rows in the log.
    rows: usize,
    /// Transitions kept by the collection rule.
    transitions: usize,
    /// Retrainings replayed (one per trial of the log that collected a
    /// transition).
    retrainings: usize,
    /// Support vectors per action.
    support_vectors_per_action: Vec<usize>,
    /// Model file size.
    model_bytes: usize,
    /// Where the model was written (a path that is not UTF-8 with
    /// replacement characters, so the JSON can always be written).
    model: String,
    /// With `--quantize`: the quantized model against the f32 one.
    fidelity: Option<Fidelity>,
    /// SVM fits that stopped at the iteration cap (0 when all converged).
    iteration_cap_hits: u64,
}

/// The log at `path`, read through a limit of 1 KiB (ten SPEC §5 rows)
/// per row of the largest log that fits in the memory budget, `rows`, so
/// that `/dev/zero` or an endless FIFO ends at once.
fn limited_log(
    path: &Path,
    rows: u64,
) -> anyhow::Result<std::io::BufReader<svrl_io::read::Limited<std::fs::File>>> {
    let limit = rows.saturating_mul(1024).max(1 << 20);
    let f = std::fs::File::open(path)
        .with_context(|| format!("--transitions: cannot read {}", path.display()))?;
    let what = format!("a log may have in the memory budget (about {rows} rows fit, --memory)");
    Ok(std::io::BufReader::new(svrl_io::read::Limited::new(
        f, limit, what,
    )))
}

/// The paper mode's log (the caches grow with the square of its rows: see
/// [`kernel_cache::max_log_rows`]).
fn read_log(path: &Path) -> anyhow::Result<Vec<Transition>> {
    let reader = limited_log(path, kernel_cache::max_log_rows())?;
    Ok(transition_csv::parse_csv(
        reader,
        &path.display().to_string(),
        N_ACTIONS,
    )?)
}

/// Bytes the `svm-q` mode holds per row of its log: two nodes, each with
/// a neighbour list of `neighbors` (index, weight) pairs per action, and
/// the row itself (an estimate; its regressions are bounded by
/// `max_support_vectors`, counted apart).
fn svm_q_bytes_per_row(p: &svrl_trainer::svm_q::QParams) -> u64 {
    2 * N_ACTIONS as u64 * (p.neighbors as u64).saturating_mul(16) + 256
}

/// The `svm-q` mode's log, checked against the budget.
fn read_svm_q_log(
    path: &Path,
    p: &svrl_trainer::svm_q::QParams,
) -> anyhow::Result<Vec<svm_q::log::LogRow>> {
    let per_row = svm_q_bytes_per_row(p);
    let sv = (p.max_support_vectors as u64 + 1).saturating_pow(2) * 16;
    let left = svrl_trainer::budget::get()
        .saturating_sub(svrl_trainer::budget::in_use())
        .saturating_sub(sv);
    let reader = limited_log(path, left / per_row)?;
    let rows = svm_q::log::parse_csv(reader, &path.display().to_string(), N_ACTIONS)?;
    let n = rows.len() as u64;
    svrl_trainer::budget::check(
        || format!("the svm-q values of a log of {n} rows"),
        n.saturating_mul(per_row).saturating_add(sv),
        |left| {
            Some(format!(
                "a log of at most about {} rows fits (raise --memory, or use a shorter log)",
                left.saturating_sub(sv) / per_row
            ))
        },
    )?;
    Ok(rows)
}

/// Runs `trainer fit`.
pub fn run(args: &FitArgs) -> anyhow::Result<()> {
    Paths::new()
        .input("--transitions", Some(&args.transitions))
        .input("--config", args.config.as_deref())
        .output("--out", Some(&args.out))
        .check()?;
    let params = resolve(args.config.as_deref(), |p| {
        if let Some(seed) = args.seed {
            p.seed = seed;
        }
        args.mode.apply(p);
        args.method.apply(p);
        args.svm_q.apply(p);
    })?;
    let (rows, model, transitions, retrainings, support_vectors) = match params.method {
        LearnMethod::Paper => {
            let rows = read_log(&args.transitions)?;
            if !rows.iter().any(|t| t.goal) {
                bail!(
                    "--transitions {}: no row reaches the goal (goal = 1), so the collection rule keeps nothing: no model written",
                    args.transitions.display()
                );
            }
            kernel_cache::check_log(&rows, N_ACTIONS)?;
            let (learner, retrainings) = method::fit(&params, &rows)?;
            let model = learner.model_bytes().map(<[u8]>::to_vec);
            let ts = learner.data().transitions().to_vec();
            (
                rows.len(),
                model,
                ts,
                retrainings,
                learner.support_vectors(),
            )
        }
        LearnMethod::SvmQ => {
            let rows = read_svm_q_log(&args.transitions, &params.svm_q)?;
            let (learner, retrainings) = svm_q::fit(&params, &rows)?;
            let model = learner.model_bytes().map(<[u8]>::to_vec);
            let ts = learner.data().transitions().to_vec();
            (
                rows.len(),
                model,
                ts,
                retrainings,
                learner.support_vectors(),
            )
        }
    };
    let Some(bytes) = model else {
        let what = match params.method {
            LearnMethod::Paper => "transition",
            LearnMethod::SvmQ => "goal transition",
        };
        bail!(
            "{} holds no {what}: no model written",
            args.transitions.display()
        );
    };
    let samples: Vec<_> = transitions.iter().map(|t| t.s).collect();
    let (bytes, fidelity) = finish_model(
        &bytes,
        args.quantize,
        &samples,
        params.seed,
        crate::quantize::RefitArg::Lsq,
    )?;
    write_atomic(&args.out, &bytes)?;
    let s = FitSummary {
        rows,
        transitions: transitions.len(),
        retrainings,
        support_vectors_per_action: support_vectors,
        model_bytes: bytes.len(),
        model: args.out.to_string_lossy().into_owned(),
        fidelity,
        iteration_cap_hits: terminal::iteration_cap_hits(),
    };
    if args.json {
        return terminal::print_json(&s);
    }
    outln!(
        "{} rows, {} transitions kept, {} retrainings, support vectors {:?}, model {} ({} bytes), {} fits stopped at the iteration cap",
        s.rows,
        s.transitions,
        s.retrainings,
        s.support_vectors_per_action,
        s.model,
        s.model_bytes,
        s.iteration_cap_hits
    );
    if let Some(f) = s.fidelity {
        outln!("{}", f.render());
    }
    Ok(())
}
