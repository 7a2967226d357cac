//! ROS 2 message types, as serde structs whose fields are in the `.msg`
//! order (CDR serialises fields in declaration order, so the order *is*
//! the wire format). Each type's DDS type name is
//! `<package>::msg::dds_::<Type>_`, which [`MessageTypeName`] builds from
//! the package and type given by [`RosType`].

use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};

/// A ROS 2 type: its package and name (`sensor_msgs`, `JointState`).
pub trait RosType: Message {
    const PACKAGE: &'static str;
    const NAME: &'static str;

    fn type_name() -> MessageTypeName {
        MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }
}

macro_rules! ros_type {
    ($t:ty, $package:literal, $name:literal) => {
        impl Message for $t {}
        impl RosType for $t {
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = $name;
        }
    };
}

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}
ros_type!(Time, "builtin_interfaces", "Time");

impl Time {
    /// The wall clock now (ROS time without a simulated clock).
    pub fn now() -> Time {
        let since = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Time {
            sec: i32::try_from(since.as_secs()).unwrap_or(i32::MAX),
            nanosec: since.subsec_nanos(),
        }
    }

    pub fn is_zero(&self) -> bool {
        self.sec == 0 && self.nanosec == 0
    }
}

/// builtin_interfaces/Duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}
ros_type!(Duration, "builtin_interfaces", "Duration");

impl Duration {
    /// From seconds, rounded to the nanosecond; negative and non-finite
    /// values give zero (time_from_start is never negative here).
    pub fn from_secs_f64(s: f64) -> Duration {
        if !(s.is_finite() && s > 0.0) {
            return Duration::default();
        }
        let total = (s * 1e9).round() as i64;
        Duration {
            sec: i32::try_from(total / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (total % 1_000_000_000) as u32,
        }
    }

    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}
ros_type!(Header, "std_msgs", "Header");

/// sensor_msgs/JointState.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}
ros_type!(JointState, "sensor_msgs", "JointState");

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}
ros_type!(Point, "geometry_msgs", "Point");

/// geometry_msgs/PointStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointStamped {
    pub header: Header,
    pub point: Point,
}
ros_type!(PointStamped, "geometry_msgs", "PointStamped");

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}
ros_type!(Vector3, "geometry_msgs", "Vector3");

/// geometry_msgs/Quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}
ros_type!(Quaternion, "geometry_msgs", "Quaternion");

/// geometry_msgs/Pose: a position and an orientation (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}
ros_type!(Pose, "geometry_msgs", "Pose");

/// geometry_msgs/PoseStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}
ros_type!(PoseStamped, "geometry_msgs", "PoseStamped");

/// std_msgs/String (what `/robot_description` carries).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}
ros_type!(StringMsg, "std_msgs", "String");

/// geometry_msgs/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}
ros_type!(Transform, "geometry_msgs", "Transform");

/// geometry_msgs/Twist.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}
ros_type!(Twist, "geometry_msgs", "Twist");

/// trajectory_msgs/JointTrajectoryPoint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
    pub effort: Vec<f64>,
    pub time_from_start: Duration,
}
ros_type!(
    JointTrajectoryPoint,
    "trajectory_msgs",
    "JointTrajectoryPoint"
);

/// trajectory_msgs/JointTrajectory. A zero `header.stamp` means "start
/// when received", which is what nik sends.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectory {
    pub header: Header,
    pub joint_names: Vec<String>,
    pub points: Vec<JointTrajectoryPoint>,
}
ros_type!(JointTrajectory, "trajectory_msgs", "JointTrajectory");

/// trajectory_msgs/MultiDOFJointTrajectoryPoint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDofJointTrajectoryPoint {
    pub transforms: Vec<Transform>,
    pub velocities: Vec<Twist>,
    pub accelerations: Vec<Twist>,
    pub time_from_start: Duration,
}
ros_type!(
    MultiDofJointTrajectoryPoint,
    "trajectory_msgs",
    "MultiDOFJointTrajectoryPoint"
);

/// trajectory_msgs/MultiDOFJointTrajectory (sent empty by nik; declared so
/// the FollowJointTrajectory goal has its full wire layout).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDofJointTrajectory {
    pub header: Header,
    pub joint_names: Vec<String>,
    pub points: Vec<MultiDofJointTrajectoryPoint>,
}
ros_type!(
    MultiDofJointTrajectory,
    "trajectory_msgs",
    "MultiDOFJointTrajectory"
);

