//! URDF robot files: the serial chain between a base and a tip link, read
//! with `roxmltree` (a small, dependency-free XML reader).
//!
//! Only what kinematics needs is read: every `<link name>`, and every
//! `<joint>`'s `name`, `type`, `<parent link>`, `<child link>`,
//! `<origin xyz rpy>`, `<axis xyz>`, `<limit lower upper>` and `<mimic>`.
//! Visuals, collisions, inertials, meshes, transmissions and Gazebo tags
//! are ignored (meshes are never opened). Fixed joints are folded into the
//! neighbouring transforms; revolute, continuous and prismatic joints
//! become [`ChainJoint`]s; mimic, floating and planar joints on the chain
//! are refused with a message naming them. Every malformed element gets a
//! [`UrdfError`] naming the file, line, joint or link, element, attribute
//! and value.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::Vec3;
use crate::chain::{CONTINUOUS_LIMIT_RAD, Chain, ChainJoint, JointKind};
use crate::error::RobotError;
use crate::transform::{Pose, rpy};

/// What is wrong with a URDF file or the chain asked of it.
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    #[error("cannot read URDF file {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("URDF file {file}: not well-formed XML: {message}")]
    Xml { file: String, message: String },
    /// An attribute whose value cannot be used.
    #[error(transparent)]
    Attribute(Box<BadAttribute>),
    /// A required element or attribute that is absent, or one that is
    /// wrong as a whole.
    #[error("URDF file {file}, line {line}: {owner}: {message}")]
    Element {
        file: String,
        line: u32,
        owner: String,
        message: String,
    },
    #[error(
        "URDF file {file}: joint \"{joint}\" mimics joint \"{mimicked}\"; nik does not support mimic joints on the chain (choose a tip link before it)"
    )]
    Mimic {
        file: String,
        joint: String,
        mimicked: String,
    },
    #[error("URDF file {file}: no link \"{link}\" (the {which} link); links: {known}")]
    UnknownLink {
        file: String,
        link: String,
        which: &'static str,
        known: String,
    },
    #[error(
        "URDF file {file}: the tree branches below link \"{base}\", so the tip is ambiguous; choose a tip link among: {}",
        .candidates.join(", ")
    )]
    Branching {
        file: String,
        base: String,
        candidates: Vec<String>,
    },
    #[error("URDF file {file}: link \"{tip}\" is not below link \"{base}\"; no chain joins them")]
    NotBelow {
        file: String,
        base: String,
        tip: String,
    },
    #[error("URDF file {file}: {message}")]
    Tree { file: String, message: String },
    #[error(transparent)]
    Chain(#[from] RobotError),
}

/// An attribute whose value cannot be used ([`UrdfError::Attribute`]).
#[derive(Debug, thiserror::Error)]
#[error("URDF file {file}, line {line}: {owner}: <{element} {attribute}=\"{value}\"> {message}")]
pub struct BadAttribute {
    pub file: String,
    pub line: u32,
    /// `joint "elbow"`, `link "base"` or `robot`.
    pub owner: String,
    pub element: String,
    pub attribute: String,
    pub value: String,
    pub message: String,
}

struct RawJoint<'a> {
    name: &'a str,
    kind: &'a str,
    parent: &'a str,
    child: &'a str,
    node: roxmltree::Node<'a, 'a>,
}

