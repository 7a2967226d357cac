//! `nik view`, the views of `nik eval --out`, and the light painting: the
//! page's data against nik's own FK, refusals, and — in a real browser
//! (headless Chromium driven by Playwright, `tests/view/browser.py`) — a
//! page that loads without errors, plays, seeks, and draws the trail where
//! its projection says.
//!
//! The browser tests need Debian's chromium and the pip package
//! playwright (scripts/test installs both) and `unshare --net` (the
//! browser runs in a network namespace of its own, opening a local file):
//! they are `#[ignore]`d with the reason, and scripts/test runs them with
//! `--include-ignored`, where a missing prerequisite is a failure.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{nik, stdout_of, vec_of};
use serde_json::Value;

/// The scene JSON a view embeds.
fn scene_of(html: &Path) -> Value {
    let page = std::fs::read_to_string(html).unwrap();
    let start = page
        .find(r#"<script type="application/json" id="nik-scene">"#)
        .expect("the scene element");
    let rest = &page[start..];
    let open = rest.find('>').unwrap() + 1;
    let close = rest.find("</script>").unwrap();
    serde_json::from_str(&rest[open..close].replace("<\\/", "</")).unwrap()
}

/// The stderr of a command that must fail.
fn failure_of(cmd: &mut assert_cmd::Command) -> String {
    let out = cmd.assert().failure().get_output().stderr.clone();
    String::from_utf8_lossy(&out).into_owned()
}

#[test]
fn a_view_holds_niks_fk_for_every_solver_and_needs_no_network() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v.html");
    nik()
        .args([
            "view",
            "sim",
            "--path",
            "circle",
            "--solver",
            "analytic,dls,global",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let page = std::fs::read_to_string(&out).unwrap();
    for remote in ["http://", "https://", "<link", " src="] {
        assert!(!page.contains(remote), "the page loads {remote}");
    }
    let scene = scene_of(&out);
    let tracks = scene["tracks"].as_array().unwrap();
    let names: Vec<&str> = tracks
        .iter()
        .map(|t| t["solver"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["analytic", "dls", "global"]);
    // global is staged: its stages are recorded per step.
    assert!(
        tracks[2]["stage_names"]
            .as_array()
            .is_some_and(|s| !s.is_empty()),
        "{}",
        tracks[2]
    );
    let target = vec_of(&scene["target"]);
    let per = 3 + 2;
    for t in tracks {
        let steps = t["steps"].as_u64().unwrap() as usize;
        assert_eq!(steps * 3, target.len());
        let points = vec_of(&t["points"]);
        let joints = vec_of(&t["joints"]);
        let errs = vec_of(&t["err_m"]);
        for k in [0, steps / 3, steps - 1] {
            let q: Vec<String> = joints[k * 3..k * 3 + 3]
                .iter()
                .map(|v| v.to_string())
                .collect();
            let fk: Value = serde_json::from_str(&stdout_of(
                nik().args(["fk", "sim", "--json", "--"]).args(&q),
            ))
            .unwrap();
            let p = vec_of(&fk["position"]);
            let tool = &points[(k * per + per - 1) * 3..(k * per + per) * 3];
            for i in 0..3 {
                // Joints and points are both rounded to 1e-6.
                assert!((tool[i] - p[i]).abs() < 5e-6, "step {k}: {tool:?} vs {p:?}");
            }
            let e = ((tool[0] - target[3 * k]).powi(2)
                + (tool[1] - target[3 * k + 1]).powi(2)
                + (tool[2] - target[3 * k + 2]).powi(2))
            .sqrt();
            assert!(
                (e - errs[k]).abs() < 2e-6 + 1e-3 * errs[k],
                "step {k}: {e} vs {}",
                errs[k]
            );
        }
    }
}

#[test]
fn worlds_and_recordings_are_checked_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let world = dir.path().join("w.toml");
    let out = dir.path().join("v.html");
    std::fs::write(
        &world,
        "[[object]]\nname = \"table\"\nshape = \"box\"\nsize = [0.4, -0.3, 0.02]\n",
    )
    .unwrap();
    let err = failure_of(
        nik()
            .args(["view", "sim", "--world"])
            .arg(&world)
            .arg("--out")
            .arg(&out),
    );
    assert!(
        err.contains("object 1 (`table`): `size` = -0.3: must be positive"),
        "{err}"
    );
    assert!(!out.exists());
    let rec = dir.path().join("r.csv");
    std::fs::write(&rec, "t_s,a,b\n0,0.1,0.2\n").unwrap();
    let err = failure_of(
        nik()
            .args(["view", "sim", "--recording"])
            .arg(&rec)
            .arg("--out")
            .arg(&out),
    );
    assert!(err.contains("`t_s` and 3 joint columns"), "{err}");
    // A good world is drawn: its objects are in the scene.
    std::fs::write(
        &world,
        "[[object]]\nshape = \"sphere\"\nradius = 0.03\nposition = [0.1, 0.2, 0.1]\n",
    )
    .unwrap();
    nik()
        .args(["view", "sim", "--world"])
        .arg(&world)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let scene = scene_of(&out);
    assert_eq!(scene["world"][0]["shape"], "sphere");
    assert_eq!(scene["world"][0]["radius"], 0.03);
    // The documented example (docs/WORLD.md) loads, every shape of it.
    nik()
        .args(["view", "sim", "--world"])
        .arg(common::repo_file("docs/worlds/sim-obstacles.toml"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let shapes: Vec<String> = scene_of(&out)["world"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["shape"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(shapes, ["box", "sphere", "cylinder"]);
    // An output that is a folder is refused.
    nik()
        .args(["view", "sim", "--out"])
        .arg(dir.path())
        .assert()
        .failure();
}

#[test]
fn eval_writes_views_and_joints_that_play_and_paint() {
    let dir = tempfile::tempdir().unwrap();
    let eval = dir.path().join("eval");
    nik()
        .args([
            "eval",
            "sim",
            "--solver",
            "analytic,dls",
            "--path",
            "star",
            "--out",
        ])
        .arg(&eval)
        .assert()
        .success();
    for f in [
        "view.html",
        "joints-star-analytic.csv",
        "joints-star-dls.csv",
    ] {
        assert!(eval.join(f).is_file(), "{f}");
    }
    let scene = scene_of(&eval.join("view.html"));
    assert_eq!(scene["tracks"].as_array().unwrap().len(), 2);
    // The joints file is a recording: it plays, and its joints are the
    // view's.
    let played = dir.path().join("played.html");
    nik()
        .args(["view", "sim", "--recording"])
        .arg(eval.join("joints-star-analytic.csv"))
        .arg("--out")
        .arg(&played)
        .assert()
        .success();
    let rec = scene_of(&played);
    let a = vec_of(&rec["tracks"][0]["joints"]);
    let b = vec_of(&scene["tracks"][0]["joints"]);
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 2e-6));
    // The light painting of the folder (and a negative azimuth parses).
    let png = dir.path().join("pics/star.png");
    let printed = stdout_of(
        nik()
            .args([
                "plot",
                "light-painting",
                "sim",
                "--camera",
                "-30,10",
                "--from",
            ])
            .arg(&eval)
            .arg("--out")
            .arg(&png),
    );
    assert!(
        printed.contains("star.png") && printed.contains("star.svg"),
        "{printed}"
    );
    let svg = std::fs::read_to_string(dir.path().join("pics/star.svg")).unwrap();
    assert!(
        svg.contains("camera: azimuth -30.0°, elevation 10.0°"),
        "{}",
        &svg[..400.min(svg.len())]
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 20_000);
    // A folder without that path's joints is refused, naming what it holds.
    let err = failure_of(
        nik()
            .args([
                "plot",
                "light-painting",
                "sim",
                "--path",
                "circle",
                "--from",
            ])
            .arg(&eval)
            .arg("--out")
            .arg(&png),
    );
    assert!(err.contains("no joints-circle-"), "{err}");
}

// ---- in a real browser ----------------------------------------------------

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

fn driver() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/view/browser.py")
}

/// Runs the browser driver inside a fresh network namespace; its JSON.
fn browse(args: &[&str]) -> Value {
    let chromium = std::env::var("NIK_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    assert!(
        Path::new(&chromium).exists(),
        "cannot run: no chromium at {chromium} (scripts/test installs Debian's chromium)"
    );
    let out = Command::new("timeout")
        .args(["-s", "KILL", "300", "unshare", "--net", "--"])
        .arg(python())
        .arg(driver())
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the browser driver failed (scripts/test installs playwright and chromium; the view \
         must load):\n{stdout}\n{stderr}"
    );
    serde_json::from_str(stdout.lines().last().unwrap_or(""))
        .unwrap_or_else(|e| panic!("driver output is not JSON ({e}):\n{stdout}\n{stderr}"))
}

#[test]
#[ignore = "needs chromium, the pip package playwright and `unshare --net`: run scripts/test"]
fn in_chromium_the_view_loads_plays_seeks_and_draws_the_trail_where_projected() {
    let dir = tempfile::tempdir().unwrap();
    let world = dir.path().join("w.toml");
    // A box and a mesh obstacle (a tetrahedron, ASCII STL beside the world).
    let v = [
        [0.0, 0.0, 0.0],
        [0.04, 0.0, 0.0],
        [0.0, 0.04, 0.0],
        [0.0, 0.0, 0.04],
    ];
    let mut stl = String::from("solid tet\n");
    for f in [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]] {
        stl += "facet normal 0 0 0\nouter loop\n";
        for i in f {
            let p: [f64; 3] = v[i];
            stl += &format!("vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        stl += "endloop\nendfacet\n";
    }
    stl += "endsolid tet\n";
    std::fs::write(dir.path().join("tet.stl"), stl).unwrap();
    std::fs::write(
        &world,
        "[[object]]\nname = \"block\"\nshape = \"box\"\nsize = [0.05, 0.05, 0.05]\nposition = [-0.2, 0.1, 0.0]\n\n\
         [[object]]\nname = \"tet\"\nshape = \"mesh\"\nfile = \"tet.stl\"\nposition = [0.15, 0.3, 0.1]\n",
    )
    .unwrap();
    let html = dir.path().join("view.html");
    nik()
        .args([
            "view",
            "sim",
            "--path",
            "star",
            "--solver",
            "analytic,dls",
            "--world",
        ])
        .arg(&world)
        .arg("--out")
        .arg(&html)
        .assert()
        .success();
    let scene = scene_of(&html);
    assert_eq!(scene["world"][1]["shape"], "mesh");
    assert_eq!(scene["world"][1]["triangles"].as_array().unwrap().len(), 12);
    let shots = dir.path().join("shots");
    std::fs::create_dir(&shots).unwrap();
    let r = browse(&["check", html.to_str().unwrap(), shots.to_str().unwrap()]);
    eprintln!("browser check: {r}");
    assert_eq!(r["console_errors"], serde_json::json!([]), "{r}");
    assert_eq!(r["page_errors"], serde_json::json!([]), "{r}");
    let steps = r["steps"].as_u64().unwrap();
    assert_eq!(r["step_after_slider"].as_u64().unwrap(), steps / 2, "{r}");
    // The arm moved between the two times: many pixels differ.
    assert!(r["changed_pixels"].as_u64().unwrap() > 500, "{r}");
    // Playing advances the path and draws frames; the button pauses.
    assert_eq!(r["playing"], true, "{r}");
    assert!(r["step_after_play"].as_u64().unwrap() > 0, "{r}");
    assert!(r["frames_while_playing"].as_u64().unwrap() > 5, "{r}");
    assert_eq!(r["paused"], true, "{r}");
    // The trail lies where the projection says, and nowhere else.
    let (hits, samples) = (
        r["trail_hits"].as_u64().unwrap(),
        r["trail_samples"].as_u64().unwrap(),
    );
    assert!(samples >= 30, "{r}");
    assert!(hits * 100 >= samples * 95, "{r}");
    let (orange, off) = (
        r["off_trail_orange"].as_u64().unwrap(),
        r["off_trail_samples"].as_u64().unwrap(),
    );
    assert!(off >= 100, "{r}");
    assert!(orange * 100 <= off * 2, "{r}");
}

/// A closed path of `n` points through the sim arm's SPEC circle, each
/// segment of the circle cut into equal pieces.
fn dense_circle(dir: &Path, n: usize) -> PathBuf {
    let circle = dir.join("circle.csv");
    nik()
        .args(["path", "sim", "circle", "--out"])
        .arg(&circle)
        .assert()
        .success();
    let text = std::fs::read_to_string(&circle).unwrap();
    let pts: Vec<[f64; 3]> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let m = pts.len();
    let mut out = String::from("x,y,z\n");
    for k in 0..n {
        let s = k as f64 * (m - 1) as f64 / (n - 1) as f64;
        let i = (s.floor() as usize).min(m - 2);
        let f = s - i as f64;
        let p: Vec<f64> = (0..3)
            .map(|j| pts[i][j] * (1.0 - f) + pts[i + 1][j] * f)
            .collect();
        out += &format!("{:.9},{:.9},{:.9}\n", p[0], p[1], p[2]);
    }
    let big = dir.join("big.csv");
    std::fs::write(&big, out).unwrap();
    big
}

#[test]
#[ignore = "needs chromium, the pip package playwright and `unshare --net`: run scripts/test"]
fn a_10000_point_view_stays_under_5_mb_and_plays_in_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let big = dense_circle(dir.path(), 10_000);
    let html = dir.path().join("big.html");
    nik()
        .args(["view", "sim", "--solver", "analytic", "--path"])
        .arg(&big)
        .arg("--out")
        .arg(&html)
        .assert()
        .success();
    let bytes = std::fs::metadata(&html).unwrap().len();
    eprintln!("10,000-point view: {bytes} bytes");
    assert!(bytes <= 5_000_000, "{bytes} bytes");
    let r = browse(&["fps", html.to_str().unwrap()]);
    // The frame rate is measured and reported (docs/BENCHMARKS.md), not
    // asserted: speed is no test's pass mark. The page must play.
    eprintln!(
        "10,000-point view in headless Chromium: {} fps (requestAnimationFrame), {} frames drawn/s, median frame {} ms: {r}",
        r["fps"], r["frames_drawn_per_s"], r["median_frame_ms"]
    );
    if let Ok(file) = std::env::var("NIK_VIEW_FPS_OUT") {
        let mut r = r.clone();
        r["file_bytes"] = bytes.into();
        std::fs::write(file, serde_json::to_string_pretty(&r).unwrap()).unwrap();
    }
    assert_eq!(r["console_errors"], serde_json::json!([]), "{r}");
    assert_eq!(r["steps"], 10_000, "{r}");
    assert!(r["frames_drawn"].as_u64().unwrap() > 0, "{r}");
    assert!(r["steps_advanced"].as_u64().unwrap() > 0, "{r}");
}

/// example-robot-data's robots folder in the test venv (the Pinocchio
/// peer's package, installed by scripts/test).
fn example_robot_data() -> PathBuf {
    let out = Command::new(python())
        .args([
            "-c",
            "import sysconfig; print(sysconfig.get_paths()['purelib'])",
        ])
        .output()
        .unwrap();
    let site = String::from_utf8(out.stdout).unwrap();
    let robots = Path::new(site.trim()).join("cmeel.prefix/share/example-robot-data/robots");
    assert!(
        robots.is_dir(),
        "cannot run: no example-robot-data at {} (scripts/test installs it)",
        robots.display()
    );
    robots
}

#[test]
#[ignore = "needs example-robot-data (pip), chromium, playwright and `unshare --net`: run scripts/test"]
fn a_urdf_arm_is_drawn_with_its_simplified_collada_meshes_in_chromium() {
    let urdf = example_robot_data().join("ur_description/urdf/ur5_robot.urdf");
    let dir = tempfile::tempdir().unwrap();
    let html = dir.path().join("ur5.html");
    nik()
        .arg("view")
        .arg(&urdf)
        .args([
            "--tip", "tool0", "--path", "circle", "--solver", "dls", "--out",
        ])
        .arg(&html)
        .assert()
        .success();
    let scene = scene_of(&html);
    let visuals = scene["visuals"].as_array().expect("visuals");
    // base_link + six moving links, each a COLLADA file of thousands of
    // triangles, simplified to the budget together.
    assert_eq!(
        visuals.len(),
        7,
        "{:?}",
        visuals.iter().map(|v| &v["frame"]).collect::<Vec<_>>()
    );
    let triangles: usize = visuals
        .iter()
        .map(|v| v["triangles"].as_array().unwrap().len() / 3)
        .sum();
    assert!((1000..=3000).contains(&triangles), "{triangles}");
    let steps = scene["tracks"][0]["steps"].as_u64().unwrap() as usize;
    assert_eq!(vec_of(&scene["tracks"][0]["frames"]).len(), steps * 6 * 7);
    // Without meshes: the kinematics only.
    let bare = dir.path().join("bare.html");
    nik()
        .arg("view")
        .arg(&urdf)
        .args(["--tip", "tool0", "--path", "circle", "--no-meshes", "--out"])
        .arg(&bare)
        .assert()
        .success();
    assert!(scene_of(&bare).get("visuals").is_none());
    // In the browser: loads, plays, the arm moves.
    let r = browse(&["check", html.to_str().unwrap()]);
    eprintln!("browser check (ur5 meshes): {r}");
    assert_eq!(r["console_errors"], serde_json::json!([]), "{r}");
    assert_eq!(r["page_errors"], serde_json::json!([]), "{r}");
    assert!(r["changed_pixels"].as_u64().unwrap() > 500, "{r}");
    assert!(r["frames_while_playing"].as_u64().unwrap() > 5, "{r}");
}
