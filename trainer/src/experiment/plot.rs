//! Figures with plotters: the learning curves of `trainer experiment` (the
//! paper's Fig. 5, [`plot_curves`]) and the per-action state-space maps of
//! `trainer plot-policy` (the paper's Fig. 7, [`plot_policy`]).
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
use svrl_core::world::{NavAction, NavConfig, NavWorld, Pose};
use svrl_core::{Model, ModelError, ObservationError};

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

/// `trainer plot-policy`: which model file to draw, at which heading, on
/// how fine a grid, into which file.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyPlot {
    /// The model file (as written by `trainer learn` or `trainer experiment`).
    pub model: PathBuf,
    /// Fixed heading of the robot, radians (0 = east, counter-clockwise).
    pub heading: f32,
    /// Grid cells per side over the arena.
    pub resolution: usize,
    /// Output file: PNG, or SVG if it ends with `.svg`.
    pub out: PathBuf,
    /// What each panel shows; `None`: [`MapView::of_method`] of the model.
    pub view: Option<MapView>,
}

/// What a panel of the policy figure shades for its action `k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapView {
    /// Where `g_k > 0` (the paper's Fig. 7; the paper method's rule picks
    /// among these actions).
    Positive,
    /// Where `k` is the greedy action, the largest `g_k` (ties to the lower
    /// index, as svrl-core's greedy rule): the policy of a model whose
    /// values are not signed by a threshold, such as the `svm-q` mode's
    /// (`g_k = −` capped advantage, at most about 0 everywhere).
    Greedy,
}

impl MapView {
    /// The view that shows a model's policy: [`MapView::Greedy`] for the
    /// `svm-q` mode's models, [`MapView::Positive`] otherwise.
    pub fn of_method(method: &str) -> Self {
        if method == "svm-q" {
            Self::Greedy
        } else {
            Self::Positive
        }
    }
}

/// Where each action's `g_k` is positive over a grid of the arena at one
/// heading (the data of the paper's Fig. 7).
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyMap {
    /// Cells per side.
    pub resolution: usize,
    /// The heading, radians.
    pub heading: f32,
    /// What `positive` holds.
    pub view: MapView,
    /// `positive[k][j · resolution + i]`: `g_k > 0` (or, in
    /// [`MapView::Greedy`], `k` is the greedy action) at the centre of cell
    /// `(i, j)` (x from the left, y from the bottom); always false inside
    /// the obstacle.
    pub positive: Vec<Vec<bool>>,
    /// Cell centres inside the obstacle disk.
    pub obstacle: Vec<bool>,
    /// The arena `[lo, hi]` on both axes.
    pub arena: (f32, f32),
}

impl PolicyMap {
    /// Fraction of the cells outside the obstacle where `g_k > 0`.
    pub fn positive_fraction(&self, k: usize) -> f64 {
        let free = self.obstacle.iter().filter(|&&o| !o).count();
        let pos = self
            .positive
            .get(k)
            .map_or(0, |p| p.iter().filter(|&&b| b).count());
        if free == 0 {
            0.0
        } else {
            pos as f64 / free as f64
        }
    }

    fn cell_center(&self, i: usize) -> f32 {
        let (lo, hi) = self.arena;
        lo + (hi - lo) * (i as f32 + 0.5) / self.resolution as f32
    }
}

