//! `trainer fit`: value estimation and generalization from a transition
//! log, replaying the learning loop's retrainings (one per trial of the
//! log), the model written atomically.

use std::path::PathBuf;

use anyhow::bail;
use serde::Serialize;
use svrl_trainer::io::write_atomic;
use svrl_trainer::method::{self, transition_csv};
use svrl_trainer::quantize::Fidelity;
use svrl_trainer::task::N_ACTIONS;

use crate::flags::{MethodFlags, defaults, help, resolve};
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
          help = help("Seed recorded in the model (that of the run that logged the transitions)", defaults().seed))]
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
    /// Where the model was written.
    model: PathBuf,
    /// With `--quantize`: the quantized model against the f32 one.
    fidelity: Option<Fidelity>,
}

/// Runs `trainer fit`.
pub fn run(args: &FitArgs) -> anyhow::Result<()> {
    let params = resolve(args.config.as_deref(), |p| {
        if let Some(seed) = args.seed {
            p.seed = seed;
        }
        args.method.apply(p);
    })?;
    let rows = transition_csv::read_csv(&args.transitions, N_ACTIONS)?;
    let (learner, retrainings) = method::fit(&params, &rows)?;
    let Some(bytes) = learner.model_bytes() else {
        bail!(
            "{} holds no transition: no model written",
            args.transitions.display()
        );
    };
    let samples: Vec<_> = learner.data().transitions().iter().map(|t| t.s).collect();
    let (bytes, fidelity) = finish_model(
        bytes,
        args.quantize,
        &samples,
        params.seed,
        crate::quantize::RefitArg::Lsq,
    )?;
    write_atomic(&args.out, &bytes)?;
    let s = FitSummary {
        rows: rows.len(),
        transitions: learner.data().len(),
        retrainings,
        support_vectors_per_action: learner.support_vectors(),
        model_bytes: bytes.len(),
        model: args.out.clone(),
        fidelity,
    };
    if args.json {
        return terminal::print_json(&s);
    }
    println!(
        "{} rows, {} transitions kept, {} retrainings, support vectors {:?}, model {} ({} bytes)",
        s.rows,
        s.transitions,
        s.retrainings,
        s.support_vectors_per_action,
        s.model.display(),
        s.model_bytes
    );
    if let Some(f) = s.fidelity {
        println!("{}", f.render());
    }
    Ok(())
}
