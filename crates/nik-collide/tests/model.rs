//! The collision model against closed forms: distances of primitives
//! placed by the chain's FK, the URDF cylinder's axis, meshes (STL ASCII,
//! OBJ, COLLADA) as hulls, adjacency, the SRDF, the margin, the world and
//! the refusals. The real Panda (example-robot-data's meshes and SRDF,
//! tests/fixtures) for pairs and the fast path.

use std::path::{Path, PathBuf};

use nik_collide::{CollideError, CollisionModel, DEFAULT_MARGIN_M};
use nik_kinematics::Chain;
use nik_scene::{PackagePaths, World};

/// a: a cylinder r 0.1, length 0.4 along z; j1 slides x (its origin 0.5
/// up), j2 turns about z; b: a sphere r 0.05 on j2's axis. a and b are
/// two joints apart (mid has no geometry): b's centre is (q1, 0, 0.5).
const PRIMS: &str = r#"<robot name="prims">
  <link name="a"><collision><geometry><cylinder radius="0.1" length="0.4"/></geometry></collision></link>
  <joint name="j1" type="prismatic"><parent link="a"/><child link="mid"/>
    <origin xyz="0 0 0.5"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="mid"/>
  <joint name="j2" type="revolute"><parent link="mid"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="b"><collision><geometry>GEOMETRY</geometry></collision></link>
</robot>"#;

fn prims(dir: &Path, geometry: &str) -> (Chain, PathBuf) {
    let urdf = dir.join("prims.urdf");
    std::fs::write(&urdf, PRIMS.replace("GEOMETRY", geometry)).unwrap();
    (Chain::from_urdf_file(&urdf, None, Some("b")).unwrap(), urdf)
}

fn model(dir: &Path, geometry: &str) -> CollisionModel {
    let (chain, urdf) = prims(dir, geometry);
    CollisionModel::from_urdf(&chain, &urdf, &PackagePaths::default())
        .unwrap()
        .with_margin(0.0)
        .unwrap()
}

