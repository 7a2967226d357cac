//! Several annotated heat maps of the same rows and columns in one figure,
//! on one shared colour scale with one colour bar (seed Figure 4.4, one
//! panel per optimizer), so that panels are comparable at a glance. Cells
//! carry several lines of text and can be hatched (incomplete or failed)
//! or outlined (the best, a reference). Laid out in pixels: the figure
//! grows with the measured label and annotation widths, so long labels
//! widen the cells (or turn vertical) instead of overlapping.
//!
//! Layout and drawing stay in one file (about 600 lines): both read the
//! same measured sizes, which would otherwise cross a module boundary.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::PlotError;
use crate::colour_bar::{
    AXIS_TITLE_SIZE, BAR_W, ColourBar, MISSING, Scale, TICK_SIZE, luminance, viridis,
};
use crate::data::{bounds, log_ticks, nice_ticks};
use crate::render::{DrawResult, Figure, Target, ensure_font};
use crate::style::{font, text_w};

/// One cell of a panel: the value it is coloured by and the lines written
/// on it, top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatCell {
    /// NaN or infinite (or, on a log scale, not positive): drawn grey.
    pub value: f64,
    /// E.g. `["2.1e-6", "1.42 mm"]`, or `["missing"]`.
    pub lines: Vec<String>,
    /// Diagonal hatching over the cell: an incomplete or failed entry.
    pub hatched: bool,
}

impl HeatCell {
    /// A coloured, unhatched cell.
    pub fn new(value: f64, lines: Vec<String>) -> HeatCell {
        HeatCell {
            value,
            lines,
            hatched: false,
        }
    }

    /// A grey, hatched cell without a value (a missing or failed entry).
    pub fn marked(lines: Vec<String>) -> HeatCell {
        HeatCell {
            value: f64::NAN,
            lines,
            hatched: true,
        }
    }
}

/// One panel: its title (e.g. `optimizer: adam`) and `cells[row][col]`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatPanel {
    pub title: String,
    pub cells: Vec<Vec<HeatCell>>,
}

/// A thick coloured frame around one cell, explained in the legend under
/// the panels. Several frames on one cell nest.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    pub panel: usize,
    pub row: usize,
    pub col: usize,
    /// sRGB.
    pub colour: (u8, u8, u8),
    /// Legend text ("" = not in the legend).
    pub legend: String,
}

/// Everything [`crate::heat_panels`] draws. Every panel has
/// `row_labels.len()` rows of `col_labels.len()` cells.
#[derive(Debug, Clone)]
pub struct HeatPanels<'a> {
    pub title: &'a str,
    pub row_labels: &'a [String],
    pub col_labels: &'a [String],
    pub panels: &'a [HeatPanel],
    /// Written vertically left of each panel's row labels ("" = none).
    pub row_title: &'a str,
    /// Written under each panel's column labels ("" = none).
    pub col_title: &'a str,
    /// Label of the colour bar, e.g. "mean ISE [m²]".
    pub colour_label: &'a str,
    /// Colour by the logarithm of the value.
    pub log_colour: bool,
    /// Panels per row of the figure; 0 = about square (2 x 2 for four).
    pub columns: usize,
    pub outlines: &'a [Outline],
    /// Legend text for hatched cells, shown when a cell is hatched ("" = none).
    pub hatch_legend: &'a str,
}

impl<'a> HeatPanels<'a> {
    /// Panels with no axis titles, outlines or legend, colour bar label
    /// "value", linear colours, laid out about square.
    pub fn new(
        title: &'a str,
        row_labels: &'a [String],
        col_labels: &'a [String],
        panels: &'a [HeatPanel],
    ) -> Self {
        HeatPanels {
            title,
            row_labels,
            col_labels,
            panels,
            row_title: "",
            col_title: "",
            colour_label: "value",
            log_colour: false,
            columns: 0,
            outlines: &[],
            hatch_legend: "",
        }
    }
}

/// Largest figure side: 12,000 px is a ~430 MB RGB buffer at the limit.
const MAX_SIDE: i32 = 12_000;
const MARGIN: i32 = 30;
const TITLE_H: i32 = 70;
const PANEL_TITLE_H: i32 = 44;
const GAP_X: i32 = 50;
const GAP_Y: i32 = 36;
const LINE_H: i32 = 26;
const BAR_GAP: i32 = 44;
const LEGEND_H: i32 = 50;
const ANN_SIZE: f64 = 21.0;
const LABEL_SIZE: f64 = 21.0;
const PANEL_TITLE_SIZE: f64 = 25.0;
const HATCH_STEP: i32 = 14;

