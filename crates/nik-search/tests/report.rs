//! The report: one figure per path, and `summary.md` checked against a
//! constructed table whose answers are known by hand.

use std::path::Path;

use nik_search::fake::FakeRunner;
use nik_search::*;

fn names(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

fn quiet(_: usize, _: usize) {}

/// Width, height and the share of non-white pixels of a PNG, decoded.
fn decode(file: &Path) -> (u32, u32, f64) {
    let f = std::fs::File::open(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    let px = buf.chunks(3);
    let n = px.len() as f64;
    let inked = px.filter(|p| *p != [255, 255, 255]).count() as f64;
    (info.width, info.height, inked / n)
}

/// The text of every `<text>` element of an SVG.
fn svg_texts(file: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(file).unwrap();
    let mut out = Vec::new();
    let mut rest = svg.as_str();
    while let Some(start) = rest.find("<text") {
        let open = start + rest[start..].find('>').unwrap();
        let close = open + rest[open..].find("</text>").unwrap();
        out.push(rest[open + 1..close].trim().to_owned());
        rest = &rest[close + 7..];
    }
    out
}

#[test]
fn report_draws_one_figure_per_path_with_a_panel_per_optimizer() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let spec = SearchSpec {
        robot: "sim".into(),
        optimizers: names(&["sgd", "rmsprop", "adam", "nadam"]),
        activations: names(&["relu", "tanh", "swish"]),
        losses: names(&["mse", "mae", "huber"]),
        repeats: 2,
        base_seed: 1,
        epochs: Some(5),
        extra: serde_json::json!({}),
    };
    let runner = FakeRunner {
        fail_keys: names(&["adam/tanh/mae/r0", "adam/tanh/mae/r1", "sgd/relu/mse/r1"]),
        ..FakeRunner::default()
    };
    run_search(&spec, dir.path(), None, 2, &runner, &quiet).unwrap();
    let r = report(dir.path(), &out).unwrap();
    assert_eq!(r.runs, 4 * 3 * 3 * 2 - 3);
    let drawn: Vec<&str> = r.heatmaps.iter().map(|(p, _)| p.as_str()).collect();
    assert_eq!(drawn, ["circle", "ellipse", "star"]);

    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "heatmap-circle.png",
            "heatmap-circle.svg",
            "heatmap-ellipse.png",
            "heatmap-ellipse.svg",
            "heatmap-star.png",
            "heatmap-star.svg",
            "summary.md"
        ],
        "one figure per path, no per-optimizer maps"
    );
    for (path, w) in &r.heatmaps {
        assert_eq!(w.png, out.join(format!("heatmap-{path}.png")));
        let (width, height, inked) = decode(&w.png);
        // Four panels of 3 x 3 cells, 2 x 2, with a colour bar: well over 1000 px wide.
        assert!(width > 1000 && height > 700, "{width} x {height}");
        assert!(inked > 0.2, "{path}: only {inked} of the pixels drawn");
        let texts = svg_texts(&w.svg);
        for opt in &spec.optimizers {
            let t = format!("optimizer: {opt}");
            assert_eq!(texts.iter().filter(|x| **x == t).count(), 1, "{t}");
        }
        // Cells: two lines each, the mean ISE and mean error; one panel's
        // configuration failed in every repeat, one has half its repeats.
        let mm = texts.iter().filter(|t| t.ends_with(" mm")).count();
        assert_eq!(mm, 4 * 3 * 3 - 1, "{path}: {texts:?}");
        assert!(texts.contains(&"failed".to_string()), "{texts:?}");
        assert!(texts.contains(&"1/2".to_string()), "{texts:?}");
        // The fake's ISE spans decades: colour-bar ticks are powers of ten
        // with two significant digits, never long decimals.
        let decades = texts
            .iter()
            .filter(|t| {
                t.strip_prefix("1.0e-")
                    .is_some_and(|e| e.parse::<u32>().is_ok())
            })
            .count();
        assert!(decades >= 3, "{texts:?}");
        assert!(!texts.iter().any(|t| t.starts_with("0.0000")), "{texts:?}");
    }
}

