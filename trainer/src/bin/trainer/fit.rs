//! `trainer fit`: value estimation and generalization from a transition
//! log, replaying the learning loop's retrainings (one per trial of the
//! log), the model written atomically.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Serialize;
use svrl_trainer::io::write_atomic;
use svrl_trainer::method::{self, kernel_cache, transition_csv};
use svrl_trainer::quantize::Fidelity;
use svrl_trainer::task::{N_ACTIONS, Transition};

use crate::flags::{MethodFlags, defaults, help, resolve};
use crate::outputs::Paths;
use crate::quantize::{QuantizeFormat, finish_model};
use crate::terminal;

/// `trainer fit`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// Transition log (SPEC §5 CSV), e.g. from `trainer learn --transitions`
    /// or a real robot.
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
    /// The method's parameters.
    #[command(flatten)]
    pub method: MethodFlags,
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

/// Reads the log, refusing it as soon as it is longer than the largest log
/// whose caches fit in the memory budget could be (1 KiB per row, ten
/// times a SPEC §5 row), so that `/dev/zero` or an endless FIFO ends at
/// once.
fn read_log(path: &Path) -> anyhow::Result<Vec<Transition>> {
    let rows = kernel_cache::max_log_rows();
    let limit = rows.saturating_mul(1024).max(1 << 20);
    let f = std::fs::File::open(path)
        .with_context(|| format!("--transitions: cannot read {}", path.display()))?;
    let what = format!("a log may have in the memory budget (about {rows} rows fit, --memory)");
    let reader = std::io::BufReader::new(svrl_io::read::Limited::new(f, limit, what));
    Ok(transition_csv::parse_csv(
        reader,
        &path.display().to_string(),
        N_ACTIONS,
    )?)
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
        args.method.apply(p);
    })?;
    let rows = read_log(&args.transitions)?;
    if !rows.iter().any(|t| t.goal) {
        bail!(
            "--transitions {}: no row reaches the goal (goal = 1), so the collection rule keeps nothing: no model written",
            args.transitions.display()
        );
    }
    kernel_cache::check_log(&rows, N_ACTIONS)?;
    let (learner, retrainings) = method::fit(&params, &rows)?;
    let Some(bytes) = learner.model_bytes() else {
        bail!(
            "{} holds no transition: no model written",
            args.transitions.display()
        );
    };
    let samples: Vec<_> = learner.data().transitions().iter().map(|t| t.s).collect();
    let (bytes, fidelity) = finish_model(bytes, args.quantize, &samples, params.seed)?;
    write_atomic(&args.out, &bytes)?;
    let s = FitSummary {
        rows: rows.len(),
        transitions: learner.data().len(),
        retrainings,
        support_vectors_per_action: learner.support_vectors(),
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
