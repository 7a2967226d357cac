//! A URDF chain's link geometry: each `<visual>` or `<collision>` element
//! (box, cylinder, sphere, mesh) of each link, placed on the chain frame
//! that carries it — moved through the fixed joints (and joints off the
//! chain, held at zero) between its link and the nearest moving joint of
//! the chain, or the base — and the link tree itself (which link hangs
//! from which, through which kind of joint), for collision pairs.
//!
//! nik-kinematics' URDF parser reads joints only; this is the one reader
//! of a URDF's geometry, for the viewer (visuals) and collision checking
//! (collisions).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nik_kinematics::transform::rpy;
use nik_kinematics::{Chain, Pose, Vec3};

use crate::mesh::{MeshError, PackagePaths, TriMesh};

/// Which of a link's geometry elements to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    Visual,
    Collision,
}

impl Element {
    fn tag(self) -> &'static str {
        match self {
            Element::Visual => "visual",
            Element::Collision => "collision",
        }
    }
}

/// Why a URDF's geometry was not read.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    #[error("cannot read URDF {}: {message}", file.display())]
    Read { file: PathBuf, message: String },
    /// A mesh file could not be found or read (the path tried is in
    /// `error`; not a `source`, so that a chain prints it once).
    #[error("URDF {}, link `{link}`: {error}", file.display())]
    Mesh {
        file: PathBuf,
        link: String,
        error: Box<MeshError>,
    },
    #[error("URDF {}, link `{link}`: {what}", file.display())]
    Invalid {
        file: PathBuf,
        link: String,
        what: String,
    },
}

/// One geometry element's shape, in its own frame, m.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Full edge lengths, centred on the origin.
    Box {
        size: Vec3,
    },
    /// Along z, centred on the origin.
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// The mesh file's triangles, already multiplied by `scale`.
    Mesh {
        uri: String,
        file: PathBuf,
        scale: Vec3,
        mesh: TriMesh,
    },
}

impl Geometry {
    /// The shape as triangles (primitives faceted, see [`TriMesh`]).
    pub fn to_mesh(&self) -> TriMesh {
        match self {
            Geometry::Box { size } => TriMesh::cuboid(*size),
            Geometry::Cylinder { radius, length } => TriMesh::cylinder(*radius, *length),
            Geometry::Sphere { radius } => TriMesh::sphere(*radius),
            Geometry::Mesh { mesh, .. } => mesh.clone(),
        }
    }
}

/// One `<visual>` or `<collision>` element on its chain frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    pub link: String,
    /// -1: the base; i: the frame after chain joint i
    /// (`Chain::link_frames(q)[i]`).
    pub frame: i32,
    /// Element frame -> chain frame.
    pub pose: Pose,
    pub geometry: Geometry,
    /// A visual's material colour (RGB in 0..1), if it gives one.
    pub colour: Option<[f64; 3]>,
}

/// One joint of the URDF's link tree.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeJoint {
    pub name: String,
    pub parent: String,
    pub child: String,
    pub fixed: bool,
}

/// The geometry of a chain's links and the URDF's link tree.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfGeometry {
    pub elements: Vec<LinkGeometry>,
    /// Every link below the chain's base (the base included) with its
    /// chain frame, in file order.
    pub links: Vec<(String, i32)>,
    /// Every link the file names, below the base or not.
    pub all_links: Vec<String>,
    pub joints: Vec<TreeJoint>,
}

fn floats(s: Option<&str>, n: usize, default: f64) -> Option<Vec<f64>> {
    match s {
        None => Some(vec![default; n]),
        Some(s) => {
            let v: Vec<f64> = s
                .split_whitespace()
                .map(|x| x.parse().ok())
                .collect::<Option<_>>()?;
            (v.len() == n && v.iter().all(|x| x.is_finite())).then_some(v)
        }
    }
}