/// Paths of the constructed table and its grid.
const PATHS: [&str; 3] = ["circle", "ellipse", "star"];
const OPTS: [&str; 3] = ["sgd", "adam", "nadam"];
const ACTS: [&str; 2] = ["relu", "swish"];
const LOSSES: [&str; 3] = ["mse", "mae", "log_cosh"];

/// ISE of repeat 0 (repeat 1 has twice it: mean 1.5x, std x / sqrt 2):
/// 1e-5 * (2 + the configuration's index in the grid), except the best
/// configuration of each path and the seed's choice for the ellipse.
fn base_ise(o: &str, a: &str, l: &str, path: &str) -> f64 {
    match (path, o, a, l) {
        ("circle", "adam", "swish", "mse") => 1e-7, // the seed's choice, best here
        ("ellipse", "sgd", "swish", "mae") => 2e-7, // best
        ("ellipse", "nadam", "swish", "mae") => 5e-7, // the seed's choice, second
        ("star", "nadam", "relu", "mse") => 3e-7,   // best; the seed's is 11th
        _ => {
            let i = OPTS.iter().position(|x| *x == o).unwrap();
            let j = ACTS.iter().position(|x| *x == a).unwrap();
            let k = LOSSES.iter().position(|x| *x == l).unwrap();
            1e-5 * (2 + (i * 2 + j) * 3 + k) as f64
        }
    }
}

/// A search directory holding a hand-made table: sgd/relu/mae has no
/// result (missing), nadam/swish/log_cosh failed twice (failed),
/// adam/relu/mse has one of two repeats, sgd/swish/mse diverged on the star
/// in repeat 1. Every run trains 40 epochs in 2 s, except
/// nadam/relu/mse/r0 (170 epochs, 35 s) and sgd/relu/mse/r1 (10, 0.5 s).
fn constructed(dir: &Path) {
    let spec = SearchSpec {
        robot: "sim".into(),
        optimizers: names(&OPTS),
        activations: names(&ACTS),
        losses: names(&LOSSES),
        repeats: 2,
        base_seed: 0,
        epochs: Some(170),
        extra: serde_json::json!({
            "protocol": "seed", "lr": 0.001, "schedule": "constant",
            "robot_definition": {"name": "sim", "joints": [[0.0, 1.0], [2.0, 3.0]]}
        }),
    };
    let text = serde_json::to_string_pretty(&spec).unwrap();
    std::fs::write(dir.join(SPEC_FILE), text).unwrap();
    let mut rows = Vec::new();
    for o in OPTS {
        for a in ACTS {
            for l in LOSSES {
                for repeat in 0..2 {
                    let key = format!("{o}/{a}/{l}/r{repeat}");
                    let skip = ["sgd/relu/mae/", "nadam/swish/log_cosh/", "adam/relu/mse/r1"];
                    if skip.iter().any(|s| key.starts_with(s)) {
                        continue;
                    }
                    let paths = PATHS
                        .iter()
                        .map(|p| {
                            let mut ise = base_ise(o, a, l, p) * (1 + repeat) as f64;
                            if key == "sgd/swish/mse/r1" && *p == "star" {
                                ise = f64::NAN;
                            }
                            PathMetrics {
                                ise,
                                rmse_mm: 1.0,
                                mean_mm: 1.0 + repeat as f64,
                                max_mm: 4.0 + 2.0 * repeat as f64,
                                success_1mm: 0.5,
                                max_step_rad: 0.01,
                            }
                        })
                        .collect();
                    let (epochs, train_seconds) = match key.as_str() {
                        "nadam/relu/mse/r0" => (170, 35.0),
                        "sgd/relu/mse/r1" => (10, 0.5),
                        _ => (40, 2.0),
                    };
                    rows.push(Row {
                        key,
                        optimizer: o.into(),
                        activation: a.into(),
                        loss: l.into(),
                        repeat,
                        seed: run_seed(0, repeat),
                        outcome: RunOutcome {
                            epochs,
                            train_seconds,
                            final_train_loss: 1e-3,
                            final_val_loss: 1e-3,
                            val_mae_rad: 1e-3,
                            paths,
                        },
                    });
                }
            }
        }
    }
    let table = Table {
        paths: names(&PATHS),
        rows,
    };
    table.write(&dir.join("results.csv")).unwrap();
    std::fs::write(
        dir.join("failures.csv"),
        "key,message\nnadam/swish/log_cosh/r0,diverged\nnadam/swish/log_cosh/r1,\"loss = NaN, stopped\"\n",
    )
    .unwrap();
}

