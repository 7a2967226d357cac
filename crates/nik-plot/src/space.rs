//! 3-D point figures: the workspace cloud (seed Figure 2.1) and target vs
//! achieved paths (seed Figures 4.1-4.3), as three projections and a 3-D view.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::data::{
    Step, bounds3, equal_aspect, equal_cube, finite_runs3, path_indices, scatter_indices,
};
use crate::render::{DrawResult, Figure, Target};
use crate::style::{
    self, ACHIEVED, ARM, Axis, CLOUD, GRID, JOINT, Mark, TARGET_LIGHT, font, linear_axis, polyline,
};
use crate::{PlotError, Vec3};

const AXIS_NAMES: [&str; 3] = ["x [m]", "y [m]", "z [m]"];
const AXIS_LETTERS: [&str; 3] = ["x", "y", "z"];

#[derive(Debug, Clone, Copy)]
enum Kind {
    /// Many small, semi-transparent dots.
    Cloud,
    /// A polyline (opaque colour); `dots` adds a small dot at every sample.
    Path {
        colour: RGBColor,
        width: u32,
        dots: bool,
    },
    /// The arm: a thick polyline with every joint marked.
    Arm,
}

#[derive(Debug, Clone)]
struct Layer {
    runs: Vec<Vec<Vec3>>,
    kind: Kind,
}

impl Layer {
    /// The points of this layer drawn for `target`, run by run: clouds are
    /// spread-sampled, paths evenly thinned, the arm kept whole.
    fn thinned(&self, target: Target) -> Vec<Vec<Vec3>> {
        let max = target.max_points();
        match self.kind {
            Kind::Arm => self.runs.clone(),
            Kind::Cloud => self
                .runs
                .iter()
                .map(|r| {
                    scatter_indices(r.len(), target.max_cloud_points())
                        .into_iter()
                        .map(|i| r[i])
                        .collect()
                })
                .collect(),
            Kind::Path { .. } => {
                let total: usize = self.runs.iter().map(Vec::len).sum();
                self.runs
                    .iter()
                    .map(|r| {
                        let share = if total > max {
                            (max * r.len()).div_ceil(total)
                        } else {
                            r.len()
                        };
                        path_indices(r.len(), share)
                            .into_iter()
                            .map(|i| r[i])
                            .collect()
                    })
                    .collect()
            }
        }
    }
}

/// A 2x2 figure: x-y, x-z, y-z projections and a 3-D view of the same layers.
pub(crate) struct SpaceFigure {
    title: String,
    layers: Vec<Layer>,
    legend: Vec<(String, Mark)>,
    start: Option<Vec3>,
    bounds: [(f64, f64); 3],
}

fn non_empty(points: &[Vec3], what: &str, figure: &Path) -> Result<Vec<Vec<Vec3>>, PlotError> {
    if points.is_empty() {
        return Err(PlotError::Empty {
            figure: figure.to_owned(),
            what: format!("{what} has no points"),
        });
    }
    let runs = finite_runs3(points);
    if runs.is_empty() {
        return Err(PlotError::Empty {
            figure: figure.to_owned(),
            what: format!("none of the {} {what} points is finite", points.len()),
        });
    }
    Ok(runs)
}

impl SpaceFigure {
    pub(crate) fn workspace(
        points: &[Vec3],
        arm: &[Vec3],
        title: &str,
        figure: &Path,
    ) -> Result<Self, PlotError> {
        let cloud = non_empty(points, "workspace", figure)?;
        // One run: a cloud has no order to break.
        let cloud: Vec<Vec3> = cloud.into_iter().flatten().collect();
        let n = cloud.len();
        let arm = finite_runs3(arm);
        let mut legend = vec![(format!("end-effector positions ({n})"), Mark::Dot(CLOUD))];
        let mut layers = vec![Layer {
            runs: vec![cloud],
            kind: Kind::Cloud,
        }];
        if !arm.is_empty() {
            legend.push(("arm at home pose".to_owned(), Mark::Arm));
            layers.push(Layer {
                runs: arm,
                kind: Kind::Arm,
            });
        }
        Self::new(title, layers, legend, None, figure)
    }

    pub(crate) fn tracking(
        target: &[Vec3],
        achieved: &[Vec3],
        title: &str,
        figure: &Path,
    ) -> Result<Self, PlotError> {
        let t = non_empty(target, "target path", figure)?;
        let a = non_empty(achieved, "achieved path", figure)?;
        let start = t[0][0];
        // Sample dots only where they show the discretisation rather than thicken the line.
        let dots = a.iter().map(Vec::len).sum::<usize>() <= 150;
        let layers = vec![
            Layer {
                runs: t,
                kind: Kind::Path {
                    colour: TARGET_LIGHT,
                    width: 6,
                    dots: false,
                },
            },
            Layer {
                runs: a,
                kind: Kind::Path {
                    colour: ACHIEVED,
                    width: 2,
                    dots,
                },
            },
        ];
        let legend = vec![
            ("target".to_owned(), Mark::Line(TARGET_LIGHT, 6)),
            ("achieved".to_owned(), Mark::Line(ACHIEVED, 2)),
            ("start".to_owned(), Mark::Dot(BLACK)),
        ];
        Self::new(title, layers, legend, Some(start), figure)
    }

