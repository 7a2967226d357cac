//! Picks: targets, orientations, current joints, models and targets files
//! for a case.

use super::arms::{inside, joined, num};
use super::setup::cold_table;
use super::*;

// --- Picks -------------------------------------------------------------------

/// The quaternion of a pose nik's FK gives.
pub(crate) fn quat(p: &nik_kinematics::Pose) -> [f64; 4] {
    p.quaternion()
}

/// A target for `robot` (FK of joints inside the limits), or hostile
/// coordinates.
pub(crate) fn target(
    b: &mut Builder,
    robot: Option<&Robot>,
    limits: &[(f64, f64)],
) -> (String, Option<[f64; 4]>, Vec<f64>) {
    let q = inside(b.rng, limits);
    if let Some(r) = robot
        && !b.hostile(15)
        && let Ok(p) = r.fk_pose(&q)
    {
        return (joined(&p.translation), Some(quat(&p)), q);
    }
    (b.list(3, COORD, "--target"), None, q)
}

/// `--orientation`: the target's own (reachable) or a hostile quaternion.
pub(crate) fn orientation(b: &mut Builder, reachable: Option<[f64; 4]>) -> String {
    match reachable {
        Some(q) if !b.hostile(25) => joined(&q),
        _ => {
            let (v, c) = *b.rng.pick(QUATERNION);
            b.mark(c, format!("--orientation {v}"));
            v.to_string()
        }
    }
}

/// `--current`: inside the limits (near `near` when given), or hostile.
pub(crate) fn current(
    b: &mut Builder,
    limits: &[(f64, f64)],
    near: Option<&[f64]>,
    deg: bool,
    turns: &[bool],
) -> String {
    let mut q = inside(b.rng, limits);
    if let Some(n) = near {
        for ((v, &c), &(lo, hi)) in q.iter_mut().zip(n).zip(limits) {
            *v = (c + b.rng.range(-0.05, 0.05)).clamp(lo, hi);
        }
    }
    if b.hostile(20) {
        let i = b.rng.below(q.len());
        let (v, c) = *b.rng.pick(&[
            ("100", Clamp),
            ("nan", Absurd),
            ("1e308", Absurd),
            ("-inf", Absurd),
        ]);
        let mut parts: Vec<String> = q.iter().map(|x| format!("{x:.17}")).collect();
        // 100 rad, outside any limits, in the unit of the flag (100° may
        // lie inside a joint's limits: found by a fresh seed).
        let v = match v {
            "100" if deg && turns.get(i).copied().unwrap_or(true) => {
                format!("{}", 100f64.to_degrees())
            }
            v => v.to_string(),
        };
        b.mark(c, format!("--current joint {} = {v}", i + 1));
        parts[i] = v;
        return parts.join(",");
    }
    if b.hostile(5) {
        b.mark(Absurd, "--current: one joint too many");
        q.push(0.0);
    }
    let shown: Vec<f64> = q
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if deg && turns.get(i).copied().unwrap_or(true) {
                v.to_degrees()
            } else {
                v
            }
        })
        .collect();
    joined(&shown)
}

pub(crate) fn six_axis_robot(fix: &Fixtures) -> Robot {
    Robot::from_urdf_file(Path::new(&fix.file("six-axis.urdf")), None, None).unwrap()
}