fn assert_line(md: &str, line: &str) {
    assert!(md.lines().any(|l| l == line), "no line\n{line}\nin\n{md}");
}

#[test]
fn summary_has_table_4_1_the_seeds_choices_epochs_time_and_gaps() {
    let dir = tempfile::tempdir().unwrap();
    constructed(dir.path());
    let out = dir.path().join("report");
    let r = report(dir.path(), &out).unwrap();
    assert_eq!(r.runs, 31);
    let md = std::fs::read_to_string(&r.summary_md).unwrap();

    // Table 4.1 of this search: mean ± std over repeats, mean and max error, epochs.
    let best: Vec<(&str, &str, &str, &str)> = r
        .best
        .iter()
        .map(|b| (&*b.path, &*b.optimizer, &*b.activation, &*b.loss))
        .collect();
    assert_eq!(
        best,
        [
            ("circle", "adam", "swish", "mse"),
            ("ellipse", "sgd", "swish", "mae"),
            ("star", "nadam", "relu", "mse")
        ]
    );
    for line in [
        "| circle | adam | swish | mse | 1.500e-7 ± 7.071e-8 | 1.50 | 5.00 | 40.0 | 2 | adam/swish/mse |",
        "| ellipse | sgd | swish | mae | 3.000e-7 ± 1.414e-7 | 1.50 | 5.00 | 40.0 | 2 | nadam/swish/mae |",
        "| star | nadam | relu | mse | 4.500e-7 ± 2.121e-7 | 1.50 | 5.00 | 105 | 2 | adam/swish/log_cosh |",
    ] {
        assert_line(&md, line);
    }
    // The seed's Table 4.1 (SPEC 3), ranked here among the 16 configurations with results.
    for line in [
        "| circle | adam | swish | mse | 1 of 16 | 1.500e-7 ± 7.071e-8 | 1.50 | 5.00 | 2 | 1.00 |",
        "| ellipse | nadam | swish | mae | 2 of 16 | 7.500e-7 ± 3.536e-7 | 1.50 | 5.00 | 2 | 2.50 |",
        "| star | adam | swish | log_cosh | 11 of 16 | 1.950e-4 ± 9.192e-5 | 1.50 | 5.00 | 2 | 433 |",
    ] {
        assert_line(&md, line);
    }
    let ranks: Vec<Option<usize>> = r.seed.iter().map(|s| s.rank).collect();
    assert_eq!(ranks, [Some(1), Some(2), Some(11)]);

    // Epochs and wall time over the 31 runs.
    let s = &r.run_stats;
    assert_eq!((s.runs, s.epochs_min, s.epochs_max), (31, 10, 170));
    assert!((s.epochs_mean - 1340.0 / 31.0).abs() < 1e-12);
    assert!((s.seconds_total - 93.5).abs() < 1e-12);
    assert_eq!(
        (s.seconds_median, s.seconds_min, s.seconds_max),
        (2.0, 0.5, 35.0)
    );
    assert_line(
        &md,
        "- epochs run (at most 170): mean 43.2, min–max 10–170, over 31 runs",
    );
    assert_line(
        &md,
        "- wall time per run (train_seconds): mean 3.02 s, median 2.00 s, min–max 0.500–35.0 s; total 93.50 s (0.0260 h)",
    );

    // The training settings from search.json's `extra`, nested values left out.
    for line in [
        "- protocol: seed",
        "- lr: 0.001",
        "- schedule: constant",
        "- not shown (nested): robot_definition",
    ] {
        assert_line(&md, line);
    }
    assert!(
        !md.contains("joints"),
        "the robot definition is not printed"
    );

    // Missing, failed and partial configurations.
    for line in [
        "| sgd | relu | mae | 0/2 | 0 | missing |",
        "| adam | relu | mse | 1/2 | 0 | partial |",
        "| nadam | swish | log_cosh | 0/2 | 2 | failed |",
    ] {
        assert_line(&md, line);
    }
    assert_eq!(r.incomplete.len(), 3);

    // The ranking: every configuration with a result once, mean epochs per configuration.
    let ranked: Vec<&str> = md
        .lines()
        .filter(|l| {
            l.split('|')
                .nth(1)
                .is_some_and(|c| c.trim().parse::<usize>().is_ok())
        })
        .collect();
    assert_eq!(ranked.len(), 16, "{md}");
    assert!(
        ranked
            .iter()
            .any(|l| l.starts_with("| ") && l.contains("| nadam | relu | mse | 2 | 105 | 18.5 |")),
        "{ranked:#?}"
    );
    assert!(
        ranked
            .iter()
            .any(|l| l.contains("| adam | relu | mse | 1/2 |"))
    );

    // The figures mark the same gaps: grey hatched cells with their reason.
    let texts = |path: &str| svg_texts(&out.join(format!("heatmap-{path}.svg")));
    let circle = texts("circle");
    for t in ["missing", "failed", "1/2", "0/2", "1.5e-7", "1.50 mm"] {
        assert!(circle.iter().any(|x| x == t), "{t} not in {circle:?}");
    }
    assert!(!circle.iter().any(|x| x == "diverged"), "{circle:?}");
    let star = texts("star");
    assert!(star.iter().any(|x| x == "diverged"), "{star:?}");
    assert!(
        star.iter().any(|x| x == "1/2"),
        "one of two repeats diverged"
    );
}

