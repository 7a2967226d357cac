//! End-to-end checks of every figure: both files written, PNG decodes to the
//! promised size and shows what was drawn (colours of known elements,
//! geometry of a known shape), SVG carries its text as `<text>` (so the
//! bundled font path worked), bad input is an error that leaves no file.
//!
//! Over 600 lines on purpose: one end-to-end check per figure, all sharing
//! the PNG/SVG readers at the top.

use std::f64::consts::PI;
use std::fs;
use std::path::Path;

use nik_plot::{HeatCell, HeatPanel, HeatPanels, Outline, PlotError, Series, Vec3, Written};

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

fn sim_workspace(n: usize) -> Vec<Vec3> {
    let robot = nik_kinematics::preset("sim").unwrap();
    let lim: Vec<(f64, f64)> = robot.limits().collect();
    let at = |k: usize, (lo, hi): (f64, f64)| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    let mut points = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                points.push(
                    robot
                        .fk(&[at(i, lim[0]), at(j, lim[1]), at(k, lim[2])])
                        .unwrap(),
                );
            }
        }
    }
    points
}

fn sim_arm() -> Vec<Vec3> {
    let robot = nik_kinematics::preset("sim").unwrap();
    robot.joint_positions(robot.home()).unwrap()
}

/// The sim circle of SPEC section 4: centre (0, 0.30, 0), radius 0.08, plane (ex, ez).
fn circle(n: usize, wobble: f64) -> Vec<Vec3> {
    (0..n)
        .map(|k| {
            let s = 2.0 * PI * k as f64 / n as f64;
            let r = 0.08 * (1.0 + wobble * (7.0 * s).sin());
            [r * s.cos(), 0.30, r * s.sin()]
        })
        .collect()
}

const JOINT: [u8; 3] = [255, 127, 14];
const ACHIEVED: [u8; 3] = [214, 39, 40];