/// A model for the six-axis arm (or a hostile one): the path, whether it
/// is a pose network, whether it has a cold-start table.
pub(crate) fn model(b: &mut Builder, for_robot: bool) -> (String, bool, bool) {
    let k = if b.hostile(25) {
        6 + b.rng.below(5)
    } else {
        b.rng.below(6)
    };
    match k {
        0..=2 => (b.fix.file("pose.nikm"), true, true),
        3 => (b.fix.file("pose-nocold.nikm"), true, false),
        4 | 5 => (b.fix.file("six.nikm"), false, false),
        6 => (b.corrupt("pose.nikm"), true, true),
        7 | 8 => {
            // A cold-start table with hostile joints.
            let mut bytes = std::fs::read(b.fix.root.join("pose.nikm")).unwrap();
            let range = cold_table(&bytes).unwrap();
            let (v, c) = *b.rng.pick(&[
                (1e30f32, Absurd),
                (-1e30, Absurd),
                (f32::NAN, Absurd),
                (f32::INFINITY, Absurd),
                (50.0, Absurd),
                (3.1, Fine),
            ]);
            let cells = (range.end - range.start) / 4;
            for _ in 0..1 + b.rng.below(3) {
                let at = range.start + 4 * b.rng.below(cells);
                bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            b.mark(c, format!("a cold-start table holding {v}"));
            (b.write("cold.nikm", bytes), true, true)
        }
        9 => {
            if for_robot {
                b.mark(Absurd, "a model of sim for the six-axis arm");
            }
            (b.fix.file("sim.nikm"), false, false)
        }
        _ => {
            b.mark(Absurd, "model: a missing file");
            (b.dir.join("missing.nikm").display().to_string(), true, true)
        }
    }
}

/// A targets file: position or pose rows, optionally current joints, with
/// at most one hostile cell or header.
pub(crate) fn targets_file(
    b: &mut Builder,
    robot: Option<&Robot>,
    limits: &[(f64, f64)],
    pose: bool,
) -> String {
    let n = limits.len();
    let with_current = b.rng.chance(50);
    let rows = if b.rng.chance(5) {
        300
    } else {
        1 + b.rng.below(12)
    };
    let mut header: Vec<String> = ["x", "y", "z"].map(String::from).to_vec();
    if pose {
        header.extend(["qx", "qy", "qz", "qw"].map(String::from));
    }
    if with_current {
        header.extend((1..=n).map(|k| format!("q{k}_in")));
    }
    let mut lines: Vec<Vec<String>> = Vec::new();
    for _ in 0..rows {
        let q = inside(b.rng, limits);
        let reached = robot.and_then(|r| r.fk_pose(&q).ok());
        let mut row: Vec<String> = match (&reached, b.rng.below(10)) {
            (Some(p), 0..=6) => {
                let mut v: Vec<String> = p.translation.iter().map(|x| format!("{x:.17}")).collect();
                if pose {
                    v.extend(quat(p).iter().map(|x| format!("{x:.17}")));
                }
                v
            }
            (_, 7) => {
                // Beyond the reach: a row that does not converge.
                let mut v = vec!["17".to_string(), "0".into(), "0".into()];
                if pose {
                    v.extend(["0", "0", "0", "1"].map(String::from));
                }
                v
            }
            _ => {
                let mut v: Vec<String> = (0..3).map(|_| num(b.rng, -0.6, 0.6)).collect();
                if pose {
                    v.extend((0..4).map(|_| num(b.rng, -1.0, 1.0)));
                }
                v
            }
        };
        if with_current {
            let near = if b.rng.chance(50) {
                q.iter()
                    .zip(limits)
                    .map(|(&v, &(lo, hi))| (v + b.rng.range(-0.05, 0.05)).clamp(lo, hi))
                    .collect()
            } else {
                inside(b.rng, limits)
            };
            row.extend(near.iter().map(|x| format!("{x:.17}")));
        }
        lines.push(row);
    }
    let mut crlf = false;
    let mut bom = false;
    if b.hostile(50) {
        let r = b.rng.below(lines.len());
        let c = b.rng.below(header.len());
        let line = r + 2;
        match b.rng.below(12) {
            0 => {
                let v = *b
                    .rng
                    .pick(&["nan", "inf", "-inf", "abc", "", "1e308", "0x10"]);
                lines[r][c] = v.into();
                b.mark_naming(
                    format!("targets cell {v:?} on line {line}"),
                    format!("line {line}"),
                );
            }
            1 if pose => {
                for v in &mut lines[r][3..7] {
                    *v = "0".into();
                }
                b.mark_naming("a zero quaternion in the targets", format!("line {line}"));
            }
            2 => {
                header[c] = "w".into();
                b.mark_naming("an unknown targets column", "`w`");
            }
            3 if with_current && n > 1 => {
                header.pop();
                for l in &mut lines {
                    l.pop();
                }
                b.mark(Absurd, "one q*_in column too few");
            }
            4 if with_current => {
                let k = header.len() - 1 - b.rng.below(n);
                lines[r][k] = "100".into();
                b.mark_naming(
                    "targets current joints outside the limits",
                    format!("line {line}"),
                );
            }
            5 => {
                lines.clear();
                b.mark(Absurd, "a targets file without rows");
            }
            6 => {
                lines[r].push("0.5".into());
                b.mark_naming("a targets row with an extra value", format!("line {line}"));
            }
            7 => {
                lines[r].pop();
                b.mark_naming("a targets row with a value missing", format!("line {line}"));
            }
            8 => crlf = true,
            9 => bom = true,
            10 => {
                header.swap(0, 1);
                b.mark(Absurd, "targets columns y,x,z");
            }
            _ => {
                let p = {
                    let text = render_csv(&header, &lines, false, false);
                    b.corrupt_bytes(text.into_bytes(), "csv")
                };
                return p;
            }
        }
    }
    let text = render_csv(&header, &lines, crlf, bom);
    b.write("targets.csv", text)
}

fn render_csv(header: &[String], lines: &[Vec<String>], crlf: bool, bom: bool) -> String {
    let nl = if crlf { "\r\n" } else { "\n" };
    let mut t = String::new();
    if bom {
        t.push('\u{feff}');
    }
    t.push_str(&header.join(","));
    t.push_str(nl);
    for l in lines {
        t.push_str(&l.join(","));
        t.push_str(nl);
    }
    t
}

pub(crate) fn pick_n(b: &mut Builder) -> usize {
    *b.rng.pick(&[1usize, 2, 3, 3, 4, 5, 6, 6, 7])
}
