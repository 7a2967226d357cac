//! Annotated heat maps (seed Figure 4.4), laid out in pixels: the figure
//! size follows from the measured label and annotation widths, so long
//! labels widen the cells (or turn vertical) instead of overlapping.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::PlotError;
use crate::colour_bar::{AXIS_TITLE_SIZE, BAR_W, ColourBar, Scale, TICK_SIZE};
use crate::data::{bounds, log_ticks, nice_ticks, tick_labeller};
use crate::render::{DrawResult, Figure, Target, ensure_font};
use crate::style::font;

/// How each cell's value is written on the cell.
#[derive(Debug, Clone, Copy)]
pub enum CellFormat {
    /// Scientific with this many decimals, like Rust's `{:.N e}`: `1.23e-3`.
    Sci(usize),
    /// Fixed point with this many decimals: `0.0123`.
    Fixed(usize),
    /// Any function, e.g. `|v| format!("{:.1} mm", v * 1e3)`.
    Custom(fn(f64) -> String),
}

impl CellFormat {
    /// The annotation for a finite value.
    pub fn format(&self, v: f64) -> String {
        match *self {
            CellFormat::Sci(d) => format!("{v:.d$e}"),
            CellFormat::Fixed(d) => format!("{v:.d$}"),
            CellFormat::Custom(f) => f(v),
        }
    }
}

/// Everything a heat map shows. `values[r][c]` is the cell of row `r`
/// (labelled `row_labels[r]`, top to bottom) and column `c`
/// (`col_labels[c]`, left to right); NaN or infinite = missing.
#[derive(Debug, Clone)]
pub struct Heatmap<'a> {
    pub title: &'a str,
    pub row_labels: &'a [String],
    pub col_labels: &'a [String],
    pub values: &'a [Vec<f64>],
    /// Name of the row variable, written vertically left of the row labels ("" = none).
    pub row_title: &'a str,
    /// Name of the column variable, written under the column labels ("" = none).
    pub col_title: &'a str,
    /// Label of the colour bar, e.g. "ISE [m^2]".
    pub colour_label: &'a str,
    /// Colour by the logarithm of the value; non-positive values are then
    /// drawn grey (still annotated with their value).
    pub log_colour: bool,
    /// How cells are annotated; a `Custom` format labels the colour bar too.
    pub format: CellFormat,
}

impl<'a> Heatmap<'a> {
    /// A heat map with no axis titles, colour bar label "value", linear
    /// colours and values written as `{:.2e}`; set the public fields to change.
    pub fn new(
        title: &'a str,
        row_labels: &'a [String],
        col_labels: &'a [String],
        values: &'a [Vec<f64>],
    ) -> Self {
        Heatmap {
            title,
            row_labels,
            col_labels,
            values,
            row_title: "",
            col_title: "",
            colour_label: "value",
            log_colour: false,
            format: CellFormat::Sci(2),
        }
    }
}

/// Viridis at 11 stops (matplotlib's table sampled at 0.0, 0.1, ..., 1.0):
/// perceptually uniform and readable in grey scale.
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 190, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];

/// Viridis colour for `t` in [0, 1] (clamped), linearly interpolated.
pub(crate) fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 10.0;
    let i = (x.floor() as usize).min(9);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Largest figure side: 12,000 px is a ~430 MB RGB buffer at the limit.
const MAX_SIDE: i32 = 12_000;
pub(crate) const MISSING: RGBColor = RGBColor(205, 205, 205);
const MARGIN: i32 = 30;
const TITLE_H: i32 = 70;
const CELL_H: i32 = 80;
const BAR_GAP: i32 = 40;
const ANN_SIZE: f64 = 21.0;
const LABEL_SIZE: f64 = 21.0;

pub(crate) struct HeatFigure {
    title: String,
    rows: Vec<String>,
    cols: Vec<String>,
    colour_label: String,
    row_title: String,
    col_title: String,
    /// Annotation and colour per cell, row-major.
    cells: Vec<Vec<(String, RGBColor)>>,
    /// Colour scale ends (log or linear value as given) and its ticks.
    scale: (f64, f64),
    log: bool,
    ticks: Vec<f64>,
    tick_text: Vec<String>,
    // Layout, pixels.
    size: (u32, u32),
    grid_x: i32,
    grid_y: i32,
    cell_w: i32,
    col_label_h: i32,
    cols_vertical: bool,
}

pub(crate) fn text_w(text: &str, size: f64) -> i32 {
    // Measured with the bundled font, so the layout matches the PNG.
    let fallback = (size * 0.6) as i32 * text.chars().count() as i32;
    (crate::render::FAMILY, size)
        .into_font()
        .box_size(text)
        .map_or(fallback, |(w, _)| w as i32)
}

