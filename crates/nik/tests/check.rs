//! `nik check`: one configuration and batches on the real Panda
//! (example-robot-data's collision meshes and SRDF, nik-collide's
//! fixtures), the world file of docs/worlds, and bad inputs refused by
//! name. The verdicts themselves are checked against coal in
//! nik-collide's tests.

mod common;

use common::{json_of, nik, repo_file};
use predicates::str::contains;

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// The Panda's `ready` pose (its SRDF's default group state).
const READY: [f64; 7] = [
    0.0,
    -FRAC_PI_4,
    0.0,
    -3.0 * FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    FRAC_PI_4,
];

fn panda() -> String {
    repo_file(
        "crates/nik-collide/tests/fixtures/example-robot-data/robots/panda_description/urdf/panda.urdf",
    )
}

fn srdf() -> String {
    repo_file(
        "crates/nik-collide/tests/fixtures/example-robot-data/robots/panda_description/srdf/panda.srdf",
    )
}

fn args(q: &[f64]) -> Vec<String> {
    q.iter().map(|v| format!("{v}")).collect()
}

/// `nik check PANDA --tip panda_hand_tcp --srdf PANDA.srdf --json -- q…`
fn verdict_cmd(q: &[f64]) -> assert_cmd::Command {
    let mut cmd = nik();
    cmd.args([
        "check",
        &panda(),
        "--tip",
        "panda_hand_tcp",
        "--srdf",
        &srdf(),
        "--json",
        "--",
    ])
    .args(args(q));
    cmd
}

#[test]
fn one_configuration_gives_the_verdict_and_exits_zero_either_way() {
    let urdf = panda();
    let free = json_of(&mut verdict_cmd(&READY));
    assert_eq!(free["in_collision"], false, "{free}");
    assert!(free["min_distance_m"].as_f64().unwrap() > 0.005, "{free}");
    assert_eq!(free["closest_pair"].as_array().unwrap().len(), 2);
    assert_eq!(free["margin_m"], 0.005);
    // A ball where the hand's tool point is: a collision with the world,
    // still exit status 0. Negative values parse without `--` too.
    let dir = tempfile::tempdir().unwrap();
    let tcp = json_of(
        nik()
            .args(["fk", &urdf, "--tip", "panda_hand_tcp", "--json"])
            .args(args(&READY)),
    );
    let p = common::vec_of(&tcp["position"]);
    let world = dir.path().join("ball.toml");
    std::fs::write(
        &world,
        format!(
            "[[object]]\nname = \"ball\"\nshape = \"sphere\"\nradius = 0.03\nposition = [{}, {}, {}]\n",
            p[0], p[1], p[2]
        ),
    )
    .unwrap();
    let world = world.display().to_string();
    let hit = json_of(
        nik()
            .args([
                "check",
                &urdf,
                "--tip",
                "panda_hand_tcp",
                "--world",
                &world,
                "--json",
            ])
            .args(args(&READY)),
    );
    assert_eq!(hit["in_collision"], true, "{hit}");
    assert!(hit["min_distance_m"].as_f64().unwrap() < 0.0, "{hit}");
    let colliding = hit["colliding"].as_array().unwrap();
    assert!(colliding.iter().all(|p| p[1] == "ball"), "{hit}");
    // Text form names the pairs.
    nik()
        .args(["check", &urdf, "--tip", "panda_hand_tcp", "--world", &world])
        .args(args(&READY))
        .assert()
        .success()
        .stdout(contains("in collision (margin 0.005 m)").and(contains("– ball")));
    // The first value negative, no `--`.
    let mut q = READY;
    q[0] = -0.3;
    nik()
        .args(["check", &urdf, "--tip", "panda_hand_tcp"])
        .args(args(&q))
        .assert()
        .success()
        .stdout(contains("smallest distance"));
}

use predicates::prelude::PredicateBooleanExt;

