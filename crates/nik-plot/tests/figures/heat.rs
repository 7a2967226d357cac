//! Heat panels: linear colour scales, one shared scale, marked cells and bad
//! shapes.

use super::*;

pub(crate) fn labels(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| (*s).to_owned()).collect()
}

/// One panel of `values[row][col]`, each cell annotated with `{:.2e}`
/// (non-finite values: "-").
pub(crate) fn one_panel(values: &[Vec<f64>]) -> Vec<HeatPanel> {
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
