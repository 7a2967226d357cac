//! Seed Figure 5.3: light painting, a long exposure of the tool drawing a
//! path — a glowing trail on a dark background, the arm faint at a few
//! poses — seen by an orthographic camera.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::render::{DrawResult, FAMILY, Figure, Target};
use crate::{PlotError, Vec3};

const W: u32 = 1200;
const H: u32 = 900;
/// The caption strip at the bottom, px.
const CAPTION: u32 = 64;
const BACKGROUND: RGBColor = RGBColor(6, 7, 10);
/// The light's colour (a warm LED) and its white-hot core.
const GLOW: [f64; 3] = [1.0, 0.62, 0.22];
const CORE: [f64; 3] = [1.0, 0.95, 0.85];

/// Where the camera stands: its direction from the scene's centre,
/// azimuth about the base frame's z axis from +x, elevation above the
/// x-y plane, degrees. It looks at the centre, z up on the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
}

impl Camera {
    /// Right, up and towards-the-camera unit vectors.
    fn basis(&self) -> [Vec3; 3] {
        let (a, e) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        let back = [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()];
        let right = [-a.sin(), a.cos(), 0.0];
        let up = [-e.sin() * a.cos(), -e.sin() * a.sin(), e.cos()];
        [right, up, back]
    }

    /// `p` on the picture plane (right, up), m.
    pub fn project(&self, p: Vec3) -> (f64, f64) {
        let [r, u, _] = self.basis();
        let dot = |a: Vec3, b: Vec3| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        (dot(p, r), dot(p, u))
    }
}

pub(crate) struct LightFigure {
    trail: Vec<(f64, f64)>,
    arms: Vec<Vec<(f64, f64)>>,
    caption: Vec<String>,
    /// Picture-plane metres -> pixel: x0, y0 (centre), scale.
    fit: (f64, f64, f64),
}

impl LightFigure {
    pub(crate) fn new(
        trail: &[Vec3],
        arms: &[Vec<Vec3>],
        camera: Camera,
        caption: &[String],
        base: &std::path::Path,
    ) -> Result<LightFigure, PlotError> {
        let finite = |p: &&Vec3| p.iter().all(|v| v.is_finite());
        let trail: Vec<(f64, f64)> = trail
            .iter()
            .filter(finite)
            .map(|&p| camera.project(p))
            .collect();
        if trail.len() < 2 {
            return Err(PlotError::Empty {
                figure: base.to_owned(),
                what: "the light painting needs a trail of at least two finite points".into(),
            });
        }
        if !(camera.azimuth_deg.is_finite() && camera.elevation_deg.is_finite()) {
            return Err(PlotError::Invalid {
                figure: base.to_owned(),
                what: "the camera's azimuth and elevation must be finite".into(),
            });
        }
        let arms: Vec<Vec<(f64, f64)>> = arms
            .iter()
            .map(|a| {
                a.iter()
                    .filter(finite)
                    .map(|&p| camera.project(p))
                    .collect()
            })
            .collect();
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for &(x, y) in trail.iter().chain(arms.iter().flatten()) {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        let (w, h) = (W as f64 * 0.86, (H - CAPTION) as f64 * 0.86);
        let span = ((hi.0 - lo.0) / w).max((hi.1 - lo.1) / h).max(1e-9);
        let fit = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0, 1.0 / span);
        Ok(LightFigure {
            trail,
            arms,
            caption: caption.to_vec(),
            fit,
        })
    }

    fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let (x0, y0, s) = self.fit;
        (
            W as f64 / 2.0 + (x - x0) * s,
            (H - CAPTION) as f64 / 2.0 - (y - y0) * s,
        )
    }

    /// The exposure: light added along the trail, sampled every half
    /// pixel, as a wide halo and a narrow core (Gaussians), then mapped
    /// to colour by `1 - exp(-light)` (a film's response: never clips
    /// hard, brighter where the tool lingered or crossed its path).
    fn exposure(&self) -> Vec<[f64; 3]> {
        let (w, h) = (W as usize, (H - CAPTION) as usize);
        let mut halo = vec![0.0f32; w * h];
        let mut core = vec![0.0f32; w * h];
        let kernel = |sigma: f64, r: i32| -> Vec<f32> {
            let mut k = Vec::new();
            for dy in -r..=r {
                for dx in -r..=r {
                    let d2 = (dx * dx + dy * dy) as f64;
                    k.push((-d2 / (2.0 * sigma * sigma)).exp() as f32);
                }
            }
            k
        };
        let (rh, rc) = (22, 3);
        let (kh, kc) = (kernel(7.0, rh), kernel(1.1, rc));
        let splat = |buf: &mut Vec<f32>, k: &[f32], r: i32, x: f64, y: f64, gain: f32| {
            let (cx, cy) = (x.round() as i32, y.round() as i32);
            let side = 2 * r + 1;
            for dy in -r..=r {
                let yy = cy + dy;
                if yy < 0 || yy >= h as i32 {
                    continue;
                }
                for dx in -r..=r {
                    let xx = cx + dx;
                    if xx < 0 || xx >= w as i32 {
                        continue;
                    }
                    buf[yy as usize * w + xx as usize] +=
                        gain * k[((dy + r) * side + dx + r) as usize];
                }
            }
        };
        let px: Vec<(f64, f64)> = self.trail.iter().map(|&p| self.px(p)).collect();
        for seg in px.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
            let n = (len * 2.0).ceil().max(1.0) as usize;
            for i in 0..n {
                let t = i as f64 / n as f64;
                let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                splat(&mut halo, &kh, rh, x, y, 0.012);
                splat(&mut core, &kc, rc, x, y, 0.35);
            }
        }
        halo.iter()
            .zip(&core)
            .map(|(&l, &c)| {
                let (l, c) = (l as f64, c as f64);
                [0, 1, 2].map(|i| 1.0 - (-(GLOW[i] * l * 2.2 + CORE[i] * c * 1.6)).exp())
            })
            .collect()
    }
}

impl Figure for LightFigure {
    fn size(&self) -> (u32, u32) {
        (W, H)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB> {
        root.fill(&BACKGROUND)?;
        // The arm, faint, under the light.
        for arm in &self.arms {
            let pts: Vec<(i32, i32)> = arm
                .iter()
                .map(|&p| {
                    let (x, y) = self.px(p);
                    (x.round() as i32, y.round() as i32)
                })
                .collect();
            let faint = RGBColor(70, 78, 92);
            root.draw(&PathElement::new(pts.clone(), faint.stroke_width(3)))?;
            for &p in &pts {
                root.draw(&Circle::new(p, 4, RGBColor(90, 98, 112).filled()))?;
            }
        }
        match target {
            Target::Png => {
                let light = self.exposure();
                let w = W as usize;
                for (i, c) in light.iter().enumerate() {
                    if c[0] < 0.01 {
                        continue;
                    }
                    let (x, y) = ((i % w) as i32, (i / w) as i32);
                    // Light over the dark scene: screen blend with what is there.
                    let bg = [BACKGROUND.0, BACKGROUND.1, BACKGROUND.2].map(|v| v as f64 / 255.0);
                    let rgb = [0, 1, 2].map(|k| {
                        let v = 1.0 - (1.0 - bg[k]) * (1.0 - c[k]);
                        (v * 255.0).round().clamp(0.0, 255.0) as u8
                    });
                    root.draw_pixel((x, y), &RGBColor(rgb[0], rgb[1], rgb[2]))?;
                }
            }
            Target::Svg => {
                // SVG viewers stroke translucent paths properly: the halo as
                // wide faint strokes under a bright core.
                let pts: Vec<(i32, i32)> = self
                    .trail
                    .iter()
                    .map(|&p| {
                        let (x, y) = self.px(p);
                        (x.round() as i32, y.round() as i32)
                    })
                    .collect();
                for (width, alpha, colour) in [
                    (26, 0.05, RGBColor(255, 140, 40)),
                    (16, 0.08, RGBColor(255, 150, 50)),
                    (9, 0.16, RGBColor(255, 170, 70)),
                    (5, 0.35, RGBColor(255, 200, 120)),
                    (2, 1.0, RGBColor(255, 245, 225)),
                ] {
                    root.draw(&PathElement::new(
                        pts.clone(),
                        colour.mix(alpha).stroke_width(width),
                    ))?;
                }
            }
        }
        let style = (FAMILY, 19.0)
            .into_font()
            .color(&RGBColor(175, 182, 194))
            .pos(Pos::new(HPos::Left, VPos::Top));
        for (i, line) in self.caption.iter().enumerate() {
            root.draw_text(line, &style, (16, (H - CAPTION) as i32 + 6 + 26 * i as i32))?;
        }
        Ok(())
    }
}
