//! Chain extraction: the links and joints of a URDF file checked as a
//! tree, and the serial chain between a base and a tip link.

use std::collections::HashMap;
use std::path::Path;

use super::error::UrdfError;
use super::xml::{Ctx, child};
use crate::Vec3;
use crate::chain::{CONTINUOUS_LIMIT_RAD, Chain, ChainJoint, JointKind};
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
        let doc = roxmltree::Document::parse(&self.text).map_err(|e| UrdfError::Xml {
            file: file.to_string(),
            message: e.to_string(),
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
        // Links.
        let mut links: Vec<&str> = Vec::new();
        for l in root
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "link")
        {
            let name = cx.required(l, "link", "name")?;
            if links.contains(&name) {
                return Err(cx.element(l, &format!("link \"{name}\""), "is defined twice".into()));
            }
            links.push(name);
        }
        if links.is_empty() {
            return Err(cx.element(root, "robot", "has no <link>".into()));
        }
        // Joints.
        let mut joints: Vec<RawJoint> = Vec::new();
        let mut parent_of: HashMap<&str, usize> = HashMap::new();
        for j in root
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "joint")
        {
            let name = cx.required(j, "joint", "name")?;
            let owner = format!("joint \"{name}\"");
            if joints.iter().any(|o| o.name == name) {
                return Err(cx.element(j, &owner, "is defined twice".into()));
            }
            let kind = cx.required(j, &owner, "type")?;
            let link_of = |tag: &str| -> Result<&str, UrdfError> {
                let el = child(j, tag)
                    .ok_or_else(|| cx.element(j, &owner, format!("has no <{tag} link=...>")))?;
                let link = cx.required(el, &owner, "link")?;
                if !links.contains(&link) {
                    return Err(cx.attribute(
                        el,
                        &owner,
                        "link",
                        link,
                        "names no <link> of this file".into(),
                    ));
                }
                Ok(link)
            };
            let parent = link_of("parent")?;
            let child_link = link_of("child")?;
            if let Some(&other) = parent_of.get(child_link) {
                return Err(cx.element(
                    j,
                    &owner,
                    format!(
                        "link \"{child_link}\" already has the parent joint \"{}\"; a URDF is a tree",
                        joints[other].name
                    ),
                ));
            }
            parent_of.insert(child_link, joints.len());
            joints.push(RawJoint {
                name,
                kind,
                parent,
                child: child_link,
                node: j,
            });
        }
        let roots: Vec<&str> = links
            .iter()
            .copied()
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        if roots.len() != 1 {
            return Err(UrdfError::Tree {
                file: file.to_string(),
                message: if roots.is_empty() {
                    "every link has a parent joint: the joints form a loop".into()
                } else {
                    format!(
                        "{} root links ({}); a URDF has exactly one",
                        roots.len(),
                        roots.join(", ")
                    )
                },
            });
        }
        let known = || links.join(", ");
        let check_link = |l: &str, which: &'static str| -> Result<(), UrdfError> {
            if links.contains(&l) {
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
        let tip = match tip {
            Some(t) => {
                check_link(t, "tip")?;
                t
            }
            None => {
                // The leaves below the base, and the first fork (depth
                // first, the first link with several children is the one
                // where the single path from the base splits).
                let mut leaves = Vec::new();
                let mut fork = None;
                let mut stack = vec![base];
                while let Some(l) = stack.pop() {
                    let kids: Vec<&str> = joints
                        .iter()
                        .filter(|j| j.parent == l)
                        .map(|j| j.child)
                        .collect();
                    if kids.is_empty() {
                        leaves.push(l.to_string());
                    }
                    if kids.len() > 1 && fork.is_none() {
                        fork = Some(l);
                    }
                    stack.extend(kids.into_iter().rev());
                }
                if leaves.len() != 1 {
                    return Err(UrdfError::Branching {
                        file: file.to_string(),
                        base: base.to_string(),
                        fork: fork.unwrap_or(base).to_string(),
                        candidates: leaves,
                    });
                }
                links
                    .iter()
                    .copied()
                    .find(|l| *l == leaves[0])
                    .expect("a leaf is a link")
            }
        };
        // The joints from the tip up to the base.
        let mut path = Vec::new();
        let mut at = tip;
        while at != base {
            match parent_of.get(at) {
                Some(&j) => {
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
            if path.len() > joints.len() {
                return Err(UrdfError::Tree {
                    file: file.to_string(),
                    message: "the joints form a loop".into(),
                });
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
                    let r = cx.numbers_or::<3>(o, &owner, "rpy", [0.0; 3])?;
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
                    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    if len < 1e-9 {
                        return Err(cx.attribute(
                            a,
                            &owner,
                            "xyz",
                            text,
                            "is not a direction: a moving joint needs a non-zero axis".into(),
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
