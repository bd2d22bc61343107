//! `trainer plot-policy` for a world other than navigation: where each
//! action's `g_k` is positive over a plane of the observation space.
//!
//! For a 2-D world (Mountain Car) the plane is the whole state space; for
//! more dimensions it is a slice through two chosen axes, the other
//! components held at fixed values. Axis ranges default to the ranges the
//! world declares ([`crate::task::TaskInfo::bounds`]); a model of a world
//! the trainer does not know must give them. One panel per action, gray
//! where `g_k > 0`, like the paper's Fig. 7.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use svrl_core::Model;

use super::plot::{FAMILY, PlotError, cell_runs, ensure_font, is_svg, render, write_png};
use crate::io::write_atomic;
use crate::task::WorldKind;
use crate::world::WorldSpec;

/// Which plane to map and how finely.
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// Observation component on the horizontal axis.
    pub x_axis: usize,
    /// Observation component on the vertical axis.
    pub y_axis: usize,
    /// Range of the horizontal axis (`None`: the world's).
    pub x_range: Option<(f32, f32)>,
    /// Range of the vertical axis (`None`: the world's).
    pub y_range: Option<(f32, f32)>,
    /// Values of all components (those of the two axes are ignored);
    /// `None`: the middle of each declared range.
    pub at: Option<Vec<f32>>,
    /// Grid cells per side.
    pub resolution: usize,
}

/// Where each `g_k` is positive on a [`Slice`].
#[derive(Debug, Clone, PartialEq)]
pub struct StateMap {
    /// The components on the two axes.
    pub axes: (usize, usize),
    /// Names of the two axes.
    pub axis_names: (String, String),
    /// Names of all components.
    pub names: Vec<String>,
    /// Their ranges.
    pub ranges: ((f32, f32), (f32, f32)),
    /// The observation the slice goes through (the axes' components vary).
    pub at: Vec<f32>,
    /// Action names.
    pub actions: Vec<String>,
    /// Grid cells per side.
    pub resolution: usize,
    /// `positive[k][j · resolution + i]`: `g_k > 0` at the centre of cell
    /// `(i, j)` (x from the left, y from the bottom).
    pub positive: Vec<Vec<bool>>,
}

impl StateMap {
    /// Fraction of the cells where `g_k > 0`.
    pub fn positive_fraction(&self, k: usize) -> f64 {
        let n = (self.resolution * self.resolution).max(1);
        self.positive
            .get(k)
            .map_or(0.0, |p| p.iter().filter(|&&b| b).count() as f64 / n as f64)
    }
}

fn bad(what: String) -> PlotError {
    PlotError::Slice(what)
}

/// Evaluates every `g_k` of `model` on `slice`.
pub fn state_map(model: &Model<'_>, slice: &Slice) -> Result<StateMap, PlotError> {
    let dim = model.dim();
    let task = WorldKind::from_name(model.world()).map(|w| match w {
        WorldKind::Navigation => WorldSpec::Navigation(svrl_core::NavConfig::default()),
        WorldKind::MountainCar => WorldSpec::MountainCar {
            trial_cap: svrl_core::MountainCar::DEFAULT_TRIAL_CAP,
        },
    });
    let task = task.map(|t| t.task()).transpose()?;
    let bounds = |i: usize| {
        task.as_ref()
            .and_then(|t| t.bounds.get(i).copied().flatten())
    };
    let name = |i: usize| {
        model
            .observation_names()
            .get(i)
            .map_or_else(|| format!("x{i}"), String::from)
    };
    for (flag, axis) in [("x", slice.x_axis), ("y", slice.y_axis)] {
        if axis >= dim {
            return Err(bad(format!(
                "{flag} axis {axis} is not a component of the model's {dim}-D observation"
            )));
        }
    }
    if slice.x_axis == slice.y_axis {
        return Err(bad("the two axes must be different components".into()));
    }
    let range = |axis: usize, given: Option<(f32, f32)>, flag: &str| {
        let r = given
            .or_else(|| bounds(axis).map(|b| (b.low, b.high)))
            .ok_or_else(|| {
                bad(format!(
                    "the world `{}` declares no range for `{}`: give --{flag}-range LO:HI",
                    model.world(),
                    name(axis)
                ))
            })?;
        if !(r.0.is_finite() && r.1.is_finite() && r.0 < r.1) {
            return Err(bad(format!(
                "--{flag}-range {}:{} is not a range",
                r.0, r.1
            )));
        }
        Ok(r)
    };
    let xr = range(slice.x_axis, slice.x_range, "x")?;
    let yr = range(slice.y_axis, slice.y_range, "y")?;
    let at = match &slice.at {
        Some(v) if v.len() != dim => {
            return Err(bad(format!(
                "--at has {} values, the model's observation {dim}",
                v.len()
            )));
        }
        Some(v) => v.clone(),
        None => (0..dim)
            .map(|i| bounds(i).map_or(0.0, |b| 0.5 * (b.low + b.high)))
            .collect(),
    };
    let n = slice.resolution.max(1);
    let centre = |(lo, hi): (f32, f32), i: usize| lo + (hi - lo) * (i as f32 + 0.5) / n as f32;
    let mut positive = vec![vec![false; n * n]; model.n_actions()];
    let mut obs = at.clone();
    for j in 0..n {
        obs[slice.y_axis] = centre(yr, j);
        for i in 0..n {
            obs[slice.x_axis] = centre(xr, i);
            let values = model.decisions(&obs)?;
            for (k, v) in values.as_slice().iter().enumerate() {
                positive[k][j * n + i] = *v > 0.0;
            }
        }
    }
    let actions = (0..model.n_actions())
        .map(|k| {
            model
                .action_names()
                .get(k)
                .map_or_else(|| format!("a{k}"), String::from)
        })
        .collect();
    Ok(StateMap {
        axes: (slice.x_axis, slice.y_axis),
        axis_names: (name(slice.x_axis), name(slice.y_axis)),
        names: (0..dim).map(name).collect(),
        ranges: (xr, yr),
        at,
        actions,
        resolution: n,
        positive,
    })
}

