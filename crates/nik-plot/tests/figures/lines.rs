//! Line charts: log and linear axes, legends, bad values, shared x axes.

use super::*;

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
