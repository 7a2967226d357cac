//! URDF generation: the file's structure, sound serial arms with side
//! branches, and the case's own URDF robot.

use super::broken::break_urdf;
use super::*;

// --- URDF generation ---------------------------------------------------------

#[derive(Clone)]
pub(crate) struct Joint {
    pub(crate) name: String,
    pub(crate) kind: String,
    pub(crate) parent: String,
    pub(crate) child: String,
    pub(crate) xyz: String,
    pub(crate) rpy: String,
    pub(crate) axis: Option<String>,
    pub(crate) limit: Option<(Option<String>, Option<String>)>,
    pub(crate) mimic: Option<String>,
    /// Extra XML inside the element.
    pub(crate) inner: String,
}

#[derive(Clone)]
pub(crate) struct Urdf {
    pub(crate) name: String,
    pub(crate) links: Vec<String>,
    pub(crate) joints: Vec<Joint>,
    /// Before `<robot>` (an XML declaration, a DOCTYPE).
    pub(crate) prolog: String,
    /// Extra XML inside `<robot>`.
    pub(crate) junk: String,
    pub(crate) root_tag: String,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Urdf {
    pub(crate) fn render(&self) -> String {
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
pub(crate) struct Arm {
    pub(crate) urdf: Urdf,
    pub(crate) moving: Vec<usize>,
    pub(crate) limits: Vec<(f64, f64)>,
    /// The chain's last link (the default tip).
    pub(crate) tip: String,
    /// Leaves of side branches (a default tip is then ambiguous).
    pub(crate) branches: Vec<String>,
}

pub(crate) fn num(rng: &mut Rng, lo: f64, hi: f64) -> String {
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
pub(crate) fn inside(rng: &mut Rng, limits: &[(f64, f64)]) -> Vec<f64> {
    limits
        .iter()
        .map(|&(lo, hi)| lo + (hi - lo) * rng.range(0.05, 0.95))
        .collect()
}

pub(crate) fn joined(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.17}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A URDF robot of the case's own.
pub(crate) struct CaseRobot {
    /// The ROBOT argument.
    pub(crate) path: String,
    /// `--base`/`--tip` flags.
    pub(crate) ends: Vec<String>,
    /// The chain's limits (as generated; for joint values).
    pub(crate) limits: Vec<(f64, f64)>,
    /// The arm as nik should read it, when the file is sound.
    pub(crate) robot: Option<Robot>,
}

/// A URDF of the case's own: mostly a sound arm, else one broken in one
/// of the ways the module comment lists.
pub(crate) fn urdf_robot(b: &mut Builder, n: usize) -> CaseRobot {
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
