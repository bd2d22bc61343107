//! `trainer plot-policy`: the paper's Fig. 7 for a navigation model file;
//! for a model of any other world, where each `g_k > 0` over the state plane
//! (2-D) or a slice through two chosen axes.

use std::path::PathBuf;

use anyhow::Context;
use svrl_core::Model;
use svrl_trainer::experiment::plot::read_model_file;
use svrl_trainer::experiment::policy_map::{MapView, PolicyPlot, plot_policy_file};
use svrl_trainer::experiment::state_map::{Slice, plot_state_map, state_map};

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
    /// Grid cells per side over the arena (or the plane).
    #[arg(long, default_value_t = 200, value_parser = parse_resolution)]
    pub resolution: u32,
    /// Output file: PNG, or SVG if it ends with `.svg`.
    #[arg(long)]
    pub out: PathBuf,
    /// Navigation models: what each action's panel shades: `positive`,
    /// where `g_k > 0` (the paper's Fig. 7), or `greedy`, where the action
    /// is the greedy one [default: greedy for an `svm-q` model, whose
    /// values are negative advantages, positive otherwise].
    #[arg(long, value_enum)]
    pub show: Option<ShowArg>,
    /// Worlds other than navigation: the observation components on the
    /// horizontal and vertical axes, `I,J` (from 0).
    #[arg(long, value_name = "I,J", default_value = "0,1", value_parser = parse_axes)]
    pub axes: (usize, usize),
    /// Worlds other than navigation: the value of every component (those
    /// of the axes are ignored), comma-separated [default: the middle of
    /// each range the world declares].
    #[arg(long, value_name = "V,V,…", value_parser = parse_values, allow_hyphen_values = true)]
    pub at: Option<Vec<f32>>,
    /// Range of the horizontal axis, `LO:HI` [default: the world's].
    #[arg(long, value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    pub x_range: Option<(f32, f32)>,
    /// Range of the vertical axis, `LO:HI` [default: the world's].
    #[arg(long, value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    pub y_range: Option<(f32, f32)>,
}

/// `--show`: what a panel of the navigation figure shades.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ShowArg {
    /// Where `g_k > 0`.
    Positive,
    /// Where the action is the greedy one.
    Greedy,
}

/// Runs `trainer plot-policy`.
pub fn run(args: &PlotPolicyArgs) -> anyhow::Result<()> {
    Paths::new()
        .input("--model", Some(&args.model))
        .output("--out", Some(&args.out))
        .check()?;
    let bytes = read_model_file(&args.model)?;
    let model = Model::from_bytes(&bytes)
        .with_context(|| format!("invalid model {}", args.model.display()))?;
    if model.world() != svrl_core::model::NAVIGATION {
        let slice = Slice {
            x_axis: args.axes.0,
            y_axis: args.axes.1,
            x_range: args.x_range,
            y_range: args.y_range,
            at: args.at.clone(),
            resolution: args.resolution as usize,
        };
        let map = state_map(&model, &slice)?;
        let title = format!(
            "{} — world {}, {} SVs, trained {} trials",
            args.model
                .file_name()
                .map_or_else(|| "model".into(), |f| f.to_string_lossy()),
            model.world(),
            model.total_support_vectors(),
            model
                .provenance()
                .trials()
                .map_or_else(|| "?".to_string(), |t| t.to_string())
        );
        plot_state_map(&map, &title, &args.out)?;
        outln!("wrote {}", args.out.display());
        return Ok(());
    }
    plot_policy_file(&PolicyPlot {
        model: args.model.clone(),
        heading: args.heading,
        resolution: args.resolution as usize,
        out: args.out.clone(),
        view: args.show.map(|s| match s {
            ShowArg::Positive => MapView::Positive,
            ShowArg::Greedy => MapView::Greedy,
        }),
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

fn parse_axes(s: &str) -> Result<(usize, usize), String> {
    let err = || format!("`{s}` is not two component indices `I,J`");
    let (a, b) = s.split_once(',').ok_or_else(err)?;
    Ok((
        a.trim().parse().map_err(|_| err())?,
        b.trim().parse().map_err(|_| err())?,
    ))
}

fn parse_values(s: &str) -> Result<Vec<f32>, String> {
    s.split(',')
        .map(|v| match v.trim().parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!("`{v}` is not a finite number")),
        })
        .collect()
}

fn parse_range(s: &str) -> Result<(f32, f32), String> {
    let err = || format!("`{s}` is not a range `LO:HI` of finite numbers with LO < HI");
    let (a, b) = s.split_once(':').ok_or_else(err)?;
    let (lo, hi): (f32, f32) = (
        a.trim().parse().map_err(|_| err())?,
        b.trim().parse().map_err(|_| err())?,
    );
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok((lo, hi))
    } else {
        Err(err())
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
        assert_eq!(parse_axes("0, 2"), Ok((0, 2)));
        assert!(parse_axes("0").is_err());
        assert_eq!(parse_values("1,-0.5"), Ok(vec![1.0, -0.5]));
        assert!(parse_values("1,nan").is_err());
        assert_eq!(parse_range("-1.2:0.5"), Ok((-1.2, 0.5)));
        assert!(parse_range("1:0").is_err());
        assert_eq!(parse_resolution("200"), Ok(200));
    }
}
