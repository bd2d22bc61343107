//! `trainer experiment` before the CLI wiring exists: the same arguments,
//! through the library's `run_experiment`.
//!
//! ```text
//! cargo run --release -p svrl-trainer --example experiment -- \
//!     --runs 10 --trials 200 --method svm --method random --out-dir results/
//! ```
use std::process::ExitCode;

use clap::Parser;
use svrl_trainer::experiment::{ExperimentArgs, run_experiment};

/// Runs the Fig. 5 experiment.
#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: ExperimentArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run_experiment(&cli.args) {
        Ok(out) => {
            print!("{}", out.summary_table());
            for f in &out.files {
                eprintln!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                eprintln!("  caused by: {s}");
                source = s.source();
            }
            ExitCode::FAILURE
        }
    }
}
