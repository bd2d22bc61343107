//! `trainer`: the command-line front end of svrl-trainer (learn a policy,
//! fit one from a log, inspect a model, LIBSVM-compatible SVM tools).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use svrl_trainer::commands::{self, FitArgs, InspectArgs, LearnArgs};
use svrl_trainer::experiment::{ExperimentArgs, run_experiment};
use svrl_trainer::plot::{PlotPolicyArgs, run_plot_policy};
use svrl_trainer::svm::bench::{BenchSmoArgs, bench_smo};
use svrl_trainer::svm::cli::{SvmPredictArgs, SvmTrainArgs, svm_predict, svm_train};

/// svrl trainer: learn a robot policy with SVM state generalization.
#[derive(Debug, Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Learn a policy on the navigation task and write the model.
    Learn(LearnArgs),
    /// Fit a model from a transition log (SPEC §5 CSV), replaying the
    /// learning loop's retrainings (one per trial of the log).
    Fit(FitArgs),
    /// Check a model file and show what is in it.
    Inspect(InspectArgs),
    /// Write a model as C source: the file as a byte array, or CMSIS-DSP SVMs.
    Export(svrl_trainer::export::ExportArgs),
    /// Reproduce the paper's learning-curve experiment (Fig. 5), with baselines.
    Experiment(ExperimentArgs),
    /// Draw where each action's g_k > 0 over the arena (the paper's Fig. 7).
    PlotPolicy(PlotPolicyArgs),
    /// Train a C-SVC (RBF) on a LIBSVM data file, like LIBSVM's svm-train.
    SvmTrain(SvmTrainArgs),
    /// Predict with a model from svm-train, like LIBSVM's svm-predict.
    SvmPredict(SvmPredictArgs),
    /// Time the SMO solver against LIBSVM's svm-train on the same files.
    BenchSmo(BenchSmoArgs),
}

fn print_json<T: serde::Serialize>(v: &T) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string(v)?);
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Learn(args) => {
            let s = commands::learn(&args)?;
            if args.json {
                print_json(&s)?;
            } else {
                println!("{}", s.render());
            }
        }
        Command::Fit(args) => {
            let s = commands::fit(&args)?;
            if args.json {
                print_json(&s)?;
            } else {
                println!(
                    "{} rows, {} transitions kept, {} retrainings, support vectors {:?}, model {} ({} bytes)",
                    s.rows,
                    s.transitions,
                    s.retrainings,
                    s.support_vectors_per_action,
                    s.model.display(),
                    s.model_bytes
                );
            }
        }
        Command::Inspect(args) => {
            let r = commands::inspect(&args)?;
            if args.json {
                print_json(&r)?;
            } else {
                println!("{}", r.render());
            }
        }
        Command::Export(args) => {
            for f in svrl_trainer::export::run(&args)? {
                println!("wrote {}", f.display());
            }
        }
        Command::Experiment(args) => {
            let out = run_experiment(&args)?;
            print!("{}", out.summary_table());
            for f in &out.files {
                println!("wrote {}", f.display());
            }
        }
        Command::PlotPolicy(args) => {
            run_plot_policy(&args)?;
            println!("wrote {}", args.out.display());
        }
        Command::SvmTrain(args) => svm_train(&args)?,
        Command::SvmPredict(args) => svm_predict(&args)?,
        Command::BenchSmo(args) => {
            bench_smo(&args)?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