#[test]
fn workspace_draws_cloud_and_arm_in_all_four_panels() {
    let dir = tempfile::tempdir().unwrap();
    let w = nik_plot::workspace(
        &sim_workspace(14),
        &sim_arm(),
        "Workspace of sim",
        dir.path(),
        "ws",
    )
    .unwrap();
    let (img, svg) = check(
        &w,
        dir.path(),
        "ws",
        (1600, 1400),
        &[
            "Workspace of sim",
            "x [m]",
            "y [m]",
            "z [m]",
            "x-y projection",
            "x-z projection",
            "y-z projection",
            "3-D view",
        ],
    );
    // The orange joint markers belong to the arm only: present in each quadrant.
    for quadrant in [
        (0, 100, 800, 750),
        (800, 100, 1600, 750),
        (0, 750, 800, 1400),
        (800, 750, 1600, 1400),
    ] {
        assert!(
            !img.find(JOINT, quadrant).is_empty(),
            "no arm joint drawn in {quadrant:?}"
        );
    }
    // 2744 points, under the SVG limit: every one is drawn in each of the 4 panels.
    let dots = svg.matches(r#"r="1" opacity="0.4""#).count();
    assert_eq!(dots, 4 * 14 * 14 * 14);
}

#[test]
fn workspace_without_arm_has_no_joint_markers() {
    let dir = tempfile::tempdir().unwrap();
    let w = nik_plot::workspace(&sim_workspace(8), &[], "cloud only", dir.path(), "ws").unwrap();
    let (img, _) = check(&w, dir.path(), "ws", (1600, 1400), &["cloud only"]);
    assert!(img.find(JOINT, img.everywhere()).is_empty());
}

#[test]
fn workspace_thins_large_clouds_per_backend() {
    let dir = tempfile::tempdir().unwrap();
    let points = sim_workspace(48); // 110,592 points
    let w = nik_plot::workspace(&points, &sim_arm(), "big", dir.path(), "ws").unwrap();
    let (_, svg) = check(&w, dir.path(), "ws", (1600, 1400), &["big", "(110592)"]);
    assert_eq!(svg.matches(r#"r="1" opacity="0.4""#).count(), 4 * 10_000);
}

#[test]
fn non_finite_points_are_skipped_exactly() {
    // A cloud with NaN/inf rows draws the same picture as the cloud without them.
    let clean = sim_workspace(8);
    let mut dirty = Vec::new();
    for (i, p) in clean.iter().enumerate() {
        dirty.push(*p);
        if i % 7 == 0 {
            dirty.push([f64::NAN, 0.0, 0.0]);
            dirty.push([0.0, f64::INFINITY, 0.0]);
        }
    }
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let wa = nik_plot::workspace(&clean, &sim_arm(), "t", a.path(), "ws").unwrap();
    let wb = nik_plot::workspace(&dirty, &sim_arm(), "t", b.path(), "ws").unwrap();
    check(&wb, b.path(), "ws", (1600, 1400), &["t", "(512)"]);
    assert_eq!(fs::read(&wa.png).unwrap(), fs::read(&wb.png).unwrap());
    assert_eq!(fs::read(&wa.svg).unwrap(), fs::read(&wb.svg).unwrap());

    // A non-finite arm point breaks the arm's line but is not drawn.
    let mut arm = sim_arm();
    arm.insert(1, [f64::NEG_INFINITY; 3]);
    let c = tempfile::tempdir().unwrap();
    let wc = nik_plot::workspace(&clean, &arm, "t", c.path(), "ws").unwrap();
    check(&wc, c.path(), "ws", (1600, 1400), &["t"]);
}

#[test]
fn tracking_draws_legend_and_keeps_equal_aspect() {
    let dir = tempfile::tempdir().unwrap();
    let target = circle(400, 0.0);
    let w = nik_plot::tracking(&target, &target, "circle tracking", dir.path(), "track").unwrap();
    let (img, _) = check(
        &w,
        dir.path(),
        "track",
        (1600, 1400),
        &[
            "circle tracking",
            "target",
            "achieved",
            "start",
            "x [m]",
            "z [m]",
        ],
    );
    // The circle lies in the x-z plane: in the x-z panel (top right) its red
    // outline must be as wide as it is tall, or the axes are not equal.
    let red = img.find(ACHIEVED, (800, 130, 1600, 750));
    assert!(red.len() > 500, "{} red pixels", red.len());
    let (xs, ys): (Vec<u32>, Vec<u32>) = red.iter().copied().unzip();
    let width = xs.iter().max().unwrap() - xs.iter().min().unwrap();
    let height = ys.iter().max().unwrap() - ys.iter().min().unwrap();
    assert!(width > 200, "circle only {width} px wide");
    assert!(
        width.abs_diff(height) <= 2,
        "circle drawn {width} x {height} px"
    );
}

#[test]
fn tracking_skips_non_finite_points_and_rejects_empty_paths() {
    let dir = tempfile::tempdir().unwrap();
    let target = circle(200, 0.0);
    let mut achieved = circle(200, 0.03);
    achieved[50] = [f64::NAN; 3];
    achieved[51][1] = f64::INFINITY;
    let w = nik_plot::tracking(&target, &achieved, "gap", dir.path(), "track").unwrap();
    check(&w, dir.path(), "track", (1600, 1400), &["gap"]);

    let empty = tempfile::tempdir().unwrap();
    for (t, a) in [
        (&[][..], &target[..]),
        (&target[..], &[][..]),
        (&target[..], &[[f64::NAN; 3]; 4][..]),
    ] {
        let err = nik_plot::tracking(t, a, "x", empty.path(), "track").unwrap_err();
        assert!(matches!(err, PlotError::Empty { .. }), "{err}");
        assert!(err.to_string().contains("track.png"), "{err}");
        assert_no_files(empty.path());
    }
}

#[test]
fn empty_or_non_finite_workspace_is_an_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let err = nik_plot::workspace(&[], &sim_arm(), "x", dir.path(), "ws").unwrap_err();
    assert!(matches!(err, PlotError::Empty { .. }), "{err}");
    let err = nik_plot::workspace(
        &[[f64::NAN, 0.0, 0.0], [0.0, 0.0, f64::INFINITY]],
        &[],
        "x",
        dir.path(),
        "ws",
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("none of the 2 workspace points is finite"),
        "{err}"
    );
    assert!(err.to_string().contains("ws.png"), "{err}");
    assert_no_files(dir.path());
}

#[test]
fn lines_writes_log_chart_with_legend_and_skips_bad_values() {
    let dir = tempfile::tempdir().unwrap();
    let mut loss: Vec<(f64, f64)> = (1..=60)
        .map(|e| (e as f64, 0.05 * (-(e as f64) / 10.0).exp() + 2e-4))
        .collect();
    loss[10].1 = f64::NAN;
    loss[20].1 = 0.0; // not drawable on a log axis
    loss[30].1 = -1.0;
    let val: Vec<(f64, f64)> = (1..=60)
        .map(|e| (e as f64, 0.06 * (-(e as f64) / 12.0).exp() + 3e-4))
        .collect();
    let series = [
        Series::new("train loss", loss),
        Series::new("validation loss", val),
    ];
    let w = nik_plot::lines(
        &series,
        "Loss per epoch",
        "epoch",
        "loss",
        true,
        dir.path(),
        "loss",
    )
    .unwrap();
    // Data from 2e-4 to 0.05: the axis runs over whole decades 1e-4 .. 1e-1, labelled alike.
    let (img, _) = check(
        &w,
        dir.path(),
        "loss",
        (1200, 700),
        &[
            "Loss per epoch",
            "epoch",
            "loss",
            "train loss",
            "validation loss",
            "1e-4",
            "1e-3",
            "1e-2",
            "1e-1",
        ],
    );
    // Both curves are drawn in their palette colours (tab10 blue and orange).
    assert!(img.find([31, 119, 180], img.everywhere()).len() > 300);
    assert!(img.find([255, 127, 14], img.everywhere()).len() > 300);
}

#[test]
fn lines_linear_ticks_are_clean() {
    let dir = tempfile::tempdir().unwrap();
    let s = [Series::new(
        "error",
        (0..=100)
            .map(|k| (k as f64 / 100.0, (k as f64 * 0.1).sin() * 0.3))
            .collect(),
    )];
    let w = nik_plot::lines(
        &s,
        "error along the path",
        "s",
        "error [mm]",
        false,
        dir.path(),
        "err",
    )
    .unwrap();
    let (_, svg) = check(
        &w,
        dir.path(),
        "err",
        (1200, 700),
        &["error along the path", "error [mm]", "0.2", "-0.2"],
    );
    let texts = svg_texts(&svg);
    assert!(
        texts.iter().any(|t| t == "0"),
        "zero tick written as 0: {texts:?}"
    );
    assert!(
        !texts.iter().any(|t| t == "-0" || t.contains("0000000")),
        "{texts:?}"
    );
}

#[test]
fn lines_rejects_empty_and_unusable_input() {
    let dir = tempfile::tempdir().unwrap();
    let bad = [
        (vec![], false),
        (vec![Series::new("a", vec![])], false),
        (
            vec![Series::new(
                "a",
                vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)],
            )],
            false,
        ),
        (vec![Series::new("a", vec![(0.0, 0.0), (1.0, -2.0)])], true),
    ];
    for (series, log) in bad {
        let err = nik_plot::lines(&series, "t", "x", "y", log, dir.path(), "l").unwrap_err();
        assert!(matches!(err, PlotError::Empty { .. }), "{err}");
        assert_no_files(dir.path());
    }
}

