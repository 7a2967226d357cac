//! Fuzz, round two (issue 22): seeded hostile invocations of `nik` on URDF
//! arms, full poses and every solver.
//!
//! Each case is one command line on a URDF file of its own, generated from
//! the seed: serial chains of 1–7 revolute, continuous and prismatic
//! joints about any axis, fixed joints folded in, side branches, odd
//! names; or a broken one: malformed, truncated or non-UTF-8 XML, 20,000
//! and 100,000 nested elements, entity bombs, joint cycles and self
//! loops (with `--base` inside them), NaN, infinite, 1e308 and 1e400
//! origins, rpy and axes, zero and subnormal axes, inverted, NaN and huge
//! limits, mimic, planar and floating joints on the chain, links that do
//! not exist, duplicate names, two roots, chains of 17–40 moving joints,
//! runs of 2,000 and 20,000 fixed joints, 100,000 links off the chain,
//! 64 KiB joint and robot names, `--base`/`--tip` that name no link, the
//! base or a link above it. On them and on the
//! six-axis arm (with a pose network, its cold-start table, a
//! position network): `robot show` (`--json`, `--urdf`, checked to give
//! the same arm back), `fk`, `ik` with position and pose targets and odd
//! quaternions, every solver (`dls`, `global`, `analytic`, `cold`, `net`,
//! `net+refine`, `cascade`), `--all`, `--deg`, tolerances; the batch form
//! with generated targets files (position and pose rows, current joints,
//! NaN, missing and non-numeric cells, zero quaternions, unknown columns,
//! joints outside the limits, CRLF, BOM); pose datasets, training with a
//! cold-start table, `predict`, `eval`, `plot workspace`, `model show` /
//! `export` of pose models and of cold-start tables holding 1e30, NaN and
//! 50 rad; and `nik search` on a search folder whose spec (search.json)
//! is corrupted, replaced or resumed with other settings.
//!
//! The fixed corpus starts with pinned cases, one per finding of the
//! issue (see [`pinned`]), so that each stays guarded whatever the seed
//! draws. Every invocation is judged by the oracle of `common/fuzz.rs`;
//! every IK answer is checked by forward kinematics computed in this
//! process.
//! `NIK_FUZZ_CASES` (default [`DEFAULT_CASES`]), `NIK_FUZZ_SEED` (default
//! [`DEFAULT_SEED`]), `NIK_FUZZ_JOBS`, `NIK_FUZZ_FRESH_SEED` and
//! `NIK_FUZZ_FRESH_CASES` as in `fuzz_cli`.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use nik_kinematics::Robot;

mod common;
#[path = "common/fuzz.rs"]
mod fuzz;
use fuzz::{Absurd, Builder, Case, Clamp, Fine, Fixtures, Pool, Rng};

const DEFAULT_CASES: usize = 1500;
const DEFAULT_SEED: u64 = 20_260_422;

