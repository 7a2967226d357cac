//! The command generators for `ik --all` with orientations, learned IK,
//! batch IK and `nik search`.

use super::arms::{joined, urdf_robot};
use super::picks::{current, model, orientation, pick_n, six_axis_robot, target, targets_file};
use super::setup::SEARCH_ARGS;
use super::*;

/// `nik ik sim --all --orientation`: --all lists position branches only.
pub(crate) fn ik_all_orientation(b: &mut Builder) {
    let sim = nik_kinematics::preset("sim").unwrap();
    let lim: Vec<(f64, f64)> = sim.limits().collect();
    let (t, q, _) = target(b, Some(&sim), &lim);
    b.args
        .extend(["ik".into(), "sim".into(), format!("--target={t}")]);
    let o = q.map(|q| joined(&q)).unwrap_or_else(|| "0,0,0,1".into());
    b.arg(format!("--orientation={o}"));
    b.arg("--all");
    b.mark_naming("--all with --orientation", "--all");
    if b.rng.chance(70) {
        b.arg("--json");
        b.json = true;
    }
}

/// `nik ik six-axis.urdf --model M` with every solver.
pub(crate) fn ik_learned(b: &mut Builder) {
    let six = six_axis_robot(b.fix);
    let lim: Vec<(f64, f64)> = six.limits().collect();
    let robot = if b.hostile(5) {
        // The same arm with another elbow: the model is bound to its arm.
        let text = std::fs::read_to_string(b.fix.root.join("six-axis.urdf"))
            .unwrap()
            .replacen("xyz=\"0 0 0.455\"", "xyz=\"0 0 0.456\"", 1);
        b.mark(Absurd, "a model of another arm (elbow 1 mm longer)");
        b.write("other-six.urdf", text)
    } else {
        b.fix.file("six-axis.urdf")
    };
    b.args.extend(["ik".into(), robot]);
    let (t, qt, qtarget) = target(b, Some(&six), &lim);
    b.arg(format!("--target={t}"));
    let (m, pose_net, cold) = model(b, true);
    b.args.extend(["--model".into(), m]);
    if b.marks
        .iter()
        .any(|m| m.what.starts_with("a model of another"))
        && b.rng.chance(50)
    {
        b.arg("--allow-other-robot");
        b.marks
            .retain(|m| !m.what.starts_with("a model of another"));
    }
    let pose = b.rng.chance(75);
    if pose {
        let o = orientation(b, qt);
        b.arg(format!("--orientation={o}"));
        b.opt(30, "--orientation-tolerance", ORIENTATION_TOLERANCE);
    }
    let solver = *b.rng.pick(&[
        None,
        Some("net"),
        Some("net+refine"),
        Some("cold"),
        Some("cascade"),
        Some("cascade"),
        Some("cold"),
        Some("dls"),
    ]);
    let deg = b.rng.chance(10);
    if deg {
        b.arg("--deg");
    }
    if b.rng.chance(70) {
        let near = b.rng.chance(70).then_some(qtarget.as_slice());
        let turns: Vec<bool> = (0..six.dof()).map(|i| six.turns(i)).collect();
        let c = current(b, &lim, near, deg, &turns);
        b.arg(format!("--current={c}"));
    }
    if let Some(s) = solver {
        b.args.extend(["--solver".into(), s.into()]);
    }
    let kind = solver.unwrap_or(if b.rng.chance(30) {
        "net+refine"
    } else {
        "net"
    });
    if b.rng.chance(30) || (solver.is_none() && kind == "net+refine") {
        let v = b.value(REFINE, "--refine");
        b.arg(format!("--refine={v}"));
    }
    // What must be refused whatever the rest.
    match kind {
        "dls" => b.mark(Absurd, "--model with --solver dls"),
        "net" | "net+refine" if pose_net && !pose => {
            b.mark(Absurd, "a pose network for a position target")
        }
        "net" | "net+refine" | "cascade" if !pose_net && pose => {
            b.mark(Absurd, "a position network for a pose")
        }
        "cold" if !cold => b.mark(Absurd, "--solver cold without a cold-start table"),
        _ => {}
    }
    b.opt(20, "--tolerance", TOLERANCE);
    if b.rng.chance(80) {
        b.arg("--json");
        b.json = true;
    }
}

