//! Extreme values, oversized heat maps, bad stems and missing directories,
//! and rewriting a figure.

use super::heat::{labels, one_panel};
use super::*;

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
