//! `cargo bench -p svrl-trainer --bench smo`: the SMO solver against LIBSVM's
//! `svm-train` (see `svrl_trainer::svm::bench`). Arguments after `--` are
//! those of `trainer bench-smo`, e.g. `-- --sizes 500,2000 --reps 1`.

use clap::Parser;
use svrl_trainer::svm::bench::{BenchSmoArgs, bench_smo};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: BenchSmoArgs,
    /// Ignored: cargo passes `--bench` to bench binaries.
    #[arg(long, hide = true)]
    bench: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cli = Cli::parse();
    bench_smo(&cli.args)?;
    Ok(())
}
