//! Help texts tell the truth: every solver of the registry appears in
//! every text that lists solvers, and every command whose usage takes a
//! ROBOT says it takes a URDF file too — and does.

mod common;

use common::{nik, repo_file, stdout_of};
use nik_infer::SolverKind;

fn help(args: &[&str]) -> String {
    let mut all: Vec<&str> = args.to_vec();
    all.push("--help");
    stdout_of(nik().args(&all))
}

/// The subcommands of `nik ARGS`, from its help's command list.
fn subcommands(args: &[&str]) -> Vec<String> {
    let text = help(args);
    let Some((_, list)) = text.split_once("Commands:\n") else {
        return Vec::new();
    };
    list.lines()
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect()
}

/// Every command path of nik (`["robot"]`, `["robot", "show"]`, `["ik"]`, …).
fn commands() -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut todo = vec![Vec::<String>::new()];
    while let Some(path) = todo.pop() {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        for s in subcommands(&args) {
            let mut next = path.clone();
            next.push(s);
            todo.push(next);
        }
        if !path.is_empty() {
            out.push(path);
        }
    }
    out.sort();
    out
}

#[test]
fn every_solver_is_in_every_text_that_lists_solvers() {
    let urdf = repo_file("robots/six-axis.urdf");
    let texts = [
        ("nik ik --help", help(&["ik"]), true),
        ("nik eval --help", help(&["eval"]), true),
        (
            "nik robot show sim",
            stdout_of(nik().args(["robot", "show", "sim"])),
            true,
        ),
        // No closed form for a six-joint arm: every other solver.
        (
            "nik robot show URDF",
            stdout_of(nik().args(["robot", "show", &urdf])),
            false,
        ),
    ];
    for (what, text, analytic) in &texts {
        for kind in SolverKind::ALL {
            if kind == SolverKind::Analytic && !analytic {
                assert!(
                    !text.contains("\n  analytic "),
                    "{what} lists analytic:\n{text}"
                );
                continue;
            }
            assert!(text.contains(kind.name()), "{what} lacks {kind}:\n{text}");
        }
    }
    let v: serde_json::Value =
        serde_json::from_str(&stdout_of(nik().args(["robot", "show", &urdf, "--json"]))).unwrap();
    let names: Vec<&str> = v["solvers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    let want: Vec<&str> = SolverKind::ALL
        .iter()
        .filter(|k| **k != SolverKind::Analytic)
        .map(|k| k.name())
        .collect();
    assert_eq!(names, want);
}

#[test]
fn nik_help_tells_the_truth_about_urdf_robots() {
    let top = help(&[]);
    assert!(top.contains("or a URDF file (`.urdf`"), "{top}");
    assert!(
        top.contains("every command that takes a robot takes all three"),
        "{top}"
    );
    // Every command whose usage has a ROBOT says a URDF file is one.
    let takes_robot: Vec<Vec<String>> = commands()
        .into_iter()
        .filter(|path| {
            let args: Vec<&str> = path.iter().map(String::as_str).collect();
            let text = help(&args);
            let usage = text.lines().find(|l| l.starts_with("Usage:")).unwrap_or("");
            let takes = ["<ROBOT>", "[ROBOT]", "<ROBOT|"]
                .iter()
                .any(|form| usage.contains(form));
            if takes {
                assert!(
                    text.contains("URDF file (`.urdf`)") && text.contains("--tip <LINK>"),
                    "nik {} --help does not say ROBOT may be a URDF file:\n{text}",
                    path.join(" ")
                );
            }
            takes
        })
        .collect();
    for want in [
        "robot show",
        "fk",
        "ik",
        "dataset",
        "train",
        "path",
        "eval",
        "search",
        "ros2 ik",
        "ros2 draw",
        "ros2 mock-arm",
    ] {
        assert!(
            takes_robot.iter().any(|p| p.join(" ") == want),
            "`nik {want}` should take ROBOT: {takes_robot:?}"
        );
    }
    // And they do: the quick ones, on a URDF arm.
    let urdf = repo_file("robots/six-axis.urdf");
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).display().to_string();
    stdout_of(nik().args(["fk", &urdf, "0", "0", "0", "0", "0", "0"]));
    stdout_of(nik().args(["ik", &urdf, "--target", "0.4,0.1,0.4"]));
    stdout_of(nik().args(["dataset", &urdf, "--random", "50", "--out", &out("d.csv")]));
    stdout_of(nik().args(["path", &urdf, "circle", "--out", &out("c.csv")]));
}
