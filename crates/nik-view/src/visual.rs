//! A URDF chain's visual geometry, grouped by the chain frame that
//! carries it: each `<visual>` (mesh, box, cylinder, sphere) of each link,
//! moved through the fixed joints between its link and the nearest moving
//! joint of the chain (or the base), merged per frame and simplified to a
//! triangle budget.

use std::path::Path;

use nik_kinematics::transform::rpy;
use nik_kinematics::{Pose, Robot};

use crate::mesh::{MeshError, PackagePaths, TriMesh};

/// Most triangles the visuals of one view keep (all links together).
pub const VISUAL_TRIANGLES: usize = 3_000;

/// Why a robot's visuals were not read.
#[derive(Debug, thiserror::Error)]
pub enum VisualError {
    #[error("cannot read URDF {}: {message}", file.display())]
    Read {
        file: std::path::PathBuf,
        message: String,
    },
    #[error("URDF {}, link `{link}`: {source}", file.display())]
    Mesh {
        file: std::path::PathBuf,
        link: String,
        source: MeshError,
    },
    #[error("URDF {}, link `{link}`: {what}", file.display())]
    Invalid {
        file: std::path::PathBuf,
        link: String,
        what: String,
    },
}

/// The geometry one chain frame carries, in that frame, m.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameVisual {
    /// -1: the base; i: the frame after chain joint i.
    pub frame: i32,
    pub mesh: TriMesh,
    /// RGB in 0..1 (the first visual's material colour, or grey).
    pub colour: [f64; 3],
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