#[test]
fn report_without_a_seed_path_or_spec_still_writes() {
    // Other path names than the seed's, no search.json: no seed table, labels from the rows.
    let dir = tempfile::tempdir().unwrap();
    let runner = FakeRunner {
        paths: names(&["line"]),
        ..FakeRunner::default()
    };
    let spec = SearchSpec {
        robot: "sim".into(),
        optimizers: names(&["adam"]),
        activations: names(&["relu", "swish"]),
        losses: names(&["mse"]),
        repeats: 1,
        base_seed: 0,
        epochs: None,
        extra: serde_json::Value::Null,
    };
    run_search(&spec, dir.path(), None, 1, &runner, &quiet).unwrap();
    std::fs::remove_file(dir.path().join(SPEC_FILE)).unwrap();
    let r = report(dir.path(), &dir.path().join("out")).unwrap();
    assert!(r.seed.is_empty());
    assert_eq!(r.heatmaps.len(), 1);
    let md = std::fs::read_to_string(&r.summary_md).unwrap();
    assert!(!md.contains("The seed's Table 4.1 in this grid"), "{md}");
    assert!(!md.contains("Incomplete"), "{md}");
    assert!(md.contains("| line | adam |"), "{md}");
}

#[test]
fn a_corrupt_spec_is_refused_before_the_report_folder_is_made() {
    let dir = tempfile::tempdir().unwrap();
    let spec = SearchSpec {
        robot: "sim".into(),
        optimizers: names(&["adam"]),
        activations: names(&["relu"]),
        losses: names(&["mse"]),
        repeats: 1,
        base_seed: 0,
        epochs: None,
        extra: serde_json::Value::Null,
    };
    run_search(&spec, dir.path(), None, 1, &FakeRunner::default(), &quiet).unwrap();
    for corrupt in [&b"{"[..], b"", b"\xff\xfe"] {
        std::fs::write(dir.path().join(SPEC_FILE), corrupt).unwrap();
        let out = dir.path().join("out");
        let e = report(dir.path(), &out).unwrap_err().to_string();
        assert!(e.contains(SPEC_FILE), "{e}");
        assert!(!out.exists(), "a refused report left {}", out.display());
    }
}
