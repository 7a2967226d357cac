//! Colours, fonts and the figure-level legend shared by all figures.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

use crate::data::{Step, log_minor, log_ticks, tick_labeller};
use plotters::coord::CoordTranslate;

use crate::render::{DrawResult, FAMILY, Target};

/// Text in the bundled font, black.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// Width in pixels of `text` at `size`.
pub(crate) fn text_w(text: &str, size: f64) -> i32 {
    // Measured with the bundled font, so the layout matches the PNG.
    let fallback = (size * 0.6) as i32 * text.chars().count() as i32;
    (FAMILY, size)
        .into_font()
        .box_size(text)
        .map_or(fallback, |(w, _)| w as i32)
}

/// The tab10 palette: distinct on screen and in grey-scale print.
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The target path under the achieved one: tab10 blue at 45 % on white,
/// opaque (see [`polyline`] for why thick lines are never translucent).
pub(crate) const TARGET_LIGHT: RGBColor = RGBColor(154, 192, 220);
pub(crate) const ACHIEVED: RGBColor = RGBColor(214, 39, 40);
pub(crate) const CLOUD: RGBColor = RGBColor(31, 119, 180);
pub(crate) const ARM: RGBColor = RGBColor(30, 30, 30);
pub(crate) const JOINT: RGBColor = RGBColor(255, 127, 14);
pub(crate) const GRID: RGBColor = RGBColor(200, 200, 200);

/// Draws a polyline of `width` pixels through `points`.
///
/// plotters fills a thick polyline as one polygon with the even-odd rule, so
/// wherever the path doubles back over itself (a circle seen edge-on, a
/// noisy curve) the overlap cancels and only the outline remains. In the
/// bitmap the path is therefore cut, in pixel space, into pieces monotone in
/// both x and y (which cannot overlap themselves), each filled on its own and
/// joined by round dots; colours must be opaque, or the joins would show
/// darker. SVG renderers stroke paths properly, so the SVG keeps one polyline.
pub(crate) fn polyline<DB, CT>(
    area: &DrawingArea<DB, CT>,
    points: &[CT::From],
    colour: RGBColor,
    width: u32,
    target: Target,
) -> DrawResult<DB>
where
    DB: DrawingBackend,
    CT: CoordTranslate,
    CT::From: Clone,
{
    let style = colour.stroke_width(width);
    if width <= 1 || target == Target::Svg {
        return area.draw(&PathElement::new(points.to_vec(), style));
    }
    let mut px: Vec<(i32, i32)> = points.iter().map(|p| area.map_coordinate(p)).collect();
    px.dedup();
    let screen = area.use_screen_coord();
    for piece in monotone_pieces(&px) {
        screen.draw(&PathElement::new(piece.to_vec(), style))?;
        if width >= 3 && piece.len() < px.len() {
            let end = piece[piece.len() - 1];
            screen.draw(&Circle::new(end, width / 2, colour.filled()))?;
        }
    }
    Ok(())
}

/// Splits a pixel path into consecutive pieces (sharing their end points)
/// along which neither x nor y changes direction.
pub(crate) fn monotone_pieces(px: &[(i32, i32)]) -> Vec<&[(i32, i32)]> {
    let mut pieces = Vec::new();
    let (mut start, mut sx, mut sy) = (0, 0, 0);
    for i in 1..px.len() {
        let (dx, dy) = (
            (px[i].0 - px[i - 1].0).signum(),
            (px[i].1 - px[i - 1].1).signum(),
        );
        let turns = (dx != 0 && sx != 0 && dx != sx) || (dy != 0 && sy != 0 && dy != sy);
        if turns {
            pieces.push(&px[start..i]);
            (start, sx, sy) = (i - 1, 0, 0);
        }
        if dx != 0 {
            sx = dx;
        }
        if dy != 0 {
            sy = dy;
        }
    }
    if px.len() - start >= 2 || pieces.is_empty() {
        pieces.push(&px[start..]);
    }
    pieces
}

/// How a legend entry's sample is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mark {
    Dot(RGBColor),
    /// Colour and width.
    Line(RGBColor, u32),
    /// A line with a joint marker on it (the arm).
    Arm,
}

