//! The pinned cases: one per known finding of issue 22.

use super::arms::{inside, joined};
use super::picks::{quat, six_axis_robot};
use super::setup::cold_table;
use super::*;

// --- Pinned cases: one per known finding -------------------------------------

/// A one-joint URDF around `joint` (XML of `<joint>` elements and extra
/// links).
fn tiny_urdf(links: &[&str], joints: &str) -> String {
    let mut t = String::from("<?xml version=\"1.0\"?>\n<robot name=\"tiny\">\n");
    for l in links {
        let _ = writeln!(t, "  <link name=\"{l}\"/>");
    }
    t.push_str(joints);
    t.push_str("</robot>\n");
    t
}

fn revolute(name: &str, parent: &str, child: &str, origin: &str, axis: &str) -> String {
    format!(
        "  <joint name=\"{name}\" type=\"revolute\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    <origin {origin}/>\n    <axis xyz=\"{axis}\"/>\n    <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>\n  </joint>\n"
    )
}

/// The known findings of issue 22 as fixed cases, so that the fixed corpus
/// guards each of them whatever the seed draws.
pub(crate) fn pinned(fix: &Fixtures, root: &Path) -> Vec<Case> {
    let mut rng = Rng(7);
    let mut cases = Vec::new();
    let six = six_axis_robot(fix);
    let base = |j: &str| revolute(j, "world", "l1", "xyz=\"0 0 0.1\" rpy=\"0 0 0\"", "0 0 1");
    let mut add = |label: &str, hostile: usize, f: &mut dyn FnMut(&mut Builder)| {
        let mut b = Builder::pinned(label, hostile, &mut rng, fix, root);
        f(&mut b);
        let i = cases.len();
        cases.push(b.finish(i));
    };
    // Batch --solver net: every row's `converged` is FK's verdict (it once
    // reported success_rate 1.0 with residuals of centimetres).
    add("batch-net-position", 0, &mut |b| {
        let out = b.dir.join("answers.csv").display().to_string();
        b.args.extend(
            [
                "ik",
                "sim",
                "--model",
                &b.fix.file("sim.nikm"),
                "--solver",
                "net",
                "--targets",
                &b.fix.file("star.csv"),
                "--out",
                &out,
                "--json",
            ]
            .map(String::from),
        );
        b.json = true;
    });
    add("batch-net-pose", 0, &mut |b| {
        let mut r = Rng(11);
        let lim: Vec<(f64, f64)> = six.limits().collect();
        let mut text = String::from("x,y,z,qx,qy,qz,qw,q1_in,q2_in,q3_in,q4_in,q5_in,q6_in\n");
        for _ in 0..40 {
            let q = inside(&mut r, &lim);
            let p = six.fk_pose(&q).unwrap();
            let start: Vec<f64> = q
                .iter()
                .zip(&lim)
                .map(|(&v, &(lo, hi))| (v + r.range(-0.3, 0.3)).clamp(lo, hi))
                .collect();
            let row: Vec<f64> = p
                .translation
                .iter()
                .chain(quat(&p).iter())
                .chain(start.iter())
                .copied()
                .collect();
            text.push_str(&joined(&row));
            text.push('\n');
        }
        let targets = b.write("poses.csv", text);
        let out = b.dir.join("answers.csv").display().to_string();
        let model = b.fix.file("pose.nikm");
        b.args.extend(
            [
                "ik",
                &b.fix.file("six-axis.urdf"),
                "--model",
                &model,
                "--solver",
                "net",
                "--targets",
                &targets,
                "--out",
                &out,
                "--json",
            ]
            .map(String::from),
        );
        b.json = true;
    });
    // A joint cycle with the base inside it (the walk from there never
    // ended: memory grew until killed), and one below nothing.
    for (label, flags) in [("cycle-base", true), ("cycle-detached", false)] {
        add(label, 1, &mut |b| {
            let mut joints = base("j1");
            joints.push_str(&revolute(
                "there",
                "loop_a",
                "loop_b",
                "xyz=\"0 0 0.1\"",
                "0 0 1",
            ));
            joints.push_str(&revolute(
                "back",
                "loop_b",
                "loop_a",
                "xyz=\"0 0 0.1\"",
                "0 0 1",
            ));
            let f = b.write(
                "cycle.urdf",
                tiny_urdf(&["world", "l1", "loop_a", "loop_b"], &joints),
            );
            b.args.extend(["robot".into(), "show".into(), f]);
            if flags {
                b.args.extend(["--base".into(), "loop_a".into()]);
            }
            b.mark(Absurd, "joints that form a cycle");
        });
    }
    // A joint whose parent is its child (spun forever).
    add("self-loop", 1, &mut |b| {
        let mut joints = base("j1");
        joints.push_str(&revolute("spin", "s", "s", "xyz=\"0 0 0.1\"", "0 0 1"));
        joints.push_str(&revolute("tail", "s", "t", "xyz=\"0 0 0.1\"", "0 0 1"));
        let f = b.write("self.urdf", tiny_urdf(&["world", "l1", "s", "t"], &joints));
        b.args.extend([
            "ik".into(),
            f,
            "--base".into(),
            "s".into(),
            "--target=0,0,0.1".into(),
        ]);
        b.mark(Absurd, "a joint whose parent is its child");
    });
    // 20,000 nested elements (overflowed the parser's stack).
    add("nested-20000", 0, &mut |b| {
        let mut joints = base("j1");
        joints.push_str(&"<n>".repeat(20_000));
        joints.push_str(&"</n>".repeat(20_000));
        joints.push('\n');
        let f = b.write("nested.urdf", tiny_urdf(&["world", "l1"], &joints));
        b.args.extend(["fk".into(), f, "--".into(), "0.5".into()]);
    });
    // `nik predict` on a pose network (panicked).
    add("predict-pose", 0, &mut |b| {
        let out = b.dir.join("predictions.csv").display().to_string();
        b.args.extend(
            [
                "predict",
                &b.fix.file("pose.nikm"),
                "--data",
                &b.fix.file("six-pose.csv"),
                "--out",
                &out,
            ]
            .map(String::from),
        );
    });
    // A joint name of 65,536 bytes and more (robot show panicked).
    for (label, json) in [("long-name", false), ("long-name-json", true)] {
        add(label, 0, &mut |b| {
            let name = "n".repeat(65_540);
            let f = b.write("long.urdf", tiny_urdf(&["world", "l1"], &base(&name)));
            b.args.extend(["robot".into(), "show".into(), f]);
            if json {
                b.arg("--json");
                b.json = true;
            }
        });
    }
    // origin rpy="0 0 1e308" (accepted).
    add("rpy-1e308", 1, &mut |b| {
        let j = revolute(
            "j1",
            "world",
            "l1",
            "xyz=\"0 0 0.1\" rpy=\"0 0 1e308\"",
            "0 0 1",
        );
        let f = b.write("rpy.urdf", tiny_urdf(&["world", "l1"], &j));
        b.args
            .extend(["fk".into(), f, "--json".into(), "--".into(), "0.5".into()]);
        b.mark_naming("origin rpy=\"0 0 1e308\"", "1e308");
    });
    // axis="1e308 0 0" (refused as a zero axis: "[0.0, 0.0, 0.0] is not a
    // unit vector").
    add("axis-1e308", 1, &mut |b| {
        let j = revolute("j1", "world", "l1", "xyz=\"0 0 0.1\"", "1e308 0 0");
        let f = b.write("axis.urdf", tiny_urdf(&["world", "l1"], &j));
        b.args.extend(["robot".into(), "show".into(), f]);
        b.mark_naming("axis xyz=\"1e308 0 0\"", "1e308");
    });
    // `ik --all --orientation` (ignored --all).
    add("all-orientation", 1, &mut |b| {
        b.args.extend(
            [
                "ik",
                "sim",
                "--target=-0.064924424,0.184615066,-0.10085567",
                "--orientation=0,0.247403959,0.968912422,0",
                "--all",
                "--json",
            ]
            .map(String::from),
        );
        b.json = true;
        b.mark_naming("--all with --orientation", "--all");
    });
    // Single net+refine with a pose network on a pose it cannot reach (the
    // arm stretched up, the flange turned back: exited 0 on the miss).
    add("net-refine-miss", 0, &mut |b| {
        let p = six
            .fk_pose(&[0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0])
            .unwrap();
        let q = quat(&p);
        // Turned by pi about the flange's x axis: q * (1, 0, 0, 0).
        let flipped = [q[3], q[2], -q[1], -q[0]];
        b.args.extend([
            "ik".into(),
            b.fix.file("six-axis.urdf"),
            "--model".into(),
            b.fix.file("pose.nikm"),
            "--solver".into(),
            "net+refine".into(),
            format!("--target={}", joined(&p.translation)),
            format!("--orientation={}", joined(&flipped)),
            "--json".into(),
        ]);
        b.json = true;
    });
    // A cold-start table holding 1e30 (accepted).
    add("cold-1e30", 1, &mut |b| {
        let mut bytes = std::fs::read(b.fix.root.join("pose.nikm")).unwrap();
        let range = cold_table(&bytes).unwrap();
        bytes[range.start..range.start + 4].copy_from_slice(&1e30f32.to_le_bytes());
        let m = b.write("cold.nikm", bytes);
        let p = six.fk_pose(&[0.3, 0.2, 0.1, 0.4, 0.5, 0.6]).unwrap();
        b.args.extend([
            "ik".into(),
            b.fix.file("six-axis.urdf"),
            "--model".into(),
            m,
            "--solver".into(),
            "cold".into(),
            format!("--target={}", joined(&p.translation)),
            format!("--orientation={}", joined(&quat(&p))),
        ]);
        b.mark(Absurd, "a cold-start table holding 1e30");
    });
    // `search report` of a folder whose search.json is not JSON (NEW in
    // this round: it created its output folder before reading the spec,
    // and left it behind).
    add("search-report-bad-spec", 1, &mut |b| {
        let dir = b.dir.join("search");
        std::fs::create_dir_all(&dir).unwrap();
        for e in std::fs::read_dir(b.fix.root.join("search"))
            .unwrap()
            .flatten()
        {
            std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
        }
        std::fs::write(dir.join("search.json"), "{").unwrap();
        let out = b.dir.join("report").display().to_string();
        b.args.extend([
            "search".into(),
            "report".into(),
            dir.display().to_string(),
            "--out".into(),
            out,
        ]);
        b.mark_naming("search.json that is not JSON", "search.json");
    });
    cases
}
