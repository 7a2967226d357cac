//! Pose datasets (issue 14): the columns, the orientation each row stores
//! against a rotation composed by hand from the URDF, the joints shared
//! with the position dataset of the same seed, file round trips and the
//! refusal of a quaternion that is not a rotation.

use std::path::Path;

use nik_data::{DataError, Dataset, DatasetConfig, Sampling, generate, generate_pose};
use nik_kinematics::Robot;

fn six_axis() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
    Robot::from_urdf_file(Path::new(path), None, None).unwrap()
}

fn config(targets: usize, samples: usize) -> DatasetConfig {
    DatasetConfig {
        sampling: Sampling::Random { targets, samples },
        eps: 0.2,
        seed: 7,
    }
}

type M3 = [[f64; 3]; 3];

/// The rotation of a unit quaternion `[x, y, z, w]`, written out (the
/// textbook formula, not nik's code).
fn rotation_of(q: [f64; 4]) -> M3 {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

#[test]
fn pose_rows_hold_the_tool_pose_of_their_target_joints() {
    let robot = six_axis();
    let n = robot.dof();
    let data = generate_pose(&robot, &config(200, 3)).unwrap();
    assert!(data.is_pose());
    assert_eq!(
        (data.rows(), data.width(), data.target_width()),
        (600, 7 + 2 * n, 7)
    );
    let names = data.column_names();
    assert_eq!(&names[..7], ["x", "y", "z", "qx", "qy", "qz", "qw"]);
    assert_eq!(names[7], "q1_in");
    assert_eq!(names[7 + n], "q1");
    for i in 0..data.rows() {
        let tool = robot.fk_pose(data.targets(i)).unwrap();
        let r = data.row(i);
        for (got, want) in r[..3].iter().zip(tool.translation) {
            assert!((got - want).abs() < 1e-12);
        }
        let q = data.quaternion(i).unwrap();
        assert!(q[3] >= 0.0, "row {i}: qw >= 0");
        let m = rotation_of(q);
        for (a, b) in m.iter().flatten().zip(tool.rotation.iter().flatten()) {
            assert!(
                (a - b).abs() < 1e-12,
                "row {i}: {m:?} vs {:?}",
                tool.rotation
            );
        }
        // SPEC 2's perturbation: inputs within eps / 2 of the targets.
        for (a, b) in data.inputs(i).iter().zip(data.targets(i)) {
            assert!((a - b).abs() <= 0.1 + 1e-12);
        }
    }
}

#[test]
fn a_pose_dataset_has_the_joints_of_the_position_dataset_of_its_seed() {
    let robot = six_axis();
    let n = robot.dof();
    let pose = generate_pose(&robot, &config(100, 2)).unwrap();
    let position = generate(&robot, &config(100, 2)).unwrap();
    for i in 0..pose.rows() {
        assert_eq!(pose.row(i)[..3], position.row(i)[..3]);
        assert_eq!(pose.inputs(i), position.inputs(i));
        assert_eq!(pose.targets(i), position.targets(i));
        assert_eq!(pose.row(i).len(), position.row(i).len() + 4);
    }
    assert_eq!(position.quaternion(0), None);
    assert_eq!(pose.dof(), n);
}

#[test]
fn pose_datasets_round_trip_through_parquet_and_csv() {
    let robot = six_axis();
    let data = generate_pose(&robot, &config(50, 2)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for name in ["d.parquet", "d.csv"] {
        let path = dir.path().join(name);
        nik_data::write(&data, &path).unwrap();
        let back = nik_data::load(&path).unwrap();
        assert!(back.is_pose(), "{name}");
        assert_eq!(back, data, "{name}");
    }
}

#[test]
fn a_quaternion_that_is_not_a_rotation_is_refused_by_row() {
    let robot = six_axis();
    let data = generate_pose(&robot, &config(5, 1)).unwrap();
    let mut values = data.values().to_vec();
    let w = data.width();
    values[3 * w + 6] += 0.5; // row 3's qw
    let err = Dataset::new_pose(robot.dof(), values).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, DataError::Shape { .. }), "{text}");
    assert!(text.contains("row 3") && text.contains("norm"), "{text}");

    // And in a file: a CSV whose quaternion column was scaled.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    nik_data::write(&data, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(String::from).collect();
    cells[3] = "2.0".into();
    lines[1] = cells.join(",");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let err = nik_data::load(&path).unwrap_err().to_string();
    assert!(err.contains("row 0") && err.contains("not 1"), "{err}");
}

#[test]
fn a_header_with_orientation_columns_out_of_order_is_named() {
    let robot = six_axis();
    let data = generate_pose(&robot, &config(3, 1)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    nik_data::write(&data, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let fixed = text.replacen("qx,qy,qz,qw", "qx,qy,qw,qz", 1);
    std::fs::write(&path, fixed).unwrap();
    let err = nik_data::load(&path).unwrap_err().to_string();
    assert!(err.contains("column 6 is `qw`, expected `qz`"), "{err}");
}