/// Draws `map`: one panel per action. `.svg` or PNG by extension.
pub fn plot_state_map(map: &StateMap, title: &str, path: &Path) -> Result<(), PlotError> {
    let cols = map.actions.len().clamp(1, 3) as u32;
    let rows = map.actions.len().div_ceil(3).max(1) as u32;
    render!(path, (420 * cols, 420 * rows + 80), |root: &DrawingArea<
        _,
        Shift,
    >| draw(
        root, map, title
    ))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &StateMap,
    title: &str,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(80);
    let fixed: Vec<String> = map
        .at
        .iter()
        .zip(&map.names)
        .enumerate()
        .filter(|(i, _)| *i != map.axes.0 && *i != map.axes.1)
        .map(|(_, (v, name))| format!("{name} = {v}"))
        .collect();
    let subtitle = if !fixed.is_empty() {
        format!("{title}; slice through {}", fixed.join(", "))
    } else {
        title.to_string()
    };
    top.draw_text(
        &format!(
            "Where g_k(s) > 0 (gray) over {} × {}",
            map.axis_names.0, map.axis_names.1
        ),
        &(FAMILY, 22).into_font().color(&BLACK),
        (20, 10),
    )?;
    top.draw_text(
        &subtitle,
        &(FAMILY, 14).into_font().color(&RGBColor(80, 80, 80)),
        (20, 44),
    )?;
    let cols = map.actions.len().clamp(1, 3);
    let rows = map.actions.len().div_ceil(3).max(1);
    let panels = body.split_evenly((rows, cols));
    let ((x0, x1), (y0, y1)) = map.ranges;
    let n = map.resolution;
    let (cw, ch) = ((x1 - x0) / n as f32, (y1 - y0) / n as f32);
    let shade = RGBColor(150, 150, 150);
    for (k, panel) in panels.iter().enumerate() {
        let (Some(positive), Some(action)) = (map.positive.get(k), map.actions.get(k)) else {
            break;
        };
        let caption = format!(
            "a{k} {action} — {:.0} % positive",
            100.0 * map.positive_fraction(k)
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, (FAMILY, 16))
            .margin(10)
            .margin_right(20)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(5)
            .y_labels(5)
            .x_desc(map.axis_names.0.as_str())
            .y_desc(map.axis_names.1.as_str())
            .label_style((FAMILY, 12))
            .draw()?;
        chart.draw_series(cell_runs(positive, n, (x0, y0), (cw, ch), shade))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use svrl_core::model::{ActionSpec, ModelSpec};

    fn mc_model() -> Vec<u8> {
        // g_0 > 0 where position < -0.5 (one support vector far left),
        // g_1 < 0 everywhere, g_2 > 0 everywhere.
        let actions = vec![
            ActionSpec {
                gamma: 20.0,
                bias: -0.5,
                support_vectors: vec![-1.2, 0.0],
                coefs: vec![2.0],
            },
            ActionSpec {
                gamma: 1.0,
                bias: -1.0,
                support_vectors: vec![],
                coefs: vec![],
            },
            ActionSpec {
                gamma: 1.0,
                bias: 1.0,
                support_vectors: vec![],
                coefs: vec![],
            },
        ];
        let mut spec = ModelSpec::new(2, actions);
        spec.world = svrl_core::mountain_car::MOUNTAIN_CAR.into();
        spec.observation_names = vec!["position".into(), "velocity".into()];
        spec.action_names = vec!["left".into(), "none".into(), "right".into()];
        spec.to_bytes().unwrap()
    }

    fn slice() -> Slice {
        Slice {
            x_axis: 0,
            y_axis: 1,
            x_range: None,
            y_range: None,
            at: None,
            resolution: 20,
        }
    }

    #[test]
    fn a_mountain_car_map_covers_the_declared_state_box() {
        let bytes = mc_model();
        let m = Model::from_bytes(&bytes).unwrap();
        let map = state_map(&m, &slice()).unwrap();
        assert_eq!(map.ranges, ((-1.2, 0.5), (-0.07, 0.07)));
        assert_eq!(map.axis_names, ("position".into(), "velocity".into()));
        assert_eq!(map.positive_fraction(1), 0.0);
        assert_eq!(map.positive_fraction(2), 1.0);
        let left = map.positive_fraction(0);
        assert!(left > 0.05 && left < 0.6, "{left}");
        // The leftmost column is positive, the rightmost is not.
        assert!(map.positive[0][0] && !map.positive[0][19]);
        let dir = tempfile::tempdir().unwrap();
        for f in ["m.png", "m.svg"] {
            let p = dir.path().join(f);
            plot_state_map(&map, "test", &p).unwrap();
            assert!(std::fs::metadata(&p).unwrap().len() > 1000);
        }
    }

    #[test]
    fn bad_slices_are_refused_with_the_reason() {
        let bytes = mc_model();
        let m = Model::from_bytes(&bytes).unwrap();
        for (s, want) in [
            (
                Slice {
                    x_axis: 2,
                    ..slice()
                },
                "x axis 2",
            ),
            (
                Slice {
                    y_axis: 0,
                    ..slice()
                },
                "different",
            ),
            (
                Slice {
                    at: Some(vec![0.0]),
                    ..slice()
                },
                "--at has 1",
            ),
            (
                Slice {
                    x_range: Some((1.0, 0.0)),
                    ..slice()
                },
                "not a range",
            ),
        ] {
            let e = state_map(&m, &s).unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
    }
}
