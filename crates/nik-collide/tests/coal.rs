//! nik-collide against an independent oracle: coal, through Pinocchio's
//! geometry model (`coal_collide.py`), on the URDFs, collision meshes and
//! SRDFs of the pip package example-robot-data (Panda, UR5).
//!
//! * The pairs: Pinocchio's (addAllCollisionPairs, then the SRDF's
//!   removed) are nik's plus only pairs nik leaves out as adjacent.
//! * Distances: with the meshes replaced by their convex hulls on both
//!   sides (coal's qhull, parry's quickhull), every pair's signed
//!   distance at random configurations equals coal's to 1e-6 m when apart
//!   (GJK on both; primitives of panda_collision.urdf — spheres,
//!   cylinders, boxes — and hulls alike); overlapping pairs overlap on
//!   both sides (depths by EPA, reported); the world of
//!   docs/worlds/table-two-boxes.toml likewise.
//! * Verdicts at margin 0 on 10,000 random configurations: at least
//!   99.9 % agree and every disagreement lies within 1 mm of contact (by
//!   coal's distance); the exact-mesh verdict (coal's BVH of triangles) is
//!   reported beside it (hulls only ever add collisions).
//!
//! Needs python3 with `pin` and `example-robot-data`
//! (scripts/test-requirements.txt); under `scripts/test` a missing peer
//! is a failure.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nik_collide::{CollisionModel, Pair, adjacent_pairs};
use nik_kinematics::Chain;
use nik_scene::{PackagePaths, Shape, World};

fn run(args: &[&str]) -> String {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/coal_collide.py");
    nik_kinematics::testing::run_python(&script, args)
}

fn robots() -> PathBuf {
    PathBuf::from(run(&["robots-dir"]).trim())
}

struct Robot {
    name: &'static str,
    urdf: PathBuf,
    srdf: PathBuf,
    tip: &'static str,
}

fn panda(urdf: &str) -> Robot {
    let r = robots().join("panda_description");
    Robot {
        name: "panda",
        urdf: r.join("urdf").join(urdf),
        srdf: r.join("srdf/panda.srdf"),
        tip: "panda_hand_tcp",
    }
}

fn ur5() -> Robot {
    let r = robots().join("ur_description");
    Robot {
        name: "ur5",
        urdf: r.join("urdf/ur5_robot.urdf"),
        srdf: r.join("srdf/ur5.srdf"),
        tip: "tool0",
    }
}

fn model(r: &Robot) -> (Chain, CollisionModel) {
    let chain = Chain::from_urdf_file(&r.urdf, None, Some(r.tip)).unwrap();
    let mut m = CollisionModel::from_urdf(&chain, &r.urdf, &PackagePaths::default())
        .unwrap()
        .with_margin(0.0)
        .unwrap();
    m.disable_srdf(&r.srdf).unwrap();
    (chain, m)
}

fn random_q(chain: &Chain, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = nik_rng::SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            chain
                .joints()
                .iter()
                .map(|j| rng.uniform(j.min, j.max))
                .collect()
        })
        .collect()
}

/// The packages folder Pinocchio resolves `package://example-robot-data`
/// against (the folder above the robots' `example-robot-data`).
fn share(r: &Robot) -> PathBuf {
    r.urdf
        .ancestors()
        .find(|a| a.file_name().is_some_and(|n| n == "example-robot-data"))
        .and_then(Path::parent)
        .unwrap()
        .to_path_buf()
}

