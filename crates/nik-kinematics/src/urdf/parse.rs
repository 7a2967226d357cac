//! Chain extraction: the links and joints of a URDF file checked as a
//! tree, and the serial chain between a base and a tip link.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use super::error::UrdfError;
use super::xml::{Ctx, check_size, child};
use crate::Vec3;
use crate::bounds::{MAX_ANGLE_RAD, MAX_POSITION_M, check_angle, norm};
use crate::chain::{CONTINUOUS_LIMIT_RAD, Chain, ChainJoint, JointKind, MAX_FIXED_M};
use crate::error::RobotError;
use crate::transform::{Pose, rpy};

struct RawJoint<'a> {
    name: &'a str,
    kind: &'a str,
    parent: &'a str,
    child: &'a str,
    node: roxmltree::Node<'a, 'a>,
}

/// A URDF file's kinematic tree, parsed and checked, from which chains are
/// taken ([`Urdf::chain`]).
pub struct Urdf {
    file: String,
    text: String,
}

impl Urdf {
    /// Deepest nesting of XML elements read (`<robot>` is level 1). Real
    /// robot files nest 3–6 deep (`<robot><joint><origin>`, a few more in
    /// Gazebo plugin blocks); the XML reader recurses per level, so this
    /// bound keeps it far from the stack's end.
    pub const MAX_DEPTH: usize = 256;
    /// Most XML elements read. Real robot files have hundreds to tens of
    /// thousands (a humanoid with every visual and collision tag); this
    /// bounds the memory a file can take (a 100,000-link chain fits).
    pub const MAX_ELEMENTS: usize = 1_000_000;

    /// Reads a URDF file (the text is checked when a chain is taken).
    pub fn from_file(path: &Path) -> Result<Urdf, UrdfError> {
        let text = std::fs::read_to_string(path).map_err(|source| UrdfError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Urdf {
            file: path.display().to_string(),
            text,
        })
    }

    /// URDF text; `source` names it in errors.
    pub fn from_text(text: &str, source: &str) -> Urdf {
        Urdf {
            file: source.to_string(),
            text: text.to_string(),
        }
    }

