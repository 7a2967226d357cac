use std::path::PathBuf;

/// What is wrong with a robot description.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("cannot read robot file {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("robot file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("robot file {path}: field `{field}`: {message}")]
    Invalid {
        path: String,
        field: String,
        message: String,
    },
    #[error("unknown robot `{name}`: not a preset ({presets}) and no such file")]
    Unknown { name: String, presets: String },
}

/// Why an inverse-kinematics query could not be answered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("expected {expected} joint values, got {got}")]
    WrongJointCount { expected: usize, got: usize },
    #[error("target {target:?} is not a finite point")]
    NonFiniteTarget { target: [f64; 3] },
    #[error("current joints {current:?} contain a non-finite value")]
    NonFiniteJoints { current: Vec<f64> },
    #[error("target {target:?} is unreachable{}", match .distance_m { Some(d) => format!(": about {d:.4} m from the nearest point the arm can reach"), None => " inside the joint limits".to_string() })]
    Unreachable {
        target: [f64; 3],
        distance_m: Option<f64>,
    },
    /// The target is farther from the base than the arm's summed reach.
    #[error(
        "target {target:?} is unreachable: {} m from the base, reach {} m ({} m too far)",
        metres(*.distance_m),
        metres(*.reach_m),
        metres(.distance_m - .reach_m)
    )]
    OutOfReach {
        target: [f64; 3],
        distance_m: f64,
        reach_m: f64,
    },
    /// A joint value (1-based `joint`) outside the limits; `unit` is
    /// `rad`, or `m` for a prismatic joint.
    #[error(
        "joint {joint} ({name}) = {value:?} {unit} is outside its limits [{min}, {max}] {unit}"
    )]
    OutsideLimits {
        joint: usize,
        name: String,
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    /// A solver setting that cannot work (a tolerance of inf or 0, ...).
    #[error("{solver} setting `{field}` = {value:?}: {message}")]
    Config {
        solver: String,
        field: &'static str,
        value: f64,
        message: String,
    },
    #[error("{solver} solver does not apply to this robot: {reason}")]
    NotApplicable { solver: String, reason: String },
    /// An orientation that is no rotation (NaN, zero norm).
    #[error("orientation quaternion {quaternion:?} [qx, qy, qz, qw] {reason}")]
    BadQuaternion {
        quaternion: [f64; 4],
        reason: String,
    },
    /// A target rotation matrix that is not orthonormal and right-handed.
    #[error(
        "target rotation {rotation:?} is not a rotation matrix (orthonormal rows, determinant +1)"
    )]
    BadRotation { rotation: [[f64; 3]; 3] },
}

/// A length for messages: 4 decimals, or scientific notation when huge.
fn metres(v: f64) -> String {
    if v.abs() < 1e5 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}