#[test]
fn line_panels_share_one_x_axis() {
    let dir = tempfile::tempdir().unwrap();
    let epochs = |f: fn(f64) -> f64| {
        (1..=40)
            .map(|e| (e as f64, f(e as f64)))
            .collect::<Vec<_>>()
    };
    let panels = vec![
        (
            "loss".to_owned(),
            vec![
                Series::new("train", epochs(|e| (-e / 8.0).exp())),
                Series::new("validation", epochs(|e| 1.2 * (-e / 9.0).exp())),
            ],
            true,
        ),
        (
            "val joint error [rad]".to_owned(),
            vec![Series::new("MAE", epochs(|e| 0.2 / e))],
            false,
        ),
    ];
    let w = nik_plot::line_panels(&panels, "History", "epoch", dir.path(), "hist").unwrap();
    let (_, svg) = check(
        &w,
        dir.path(),
        "hist",
        (1200, 100 + 64 + 2 * 320),
        &[
            "History",
            "loss",
            "val joint error [rad]",
            "train",
            "validation",
            "MAE",
        ],
    );
    let texts = svg_texts(&svg);
    assert_eq!(
        texts.iter().filter(|t| *t == "epoch").count(),
        1,
        "x label under the bottom panel only"
    );
    // Shared x: the tick "40" is labelled once (bottom panel), not per panel.
    assert_eq!(texts.iter().filter(|t| *t == "40").count(), 1, "{texts:?}");

    let err = nik_plot::line_panels(&[], "t", "x", dir.path(), "p").unwrap_err();
    assert!(matches!(err, PlotError::Empty { .. }));
    let half = vec![
        panels[0].clone(),
        (
            "empty".to_owned(),
            vec![Series::new("a", vec![(1.0, f64::NAN)])],
            false,
        ),
    ];
    let err = nik_plot::line_panels(&half, "t", "x", dir.path(), "p").unwrap_err();
    assert!(err.to_string().contains("\"empty\""), "{err}");
    assert_eq!(
        fs::read_dir(dir.path()).unwrap().count(),
        2,
        "only the first figure's files"
    );
}