const COORD: Pool = &[
    ("0.1", Fine),
    ("-0", Fine),
    ("1e-320", Fine),
    ("1e308", Absurd),
    ("nan", Absurd),
    ("-inf", Absurd),
    ("17000", Absurd),
    ("abc", Absurd),
];
const TOLERANCE: Pool = &[
    ("1e-6", Fine),
    ("1e-10", Fine),
    ("1e-3", Fine),
    ("0", Absurd),
    ("-1", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
    ("2", Absurd),
];
const ORIENTATION_TOLERANCE: Pool = &[
    ("1e-6", Fine),
    ("1e-10", Fine),
    ("1e-2", Fine),
    ("0", Absurd),
    ("-1e-3", Absurd),
    ("nan", Absurd),
    ("4", Absurd),
    ("1e308", Absurd),
];
const ITERATIONS: Pool = &[
    ("200", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("18446744073709551616", Absurd),
];
const QUATERNION: Pool = &[
    ("0,0,0,2", Fine),
    ("1e-320,0,0,0", Fine),
    ("1e308,1e308,0,0", Fine),
    ("0,0,0,0", Absurd),
    ("nan,0,0,1", Absurd),
    ("inf,0,0,1", Absurd),
    ("0,0,1", Absurd),
    ("0,0,0,1,0", Absurd),
    ("a,b,c,d", Absurd),
];
const REFINE: Pool = &[("2", Fine), ("0", Fine), ("50", Fine), ("-1", Absurd)];
const RANDOM: Pool = &[
    ("40", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("-5", Absurd),
    ("1000000000000", Absurd),
];
const COLD_ROWS: Pool = &[
    ("256", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("-1", Absurd),
    ("99999999999", Absurd),
];
const SAMPLES: Pool = &[("1", Fine), ("2", Fine), ("0", Absurd), ("-3", Absurd)];
const EPS: Pool = &[
    ("0.2", Fine),
    ("0", Fine),
    ("-0.2", Absurd),
    ("nan", Absurd),
];
const GRID: Pool = &[("2", Fine), ("3", Fine), ("0", Absurd), ("1000000", Absurd)];

// --- Fixtures ----------------------------------------------------------------

/// The inputs every case may use, made once: the six-axis arm, its pose
/// dataset, a pose network with a cold-start table, one without, a
/// position network, sim's dataset and network, and a finished search.
fn fixtures() -> Fixtures {
    let fix = Fixtures::new();
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    std::fs::copy(robots.join("six-axis.urdf"), fix.root.join("six-axis.urdf")).unwrap();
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
const SEARCH_ARGS: &[&str] = &[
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
fn cold_table(bytes: &[u8]) -> Option<std::ops::Range<usize>> {
    let n = u64::from_le_bytes(bytes.get(..8)?.try_into().ok()?) as usize;
    let header: serde_json::Value = serde_json::from_slice(bytes.get(8..8 + n)?).ok()?;
    let off = header.get("cold_start.joints")?.get("data_offsets")?;
    let (s, e) = (off[0].as_u64()? as usize, off[1].as_u64()? as usize);
    Some(8 + n + s..8 + n + e)
}

// --- URDF generation ---------------------------------------------------------

#[derive(Clone)]
struct Joint {
    name: String,
    kind: String,
    parent: String,
    child: String,
    xyz: String,
    rpy: String,
    axis: Option<String>,
    limit: Option<(Option<String>, Option<String>)>,
    mimic: Option<String>,
    /// Extra XML inside the element.
    inner: String,
}

#[derive(Clone)]
struct Urdf {
    name: String,
    links: Vec<String>,
    joints: Vec<Joint>,
    /// Before `<robot>` (an XML declaration, a DOCTYPE).
    prolog: String,
    /// Extra XML inside `<robot>`.
    junk: String,
    root_tag: String,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Urdf {
    fn render(&self) -> String {
        let mut t = String::with_capacity(256 * self.joints.len() + self.junk.len() + 256);
        t.push_str(&self.prolog);
        let _ = writeln!(t, "<{} name=\"{}\">", self.root_tag, esc(&self.name));
        for l in &self.links {
            let _ = writeln!(t, "  <link name=\"{}\"/>", esc(l));
        }
        for j in &self.joints {
            let _ = writeln!(
                t,
                "  <joint name=\"{}\" type=\"{}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>",
                esc(&j.name),
                esc(&j.kind),
                esc(&j.parent),
                esc(&j.child),
                j.xyz,
                j.rpy
            );
            if let Some(a) = &j.axis {
                let _ = writeln!(t, "    <axis xyz=\"{a}\"/>");
            }
            if let Some((lo, hi)) = &j.limit {
                t.push_str("    <limit");
                if let Some(lo) = lo {
                    let _ = write!(t, " lower=\"{lo}\"");
                }
                if let Some(hi) = hi {
                    let _ = write!(t, " upper=\"{hi}\"");
                }
                t.push_str(" effort=\"10\" velocity=\"1\"/>\n");
            }
            if let Some(m) = &j.mimic {
                let _ = writeln!(t, "    <mimic joint=\"{}\"/>", esc(m));
            }
            t.push_str(&j.inner);
            t.push_str("  </joint>\n");
        }
        t.push_str(&self.junk);
        let _ = writeln!(t, "</{}>", self.root_tag);
        t
    }
}

/// A generated arm: the file's structure, its chain's moving joints
/// (indices into `joints`) with their limits, and the chain's ends.
struct Arm {
    urdf: Urdf,
    moving: Vec<usize>,
    limits: Vec<(f64, f64)>,
    /// The chain's last link (the default tip).
    tip: String,
    /// Leaves of side branches (a default tip is then ambiguous).
    branches: Vec<String>,
}

fn num(rng: &mut Rng, lo: f64, hi: f64) -> String {
    format!("{:.4}", rng.range(lo, hi))
}

fn joint_name(rng: &mut Rng, k: usize) -> String {
    let style = *rng.pick(&["j", "joint_", "Gelenk_ä", "arm joint ", "J-"]);
    format!("{style}{k}")
}

fn gen_arm(rng: &mut Rng, n: usize, fixed_runs: usize) -> Arm {
    let mut links = vec!["world".to_string()];
    let mut joints = Vec::new();
    let mut moving = Vec::new();
    let mut limits = Vec::new();
    let mut at = "world".to_string();
    let mut link_no = 0;
    let mut fixed = |rng: &mut Rng, at: &mut String, links: &mut Vec<String>, name: String| {
        link_no += 1;
        let child = format!("link_f{link_no}");
        links.push(child.clone());
        let j = Joint {
            name,
            kind: "fixed".into(),
            parent: at.clone(),
            child: child.clone(),
            xyz: format!(
                "{} {} {}",
                num(rng, -0.2, 0.2),
                num(rng, -0.2, 0.2),
                num(rng, 0.0, 0.3)
            ),
            rpy: format!("0 0 {}", num(rng, -PI, PI)),
            axis: None,
            limit: None,
            mimic: None,
            inner: String::new(),
        };
        *at = child;
        j
    };
    if rng.chance(50) {
        joints.push(fixed(rng, &mut at, &mut links, "mount".into()));
    }
    for k in 0..fixed_runs {
        // A long run of fixed joints, 0.1 mm each (a plausible arm).
        let mut j = fixed(rng, &mut at, &mut links, format!("fixed_{k}"));
        j.xyz = "0 0 0.0001".into();
        j.rpy = "0 0 0".into();
        joints.push(j);
    }
    for k in 1..=n {
        if rng.chance(10) {
            joints.push(fixed(rng, &mut at, &mut links, format!("spacer_{k}")));
        }
        let kind = match rng.below(100) {
            0..=69 => "revolute",
            70..=81 => "continuous",
            _ => "prismatic",
        };
        let (lo, hi) = match kind {
            "revolute" => (-rng.range(0.5, 3.1), rng.range(0.5, 3.1)),
            "prismatic" => (-rng.range(0.0, 0.2), rng.range(0.05, 0.4)),
            _ => (-PI, PI),
        };
        let child = format!("link{k}");
        links.push(child.clone());
        let axis = match rng.below(8) {
            0 => None,
            1 => Some(format!(
                "{} {} {}",
                num(rng, -1.0, 1.0),
                num(rng, -1.0, 1.0),
                num(rng, 0.1, 1.0)
            )),
            2 => Some("0 0 -2".into()),
            k => Some(["1 0 0", "0 1 0", "0 0 1", "0 1 0", "0 0 1"][k - 3].into()),
        };
        let rpy = if rng.chance(30) {
            format!(
                "{} {} {}",
                num(rng, -PI, PI),
                num(rng, -PI, PI),
                num(rng, -PI, PI)
            )
        } else {
            "0 0 0".into()
        };
        joints.push(Joint {
            name: joint_name(rng, k),
            kind: kind.into(),
            parent: at.clone(),
            child: child.clone(),
            xyz: format!(
                "{} {} {}",
                num(rng, -0.1, 0.3),
                num(rng, -0.1, 0.1),
                num(rng, 0.0, 0.4)
            ),
            rpy,
            axis,
            limit: (kind != "continuous")
                .then(|| (Some(format!("{lo:.4}")), Some(format!("{hi:.4}")))),
            mimic: None,
            inner: String::new(),
        });
        // The limits as written (4 decimals), a little inside.
        let lo: f64 = format!("{lo:.4}").parse().unwrap();
        let hi: f64 = format!("{hi:.4}").parse().unwrap();
        limits.push((lo, hi));
        moving.push(joints.len() - 1);
        at = child;
    }
    if rng.chance(50) {
        joints.push(fixed(rng, &mut at, &mut links, "flange".into()));
    }
    Arm {
        urdf: Urdf {
            name: "fuzz-arm".into(),
            links,
            joints,
            prolog: if rng.chance(50) {
                "<?xml version=\"1.0\"?>\n".into()
            } else {
                String::new()
            },
            junk: String::new(),
            root_tag: "robot".into(),
        },
        moving,
        limits,
        tip: at,
        branches: Vec::new(),
    }
}

/// Joint values inside `limits` (a little in from them).
fn inside(rng: &mut Rng, limits: &[(f64, f64)]) -> Vec<f64> {
    limits
        .iter()
        .map(|&(lo, hi)| lo + (hi - lo) * rng.range(0.05, 0.95))
        .collect()
}

fn joined(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.17}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A URDF robot of the case's own.
struct CaseRobot {
    /// The ROBOT argument.
    path: String,
    /// `--base`/`--tip` flags.
    ends: Vec<String>,
    /// The chain's limits (as generated; for joint values).
    limits: Vec<(f64, f64)>,
    /// The arm as nik should read it, when the file is sound.
    robot: Option<Robot>,
}

/// A URDF of the case's own: mostly a sound arm, else one broken in one
/// of the ways the module comment lists.
fn urdf_robot(b: &mut Builder, n: usize) -> CaseRobot {
    let fixed_runs = if b.rng.chance(3) {
        *b.rng.pick(&[2_000usize, 20_000])
    } else {
        0
    };
    let mut arm = gen_arm(b.rng, n, fixed_runs);
    let mut ends: Vec<String> = Vec::new();
    // A side branch (a gripper finger) off a chain link: the default tip
    // is then ambiguous.
    let inner: Vec<String> = arm
        .moving
        .iter()
        .map(|&j| arm.urdf.joints[j].child.clone())
        .filter(|l| *l != arm.tip)
        .collect();
    if !inner.is_empty() && b.rng.chance(15) {
        let from = inner[b.rng.below(inner.len())].clone();
        arm.urdf.links.push("finger".into());
        arm.urdf.joints.push(Joint {
            name: "finger_joint".into(),
            kind: "prismatic".into(),
            parent: from,
            child: "finger".into(),
            xyz: "0 0.02 0".into(),
            rpy: "0 0 0".into(),
            axis: Some("0 1 0".into()),
            limit: Some((Some("0".into()), Some("0.04".into()))),
            mimic: None,
            inner: String::new(),
        });
        arm.branches.push("finger".into());
        if b.hostile(30) {
            b.mark_naming("a branching tree without --tip", "finger");
        } else {
            ends.extend(["--tip".into(), arm.tip.clone()]);
        }
    }
    // A sub-chain: --base at a chain link.
    let mut first = 0;
    let no_tip = b
        .marks
        .iter()
        .any(|m| m.what.starts_with("a branching tree"));
    if arm.moving.len() > 2 && !no_tip && b.rng.chance(10) {
        first = 1 + b.rng.below(arm.moving.len() - 2);
        let base = arm.urdf.joints[arm.moving[first - 1]].child.clone();
        ends.extend(["--base".into(), base]);
        if !ends.iter().any(|e| e == "--tip") {
            ends.extend(["--tip".into(), arm.tip.clone()]);
        }
    }
    let limits = arm.limits[first..].to_vec();
    let chain_joints: Vec<usize> = arm.moving[first..].to_vec();
    let sane = arm.urdf.render();
    let dir = b.dir.clone();
    let path = dir.join("robot.urdf");
    let robot = {
        let flag = |f: &str| {
            ends.iter()
                .position(|e| e == f)
                .map(|i| ends[i + 1].clone())
        };
        let (base, tip) = (flag("--base"), flag("--tip"));
        if arm.branches.is_empty() || tip.is_some() {
            Robot::from_urdf_str(&sane, "generated", base.as_deref(), tip.as_deref()).ok()
        } else {
            None
        }
    };
    let mut text = None;
    if b.hostile(60) {
        text = break_urdf(b, &mut arm, &chain_joints, &mut ends);
    }
    let text = text.unwrap_or_else(|| arm.urdf.render().into_bytes());
    std::fs::write(&path, text).unwrap();
    CaseRobot {
        path: path.display().to_string(),
        ends,
        limits,
        robot,
    }
}

/// One way to break the arm's file (the structure, or the text: then
/// returned). Marks what must be refused.
fn break_urdf(
    b: &mut Builder,
    arm: &mut Arm,
    chain: &[usize],
    ends: &mut Vec<String>,
) -> Option<Vec<u8>> {
    let u = &mut arm.urdf;
    let pick = chain[b.rng.below(chain.len())];
    let jname = u.joints[pick].name.clone();
    let stiff: Vec<usize> = chain
        .iter()
        .copied()
        .filter(|&j| u.joints[j].kind != "continuous")
        .collect();
    match b.rng.below(22) {
        // Numbers of a moving joint.
        0 => {
            let (v, c) = *b.rng.pick(&[
                ("nan 0 0", Absurd),
                ("0 inf 0", Absurd),
                ("1e308 0 0", Absurd),
                ("0 0 -1e308", Absurd),
                ("1e400 0 0", Absurd),
                ("0.1 0.2", Absurd),
                ("0.1 abc 0", Absurd),
                ("1e3 0 0", Absurd),
                ("-0 1e-320 0", Fine),
                ("300 0 0", Fine),
            ]);
            u.joints[pick].xyz = v.into();
            if c == Absurd {
                b.mark_naming(format!("origin xyz=\"{v}\" of {jname}"), &jname);
            }
        }
        1 => {
            let (v, c) = *b.rng.pick(&[
                ("0 0 1e308", Absurd),
                ("1e20 0 0", Absurd),
                ("nan 0 0", Absurd),
                ("0 -inf 0", Absurd),
                ("0 0", Absurd),
                ("0 0 100", Fine),
                ("7 -7 3", Fine),
            ]);
            u.joints[pick].rpy = v.into();
            if c == Absurd {
                b.mark_naming(format!("origin rpy=\"{v}\" of {jname}"), &jname);
            }
        }
        2 => {
            let (v, c, word) = *b.rng.pick(&[
                ("0 0 0", Absurd, ""),
                ("1e308 0 0", Absurd, "1e308"),
                ("1e200 1e200 0", Absurd, "1e200"),
                ("nan 0 0", Absurd, ""),
                ("1e-300 0 0", Fine, ""),
                ("1 0", Absurd, ""),
                ("x y z", Absurd, ""),
                ("1e-5 0 0", Fine, ""),
                ("1 1 1", Fine, ""),
            ]);
            u.joints[pick].axis = Some(v.into());
            if c == Absurd {
                let word = if word.is_empty() {
                    jname.as_str()
                } else {
                    word
                };
                b.mark_naming(format!("axis xyz=\"{v}\" of {jname}"), word);
            }
        }
        3 if !stiff.is_empty() => {
            let j = stiff[b.rng.below(stiff.len())];
            let jn = u.joints[j].name.clone();
            let prismatic = u.joints[j].kind == "prismatic";
            let (lo, hi, c) = *b.rng.pick(&[
                ("1", "-1", Absurd),
                ("nan", "1", Absurd),
                ("-1", "1e308", Absurd),
                (if prismatic { "-1000" } else { "-20" }, "0", Absurd),
                ("0.5", "0.5", Fine),
            ]);
            u.joints[j].limit = Some((Some(lo.into()), Some(hi.into())));
            if c == Absurd {
                b.mark_naming(format!("limit lower=\"{lo}\" upper=\"{hi}\" of {jn}"), &jn);
            }
        }
        4 if !stiff.is_empty() => {
            let j = stiff[b.rng.below(stiff.len())];
            let jn = u.joints[j].name.clone();
            if b.rng.chance(50) {
                u.joints[j].limit = None;
                b.mark_naming(format!("no <limit> on {jn}"), &jn);
            } else {
                // No lower/upper: URDF's defaults (0, 0).
                u.joints[j].limit = Some((None, None));
            }
        }
        5 => {
            let t = *b.rng.pick(&["planar", "floating", "ball", ""]);
            u.joints[pick].kind = t.into();
            b.mark_naming(format!("a {t:?} joint {jname} on the chain"), &jname);
        }
        6 => {
            u.joints[pick].mimic = Some(u.joints[chain[0]].name.clone());
            b.mark_naming(format!("a mimic joint {jname} on the chain"), &jname);
        }
        7 => {
            // A joint naming a link the file does not define.
            let j = b.rng.below(u.joints.len());
            if b.rng.chance(50) {
                u.joints[j].child = "ghost_link".into();
            } else {
                u.joints[j].parent = "ghost_link".into();
            }
            b.mark_naming("a joint naming a missing link", "ghost_link");
        }
        8 => {
            // A chain link's <link> element missing.
            let l = u.joints[pick].child.clone();
            u.links.retain(|x| *x != l);
            b.mark_naming(format!("link {l} used but not defined"), &l);
        }
        9 | 10 => {
            // A joint cycle of two links below nothing, or a self loop; the
            // base inside it (the walk from there never ends) or not.
            let self_loop = b.rng.chance(40);
            u.links.extend(["loop_a".to_string(), "loop_b".to_string()]);
            let edge = |name: &str, p: &str, c: &str| Joint {
                name: name.into(),
                kind: "revolute".into(),
                parent: p.into(),
                child: c.into(),
                xyz: "0 0 0.1".into(),
                rpy: "0 0 0".into(),
                axis: Some("0 0 1".into()),
                limit: Some((Some("-1".into()), Some("1".into()))),
                mimic: None,
                inner: String::new(),
            };
            if self_loop {
                u.joints.push(edge("spin", "loop_a", "loop_a"));
                u.joints.push(edge("tail", "loop_a", "loop_b"));
            } else {
                u.joints.push(edge("there", "loop_a", "loop_b"));
                u.joints.push(edge("back", "loop_b", "loop_a"));
            }
            match b.rng.below(3) {
                0 => {
                    ends.retain(|_| false);
                    ends.extend(["--base".into(), "loop_a".into()]);
                }
                1 => {
                    ends.retain(|_| false);
                    ends.extend(["--tip".into(), "loop_b".into()]);
                }
                _ => {}
            }
            b.mark(
                Absurd,
                if self_loop {
                    "a joint whose parent is its child"
                } else {
                    "joints that form a cycle"
                },
            );
        }
        11 => {
            // Deeply nested unknown elements (a stack-depth test): what
            // nik does with them is its choice, but it must not crash.
            let depth = *b.rng.pick(&[20_000usize, 100_000]);
            let mut junk = String::with_capacity(depth * 8);
            for _ in 0..depth {
                junk.push_str("<n>");
            }
            for _ in 0..depth {
                junk.push_str("</n>");
            }
            junk.push('\n');
            if b.rng.chance(50) {
                u.junk = junk;
            } else {
                u.joints[pick].inner = junk;
            }
        }
        12 => {
            // An entity bomb.
            u.prolog = "<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n <!ENTITY a \"aaaaaaaaaa\">\n <!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\">\n <!ENTITY c \"&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;\">\n <!ENTITY d \"&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;\">\n <!ENTITY e \"&d;&d;&d;&d;&d;&d;&d;&d;&d;&d;\">\n <!ENTITY f \"&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;\">\n <!ENTITY g \"&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;\">\n <!ENTITY h \"&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;\">\n]>\n".into();
            let text = u.render().replacen("name=\"fuzz-arm\"", "name=\"&h;\"", 1);
            return Some(text.into_bytes());
        }
        13 => {
            // Too many moving joints.
            let extra = 17 + b.rng.below(24);
            let mut at = arm.tip.clone();
            for k in 0..extra {
                let child = format!("extra{k}");
                u.links.push(child.clone());
                u.joints.push(Joint {
                    name: format!("extra_joint_{k}"),
                    kind: "revolute".into(),
                    parent: at.clone(),
                    child: child.clone(),
                    xyz: "0 0 0.05".into(),
                    rpy: "0 0 0".into(),
                    axis: Some("0 1 0".into()),
                    limit: Some((Some("-1".into()), Some("1".into()))),
                    mimic: None,
                    inner: String::new(),
                });
                at = child;
            }
            if let Some(i) = ends.iter().position(|e| e == "--tip") {
                ends[i + 1] = at.clone();
            }
            b.mark_naming(format!("{} moving joints", chain.len() + extra), "16");
        }
        14 => {
            // A 64 KiB name (the chain joint's or a link's).
            let long = "n".repeat(65_536 + b.rng.below(100));
            if b.rng.chance(70) {
                u.joints[pick].name = long;
            } else {
                u.name = long;
            }
        }
        15 => {
            // Malformed text.
            let text = u.render();
            let (t, what) = match b.rng.below(6) {
                0 => {
                    let mut cut = b.rng.below(text.len().saturating_sub(12).max(1));
                    while !text.is_char_boundary(cut) {
                        cut -= 1;
                    }
                    (text[..cut].to_string(), "a truncated file")
                }
                1 => (
                    text.replacen("<link name=\"world\"/>", "<link name=\"world\">", 1),
                    "an unclosed element",
                ),
                2 => (
                    text.replacen("name=\"fuzz-arm\"", "name=\"&bogus;\"", 1),
                    "an undefined entity",
                ),
                3 => (String::new(), "an empty file"),
                4 => (
                    text.replacen("<robot", "<robo", 1)
                        .replacen("</robot>", "</robo>", 1),
                    "a root element other than <robot>",
                ),
                _ => (
                    text.replacen("<link", "<link\u{1} ", 1),
                    "a control character",
                ),
            };
            b.mark(Absurd, what);
            return Some(t.into_bytes());
        }
        16 => {
            // Not UTF-8.
            let mut bytes = u.render().into_bytes();
            let at = bytes.len() / 2;
            bytes.splice(at..at, [0xff, 0xfe, 0xc0]);
            b.mark(Absurd, "a URDF that is not UTF-8");
            return Some(bytes);
        }
        17 => {
            // Duplicates and two roots.
            match b.rng.below(3) {
                0 => {
                    let l = u.links[b.rng.below(u.links.len())].clone();
                    u.links.push(l.clone());
                    b.mark_naming(format!("link {l} defined twice"), &l);
                }
                1 => {
                    let j = u.joints[pick].clone();
                    let mut dup = u.joints[chain[0]].clone();
                    dup.name = j.name.clone();
                    if chain[0] != pick {
                        u.joints[chain[0]] = dup;
                        b.mark_naming(format!("joint {} defined twice", j.name), &j.name);
                    }
                }
                _ => {
                    u.links.push("second_root".into());
                    b.mark_naming("two root links", "second_root");
                }
            }
        }
        18 => {
            // --base / --tip that cannot be.
            ends.retain(|_| false);
            let (flags, what, word): (Vec<&str>, &str, &str) = match b.rng.below(4) {
                0 => (
                    vec!["--base", "nowhere"],
                    "--base naming no link",
                    "nowhere",
                ),
                1 => (vec!["--tip", "nowhere"], "--tip naming no link", "nowhere"),
                2 => (vec!["--tip", "world"], "--tip at the base", "world"),
                _ => (
                    vec!["--base", "LAST", "--tip", "world"],
                    "--tip above --base",
                    "world",
                ),
            };
            for f in flags {
                ends.push(if f == "LAST" {
                    arm.tip.clone()
                } else {
                    f.into()
                });
            }
            b.mark_naming(what, word);
        }
        19 => {
            // A byte-level corruption (may be harmless).
            let text = u.render();
            let p = b.corrupt_bytes(text.into_bytes(), "urdf");
            return Some(std::fs::read(&p).unwrap());
        }
        20 => {
            // Mimic, planar and floating joints off the chain are fine.
            u.links.push("aside".into());
            u.joints.push(Joint {
                name: "aside_joint".into(),
                kind: b.rng.pick(&["floating", "planar", "revolute"]).to_string(),
                parent: "world".into(),
                child: "aside".into(),
                xyz: "0 0 0".into(),
                rpy: "0 0 0".into(),
                axis: None,
                limit: Some((Some("-1".into()), Some("1".into()))),
                mimic: Some(u.joints[chain[0]].name.clone()),
                inner: String::new(),
            });
            if !ends.iter().any(|e| e == "--tip") && arm.branches.is_empty() {
                ends.extend(["--tip".into(), arm.tip.clone()]);
            }
        }
        _ => {
            // A huge file: 100,000 links and fixed joints off the chain.
            let mut text = u.render();
            let close = text.rfind("</robot>").unwrap_or(text.len());
            let mut extra = String::with_capacity(100_000 * 120);
            for k in 0..100_000 {
                let _ = writeln!(
                    extra,
                    "<link name=\"x{k}\"/><joint name=\"xj{k}\" type=\"fixed\"><parent link=\"{}\"/><child link=\"x{k}\"/></joint>",
                    if k == 0 {
                        "world".to_string()
                    } else {
                        format!("x{}", k - 1)
                    }
                );
            }
            text.insert_str(close, &extra);
            if !ends.iter().any(|e| e == "--tip") && arm.branches.is_empty() {
                ends.extend(["--tip".into(), arm.tip.clone()]);
            }
            return Some(text.into_bytes());
        }
    }
    None
}

// --- Picks -------------------------------------------------------------------

/// The quaternion of a pose nik's FK gives.
fn quat(p: &nik_kinematics::Pose) -> [f64; 4] {
    p.quaternion()
}

/// A target for `robot` (FK of joints inside the limits), or hostile
/// coordinates.
fn target(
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
fn orientation(b: &mut Builder, reachable: Option<[f64; 4]>) -> String {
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
fn current(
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
        parts[i] = v.into();
        b.mark(c, format!("--current joint {} = {v}", i + 1));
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

fn six_axis_robot(fix: &Fixtures) -> Robot {
    Robot::from_urdf_file(Path::new(&fix.file("six-axis.urdf")), None, None).unwrap()
}

/// A model for the six-axis arm (or a hostile one): the path, whether it
/// is a pose network, whether it has a cold-start table.
fn model(b: &mut Builder, for_robot: bool) -> (String, bool, bool) {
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
fn targets_file(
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

fn pick_n(b: &mut Builder) -> usize {
    *b.rng.pick(&[1usize, 2, 3, 3, 4, 5, 6, 6, 7])
}

// --- Cases -------------------------------------------------------------------

fn build(index: usize, rng: &mut Rng, fix: &Fixtures, root: &Path) -> Case {
    let mut b = Builder::new(index, rng, fix, root);
    let kind = b.rng.below(100);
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
        _ => search(&mut b),
    }
    b.finish(index)
}

/// `nik ik sim --all --orientation`: --all lists position branches only.
fn ik_all_orientation(b: &mut Builder) {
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
fn ik_learned(b: &mut Builder) {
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
fn ik_batch(b: &mut Builder) {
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
fn search(b: &mut Builder) {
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
fn pinned(fix: &Fixtures, root: &Path) -> Vec<Case> {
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

#[test]
fn hostile_urdf_pose_and_solver_invocations_are_refused_or_answered_truly() {
    let started = std::time::Instant::now();
    let fix = fixtures();
    eprintln!(
        "fuzz_urdf: fixtures in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    fuzz::run_corpus(
        "fuzz_urdf",
        &fix,
        &build,
        Some(&pinned),
        DEFAULT_CASES,
        DEFAULT_SEED,
    );
}
