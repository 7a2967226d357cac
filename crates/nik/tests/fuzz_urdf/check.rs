//! `nik check` cases: the Panda of example-robot-data (its collision
//! meshes and SRDF) with hostile scene files, SRDFs, mesh paths, margins
//! and joints; every answer judged by the verdict oracle.

use super::arms::inside;
use super::*;

const MARGIN: Pool = &[
    ("0.005", Fine),
    ("0", Fine),
    ("0.2", Fine),
    ("-0.001", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
    ("2", Absurd),
    ("1e308", Absurd),
];

/// The Panda fixture's URDF, SRDF and its joint limits.
fn panda(b: &Builder) -> (String, String, Vec<(f64, f64)>) {
    let urdf = b
        .fix
        .file("example-robot-data/robots/panda_description/urdf/panda.urdf");
    let srdf = b
        .fix
        .file("example-robot-data/robots/panda_description/srdf/panda.srdf");
    let robot = Robot::from_urdf_file(Path::new(&urdf), None, Some("panda_hand_tcp")).unwrap();
    (urdf, srdf, robot.limits().collect())
}

/// The URDF to check: the fixture, or a copy in the case folder with a
/// hostile collision element (its other meshes found through
/// `--package-path`, which the copy then needs).
fn robot(b: &mut Builder, urdf: &str) -> (String, Vec<String>) {
    if !b.hostile(30) {
        return (urdf.to_string(), Vec::new());
    }
    let text = std::fs::read_to_string(urdf).unwrap();
    let link3 = "package://example-robot-data/robots/panda_description/meshes/collision/link3.stl";
    let text = match b.rng.below(6) {
        0 => {
            b.mark_naming("a collision mesh that is not there", "panda_link3");
            text.replace(link3, "meshes/none.stl")
        }
        1 => {
            b.mark_naming("a collision mesh that is a directory", "panda_link3");
            text.replace(link3, "file:///")
        }
        2 => {
            b.mark_naming("a collision mesh /dev/null", "panda_link3");
            text.replace(link3, "file:///dev/null")
        }
        3 => {
            // A corrupted copy of a mesh: its outcome is not fixed.
            let stl = Path::new(urdf)
                .parent()
                .unwrap()
                .join("../meshes/collision/link3.stl");
            let bad = b.corrupt_bytes(std::fs::read(stl).unwrap(), "stl");
            text.replace(link3, &format!("file://{bad}"))
        }
        4 => {
            b.mark_naming("a collision box of negative size", "panda_leftfinger");
            text.replacen("<box size=\"", "<box size=\"-", 1)
        }
        _ => {
            b.mark_naming("an unknown collision geometry", "panda_link3");
            text.replace(
                &format!("<mesh filename=\"{link3}\""),
                &format!("<cone filename=\"{link3}\""),
            )
        }
    };
    let package = format!("example-robot-data={}", b.fix.file("example-robot-data"));
    (
        b.write("panda.urdf", text),
        vec!["--package-path".into(), package],
    )
}

fn srdf(b: &mut Builder, srdf: &str) -> String {
    if !b.hostile(25) {
        return srdf.to_string();
    }
    let text = std::fs::read_to_string(srdf).unwrap();
    match b.rng.below(5) {
        0 => {
            b.mark_naming("an SRDF naming a link the URDF lacks", "panda_elbow");
            let t = text.replacen("link2=\"panda_link4\"", "link2=\"panda_elbow\"", 1);
            b.write("bad.srdf", t)
        }
        1 => {
            b.mark_naming("an SRDF element without link1", "link1");
            let t = text.replacen("link1=\"panda_link0\" ", "", 1);
            b.write("bad.srdf", t)
        }
        2 => {
            b.mark(Absurd, "an SRDF that is not XML");
            b.write("bad.srdf", &text[..text.len() / 2])
        }
        3 => {
            b.mark(Absurd, "an SRDF that is not there");
            b.dir.join("missing.srdf").display().to_string()
        }
        _ => b.corrupt_bytes(text.into_bytes(), "srdf"),
    }
}

fn world(b: &mut Builder) -> String {
    let good = b.fix.file("table-two-boxes.toml");
    if !b.hostile(30) {
        return good;
    }
    let obj = |body: &str| format!("[[object]]\nname = \"thing\"\n{body}\n");
    let (body, what, word) = match b.rng.below(7) {
        0 => (
            "shape = \"box\"\nsize = [0.1, nan, 0.1]",
            "a NaN box size",
            "`size`",
        ),
        1 => (
            "shape = \"sphere\"\nradius = -0.1",
            "a negative radius",
            "`radius`",
        ),
        2 => ("shape = \"cone\"\nradius = 0.1", "an unknown shape", "cone"),
        3 => (
            "shape = \"sphere\"\nradius = 0.1\nposition = [0, 1e308, 0]",
            "an absurd position",
            "`position`",
        ),
        4 => (
            "shape = \"mesh\"\nfile = \"gone.stl\"",
            "a mesh obstacle that is not there",
            "`file`",
        ),
        5 => (
            "shape = \"mesh\"\nfile = \"package://nosuchpkg/m.stl\"",
            "a mesh obstacle in a package nowhere",
            "nosuchpkg",
        ),
        _ => {
            let t = std::fs::read(&good).unwrap();
            return b.corrupt_bytes(t, "toml");
        }
    };
    b.mark_naming(what, word);
    b.write("world.toml", obj(body))
}

/// `nik check PANDA [--srdf] [--world] [--collision-margin] (-- q | --joints F --out V)`.
pub(crate) fn collision_check(b: &mut Builder) {
    let (urdf, srdf_file, limits) = panda(b);
    let (urdf, packages) = robot(b, &urdf);
    b.args.extend([
        "check".into(),
        urdf,
        "--tip".into(),
        "panda_hand_tcp".into(),
    ]);
    b.args.extend(packages);
    if b.rng.chance(60) {
        let s = srdf(b, &srdf_file);
        b.args.extend(["--srdf".into(), s]);
    }
    if b.rng.chance(50) {
        let w = world(b);
        b.args.extend(["--world".into(), w]);
    }
    b.opt(30, "--collision-margin", MARGIN);
    let row = |b: &mut Builder| -> Vec<String> {
        let mut q: Vec<String> = inside(b.rng, &limits)
            .iter()
            .map(|v| format!("{v}"))
            .collect();
        if b.hostile(15) {
            if b.rng.chance(30) {
                q.pop();
                b.mark(Absurd, "one joint too few");
            } else {
                let i = b.rng.below(q.len());
                let v = *b.rng.pick(&["nan", "inf", "1e308", "x"]);
                q[i] = v.into();
                b.mark(Absurd, format!("joint {} = {v}", i + 1));
            }
        }
        q
    };
    if b.rng.chance(30) {
        let mut text = String::from("q1,q2,q3,q4,q5,q6,q7\n");
        for _ in 0..1 + b.rng.below(6) {
            text += &row(b).join(",");
            text += "\n";
        }
        let mut joints = b.write("joints.csv", text);
        let out = b.out("csv", &mut [&mut joints]);
        b.args
            .extend(["--joints".into(), joints, "--out".into(), out]);
    } else {
        if b.rng.chance(50) {
            b.arg("--json");
            b.json = true;
        }
        b.arg("--");
        let q = row(b);
        b.args.extend(q);
    }
}
