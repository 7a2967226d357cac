//! FK of URDF arms against an independent oracle: Pinocchio
//! (`pinocchio_fk.py`) on the URDFs of the pip package example-robot-data
//! (Panda, UR5, UR10, SO-100, Kinova Jaco, and nik's own six-axis arm), at
//! 40 seeded random joint vectors per chain, position and rotation to
//! 1e-12. Needs python3 with `pin` and `example-robot-data`
//! (scripts/test-requirements.txt); under `scripts/test` a missing peer is
//! a failure.

use std::path::{Path, PathBuf};
use std::process::Command;

use nik_kinematics::{Chain, Kinematics};

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pinocchio_fk.py")
}

fn run(args: &[&str]) -> String {
    let out = Command::new(python())
        .arg(script())
        .args(args)
        .output()
        .expect("python3 runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "pinocchio_fk.py {args:?} failed:\n{text}"
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[test]
#[ignore = "needs python3 with pin and example-robot-data: run scripts/test"]
fn urdf_fk_matches_pinocchio() {
    let robots = PathBuf::from(run(&["robots-dir"]).trim());
    let six_axis = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/six-axis.urdf");
    // (file, tip link; None: nik's default tip).
    let cases: Vec<(PathBuf, Option<&str>)> = vec![
        (
            robots.join("panda_description/urdf/panda.urdf"),
            Some("panda_hand_tcp"),
        ),
        (
            robots.join("panda_description/urdf/panda.urdf"),
            Some("panda_leftfinger"),
        ),
        (
            robots.join("ur_description/urdf/ur5_robot.urdf"),
            Some("tool0"),
        ),
        (
            robots.join("ur_description/urdf/ur5_robot.urdf"),
            Some("ee_link"),
        ),
        (
            robots.join("ur_description/urdf/ur10_robot.urdf"),
            Some("tool0"),
        ),
        (robots.join("so_arm_description/urdf/so100.urdf"), None),
        (
            robots.join("so_arm_description/urdf/so100.urdf"),
            Some("gripper"),
        ),
        (
            robots.join("kinova_description/robots/kinova.urdf"),
            Some("j2s6s200_end_effector"),
        ),
        (
            robots.join("kinova_description/robots/kinova.urdf"),
            Some("j2s6s200_link_finger_tip_1"),
        ),
        (six_axis, None),
    ];
    let per_chain = 40;
    let mut input = String::new();
    let mut chains = Vec::new();
    let mut rng = Rng(2024);
    for (file, tip) in &cases {
        let chain = Chain::from_urdf_file(file, None, *tip)
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        input += &format!("urdf {}\ntip {}\njoints", file.display(), chain.tip_link());
        for j in chain.joints() {
            input += &format!(" {}", j.name);
        }
        input += "\n";
        let mut qs = Vec::new();
        for _ in 0..per_chain {
            let q: Vec<f64> = (0..chain.dof())
                .map(|i| {
                    let (lo, hi) = chain.limits(i);
                    lo + rng.unit() * (hi - lo)
                })
                .collect();
            input += "q";
            for v in &q {
                input += &format!(" {v:?}");
            }
            input += "\n";
            qs.push(q);
        }
        chains.push((file.clone(), chain, qs));
    }
    let dir = tempfile_dir();
    let (inp, out) = (dir.join("in.txt"), dir.join("out.txt"));
    std::fs::write(&inp, input).unwrap();
    print!(
        "{}",
        run(&["fk", inp.to_str().unwrap(), out.to_str().unwrap()])
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let (mut worst_p, mut worst_r, mut count) = (0.0f64, 0.0f64, 0);
    for (file, chain, qs) in &chains {
        let (mut cp, mut cr) = (0.0f64, 0.0f64);
        for q in qs {
            let want: Vec<f64> = lines
                .next()
                .expect("a pose per query")
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect();
            assert_eq!(want.len(), 12);
            let got = chain.fk_pose(q).unwrap();
            for r in 0..3 {
                cp = cp.max((got.translation[r] - want[r]).abs());
                for c in 0..3 {
                    cr = cr.max((got.rotation[r][c] - want[3 + 3 * r + c]).abs());
                }
            }
            count += 1;
        }
        println!(
            "{} -> {} ({} joints): max |dp| {cp:.2e} m, max |dR| {cr:.2e}",
            name(file),
            chain.tip_link(),
            chain.dof()
        );
        assert!(
            cp <= 1e-12 && cr <= 1e-12,
            "{}: {cp:e} m, {cr:e}",
            name(file)
        );
        worst_p = worst_p.max(cp);
        worst_r = worst_r.max(cr);
    }
    assert!(lines.next().is_none(), "more poses than queries");
    assert_eq!(count, cases.len() * per_chain);
    println!("{count} poses: max |dp| {worst_p:.2e} m, max |dR| {worst_r:.2e}");
    std::fs::remove_dir_all(&dir).ok();
}

fn name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

fn tempfile_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("nik-pinocchio-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}
