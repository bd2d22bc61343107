//! `trainer plot-policy`: the paper's Fig. 7 for a model file.

use std::path::PathBuf;

use svrl_trainer::experiment::plot::{PolicyPlot, plot_policy_file};

use crate::outputs::Paths;

/// `trainer plot-policy`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotPolicyArgs {
    /// The model file (as written by `trainer learn` or `trainer experiment`).
    #[arg(long)]
    pub model: PathBuf,
    /// Fixed heading of the robot: north, east, south, west, or radians
    /// (0 = east, counter-clockwise).
    #[arg(long, default_value = "north", value_parser = parse_heading, allow_hyphen_values = true)]
    pub heading: f32,
    /// Grid cells per side over the arena.
    #[arg(long, default_value_t = 200, value_parser = parse_resolution)]
    pub resolution: u32,
    /// Output file: PNG, or SVG if it ends with `.svg`.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `trainer plot-policy`.
pub fn run(args: &PlotPolicyArgs) -> anyhow::Result<()> {
    Paths::new()
        .input("--model", Some(&args.model))
        .output("--out", Some(&args.out))
        .check()?;
    plot_policy_file(&PolicyPlot {
        model: args.model.clone(),
        heading: args.heading,
        resolution: args.resolution as usize,
        out: args.out.clone(),
    })?;
    outln!("wrote {}", args.out.display());
    Ok(())
}

/// Parses a heading: `north`, `east`, `south`, `west` (π/2, 0, −π/2, π) or
/// a number of radians.
fn parse_heading(s: &str) -> Result<f32, String> {
    use core::f32::consts::{FRAC_PI_2, PI};
    match s.to_ascii_lowercase().as_str() {
        "north" | "n" => Ok(FRAC_PI_2),
        "east" | "e" => Ok(0.0),
        "south" | "s" => Ok(-FRAC_PI_2),
        "west" | "w" => Ok(PI),
        other => match other.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!(
                "`{s}` is not a heading: use north, east, south, west or radians"
            )),
        },
    }
}

fn parse_resolution(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if (2..=2000).contains(&n) => Ok(n),
        _ => Err(format!("`{s}` is not a resolution in 2..=2000")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_and_resolutions_parse() {
        assert_eq!(parse_heading("north"), Ok(core::f32::consts::FRAC_PI_2));
        assert_eq!(parse_heading("West"), Ok(core::f32::consts::PI));
        assert_eq!(parse_heading("-1.5"), Ok(-1.5));
        assert!(parse_heading("up").is_err());
        assert!(parse_heading("inf").is_err());
        assert!(parse_resolution("1").is_err());
        assert_eq!(parse_resolution("200"), Ok(200));
    }
}
