//! `trainer`: the command-line front end of svrl-trainer.
use std::process::ExitCode;

fn main() -> ExitCode {
    ExitCode::SUCCESS
}