/// Colour-bar tick labels with two significant digits (`1.0e-6`), three
/// where two would repeat a label; plain decimals on a linear scale whose
/// ticks are all in [1e-3, 1e4).
pub(crate) fn bar_labels(ticks: &[f64], log: bool) -> Vec<String> {
    let plain = !log
        && ticks
            .iter()
            .all(|v| *v == 0.0 || (1e-3..1e4).contains(&v.abs()));
    if plain {
        return ticks.iter().map(|v| format!("{}", v + 0.0)).collect();
    }
    let with = |d: usize| -> Vec<String> { ticks.iter().map(|v| format!("{v:.d$e}")).collect() };
    let two = with(1);
    if two.windows(2).any(|w| w[0] == w[1]) {
        with(2)
    } else {
        two
    }
}

/// A drawn cell: its lines, fill and whether it is hatched.
type Drawn = (Vec<String>, RGBColor, bool);

pub(crate) struct PanelsFigure {
    title: String,
    rows: Vec<String>,
    cols: Vec<String>,
    row_title: String,
    col_title: String,
    colour_label: String,
    panel_titles: Vec<String>,
    /// Per panel, row-major: (lines, fill, hatched).
    cells: Vec<Vec<Vec<Drawn>>>,
    /// (panel, row, col, colour, nesting depth).
    outlines: Vec<(usize, usize, usize, RGBColor, i32)>,
    legend: Vec<(Option<RGBColor>, String)>,
    scale: (f64, f64),
    log: bool,
    ticks: Vec<f64>,
    tick_text: Vec<String>,
    size: (u32, u32),
    columns: usize,
    cell_w: i32,
    cell_h: i32,
    /// Left of a panel's block to its grid's left edge.
    grid_dx: i32,
    panel_w: i32,
    panel_h: i32,
    col_label_h: i32,
    cols_vertical: bool,
    bar_x: i32,
}