fn origin_of(node: Option<roxmltree::Node>) -> Option<Pose> {
    let (xyz, r) = match node {
        None => (vec![0.0; 3], vec![0.0; 3]),
        Some(o) => (
            floats(o.attribute("xyz"), 3, 0.0)?,
            floats(o.attribute("rpy"), 3, 0.0)?,
        ),
    };
    Some(Pose::new(rpy(r[0], r[1], r[2]), [xyz[0], xyz[1], xyz[2]]))
}

fn child_attr<'a>(n: &roxmltree::Node<'a, '_>, tag: &str, attr: &str) -> Option<&'a str> {
    n.children()
        .find(|c| c.has_tag_name(tag))
        .and_then(|c| c.attribute(attr))
}

/// The `element` geometry of `chain` (read from `urdf`) and the link
/// tree. A mesh that cannot be found or read is an error naming the link
/// and the file tried; a malformed element names the link and what.
pub fn urdf_geometry(
    chain: &Chain,
    urdf: &Path,
    element: Element,
    packages: &PackagePaths,
) -> Result<UrdfGeometry, GeometryError> {
    let read_err = |message: String| GeometryError::Read {
        file: urdf.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(urdf).map_err(|e| read_err(e.to_string()))?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| read_err(e.to_string()))?;
    let root = doc.root_element();
    let invalid = |link: &str, what: String| GeometryError::Invalid {
        file: urdf.to_path_buf(),
        link: link.to_string(),
        what,
    };
    // child link -> (joint name, parent link, origin)
    let mut parent_of = HashMap::new();
    let mut joints = Vec::new();
    for j in root.children().filter(|n| n.has_tag_name("joint")) {
        let (Some(name), Some(parent), Some(child)) = (
            j.attribute("name"),
            child_attr(&j, "parent", "link"),
            child_attr(&j, "child", "link"),
        ) else {
            continue;
        };
        let origin = origin_of(j.children().find(|n| n.has_tag_name("origin")))
            .ok_or_else(|| invalid(child, format!("joint `{name}` has a bad origin")))?;
        parent_of.insert(child, (name, parent, origin));
        joints.push(TreeJoint {
            name: name.into(),
            parent: parent.into(),
            child: child.into(),
            fixed: j.attribute("type") == Some("fixed"),
        });
    }
    let chain_joint = |name: &str| chain.joints().iter().position(|j| j.name == name);
    // A link's chain frame and its pose in it: up through fixed (and
    // off-chain) joints to a chain frame; None when not below the base.
    let place = |link: &str| -> Option<(i32, Pose)> {
        let (mut cur, mut to_frame) = (link, Pose::IDENTITY);
        for _ in 0..10_000 {
            if cur == chain.base_link() {
                return Some((-1, to_frame));
            }
            let &(joint, parent, ref origin) = parent_of.get(cur)?;
            if let Some(i) = chain_joint(joint) {
                return Some((i as i32, to_frame));
            }
            to_frame = origin.compose(&to_frame);
            cur = parent;
        }
        None
    };
    let mut out = UrdfGeometry {
        joints,
        ..UrdfGeometry::default()
    };
    for link in root.children().filter(|n| n.has_tag_name("link")) {
        let Some(link_name) = link.attribute("name") else {
            continue;
        };
        out.all_links.push(link_name.to_string());
        let Some((frame, to_frame)) = place(link_name) else {
            continue;
        };
        out.links.push((link_name.to_string(), frame));
        for v in link.children().filter(|n| n.has_tag_name(element.tag())) {
            let what = element.tag();
            let origin = origin_of(v.children().find(|n| n.has_tag_name("origin")))
                .ok_or_else(|| invalid(link_name, format!("a {what} has a bad origin")))?;
            let Some(geometry) = v
                .children()
                .find(|n| n.has_tag_name("geometry"))
                .and_then(|g| g.children().find(|n| n.is_element()))
            else {
                return Err(invalid(link_name, format!("a {what} without geometry")));
            };
            let geometry = read_geometry(geometry, link_name, urdf, packages)?;
            let colour = v
                .children()
                .find(|n| n.has_tag_name("material"))
                .and_then(|m| m.children().find(|n| n.has_tag_name("color")))
                .and_then(|c| floats(c.attribute("rgba"), 4, 0.0))
                .map(|c| [c[0], c[1], c[2]].map(|x| x.clamp(0.0, 1.0)));
            out.elements.push(LinkGeometry {
                link: link_name.to_string(),
                frame,
                pose: to_frame.compose(&origin),
                geometry,
                colour,
            });
        }
    }
    Ok(out)
}