fn labels(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| (*s).to_owned()).collect()
}

/// One panel of `values[row][col]`, each cell annotated with `{:.2e}`
/// (non-finite values: "-").
fn one_panel(values: &[Vec<f64>]) -> Vec<HeatPanel> {
    let cells = values
        .iter()
        .map(|row| {
            row.iter()
                .map(|&v| {
                    let text = if v.is_finite() {
                        format!("{v:.2e}")
                    } else {
                        "-".to_owned()
                    };
                    HeatCell::new(v, vec![text])
                })
                .collect()
        })
        .collect();
    vec![HeatPanel {
        title: "panel".to_owned(),
        cells,
    }]
}

/// The opening tag of the SVG `<text>` element whose content is `text`.
fn text_tag<'s>(svg: &'s str, text: &str) -> &'s str {
    let mut rest = svg;
    while let Some(start) = rest.find("<text") {
        let open_end = start + rest[start..].find('>').expect("unterminated <text");
        let close = open_end + rest[open_end..].find("</text>").expect("no </text>");
        if rest[open_end + 1..close].trim() == text {
            return &rest[start..open_end];
        }
        rest = &rest[close + 7..];
    }
    panic!("no <text> {text:?}")
}

#[test]
fn a_heat_panel_on_a_linear_scale_colours_by_value() {
    let dir = tempfile::tempdir().unwrap();
    let rows = labels(&["relu", "tanh", "swish"]);
    let cols = labels(&["mse", "a rather long column label, wider than any cell"]);
    let panels = one_panel(&[vec![0.0, 1.0], vec![0.25, f64::NAN], vec![0.5, 0.75]]);
    let mut fig = HeatPanels::new("val error", &rows, &cols, &panels);
    fig.colour_label = "error [rad]";
    let w = nik_plot::heat_panels(&fig, dir.path(), "hm").unwrap();
    let size = {
        let img = decode(&w.png);
        (img.width, img.height)
    };
    let (img, svg) = check(
        &w,
        dir.path(),
        "hm",
        size,
        &[
            "val error",
            "error [rad]",
            "relu",
            "swish",
            "mse",
            "0.00e0",
            "1.00e0",
            "2.50e-1",
            "7.50e-1",
            "0.2", // colour-bar ticks: plain decimals on a linear scale
            "0.8",
            "-",
        ],
    );
    // Linear scale over [0, 1]: the 0 cell is the first viridis stop, the 1 cell the last,
    // 0.5 the middle one, and the NaN cell is grey.
    for (colour, what) in [
        ([68, 1, 84], "0"),
        ([253, 231, 37], "1"),
        ([33, 145, 140], "0.5"),
        ([205, 205, 205], "NaN"),
    ] {
        // Cells are at least 110 x 80 px; allow for the annotation text and the colour bar.
        assert!(
            img.find(colour, img.everywhere()).len() > 3000,
            "cell for {what} not painted {colour:?}"
        );
    }
    // A column label wider than a cell turns the column labels vertical
    // (all of them, so they line up); row labels stay level.
    let long = "a rather long column label, wider than any cell";
    assert!(
        text_tag(&svg, long).contains("rotate"),
        "{}",
        text_tag(&svg, long)
    );
    assert!(text_tag(&svg, "mse").contains("rotate"));
    assert!(!text_tag(&svg, "relu").contains("rotate"));
}

