//! Rendering one figure to both backends and writing the pair together.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nik_fs::OutputSet;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::{PlotError, Written};

/// Font family name every figure asks for; registered from the bundled
/// DejaVu Sans so no system font is ever looked up.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers DejaVu Sans with plotters' ab_glyph font table, once per process.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Which backend a figure is being drawn for: the SVG gets fewer points,
/// because every point is an element in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    Png,
    Svg,
}

impl Target {
    /// Most points of one path or curve drawn for this backend.
    pub(crate) fn max_points(self) -> usize {
        match self {
            Target::Png => 60_000,
            Target::Svg => 20_000,
        }
    }

    /// Most points of a scatter cloud drawn (in each of its panels). Every
    /// SVG dot is a ~95-byte element drawn once per panel: 10,000 keep a 2x2
    /// workspace figure near 4 MB.
    pub(crate) fn max_cloud_points(self) -> usize {
        match self {
            Target::Png => 60_000,
            Target::Svg => 10_000,
        }
    }
}

pub(crate) type DrawResult<DB> =
    Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A figure that can draw itself on any plotters backend.
pub(crate) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> DrawResult<DB>;
}

/// `<dir>/<stem>` after checking that `stem` is a plain file name.
pub(crate) fn figure_base(dir: &Path, stem: &str) -> Result<PathBuf, PlotError> {
    let base = dir.join(stem);
    let plain = !stem.is_empty()
        && stem != "."
        && stem != ".."
        && !stem.contains(['/', '\\'])
        && Path::new(stem).file_name().is_some_and(|n| n == stem);
    if plain {
        Ok(base)
    } else {
        Err(PlotError::Invalid {
            figure: base,
            what: format!("stem {stem:?} is not a plain file name"),
        })
    }
}

fn with_ext(base: &Path, ext: &str) -> PathBuf {
    let mut s = base.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Draws `fig` and writes `<base>.png` and `<base>.svg` together (one
/// nik-fs output set): nothing is created unless both renderings and both
/// writes succeed.
pub(crate) fn write_figure<F: Figure>(fig: &F, base: &Path) -> Result<Written, PlotError> {
    let mut set = OutputSet::new();
    let written = stage_figure(&mut set, fig, base)?;
    set.commit()?;
    Ok(written)
}

/// Draws `fig` to an in-memory RGB buffer and an SVG string, then stages
/// `<base>.png` and `<base>.svg` into `set`.
pub(crate) fn stage_figure<F: Figure>(
    set: &mut OutputSet,
    fig: &F,
    base: &Path,
) -> Result<Written, PlotError> {
    ensure_font()?;
    let (w, h) = fig.size();
    let png_path = with_ext(base, "png");
    let svg_path = with_ext(base, "svg");
    let draw_err = |file: &Path, message: String| PlotError::Draw {
        file: file.to_owned(),
        message,
    };

    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    guarded(|| {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        fig.draw(&root, Target::Png).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    })
    .map_err(|m| draw_err(&png_path, m))?;
    let png_bytes = encode_png(&rgb, w, h).map_err(|m| draw_err(&png_path, m))?;
    drop(rgb);

    let mut svg = String::new();
    guarded(|| {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        fig.draw(&root, Target::Svg).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    })
    .map_err(|m| draw_err(&svg_path, m))?;

    set.stage(&png_path, &png_bytes)?;
    set.stage(&svg_path, svg.as_bytes())?;
    Ok(Written {
        png: png_path,
        svg: svg_path,
    })
}

/// Runs a drawing closure, turning a panic inside plotters into an error:
/// plotters has internal `unwrap`s and bad input must never crash the caller.
fn guarded(f: impl FnOnce() -> Result<(), String>) -> Result<(), String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            Err(format!("plotters panicked: {what}"))
        }
    }
}

/// 8-bit RGB PNG; the default compression keeps point clouds at a few hundred kB.
pub(crate) fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc
        .write_header()
        .map_err(|e| format!("PNG encoding: {e}"))?;
    writer
        .write_image_data(rgb)
        .map_err(|e| format!("PNG encoding: {e}"))?;
    writer.finish().map_err(|e| format!("PNG encoding: {e}"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_must_be_plain_names() {
        let d = Path::new("/tmp/x");
        assert!(figure_base(d, "ws").is_ok());
        assert!(figure_base(d, "fig.2-1").is_ok());
        for bad in ["", ".", "..", "a/b", "a\\b", "/abs"] {
            assert!(
                matches!(figure_base(d, bad), Err(PlotError::Invalid { .. })),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn png_round_trip() {
        let rgb: Vec<u8> = (0..4 * 3 * 3).map(|i| (i * 7) as u8).collect();
        let bytes = encode_png(&rgb, 4, 3).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(
            (info.width, info.height, info.color_type),
            (4, 3, png::ColorType::Rgb)
        );
        assert_eq!(&buf[..info.buffer_size()], &rgb[..]);
    }

    #[test]
    fn guarded_turns_a_panic_into_an_error() {
        // The default hook prints the message into this test's captured output.
        let r = guarded(|| panic!("boom"));
        assert_eq!(r, Err("plotters panicked: boom".to_owned()));
    }
}
