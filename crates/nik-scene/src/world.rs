//! World files: the obstacles around an arm (docs/WORLD.md).
//!
//! A TOML file of `[[object]]` tables, each a shape (`box`, `sphere`,
//! `cylinder`) with its size and its pose in the robot's base frame
//! (`position`, m; `rotation`, a quaternion `qx,qy,qz,qw`, normalised on
//! reading). The viewer draws them and collision checking (nik-collide)
//! tests the arm against them, so the format says only what an obstacle
//! is, not how it is drawn or checked.

use std::path::{Path, PathBuf};

use nik_kinematics::{Mat3, Pose, Vec3};

use crate::mesh::{MeshError, PackagePaths, TriMesh};
use serde::{Deserialize, Serialize};

/// Largest size or distance from the base a world object may have, m
/// (nik's limit on positions).
pub const MAX_WORLD_M: f64 = nik_kinematics::MAX_POSITION_M;

/// A world file refused.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("cannot read world file {}: {source}", file.display())]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("world file {}: {message}", file.display())]
    Parse { file: PathBuf, message: String },
    /// A mesh object's file could not be found or read.
    #[error("world file {}, object {index} (`{name}`): `file`: {error}", file.display())]
    Mesh {
        file: PathBuf,
        index: usize,
        name: String,
        error: Box<MeshError>,
    },
    /// A field of one object is out of range.
    #[error("world file {}, object {index} (`{name}`): `{field}` = {value}: {reason}", file.display())]
    Invalid {
        file: PathBuf,
        /// 1-based, in file order.
        index: usize,
        name: String,
        field: &'static str,
        value: String,
        reason: &'static str,
    },
}

/// One obstacle's shape, sizes in metres.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Shape {
    /// A box of full edge lengths `size` = [x, y, z], centred on its pose.
    Box { size: Vec3 },
    /// A sphere about its pose's origin.
    Sphere { radius: f64 },
    /// A cylinder along its pose's z axis, centred on its origin.
    Cylinder { radius: f64, length: f64 },
    /// A triangle mesh (STL, COLLADA, OBJ) in the object's frame, its
    /// vertices multiplied by `scale`; `file` as written (relative to the
    /// world file, `package://` or `file://`), `mesh` as loaded and
    /// simplified to [`WORLD_MESH_TRIANGLES`].
    Mesh {
        file: String,
        scale: Vec3,
        #[serde(skip)]
        mesh: TriMesh,
    },
}

/// Most triangles a world's mesh object keeps (simplified beyond).
pub const WORLD_MESH_TRIANGLES: usize = 2_000;

/// One obstacle as written in the file: the shape's tag and sizes, a
/// name and a pose (serde cannot deny unknown fields of a flattened
/// struct, so every variant lists the common fields).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
enum ObjectSpec {
    Box {
        name: Option<String>,
        size: Vec3,
        position: Option<Vec3>,
        rotation: Option<[f64; 4]>,
    },
    Sphere {
        name: Option<String>,
        radius: f64,
        position: Option<Vec3>,
        rotation: Option<[f64; 4]>,
    },
    Cylinder {
        name: Option<String>,
        radius: f64,
        length: f64,
        position: Option<Vec3>,
        rotation: Option<[f64; 4]>,
    },
    Mesh {
        name: Option<String>,
        file: String,
        scale: Option<Vec3>,
        position: Option<Vec3>,
        rotation: Option<[f64; 4]>,
    },
}