/// control_msgs/JointTolerance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTolerance {
    pub name: String,
    pub position: f64,
    pub velocity: f64,
    pub acceleration: f64,
}
ros_type!(JointTolerance, "control_msgs", "JointTolerance");

/// control_msgs/JointComponentTolerance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointComponentTolerance {
    pub joint_name: String,
    pub component: u16,
    pub position: f64,
    pub velocity: f64,
    pub acceleration: f64,
}
ros_type!(
    JointComponentTolerance,
    "control_msgs",
    "JointComponentTolerance"
);

/// control_msgs/action/FollowJointTrajectory goal, as in control_msgs 4.x
/// (Humble) and 5.x (Jazzy), which share this layout.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryGoal {
    pub trajectory: JointTrajectory,
    pub multi_dof_trajectory: MultiDofJointTrajectory,
    pub path_tolerance: Vec<JointTolerance>,
    pub component_path_tolerance: Vec<JointComponentTolerance>,
    pub goal_tolerance: Vec<JointTolerance>,
    pub component_goal_tolerance: Vec<JointComponentTolerance>,
    pub goal_time_tolerance: Duration,
}
impl Message for FollowJointTrajectoryGoal {}

/// control_msgs/action/FollowJointTrajectory result.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryResult {
    pub error_code: i32,
    pub error_string: String,
}
impl Message for FollowJointTrajectoryResult {}

/// control_msgs/action/FollowJointTrajectory feedback.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryFeedback {
    pub header: Header,
    pub joint_names: Vec<String>,
    pub desired: JointTrajectoryPoint,
    pub actual: JointTrajectoryPoint,
    pub error: JointTrajectoryPoint,
    pub multi_dof_joint_names: Vec<String>,
    pub multi_dof_desired: MultiDofJointTrajectoryPoint,
    pub multi_dof_actual: MultiDofJointTrajectoryPoint,
    pub multi_dof_error: MultiDofJointTrajectoryPoint,
}
impl Message for FollowJointTrajectoryFeedback {}

/// FollowJointTrajectory result codes (control_msgs).
pub mod error_code {
    pub const SUCCESSFUL: i32 = 0;
    pub const INVALID_GOAL: i32 = -1;
    pub const INVALID_JOINTS: i32 = -2;
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;