/// coal's answers: (its pair list, its links, a row of distances per q).
fn coal(
    r: &Robot,
    chain: &Chain,
    pairs: &[Pair],
    hull: bool,
    world: Option<&World>,
    qs: &[Vec<f64>],
) -> (Vec<Pair>, Vec<String>, Vec<Vec<f64>>) {
    let dir = tempfile::tempdir().unwrap();
    let mut inp = String::new();
    writeln!(inp, "packages {}", share(r).display()).unwrap();
    writeln!(inp, "urdf {}", r.urdf.display()).unwrap();
    writeln!(inp, "srdf {}", r.srdf.display()).unwrap();
    writeln!(inp, "hull {}", hull as u8).unwrap();
    let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    writeln!(inp, "joints {}", names.join(" ")).unwrap();
    let flat: Vec<String> = pairs.iter().map(|p| format!("{} {}", p.0, p.1)).collect();
    writeln!(inp, "pairs {}", flat.join(" ")).unwrap();
    writeln!(inp, "pairs srdf").unwrap();
    for o in world.map_or(&[][..], |w| &w.objects[..]) {
        let p = o.pose.translation;
        let q = o.pose.quaternion();
        let pose = format!(
            "{} {} {} {} {} {} {}",
            p[0], p[1], p[2], q[0], q[1], q[2], q[3]
        );
        match &o.shape {
            Shape::Box { size } => writeln!(inp, "box {} {} {} {pose}", size[0], size[1], size[2]),
            Shape::Sphere { radius } => writeln!(inp, "sphere {radius} {} {} {}", p[0], p[1], p[2]),
            Shape::Cylinder { radius, length } => {
                writeln!(inp, "cylinder {radius} {length} {pose}")
            }
            Shape::Mesh { .. } => panic!("no mesh obstacles in the oracle"),
        }
        .unwrap();
    }
    for q in qs {
        let v: Vec<String> = q.iter().map(|x| format!("{x:?}")).collect();
        writeln!(inp, "q {}", v.join(" ")).unwrap();
    }
    let (i, o) = (dir.path().join("in.txt"), dir.path().join("out.txt"));
    std::fs::write(&i, inp).unwrap();
    run(&["run", i.to_str().unwrap(), o.to_str().unwrap()]);
    let text = std::fs::read_to_string(&o).unwrap();
    let mut lines = text.lines();
    // The `links ...` and `pairs ...` lines: their words after the first.
    let mut words = || -> Vec<String> {
        let line = lines.next().unwrap();
        line.split_whitespace().skip(1).map(String::from).collect()
    };
    let (links, words) = (words(), words());
    let coal_pairs = words
        .chunks(2)
        .map(|c| {
            if c[0] <= c[1] {
                (c[0].clone(), c[1].clone())
            } else {
                (c[1].clone(), c[0].clone())
            }
        })
        .collect();
    let rows = lines
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    (coal_pairs, links, rows)
}

/// nik's pair distances against coal's row by row: apart to `apart`,
/// overlapping to 1e-4; returns the largest differences.
fn compare_distances(
    m: &CollisionModel,
    qs: &[Vec<f64>],
    rows: &[Vec<f64>],
    apart: f64,
    what: &str,
) -> (f64, f64) {
    let (mut worst_apart, mut worst_overlap, mut epa_failures) = (0.0f64, 0.0f64, 0);
    for (q, row) in qs.iter().zip(rows) {
        let ours = m.distances(q).unwrap();
        assert_eq!(ours.len(), row.len(), "{what}");
        for ((pair, d), c) in ours.iter().zip(row) {
            let diff = (d - c).abs();
            if *d > 1e-9 && *c > 1e-9 {
                worst_apart = worst_apart.max(diff);
                assert!(diff < apart, "{what} {pair:?} at {q:?}: nik {d}, coal {c}");
            } else if *d < -1e-9 && *c < -1.0 {
                // coal's EPA failed (it answers -f64::MAX): overlapping,
                // depth unknown.
                epa_failures += 1;
            } else if *d < -1e-9 && *c < -1e-9 {
                // Both overlap: the verdict. The depths (EPA on both
                // sides, a link's deepest part pair) are reported, not
                // asserted: they differ by millimetres on deep overlaps
                // of cylinders and boxes.
                worst_overlap = worst_overlap.max(diff);
            } else {
                // One says touching, the other just apart or in: contact.
                assert!(diff < 1e-6, "{what} {pair:?} at {q:?}: nik {d}, coal {c}");
            }
        }
    }
    println!(
        "{what}: largest difference apart {worst_apart:.2e} m, overlapping {worst_overlap:.2e} m \
         ({epa_failures} overlapping pairs coal's EPA gave no depth for)"
    );
    (worst_apart, worst_overlap)
}