/// `nik ik ROBOT --targets T --out A`.
pub(crate) fn ik_batch(b: &mut Builder) {
    b.arg("ik");
    let which = b.rng.below(10);
    // The arm, its limits, and its network's (pose?, cold-start table?).
    type Picked = (Option<Robot>, Vec<(f64, f64)>, Option<(bool, bool)>);
    let (robot, limits, model_kind): Picked = match which {
        // A generated arm, dls or global.
        0..=3 => {
            let n = pick_n(b);
            let r = urdf_robot(b, n);
            b.arg(r.path);
            b.args.extend(r.ends);
            (r.robot, r.limits, None)
        }
        // sim with its network (or none).
        4 | 5 => {
            b.arg("sim");
            let sim = nik_kinematics::preset("sim").unwrap();
            let lim = sim.limits().collect();
            let m = b.rng.chance(60).then_some((false, false));
            if m.is_some() {
                b.args.extend(["--model".into(), b.fix.file("sim.nikm")]);
            }
            (Some(sim), lim, m)
        }
        // The six-axis arm with a network.
        _ => {
            b.arg(b.fix.file("six-axis.urdf"));
            let six = six_axis_robot(b.fix);
            let lim = six.limits().collect();
            let (m, pose_net, cold) = model(b, true);
            b.args.extend(["--model".into(), m]);
            (Some(six), lim, Some((pose_net, cold)))
        }
    };
    let pose = b.rng.chance(if which >= 6 { 80 } else { 40 });
    let mut targets = targets_file(b, robot.as_ref(), &limits, pose);
    let solver: Option<&str> = match model_kind {
        None => *b
            .rng
            .pick(&[None, Some("dls"), Some("global"), Some("analytic")]),
        Some(_) => *b.rng.pick(&[
            None,
            Some("net"),
            Some("net+refine"),
            Some("cascade"),
            Some("cold"),
        ]),
    };
    if let Some(s) = solver {
        b.args.extend(["--solver".into(), s.into()]);
    }
    let kind = solver.unwrap_or(match model_kind {
        Some(_) => "net",
        None if pose => "dls",
        None => "default",
    });
    match (kind, model_kind) {
        ("analytic", _) if pose => b.mark(Absurd, "pose targets for the closed form"),
        ("analytic", _) if which < 4 => b.mark(Absurd, "the closed form on a URDF arm"),
        ("net" | "net+refine", Some((true, _))) if !pose => {
            b.mark(Absurd, "position targets for a pose network")
        }
        ("net" | "net+refine" | "cascade", Some((false, _))) if pose => {
            b.mark(Absurd, "pose targets for a position network")
        }
        ("cold", Some((_, false))) => b.mark(Absurd, "cold without a cold-start table"),
        _ => {}
    }
    if model_kind.is_some() && b.rng.chance(30) {
        let v = b.value(REFINE, "--refine");
        b.arg(format!("--refine={v}"));
    }
    b.opt(25, "--tolerance", TOLERANCE);
    if pose {
        b.opt(25, "--orientation-tolerance", ORIENTATION_TOLERANCE);
    }
    let out = b.out("csv", &mut [&mut targets]);
    b.args
        .extend(["--targets".into(), targets, "--out".into(), out]);
    if b.rng.chance(60) {
        b.arg("--json");
        b.json = true;
    }
}

/// `nik search` on a copy of the fixture's finished search folder:
/// resumed (with the same settings: nothing to do), reported or merged,
/// its spec (search.json) corrupted, replaced or contradicted.
pub(crate) fn search(b: &mut Builder) {
    let dir = b.dir.join("search");
    std::fs::create_dir_all(&dir).unwrap();
    for e in std::fs::read_dir(b.fix.root.join("search"))
        .unwrap()
        .flatten()
    {
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
        }
    }
    let spec = dir.join("search.json");
    let mut args: Vec<String> = SEARCH_ARGS.iter().map(|s| s.to_string()).collect();
    let command = b.rng.below(4);
    let resume = command >= 2;
    if b.hostile(70) {
        match b.rng.below(if resume { 7 } else { 5 }) {
            0 => {
                let text = std::fs::read(&spec).unwrap();
                let p = b.corrupt_bytes(text, "json");
                std::fs::rename(p, &spec).unwrap();
            }
            1 if resume => {
                std::fs::write(&spec, "{").unwrap();
                b.mark_naming("search.json that is not JSON", "search.json");
            }
            2 if resume => {
                std::fs::write(&spec, "").unwrap();
                b.mark_naming("an empty search.json", "search.json");
            }
            3 if resume => {
                let text = std::fs::read_to_string(&spec).unwrap();
                let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
                // A recorded value made absurd, or other than the
                // command's: refused, naming the field.
                let choices = [
                    ("/repeats", serde_json::json!(-1), "search.json"),
                    ("/repeats", serde_json::json!(1e308), "search.json"),
                    ("/repeats", serde_json::json!("one"), "search.json"),
                    ("/extra/grid", serde_json::json!(4), "grid"),
                    ("/extra/training/epochs", serde_json::json!(0), "epochs"),
                    (
                        "/extra/training/hidden",
                        serde_json::json!([4, 4]),
                        "hidden",
                    ),
                    (
                        "/extra/robot_definition/joint/1/a",
                        serde_json::json!(0.26),
                        "robot",
                    ),
                    ("/extra/eps", serde_json::json!(f64::MAX), "eps"),
                ];
                let (at, val, word) = b.rng.pick(&choices);
                let (at, word) = (*at, *word);
                if let Some(slot) = v.pointer_mut(at) {
                    *slot = val.clone();
                }
                std::fs::write(&spec, serde_json::to_string_pretty(&v).unwrap()).unwrap();
                b.mark_naming(format!("search.json with {at} = {val}"), word);
            }
            4 if resume => {
                std::fs::remove_file(&spec).ok();
                std::fs::create_dir(&spec).unwrap();
                b.mark(Absurd, "search.json is a directory");
            }
            5 => {
                let i = args.iter().position(|a| a == "--epochs").unwrap();
                args[i + 1] = "2".into();
                b.mark_naming("a search resumed with other epochs", "epochs");
            }
            6 => {
                args[0] = "real".into();
                b.mark(Absurd, "a search resumed for another robot");
            }
            _ => {
                // The results table cut short (a killed search).
                let results = dir.join("results.csv");
                if let Ok(text) = std::fs::read(&results) {
                    let keep = b.rng.below(text.len() + 1);
                    std::fs::write(&results, &text[..keep]).unwrap();
                }
            }
        }
    }
    let d = dir.display().to_string();
    match command {
        0 => {
            b.args.extend(["search".into(), "report".into(), d]);
            let out = b.out("d", &mut []);
            b.args.extend(["--out".into(), out]);
        }
        1 => b.args.extend(["search".into(), "merge".into(), d]),
        _ => {
            b.arg("search");
            b.args.extend(args);
            b.args.extend(["--out".into(), d]);
        }
    }
}