impl HeatFigure {
    pub(crate) fn new(map: &Heatmap<'_>, figure: &Path) -> Result<Self, PlotError> {
        let invalid = |what: String| PlotError::Invalid {
            figure: figure.to_owned(),
            what,
        };
        let (nr, nc) = (map.values.len(), map.values.first().map_or(0, Vec::len));
        if nr == 0 || nc == 0 {
            return Err(PlotError::Empty {
                figure: figure.to_owned(),
                what: format!("heat map has {nr} rows, {nc} columns"),
            });
        }
        if let Some((r, row)) = map
            .values
            .iter()
            .enumerate()
            .find(|(_, row)| row.len() != nc)
        {
            return Err(invalid(format!(
                "heat map row {r} has {} values, row 0 has {nc}",
                row.len()
            )));
        }
        if map.row_labels.len() != nr {
            return Err(invalid(format!(
                "{} row labels for {nr} rows",
                map.row_labels.len()
            )));
        }
        if map.col_labels.len() != nc {
            return Err(invalid(format!(
                "{} column labels for {nc} columns",
                map.col_labels.len()
            )));
        }
        let log = map.log_colour;
        let colourable = |v: f64| v.is_finite() && (!log || v > 0.0);
        let all = map.values.iter().flatten().copied();
        if !all.clone().any(f64::is_finite) {
            return Err(PlotError::Empty {
                figure: figure.to_owned(),
                what: "no finite value in the heat map".to_owned(),
            });
        }
        let scale = bounds(all.filter(|v| colourable(*v))).ok_or_else(|| {
            invalid("log colour scale needs at least one positive value".to_owned())
        })?;
        let t_of = |v: f64| {
            let (lo, hi) = if log {
                (scale.0.ln(), scale.1.ln())
            } else {
                scale
            };
            let v = if log { v.ln() } else { v };
            if hi > lo { (v - lo) / (hi - lo) } else { 0.5 }
        };
        let cells = map
            .values
            .iter()
            .map(|row| {
                row.iter()
                    .map(|&v| {
                        let text = if v.is_finite() {
                            map.format.format(v)
                        } else {
                            "-".to_owned()
                        };
                        (
                            text,
                            if colourable(v) {
                                viridis(t_of(v))
                            } else {
                                MISSING
                            },
                        )
                    })
                    .collect()
            })
            .collect::<Vec<Vec<_>>>();
        let ticks = if log {
            log_ticks(scale.0, scale.1)
        } else {
            nice_ticks(scale.0, scale.1, 5)
        };

        // Needs the font for measuring.
        ensure_font()?;
        let max_w = |items: &mut dyn Iterator<Item = &str>, size| {
            items.map(|t| text_w(t, size)).max().unwrap_or(0)
        };
        let ann_w = max_w(&mut cells.iter().flatten().map(|c| c.0.as_str()), ANN_SIZE);
        let col_w = max_w(&mut map.col_labels.iter().map(String::as_str), LABEL_SIZE);
        let row_w = max_w(&mut map.row_labels.iter().map(String::as_str), LABEL_SIZE);
        let cell_w = (ann_w + 24).max(col_w + 16).clamp(110, 260);
        let cols_vertical = col_w + 16 > cell_w;
        let col_label_h = if cols_vertical { col_w + 20 } else { 44 };
        let row_title_w = if map.row_title.is_empty() { 0 } else { 44 };
        let col_title_h = if map.col_title.is_empty() { 0 } else { 44 };
        let tick_text = tick_texts(&ticks, map.format);
        let tick_w = tick_text
            .iter()
            .map(|t| text_w(t, TICK_SIZE))
            .max()
            .unwrap_or(0);

        let grid_x = MARGIN + row_title_w + row_w + 16;
        let grid_y = TITLE_H;
        let grid_w = cell_w * nc as i32;
        let grid_h = CELL_H * nr as i32;
        let bar_right = grid_x + grid_w + BAR_GAP + BAR_W + 10 + tick_w + 16 + 36;
        // A long title widens the figure, up to a point (beyond it, it is clipped).
        let width = (bar_right + MARGIN).max((text_w(map.title, 32.0) + 2 * MARGIN).min(2400));
        let height = grid_y + grid_h + col_label_h + col_title_h + MARGIN;
        // Room for the colour-bar label, which runs along the bar's height.
        let height = height.max(grid_y + text_w(map.colour_label, AXIS_TITLE_SIZE) + 2 * MARGIN);
        if width > MAX_SIDE || height > MAX_SIDE {
            return Err(invalid(format!(
                "a heat map of {nr} x {nc} cells would be {width} x {height} px, more than {MAX_SIDE} px a side"
            )));
        }
        Ok(HeatFigure {
            title: map.title.to_owned(),
            rows: map.row_labels.to_vec(),
            cols: map.col_labels.to_vec(),
            colour_label: map.colour_label.to_owned(),
            row_title: map.row_title.to_owned(),
            col_title: map.col_title.to_owned(),
            cells,
            scale,
            log,
            ticks,
            tick_text,
            size: (width as u32, height as u32),
            grid_x,
            grid_y,
            cell_w,
            col_label_h,
            cols_vertical,
        })
    }

    /// Vertical pixel of value `v` on the colour bar spanning `[top, bottom]`.
    fn colour_scale(&self) -> Scale {
        Scale {
            lo: self.scale.0,
            hi: self.scale.1,
            log: self.log,
        }
    }
}

