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
