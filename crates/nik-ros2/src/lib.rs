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
//! The decisions (joint-state matching by name, target checks, the IK —
//! the [`nik_kinematics::Cascade`] for position targets with a model,
//! [`nik_kinematics::PoseDls`] then [`nik_kinematics::Global`] for poses
//! and without a model —, velocity caps, the safety gate) live in
//! [`planner`] and [`trajectory`], free of DDS;
//! the rest is wiring. This crate depends on nik-kinematics only
//! (any [`nik_kinematics::Solver`], the network included, plugs in): it
//! must not depend on the learning stack (burn) or on any ROS install.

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
pub mod trajectory;

pub use crate::planner::{
    JointStateTracker, MAX_ORIENTATION_ERROR_RAD, PathPlan, Planner, PlannerConfig, SolvedBy,
};
pub use description::{
    ROBOT_DESCRIPTION_TOPIC, describe_robot, receive_robot_description, robot_from_description,
};
pub use draw::{DrawConfig, DrawOutcome, run_draw, thin_path};
pub use error::{JointStateError, Rejection, Ros2Error, TrajectoryError};
pub use ik_node::{IkNodeConfig, IkStats, Via, run_ik, run_ik_on};
pub use mock_arm::{MockArmConfig, MockStats, run_mock_arm};
pub use node::{NetworkOptions, RosNode, domain_id_from_env, parse_domain_id, stop_flag};
pub use ros2_client::ServiceMapping;
pub use send::{send_pose_target, send_target};
pub use trajectory::MotionLimits;