#[test]
#[ignore = "needs python3 with pin and example-robot-data: run scripts/test"]
fn pairs_honour_the_srdf_like_pinocchio() {
    for r in [panda("panda.urdf"), ur5()] {
        let (chain, m) = model(&r);
        let ours = m.self_link_pairs();
        let (theirs, _, _) = coal(&r, &chain, &ours, true, None, &[]);
        let g = nik_scene::urdf_geometry(
            &chain,
            &r.urdf,
            nik_scene::Element::Collision,
            &PackagePaths::default(),
        )
        .unwrap();
        let adjacent = adjacent_pairs(&g.joints);
        for p in &ours {
            assert!(
                theirs.contains(p),
                "{}: nik checks {p:?}, Pinocchio does not",
                r.name
            );
        }
        let extra: Vec<_> = theirs.iter().filter(|p| !ours.contains(p)).collect();
        for p in &extra {
            assert!(
                adjacent.contains(&(p.0.as_str(), p.1.as_str())),
                "{}: {p:?}",
                r.name
            );
        }
        println!(
            "{}: nik {} pairs, Pinocchio {} (+{} adjacent ones the SRDF leaves on: {extra:?})",
            r.name,
            ours.len(),
            theirs.len(),
            extra.len()
        );
    }
}

#[test]
#[ignore = "needs python3 with pin and example-robot-data: run scripts/test"]
fn hull_and_primitive_distances_match_coal() {
    for r in [panda("panda_collision.urdf"), ur5(), panda("panda.urdf")] {
        let (chain, m) = model(&r);
        let qs = random_q(&chain, 300, 11);
        let (_, _, rows) = coal(&r, &chain, &m.self_link_pairs(), true, None, &qs);
        let what = format!(
            "{} {}",
            r.name,
            r.urdf.file_name().unwrap().to_string_lossy()
        );
        compare_distances(&m, &qs, &rows, 1e-6, &what);
    }
}

#[test]
#[ignore = "needs python3 with pin and example-robot-data: run scripts/test"]
fn world_distances_match_coal() {
    let file =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/worlds/table-two-boxes.toml");
    let world = World::load(&file).unwrap();
    for r in [panda("panda.urdf"), ur5()] {
        let (chain, m) = model(&r);
        let m = m.with_world(&world).unwrap();
        let qs = random_q(&chain, 300, 12);
        let (_, links, rows) = coal(&r, &chain, &m.self_link_pairs(), true, Some(&world), &qs);
        assert_eq!(links, m.links(), "{}: link order", r.name);
        compare_distances(
            &m,
            &qs,
            &rows,
            1e-6,
            &format!("{} + table-two-boxes", r.name),
        );
    }
}

#[test]
#[ignore = "needs python3 with pin and example-robot-data: run scripts/test"]
fn self_collision_verdicts_agree_with_coal_on_10000_configurations() {
    const N: usize = 10_000;
    const CONTACT_M: f64 = 1e-3;
    for r in [panda("panda.urdf"), ur5()] {
        let (chain, m) = model(&r);
        let qs = random_q(&chain, N, 13);
        let pairs = m.self_link_pairs();
        let (_, _, hull_rows) = coal(&r, &chain, &pairs, true, None, &qs);
        let (_, _, exact_rows) = coal(&r, &chain, &pairs, false, None, &qs);
        let (mut agree, mut exact_agree, mut colliding) = (0, 0, 0);
        for ((q, h), e) in qs.iter().zip(&hull_rows).zip(&exact_rows) {
            let v = m.check(q).unwrap();
            let coal_min = h.iter().copied().fold(f64::INFINITY, f64::min);
            let coal_hit = coal_min <= 0.0;
            colliding += v.in_collision as usize;
            if v.in_collision == coal_hit {
                agree += 1;
            } else {
                assert!(
                    coal_min.abs() <= CONTACT_M,
                    "{} at {q:?}: nik {v:?}, coal's closest {coal_min} m",
                    r.name
                );
            }
            let exact_hit = e.iter().any(|d| *d <= 0.0);
            exact_agree += (v.in_collision == exact_hit) as usize;
        }
        let rate = agree as f64 / N as f64;
        println!(
            "{}: verdicts agree with coal (hulls) on {agree}/{N} = {:.2} %, with coal's exact meshes on {exact_agree}/{N} = {:.2} %; {colliding} in collision",
            r.name,
            100.0 * rate,
            100.0 * exact_agree as f64 / N as f64
        );
        assert!(rate >= 0.999, "{}: {rate}", r.name);
        assert!(
            colliding > N / 50 && colliding < N - N / 50,
            "{}: {colliding}",
            r.name
        );
    }
}