    /// The serial chain from `base` (default: the root link) to `tip`
    /// (default: the one leaf link below the base; where the tree
    /// branches, [`UrdfError::Branching`] lists the candidate tips).
    pub fn chain(&self, base: Option<&str>, tip: Option<&str>) -> Result<Chain, UrdfError> {
        let file = self.file.as_str();
        check_size(file, &self.text, Urdf::MAX_DEPTH, Urdf::MAX_ELEMENTS)?;
        let options = roxmltree::ParsingOptions {
            allow_dtd: false,
            // A backstop: elements are counted above; text, comment and
            // instruction nodes come beside them.
            nodes_limit: u32::try_from(4 * Urdf::MAX_ELEMENTS).unwrap_or(u32::MAX),
        };
        let doc = roxmltree::Document::parse_with_options(&self.text, options).map_err(|e| {
            UrdfError::Xml {
                file: file.to_string(),
                message: e.to_string(),
            }
        })?;
        let cx = Ctx { file, doc: &doc };
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(cx.element(
                root,
                "document",
                format!(
                    "the root element is <{}>, not <robot>",
                    root.tag_name().name()
                ),
            ));
        }
        let robot_name = root.attribute("name").unwrap_or("urdf");
        // Links and joints are indexed by name so that a file of n links
        // loads in O(n), whatever its size.
        let mut links: Vec<&str> = Vec::new();
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for l in root
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "link")
        {
            let name = cx.required(l, "link", "name")?;
            if link_index.insert(name, links.len()).is_some() {
                return Err(cx.element(l, &format!("link \"{name}\""), "is defined twice".into()));
            }
            links.push(name);
        }
        if links.is_empty() {
            return Err(cx.element(root, "robot", "has no <link>".into()));
        }
        let mut joints: Vec<RawJoint> = Vec::new();
        let mut joint_names: HashSet<&str> = HashSet::new();
        // Per link index: the joint whose child it is.
        let mut parent_of: Vec<Option<usize>> = vec![None; links.len()];
        // Per link name: the joints whose parent it is, in file order.
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for j in root
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "joint")
        {
            let name = cx.required(j, "joint", "name")?;
            let owner = format!("joint \"{name}\"");
            if !joint_names.insert(name) {
                return Err(cx.element(j, &owner, "is defined twice".into()));
            }
            let kind = cx.required(j, &owner, "type")?;
            let link_of = |tag: &str| -> Result<(&str, usize), UrdfError> {
                let el = child(j, tag)
                    .ok_or_else(|| cx.element(j, &owner, format!("has no <{tag} link=...>")))?;
                let link = cx.required(el, &owner, "link")?;
                match link_index.get(link) {
                    Some(&i) => Ok((link, i)),
                    None => Err(cx.attribute(
                        el,
                        &owner,
                        "link",
                        link,
                        "names no <link> of this file".into(),
                    )),
                }
            };
            let (parent, _) = link_of("parent")?;
            let (child_link, ci) = link_of("child")?;
            if let Some(other) = parent_of[ci] {
                return Err(cx.element(
                    j,
                    &owner,
                    format!(
                        "link \"{child_link}\" already has the parent joint \"{}\"; a URDF is a tree",
                        joints[other].name
                    ),
                ));
            }
            parent_of[ci] = Some(joints.len());
            children.entry(parent).or_default().push(joints.len());
            joints.push(RawJoint {
                name,
                kind,
                parent,
                child: child_link,
                node: j,
            });
        }
        // Every link has at most one parent joint; a loop is then a walk
        // up the parents that comes back to itself. Each link is walked
        // once (0: not yet, 1: on this walk, 2: done), so this is O(n) and
        // no later search can run round a loop.
        let mut state = vec![0u8; links.len()];
        let mut walk: Vec<usize> = Vec::new();
        for start in 0..links.len() {
            let mut at = start;
            let mut looped = false;
            while state[at] != 2 {
                if state[at] == 1 {
                    looped = true;
                    break;
                }
                state[at] = 1;
                walk.push(at);
                match parent_of[at] {
                    Some(j) => at = link_index[joints[j].parent],
                    None => break,
                }
            }
            if looped {
                // The loop's links, child to parent from `at`; the joint
                // named is the loop's last in the file.
                let from = walk.iter().position(|&l| l == at).expect("on the walk");
                let cycle = &walk[from..];
                let joint_of = |l: usize| parent_of[l].expect("a loop link has a parent");
                let k = (0..cycle.len())
                    .max_by_key(|&k| joint_of(cycle[k]))
                    .expect("a loop has a link");
                // Parent to child, starting at the closing joint's child.
                let m = cycle.len();
                let path: Vec<String> = (0..=m)
                    .map(|s| links[cycle[(k + m - s % m) % m]].to_string())
                    .collect();
                return Err(UrdfError::Loop {
                    file: file.to_string(),
                    joint: joints[joint_of(cycle[k])].name.to_string(),
                    links: path,
                });
            }
            for &l in &walk {
                state[l] = 2;
            }
            walk.clear();
        }
        let roots: Vec<&str> = links
            .iter()
            .zip(&parent_of)
            .filter(|(_, p)| p.is_none())
            .map(|(l, _)| *l)
            .collect();
        if roots.len() != 1 {
            // No loop and at least one link: there is a root.
            return Err(UrdfError::Tree {
                file: file.to_string(),
                message: format!(
                    "{} root links ({}); a URDF has exactly one",
                    roots.len(),
                    roots.join(", ")
                ),
            });
        }
        let known = || links.join(", ");
        let check_link = |l: &str, which: &'static str| -> Result<(), UrdfError> {
            if link_index.contains_key(l) {
                Ok(())
            } else {
                Err(UrdfError::UnknownLink {
                    file: file.to_string(),
                    link: l.to_string(),
                    which,
                    known: known(),
                })
            }
        };
        let base = base.unwrap_or(roots[0]);
        check_link(base, "base")?;
        let no_kids: Vec<usize> = Vec::new();
        let tip = match tip {
            Some(t) => {
                check_link(t, "tip")?;
                t
            }
            None => {
                // The leaves below the base, and the first fork (depth
                // first, the first link with several children is the one
                // where the single path from the base splits).
                let mut leaves: Vec<&str> = Vec::new();
                let mut fork = None;
                let mut stack = vec![base];
                while let Some(l) = stack.pop() {
                    let kids = children.get(l).unwrap_or(&no_kids);
                    if kids.is_empty() {
                        leaves.push(l);
                    }
                    if kids.len() > 1 && fork.is_none() {
                        fork = Some(l);
                    }
                    stack.extend(kids.iter().rev().map(|&j| joints[j].child));
                }
                if leaves.len() != 1 {
                    return Err(UrdfError::Branching {
                        file: file.to_string(),
                        base: base.to_string(),
                        fork: fork.unwrap_or(base).to_string(),
                        candidates: leaves.iter().map(|l| l.to_string()).collect(),
                    });
                }
                leaves[0]
            }
        };
        // The joints from the tip up to the base (the tree has no loop).
        let mut path = Vec::new();
        let mut at = tip;
        while at != base {
            match parent_of[link_index[at]] {
                Some(j) => {
                    path.push(j);
                    at = joints[j].parent;
                }
                None => {
                    return Err(UrdfError::NotBelow {
                        file: file.to_string(),
                        base: base.to_string(),
                        tip: tip.to_string(),
                    });
                }
            }
        }
        path.reverse();
        let mut acc = Pose::IDENTITY;
        let mut chain = Vec::new();
        for &ji in &path {
            let raw = &joints[ji];
            let owner = format!("joint \"{}\"", raw.name);
            let origin = match child(raw.node, "origin") {
                Some(o) => {
                    let xyz = cx.numbers_or::<3>(o, &owner, "xyz", [0.0; 3])?;
                    if norm(xyz) > MAX_FIXED_M {
                        return Err(cx.attribute(
                            o,
                            &owner,
                            "xyz",
                            o.attribute("xyz").unwrap_or(""),
                            format!(
                                "is not a plausible offset: it must be at most {MAX_FIXED_M} m long"
                            ),
                        ));
                    }
                    let r = cx.numbers_or::<3>(o, &owner, "rpy", [0.0; 3])?;
                    // The bound robot files put on angles, in their words,
                    // quoting the number as written (`1e308` has 309 digits).
                    if let Some(k) = (0..3).find(|&k| check_angle(r[k]).is_err()) {
                        let text = o.attribute("rpy").unwrap_or("");
                        let word = text.split_whitespace().nth(k).unwrap_or("");
                        return Err(cx.attribute(
                            o,
                            &owner,
                            "rpy",
                            text,
                            format!(
                                "`{word}` is not a plausible angle: |value| must be at most 4π ({MAX_ANGLE_RAD:.4}) rad"
                            ),
                        ));
                    }
                    Pose::new(rpy(r[0], r[1], r[2]), xyz)
                }
                None => Pose::IDENTITY,
            };
            let kind = match raw.kind {
                "fixed" => {
                    acc = acc.compose(&origin);
                    continue;
                }
                "revolute" => JointKind::Revolute,
                "continuous" => JointKind::Continuous,
                "prismatic" => JointKind::Prismatic,
                other => {
                    return Err(cx.attribute(
                        raw.node,
                        &owner,
                        "type",
                        other,
                        match other {
                            "floating" | "planar" => "is not supported on a serial chain (nik handles revolute, continuous, prismatic and fixed joints)".into(),
                            _ => "is not a URDF joint type (revolute, continuous, prismatic, fixed, floating, planar)".into(),
                        },
                    ));
                }
            };
            if let Some(m) = child(raw.node, "mimic") {
                return Err(UrdfError::Mimic {
                    file: file.to_string(),
                    joint: raw.name.to_string(),
                    mimicked: m.attribute("joint").unwrap_or("?").to_string(),
                });
            }
            let axis = match child(raw.node, "axis") {
                Some(a) => {
                    let text = cx.required(a, &owner, "xyz")?;
                    let v: Vec3 = cx.numbers::<3>(a, &owner, "xyz", text)?;
                    // Scaled by the largest component first, so that no
                    // square under- or overflows (`1e-300 0 0` is x).
                    let big = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
                    if big == 0.0 {
                        return Err(cx.attribute(
                            a,
                            &owner,
                            "xyz",
                            text,
                            "is not a direction: a moving joint needs a non-zero axis".into(),
                        ));
                    }
                    let v = v.map(|c| c / big);
                    let len = norm(v);
                    if big * len > MAX_POSITION_M {
                        return Err(cx.attribute(
                            a,
                            &owner,
                            "xyz",
                            text,
                            format!(
                                "is not a plausible direction: its length must be at most {MAX_POSITION_M} (nik normalises it)"
                            ),
                        ));
                    }
                    v.map(|c| c / len)
                }
                None => [1.0, 0.0, 0.0],
            };
            let (min, max) = if kind == JointKind::Continuous {
                (-CONTINUOUS_LIMIT_RAD, CONTINUOUS_LIMIT_RAD)
            } else {
                let l = child(raw.node, "limit").ok_or_else(|| {
                    cx.element(
                        raw.node,
                        &owner,
                        format!("a {} joint needs a <limit lower upper>", raw.kind),
                    )
                })?;
                let [lo] = cx.numbers_or::<1>(l, &owner, "lower", [0.0])?;
                let [hi] = cx.numbers_or::<1>(l, &owner, "upper", [0.0])?;
                if lo > hi {
                    return Err(cx.attribute(
                        l,
                        &owner,
                        "lower",
                        l.attribute("lower").unwrap_or(""),
                        format!("is above upper ({hi})"),
                    ));
                }
                (lo, hi)
            };
            chain.push(ChainJoint {
                name: raw.name.to_string(),
                kind,
                origin: acc.compose(&origin),
                axis,
                min,
                max,
            });
            acc = Pose::IDENTITY;
        }
        Chain::new(robot_name, chain, acc, base, tip).map_err(|e| match e {
            RobotError::Invalid { field, message, .. } => RobotError::Invalid {
                path: file.to_string(),
                field,
                message,
            }
            .into(),
            other => other.into(),
        })
    }
}

impl Chain {
    /// The chain from `base` to `tip` of a URDF file (see [`Urdf::chain`]
    /// for the defaults).
    pub fn from_urdf_file(
        path: &Path,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Chain, UrdfError> {
        Urdf::from_file(path)?.chain(base, tip)
    }

    /// [`Chain::from_urdf_file`] on URDF text; `source` names it in errors.
    pub fn from_urdf_str(
        text: &str,
        source: &str,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Chain, UrdfError> {
        Urdf::from_text(text, source).chain(base, tip)
    }
}