fn read_geometry(
    geometry: roxmltree::Node,
    link: &str,
    urdf: &Path,
    packages: &PackagePaths,
) -> Result<Geometry, GeometryError> {
    let bad = |what: &str| GeometryError::Invalid {
        file: urdf.to_path_buf(),
        link: link.to_string(),
        what: format!("{} {what}", geometry.tag_name().name()),
    };
    let positive = |v: f64| v > 0.0 && v <= nik_kinematics::MAX_POSITION_M;
    let number = |name: &str| -> Result<f64, GeometryError> {
        floats(geometry.attribute(name), 1, f64::NAN)
            .map(|v| v[0])
            .filter(|v| positive(*v))
            .ok_or_else(|| bad(&format!("`{name}` must be a positive number")))
    };
    Ok(match geometry.tag_name().name() {
        "box" => {
            let s = floats(geometry.attribute("size"), 3, f64::NAN)
                .filter(|s| s.iter().all(|v| positive(*v)))
                .ok_or_else(|| bad("`size` must be three positive numbers"))?;
            Geometry::Box {
                size: [s[0], s[1], s[2]],
            }
        }
        "cylinder" => Geometry::Cylinder {
            radius: number("radius")?,
            length: number("length")?,
        },
        "sphere" => Geometry::Sphere {
            radius: number("radius")?,
        },
        "mesh" => {
            let uri = geometry
                .attribute("filename")
                .ok_or_else(|| bad("without `filename`"))?;
            let s = floats(geometry.attribute("scale"), 3, 1.0)
                .filter(|s| s.iter().all(|v| positive(v.abs())))
                .ok_or_else(|| bad("`scale` must be three non-zero numbers"))?;
            let scale = [s[0], s[1], s[2]];
            let mesh_err = |error| GeometryError::Mesh {
                file: urdf.to_path_buf(),
                link: link.to_string(),
                error: Box::new(error),
            };
            let file = packages.resolve(uri, urdf).map_err(mesh_err)?;
            let mesh = TriMesh::load(&file, scale).map_err(mesh_err)?;
            Geometry::Mesh {
                uri: uri.to_string(),
                file,
                scale,
                mesh,
            }
        }
        other => {
            return Err(GeometryError::Invalid {
                file: urdf.to_path_buf(),
                link: link.to_string(),
                what: format!("unknown geometry `{other}`"),
            });
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nik_kinematics::transform::axis_angle;

    /// The URDF's own FK of a chain joint's child link: origins and axis
    /// rotations composed from the file, against `Chain::link_frames`.
    fn check_frames(urdf: &Path, tip: Option<&str>) {
        let robot = nik_kinematics::Robot::from_urdf_file(urdf, None, tip).unwrap();
        let chain = robot.chain().unwrap();
        let text = std::fs::read_to_string(urdf).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let q: Vec<f64> = (0..robot.dof()).map(|i| 0.3 + 0.2 * i as f64).collect();
        let frames = chain.link_frames(&q).unwrap();
        let mut pose = Pose::IDENTITY;
        let mut k = 0;
        let mut link = chain.base_link().to_string();
        let parent_is = |n: &roxmltree::Node, link: &str| {
            n.children()
                .find(|c| c.has_tag_name("parent"))
                .and_then(|c| c.attribute("link"))
                == Some(link)
        };
        while let Some(j) = doc
            .root_element()
            .children()
            .find(|n| n.has_tag_name("joint") && parent_is(n, &link))
        {
            let origin = origin_of(j.children().find(|n| n.has_tag_name("origin"))).unwrap();
            pose = pose.compose(&origin);
            if j.attribute("type") != Some("fixed") {
                let axis = floats(
                    j.children()
                        .find(|n| n.has_tag_name("axis"))
                        .and_then(|a| a.attribute("xyz")),
                    3,
                    0.0,
                )
                .unwrap();
                pose = pose.compose(&Pose::new(
                    axis_angle([axis[0], axis[1], axis[2]], q[k]),
                    [0.0; 3],
                ));
                let f = &frames[k];
                for r in 0..3 {
                    assert!(
                        (f.translation[r] - pose.translation[r]).abs() < 1e-9,
                        "joint {k}"
                    );
                    for c in 0..3 {
                        assert!(
                            (f.rotation[r][c] - pose.rotation[r][c]).abs() < 1e-9,
                            "joint {k}"
                        );
                    }
                }
                k += 1;
                if k == robot.dof() {
                    break;
                }
            }
            link = j
                .children()
                .find(|c| c.has_tag_name("child"))
                .and_then(|c| c.attribute("link"))
                .unwrap()
                .to_string();
        }
        assert_eq!(k, robot.dof());
    }

    #[test]
    fn chain_frames_are_the_urdf_link_frames() {
        let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/six-axis.urdf");
        check_frames(&urdf, None);
        if let Ok(ur5) = std::env::var("NIK_TEST_UR5_URDF") {
            check_frames(Path::new(&ur5), Some("tool0"));
        }
    }

    const TWO: &str = r#"<robot name="two">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l1"><collision><origin xyz="0.1 0 0"/><geometry><cylinder radius="0.01" length="0.2"/></geometry></collision></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l2"/>
  <joint name="flange" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.15 0 0"/></joint>
  <link name="tool"><collision><geometry><sphere radius="0.03"/></geometry></collision></link>
</robot>"#;

    #[test]
    fn collisions_sit_on_their_chain_frames_and_the_tree_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let urdf = dir.path().join("two.urdf");
        std::fs::write(&urdf, TWO).unwrap();
        let chain = Chain::from_urdf_file(&urdf, None, Some("tool")).unwrap();
        let g = urdf_geometry(&chain, &urdf, Element::Collision, &PackagePaths::default()).unwrap();
        let frames: Vec<(&str, i32)> = g
            .elements
            .iter()
            .map(|e| (e.link.as_str(), e.frame))
            .collect();
        assert_eq!(frames, [("base", -1), ("l1", 0), ("tool", 1)]);
        assert_eq!(g.elements[1].pose.translation, [0.1, 0.0, 0.0]);
        assert_eq!(g.elements[2].pose.translation, [0.15, 0.0, 0.0]);
        assert_eq!(g.elements[2].geometry, Geometry::Sphere { radius: 0.03 });
        assert_eq!(g.links.len(), 4);
        assert!(g.joints.iter().any(|j| j.name == "flange" && j.fixed));
        // No visuals in this file.
        let v = urdf_geometry(&chain, &urdf, Element::Visual, &PackagePaths::default()).unwrap();
        assert!(v.elements.is_empty());
        // A bad size names the link and the field.
        std::fs::write(&urdf, TWO.replace("0.1 0.1 0.02", "0.1 -1 0.02")).unwrap();
        let e = urdf_geometry(&chain, &urdf, Element::Collision, &PackagePaths::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("link `base`") && e.contains("`size`"), "{e}");
        // A missing mesh names the link and the path tried.
        std::fs::write(
            &urdf,
            TWO.replace(
                r#"<sphere radius="0.03"/>"#,
                r#"<mesh filename="meshes/gone.stl"/>"#,
            ),
        )
        .unwrap();
        let e = urdf_geometry(&chain, &urdf, Element::Collision, &PackagePaths::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("link `tool`") && e.contains("meshes/gone.stl"),
            "{e}"
        );
    }
}
