//! nik-ros2: a ROS 2 node for nik in pure Rust, on ros2-client over
//! RustDDS, so it builds and runs without a ROS installation.
//!
//! - `nik ros2 ik`: targets (geometry_msgs/PointStamped, or PoseStamped
//!   for full poses) in, joint trajectories out, solved from the latest
//!   joint state; the robot given, or built from `/robot_description`;
//! - `nik ros2 draw`: a whole path as one trajectory;
//! - `nik ros2 mock-arm`: a stand-in for ros2_control's mock hardware,
//!   joint_trajectory_controller and joint_state_broadcaster (and, for a
//!   URDF arm, robot_state_publisher's `/robot_description`);
//! - FollowJointTrajectory (control_msgs) on both sides.
//!
//! The decisions live in [`tracker`] (joint states matched by name, their
//! age), [`planner`] (target checks, the answer judged by FK against the
//! node's acceptance) and [`trajectory`] (velocity caps, the safety gate),
//! free of DDS; the rest is wiring. The node is given its solvers, one for
//! position targets and one for full poses: nik's CLI builds them from
//! nik-infer's registry (with a position network its `cascade`: the
//! network, stepped to far targets, damped least squares with restarts;
//! with a pose network the learned pose cascade: the network, its
//! cold-start table, restarts; otherwise `global`), so the node runs what
//! `nik ik` and `nik eval` run under the same names. This crate depends on
//! nik-kinematics only (any [`nik_kinematics::Solver`] plugs in): it must
//! not depend on the learning stack (nik-infer, nik-train) or on any ROS
//! install.

pub mod action;
pub mod description;
pub mod draw;
pub mod error;
pub mod ik_node;
pub mod mock_arm;
pub mod msg;
pub mod node;
pub mod planner;
pub mod send;
pub mod tracker;
pub mod trajectory;

pub use crate::planner::{MAX_ORIENTATION_ERROR_RAD, PathPlan, Planner, PlannerConfig, SolvedBy};
pub use crate::tracker::JointStateTracker;
pub use description::{
    ROBOT_DESCRIPTION_TOPIC, describe_robot, receive_robot_description, robot_from_description,
};
pub use draw::{DrawConfig, DrawOutcome, JointRecording, run_draw, thin_path};
pub use error::{JointStateError, Rejection, Ros2Error, TrajectoryError};
pub use ik_node::{IkNodeConfig, IkStats, Via, run_ik, run_ik_on};
pub use mock_arm::{MockArmConfig, MockStats, run_mock_arm};
pub use node::{NetworkOptions, RosNode, domain_id_from_env, parse_domain_id, stop_flag};
pub use ros2_client::ServiceMapping;
pub use send::{send_pose_target, send_target};
pub use trajectory::MotionLimits;
