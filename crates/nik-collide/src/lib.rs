//! Collision checking for nik: is an arm at joints `q` clear of itself
//! and of the world around it, and by how much?
//!
//! A [`CollisionModel`] is built from a URDF chain's `<collision>`
//! elements (box, cylinder, sphere, mesh — STL binary and ASCII, OBJ,
//! COLLADA — read through nik-scene, `package://` resolved the same way
//! the viewer does), each on the chain frame that carries it
//! (`nik_kinematics::Chain::link_frames`; links below fixed joints, and
//! below joints off the chain, which are held at zero, ride on the frame
//! above them). Primitives are exact; a mesh is replaced by its convex
//! hull (parry's quickhull), which contains the mesh: a hull can report
//! a collision the exact mesh would not, never miss one. How far the
//! hulls reach beyond the meshes is measured in `tests/hull.rs`.
//!
//! Self-collision pairs are every pair of links except those joined by
//! one moving joint (adjacent) or rigidly (links joined by fixed joints
//! are one body, as MoveIt treats them), those on one chain frame, and
//! those an SRDF file's `<disable_collisions>` names
//! ([`CollisionModel::disable_srdf`]). A [`nik_scene::World`]'s obstacles
//! (boxes, spheres, cylinders, meshes as hulls, in the base frame) are
//! checked against every link ([`CollisionModel::with_world`]). A pair
//! collides when its signed distance is at most the margin
//! ([`DEFAULT_MARGIN_M`], [`CollisionModel::with_margin`]).
//!
//! [`CollisionModel::check`] gives the whole [`Verdict`] (colliding
//! pairs, the smallest signed distance and its pair);
//! [`CollisionModel::is_free`] answers yes or no as fast as it can
//! (bounding spheres first, the first colliding pair ends it) and is
//! what solvers are to call, through [`FreeCheck`] (which closures
//! `Fn(&[f64]) -> bool` implement too). The geometry is parry3d-f64's
//! (GJK, EPA, quickhull), not nik's own.
//!
//! This crate must not depend on machine learning, ROS or the viewer: it
//! knows kinematics (nik-kinematics), scene files (nik-scene) and parry.

mod batch;
mod model;
mod srdf;

use std::path::PathBuf;

pub use batch::{BatchError, joints_header, read_joints, verdicts_csv};
pub use model::{CollisionModel, FreeCheck, Pair, Verdict, adjacent_pairs};
pub use srdf::{DisabledPair, SrdfError, parse_srdf, read_srdf};

/// The default safety margin, m: two bodies closer than this collide.
/// A real arm's calibration and a mesh's tessellation are both off by
/// about a millimetre; 5 mm keeps an answer clear of both without
/// refusing the tight poses arms work in.
pub const DEFAULT_MARGIN_M: f64 = 0.005;

/// The largest margin accepted, m.
pub const MAX_MARGIN_M: f64 = 1.0;

/// Why a collision model was not built or a check not made.
#[derive(Debug, thiserror::Error)]
pub enum CollideError {
    #[error(transparent)]
    Geometry(#[from] nik_scene::GeometryError),
    #[error(transparent)]
    Srdf(#[from] SrdfError),
    #[error(transparent)]
    World(#[from] nik_scene::WorldError),
    #[error("link `{link}`: collision mesh {} spans no volume (no convex hull)", file.display())]
    FlatMesh { link: String, file: PathBuf },
    #[error("world object `{object}`: mesh `{file}` spans no volume (no convex hull)")]
    FlatObstacle { object: String, file: String },
    #[error("collision margin {value}: must be a number of metres in 0..={MAX_MARGIN_M}")]
    Margin { value: f64 },
    #[error("{got} joint values given, the chain has {expected} joints")]
    JointCount { expected: usize, got: usize },
    #[error("joint {index} = {value}: not a finite number")]
    Joint { index: usize, value: f64 },
}
