//! Figures with plotters: what every figure shares (the embedded font,
//! [`PlotError`], SVG or PNG by the file name, the shading of grid cells,
//! the reading of a model file) and the learning curves of `trainer
//! experiment` (the paper's Fig. 5, [`plot_curves`]). The policy maps of
//! `trainer plot-policy` are drawn with these in `policy_map.rs`
//! (navigation, the paper's Fig. 7) and `state_map.rs` (the other worlds).
//!
//! The format follows the file name: `.svg` is drawn with plotters' SVG
//! backend, anything else is rendered to an RGB bitmap and encoded as PNG.
//! Text is set in DejaVu Sans, embedded in the binary
//! (`trainer/assets/DejaVuSans.ttf`, Bitstream Vera licence) and registered
//! with plotters' `ab_glyph` renderer, so no system font library is needed.
//! Every file is written atomically ([`crate::io`]).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use svrl_core::world::NavWorld;
use svrl_core::{ModelError, ObservationError};

use super::stats::CurvePoint;
use crate::io::{WriteError, write_atomic, write_atomic_with};

/// The embedded font (DejaVu Sans 2.37).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
/// The font family name the figures use.
pub(crate) const FAMILY: &str = "sans-serif";

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// plotters failed to draw.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The embedded font could not be loaded.
    #[error("the embedded font could not be loaded")]
    Font,
    /// The file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The model file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The model file is invalid.
    #[error("invalid model: {0}")]
    Model(#[from] ModelError),
    /// The model does not fit the navigation task.
    #[error(
        "the model has dimension {dim} and {actions} actions; the navigation task needs {} and {}",
        NavWorld::OBS_DIM,
        NavWorld::N_ACTIONS
    )]
    ModelShape {
        /// Its observation dimension.
        dim: usize,
        /// Its action count.
        actions: usize,
    },
    /// An observation could not be evaluated.
    #[error("observation rejected: {0}")]
    Observation(#[from] ObservationError),
    /// The world parameters are invalid.
    #[error("invalid world parameters: {0}")]
    World(#[from] svrl_core::world::ConfigError),
    /// Nothing to plot.
    #[error("nothing to plot: {0}")]
    Empty(&'static str),
    /// The slice of the observation space to map is not usable.
    #[error("{0}")]
    Slice(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Self::Draw(e.to_string())
    }
}

/// Registers the embedded font with plotters (once per process).
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok =
        *OK.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

pub(crate) fn is_svg(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

/// Encodes an RGB buffer as PNG into `path`, atomically.
pub(crate) fn write_png(path: &Path, rgb: &[u8], (w, h): (u32, u32)) -> Result<(), WriteError> {
    write_atomic_with(path, |out| {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // Figures are mostly flat colour: the best deflate level with
        // per-row filter choice makes them several times smaller.
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(rgb)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// Draws with `$draw(root)` on an SVG or PNG backend chosen by `$path`'s
/// extension and writes the file.
macro_rules! render {
    ($path:expr, $size:expr, $draw:expr) => {{
        let path: &Path = $path;
        let size: (u32, u32) = $size;
        ensure_font()?;
        if is_svg(path) {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                $draw(&root)?;
                root.present()?;
            }
            write_atomic(path, svg.as_bytes())?;
        } else {
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                $draw(&root)?;
                root.present()?;
            }
            write_png(path, &rgb, size)?;
        }
        Ok(())
    }};
}
pub(crate) use render;

/// One method's curve in [`plot_curves`].
#[derive(Debug, Clone, Copy)]
pub struct CurveSeries<'a> {
    /// Legend label (the method name).
    pub label: &'a str,
    /// Per-trial statistics.
    pub points: &'a [CurvePoint],
}

/// The colour of a method (fixed for the known ones, so figures compare).
fn series_color(label: &str, i: usize) -> RGBColor {
    match label {
        "svm-q" => RGBColor(214, 39, 40),
        "svm" => RGBColor(31, 119, 180),
        "qlearn-grid" => RGBColor(255, 127, 14),
        "tile-sarsa" => RGBColor(44, 160, 44),
        "random" => RGBColor(120, 120, 120),
        _ => {
            let c = Palette99::pick(i + 4).to_rgba();
            RGBColor(c.0, c.1, c.2)
        }
    }
}

/// Plots mean steps per trial with the interquartile band (p25–p75) of each
/// series on a log-scale y axis, with (if `paper`) the paper's reference
/// for the navigation task (about 50 steps, converged by trial 80) as dashed
/// lines. `.svg` or PNG by extension.
pub fn plot_curves(
    series: &[CurveSeries<'_>],
    subtitle: &str,
    paper: bool,
    path: &Path,
) -> Result<(), PlotError> {
    let trials = series.iter().map(|s| s.points.len()).max().unwrap_or(0);
    if trials == 0 {
        return Err(PlotError::Empty("no trials"));
    }
    render!(path, (1100, 700), |root: &DrawingArea<_, Shift>| {
        draw_curves(root, series, subtitle, trials, paper)
    })
}

fn draw_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &[CurveSeries<'_>],
    subtitle: &str,
    trials: usize,
    paper: bool,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    const PAPER_STEPS: f64 = 50.0;
    const PAPER_TRIAL: f64 = 80.0;
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(62);
    top.draw_text(
        "Steps to the goal per trial — mean over runs, band: 25th–75th percentile",
        &(FAMILY, 22).into_font().color(&BLACK),
        (70, 10),
    )?;
    top.draw_text(
        subtitle,
        &(FAMILY, 16).into_font().color(&RGBColor(80, 80, 80)),
        (70, 38),
    )?;

    let values = series
        .iter()
        .flat_map(|s| s.points.iter())
        .flat_map(|c| [c.mean, c.p25, c.p75]);
    let floor = if paper { PAPER_STEPS } else { f64::MAX };
    let (mut lo, mut hi) = (f64::INFINITY, if paper { PAPER_STEPS } else { 1.0 });
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let lo = 10f64.powf(lo.clamp(1.0, floor).log10().floor()) * 0.9;
    let hi = hi * 1.4;
    let x_max = trials as f64 + 0.5;

    let mut chart = ChartBuilder::on(&body)
        .margin(15)
        .margin_top(5)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(0.5f64..x_max, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("trial")
        .y_desc("steps (log scale)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()?;

    for (i, s) in series.iter().enumerate() {
        let color = series_color(s.label, i);
        let clamp = |v: f64| v.max(lo);
        let mut band: Vec<(f64, f64)> = s
            .points
            .iter()
            .map(|c| (f64::from(c.trial), clamp(c.p75)))
            .collect();
        band.extend(
            s.points
                .iter()
                .rev()
                .map(|c| (f64::from(c.trial), clamp(c.p25))),
        );
        chart.draw_series(std::iter::once(Polygon::new(
            band,
            color.mix(0.18).filled(),
        )))?;
        chart
            .draw_series(LineSeries::new(
                s.points.iter().map(|c| (f64::from(c.trial), clamp(c.mean))),
                color.stroke_width(2),
            ))?
            .label(format!("{} (mean, IQR band)", s.label))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
    }

    if paper {
        let reference = RGBColor(0, 0, 0);
        chart
            .draw_series(DashedLineSeries::new(
                [(0.5, PAPER_STEPS), (x_max, PAPER_STEPS)],
                9,
                6,
                reference.stroke_width(1),
            ))?
            .label("paper (Fig. 5): ≈ 50 steps, converged by trial 80")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], reference.stroke_width(1))
            });
        // Labels go where learning curves seldom are: just under the 50-step
        // line at the first trials (every method starts far above it), and at
        // the foot of the trial-80 line.
        let label_font = (FAMILY, 15).into_font().color(&reference);
        chart.draw_series(std::iter::once(Text::new(
            "paper: ≈ 50 steps",
            (0.5 + 0.01 * x_max, PAPER_STEPS / 1.06),
            label_font.clone(),
        )))?;
        if (trials as f64) >= PAPER_TRIAL {
            chart.draw_series(DashedLineSeries::new(
                [(PAPER_TRIAL, lo), (PAPER_TRIAL, hi)],
                9,
                6,
                reference.stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                "paper: converged by trial 80",
                (PAPER_TRIAL + 0.006 * x_max, lo * 1.9),
                label_font,
            )))?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(12)
        .label_font((FAMILY, 15))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .draw()?;
    Ok(())
}

/// The marked cells of an `n × n` grid (`marked[j · n + i]`, cell `(i, j)`
/// from `origin` in steps of `cell`) as filled rectangles, one per
/// horizontal run of marked cells, which keeps an SVG small.
pub(super) fn cell_runs(
    marked: &[bool],
    n: usize,
    origin: (f32, f32),
    cell: (f32, f32),
    colour: RGBColor,
) -> Vec<Rectangle<(f32, f32)>> {
    let (x0, y0) = origin;
    let (cw, ch) = cell;
    let mut rects = Vec::new();
    for j in 0..n {
        let ya = y0 + ch * j as f32;
        let mut i = 0;
        while i < n {
            if marked.get(j * n + i).copied().unwrap_or(false) {
                let start = i;
                while i < n && marked.get(j * n + i).copied().unwrap_or(false) {
                    i += 1;
                }
                rects.push(Rectangle::new(
                    [(x0 + cw * start as f32, ya), (x0 + cw * i as f32, ya + ch)],
                    colour.filled(),
                ));
            } else {
                i += 1;
            }
        }
    }
    rects
}

/// The bytes of the model file at `path`: its header first, never past the
/// declared length, within what is left of the memory budget.
pub fn read_model_file(path: &Path) -> Result<Vec<u8>, PlotError> {
    let limit = crate::budget::get().saturating_sub(crate::budget::in_use());
    svrl_io::read::read_model(
        path,
        limit,
        "a model file may have in the memory budget (--memory)",
    )
    .map_err(|e| PlotError::Read {
        path: path.to_path_buf(),
        source: match e {
            svrl_io::read::ReadError::Io { source, .. } => source,
            other => std::io::Error::other(other.to_string()),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_of_the_experiment_has_its_own_colour() {
        use crate::experiment::Method;
        let rgb = |c: RGBColor| (c.0, c.1, c.2);
        // Each method has its colour wherever it stands in a figure.
        for m in Method::ALL {
            for i in 1..Method::ALL.len() {
                assert_eq!(
                    rgb(series_color(m.name(), i)),
                    rgb(series_color(m.name(), 0)),
                    "{}",
                    m.name()
                );
            }
        }
        let colours: Vec<(u8, u8, u8)> = Method::ALL
            .iter()
            .map(|m| rgb(series_color(m.name(), 0)))
            .collect();
        // And they are apart by at least 80 in RGB distance (a fallback
        // colour once put svm-q in an orange 36 away from qlearn-grid's).
        let dist = |a: (u8, u8, u8), b: (u8, u8, u8)| {
            let d = |x: u8, y: u8| (f64::from(x) - f64::from(y)).powi(2);
            (d(a.0, b.0) + d(a.1, b.1) + d(a.2, b.2)).sqrt()
        };
        for (i, &a) in colours.iter().enumerate() {
            for &b in &colours[i + 1..] {
                assert!(dist(a, b) >= 80.0, "{a:?} and {b:?} in {colours:?}");
            }
        }
    }
}
