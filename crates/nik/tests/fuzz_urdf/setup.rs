//! The fixtures every case may use, made once, and the search arguments.

use super::*;

// --- Fixtures ----------------------------------------------------------------

/// The inputs every case may use, made once: the six-axis arm, its pose
/// dataset, a pose network with a cold-start table, one without, a
/// position network, sim's dataset and network, and a finished search.
pub(crate) fn fixtures() -> Fixtures {
    let fix = Fixtures::new();
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    std::fs::copy(robots.join("six-axis.urdf"), fix.root.join("six-axis.urdf")).unwrap();
    // nik check's: the Panda of example-robot-data and a world.
    common::copy_tree(
        &robots.join("../crates/nik-collide/tests/fixtures/example-robot-data"),
        &fix.root.join("example-robot-data"),
    );
    std::fs::copy(
        robots.join("../docs/worlds/table-two-boxes.toml"),
        fix.root.join("table-two-boxes.toml"),
    )
    .unwrap();
    let six = "six-axis.urdf";
    fix.run(&[
        "dataset",
        six,
        "--random",
        "2000",
        "--samples",
        "2",
        "--pose",
        "--seed",
        "4",
        "--out",
        "six-pose.csv",
    ]);
    fix.run(&[
        "train",
        six,
        "--data",
        "six-pose.csv",
        "--epochs",
        "2",
        "--hidden",
        "32,32",
        "-q",
        "--cold-start",
        "--cold-start-rows",
        "4096",
        "--out",
        "pose.nikm",
    ]);
    fix.run(&[
        "train",
        six,
        "--data",
        "six-pose.csv",
        "--epochs",
        "1",
        "--hidden",
        "8",
        "-q",
        "--out",
        "pose-nocold.nikm",
    ]);
    fix.run(&[
        "dataset",
        six,
        "--random",
        "500",
        "--samples",
        "1",
        "--out",
        "six.csv",
    ]);
    fix.run(&[
        "train", six, "--data", "six.csv", "--epochs", "2", "--hidden", "8", "-q", "--out",
        "six.nikm",
    ]);
    fix.run(&[
        "dataset",
        "sim",
        "--grid",
        "5",
        "--samples",
        "2",
        "--out",
        "sim.parquet",
    ]);
    fix.run(&[
        "train",
        "sim",
        "--data",
        "sim.parquet",
        "--epochs",
        "2",
        "--hidden",
        "8",
        "-q",
        "--out",
        "sim.nikm",
    ]);
    fix.run(&["path", "sim", "star", "--out", "star.csv"]);
    let urdf = fix.output(&["robot", "show", "sim", "--urdf"]);
    std::fs::write(fix.root.join("sim.urdf"), urdf).unwrap();
    let mut search = vec!["search"];
    search.extend(SEARCH_ARGS);
    search.extend(["--out", "search"]);
    fix.run(&search);
    // A cold-start table is a tensor of f32 joints: a copy to patch.
    let pose = std::fs::read(fix.root.join("pose.nikm")).unwrap();
    assert!(
        cold_table(&pose).is_some(),
        "pose.nikm has a cold-start table"
    );
    fix
}

/// The settings of the fixture's search (and of the cases resuming it).
pub(crate) const SEARCH_ARGS: &[&str] = &[
    "sim",
    "--optimizers",
    "adam",
    "--activations",
    "tanh",
    "--losses",
    "mse",
    "--repeats",
    "1",
    "--epochs",
    "1",
    "--grid",
    "3",
    "--samples",
    "1",
    "--hidden",
    "4",
    "--jobs",
    "1",
    "-q",
];

/// The byte range of the `cold_start.joints` tensor in a safetensors file.
pub(crate) fn cold_table(bytes: &[u8]) -> Option<std::ops::Range<usize>> {
    let n = u64::from_le_bytes(bytes.get(..8)?.try_into().ok()?) as usize;
    let header: serde_json::Value = serde_json::from_slice(bytes.get(8..8 + n)?).ok()?;
    let off = header.get("cold_start.joints")?.get("data_offsets")?;
    let (s, e) = (off[0].as_u64()? as usize, off[1].as_u64()? as usize);
    Some(8 + n + s..8 + n + e)
}
