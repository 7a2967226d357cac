//! The case generator: one seeded command line per case.

use super::arms::{inside, urdf_robot};
use super::check::collision_check;
use super::commands::{ik_all_orientation, ik_batch, ik_learned, search};
use super::picks::{current, model, orientation, pick_n, target};
use super::*;

// --- Cases -------------------------------------------------------------------

pub(crate) fn build(index: usize, rng: &mut Rng, fix: &Fixtures, root: &Path) -> Case {
    let mut b = Builder::new(index, rng, fix, root);
    let kind = b.rng.below(108);
    match kind {
        // robot show URDF
        0..=9 => {
            let n = pick_n(&mut b);
            let r = urdf_robot(&mut b, n);
            b.args.extend(["robot".into(), "show".into(), r.path]);
            b.args.extend(r.ends);
            match b.rng.below(4) {
                0 => {
                    b.arg("--json");
                    b.json = true;
                }
                1 => b.arg("--urdf"),
                2 if b.hostile(50) => {
                    b.arg("--toml");
                    b.mark(Absurd, "--toml for a URDF robot");
                }
                _ => {}
            }
        }
        // fk URDF q...
        10..=17 => {
            let n = pick_n(&mut b);
            let r = urdf_robot(&mut b, n);
            b.args.extend(["fk".into(), r.path]);
            b.args.extend(r.ends);
            if b.rng.chance(50) {
                b.arg("--json");
                b.json = true;
            }
            let mut q: Vec<String> = inside(b.rng, &r.limits)
                .iter()
                .map(|v| format!("{v}"))
                .collect();
            if b.hostile(20) {
                if b.rng.chance(50) {
                    q.push("0".into());
                    b.mark(Absurd, "fk: one joint too many");
                } else {
                    let i = b.rng.below(q.len());
                    let (v, c) = *b
                        .rng
                        .pick(&[("nan", Absurd), ("1e308", Absurd), ("20", Absurd)]);
                    // 20 rad is beyond 4 pi; 20 m a long but possible slide.
                    let turns = r.robot.as_ref().is_none_or(|rb| rb.turns(i));
                    let c = if v == "20" && !turns { Fine } else { c };
                    q[i] = v.into();
                    b.mark(c, format!("fk joint {} = {v}", i + 1));
                }
            }
            b.arg("--");
            b.args.extend(q);
        }
        // ik on a generated URDF: dls, global, position or pose.
        18..=39 => {
            let n = pick_n(&mut b);
            let r = urdf_robot(&mut b, n);
            b.args.extend(["ik".into(), r.path.clone()]);
            b.args.extend(r.ends.clone());
            let (t, q, _) = target(&mut b, r.robot.as_ref(), &r.limits);
            b.arg(format!("--target={t}"));
            let pose = b.rng.chance(50);
            if pose {
                let o = orientation(&mut b, q);
                b.arg(format!("--orientation={o}"));
                b.opt(30, "--orientation-tolerance", ORIENTATION_TOLERANCE);
            }
            let deg = b.rng.chance(15);
            if deg {
                b.arg("--deg");
            }
            if b.rng.chance(40) {
                let turns: Vec<bool> = r
                    .robot
                    .as_ref()
                    .map(|rb| (0..rb.dof()).map(|i| rb.turns(i)).collect())
                    .unwrap_or_default();
                let c = current(&mut b, &r.limits, None, deg, &turns);
                b.arg(format!("--current={c}"));
            }
            let solver = if b.hostile(15) {
                let s = *b.rng.pick(&["analytic", "cold", "net", "cascade"]);
                b.mark_naming(format!("--solver {s} on a URDF arm without a model"), s);
                Some(s)
            } else {
                *b.rng.pick(&[None, Some("dls"), Some("global")])
            };
            if let Some(s) = solver {
                b.args.extend(["--solver".into(), s.into()]);
            }
            b.opt(30, "--tolerance", TOLERANCE);
            b.opt(15, "--max-iterations", ITERATIONS);
            if b.hostile(5) {
                b.arg("--all");
                b.mark_naming("--all on a URDF arm", "--all");
            }
            if b.rng.chance(75) {
                b.arg("--json");
                b.json = true;
            }
        }
        // ik on the six-axis arm with a network, every solver; and sim
        // with --all --orientation.
        40..=59 => {
            if b.rng.chance(8) {
                ik_all_orientation(&mut b);
            } else {
                ik_learned(&mut b);
            }
        }
        // The batch form.
        60..=74 => ik_batch(&mut b),
        // Pose datasets.
        75..=78 => {
            let n = pick_n(&mut b);
            let r = urdf_robot(&mut b, n);
            b.args.extend(["dataset".into(), r.path]);
            b.args.extend(r.ends);
            if b.rng.chance(80) {
                b.opt(100, "--random", RANDOM);
            } else {
                let g = b.value(GRID, "--grid");
                b.args.extend(["--grid".into(), g]);
            }
            if b.rng.chance(60) {
                b.arg("--pose");
            }
            b.opt(50, "--samples", SAMPLES);
            b.opt(30, "--eps", EPS);
            let ext = if b.rng.chance(50) { "csv" } else { "parquet" };
            let out = b.out(ext, &mut []);
            b.args.extend(["--out".into(), out]);
        }
        // Training a pose network with a cold-start table.
        79..=80 => {
            let mut data = b.fix.file("six-pose.csv");
            let robot = if b.hostile(20) {
                let r = urdf_robot(&mut b, 6);
                r.path
            } else {
                b.fix.file("six-axis.urdf")
            };
            let out = b.out("nikm", &mut [&mut data]);
            b.args.extend([
                "train".into(),
                robot,
                "--data".into(),
                data,
                "--epochs".into(),
                "1".into(),
                "--hidden".into(),
                "8".into(),
                "-q".into(),
                "--out".into(),
                out,
            ]);
            if b.rng.chance(80) {
                b.arg("--cold-start");
                b.opt(100, "--cold-start-rows", COLD_ROWS);
            }
        }
        // predict with pose and position networks.
        81..=84 => {
            let (mut m, pose, _) = model(&mut b, false);
            let mut d = if b.hostile(20) {
                // The other kind of dataset (a position network reads a
                // pose dataset's positions: its choice).
                if pose {
                    b.mark(Absurd, "predict: a position dataset for a pose network");
                }
                b.fix.file(if pose { "six.csv" } else { "six-pose.csv" })
            } else {
                b.fix.file(if pose { "six-pose.csv" } else { "six.csv" })
            };
            let ext = if b.rng.chance(50) { "csv" } else { "parquet" };
            let out = b.out(ext, &mut [&mut m, &mut d]);
            b.args
                .extend(["predict".into(), m, "--data".into(), d, "--out".into(), out]);
        }
        // eval on URDF arms.
        85..=89 => {
            b.arg("eval");
            if b.rng.chance(50) {
                let n = pick_n(&mut b);
                let r = urdf_robot(&mut b, n);
                b.arg(r.path);
                b.args.extend(r.ends);
                let s = if b.hostile(15) {
                    b.mark(Absurd, "eval --solver net without --model");
                    "net"
                } else {
                    *b.rng.pick(&["dls", "global"])
                };
                b.arg(format!("--solver={s}"));
            } else {
                b.arg(b.fix.file("six-axis.urdf"));
                let (m, _, cold) = model(&mut b, true);
                b.args.extend(["--model".into(), m]);
                let mut solvers: Vec<&str> = Vec::new();
                for _ in 0..1 + b.rng.below(2) {
                    solvers.push(*b.rng.pick(&["net", "net+refine", "cascade", "cold", "dls"]));
                }
                if solvers.contains(&"cold") && !cold {
                    b.mark(Absurd, "eval --solver cold without a cold-start table");
                }
                b.arg(format!("--solver={}", solvers.join(",")));
            }
            b.arg("--path");
            let path = *b.rng.pick(&["circle", "star", "ellipse"]);
            b.arg(path);
            if b.rng.chance(50) {
                b.arg("--json");
                b.json = true;
            }
            if b.rng.chance(20) {
                let d = b.out("d", &mut []);
                b.args.extend(["--out".into(), d]);
            }
        }
        // plot workspace on URDF arms.
        90..=92 => {
            let n = pick_n(&mut b);
            let r = urdf_robot(&mut b, n);
            b.args.extend(["plot".into(), "workspace".into(), r.path]);
            b.args.extend(r.ends);
            b.opt(100, "--random", RANDOM);
            let d = b.out("d", &mut []);
            b.args.extend(["--out".into(), d]);
        }
        // model show / export of pose networks and patched tables.
        93..=95 => {
            let (mut m, _, _) = model(&mut b, false);
            if b.rng.chance(50) {
                b.args.extend(["model".into(), "show".into(), m]);
                if b.rng.chance(50) {
                    b.arg("--json");
                    b.json = true;
                }
            } else {
                let out = b.out("onnx", &mut [&mut m]);
                b.args
                    .extend(["model".into(), "export".into(), m, "--onnx".into(), out]);
            }
        }
        // search: resume, spec corrupted or replaced, other settings.
        96..=99 => search(&mut b),
        // check: scene files, SRDFs and mesh paths.
        _ => collision_check(&mut b),
    }
    b.finish(index)
}