#[test]
fn extreme_values_neither_panic_nor_hang() {
    let dir = tempfile::tempdir().unwrap();
    let huge = [
        [1e308, 0.0, 0.0],
        [-1e308, 1e-300, 0.0],
        [0.0, 0.0, f64::MAX],
    ];
    // Whatever the outcome, it is a value, not a panic; files come in pairs or not at all.
    let _ = nik_plot::workspace(&huge, &huge, "huge", dir.path(), "ws");
    let _ = nik_plot::tracking(&huge, &huge, "huge", dir.path(), "tr");
    let s = [Series::new(
        "a",
        vec![(-f64::MAX, f64::MAX), (f64::MAX, -f64::MAX), (0.0, 1e-320)],
    )];
    let _ = nik_plot::lines(&s, "huge", "x", "y", false, dir.path(), "l");
    let _ = nik_plot::lines(&s, "huge", "x", "y", true, dir.path(), "ll");
    let rows = labels(&["a"]);
    let cols = labels(&["b", "c"]);
    for (stem, values, log) in [
        ("h", [f64::MAX, -f64::MAX], false),
        ("hl", [f64::MAX, 1e-320], true),
    ] {
        let panels = one_panel(&[values.to_vec()]);
        let mut fig = HeatPanels::new("huge", &rows, &cols, &panels);
        fig.log_colour = log;
        let _ = nik_plot::heat_panels(&fig, dir.path(), stem);
    }
    for stem in ["ws", "tr", "l", "ll", "h", "hl"] {
        let png = dir.path().join(format!("{stem}.png")).exists();
        let svg = dir.path().join(format!("{stem}.svg")).exists();
        assert_eq!(png, svg, "{stem}: one file of the pair");
    }
    // Escaping: markup in a title stays text.
    let w = nik_plot::lines(
        &s[..0]
            .iter()
            .cloned()
            .chain([Series::new("a<b", vec![(0.0, 1.0), (1.0, 2.0)])])
            .collect::<Vec<_>>(),
        "x < y & z",
        "x",
        "y",
        false,
        dir.path(),
        "esc",
    )
    .unwrap();
    let svg = fs::read_to_string(&w.svg).unwrap();
    assert!(
        svg.contains("x &lt; y &amp; z") && svg.contains("a&lt;b"),
        "markup not escaped"
    );
}

