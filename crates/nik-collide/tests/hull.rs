//! How far a convex hull reaches beyond its mesh: for each collision mesh
//! of the Panda (example-robot-data, tests/fixtures) and of a
//! deliberately concave L-shaped mesh, the largest distance from a point
//! of the hull's surface (its faces sampled on a grid of barycentric
//! points) to the exact mesh (parry's point projection on the triangle
//! mesh). This is the most a hull can overstate a link: nik may call a
//! configuration colliding up to this far from the real surface, never
//! the other way round (the hull contains the mesh).

use std::path::PathBuf;

use nik_scene::TriMesh;
use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{ConvexPolyhedron, TriMesh as PTriMesh};

/// The largest distance from the hull's surface to the mesh, m.
fn overreach(mesh: &TriMesh) -> f64 {
    let points: Vec<Vector> = mesh
        .vertices
        .iter()
        .map(|v| Vector::new(v[0], v[1], v[2]))
        .collect();
    let exact = PTriMesh::new(points.clone(), mesh.triangles.clone()).unwrap();
    let hull = ConvexPolyhedron::from_convex_hull(&points).unwrap();
    let (hv, hi) = hull.to_trimesh();
    let mut worst = 0.0f64;
    const N: usize = 8;
    for t in hi {
        let [a, b, c] = t.map(|i| hv[i as usize]);
        for i in 0..=N {
            for j in 0..=N - i {
                let (u, v) = (i as f64 / N as f64, j as f64 / N as f64);
                let p = a + (b - a) * u + (c - a) * v;
                let d = exact.project_local_point(p, false).point.distance(p);
                worst = worst.max(d);
            }
        }
    }
    worst
}

#[test]
fn panda_hulls_reach_at_most_a_few_millimetres_beyond_the_meshes() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/example-robot-data/robots/panda_description/meshes/collision");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    let mut worst = 0.0f64;
    for file in &names {
        let mesh = TriMesh::load(file, [1.0; 3]).unwrap();
        let d = overreach(&mesh);
        println!(
            "{}: {} triangles, hull reaches {:.2} mm beyond",
            file.file_name().unwrap().to_string_lossy(),
            mesh.triangles.len(),
            d * 1e3
        );
        worst = worst.max(d);
    }
    // Measured 2026-12-22: see docs/COLLISION.md (the Panda's collision
    // meshes are nearly convex already).
    assert!(worst < 0.02, "{worst}");
}

#[test]
fn a_concave_mesh_shows_what_the_hull_adds() {
    // An L of two unit-height boxes: [0,2]x[0,1] and [0,1]x[1,2], z in
    // [0,1]; the hull fills the notch up to the face x + y = 3, whose
    // farthest points from the L are (1.5, 1.5, z): 0.5 from the L's
    // faces y = 1 and x = 1.
    let mut l = TriMesh::cuboid([2.0, 1.0, 1.0]).transformed(&nik_kinematics::Pose::new(
        nik_kinematics::transform::IDENTITY,
        [1.0, 0.5, 0.5],
    ));
    l.append(
        &TriMesh::cuboid([1.0, 1.0, 1.0]).transformed(&nik_kinematics::Pose::new(
            nik_kinematics::transform::IDENTITY,
            [0.5, 1.5, 0.5],
        )),
    );
    let d = overreach(&l);
    assert!((d - 0.5).abs() < 1e-9, "{d}");
}