impl ObjectSpec {
    #[allow(clippy::type_complexity)]
    fn split(self) -> (Shape, Option<String>, Option<Vec3>, Option<[f64; 4]>) {
        match self {
            ObjectSpec::Box {
                name,
                size,
                position,
                rotation,
            } => (Shape::Box { size }, name, position, rotation),
            ObjectSpec::Sphere {
                name,
                radius,
                position,
                rotation,
            } => (Shape::Sphere { radius }, name, position, rotation),
            ObjectSpec::Cylinder {
                name,
                radius,
                length,
                position,
                rotation,
            } => (Shape::Cylinder { radius, length }, name, position, rotation),
            ObjectSpec::Mesh {
                name,
                file,
                scale,
                position,
                rotation,
            } => (
                Shape::Mesh {
                    file,
                    scale: scale.unwrap_or([1.0; 3]),
                    mesh: TriMesh::default(),
                },
                name,
                position,
                rotation,
            ),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorldSpec {
    #[serde(default)]
    object: Vec<ObjectSpec>,
}

/// One obstacle, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Object {
    pub name: String,
    #[serde(flatten)]
    pub shape: Shape,
    /// Object frame -> base frame.
    #[serde(skip)]
    pub pose: Pose,
}

/// The obstacles of a world file.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct World {
    pub objects: Vec<Object>,
}

impl World {
    /// Reads and checks a world file; `package://` meshes are looked up in
    /// `ROS_PACKAGE_PATH` and the folders above the file.
    pub fn load(file: &Path) -> Result<World, WorldError> {
        World::load_with(file, &PackagePaths::new(Vec::new()))
    }

    /// [`World::load`] with `package://` lookups through `packages`.
    pub fn load_with(file: &Path, packages: &PackagePaths) -> Result<World, WorldError> {
        let text = std::fs::read_to_string(file).map_err(|source| WorldError::Read {
            file: file.to_owned(),
            source,
        })?;
        World::from_toml_str_with(&text, file, packages)
    }

    /// Parses and checks a world's text; `file` names it in errors (and
    /// relative mesh files are read beside it).
    pub fn from_toml_str(text: &str, file: &Path) -> Result<World, WorldError> {
        World::from_toml_str_with(text, file, &PackagePaths::new(Vec::new()))
    }

    /// [`World::from_toml_str`] with `package://` lookups through `packages`.
    pub fn from_toml_str_with(
        text: &str,
        file: &Path,
        packages: &PackagePaths,
    ) -> Result<World, WorldError> {
        let spec: WorldSpec = toml::from_str(text).map_err(|e| WorldError::Parse {
            file: file.to_owned(),
            message: e.to_string(),
        })?;
        let objects = spec
            .object
            .into_iter()
            .enumerate()
            .map(|(i, o)| check(o, i + 1, file, packages))
            .collect::<Result<_, _>>()?;
        Ok(World { objects })
    }
}

fn check(
    o: ObjectSpec,
    index: usize,
    file: &Path,
    packages: &PackagePaths,
) -> Result<Object, WorldError> {
    let (mut shape, name, position, rotation) = o.split();
    let name = name.unwrap_or_else(|| format!("{}-{index}", shape_name(&shape)));
    let invalid = |field: &'static str, value: String, reason: &'static str| WorldError::Invalid {
        file: file.to_owned(),
        index,
        name: name.clone(),
        field,
        value,
        reason,
    };
    let size = |field: &'static str, v: f64| {
        if !v.is_finite() {
            Err(invalid(field, v.to_string(), "not a finite number"))
        } else if v <= 0.0 {
            Err(invalid(field, v.to_string(), "must be positive"))
        } else if v > MAX_WORLD_M {
            Err(invalid(field, v.to_string(), "larger than 10 km"))
        } else {
            Ok(())
        }
    };
    match &shape {
        Shape::Box { size: s } => {
            for v in s {
                size("size", *v)?;
            }
        }
        Shape::Sphere { radius } => size("radius", *radius)?,
        Shape::Cylinder { radius, length } => {
            size("radius", *radius)?;
            size("length", *length)?;
        }
        Shape::Mesh { .. } => {}
    }
    if let Shape::Mesh {
        file: uri,
        scale,
        mesh,
    } = &mut shape
    {
        for v in scale.iter() {
            size("scale", *v)?;
        }
        let mesh_err = |error| WorldError::Mesh {
            file: file.to_owned(),
            index,
            name: name.clone(),
            error: Box::new(error),
        };
        let path = packages.resolve(uri, file).map_err(mesh_err)?;
        *mesh = TriMesh::load(&path, *scale)
            .map_err(mesh_err)?
            .simplified(WORLD_MESH_TRIANGLES);
    }
    let position = position.unwrap_or([0.0; 3]);
    if position
        .iter()
        .any(|v| !v.is_finite() || v.abs() > MAX_WORLD_M)
    {
        return Err(invalid(
            "position",
            format!("{position:?}"),
            "not finite or beyond 10 km",
        ));
    }
    let rotation = rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let pose = Pose::from_quaternion(position, rotation).map_err(|_| {
        invalid(
            "rotation",
            format!("{rotation:?}"),
            "not a rotation (a quaternion qx,qy,qz,qw of finite values, not all zero)",
        )
    })?;
    Ok(Object { name, shape, pose })
}

