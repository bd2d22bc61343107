//! `host-replay --model PATH [--seed S] [--episodes E]`: runs the firmware's
//! replay protocol on the host with the same svrl-core code and prints the
//! same `policy=… action_hash=…` lines, one per policy, for the parity check
//! in `.ci/firmware.sh`. Defaults match the firmware's (seed 1, 20 episodes).

use std::process::ExitCode;

use svrl_core::Model;
use svrl_firmware_tools::{POLICIES, flag, host_replay, parse_flags, report_line};

fn run() -> Result<(), String> {
    let flags = parse_flags(std::env::args().skip(1), &["model", "seed", "episodes"])?;
    let path: String = flag(&flags, "model", String::new())?;
    if path.is_empty() {
        return Err("--model PATH is required".into());
    }
    let seed: u64 = flag(&flags, "seed", 1)?;
    let episodes: u32 = flag(&flags, "episodes", 20)?;
    let bytes = std::fs::read(&path).map_err(|e| format!("{path}: {e}"))?;
    let model = Model::from_bytes(&bytes).map_err(|e| format!("{path}: {e}"))?;
    for (name, policy) in POLICIES {
        let report = host_replay(&model, policy, seed, episodes)?;
        println!("{}", report_line(name, &report));
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("host-replay: {e}");
            ExitCode::FAILURE
        }
    }
}