/// Draws `entries` in one centred row across `area` (a strip above the
/// panels), so no legend box ever covers data.
pub(crate) fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Mark)],
) -> DrawResult<DB> {
    let style = font(22.0);
    let (w, h) = area.dim_in_pixel();
    let sample = 36;
    let gap = 40;
    let mut widths = Vec::with_capacity(entries.len());
    for (name, _) in entries {
        widths.push(area.estimate_text_size(name, &style)?.0 as i32);
    }
    let total: i32 = widths.iter().map(|t| sample + 8 + t).sum::<i32>()
        + gap * (entries.len() as i32 - 1).max(0);
    let mut x = (w as i32 - total) / 2;
    let y = h as i32 / 2;
    for ((name, mark), tw) in entries.iter().zip(widths) {
        match *mark {
            Mark::Dot(c) => area.draw(&Circle::new((x + sample / 2, y), 6, c.filled()))?,
            Mark::Line(c, width) => area.draw(&PathElement::new(
                vec![(x, y), (x + sample, y)],
                c.stroke_width(width),
            ))?,
            Mark::Arm => {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + sample, y)],
                    ARM.stroke_width(3),
                ))?;
                area.draw(&Circle::new((x + sample / 2, y), 6, JOINT.filled()))?;
                area.draw(&Circle::new((x + sample / 2, y), 6, ARM.stroke_width(1)))?;
            }
        }
        area.draw(&Text::new(
            name.clone(),
            (x + sample + 8, y),
            style.pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        x += sample + 8 + tw + gap;
    }
    Ok(())
}

/// One axis: a linear or logarithmic map of `[lo, hi]` with explicit
/// labelled ticks and light grid lines. Explicit ticks avoid plotters'
/// `-0.0` and `0.30000000000000004` labels, let two axes share one spacing,
/// and label narrow log ranges (plotters labels only whole powers of ten).
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    bold: Vec<f64>,
    light: Vec<f64>,
}

/// A linear axis over `[lo, hi]` labelled every `step`, light lines at its subdivision.
pub(crate) fn linear_axis(lo: f64, hi: f64, step: Step) -> Axis {
    Axis {
        lo,
        hi,
        log: false,
        bold: step.ticks(lo, hi),
        light: step.minor().ticks(lo, hi),
    }
}

/// A log axis over `[lo, hi]` (> 0): labels at powers of ten, or at 1-2-5
/// multiples when fewer than three powers fit; light lines at 1..9 x 10^k.
pub(crate) fn log_axis(lo: f64, hi: f64) -> Axis {
    Axis {
        lo,
        hi,
        log: true,
        bold: log_ticks(lo, hi),
        light: log_minor(lo, hi),
    }
}

impl Axis {
    /// How this axis' tick values are written (one style for the whole axis).
    pub(crate) fn labeller(&self) -> fn(f64) -> String {
        tick_labeller(&self.bold)
    }
}

impl Ranged for Axis {
    // Labels always come from our own formatter; this only satisfies the mesh's bounds.
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        // Same rounding as plotters' own f64 axis; NaN maps to the start (never drawn:
        // callers drop non-finite and, on log axes, non-positive values).
        let t = if t.is_finite() { t } else { 0.0 };
        let len = f64::from(limit.1 - limit.0);
        let off = if len >= 0.0 {
            (len * t + 1e-3).floor()
        } else {
            (len * t - 1e-3).ceil()
        };
        limit.0.saturating_add(off.clamp(-1e9, 1e9) as i32)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

#[cfg(test)]
mod tests {
    use super::monotone_pieces;

    #[test]
    fn pieces_split_where_a_direction_reverses() {
        // Right, right-down, then back left: two pieces sharing (2, 1).
        let p = [(0, 0), (1, 0), (2, 1), (1, 2), (0, 3)];
        assert_eq!(monotone_pieces(&p), vec![&p[0..3], &p[2..5]]);
        // Straight down then up the same column: the overlap case.
        let q = [(5, 0), (5, 4), (5, 8), (5, 2)];
        assert_eq!(monotone_pieces(&q), vec![&q[0..3], &q[2..4]]);
        // Monotone staircase: one piece; a single point: itself.
        let r = [(0, 0), (1, 0), (1, 1), (2, 1), (2, 2)];
        assert_eq!(monotone_pieces(&r), vec![&r[..]]);
        assert_eq!(monotone_pieces(&[(3, 3)]), vec![&[(3, 3)][..]]);
        // A closed square splits at its corners into monotone pieces covering every segment.
        let s = [(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)];
        let pieces = monotone_pieces(&s);
        let segments: usize = pieces.iter().map(|p| p.len() - 1).sum();
        assert_eq!(segments, 4);
        assert!(pieces.len() >= 2);
    }
}