impl PanelsFigure {
    pub(crate) fn new(fig: &HeatPanels<'_>, figure: &Path) -> Result<Self, PlotError> {
        let invalid = |what: String| PlotError::Invalid {
            figure: figure.to_owned(),
            what,
        };
        let (nr, nc, np) = (fig.row_labels.len(), fig.col_labels.len(), fig.panels.len());
        if nr == 0 || nc == 0 || np == 0 {
            return Err(PlotError::Empty {
                figure: figure.to_owned(),
                what: format!("{np} panels of {nr} rows, {nc} columns"),
            });
        }
        for (p, panel) in fig.panels.iter().enumerate() {
            if panel.cells.len() != nr {
                return Err(invalid(format!(
                    "panel {p} has {} rows, there are {nr} row labels",
                    panel.cells.len()
                )));
            }
            if let Some((r, row)) = panel.cells.iter().enumerate().find(|(_, r)| r.len() != nc) {
                return Err(invalid(format!(
                    "panel {p} row {r} has {} cells, there are {nc} column labels",
                    row.len()
                )));
            }
        }
        if let Some(o) = fig
            .outlines
            .iter()
            .find(|o| o.panel >= np || o.row >= nr || o.col >= nc)
        {
            return Err(invalid(format!(
                "outline at panel {}, row {}, column {} is outside the panels",
                o.panel, o.row, o.col
            )));
        }
        let log = fig.log_colour;
        let colourable = |v: f64| v.is_finite() && (!log || v > 0.0);
        let all = || {
            fig.panels
                .iter()
                .flat_map(|p| p.cells.iter().flatten())
                .map(|c| c.value)
        };
        let (lo, hi) =
            bounds(all().filter(|v| colourable(*v))).ok_or_else(|| PlotError::Empty {
                figure: figure.to_owned(),
                what: if log {
                    "no finite positive value in any panel".to_owned()
                } else {
                    "no finite value in any panel".to_owned()
                },
            })?;
        // One value alone still needs a scale around it.
        let scale = match (lo < hi, log) {
            (true, _) => (lo, hi),
            (false, true) => (lo / 2.0, hi * 2.0),
            (false, false) if lo == 0.0 => (-1.0, 1.0),
            (false, false) => (lo - lo.abs() / 2.0, hi + hi.abs() / 2.0),
        };
        let t_of = |v: f64| {
            let f = |x: f64| if log { x.ln() } else { x };
            let (a, b) = (f(scale.0), f(scale.1));
            if b > a { (f(v) - a) / (b - a) } else { 0.5 }
        };
        let cells: Vec<Vec<Vec<Drawn>>> = fig
            .panels
            .iter()
            .map(|p| {
                p.cells
                    .iter()
                    .map(|row| {
                        row.iter()
                            .map(|c| {
                                let fill = if colourable(c.value) {
                                    viridis(t_of(c.value))
                                } else {
                                    MISSING
                                };
                                (c.lines.clone(), fill, c.hatched)
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let ticks = if log {
            log_ticks(scale.0, scale.1)
        } else {
            nice_ticks(scale.0, scale.1, 5)
        };
        let tick_text = bar_labels(&ticks, log);

        let mut outlines = Vec::new();
        let mut legend: Vec<(Option<RGBColor>, String)> = Vec::new();
        for o in fig.outlines {
            let colour = RGBColor(o.colour.0, o.colour.1, o.colour.2);
            let depth = outlines
                .iter()
                .filter(|(p, r, c, _, _)| (*p, *r, *c) == (o.panel, o.row, o.col))
                .count() as i32;
            outlines.push((o.panel, o.row, o.col, colour, depth));
            if !o.legend.is_empty() && !legend.iter().any(|(_, t)| *t == o.legend) {
                legend.push((Some(colour), o.legend.clone()));
            }
        }
        let any_hatched = cells.iter().flatten().flatten().any(|c| c.2);
        if any_hatched && !fig.hatch_legend.is_empty() {
            legend.push((None, fig.hatch_legend.to_owned()));
        }

        ensure_font()?;
        let widest = |items: &mut dyn Iterator<Item = &str>, size| {
            items.map(|t| text_w(t, size)).max().unwrap_or(0)
        };
        let ann_w = widest(
            &mut cells
                .iter()
                .flatten()
                .flatten()
                .flat_map(|c| c.0.iter().map(String::as_str)),
            ANN_SIZE,
        );
        let n_lines = cells
            .iter()
            .flatten()
            .flatten()
            .map(|c| c.0.len())
            .max()
            .unwrap_or(1)
            .max(1) as i32;
        let col_w = widest(&mut fig.col_labels.iter().map(String::as_str), LABEL_SIZE);
        let row_w = widest(&mut fig.row_labels.iter().map(String::as_str), LABEL_SIZE);
        let cell_w = (ann_w + 24).max(col_w + 16).clamp(110, 260);
        let cell_h = (n_lines * LINE_H + 30).max(80);
        let cols_vertical = col_w + 16 > cell_w;
        let col_label_h = if cols_vertical { col_w + 20 } else { 40 };
        let row_title_w = if fig.row_title.is_empty() { 0 } else { 40 };
        let col_title_h = if fig.col_title.is_empty() { 0 } else { 40 };
        let grid_dx = row_title_w + row_w + 16;
        let title_w = widest(
            &mut fig.panels.iter().map(|p| p.title.as_str()),
            PANEL_TITLE_SIZE,
        );
        let panel_w = (grid_dx + cell_w * nc as i32).max(title_w + 20);
        let panel_h = PANEL_TITLE_H + cell_h * nr as i32 + col_label_h + col_title_h;
        let columns = if fig.columns == 0 {
            (np as f64).sqrt().ceil() as usize
        } else {
            fig.columns.min(np)
        };
        let prows = np.div_ceil(columns) as i32;
        let blocks_w = columns as i32 * panel_w + (columns as i32 - 1) * GAP_X;
        let blocks_h = prows * panel_h + (prows - 1) * GAP_Y;
        let tick_w = widest(&mut tick_text.iter().map(String::as_str), TICK_SIZE);
        let bar_x = MARGIN + blocks_w + BAR_GAP;
        let bar_right = bar_x + BAR_W + 10 + tick_w + 16 + 36;
        let legend_w: i32 = legend
            .iter()
            .map(|(_, t)| 40 + text_w(t, LABEL_SIZE) + 30)
            .sum();
        let width = (bar_right + MARGIN)
            .max(legend_w + 2 * MARGIN)
            .max((text_w(fig.title, 32.0) + 2 * MARGIN).min(2400));
        let legend_h = if legend.is_empty() { 0 } else { LEGEND_H };
        let height = (TITLE_H + blocks_h + legend_h + MARGIN)
            .max(TITLE_H + text_w(fig.colour_label, AXIS_TITLE_SIZE) + 2 * MARGIN);
        if width > MAX_SIDE || height > MAX_SIDE {
            return Err(invalid(format!(
                "{np} panels of {nr} x {nc} cells would be {width} x {height} px, more than {MAX_SIDE} px a side"
            )));
        }
        Ok(PanelsFigure {
            title: fig.title.to_owned(),
            rows: fig.row_labels.to_vec(),
            cols: fig.col_labels.to_vec(),
            row_title: fig.row_title.to_owned(),
            col_title: fig.col_title.to_owned(),
            colour_label: fig.colour_label.to_owned(),
            panel_titles: fig.panels.iter().map(|p| p.title.clone()).collect(),
            cells,
            outlines,
            legend,
            scale,
            log,
            ticks,
            tick_text,
            size: (width as u32, height as u32),
            columns,
            cell_w,
            cell_h,
            grid_dx,
            panel_w,
            panel_h,
            col_label_h,
            cols_vertical,
            bar_x,
        })
    }

    /// Top-left pixel of panel `p`'s grid.
    fn grid_origin(&self, p: usize) -> (i32, i32) {
        let (pc, pr) = ((p % self.columns) as i32, (p / self.columns) as i32);
        (
            MARGIN + pc * (self.panel_w + GAP_X) + self.grid_dx,
            TITLE_H + pr * (self.panel_h + GAP_Y) + PANEL_TITLE_H,
        )
    }

    fn colour_scale(&self) -> Scale {
        Scale {
            lo: self.scale.0,
            hi: self.scale.1,
            log: self.log,
        }
    }
}

/// Diagonal hatching (`/`) over the box `[x0, x1] x [y0, y1]`.
fn hatch<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x0, y0, x1, y1): (i32, i32, i32, i32),
    ink: RGBAColor,
) -> DrawResult<DB> {
    // Lines x + y = s for s along the box's diagonal extent.
    let mut s = x0 + y0 + HATCH_STEP;
    while s < x1 + y1 {
        let xa = x0.max(s - y1);
        let xb = x1.min(s - y0);
        root.draw(&PathElement::new(
            vec![(xa, s - xa), (xb, s - xb)],
            ink.stroke_width(2),
        ))?;
        s += HATCH_STEP;
    }
    Ok(())
}

impl Figure for PanelsFigure {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _target: Target,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let w = self.size.0 as i32;
        let centre = Pos::new(HPos::Center, VPos::Center);
        root.draw(&Text::new(
            self.title.clone(),
            (w / 2, TITLE_H / 2),
            font(32.0).pos(centre),
        ))?;
        let (nr, nc) = (self.rows.len() as i32, self.cols.len() as i32);
        let (cw, ch) = (self.cell_w, self.cell_h);
        for (p, panel) in self.cells.iter().enumerate() {
            let (gx, gy) = self.grid_origin(p);
            root.draw(&Text::new(
                self.panel_titles[p].clone(),
                (gx + nc * cw / 2, gy - PANEL_TITLE_H / 2),
                font(PANEL_TITLE_SIZE).pos(centre),
            ))?;
            for (r, row) in panel.iter().enumerate() {
                for (c, (lines, fill, hatched)) in row.iter().enumerate() {
                    let (x0, y0) = (gx + c as i32 * cw, gy + r as i32 * ch);
                    let cell = [(x0, y0), (x0 + cw, y0 + ch)];
                    root.draw(&Rectangle::new(cell, fill.filled()))?;
                    let missing = *fill == MISSING;
                    let ink = if missing {
                        RGBColor(70, 70, 70)
                    } else if luminance(*fill) > 0.45 {
                        BLACK
                    } else {
                        WHITE
                    };
                    if *hatched {
                        let hatch_ink = if missing {
                            RGBAColor(150, 150, 150, 1.0)
                        } else {
                            ink.mix(0.3)
                        };
                        hatch(root, (x0, y0, x0 + cw, y0 + ch), hatch_ink)?;
                    }
                    root.draw(&Rectangle::new(cell, WHITE.stroke_width(2)))?;
                    let n = lines.len() as i32;
                    for (k, line) in lines.iter().enumerate() {
                        let y = y0 + ch / 2 + (2 * k as i32 - (n - 1)) * LINE_H / 2;
                        root.draw(&Text::new(
                            line.clone(),
                            (x0 + cw / 2, y),
                            font(ANN_SIZE).color(&ink).pos(centre),
                        ))?;
                    }
                }
            }
            let grid_bottom = gy + nr * ch;
            let right = Pos::new(HPos::Right, VPos::Center);
            for (r, label) in self.rows.iter().enumerate() {
                let y = gy + r as i32 * ch + ch / 2;
                root.draw(&Text::new(
                    label.clone(),
                    (gx - 12, y),
                    font(LABEL_SIZE).pos(right),
                ))?;
            }
            for (c, label) in self.cols.iter().enumerate() {
                let x = gx + c as i32 * cw + cw / 2;
                let (style, y) = if self.cols_vertical {
                    let s = font(LABEL_SIZE)
                        .transform(FontTransform::Rotate270)
                        .pos(Pos::new(HPos::Right, VPos::Center));
                    (s, grid_bottom + 10)
                } else {
                    (
                        font(LABEL_SIZE).pos(Pos::new(HPos::Center, VPos::Top)),
                        grid_bottom + 10,
                    )
                };
                root.draw(&Text::new(label.clone(), (x, y), style))?;
            }
            if !self.col_title.is_empty() {
                root.draw(&Text::new(
                    self.col_title.clone(),
                    (gx + nc * cw / 2, grid_bottom + self.col_label_h + 18),
                    font(AXIS_TITLE_SIZE).pos(centre),
                ))?;
            }
            if !self.row_title.is_empty() {
                let style = font(AXIS_TITLE_SIZE)
                    .transform(FontTransform::Rotate270)
                    .pos(centre);
                root.draw(&Text::new(
                    self.row_title.clone(),
                    (gx - self.grid_dx + 14, gy + nr * ch / 2),
                    style,
                ))?;
            }
        }
        for &(p, r, c, colour, depth) in &self.outlines {
            let (gx, gy) = self.grid_origin(p);
            let inset = 4 + 7 * depth;
            let (x0, y0) = (gx + c as i32 * cw + inset, gy + r as i32 * ch + inset);
            let frame = [(x0, y0), (x0 + cw - 2 * inset, y0 + ch - 2 * inset)];
            // A dark halo keeps the frame visible on every colour of the scale.
            root.draw(&Rectangle::new(frame, BLACK.mix(0.8).stroke_width(7)))?;
            root.draw(&Rectangle::new(frame, colour.stroke_width(4)))?;
        }

        // One colour bar for every panel, from the first grid's top to the last grid's bottom.
        let top = self.grid_origin(0).1;
        let last = self.cells.len() - 1;
        ColourBar {
            x: self.bar_x,
            top,
            bottom: (self.grid_origin(last).1 + nr * ch).max(top + 200),
            steps: 160,
            scale: self.colour_scale(),
            ticks: &self.ticks,
            tick_text: &self.tick_text,
            label: &self.colour_label,
        }
        .draw(root)?;

        let left = Pos::new(HPos::Left, VPos::Center);
        // Legend: a swatch (a frame in the outline colour, or a hatched grey box) and its text.
        let y = self.size.1 as i32 - MARGIN - LEGEND_H / 2 + 6;
        let mut x = MARGIN;
        for (colour, text) in &self.legend {
            let sw = [(x, y - 14), (x + 28, y + 14)];
            match colour {
                Some(c) => {
                    root.draw(&Rectangle::new(sw, BLACK.mix(0.8).stroke_width(7)))?;
                    root.draw(&Rectangle::new(sw, c.stroke_width(4)))?;
                }
                None => {
                    root.draw(&Rectangle::new(sw, MISSING.filled()))?;
                    hatch(
                        root,
                        (x, y - 14, x + 28, y + 14),
                        RGBAColor(150, 150, 150, 1.0),
                    )?;
                }
            }
            root.draw(&Text::new(
                text.clone(),
                (x + 40, y),
                font(LABEL_SIZE).pos(left),
            ))?;
            x += 40 + text_w(text, LABEL_SIZE) + 30;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_labels_have_two_or_three_significant_digits() {
        assert_eq!(
            bar_labels(&[1e-6, 1e-5, 1e-4], true),
            ["1.0e-6", "1.0e-5", "1.0e-4"]
        );
        assert_eq!(bar_labels(&[2e-6, 5e-6], true), ["2.0e-6", "5.0e-6"]);
        // Two digits would print the same label twice: three.
        assert_eq!(
            bar_labels(&[3.21e-5, 3.24e-5], true),
            ["3.21e-5", "3.24e-5"]
        );
        assert_eq!(bar_labels(&[0.2, 0.4], false), ["0.2", "0.4"]);
        assert_eq!(bar_labels(&[1e-6, 2e-6], false), ["1.0e-6", "2.0e-6"]);
    }
}
