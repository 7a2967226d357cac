//! End-to-end checks of every figure: both files written, PNG decodes to the
//! promised size and shows what was drawn (colours of known elements,
//! geometry of a known shape), SVG carries its text as `<text>` (so the
//! bundled font path worked), bad input is an error that leaves no file.
//!
//! One end-to-end check per figure, grouped by kind of figure in the
//! submodules, all sharing the PNG/SVG readers of this file.

use std::f64::consts::PI;
use std::fs;
use std::path::Path;

use nik_plot::{HeatCell, HeatPanel, HeatPanels, Outline, PlotError, Series, Vec3, Written};

mod heat;
mod lines;
mod robustness;
mod workspace;

struct Image {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Image {
    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Pixels of exactly `colour` inside `[x0, x1) x [y0, y1)`.
    fn find(&self, colour: [u8; 3], (x0, y0, x1, y1): (u32, u32, u32, u32)) -> Vec<(u32, u32)> {
        let mut hits = Vec::new();
        for y in y0..y1.min(self.height) {
            for x in x0..x1.min(self.width) {
                if self.pixel(x, y) == colour {
                    hits.push((x, y));
                }
            }
        }
        hits
    }

    fn everywhere(&self) -> (u32, u32, u32, u32) {
        (0, 0, self.width, self.height)
    }
}

fn decode(path: &Path) -> Image {
    let file = fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    Image {
        width: info.width,
        height: info.height,
        rgb: buf,
    }
}

/// The contents of every `<text>` element of an SVG written by plotters.
fn svg_texts(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find("<text") {
        let open_end = start + rest[start..].find('>').expect("unterminated <text");
        let close = open_end + rest[open_end..].find("</text>").expect("no </text>");
        out.push(rest[open_end + 1..close].trim().to_owned());
        rest = &rest[close + 7..];
    }
    out
}

/// Both files exist, nothing else (no temporaries) is in `dir`, the PNG is
/// `w x h` and not one flat colour, the SVG is an `<svg>` document with
/// every string of `texts` inside one of its `<text>` elements.
fn check(
    written: &Written,
    dir: &Path,
    stem: &str,
    (w, h): (u32, u32),
    texts: &[&str],
) -> (Image, String) {
    assert_eq!(written.png, dir.join(format!("{stem}.png")));
    assert_eq!(written.svg, dir.join(format!("{stem}.svg")));
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        vec![format!("{stem}.png"), format!("{stem}.svg")],
        "only the two figure files"
    );

    let img = decode(&written.png);
    assert_eq!((img.width, img.height), (w, h));
    let background = img.pixel(0, 0);
    assert_eq!(background, [255, 255, 255]);
    let drawn = img.rgb.chunks(3).filter(|p| *p != background).count();
    assert!(drawn > 2000, "only {drawn} non-background pixels");

    let svg = fs::read_to_string(&written.svg).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..40.min(svg.len())]);
    assert!(svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains(&format!(r#"width="{w}" height="{h}""#)));
    let found = svg_texts(&svg);
    for t in texts {
        assert!(
            found.iter().any(|f| f.contains(t)),
            "no <text> containing {t:?} in {found:?}"
        );
    }
    assert!(
        !svg.contains("NaN") && !svg.contains("inf"),
        "a non-finite coordinate reached the SVG"
    );
    (img, svg)
}

fn assert_no_files(dir: &Path) {
    let left: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "files left after an error: {left:?}");
}