#[test]
fn oversized_heat_maps_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cols: Vec<String> = (0..200).map(|c| format!("c{c}")).collect();
    let rows = labels(&["r"]);
    let panels = one_panel(&[vec![1.0; 200]]);
    let err = nik_plot::heat_panels(
        &HeatPanels::new("t", &rows, &cols, &panels),
        dir.path(),
        "h",
    )
    .unwrap_err();
    assert!(err.to_string().contains("more than 12000 px"), "{err}");
    assert_no_files(dir.path());
}

#[test]
fn bad_stems_and_missing_directories_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = [Series::new("a", vec![(0.0, 1.0), (1.0, 2.0)])];
    for stem in ["", "a/b", ".."] {
        let err = nik_plot::lines(&s, "t", "x", "y", false, dir.path(), stem).unwrap_err();
        assert!(matches!(err, PlotError::Invalid { .. }), "{stem:?}: {err}");
    }
    let missing = dir.path().join("no-such-dir");
    let err = nik_plot::lines(&s, "t", "x", "y", false, &missing, "l").unwrap_err();
    assert!(
        matches!(&err, PlotError::Fs(f) if f.kind() == std::io::ErrorKind::NotFound),
        "{err:?}"
    );
    assert!(err.to_string().contains("no-such-dir"), "{err}");
    assert_no_files(dir.path());
}

#[test]
fn rewriting_a_figure_replaces_it_without_leftovers() {
    let dir = tempfile::tempdir().unwrap();
    let s1 = [Series::new("first", vec![(0.0, 1.0), (1.0, 2.0)])];
    let s2 = [Series::new("second", vec![(0.0, 1.0), (1.0, 3.0)])];
    nik_plot::lines(&s1, "t", "x", "y", false, dir.path(), "l").unwrap();
    let w = nik_plot::lines(&s2, "t", "x", "y", false, dir.path(), "l").unwrap();
    let (_, svg) = check(&w, dir.path(), "l", (1200, 700), &["second"]);
    assert!(!svg.contains("first"));
}

fn cell(v: f64, text: &str) -> HeatCell {
    HeatCell::new(v, vec![text.to_owned(), "1.42 mm".to_owned()])
}

#[test]
fn heat_panels_share_one_colour_scale_and_mark_cells() {
    let dir = tempfile::tempdir().unwrap();
    let rows = labels(&["relu", "swish"]);
    let cols = labels(&["mse", "mae"]);
    let mut partial = cell(1e-4, "b10");
    partial.hatched = true;
    partial.lines.push("3/10".to_owned());
    let panels = vec![
        HeatPanel {
            title: "optimizer: a".to_owned(),
            cells: vec![
                vec![cell(1e-6, "a00"), cell(1e-5, "a01")],
                vec![
                    HeatCell::marked(vec!["missing".to_owned()]),
                    cell(1e-5, "a11"),
                ],
            ],
        },
        HeatPanel {
            title: "optimizer: b".to_owned(),
            cells: vec![
                vec![cell(1e-4, "b00"), cell(1e-3, "b01")],
                vec![partial, cell(1e-3, "b11")],
            ],
        },
    ];
    let outlines = [Outline {
        panel: 0,
        row: 0,
        col: 0,
        colour: (230, 30, 30),
        legend: "lowest".to_owned(),
    }];
    let mut fig = HeatPanels::new("two panels", &rows, &cols, &panels);
    fig.row_title = "activation";
    fig.col_title = "loss";
    fig.colour_label = "mean ISE [m²]";
    fig.log_colour = true;
    fig.columns = 2;
    fig.outlines = &outlines;
    fig.hatch_legend = "hatched: incomplete";
    let w = nik_plot::heat_panels(&fig, dir.path(), "hp").unwrap();
    let size = {
        let img = decode(&w.png);
        (img.width, img.height)
    };
    // Side by side: wider than tall.
    assert!(size.0 > size.1 && size.0 > 900, "{size:?}");
    let (img, svg) = check(
        &w,
        dir.path(),
        "hp",
        size,
        &[
            "two panels",
            "optimizer: a",
            "optimizer: b",
            "mean ISE [m²]",
            "missing",
            "3/10",
            "1.42 mm",
            "lowest",
            "hatched: incomplete",
        ],
    );
    // One colour bar, ticks with two significant digits, each once.
    let texts = svg_texts(&svg);
    for t in ["1.0e-6", "1.0e-5", "1.0e-4", "1.0e-3"] {
        assert_eq!(
            texts.iter().filter(|x| *x == t).count(),
            1,
            "{t}: {texts:?}"
        );
    }
    assert_eq!(texts.iter().filter(|x| *x == "activation").count(), 2);
    // Short column labels stay level.
    assert!(!text_tag(&svg, "mse").contains("rotate"));
    // One scale for both panels: only a00 (1e-6) is the darkest colour and
    // only b01, b11 (1e-3) the brightest; per-panel scales would paint two
    // darkest and four brightest cells.
    let count = |c: [u8; 3]| img.find(c, img.everywhere()).len();
    let (dark, bright) = (count([68, 1, 84]), count([253, 231, 37]));
    // A cell is about 110 x 108 px (three lines of text in one of them).
    assert!((3000..15_000).contains(&dark), "darkest: {dark} px");
    assert!((15_000..30_000).contains(&bright), "brightest: {bright} px");
    // 1e-5 sits a third of the way up (two cells), 1e-4 two thirds (one
    // plain cell, one hatched).
    assert!(count([205, 205, 205]) > 3000, "the missing cell is grey");
    assert!(count([230, 30, 30]) > 400, "the outline");
}

