//! `trainer plot-policy` for a navigation model: the paper's Fig. 7,
//! four panels (one per action) of where `g_k > 0`, or where the action is
//! the greedy one, over the arena at one heading ([`policy_map`],
//! [`plot_policy`]).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use svrl_core::Model;
use svrl_core::world::{NavAction, NavConfig, NavWorld, Pose};

use super::plot::{
    FAMILY, PlotError, cell_runs, ensure_font, is_svg, read_model_file, render, write_png,
};
use crate::io::write_atomic;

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