impl Figure for HeatFigure {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _target: Target,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (w, h) = (self.size.0 as i32, self.size.1 as i32);
        let centre = Pos::new(HPos::Center, VPos::Center);
        root.draw(&Text::new(
            self.title.clone(),
            (w / 2, TITLE_H / 2),
            font(32.0).pos(centre),
        ))?;

        let (nr, nc) = (self.rows.len() as i32, self.cols.len() as i32);
        let (gx, gy, cw) = (self.grid_x, self.grid_y, self.cell_w);
        for (r, row) in self.cells.iter().enumerate() {
            for (c, (text, colour)) in row.iter().enumerate() {
                let (x0, y0) = (gx + c as i32 * cw, gy + r as i32 * CELL_H);
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + cw, y0 + CELL_H)],
                    colour.filled(),
                ))?;
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + cw, y0 + CELL_H)],
                    WHITE.stroke_width(2),
                ))?;
                let ink = if *colour == MISSING {
                    RGBColor(90, 90, 90)
                } else if luminance(*colour) > 0.45 {
                    BLACK
                } else {
                    WHITE
                };
                let style = font(ANN_SIZE).color(&ink).pos(centre);
                root.draw(&Text::new(
                    text.clone(),
                    (x0 + cw / 2, y0 + CELL_H / 2),
                    style,
                ))?;
            }
        }
        let grid_bottom = gy + nr * CELL_H;
        let right = Pos::new(HPos::Right, VPos::Center);
        for (r, label) in self.rows.iter().enumerate() {
            let y = gy + r as i32 * CELL_H + CELL_H / 2;
            root.draw(&Text::new(
                label.clone(),
                (gx - 12, y),
                font(LABEL_SIZE).pos(right),
            ))?;
        }
        for (c, label) in self.cols.iter().enumerate() {
            let x = gx + c as i32 * cw + cw / 2;
            if self.cols_vertical {
                // Reads bottom to top, its end just under the grid.
                let style = font(LABEL_SIZE)
                    .transform(FontTransform::Rotate270)
                    .pos(Pos::new(HPos::Right, VPos::Center));
                root.draw(&Text::new(label.clone(), (x, grid_bottom + 10), style))?;
            } else {
                let style = font(LABEL_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
                root.draw(&Text::new(label.clone(), (x, grid_bottom + 12), style))?;
            }
        }
        if !self.col_title.is_empty() {
            let y = grid_bottom + self.col_label_h + 20;
            root.draw(&Text::new(
                self.col_title.clone(),
                (gx + nc * cw / 2, y),
                font(AXIS_TITLE_SIZE).pos(centre),
            ))?;
        }
        if !self.row_title.is_empty() {
            let style = font(AXIS_TITLE_SIZE)
                .transform(FontTransform::Rotate270)
                .pos(centre);
            root.draw(&Text::new(
                self.row_title.clone(),
                (MARGIN + 16, gy + nr * CELL_H / 2),
                style,
            ))?;
        }

        // Colour bar: as tall as the grid (at least 200 px), ticks on its right.
        ColourBar {
            x: gx + nc * cw + BAR_GAP,
            top: gy,
            bottom: grid_bottom.max(gy + 200).min(h - MARGIN),
            steps: 120,
            scale: self.colour_scale(),
            ticks: &self.ticks,
            tick_text: &self.tick_text,
            label: &self.colour_label,
        }
        .draw(root)?;
        Ok(())
    }
}

/// Colour-bar tick labels: a custom cell format (units, scaling) applies to
/// the bar too, so bar and cells read alike; otherwise the compact labels.
fn tick_texts(ticks: &[f64], format: CellFormat) -> Vec<String> {
    match format {
        CellFormat::Custom(f) => ticks.iter().map(|t| f(*t)).collect(),
        _ => ticks.iter().map(|t| tick_labeller(ticks)(*t)).collect(),
    }
}

/// Relative luminance (Rec. 709 weights on sRGB, good enough to pick black
/// or white ink).
pub(crate) fn luminance(c: RGBColor) -> f64 {
    (0.2126 * f64::from(c.0) + 0.7152 * f64::from(c.1) + 0.0722 * f64::from(c.2)) / 255.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_hits_its_stops_and_interpolates() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(0.5), RGBColor(33, 145, 140));
        assert_eq!(viridis(0.05), RGBColor(70, 19, 101)); // halfway between the first two stops
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        // Brightness rises monotonically, which is what makes the scale readable.
        let l: Vec<f64> = (0..=20)
            .map(|k| luminance(viridis(f64::from(k) / 20.0)))
            .collect();
        assert!(l.windows(2).all(|w| w[1] > w[0]), "{l:?}");
    }

    #[test]
    fn cell_formats() {
        assert_eq!(CellFormat::Sci(2).format(0.0012345), "1.23e-3");
        assert_eq!(CellFormat::Fixed(3).format(0.0012345), "0.001");
        assert_eq!(
            CellFormat::Custom(|v| format!("{:.1} mm", v * 1e3)).format(0.0012345),
            "1.2 mm"
        );
    }
}