#[test]
fn heat_panels_reject_bad_shapes_and_nothing_to_colour() {
    let dir = tempfile::tempdir().unwrap();
    let rows = labels(&["a", "b"]);
    let cols = labels(&["x"]);
    let ok = HeatPanel {
        title: "p".to_owned(),
        cells: vec![vec![cell(1.0, "1")], vec![cell(2.0, "2")]],
    };
    let err = |panels: &[HeatPanel], outlines: &[Outline], log: bool| {
        let mut fig = HeatPanels::new("t", &rows, &cols, panels);
        fig.outlines = outlines;
        fig.log_colour = log;
        nik_plot::heat_panels(&fig, dir.path(), "hp")
            .unwrap_err()
            .to_string()
    };
    assert!(err(&[], &[], false).contains("0 panels"));
    let short = HeatPanel {
        title: "s".to_owned(),
        cells: vec![vec![cell(1.0, "1")]],
    };
    assert!(err(&[ok.clone(), short], &[], false).contains("panel 1 has 1 rows"));
    let wide = HeatPanel {
        title: "w".to_owned(),
        cells: vec![vec![cell(1.0, "1")], vec![cell(1.0, "1"), cell(1.0, "1")]],
    };
    assert!(err(&[wide], &[], false).contains("row 1 has 2 cells"));
    let outside = Outline {
        panel: 1,
        row: 0,
        col: 0,
        colour: (0, 0, 0),
        legend: String::new(),
    };
    assert!(err(std::slice::from_ref(&ok), &[outside], false).contains("outside"));
    let negative = HeatPanel {
        title: "n".to_owned(),
        cells: vec![vec![cell(-1.0, "1")], vec![HeatCell::marked(vec![])]],
    };
    assert!(err(&[negative], &[], true).contains("no finite positive value"));
    assert_no_files(dir.path());
    // A single value still gets a scale.
    let one = HeatPanel {
        title: "o".to_owned(),
        cells: vec![vec![cell(3e-6, "1")], vec![HeatCell::marked(vec![])]],
    };
    let mut fig = HeatPanels::new("t", &rows, &cols, std::slice::from_ref(&one));
    fig.log_colour = true;
    nik_plot::heat_panels(&fig, dir.path(), "hp").unwrap();
}
