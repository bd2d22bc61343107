//! `gen-model --svs N [--seed S] --out PATH`: writes a synthetic svrl model
//! with `N` support vectors in total (see
//! `svrl_firmware_tools::synthetic_model`), for the cost measurements.
//! `gen-model --from OLD --out PATH [--layout per-action|shared-basis]`
//! instead rewrites model file `OLD` with the current writer, in its own
//! layout or the one asked for (same values, same decisions bit for bit).
//! Prints the file size and SV count.

use std::process::ExitCode;

use svrl_core::model::Layout;
use svrl_firmware_tools::{flag, parse_flags, synthetic_model};

fn run() -> Result<(), String> {
    let flags = parse_flags(
        std::env::args().skip(1),
        &["svs", "seed", "out", "from", "layout"],
    )?;
    let svs: usize = flag(&flags, "svs", 64)?;
    let seed: u64 = flag(&flags, "seed", 7)?;
    let out: String = flag(&flags, "out", String::new())?;
    if out.is_empty() {
        return Err("--out PATH is required".into());
    }
    let from: String = flag(&flags, "from", String::new())?;
    let layout = match flag(&flags, "layout", String::new())?.as_str() {
        "" => None,
        "per-action" => Some(Layout::PerAction),
        "shared-basis" => Some(Layout::SharedBasis),
        other => return Err(format!("--layout {other}: use per-action or shared-basis")),
    };
    let (bytes, svs) = if from.is_empty() {
        (synthetic_model(svs, seed)?, svs)
    } else {
        let old = std::fs::read(&from).map_err(|e| format!("{from}: {e}"))?;
        let new = svrl_firmware_tools::rewrite(&old, layout).map_err(|e| format!("{from}: {e}"))?;
        let n = svrl_core::Model::from_bytes(&new)
            .map_err(|e| e.to_string())?
            .total_support_vectors();
        (new, n)
    };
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
