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
    #[error("{solver} solver does not apply to this robot: {reason}")]
    NotApplicable { solver: String, reason: String },
}