/// The visuals of `robot` (a chain read from `urdf`), per frame; empty
/// for a URDF without visuals. A mesh that cannot be found or read is an
/// error naming the link and the file.
pub fn urdf_visuals(
    robot: &Robot,
    urdf: &Path,
    packages: &PackagePaths,
) -> Result<Vec<FrameVisual>, VisualError> {
    let Some(chain) = robot.chain() else {
        return Ok(Vec::new());
    };
    let text = std::fs::read_to_string(urdf).map_err(|e| VisualError::Read {
        file: urdf.to_path_buf(),
        message: e.to_string(),
    })?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| VisualError::Read {
        file: urdf.to_path_buf(),
        message: e.to_string(),
    })?;
    let root = doc.root_element();
    let invalid = |link: &str, what: String| VisualError::Invalid {
        file: urdf.to_path_buf(),
        link: link.to_string(),
        what,
    };
    // child link -> (joint name, parent link, origin)
    let mut parent_of = std::collections::HashMap::new();
    for j in root.children().filter(|n| n.has_tag_name("joint")) {
        let (Some(name), Some(parent), Some(child)) = (
            j.attribute("name"),
            j.children()
                .find(|n| n.has_tag_name("parent"))
                .and_then(|n| n.attribute("link")),
            j.children()
                .find(|n| n.has_tag_name("child"))
                .and_then(|n| n.attribute("link")),
        ) else {
            continue;
        };
        let origin = origin_of(j.children().find(|n| n.has_tag_name("origin")))
            .ok_or_else(|| invalid(child, format!("joint `{name}` has a bad origin")))?;
        parent_of.insert(child, (name, parent, origin));
    }
    let chain_joint = |name: &str| chain.joints().iter().position(|j| j.name == name);
    let mut frames: Vec<(i32, TriMesh, [f64; 3])> = Vec::new();
    for link in root.children().filter(|n| n.has_tag_name("link")) {
        let Some(link_name) = link.attribute("name") else {
            continue;
        };
        let visuals: Vec<_> = link
            .children()
            .filter(|n| n.has_tag_name("visual"))
            .collect();
        if visuals.is_empty() {
            continue;
        }
        // Up through fixed (and off-chain) joints to a chain frame.
        let (mut cur, mut to_frame, mut frame) = (link_name, Pose::IDENTITY, None);
        for _ in 0..10_000 {
            if cur == chain.base_link() {
                frame = Some(-1);
                break;
            }
            let Some(&(joint, parent, ref origin)) = parent_of.get(cur) else {
                break;
            };
            if let Some(i) = chain_joint(joint) {
                frame = Some(i as i32);
                break;
            }
            to_frame = origin.compose(&to_frame);
            cur = parent;
        }
        let Some(frame) = frame else {
            continue; // not below the chain's base
        };
        for v in visuals {
            let origin = origin_of(v.children().find(|n| n.has_tag_name("origin")))
                .ok_or_else(|| invalid(link_name, "a visual has a bad origin".into()))?;
            let Some(geometry) = v
                .children()
                .find(|n| n.has_tag_name("geometry"))
                .and_then(|g| g.children().find(|n| n.is_element()))
            else {
                return Err(invalid(link_name, "a visual without geometry".into()));
            };
            let bad =
                |what: &str| invalid(link_name, format!("{} {what}", geometry.tag_name().name()));
            let positive = |name: &str| -> Result<f64, VisualError> {
                floats(geometry.attribute(name), 1, f64::NAN)
                    .map(|v| v[0])
                    .filter(|v| *v > 0.0 && *v <= nik_kinematics::MAX_POSITION_M)
                    .ok_or_else(|| bad(&format!("`{name}` must be a positive number")))
            };
            let mesh = match geometry.tag_name().name() {
                "box" => {
                    let s = floats(geometry.attribute("size"), 3, f64::NAN)
                        .filter(|s| s.iter().all(|v| *v > 0.0))
                        .ok_or_else(|| bad("`size` must be three positive numbers"))?;
                    TriMesh::cuboid([s[0], s[1], s[2]])
                }
                "cylinder" => TriMesh::cylinder(positive("radius")?, positive("length")?),
                "sphere" => TriMesh::sphere(positive("radius")?),
                "mesh" => {
                    let uri = geometry
                        .attribute("filename")
                        .ok_or_else(|| bad("without `filename`"))?;
                    let scale = floats(geometry.attribute("scale"), 3, 1.0)
                        .ok_or_else(|| bad("`scale` must be three numbers"))?;
                    let mesh_err = |source| VisualError::Mesh {
                        file: urdf.to_path_buf(),
                        link: link_name.to_string(),
                        source,
                    };
                    let file = packages.resolve(uri, urdf).map_err(mesh_err)?;
                    TriMesh::load(&file, [scale[0], scale[1], scale[2]]).map_err(mesh_err)?
                }
                other => return Err(invalid(link_name, format!("unknown geometry `{other}`"))),
            };
            let colour = v
                .children()
                .find(|n| n.has_tag_name("material"))
                .and_then(|m| m.children().find(|n| n.has_tag_name("color")))
                .and_then(|c| floats(c.attribute("rgba"), 4, 0.0))
                .map_or([0.62, 0.66, 0.72], |c| {
                    [c[0], c[1], c[2]].map(|x| x.clamp(0.0, 1.0))
                });
            let mesh = mesh.transformed(&to_frame.compose(&origin));
            match frames.iter_mut().find(|f| f.0 == frame) {
                Some(f) => f.1.append(&mesh),
                None => frames.push((frame, mesh, colour)),
            }
        }
    }
    // One budget for all: each frame's share by its triangles.
    let total: usize = frames.iter().map(|f| f.1.triangles.len()).sum();
    Ok(frames
        .into_iter()
        .map(|(frame, mesh, colour)| {
            let share = (VISUAL_TRIANGLES * mesh.triangles.len()).div_ceil(total.max(1));
            FrameVisual {
                frame,
                mesh: mesh.simplified(share.max(12)),
                colour,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nik_kinematics::transform::axis_angle;

    /// The URDF's own FK of a chain joint's child link: origins and axis
    /// rotations composed from the file, against `Chain::link_frames`.
    fn check_frames(urdf: &Path, tip: Option<&str>) {
        let robot = Robot::from_urdf_file(urdf, None, tip).unwrap();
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

    const TWO_LINK: &str = r#"<robot name="two">
  <link name="base"><visual><geometry><box size="0.1 0.1 0.02"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l1"><visual><origin xyz="0.1 0 0"/><geometry><cylinder radius="0.01" length="0.2"/></geometry>
    <material name="r"><color rgba="1 0 0 1"/></material></visual></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l2"/>
  <joint name="flange" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.15 0 0"/></joint>
  <link name="tool"><visual><geometry><mesh filename="package://two_pkg/meshes/tri.stl" scale="2 2 2"/></geometry></visual></link>
</robot>"#;

    const TRI_STL: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.01 0 0\nvertex 0 0.01 0\nendloop\nendfacet\nendsolid t\n";

    #[test]
    fn visuals_sit_on_their_chain_frames_through_fixed_joints() {
        let dir = tempfile::tempdir().unwrap();
        let pkg = dir.path().join("two_pkg");
        std::fs::create_dir_all(pkg.join("meshes")).unwrap();
        std::fs::create_dir_all(pkg.join("urdf")).unwrap();
        std::fs::write(pkg.join("meshes/tri.stl"), TRI_STL).unwrap();
        let urdf = pkg.join("urdf/two.urdf");
        std::fs::write(&urdf, TWO_LINK).unwrap();
        let robot = Robot::from_urdf_file(&urdf, None, Some("tool")).unwrap();
        let v = urdf_visuals(&robot, &urdf, &PackagePaths::default()).unwrap();
        let frames: Vec<i32> = v.iter().map(|f| f.frame).collect();
        assert_eq!(frames, [-1, 0, 1]);
        assert_eq!(v[0].mesh.triangles.len(), 12);
        assert_eq!(v[1].colour, [1.0, 0.0, 0.0]);
        // The cylinder's origin moves it 0.1 along x of l1's frame.
        let xs = v[1].mesh.vertices.iter().map(|p| p[0]);
        let mean = xs.clone().sum::<f64>() / v[1].mesh.vertices.len() as f64;
        assert!((mean - 0.1).abs() < 1e-9, "{mean}");
        // The tool's mesh: scaled by 2 and moved by the fixed flange joint.
        let tri = &v[2].mesh;
        assert_eq!(tri.triangles.len(), 1);
        let has = |want: [f64; 3]| {
            tri.vertices
                .iter()
                .any(|p| (0..3).all(|i| (p[i] - want[i]).abs() < 1e-7))
        };
        assert!(has([0.15, 0.0, 0.0]) && has([0.17, 0.0, 0.0]) && has([0.15, 0.02, 0.0]));
        // A package nowhere to be found is an error naming the link.
        let lost = TWO_LINK.replace("two_pkg", "lost_pkg");
        std::fs::write(&urdf, &lost).unwrap();
        let e = urdf_visuals(&robot, &urdf, &PackagePaths::default()).unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("link `tool`") && e.contains("--package-path lost_pkg=DIR"),
            "{e}"
        );
    }

    #[test]
    fn chain_frames_are_the_urdf_link_frames() {
        let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/six-axis.urdf");
        check_frames(&urdf, None);
        if let Ok(ur5) = std::env::var("NIK_TEST_UR5_URDF") {
            check_frames(Path::new(&ur5), Some("tool0"));
        }
    }
}
