//! The viridis colour scale of the heat maps and the vertical colour bar
//! drawn beside their grids: the gradient, its frame, ticks with labels on
//! the right and the rotated quantity label beyond them.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::render::DrawResult;
use crate::style::{font, text_w};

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

/// The fill of a cell whose value cannot be placed on the scale.
pub(crate) const MISSING: RGBColor = RGBColor(205, 205, 205);

/// Relative luminance (Rec. 709 weights on sRGB, good enough to pick black
/// or white ink).
pub(crate) fn luminance(c: RGBColor) -> f64 {
    (0.2126 * f64::from(c.0) + 0.7152 * f64::from(c.1) + 0.0722 * f64::from(c.2)) / 255.0
}

/// The bar's width in pixels.
pub(crate) const BAR_W: i32 = 34;
/// Tick label size.
pub(crate) const TICK_SIZE: f64 = 18.0;
/// Axis and quantity title size.
pub(crate) const AXIS_TITLE_SIZE: f64 = 23.0;

/// A colour scale mapped onto pixels: `lo..hi`, logarithmic or linear.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scale {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl Scale {
    /// The bar's pixel row of `v` between `top` (`hi`) and `bottom` (`lo`);
    /// the middle where the scale is one value.
    pub fn y(&self, v: f64, top: i32, bottom: i32) -> i32 {
        let f = |x: f64| if self.log { x.ln() } else { x };
        let (lo, hi) = (f(self.lo), f(self.hi));
        let t = if hi > lo {
            (f(v) - lo) / (hi - lo)
        } else {
            0.5
        };
        bottom - (t * f64::from(bottom - top)).round() as i32
    }
}

/// One bar: where it stands, how finely the gradient is drawn, its ticks.
pub(crate) struct ColourBar<'a> {
    pub x: i32,
    pub top: i32,
    pub bottom: i32,
    /// Bands of the gradient.
    pub steps: u32,
    pub scale: Scale,
    pub ticks: &'a [f64],
    pub tick_text: &'a [String],
    pub label: &'a str,
}

impl ColourBar<'_> {
    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (bx, top, bottom) = (self.x, self.top, self.bottom);
        for k in 0..self.steps {
            let t0 = f64::from(k) / f64::from(self.steps);
            let t1 = f64::from(k + 1) / f64::from(self.steps);
            let y0 = bottom - (t1 * f64::from(bottom - top)).round() as i32;
            let y1 = bottom - (t0 * f64::from(bottom - top)).round() as i32;
            root.draw(&Rectangle::new(
                [(bx, y0), (bx + BAR_W, y1)],
                viridis((t0 + t1) / 2.0).filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(bx, top), (bx + BAR_W, bottom)],
            BLACK.stroke_width(1),
        ))?;
        let left = Pos::new(HPos::Left, VPos::Center);
        let mut tick_right = bx + BAR_W;
        for (&t, label) in self.ticks.iter().zip(self.tick_text) {
            let y = self.scale.y(t, top, bottom);
            root.draw(&PathElement::new(
                vec![(bx + BAR_W, y), (bx + BAR_W + 6, y)],
                BLACK.stroke_width(1),
            ))?;
            tick_right = tick_right.max(bx + BAR_W + 10 + text_w(label, TICK_SIZE));
            root.draw(&Text::new(
                label.clone(),
                (bx + BAR_W + 10, y),
                font(TICK_SIZE).pos(left),
            ))?;
        }
        // Reads bottom to top, like the row title and every y axis label.
        let style = font(AXIS_TITLE_SIZE)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center));
        root.draw(&Text::new(
            self.label.to_string(),
            (tick_right + 30, (top + bottom) / 2),
            style,
        ))?;
        Ok(())
    }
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
}