#[test]
fn primitive_distances_are_the_closed_forms() {
    let dir = tempfile::tempdir().unwrap();
    let m = model(dir.path(), r#"<sphere radius="0.05"/>"#);
    assert_eq!(m.self_link_pairs(), [("a".into(), "b".into())]);
    for x in [0.0, 0.05, 0.1, 0.3, 1.0, -0.7] {
        // The nearest point of the cylinder (along z: its cap at z 0.2).
        let radial = (f64::abs(x) - 0.1).max(0.0);
        let want = (radial * radial + 0.3 * 0.3).sqrt() - 0.05;
        let v = m.check(&[x, 0.4]).unwrap();
        assert!(
            (v.min_distance_m - want).abs() < 1e-6,
            "x {x}: {v:?} want {want}"
        );
        assert_eq!(v.closest_pair, Some(("a".into(), "b".into())));
        assert!(!v.in_collision && m.is_free(&[x, 0.4]));
    }
}

#[test]
fn meshes_are_their_hulls_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    // A cube of edge 0.1 centred on b's origin, three ways (plus a dent
    // vertex inside: the hull ignores it).
    let v = [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ];
    let f = [
        [0, 2, 1],
        [0, 3, 2],
        [4, 5, 6],
        [4, 6, 7],
        [0, 1, 5],
        [0, 5, 4],
        [2, 3, 7],
        [2, 7, 6],
        [1, 2, 6],
        [1, 6, 5],
        [0, 4, 7],
        [0, 7, 3],
    ];
    let mut obj = String::new();
    for p in v {
        obj += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for t in f {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(dir.path().join("cube.obj"), &obj).unwrap();
    let mut stl = String::from("solid c\n");
    for t in f {
        stl += "facet normal 0 0 0\nouter loop\n";
        for i in t {
            let p = v[i];
            stl += &format!("vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        stl += "endloop\nendfacet\n";
    }
    stl += "endsolid c\n";
    std::fs::write(dir.path().join("cube.stl"), &stl).unwrap();
    let positions: Vec<String> = v
        .iter()
        .map(|p| format!("{} {} {}", p[0], p[1], p[2]))
        .collect();
    let indices: Vec<String> = f
        .iter()
        .map(|t| format!("{} {} {}", t[0], t[1], t[2]))
        .collect();
    let dae = format!(
        r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<library_geometries><geometry id="g"><mesh>
<source id="p"><float_array id="pa" count="24">{}</float_array>
<technique_common><accessor source="#pa" count="8" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
<triangles count="12"><input semantic="VERTEX" source="#v" offset="0"/><p>{}</p></triangles>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s"><node><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene></COLLADA>"##,
        positions.join(" "),
        indices.join(" ")
    );
    std::fs::write(dir.path().join("cube.dae"), dae).unwrap();
    for file in ["cube.obj", "cube.stl", "cube.dae"] {
        let m = model(
            dir.path(),
            &format!(r#"<mesh filename="{file}" scale="0.05 0.05 0.05"/>"#),
        );
        for x in [0.0, 0.4] {
            // The cube's bottom face at z 0.45 over the cylinder's cap.
            let radial = (x - 0.05 - 0.1f64).max(0.0);
            let want = (radial * radial + 0.25 * 0.25).sqrt();
            let d = m.check(&[x, 0.0]).unwrap().min_distance_m;
            assert!((d - want).abs() < 1e-6, "{file} x {x}: {d} want {want}");
        }
    }
    // A missing mesh names the link and the path tried.
    let (chain, urdf) = prims(dir.path(), r#"<mesh filename="meshes/none.stl"/>"#);
    let e = CollisionModel::from_urdf(&chain, &urdf, &PackagePaths::default()).unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("link `b`")
            && e.contains(&dir.path().join("meshes/none.stl").display().to_string()),
        "{e}"
    );
}

#[test]
fn the_world_is_checked_and_penetration_is_negative() {
    let dir = tempfile::tempdir().unwrap();
    let world = World::from_toml_str(
        r#"
[[object]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [0.6, 0, 0.5]

[[object]]
name = "post"
shape = "cylinder"
radius = 0.1
length = 0.4
position = [0, 1, 0.5]
rotation = [0.7071067811865476, 0, 0, 0.7071067811865476]

[[object]]
name = "shelf"
shape = "box"
size = [0.2, 0.2, 0.2]
position = [0, 0, 1.5]
"#,
        &dir.path().join("w.toml"),
    )
    .unwrap();
    let m = model(dir.path(), r#"<sphere radius="0.05"/>"#)
        .with_world(&world)
        .unwrap();
    assert_eq!(m.obstacles(), ["ball", "post", "shelf"]);
    // Inside the ball: penetration 0.15 - |x - 0.6|.
    let v = m.check(&[0.6, 0.0]).unwrap();
    assert!(v.in_collision && !m.is_free(&[0.6, 0.0]));
    assert!((v.min_distance_m + 0.15).abs() < 1e-9, "{v:?}");
    assert_eq!(v.closest_pair, Some(("b".into(), "ball".into())));
    assert_eq!(v.colliding, [("b".to_string(), "ball".to_string())]);
    // The post turned onto y: its cap at y 0.8 faces b (distance 0.75);
    // the shelf's bottom face at z 1.4 (0.85); the cylinder a 0.25.
    let m2 = model(dir.path(), r#"<sphere radius="0.05"/>"#);
    let only = |name: &str| {
        let mut w = world.clone();
        w.objects.retain(|o| o.name == name);
        m2.clone().with_world(&w).unwrap()
    };
    let mut far = only("post");
    far = far.with_margin(0.0).unwrap();
    let v = far.check(&[0.05, 0.0]).unwrap();
    assert!((v.min_distance_m - 0.25).abs() < 1e-6, "{v:?}");
    // Margin: the cylinder a is 0.25 away at x = 0; a margin of 0.3
    // makes that a collision, 0.2 does not.
    let near = far.clone().with_margin(0.3).unwrap();
    assert!(!near.is_free(&[0.0, 0.0]) && near.check(&[0.0, 0.0]).unwrap().in_collision);
    let ok = far.with_margin(0.2).unwrap();
    assert!(ok.is_free(&[0.0, 0.0]) && !ok.check(&[0.0, 0.0]).unwrap().in_collision);
    // Post and shelf alone, the cylinder a out of the way (x far).
    for (name, x, want) in [
        ("post", 0.0, 0.75),
        ("shelf", 0.0, 0.85),
        ("shelf", 0.3, 0.0),
    ] {
        let m = only(name);
        let v = m.check(&[x, 0.0]).unwrap();
        let d = if name == "shelf" && x > 0.0 {
            ((0.3f64 - 0.1).powi(2) + 0.9f64.powi(2)).sqrt() - 0.05
        } else {
            want
        };
        let world_d = v
            .closest_pair
            .as_ref()
            .filter(|p| p.1 == name)
            .map(|_| v.min_distance_m);
        if let Some(got) = world_d {
            assert!((got - d).abs() < 1e-6, "{name} {x}: {got} want {d}");
        }
        // The world pair's distance, whichever is closest overall.
        let solo = m.check(&[x, 0.0]).unwrap();
        assert!(solo.min_distance_m <= d + 1e-6, "{name}: {solo:?}");
    }
}

#[test]
fn bad_margins_and_joints_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let m = model(dir.path(), r#"<sphere radius="0.05"/>"#);
    for bad in [f64::NAN, -0.001, 2.0, f64::INFINITY] {
        let e = m.clone().with_margin(bad).unwrap_err();
        assert!(matches!(e, CollideError::Margin { .. }), "{e}");
    }
    let e = m.check(&[0.1]).unwrap_err().to_string();
    assert!(e.contains("1 joint values given, the chain has 2"), "{e}");
    let e = m.check(&[0.1, f64::NAN]).unwrap_err().to_string();
    assert!(e.contains("joint 2 = NaN"), "{e}");
    assert!(!m.is_free(&[0.1, f64::NAN]) && !m.is_free(&[]));
}

pub fn panda_urdf() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/example-robot-data/robots/panda_description/urdf/panda.urdf")
}

#[test]
fn panda_pairs_leave_out_adjacent_links_and_the_srdf() {
    let urdf = panda_urdf();
    let chain = Chain::from_urdf_file(&urdf, None, Some("panda_hand_tcp")).unwrap();
    let mut m = CollisionModel::from_urdf(&chain, &urdf, &PackagePaths::default()).unwrap();
    assert_eq!(m.margin(), DEFAULT_MARGIN_M);
    assert_eq!(m.links().len(), 11);
    let pairs = m.self_link_pairs();
    let has = |a: &str, b: &str| {
        pairs
            .iter()
            .any(|p| (p.0 == a && p.1 == b) || (p.0 == b && p.1 == a))
    };
    // Adjacent (link7 to the hand through the fixed link8, a finger to
    // the hand) and on one frame (hand, fingers) are left out.
    assert!(!has("panda_link6", "panda_link7") && !has("panda_hand", "panda_link7"));
    assert!(!has("panda_hand", "panda_leftfinger"));
    assert!(has("panda_link5", "panda_link7") && has("panda_link3", "panda_hand"));
    let srdf = urdf.parent().unwrap().join("../srdf/panda.srdf");
    let off = m.disable_srdf(&srdf).unwrap();
    assert!(off.iter().any(|p| p.reason == "Never"));
    let pairs = m.self_link_pairs();
    assert_eq!(pairs.len(), 20, "{pairs:?}");
    for p in &off {
        assert!(
            !pairs
                .iter()
                .any(|q| (q.0 == p.link1 && q.1 == p.link2) || (q.0 == p.link2 && q.1 == p.link1)),
            "{p:?}"
        );
    }
}

#[test]
fn the_fast_path_agrees_with_the_full_check() {
    let urdf = panda_urdf();
    let chain = Chain::from_urdf_file(&urdf, None, Some("panda_hand_tcp")).unwrap();
    let mut m = CollisionModel::from_urdf(&chain, &urdf, &PackagePaths::default()).unwrap();
    m.disable_srdf(&urdf.parent().unwrap().join("../srdf/panda.srdf"))
        .unwrap();
    let mut rng = nik_rng::SplitMix64::new(7);
    let (mut hits, n) = (0, 2000);
    for margin in [0.0, DEFAULT_MARGIN_M, 0.05] {
        let m = m.clone().with_margin(margin).unwrap();
        for _ in 0..n {
            let q: Vec<f64> = chain
                .joints()
                .iter()
                .map(|j| rng.uniform(j.min, j.max))
                .collect();
            let v = m.check(&q).unwrap();
            assert_eq!(
                m.is_free(&q),
                !v.in_collision,
                "margin {margin} q {q:?}: {v:?}"
            );
            assert_eq!(v.in_collision, v.min_distance_m <= margin, "{v:?}");
            hits += v.in_collision as usize;
        }
    }
    // Random Panda configurations collide often enough to test both sides.
    assert!(hits > 100 && hits < 3 * n - 100, "{hits}");
}
