//! URDF arms against an independent oracle: Pinocchio (`pinocchio_fk.py`)
//! on the URDFs of the pip package example-robot-data (Panda, UR5, UR10,
//! SO-100, Kinova Jaco, nik's own six-axis arm, a skewed test chain, and
//! the DH robots `sim`, `real` and `desk-arm` as nik writes them in URDF). At 40 seeded random
//! joint vectors per chain, nik's FK (position and rotation) and 6×n
//! Jacobian equal Pinocchio's to 1e-12; and the answers of nik's global
//! pose solver to 10 random reachable poses per chain put Pinocchio's tip
//! at the target within the solver's tolerances. Needs python3 with `pin`
//! and `example-robot-data` (scripts/test-requirements.txt); under
//! `scripts/test` a missing peer is a failure.

use std::path::{Path, PathBuf};
use std::process::Command;

use nik_kinematics::transform::angle_between;
use nik_kinematics::{Chain, Global, GlobalConfig, Kinematics, Pose, Solver, distance};

mod common;
use common::Rng;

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

#[test]
#[ignore = "needs python3 with pin and example-robot-data: run scripts/test"]
fn urdf_fk_jacobian_and_ik_answers_match_pinocchio() {
    let robots = PathBuf::from(run(&["robots-dir"]).trim());
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let six_axis = here.join("../../robots/six-axis.urdf");
    // Skewed, non-unit axes, a skewed prismatic joint, a continuous one.
    let skew = here.join("tests/fixtures/skew.urdf");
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
        (skew, None),
    ];
    // The DH robots, written as URDF by nik (Robot::to_chain, Chain::to_urdf).
    let dir = tempfile_dir();
    let mut cases = cases;
    for (name, robot) in [
        ("sim", nik_kinematics::preset("sim").unwrap()),
        ("real", nik_kinematics::preset("real").unwrap()),
        (
            "desk-arm",
            nik_kinematics::Robot::from_file(&here.join("../../robots/desk-arm.toml")).unwrap(),
        ),
    ] {
        let path = dir.join(format!("{name}.urdf"));
        std::fs::write(&path, robot.to_chain().to_urdf()).unwrap();
        cases.push((path, None));
    }
    let (per_chain, per_chain_ik) = (40, 10);
    let mut input = String::new();
    let mut chains = Vec::new();
    let mut rng = Rng(2024);
    let cfg = GlobalConfig::default();
    let (tol_m, tol_rad) = (
        cfg.local.position_tolerance,
        cfg.local.orientation_tolerance,
    );
    for (file, tip) in &cases {
        let chain = Chain::from_urdf_file(file, None, *tip)
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        input += &format!("urdf {}\ntip {}\njoints", file.display(), chain.tip_link());
        for j in chain.joints() {
            input += &format!(" {}", j.name);
        }
        input += "\n";
        let random = |rng: &mut Rng| -> Vec<f64> {
            (0..chain.dof())
                .map(|i| {
                    let (lo, hi) = chain.limits(i);
                    lo + rng.unit() * (hi - lo)
                })
                .collect()
        };
        let mut qs: Vec<Vec<f64>> = (0..per_chain).map(|_| random(&mut rng)).collect();
        // IK answers from the middle of the limits to poses FK reached.
        let mut global = Global::new(chain.clone(), cfg).unwrap();
        let mid: Vec<f64> = (0..chain.dof())
            .map(|i| {
                let (lo, hi) = chain.limits(i);
                0.5 * (lo + hi)
            })
            .collect();
        let mut targets = Vec::new();
        for _ in 0..per_chain_ik {
            let target = chain.fk_pose(&random(&mut rng)).unwrap();
            let (answer, info) = global.solve_pose(&target, &mid).unwrap();
            qs.push(answer);
            targets.push((target, info.converged));
        }
        for q in &qs {
            input += "q";
            for v in q {
                input += &format!(" {v:?}");
            }
            input += "\n";
        }
        chains.push((file.clone(), chain, qs, targets));
    }
    let (inp, out) = (dir.join("in.txt"), dir.join("out.txt"));
    std::fs::write(&inp, input).unwrap();
    print!(
        "{}",
        run(&["fk", inp.to_str().unwrap(), out.to_str().unwrap()])
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let (mut worst_p, mut worst_r, mut worst_j, mut count) = (0.0f64, 0.0f64, 0.0f64, 0);
    let (mut solved, mut tried) = (0, 0);
    for (file, chain, qs, targets) in &chains {
        let n = chain.dof();
        let (mut cp, mut cr, mut cj) = (0.0f64, 0.0f64, 0.0f64);
        let mut jac = vec![0.0; 6 * n];
        let mut pin_poses = Vec::new();
        for q in qs {
            let want: Vec<f64> = lines
                .next()
                .expect("a pose per query")
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect();
            assert_eq!(want.len(), 12 + 6 * n);
            let got = chain.fk_pose_jacobian(q, &mut jac).unwrap();
            for r in 0..3 {
                cp = cp.max((got.translation[r] - want[r]).abs());
                for c in 0..3 {
                    cr = cr.max((got.rotation[r][c] - want[3 + 3 * r + c]).abs());
                }
            }
            for (a, b) in jac.iter().zip(&want[12..]) {
                cj = cj.max((a - b).abs());
            }
            pin_poses.push(Pose::new(
                [
                    [want[3], want[4], want[5]],
                    [want[6], want[7], want[8]],
                    [want[9], want[10], want[11]],
                ],
                [want[0], want[1], want[2]],
            ));
            count += 1;
        }
        // Pinocchio's pose at each converged IK answer is the target.
        let mut ok = 0;
        for ((target, converged), pin_pose) in targets.iter().zip(&pin_poses[per_chain..]) {
            let dp = distance(pin_pose.translation, target.translation);
            let da = angle_between(&pin_pose.rotation, &target.rotation);
            if *converged {
                assert!(
                    dp <= tol_m * (1.0 + 1e-9) && da <= tol_rad * (1.0 + 1e-9),
                    "{}: converged answer misses by {dp:e} m, {da:e} rad in Pinocchio",
                    name(file)
                );
                ok += 1;
            } else {
                assert!(
                    dp > tol_m || da > tol_rad,
                    "{}: a miss that is a hit",
                    name(file)
                );
            }
        }
        println!(
            "{} -> {} ({n} joints): max |dp| {cp:.2e} m, |dR| {cr:.2e}, |dJ| {cj:.2e}; global IK {ok}/{per_chain_ik} (checked by Pinocchio)",
            name(file),
            chain.tip_link(),
        );
        assert!(
            cp <= 1e-12 && cr <= 1e-12 && cj <= 1e-12,
            "{}: {cp:e} m, {cr:e}, {cj:e}",
            name(file)
        );
        worst_p = worst_p.max(cp);
        worst_r = worst_r.max(cr);
        worst_j = worst_j.max(cj);
        solved += ok;
        tried += per_chain_ik;
    }
    assert!(lines.next().is_none(), "more poses than queries");
    assert_eq!(count, cases.len() * (per_chain + per_chain_ik));
    println!(
        "{count} poses: max |dp| {worst_p:.2e} m, |dR| {worst_r:.2e}, |dJ| {worst_j:.2e}; global IK {solved}/{tried}"
    );
    // Cold solves of FK-reached poses: nearly all converge.
    assert!(
        solved * 10 >= tried * 9,
        "global IK solved only {solved}/{tried}"
    );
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
