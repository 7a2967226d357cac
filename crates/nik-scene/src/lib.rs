//! Scene geometry for nik: what the arm and the world around it are made
//! of, read once for every crate that needs it (the viewer draws it,
//! nik-collide checks collisions against it).
//!
//! * [`mesh`]: triangle meshes — loading (STL binary and ASCII, COLLADA,
//!   OBJ), `package://NAME/...` resolution ([`PackagePaths`]: the
//!   explicit `NAME=DIR` pairs, `ROS_PACKAGE_PATH`, the folders above the
//!   URDF), primitives and simplification.
//! * [`urdf_geometry`]: a URDF chain's `<visual>` or `<collision>`
//!   elements on the chain frames that carry them, and the link tree.
//! * [`World`] files: obstacles in the robot's base frame
//!   (docs/WORLD.md), every field checked and named in errors.
//!
//! This crate must not depend on the viewer, machine learning, ROS or a
//! collision library: it knows kinematics (nik-kinematics) and file
//! formats only.

pub mod mesh;
mod urdf;
mod world;

pub use mesh::{MeshError, PackagePaths, TriMesh};
pub use urdf::{
    Element, Geometry, GeometryError, LinkGeometry, TreeJoint, UrdfGeometry, urdf_geometry,
};
pub use world::{MAX_WORLD_M, Object, Shape, WORLD_MESH_TRIANGLES, World, WorldError};