    /// The constant's name for a code, for reports.
    pub fn name(code: i32) -> &'static str {
        match code {
            SUCCESSFUL => "SUCCESSFUL",
            INVALID_GOAL => "INVALID_GOAL",
            INVALID_JOINTS => "INVALID_JOINTS",
            OLD_HEADER_TIMESTAMP => "OLD_HEADER_TIMESTAMP",
            PATH_TOLERANCE_VIOLATED => "PATH_TOLERANCE_VIOLATED",
            GOAL_TOLERANCE_VIOLATED => "GOAL_TOLERANCE_VIOLATED",
            _ => "UNKNOWN",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CDR little-endian body (what follows the 4-byte encapsulation
    /// header), laid out by hand from the XCDR1 rules: primitives aligned
    /// to their size, strings as u32 length (with NUL) + bytes + NUL,
    /// sequences as u32 count + elements.
    fn cdr<T: Serialize>(value: &T) -> Vec<u8> {
        cdr_encoding::to_vec::<T, byteorder::LittleEndian>(value).expect("serialises")
    }

    #[test]
    fn dds_type_names_follow_the_ros2_convention() {
        assert_eq!(
            JointTrajectory::type_name().dds_msg_type(),
            "trajectory_msgs::msg::dds_::JointTrajectory_"
        );
        assert_eq!(
            JointState::type_name().dds_msg_type(),
            "sensor_msgs::msg::dds_::JointState_"
        );
        assert_eq!(
            PointStamped::type_name().dds_msg_type(),
            "geometry_msgs::msg::dds_::PointStamped_"
        );
        assert_eq!(
            PoseStamped::type_name().dds_msg_type(),
            "geometry_msgs::msg::dds_::PoseStamped_"
        );
        assert_eq!(
            StringMsg::type_name().dds_msg_type(),
            "std_msgs::msg::dds_::String_"
        );
    }

    #[test]
    fn pose_stamped_wire_layout_matches_hand_encoding() {
        let msg = PoseStamped {
            header: Header {
                stamp: Time { sec: 3, nanosec: 4 },
                frame_id: "base".into(),
            },
            pose: Pose {
                position: Point {
                    x: 0.5,
                    y: -0.25,
                    z: 1.0,
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.6,
                    z: 0.0,
                    w: 0.8,
                },
            },
        };
        let mut want = Vec::new();
        want.extend(3i32.to_le_bytes());
        want.extend(4u32.to_le_bytes());
        want.extend(5u32.to_le_bytes()); // "base" + NUL
        want.extend(b"base\0");
        want.extend([0u8; 7]); // offset 17: pad to 24 for the f64s
        // position x, y, z, then orientation x, y, z, w (the .msg order).
        for v in [0.5f64, -0.25, 1.0, 0.0, 0.6, 0.0, 0.8] {
            want.extend(v.to_le_bytes());
        }
        assert_eq!(cdr(&msg), want);
    }

    #[test]
    fn string_wire_layout_is_a_cdr_string() {
        let msg = StringMsg {
            data: "<robot/>".into(),
        };
        let mut want = Vec::new();
        want.extend(9u32.to_le_bytes());
        want.extend(b"<robot/>\0");
        assert_eq!(cdr(&msg), want);
    }

    #[test]
    fn point_stamped_wire_layout_matches_hand_encoding() {
        let msg = PointStamped {
            header: Header {
                stamp: Time { sec: 7, nanosec: 9 },
                frame_id: "w".into(),
            },
            point: Point {
                x: 1.0,
                y: -2.0,
                z: 0.5,
            },
        };
        let mut want = Vec::new();
        want.extend(7i32.to_le_bytes());
        want.extend(9u32.to_le_bytes());
        want.extend(2u32.to_le_bytes()); // "w" + NUL
        want.extend(b"w\0");
        want.extend([0u8; 2]); // offset 14: pad to 16 for the f64s
        for v in [1.0f64, -2.0, 0.5] {
            want.extend(v.to_le_bytes());
        }
        assert_eq!(cdr(&msg), want);
    }

    #[test]
    fn joint_trajectory_wire_layout_matches_hand_encoding() {
        let msg = JointTrajectory {
            header: Header::default(),
            joint_names: vec!["a".into()],
            points: vec![JointTrajectoryPoint {
                positions: vec![0.25],
                velocities: vec![],
                accelerations: vec![],
                effort: vec![],
                time_from_start: Duration { sec: 1, nanosec: 2 },
            }],
        };
        let mut want = Vec::new();
        want.extend(0i32.to_le_bytes()); // stamp.sec
        want.extend(0u32.to_le_bytes()); // stamp.nanosec
        want.extend(1u32.to_le_bytes()); // frame_id "" = NUL only
        want.push(0);
        want.extend([0u8; 3]); // align 4
        want.extend(1u32.to_le_bytes()); // joint_names count
        want.extend(2u32.to_le_bytes());
        want.extend(b"a\0");
        want.extend([0u8; 2]); // align 4
        want.extend(1u32.to_le_bytes()); // points count, offset 28
        want.extend(1u32.to_le_bytes()); // positions count, offset 32
        want.extend([0u8; 4]); // offset 36: pad to 40 for the f64
        want.extend(0.25f64.to_le_bytes());
        for _ in 0..3 {
            want.extend(0u32.to_le_bytes()); // empty sequences
        }
        want.extend(1i32.to_le_bytes());
        want.extend(2u32.to_le_bytes());
        assert_eq!(cdr(&msg), want);
    }

    #[test]
    fn durations_round_to_the_nanosecond() {
        let d = Duration::from_secs_f64(1.25);
        assert_eq!(
            d,
            Duration {
                sec: 1,
                nanosec: 250_000_000
            }
        );
        assert_eq!(d.as_secs_f64(), 1.25);
        assert_eq!(Duration::from_secs_f64(-1.0), Duration::default());
        assert_eq!(Duration::from_secs_f64(f64::NAN), Duration::default());
    }

    #[test]
    fn result_codes_have_their_names() {
        assert_eq!(error_code::name(0), "SUCCESSFUL");
        assert_eq!(error_code::name(-2), "INVALID_JOINTS");
        assert_eq!(error_code::name(42), "UNKNOWN");
    }
}
