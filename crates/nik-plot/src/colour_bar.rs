//! The vertical viridis colour bar both heat-map figures draw beside their
//! grids: the gradient, its frame, ticks with labels on the right and the
//! rotated quantity label beyond them.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::heat::{text_w, viridis};
use crate::render::DrawResult;
use crate::style::font;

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