struct Ctx<'a> {
    file: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn line(&self, node: roxmltree::Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    fn element(&self, node: roxmltree::Node, owner: &str, message: String) -> UrdfError {
        UrdfError::Element {
            file: self.file.to_string(),
            line: self.line(node),
            owner: owner.to_string(),
            message,
        }
    }

    fn attribute(
        &self,
        node: roxmltree::Node,
        owner: &str,
        attribute: &str,
        value: &str,
        message: String,
    ) -> UrdfError {
        UrdfError::Attribute(Box::new(BadAttribute {
            file: self.file.to_string(),
            line: self.line(node),
            owner: owner.to_string(),
            element: node.tag_name().name().to_string(),
            attribute: attribute.to_string(),
            value: value.to_string(),
            message,
        }))
    }

    /// A required attribute.
    fn required<'n>(
        &self,
        node: roxmltree::Node<'n, 'n>,
        owner: &str,
        attribute: &str,
    ) -> Result<&'n str, UrdfError> {
        node.attribute(attribute).ok_or_else(|| {
            self.element(
                node,
                owner,
                format!(
                    "<{}> needs the attribute `{attribute}`",
                    node.tag_name().name()
                ),
            )
        })
    }

    /// `count` finite numbers separated by whitespace.
    fn numbers<const N: usize>(
        &self,
        node: roxmltree::Node,
        owner: &str,
        attribute: &str,
        text: &str,
    ) -> Result<[f64; N], UrdfError> {
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != N {
            return Err(self.attribute(
                node,
                owner,
                attribute,
                text,
                format!("needs {N} number{}", if N == 1 { "" } else { "s" }),
            ));
        }
        let mut out = [0.0; N];
        for (o, p) in out.iter_mut().zip(&parts) {
            *o = match p.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                Ok(_) => {
                    return Err(self.attribute(
                        node,
                        owner,
                        attribute,
                        text,
                        format!("`{p}` is not a finite number"),
                    ));
                }
                Err(_) => {
                    return Err(self.attribute(
                        node,
                        owner,
                        attribute,
                        text,
                        format!("`{p}` is not a number"),
                    ));
                }
            };
        }
        Ok(out)
    }

    /// An optional attribute of `count` numbers with a default.
    fn numbers_or<const N: usize>(
        &self,
        node: roxmltree::Node,
        owner: &str,
        attribute: &str,
        default: [f64; N],
    ) -> Result<[f64; N], UrdfError> {
        match node.attribute(attribute) {
            Some(text) => self.numbers::<N>(node, owner, attribute, text),
            None => Ok(default),
        }
    }
}

fn child<'a>(node: roxmltree::Node<'a, 'a>, name: &str) -> Option<roxmltree::Node<'a, 'a>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == name)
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
                // The leaves below the base.
                let mut leaves = Vec::new();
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
                    stack.extend(kids.into_iter().rev());
                }
                if leaves.len() != 1 {
                    return Err(UrdfError::Branching {
                        file: file.to_string(),
                        base: base.to_string(),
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

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Chain {
    /// The chain as URDF text: links `base_link`, one per joint and
    /// `tip_link`, each moving joint with its origin (xyz + rpy), axis and
    /// limits (continuous joints without), and a fixed joint `tip` to the
    /// tip link. Numbers are written so that they read back exactly;
    /// reading the text back ([`Chain::from_urdf_str`], default base and
    /// tip) gives a chain with the same FK to rounding (1e-15).
    pub fn to_urdf(&self) -> String {
        let num = |v: f64| format!("{v:?}");
        let v3 = |v: [f64; 3]| format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]));
        let rpy3 = |m: &crate::transform::Mat3| {
            let (r, p, y) = crate::transform::to_rpy(m);
            v3([r, p, y])
        };
        let taken = |name: &str| {
            name == self.base_link()
                || name == self.tip_link()
                || self.joints().iter().any(|j| j.name == name)
        };
        let mut links = vec![self.base_link().to_string()];
        for j in self.joints() {
            let mut l = format!("{}_link", j.name);
            while taken(&l) || links.contains(&l) {
                l.push('_');
            }
            links.push(l);
        }
        let mut tip_joint = "tip".to_string();
        while taken(&tip_joint) {
            tip_joint.push('_');
        }
        let mut out = format!(
            "<?xml version=\"1.0\"?>\n<!-- written by nik from the chain \"{}\" ({} to {}) -->\n<robot name=\"{}\">\n",
            xml_escape(self.name()).replace("--", "- -"),
            xml_escape(self.base_link()).replace("--", "- -"),
            xml_escape(self.tip_link()).replace("--", "- -"),
            xml_escape(self.name())
        );
        for l in links.iter().map(String::as_str).chain([self.tip_link()]) {
            out += &format!("  <link name=\"{}\"/>\n", xml_escape(l));
        }
        for (i, j) in self.joints().iter().enumerate() {
            out += &format!(
                "  <joint name=\"{}\" type=\"{}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n    <axis xyz=\"{}\"/>\n",
                xml_escape(&j.name),
                j.kind.as_str(),
                xml_escape(&links[i]),
                xml_escape(&links[i + 1]),
                v3(j.origin.translation),
                rpy3(&j.origin.rotation),
                v3(j.axis),
            );
            if j.kind != JointKind::Continuous {
                out += &format!(
                    "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>\n",
                    num(j.min),
                    num(j.max)
                );
            }
            out += "  </joint>\n";
        }
        out += &format!(
            "  <joint name=\"{}\" type=\"fixed\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n  </joint>\n</robot>\n",
            xml_escape(&tip_joint),
            xml_escape(links.last().expect("the base link")),
            xml_escape(self.tip_link()),
            v3(self.tip().translation),
            rpy3(&self.tip().rotation),
        );
        out
    }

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