fn shape_name(s: &Shape) -> &'static str {
    match s {
        Shape::Box { .. } => "box",
        Shape::Sphere { .. } => "sphere",
        Shape::Cylinder { .. } => "cylinder",
        Shape::Mesh { .. } => "mesh",
    }
}

impl Object {
    /// The pose's rotation (object frame -> base frame).
    pub fn rotation(&self) -> &Mat3 {
        &self.pose.rotation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<World, WorldError> {
        World::from_toml_str(text, Path::new("w.toml"))
    }

    #[test]
    fn every_shape_parses_with_its_pose() {
        let w = parse(
            r#"
[[object]]
name = "table"
shape = "box"
size = [0.4, 0.3, 0.02]
position = [0.3, 0.0, -0.01]

[[object]]
shape = "sphere"
radius = 0.05
position = [0.1, 0.2, 0.1]
rotation = [0, 0, 2, 0]

[[object]]
shape = "cylinder"
radius = 0.02
length = 0.3
"#,
        )
        .unwrap();
        assert_eq!(w.objects.len(), 3);
        assert_eq!(w.objects[0].name, "table");
        assert_eq!(w.objects[1].name, "sphere-2");
        // [0,0,2,0] normalised: a half turn about z.
        let r = w.objects[1].rotation();
        assert!((r[0][0] + 1.0).abs() < 1e-12 && (r[1][1] + 1.0).abs() < 1e-12);
        assert_eq!(w.objects[2].pose.translation, [0.0; 3]);
    }

    #[test]
    fn a_mesh_object_is_read_beside_the_world_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("tri.stl"),
            "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
        )
        .unwrap();
        let file = dir.path().join("w.toml");
        let text = "[[object]]\nshape = \"mesh\"\nfile = \"tri.stl\"\nscale = [0.1, 0.1, 0.1]\n";
        let w = World::from_toml_str(text, &file).unwrap();
        let Shape::Mesh { mesh, .. } = &w.objects[0].shape else {
            panic!("{:?}", w.objects[0].shape)
        };
        assert_eq!(mesh.triangles.len(), 1);
        assert!(mesh.vertices.iter().any(|v| (v[0] - 0.1).abs() < 1e-7));
        let e = World::from_toml_str(&text.replace("tri.stl", "gone.stl"), &file)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("object 1 (`mesh-1`): `file`: cannot load mesh"),
            "{e}"
        );
        let e = World::from_toml_str(&text.replace("0.1, 0.1, 0.1", "0.1, 0, 0.1"), &file)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`scale` = 0: must be positive"), "{e}");
    }

    #[test]
    fn bad_objects_are_refused_naming_the_field() {
        let cases = [
            ("shape = \"box\"\nsize = [0.1, -0.2, 0.1]", "`size` = -0.2"),
            ("shape = \"sphere\"\nradius = nan", "`radius` = NaN"),
            (
                "shape = \"sphere\"\nradius = 0.1\nposition = [0, nan, 0]",
                "`position`",
            ),
            (
                "shape = \"sphere\"\nradius = 0.1\nrotation = [0, 0, 0, 0]",
                "`rotation`",
            ),
            ("shape = \"cone\"\nradius = 0.1", "unknown variant `cone`"),
            ("shape = \"sphere\"\nradius = 0.1\ncolour = 3", "colour"),
        ];
        for (body, want) in cases {
            let e = parse(&format!("[[object]]\n{body}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{body}: {e}");
            assert!(e.contains("w.toml"), "{e}");
        }
    }
}
