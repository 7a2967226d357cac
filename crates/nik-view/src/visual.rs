//! A URDF chain's visual geometry, grouped by the chain frame that
//! carries it: each `<visual>` (mesh, box, cylinder, sphere) of each link
//! as nik-scene places it ([`nik_scene::urdf_geometry`]: moved through the
//! fixed joints between its link and the nearest moving joint of the
//! chain, or the base), merged per frame and simplified to a triangle
//! budget.

use std::path::Path;

use nik_kinematics::Robot;
use nik_scene::{Element, PackagePaths, TriMesh};

/// Why a robot's visuals were not read (nik-scene's URDF geometry error).
pub type VisualError = nik_scene::GeometryError;

/// Most triangles the visuals of one view keep (all links together).
pub const VISUAL_TRIANGLES: usize = 3_000;

/// The geometry one chain frame carries, in that frame, m.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameVisual {
    /// -1: the base; i: the frame after chain joint i.
    pub frame: i32,
    pub mesh: TriMesh,
    /// RGB in 0..1 (the first visual's material colour, or grey).
    pub colour: [f64; 3],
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
    let geometry = nik_scene::urdf_geometry(chain, urdf, Element::Visual, packages)?;
    let mut frames: Vec<(i32, TriMesh, [f64; 3])> = Vec::new();
    for e in &geometry.elements {
        let mesh = e.geometry.to_mesh().transformed(&e.pose);
        match frames.iter_mut().find(|f| f.0 == e.frame) {
            Some(f) => f.1.append(&mesh),
            None => frames.push((e.frame, mesh, e.colour.unwrap_or([0.62, 0.66, 0.72]))),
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
}
