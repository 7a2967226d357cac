//! Line charts: one panel ([`crate::lines`]) or several stacked panels
//! sharing x ([`crate::line_panels`]).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::data::{Step, bounds, decade_range, finite_runs2, padded_linear};
use crate::render::{DrawResult, Figure, Target};
use crate::style::{Axis, GRID, PALETTE, font, linear_axis, log_axis, polyline};
use crate::{PlotError, Series};

/// One panel as the caller gave it.
pub(crate) struct PanelInput<'a> {
    pub(crate) y_label: &'a str,
    pub(crate) series: &'a [Series],
    pub(crate) log_y: bool,
}

struct Curve {
    name: String,
    runs: Vec<Vec<(f64, f64)>>,
    colour: RGBColor,
}

struct Panel {
    y_label: String,
    log_y: bool,
    curves: Vec<Curve>,
    y_range: (f64, f64),
}

pub(crate) struct LineFigure {
    title: String,
    x_label: String,
    panels: Vec<Panel>,
    x_range: (f64, f64),
}

/// Height of the strip under the bottom panel for x tick labels and name.
const X_LABEL_AREA: u32 = 64;
/// Draw a marker at each point when a curve has this few points.
const MARKERS_UP_TO: usize = 40;

impl LineFigure {
    pub(crate) fn new(
        inputs: &[PanelInput<'_>],
        title: &str,
        x_label: &str,
        figure: &Path,
    ) -> Result<Self, PlotError> {
        let empty = |what: String| PlotError::Empty {
            figure: figure.to_owned(),
            what,
        };
        if inputs.is_empty() {
            return Err(empty("no panels".to_owned()));
        }
        let mut panels = Vec::with_capacity(inputs.len());
        for input in inputs {
            if input.series.is_empty() {
                return Err(empty(format!("panel {:?} has no series", input.y_label)));
            }
            let log = input.log_y;
            let curves: Vec<Curve> = input
                .series
                .iter()
                .enumerate()
                .map(|(i, s)| Curve {
                    name: s.name.clone(),
                    runs: finite_runs2(&s.points, |_, y| !log || y > 0.0),
                    colour: PALETTE[i % PALETTE.len()],
                })
                .collect();
            let ys = bounds(
                curves
                    .iter()
                    .flat_map(|c| c.runs.iter().flatten().map(|p| p.1)),
            )
            .ok_or_else(|| {
                let kind = if log { "finite positive" } else { "finite" };
                empty(format!("panel {:?} has no {kind} point", input.y_label))
            })?;
            let y_range = if log {
                decade_range(ys)
            } else {
                padded_linear(ys, 0.05)
            };
            panels.push(Panel {
                y_label: input.y_label.to_owned(),
                log_y: log,
                curves,
                y_range,
            });
        }
        let xs = bounds(panels.iter().flat_map(|p| {
            p.curves
                .iter()
                .flat_map(|c| c.runs.iter().flatten().map(|q| q.0))
        }))
        .ok_or_else(|| empty("no finite point".to_owned()))?;
        Ok(LineFigure {
            title: title.to_owned(),
            x_label: x_label.to_owned(),
            panels,
            x_range: padded_linear(xs, 0.02),
        })
    }
}

impl Figure for LineFigure {
    fn size(&self) -> (u32, u32) {
        let n = self.panels.len() as u32;
        (
            1200,
            if n == 1 {
                700
            } else {
                100 + X_LABEL_AREA + 320 * n
            },
        )
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        // The ab_glyph renderer draws glyphs above their layout box; keep the title clear of the edge.
        let root = root.margin(12, 0, 0, 0).titled(&self.title, font(32.0))?;
        let (_, h) = root.dim_in_pixel();
        let n = self.panels.len();
        let each = (h.saturating_sub(X_LABEL_AREA)) / n as u32;
        let breaks: Vec<u32> = (1..n as u32).map(|i| i * each).collect();
        let areas = root.split_by_breakpoints::<u32, u32, _, _>([], breaks);
        let (x0, x1) = self.x_range;
        let x_step = Step::for_span(x1 - x0, 10);
        for (i, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            let bottom = i + 1 == n;
            let x_label = bottom.then_some(self.x_label.as_str());
            let x = linear_axis(x0, x1, x_step);
            let (y0, y1) = panel.y_range;
            let y = if panel.log_y {
                log_axis(y0, y1)
            } else {
                linear_axis(y0, y1, Step::for_span(y1 - y0, 8))
            };
            draw_panel(area, panel, x, y, x_label, target)?;
        }
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x: Axis,
    y: Axis,
    x_label: Option<&str>,
    target: Target,
) -> DrawResult<DB> {
    let (x_fmt, y_fmt) = (x.labeller(), y.labeller());
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(30)
        .x_label_area_size(if x_label.is_some() { X_LABEL_AREA } else { 0 })
        .y_label_area_size(100)
        .build_cartesian_2d(x, y)?;
    let (x_fmt, y_fmt) = (|v: &f64| x_fmt(*v), |v: &f64| y_fmt(*v));
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(panel.y_label.as_str())
        .label_style(font(18.0))
        .axis_desc_style(font(20.0))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(GRID.mix(0.35))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    if let Some(label) = x_label {
        mesh.x_desc(label);
    }
    mesh.draw()?;
    let max = target.max_points();
    for curve in &panel.curves {
        let colour = curve.colour;
        let total: usize = curve.runs.iter().map(Vec::len).sum();
        // Every run gets its share of the point budget; a long run is thinned evenly.
        let thin = |r: &Vec<(f64, f64)>| -> Vec<(f64, f64)> {
            let share = if total > max {
                (max * r.len()).div_ceil(total)
            } else {
                r.len()
            };
            crate::data::path_indices(r.len(), share)
                .into_iter()
                .map(|i| r[i])
                .collect()
        };
        let runs: Vec<Vec<(f64, f64)>> = curve.runs.iter().map(thin).collect();
        let name = if total == 0 {
            format!("{} (no data)", curve.name)
        } else {
            curve.name.clone()
        };
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 28, y)], colour.stroke_width(3))
        };
        // The legend entry comes from an empty series, so a curve without a
        // usable point still gets one; the curve itself is drawn by `polyline`.
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(name)
            .legend(legend);
        for run in &runs {
            polyline(chart.plotting_area(), run, colour, 3, target)?;
            if total <= MARKERS_UP_TO || run.len() == 1 {
                chart.draw_series(run.iter().map(|p| Circle::new(*p, 4, colour.filled())))?;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(12)
        .label_font(font(18.0))
        .background_style(WHITE.mix(0.85))
        .border_style(GRID.stroke_width(1))
        .draw()
}
