//! Typed errors of the ROS 2 node.

use thiserror::Error;

/// A trajectory that may not be sent or followed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TrajectoryError {
    #[error("the trajectory has no points")]
    Empty,
    #[error("joint names {got:?} do not match the robot's {want:?}")]
    JointNames { got: Vec<String>, want: Vec<String> },
    #[error("point {index}: time_from_start {time} s is not after the previous point")]
    TimeNotIncreasing { index: usize, time: f64 },
    #[error("point {index}: {positions} positions and {velocities} velocities for {joints} joints")]
    PointSize {
        index: usize,
        positions: usize,
        velocities: usize,
        joints: usize,
    },
    #[error("point {index}: joint `{joint}` = {value} is outside its limits")]
    OutsideLimits {
        index: usize,
        joint: String,
        value: f64,
    },
    #[error("point {index}: joint speed {speed} exceeds the cap {cap}")]
    TooFast { index: usize, speed: f64, cap: f64 },
    #[error("point {index}: a position or velocity is not finite")]
    NonFinite { index: usize },
    #[error("the last point is not at rest (its velocities must be zero)")]
    NotAtRest,
    #[error("{name} must be a positive finite number, got {value}")]
    BadLimit { name: &'static str, value: f64 },
}

/// Why a target produced no trajectory. Each is logged as a warning and
/// nothing is published.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Rejection {
    #[error("no joint state received yet on the joint-states topic")]
    NoJointState,
    #[error("the last joint state is {age:.2} s old (timeout {timeout:.2} s)")]
    StaleJointState { age: f64, timeout: f64 },
    #[error("target ({x}, {y}, {z}) is not finite")]
    NonFinite { x: f64, y: f64, z: f64 },
    #[error(
        "target ({x:.4}, {y:.4}, {z:.4}) is unreachable: {distance_m:.3} m from the base, beyond the arm's reach of {reach_m:.3} m"
    )]
    OutOfReach {
        x: f64,
        y: f64,
        z: f64,
        distance_m: f64,
        reach_m: f64,
    },
    #[error(
        "target ({x:.4}, {y:.4}, {z:.4}) is unreachable: the best answer misses it by {residual:.3e} m (allowed {allowed:.1e} m)"
    )]
    Unreachable {
        x: f64,
        y: f64,
        z: f64,
        residual: f64,
        allowed: f64,
    },
    #[error(
        "target orientation ({qx}, {qy}, {qz}, {qw}) is not a rotation: the quaternion {reason}"
    )]
    BadOrientation {
        qx: f64,
        qy: f64,
        qz: f64,
        qw: f64,
        reason: String,
    },
    #[error(
        "pose target at ({x:.4}, {y:.4}, {z:.4}) is unreachable: the best answer misses it by {residual_m:.3e} m and {residual_rad:.3e} rad (allowed {allowed_m:.1e} m and {allowed_rad:.1e} rad)"
    )]
    PoseUnreachable {
        x: f64,
        y: f64,
        z: f64,
        residual_m: f64,
        residual_rad: f64,
        allowed_m: f64,
        allowed_rad: f64,
    },
    #[error("target frame `{got}` is not the robot's base frame `{want}`")]
    WrongFrame { got: String, want: String },
    #[error("the solver failed: {0}")]
    Solver(String),
    #[error("the planned trajectory failed the safety check: {0}")]
    Unsafe(#[from] TrajectoryError),
}

/// A joint state nik cannot use.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum JointStateError {
    #[error("joint state lacks joint `{0}` of the robot")]
    MissingJoint(String),
    #[error("joint state has {names} names but {positions} positions")]
    Mismatch { names: usize, positions: usize },
    #[error("joint state position of `{joint}` is not finite ({value})")]
    NonFinite { joint: String, value: f64 },
}

/// Setting up or running the node.
#[derive(Debug, Error)]
pub enum Ros2Error {
    #[error("ROS_DOMAIN_ID=`{0}` is not a domain id (an integer 0-232)")]
    BadDomainId(String),
    #[error("bad ROS name `{name}`: {reason}")]
    BadName { name: String, reason: String },
    #[error("DDS: {0}")]
    Dds(String),
    #[error("the model is for robot `{model}` but the node drives `{robot}`")]
    RobotMismatch { model: String, robot: String },
    #[error("{0}")]
    Trajectory(#[from] TrajectoryError),
    #[error("{0}")]
    Rejected(#[from] Rejection),
    #[error("{0}")]
    Path(String),
    #[error("cannot set up the solver: {0}")]
    Solver(#[from] nik_kinematics::IkError),
    #[error("{0}")]
    Timeout(String),
    #[error("action goal was rejected by the controller")]
    GoalRejected,
    /// Nothing published the robot description in time.
    #[error(
        "no robot description on {topic} within {waited:.1} s (std_msgs/String, reliable, transient local: is robot_state_publisher, or another publisher of the arm's URDF, running on this domain?)"
    )]
    NoRobotDescription { topic: String, waited: f64 },
    /// No reader of a target topic matched in time, so a target sent
    /// would be lost.
    #[error(
        "nobody subscribes to {topic} within {waited:.1} s (no IK node, or other reader of targets, on this domain)"
    )]
    NoSubscriber { topic: String, waited: f64 },
    /// The URDF problem is the source (printed after the topic).
    #[error("the robot description on {topic} is not a usable URDF")]
    BadRobotDescription {
        topic: String,
        #[source]
        source: nik_kinematics::UrdfError,
    },
}