#[test]
fn a_batch_writes_one_row_per_configuration_or_nothing() {
    let urdf = panda();
    let dir = tempfile::tempdir().unwrap();
    let joints = dir.path().join("joints.csv");
    let out = dir.path().join("verdicts.csv");
    let mut folded = READY;
    folded[3] = -0.1; // elbow stretched, wrist folded back
    folded[5] = 3.7;
    let rows = [READY, folded];
    let text: String = std::iter::once("q1,q2,q3,q4,q5,q6,q7".to_string())
        .chain(rows.iter().map(|r| args(r).join(",")))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&joints, &text).unwrap();
    let (j, o) = (joints.display().to_string(), out.display().to_string());
    let summary = json_of(nik().args([
        "check",
        &urdf,
        "--tip",
        "panda_hand_tcp",
        "--srdf",
        &srdf(),
        "--joints",
        &j,
        "--out",
        &o,
        "--json",
    ]));
    assert_eq!(summary["n"], 2);
    let written = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = written.lines().collect();
    assert_eq!(lines[0], "in_collision,min_distance_m,pair");
    assert_eq!(lines.len(), 3, "{written}");
    // Each row is the single form's verdict.
    for (row, q) in lines[1..].iter().zip(&rows) {
        let one = json_of(&mut verdict_cmd(q));
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[0], one["in_collision"].to_string(), "{row} {one}");
        let d: f64 = cells[1].parse().unwrap();
        assert!((d - one["min_distance_m"].as_f64().unwrap()).abs() < 1e-12);
        let pair = one["closest_pair"].as_array().unwrap();
        assert_eq!(
            cells[2],
            format!(
                "{}|{}",
                pair[0].as_str().unwrap(),
                pair[1].as_str().unwrap()
            )
        );
    }
    // A bad row: refused by row and column, the old output untouched.
    std::fs::write(&joints, format!("{text}\n0,0,0,nan,0,0,0\n")).unwrap();
    let batch = |out: &str| {
        let mut cmd = nik();
        let flags = ["--tip", "panda_hand_tcp", "--joints", &j, "--out", out];
        cmd.args(["check", &urdf]).args(flags);
        cmd
    };
    batch(&o)
        .assert()
        .failure()
        .stderr(contains("row 3, column `q4`: `nan` is not a finite number"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), written);
    // The input is never the output.
    batch(&j).assert().failure();
}

#[test]
fn bad_robots_scenes_srdfs_meshes_and_values_are_refused_by_name() {
    let urdf = panda();
    let dir = tempfile::tempdir().unwrap();
    let file = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let q = args(&READY);
    let refused = |extra: &[&str], q: &[String], want: &str| {
        nik()
            .args(["check", &urdf, "--tip", "panda_hand_tcp"])
            .args(extra)
            .arg("--")
            .args(q)
            .assert()
            .failure()
            .stderr(contains(want));
    };
    let nan_world = file(
        "nan.toml",
        "[[object]]\nshape = \"box\"\nsize = [1, 1, 1]\nposition = [0, nan, 0]\n",
    );
    refused(
        &["--world", &nan_world],
        &q,
        "object 1 (`box-1`): `position`",
    );
    let neg = file("neg.toml", "[[object]]\nshape = \"sphere\"\nradius = -1\n");
    refused(&["--world", &neg], &q, "`radius` = -1: must be positive");
    let cone = file("cone.toml", "[[object]]\nshape = \"cone\"\nradius = 1\n");
    refused(&["--world", &cone], &q, "unknown variant `cone`");
    let mesh = file(
        "mesh.toml",
        "[[object]]\nname = \"fixture\"\nshape = \"mesh\"\nfile = \"gone.stl\"\n",
    );
    refused(
        &["--world", &mesh],
        &q,
        "object 1 (`fixture`): `file`: cannot load mesh",
    );
    let bad_srdf = file(
        "bad.srdf",
        "<robot name=\"panda\">\n<disable_collisions link1=\"panda_link1\" link2=\"panda_elbow\"/>\n</robot>\n",
    );
    refused(
        &["--srdf", &bad_srdf],
        &q,
        "line 2: `link2` = \"panda_elbow\": the URDF has no link",
    );
    let broken = file("broken.srdf", "<robot><disable_collisions link1=\"a\"");
    refused(&["--srdf", &broken], &q, "SRDF file");
    refused(
        &["--collision-margin", "-0.01"],
        &q,
        "collision margin -0.01",
    );
    refused(&["--collision-margin", "nan"], &q, "collision margin NaN");
    refused(&[], &q[..6], "has 7 joints");
    let mut bad = q.clone();
    bad[2] = "inf".into();
    refused(&[], &bad, "not a finite joint value");
    // A mesh the URDF names but that is gone: the link and the path.
    let text = std::fs::read_to_string(&urdf).unwrap().replace(
        "meshes/collision/link3.stl",
        "meshes/collision/link3-gone.stl",
    );
    let moved = std::path::Path::new(&urdf).with_file_name("gone-mesh.urdf");
    // Written beside the fixture (package:// resolves through the folders
    // above it), removed at the end.
    std::fs::write(&moved, text).unwrap();
    let out = nik()
        .args([
            "check",
            moved.to_str().unwrap(),
            "--tip",
            "panda_hand_tcp",
            "--",
        ])
        .args(&q)
        .output()
        .unwrap();
    std::fs::remove_file(&moved).unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("link `panda_link3`") && err.contains("package `example-robot-data`")
            || err.contains("link3-gone.stl"),
        "{err}"
    );
    // A DH robot has no collision geometry.
    nik()
        .args(["check", "sim", "0", "1", "1"])
        .assert()
        .failure()
        .stderr(contains("needs a URDF robot"));
}