/// Evaluates every `g_k` of `model` at the centres of a `resolution²` grid
/// over the arena of `nav`, at the fixed `heading`, and marks the cells
/// `view` asks for.
pub fn policy_map(
    model: &Model<'_>,
    nav: NavConfig,
    heading: f32,
    resolution: usize,
    view: MapView,
) -> Result<PolicyMap, PlotError> {
    if model.dim() != NavWorld::OBS_DIM || model.n_actions() != NavWorld::N_ACTIONS {
        return Err(PlotError::ModelShape {
            dim: model.dim(),
            actions: model.n_actions(),
        });
    }
    let world = NavWorld::new(nav)?;
    let n = resolution.max(1);
    let mut map = PolicyMap {
        resolution: n,
        heading,
        view,
        positive: vec![vec![false; n * n]; model.n_actions()],
        obstacle: vec![false; n * n],
        arena: (nav.arena_min, nav.arena_max),
    };
    let [ox, oy] = nav.obstacle;
    let r2 = nav.obstacle_radius * nav.obstacle_radius;
    for j in 0..n {
        let y = map.cell_center(j);
        for i in 0..n {
            let x = map.cell_center(i);
            let c = j * n + i;
            if (x - ox) * (x - ox) + (y - oy) * (y - oy) <= r2 {
                map.obstacle[c] = true;
                continue;
            }
            let obs = world.observe_pose(Pose { x, y, heading });
            let values = model.decisions(&obs)?;
            let values = values.as_slice();
            match view {
                MapView::Positive => {
                    for (k, v) in values.iter().enumerate() {
                        map.positive[k][c] = *v > 0.0;
                    }
                }
                MapView::Greedy => {
                    // The first of the largest values, as svrl-core's greedy
                    // rule chooses.
                    let best =
                        values
                            .iter()
                            .enumerate()
                            .fold(None, |b: Option<(usize, f32)>, (k, &v)| match b {
                                Some((_, bv)) if bv >= v => b,
                                _ => Some((k, v)),
                            });
                    if let Some((k, _)) = best {
                        map.positive[k][c] = true;
                    }
                }
            }
        }
    }
    Ok(map)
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

/// `trainer plot-policy`: reads the model file of `job` and draws its
/// [`policy_map`] with [`plot_policy`].
pub fn plot_policy_file(job: &PolicyPlot) -> Result<(), PlotError> {
    let bytes = read_model_file(&job.model)?;
    let model = Model::from_bytes(&bytes)?;
    let view = job
        .view
        .unwrap_or_else(|| MapView::of_method(model.provenance().method()));
    let map = policy_map(
        &model,
        NavConfig::default(),
        job.heading,
        job.resolution,
        view,
    )?;
    let title = format!(
        "{} — {} SVs, trained {} trials",
        job.model
            .file_name()
            .map_or_else(|| "model".into(), |f| f.to_string_lossy()),
        model.total_support_vectors(),
        model
            .provenance()
            .trials()
            .map_or_else(|| "?".to_string(), |t| t.to_string())
    );
    plot_policy(&map, NavConfig::default(), &title, &job.out)
}

/// A human name of a heading (compass name for the four axes).
fn heading_name(h: f32) -> String {
    use core::f32::consts::{FRAC_PI_2, PI};
    let w = svrl_core::world::wrap_angle(h);
    let near = |a: f32| (w - a).abs() < 1e-4;
    if near(FRAC_PI_2) {
        "north (π/2)".into()
    } else if near(0.0) {
        "east (0)".into()
    } else if near(-FRAC_PI_2) {
        "south (−π/2)".into()
    } else if near(PI) || near(-PI) {
        "west (π)".into()
    } else {
        format!("{w:.3} rad")
    }
}

/// Draws the paper's Fig. 7 from `map`: four panels (advance, retreat,
/// left, right), gray where `g_k > 0`, with the goal and obstacle disks and
/// the heading. `.svg` or PNG by extension.
pub fn plot_policy(
    map: &PolicyMap,
    nav: NavConfig,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render!(path, (1000, 1070), |root: &DrawingArea<_, Shift>| {
        draw_policy(root, map, nav, title)
    })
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

fn disk(center: [f32; 2], r: f32) -> Vec<(f32, f32)> {
    (0..96)
        .map(|i| {
            let a = i as f32 * core::f32::consts::TAU / 96.0;
            (center[0] + r * a.cos(), center[1] + r * a.sin())
        })
        .collect()
}

fn draw_policy<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &PolicyMap,
    nav: NavConfig,
    title: &str,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(70);
    top.draw_text(
        &format!(
            "{} at heading {}",
            match map.view {
                MapView::Positive => "Where g_k(s) > 0 (gray)",
                MapView::Greedy => "Where a_k is the greedy action (gray)",
            },
            heading_name(map.heading)
        ),
        &(FAMILY, 24).into_font().color(&BLACK),
        (20, 10),
    )?;
    top.draw_text(
        title,
        &(FAMILY, 16).into_font().color(&RGBColor(80, 80, 80)),
        (20, 42),
    )?;
    let panels = body.split_evenly((2, 2));
    let letters = ["a", "b", "c", "d"];
    let (lo, hi) = map.arena;
    let n = map.resolution;
    let cell = (hi - lo) / n as f32;
    let shade = RGBColor(150, 150, 150);
    for (k, panel) in panels.iter().enumerate() {
        let Some(positive) = map.positive.get(k) else {
            break;
        };
        let action = NavAction::from_index(k).map_or("?", NavAction::name);
        let caption = format!(
            "({}) a{} {} — {:.0} % {}",
            letters.get(k).copied().unwrap_or("?"),
            k + 1,
            action,
            100.0 * map.positive_fraction(k),
            match map.view {
                MapView::Positive => "positive",
                MapView::Greedy => "greedy",
            }
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, (FAMILY, 18))
            .margin(10)
            .margin_right(22)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(lo..hi, lo..hi)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(5)
            .y_labels(5)
            .label_style((FAMILY, 13))
            .draw()?;
        chart.draw_series(cell_runs(positive, n, (lo, lo), (cell, cell), shade))?;
        let obstacle = disk(nav.obstacle, nav.obstacle_radius);
        chart.draw_series(std::iter::once(Polygon::new(
            obstacle.clone(),
            WHITE.filled(),
        )))?;
        let mut outline = obstacle;
        outline.push(outline[0]);
        chart.draw_series(std::iter::once(PathElement::new(
            outline,
            BLACK.stroke_width(2),
        )))?;
        let goal = disk(nav.goal, nav.goal_radius);
        chart.draw_series(std::iter::once(Polygon::new(
            goal.clone(),
            RGBColor(230, 60, 60).filled(),
        )))?;
        let mut outline = goal;
        outline.push(outline[0]);
        chart.draw_series(std::iter::once(PathElement::new(
            outline,
            BLACK.stroke_width(1),
        )))?;
        // Heading arrow in the lower-left corner.
        let (ax, ay) = (lo + 0.45, lo + 0.45);
        let (c, s) = (map.heading.cos(), map.heading.sin());
        let tip = (ax + 0.3 * c, ay + 0.3 * s);
        let wing = |a: f32| {
            (
                tip.0 - 0.1 * (map.heading + a).cos(),
                tip.1 - 0.1 * (map.heading + a).sin(),
            )
        };
        chart.draw_series(std::iter::once(PathElement::new(
            vec![
                (ax - 0.3 * c, ay - 0.3 * s),
                tip,
                wing(0.5),
                tip,
                wing(-0.5),
            ],
            RGBColor(20, 60, 200).stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            "heading",
            (lo + 0.1, lo + 0.95),
            (FAMILY, 12).into_font().color(&RGBColor(20, 60, 200)),
        )))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use svrl_core::model::{ActionSpec, ModelSpec};

    fn constant_model(biases: [f32; 4]) -> Vec<u8> {
        let actions = biases
            .iter()
            .map(|&bias| ActionSpec {
                gamma: 2.0,
                bias,
                support_vectors: vec![],
                coefs: vec![],
            })
            .collect();
        ModelSpec::new(4, actions).to_bytes().unwrap()
    }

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

    #[test]
    fn greedy_view_marks_the_first_largest_value_only() {
        // Values −0.5, 0.25, 0.25, −1: action 1 is the greedy one (the tie
        // with action 2 goes to the lower index) although two are positive.
        let bytes = constant_model([-0.5, 0.25, 0.25, -1.0]);
        let model = Model::from_bytes(&bytes).unwrap();
        let map = policy_map(&model, NavConfig::default(), 0.3, 40, MapView::Greedy).unwrap();
        let free = 1.0;
        assert_eq!(map.positive_fraction(1), free);
        for k in [0, 2, 3] {
            assert_eq!(map.positive_fraction(k), 0.0, "action {k}");
        }
        let positive =
            policy_map(&model, NavConfig::default(), 0.3, 40, MapView::Positive).unwrap();
        assert_eq!(positive.positive_fraction(2), free);
        assert_eq!(MapView::of_method("svm-q"), MapView::Greedy);
        assert_eq!(MapView::of_method("paper"), MapView::Positive);
    }

    #[test]
    fn policy_map_of_constant_decisions() {
        let bytes = constant_model([1.0, -1.0, 1.0, -1.0]);
        let model = Model::from_bytes(&bytes).unwrap();
        let map = policy_map(&model, NavConfig::default(), 0.3, 40, MapView::Positive).unwrap();
        let blocked = map.obstacle.iter().filter(|&&o| o).count();
        // The obstacle (r = 0.4) covers π·0.16/16 ≈ 3.1 % of the arena.
        assert!((40..60).contains(&blocked), "{blocked}");
        assert_eq!(map.positive_fraction(0), 1.0);
        assert_eq!(map.positive_fraction(1), 0.0);
        assert_eq!(map.positive_fraction(2), 1.0);
        for (p, o) in map.positive[0].iter().zip(&map.obstacle) {
            assert_eq!(*p, !o);
        }
    }

    #[test]
    fn policy_figure_is_written_in_both_formats() {
        let dir = tempfile::tempdir().unwrap();
        let bytes = constant_model([1.0, -1.0, 1.0, -1.0]);
        let model_path = dir.path().join("m.bin");
        std::fs::write(&model_path, &bytes).unwrap();
        for name in ["p.png", "p.svg"] {
            let job = PolicyPlot {
                view: None,
                model: model_path.clone(),
                heading: 0.0,
                resolution: 30,
                out: dir.path().join(name),
            };
            plot_policy_file(&job).unwrap();
            let out = std::fs::read(&job.out).unwrap();
            assert!(out.len() > 1000, "{name}: {} bytes", out.len());
        }
        let svg = std::fs::read_to_string(dir.path().join("p.svg")).unwrap();
        assert!(
            svg.contains("advance") && svg.contains("east"),
            "labels missing"
        );
        let png = std::fs::read(dir.path().join("p.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn wrong_model_shape_is_rejected() {
        let actions = vec![ActionSpec {
            gamma: 1.0,
            bias: 1.0,
            support_vectors: vec![],
            coefs: vec![],
        }];
        let bytes = ModelSpec::new(2, actions).to_bytes().unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let e = policy_map(&model, NavConfig::default(), 0.0, 10, MapView::Positive).unwrap_err();
        assert!(
            matches!(e, PlotError::ModelShape { dim: 2, actions: 1 }),
            "{e}"
        );
    }
}
