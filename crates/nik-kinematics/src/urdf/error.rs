//! What can be wrong with a URDF file or the chain asked of it.

use std::path::PathBuf;

use crate::error::RobotError;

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
        "URDF file {file}: the tree below link \"{base}\" branches at link \"{fork}\", so the tip is ambiguous; choose a tip link among: {}",
        .candidates.join(", ")
    )]
    Branching {
        file: String,
        base: String,
        /// The first link below `base` with more than one child.
        fork: String,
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
    /// Joints that run in a loop, so the links are not a tree: `joint` is
    /// the loop's last joint in the file, `links` the loop from that
    /// joint's child, parent to child, back to it (`[l, l]` for a joint
    /// from a link to itself).
    #[error(
        "URDF file {file}: joint \"{joint}\" closes a loop of joints ({}); a URDF is a tree",
        .links.join(" -> ")
    )]
    Loop {
        file: String,
        joint: String,
        links: Vec<String>,
    },
    /// Elements nested deeper than [`Urdf::MAX_DEPTH`](super::Urdf::MAX_DEPTH).
    #[error(
        "URDF file {file}, line {line}: XML elements nest more than {limit} deep; a robot file needs a handful of levels"
    )]
    TooDeep {
        file: String,
        line: u32,
        limit: usize,
    },
    /// More than [`Urdf::MAX_ELEMENTS`](super::Urdf::MAX_ELEMENTS) elements.
    #[error(
        "URDF file {file}: more than {limit} XML elements; nik reads robot files up to that size"
    )]
    TooManyElements { file: String, limit: usize },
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
