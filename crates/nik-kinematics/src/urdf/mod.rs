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
//! and value. A file that is not a tree (a joint loop, a link with two
//! parent joints, a name defined twice, a joint naming no link of the
//! file) is refused before any chain is searched, and one nested deeper
//! than [`Urdf::MAX_DEPTH`] or with more than [`Urdf::MAX_ELEMENTS`]
//! elements before it is parsed. Loading is linear in the file's size.
//!
//! [`ChainJoint`]: crate::ChainJoint

mod error;
mod parse;
mod write;
mod xml;

pub use error::{BadAttribute, UrdfError};
pub use parse::Urdf;