    fn new(
        title: &str,
        layers: Vec<Layer>,
        legend: Vec<(String, Mark)>,
        start: Option<Vec3>,
        figure: &Path,
    ) -> Result<Self, PlotError> {
        let bounds =
            bounds3(layers.iter().flat_map(|l| l.runs.iter().flatten())).ok_or_else(|| {
                PlotError::Empty {
                    figure: figure.to_owned(),
                    what: "no finite point".to_owned(),
                }
            })?;
        Ok(SpaceFigure {
            title: title.to_owned(),
            layers,
            legend,
            start,
            bounds,
        })
    }

    fn panel_2d<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (a, b): (usize, usize),
        thinned: &[Vec<Vec<Vec3>>],
        target: Target,
    ) -> DrawResult<DB> {
        let area = area.titled(
            &format!("{}-{} projection", AXIS_LETTERS[a], AXIS_LETTERS[b]),
            font(24.0),
        )?;
        let unit = Step::for_span(1.0, 1);
        let probe = build_2d(
            &area,
            linear_axis(0.0, 1.0, unit),
            linear_axis(0.0, 1.0, unit),
        )?;
        let (pw, ph) = probe.plotting_area().dim_in_pixel();
        let ((x0, x1), (y0, y1)) = equal_aspect(self.bounds[a], self.bounds[b], pw, ph, 0.04);
        // One tick spacing for both axes, as befits equal scales.
        let step = Step::for_span((x1 - x0).max(y1 - y0), 7);
        let (xa, ya) = (linear_axis(x0, x1, step), linear_axis(y0, y1, step));
        let (xf, yf) = (xa.labeller(), ya.labeller());
        let (x_fmt, y_fmt) = (|v: &f64| xf(*v), |v: &f64| yf(*v));
        let mut chart = build_2d(&area, xa, ya)?;
        chart
            .configure_mesh()
            .x_desc(AXIS_NAMES[a])
            .y_desc(AXIS_NAMES[b])
            .label_style(font(18.0))
            .axis_desc_style(font(20.0))
            .bold_line_style(GRID.stroke_width(1))
            .light_line_style(GRID.mix(0.35))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .draw()?;
        let proj = |p: &Vec3| (p[a], p[b]);
        for (layer, runs) in self.layers.iter().zip(thinned) {
            match layer.kind {
                Kind::Cloud => {
                    let style = CLOUD.mix(cloud_alpha(target)).filled();
                    chart.draw_series(
                        runs.iter()
                            .flatten()
                            .map(|p| Circle::new(proj(p), 1, style)),
                    )?;
                }
                Kind::Path {
                    colour,
                    width,
                    dots,
                } => {
                    for run in runs {
                        let pts: Vec<(f64, f64)> = run.iter().map(proj).collect();
                        polyline(chart.plotting_area(), &pts, colour, width, target)?;
                        if dots || run.len() == 1 {
                            chart.draw_series(
                                run.iter().map(|p| Circle::new(proj(p), 2, colour.filled())),
                            )?;
                        }
                    }
                }
                Kind::Arm => {
                    for run in runs {
                        let pts: Vec<(f64, f64)> = run.iter().map(proj).collect();
                        polyline(chart.plotting_area(), &pts, ARM, 4, target)?;
                        chart.draw_series(
                            run.iter().map(|p| Circle::new(proj(p), 7, JOINT.filled())),
                        )?;
                        chart.draw_series(
                            run.iter()
                                .map(|p| Circle::new(proj(p), 7, ARM.stroke_width(2))),
                        )?;
                    }
                }
            }
        }
        if let Some(s) = self.start {
            chart.draw_series(std::iter::once(Circle::new(proj(&s), 7, BLACK.filled())))?;
        }
        Ok(())
    }

    fn panel_3d<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        thinned: &[Vec<Vec<Vec3>>],
        target: Target,
    ) -> DrawResult<DB> {
        let area = area.titled("3-D view", font(24.0))?;
        let c = equal_cube(self.bounds, 0.03);
        // plotters' 3-D (X, Y, Z) is right-handed with Y vertical; the cyclic
        // relabelling X = world y, Y = world z, Z = world x keeps the world
        // right-handed on screen with z drawn upwards (a plain swap of y and
        // z would show the arm mirrored).
        let m = |p: &Vec3| (p[1], p[2], p[0]);
        let step = Step::for_span(c[0].1 - c[0].0, 5);
        let axis = |i: usize| linear_axis(c[i].0, c[i].1, step);
        let mut chart =
            ChartBuilder::on(&area)
                .margin(10)
                .build_cartesian_3d(axis(1), axis(2), axis(0))?;
        chart.with_projection(|mut pb| {
            pb.yaw = 0.65;
            pb.pitch = 0.35;
            pb.scale = 0.8;
            pb.into_matrix()
        });
        // All three axes share one step and one span, hence one label style.
        let lab = axis(0).labeller();
        let fmt = |v: &f64| lab(*v);
        chart
            .configure_axes()
            .label_style(font(15.0))
            .light_grid_style(GRID.mix(0.4))
            .bold_grid_style(GRID)
            .x_formatter(&fmt)
            .y_formatter(&fmt)
            .z_formatter(&fmt)
            .draw()?;
        for (layer, runs) in self.layers.iter().zip(thinned) {
            match layer.kind {
                Kind::Cloud => {
                    let style = CLOUD.mix(cloud_alpha(target)).filled();
                    chart
                        .draw_series(runs.iter().flatten().map(|p| Circle::new(m(p), 1, style)))?;
                }
                Kind::Path {
                    colour,
                    width,
                    dots,
                } => {
                    for run in runs {
                        let pts: Vec<(f64, f64, f64)> = run.iter().map(m).collect();
                        polyline(chart.plotting_area(), &pts, colour, width, target)?;
                        if dots || run.len() == 1 {
                            chart.draw_series(
                                run.iter().map(|p| Circle::new(m(p), 2, colour.filled())),
                            )?;
                        }
                    }
                }
                Kind::Arm => {
                    for run in runs {
                        let pts: Vec<(f64, f64, f64)> = run.iter().map(m).collect();
                        polyline(chart.plotting_area(), &pts, ARM, 4, target)?;
                        chart.draw_series(
                            run.iter().map(|p| Circle::new(m(p), 7, JOINT.filled())),
                        )?;
                        chart.draw_series(
                            run.iter()
                                .map(|p| Circle::new(m(p), 7, ARM.stroke_width(2))),
                        )?;
                    }
                }
            }
        }
        if let Some(s) = self.start {
            chart.draw_series(std::iter::once(Circle::new(m(&s), 7, BLACK.filled())))?;
        }
        // Axis names beside the edges plotters puts the tick labels on at this
        // projection (front-bottom for y, right-bottom for x, front-left for z).
        let span = c[0].1 - c[0].0;
        let out = 0.22 * span;
        let mid = |i: usize| (c[i].0 + c[i].1) / 2.0;
        let st = font(20.0).pos(Pos::new(HPos::Center, VPos::Center));
        let at = |p: Vec3| m(&p);
        let area3 = chart.plotting_area();
        area3.draw(&Text::new(
            AXIS_NAMES[0],
            at([mid(0), c[1].1 + out, c[2].0]),
            st.clone(),
        ))?;
        area3.draw(&Text::new(
            AXIS_NAMES[1],
            at([c[0].1 + out, mid(1), c[2].0]),
            st.clone(),
        ))?;
        area3.draw(&Text::new(
            AXIS_NAMES[2],
            at([c[0].1, c[1].0 - out, mid(2)]),
            st,
        ))?;
        Ok(())
    }
}

fn cloud_alpha(target: Target) -> f64 {
    // Fewer, equally small dots in the SVG: a little more opaque.
    match target {
        Target::Png => 0.18,
        Target::Svg => 0.4,
    }
}

type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

fn build_2d<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: Axis,
    y: Axis,
) -> Result<Chart2d<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(area)
        .margin(10)
        .margin_right(30)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x, y)
}

impl Figure for SpaceFigure {
    fn size(&self) -> (u32, u32) {
        (1600, 1400)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        // The ab_glyph renderer draws glyphs above their layout box; keep the title clear of the edge.
        let root = root.margin(12, 0, 0, 0).titled(&self.title, font(34.0))?;
        let (legend, body) = root.split_vertically(44);
        style::legend_row(&legend, &self.legend)?;
        let thinned: Vec<Vec<Vec<Vec3>>> = self.layers.iter().map(|l| l.thinned(target)).collect();
        let panels = body.split_evenly((2, 2));
        self.panel_2d(&panels[0], (0, 1), &thinned, target)?;
        self.panel_2d(&panels[1], (0, 2), &thinned, target)?;
        self.panel_2d(&panels[2], (1, 2), &thinned, target)?;
        self.panel_3d(&panels[3], &thinned, target)
    }
}
