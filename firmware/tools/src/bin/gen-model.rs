//! `gen-model --svs N [--seed S] --out PATH`: writes a synthetic svrl model
//! with `N` support vectors in total (see
//! `svrl_firmware_tools::synthetic_model`), for the default firmware image
//! and the cost measurements. Prints the file size and SV count.

use std::process::ExitCode;

use svrl_firmware_tools::{flag, parse_flags, synthetic_model};

fn run() -> Result<(), String> {
    let flags = parse_flags(std::env::args().skip(1), &["svs", "seed", "out"])?;
    let svs: usize = flag(&flags, "svs", 64)?;
    let seed: u64 = flag(&flags, "seed", 7)?;
    let out: String = flag(&flags, "out", String::new())?;
    if out.is_empty() {
        return Err("--out PATH is required".into());
    }
    let bytes = synthetic_model(svs, seed)?;
    std::fs::write(&out, &bytes).map_err(|e| format!("{out}: {e}"))?;
    println!("wrote {out}: {} bytes, {svs} support vectors", bytes.len());
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gen-model: {e}");
            ExitCode::FAILURE
        }
    }
}
