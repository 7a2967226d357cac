//! The pose-IK sitting's files, shared by its two nik programs
//! (`pose_csv`, `pose_model_csv`): POSES.csv rows in, ANSWERS.csv rows out.

use std::fmt::Write as _;

use nik_kinematics::{Pose, PoseSolveInfo, Robot};

/// One row of POSES.csv: the target and the two starts.
pub struct Row {
    pub target: Pose,
    pub warm: Vec<f64>,
    pub cold: Vec<f64>,
}

/// POSES.csv's rows: columns `x,y,z,qx,qy,qz,qw`, then `warm_<joint>` and
/// `cold_<joint>` for every joint of `robot` (its names, in its order);
/// other columns are ignored.
pub fn read(path: &str, robot: &Robot) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{path}: no column {name}"))
    };
    let pose_cols: Vec<usize> = ["x", "y", "z", "qx", "qy", "qz", "qw"]
        .iter()
        .map(|c| col(c))
        .collect();
    let joint_cols = |prefix: &str| -> Vec<usize> {
        robot
            .joint_names()
            .iter()
            .map(|j| col(&format!("{prefix}_{j}")))
            .collect()
    };
    let (warm_cols, cold_cols) = (joint_cols("warm"), joint_cols("cold"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.trim().parse().unwrap()).collect();
            let p = |i: usize| v[pose_cols[i]];
            Row {
                target: Pose::from_quaternion([p(0), p(1), p(2)], [p(3), p(4), p(5), p(6)])
                    .unwrap(),
                warm: warm_cols.iter().map(|&c| v[c]).collect(),
                cold: cold_cols.iter().map(|&c| v[c]).collect(),
            }
        })
        .collect()
}

/// ANSWERS.csv's header after its `# {json}` line.
pub fn header(robot: &Robot) -> String {
    let mut text = "solver,mode,pose,time_us,claimed,iterations".to_string();
    for j in robot.joint_names() {
        write!(text, ",q_{j}").unwrap();
    }
    text.push('\n');
    text
}

/// One answer row of ANSWERS.csv: the solver's name and mode, the pose's
/// row number, the solve's wall time alone (µs), the solver's own
/// `converged` flag (the judge counts where it disagrees with Pinocchio),
/// its iterations and the answer's joints.
pub fn answer(
    text: &mut String,
    run: (&str, &str),
    i: usize,
    us: f64,
    info: &PoseSolveInfo,
    q: &[f64],
) {
    let (name, mode) = run;
    write!(
        text,
        "{name},{mode},{i},{us:.3},{},{}",
        info.converged as u8, info.iterations
    )
    .unwrap();
    for v in q {
        write!(text, ",{v}").unwrap();
    }
    text.push('\n');
}
