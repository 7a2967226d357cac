//! README.md's command examples, run as a new user would type them, so the
//! README cannot drift from the binary (as openrr/k runs its README).
//!
//! Every `nik …` line of every ```bash block is run, in order, in one
//! scratch folder holding a copy of `robots/` (and of nik-collide's Panda
//! fixture and `docs/worlds/`, for `nik check`): the examples build on each
//! other (the dataset feeds `train`, the model feeds `ik` and `eval`). A
//! line that runs for hours or forever (the 640-run grid and its shards, the
//! ROS 2 nodes, the demo, tested with small settings in `cli_more.rs`) is
//! parsed instead: `--help` appended, so clap checks every flag and value
//! it meets. `--json` lines must print one JSON object (`eval`: one per
//! line, a line per path and solver).

mod common;

use std::path::Path;

use common::nik;

const README: &str = include_str!("../../../README.md");

/// Lines that are parsed, not run, and why.
const PARSED_ONLY: &[(&str, &str)] = &[
    (
        "cargo run --release -- demo",
        "the demo, run small in cli_more.rs",
    ),
    (
        "nik search sim --out runs/sim --protocol seed",
        "the full 640-run grid",
    ),
    (
        "nik search sim --out runs/sim --shard 0/4",
        "a 160-run shard",
    ),
    (
        "nik search merge runs/sim",
        "merges the shards of the full grid",
    ),
    ("nik ros2 ", "a ROS 2 node runs until stopped"),
    (
        "ROS_DOMAIN_ID=7 nik ros2 ",
        "a ROS 2 node runs until stopped",
    ),
];

/// Lines that are not nik's: other tools, or nik built another way.
const NOT_NIK: &[&str] = &[
    "scripts/test",
    "ros2 topic pub",
    "cargo build",
    "pip install",
    "python ",
];

/// One example: the words after `nik`, and stdout's redirection target.
#[derive(Debug)]
struct Example {
    line: String,
    args: Vec<String>,
    stdout_to: Option<String>,
    parsed_only: bool,
}

fn examples() -> Vec<Example> {
    let mut out = Vec::new();
    let mut in_bash = false;
    for raw in README.lines() {
        let trimmed = raw.trim();
        if trimmed.starts_with("```") {
            in_bash = !in_bash && trimmed == "```bash";
            continue;
        }
        if !in_bash || trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        // A comment starts at " #" (no nik line quotes a '#').
        let line = match trimmed.find(" #") {
            Some(i) => trimmed[..i].trim_end(),
            None => trimmed,
        };
        if NOT_NIK.iter().any(|p| line.starts_with(p)) {
            continue;
        }
        let parsed_only = PARSED_ONLY.iter().any(|(p, _)| line.starts_with(p));
        let words: Vec<&str> = line.split_whitespace().collect();
        let start = words
            .iter()
            .position(|w| *w == "nik" || *w == "--")
            .unwrap_or_else(|| panic!("README line `{line}` does not run nik"));
        let mut args: Vec<String> = words[start + 1..].iter().map(|s| s.to_string()).collect();
        let mut stdout_to = None;
        if let Some(i) = args.iter().position(|a| a == ">") {
            stdout_to = Some(args[i + 1].clone());
            args.truncate(i);
        }
        out.push(Example {
            line: line.to_string(),
            args,
            stdout_to,
            parsed_only,
        });
    }
    out
}

#[test]
fn the_readme_has_the_examples_this_test_knows() {
    let all = examples();
    assert!(all.len() >= 30, "only {} examples found", all.len());
    for (prefix, why) in PARSED_ONLY {
        assert!(
            all.iter().any(|e| e.line.starts_with(prefix)),
            "README no longer has `{prefix}` ({why}): update PARSED_ONLY"
        );
    }
}

#[test]
fn every_readme_example_runs() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // The robots, and what `nik check`'s examples read: the Panda fixture
    // and the world files.
    for sub in ["robots", "crates/nik-collide/tests/fixtures", "docs/worlds"] {
        common::copy_tree(&root.join(sub), &dir.path().join(sub));
    }
    for example in examples() {
        let mut cmd = nik();
        cmd.current_dir(dir.path()).args(&example.args);
        if example.parsed_only {
            cmd.arg("--help");
        }
        let output = cmd.output().unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            output.status.success(),
            "README example `{}` failed:\n{}{}",
            example.line,
            stdout,
            String::from_utf8_lossy(&output.stderr)
        );
        if example.parsed_only {
            assert!(stdout.contains("Usage"), "`{}`: no help", example.line);
            continue;
        }
        if example.args.iter().any(|a| a == "--json") {
            let lines: Vec<&str> = stdout.lines().filter(|l| !l.trim().is_empty()).collect();
            let one_per_line = example.args.first().is_some_and(|a| a == "eval");
            assert!(
                one_per_line || lines.len() == 1,
                "`{}` printed {} lines: {stdout}",
                example.line,
                lines.len()
            );
            for line in lines {
                let value: serde_json::Value = serde_json::from_str(line)
                    .unwrap_or_else(|e| panic!("`{}` printed no JSON ({e}): {line}", example.line));
                assert!(value.is_object(), "`{}`: {value}", example.line);
            }
        }
        if let Some(file) = &example.stdout_to {
            assert!(!stdout.is_empty(), "`{}` printed nothing", example.line);
            std::fs::write(dir.path().join(file), stdout.as_bytes()).unwrap();
        }
    }
}
