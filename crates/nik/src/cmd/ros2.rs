//! `nik ros2 …`: the ROS 2 node (see the nik-ros2 crate).

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use nik_infer::{Model, SolverKind, SolverOptions, SolverSettings, Target};
use nik_kinematics::Robot;
use nik_ros2::{
    DrawConfig, IkNodeConfig, MockArmConfig, MotionLimits, NetworkOptions, Planner, PlannerConfig,
    Via,
};

use crate::args::{ChainEnds, RobotArg};
use crate::joints::joints_from_user;
use crate::solvers::load_model;

#[derive(Debug, Subcommand)]
pub enum Ros2Command {
    /// IK node: targets on `~/target` (points) and `~/target_pose` (poses)
    /// -> trajectories to the controller.
    Ik(IkArgs),
    /// Draw a path (the light-painting demo) as one trajectory.
    Draw(DrawArgs),
    /// A mock arm: joint_trajectory_controller + joint_state_broadcaster.
    MockArm(MockArmArgs),
    /// Publish one target: a point (geometry_msgs/PointStamped), or with
    /// --orientation a pose (geometry_msgs/PoseStamped).
    Target(TargetArgs),
}

/// How the node joins the network (shared by all ros2 commands).
#[derive(Debug, Args)]
pub struct NetArgs {
    /// DDS domain (default: ROS_DOMAIN_ID, or 0 when unset).
    #[arg(long, value_name = "ID")]
    domain_id: Option<String>,
    /// Only use 127.0.0.1 (discovery and data stay on this machine). The
    /// default is standard DDS discovery on every interface.
    #[arg(long)]
    loopback_only: bool,
}

impl NetArgs {
    fn options(&self) -> Result<NetworkOptions> {
        Ok(NetworkOptions {
            domain_id: match &self.domain_id {
                Some(d) => Some(nik_ros2::parse_domain_id(d).map_err(|_| {
                    anyhow::anyhow!("--domain-id `{d}` is not a domain id (an integer 0-232)")
                })?),
                None => None,
            },
            loopback_only: self.loopback_only,
        })
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ViaChoice {
    /// trajectory_msgs/JointTrajectory on /<controller>/joint_trajectory.
    Topic,
    /// control_msgs/action/FollowJointTrajectory (result code reported).
    Action,
}

impl From<ViaChoice> for Via {
    fn from(v: ViaChoice) -> Via {
        match v {
            ViaChoice::Topic => Via::Topic,
            ViaChoice::Action => Via::Action,
        }
    }
}

/// Solving and motion settings shared by `ik` and `draw`.
#[derive(Debug, Args)]
pub struct MotionArgs {
    /// The network model (.nikm) that solves position targets. Without
    /// one every target is solved by the exact solvers (damped least
    /// squares from the current joints, then global restarts).
    #[arg(long, value_name = "FILE")]
    model: Option<String>,
    /// Refinement steps after the network (0: network only; default 2, as
    /// for `nik ik --solver cascade`).
    #[arg(long, value_name = "N", requires = "model")]
    refine: Option<usize>,
    /// The solvers' position tolerance, m, as `nik ik --tolerance`
    /// (default: the registry's for the solver, `nik robot show`). What
    /// the node sends is judged by --max-error.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// The solvers' orientation tolerance for pose targets, rad, as `nik
    /// ik --orientation-tolerance`.
    #[arg(long, value_name = "RAD", allow_negative_numbers = true)]
    orientation_tolerance: Option<f64>,
    /// Largest joint speed, rad/s: longer moves are slowed, never cut.
    #[arg(
        long,
        default_value_t = MotionLimits::default().max_joint_velocity,
        value_name = "RAD_S",
        allow_negative_numbers = true
    )]
    max_joint_velocity: f64,
    /// Shortest move, s.
    #[arg(
        long,
        default_value_t = MotionLimits::default().min_duration,
        value_name = "S",
        allow_negative_numbers = true
    )]
    min_duration: f64,
    /// Targets solved worse than this are unreachable and not sent, m;
    /// with a position model, also what its cascade accepts (unless
    /// --tolerance says otherwise).
    #[arg(
        long,
        default_value_t = PlannerConfig::default().max_error,
        value_name = "M",
        allow_negative_numbers = true
    )]
    max_error: f64,
    /// A pose target whose answer turns the tool farther than this from
    /// the target orientation is unreachable and not sent, rad.
    #[arg(
        long,
        default_value_t = nik_ros2::MAX_ORIENTATION_ERROR_RAD,
        value_name = "RAD",
        allow_negative_numbers = true
    )]
    max_orientation_error: f64,
    /// Use a model trained for an arm of other geometry (refused
    /// otherwise); answers and residuals are for ROBOT.
    #[arg(long, requires = "model")]
    allow_other_robot: bool,
    /// Only accept targets whose header.frame_id is this frame.
    #[arg(long, value_name = "FRAME")]
    frame: Option<String>,
    /// Plan from the home pose until a joint state arrives.
    #[arg(long)]
    assume_home: bool,
    /// Send through the topic or the FollowJointTrajectory action.
    #[arg(long, value_enum, default_value = "topic")]
    via: ViaChoice,
    #[command(flatten)]
    controller: ControllerArgs,
}

/// The controller and its topics (shared by `ik`, `draw` and `mock-arm`).
#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// Joint-states topic (sensor_msgs/JointState).
    #[arg(long, default_value = "/joint_states", value_name = "TOPIC")]
    joint_states_topic: String,
    /// The controller's name: trajectories go to /<controller>/joint_trajectory
    /// or /<controller>/follow_joint_trajectory.
    #[arg(
        long,
        default_value = "joint_trajectory_controller",
        value_name = "NAME"
    )]
    controller: String,
    /// Action service mapping: enhanced (Fast DDS, the default RMW) or
    /// cyclone (rmw_cyclonedds).
    #[arg(long, default_value = "enhanced", value_name = "MAPPING")]
    service_mapping: String,
}

impl ControllerArgs {
    fn mapping(&self) -> Result<nik_ros2::ServiceMapping> {
        nik_ros2::action::parse_service_mapping(&self.service_mapping)
            .map_err(|e| anyhow::anyhow!("--service-mapping: {e}"))
    }
}

impl MotionArgs {
    fn config(&self) -> PlannerConfig {
        PlannerConfig {
            limits: MotionLimits {
                max_joint_velocity: self.max_joint_velocity,
                min_duration: self.min_duration,
            },
            max_error: self.max_error,
            max_orientation_error: self.max_orientation_error,
            frame: self.frame.clone(),
        }
    }

    /// The settings and the model file, checked before the node joins DDS
    /// (where the robot is not known yet, the model is bound to it later).
    fn preflight(&self) -> Result<()> {
        self.config().validate().context("bad motion settings")?;
        self.settings(None)?;
        if let Some(path) = &self.model {
            load_model(path, None, self.allow_other_robot)?;
        }
        Ok(())
    }

    /// The registry's options from the node's flags.
    fn options(&self) -> SolverOptions {
        SolverOptions {
            tolerance_m: self.tolerance,
            tolerance_rad: self.orientation_tolerance,
            refine: self.refine,
            ..SolverOptions::default()
        }
    }

    /// The settings of the solvers the node runs, for position targets and
    /// for full poses: a model's `cascade` for the kind of target its
    /// network was trained on, `global` otherwise.
    pub(crate) fn settings(&self, model: Option<&Model>) -> Result<[SolverSettings; 2]> {
        let kind = |target: Target| match model {
            Some(m) if m.target() == target => SolverKind::Cascade,
            _ => SolverKind::Global,
        };
        let settings = |target| {
            let kind = kind(target);
            let mut options = self.options();
            // The position cascade accepts what the node would send (as
            // `nik ik --solver cascade --tolerance M`; equal at the
            // defaults, 1 mm both).
            if kind == SolverKind::Cascade && target == Target::Position {
                options.tolerance_m = options.tolerance_m.or(Some(self.max_error));
            }
            crate::solvers::settings(kind, target, &options)
        };
        Ok([settings(Target::Position)?, settings(Target::Pose)?])
    }

    fn planner(&self, robot: &Robot) -> Result<Planner> {
        let model = self
            .model
            .as_deref()
            .map(|path| load_model(path, Some((robot, None)), self.allow_other_robot))
            .transpose()?;
        let [position, pose] = self.settings(model.as_ref())?;
        let build = |settings: &SolverSettings| {
            crate::solvers::build(robot, model.as_ref(), settings)
                .with_context(|| format!("the node's solver for {} targets", settings.target))
        };
        Planner::new(robot, build(&position)?, build(&pose)?, self.config())
            .context("bad motion settings")
    }
}

/// Where the IK node's robot comes from: exactly one of ROBOT and
/// --robot-description (the `robot_source` group of [`IkArgs`]).
#[derive(Debug, Args)]
pub struct IkRobotArgs {
    /// Preset name, TOML robot file or URDF file (`.urdf`).
    #[arg(group = "robot_source")]
    robot: Option<String>,
    /// Build the robot from the URDF on the robot-description topic
    /// (std_msgs/String, reliable, transient local: what
    /// robot_state_publisher publishes) instead of ROBOT.
    #[arg(long, group = "robot_source")]
    robot_description: bool,
    /// The robot-description topic.
    #[arg(
        long,
        default_value = nik_ros2::ROBOT_DESCRIPTION_TOPIC,
        value_name = "TOPIC",
        conflicts_with = "robot"
    )]
    robot_description_topic: String,
    /// How long to wait for the robot description, s (DDS discovery
    /// repeats every 10 s, so a missed first announcement costs a whole
    /// period).
    #[arg(
        long,
        default_value_t = 30.0,
        value_name = "S",
        allow_negative_numbers = true,
        conflicts_with = "robot"
    )]
    robot_description_wait: f64,
    #[command(flatten)]
    ends: ChainEnds,
}

#[derive(Debug, Args)]
#[command(group(
    clap::ArgGroup::new("robot_source")
        .required(true)
        .multiple(false)
))]
pub struct IkArgs {
    #[command(flatten)]
    robot: IkRobotArgs,
    #[command(flatten)]
    pub(crate) motion: MotionArgs,
    /// The node's name.
    #[arg(long, default_value = "nik_ik", value_name = "NAME")]
    node_name: String,
    /// Target topic (geometry_msgs/PointStamped, reliable); `~` is the node.
    #[arg(long, default_value = "~/target", value_name = "TOPIC")]
    target_topic: String,
    /// Pose target topic (geometry_msgs/PoseStamped, reliable): the tool's
    /// position and orientation; `~` is the node.
    #[arg(long, default_value = "~/target_pose", value_name = "TOPIC")]
    target_pose_topic: String,
    /// Joint states older than this stop output, s.
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "S",
        allow_negative_numbers = true
    )]
    stale_timeout: f64,
    /// Exit after publishing this many trajectories.
    #[arg(long, value_name = "N")]
    max_trajectories: Option<u64>,
    #[command(flatten)]
    net: NetArgs,
}

#[derive(Debug, Args)]
pub struct DrawArgs {
    #[command(flatten)]
    robot: RobotArg,
    #[command(flatten)]
    motion: MotionArgs,
    /// circle, ellipse, star (SPEC 4 for the presets) or a CSV path file.
    #[arg(long, default_value = "star", value_name = "PATH")]
    path: String,
    /// Time to draw the path (after the approach), s.
    #[arg(
        long,
        default_value_t = 10.0,
        value_name = "S",
        allow_negative_numbers = true
    )]
    duration: f64,
    /// Use every k-th path point (the SPEC paths have 400).
    #[arg(long, default_value_t = 1, value_name = "K")]
    every: usize,
    /// The node's name.
    #[arg(long, default_value = "nik_draw", value_name = "NAME")]
    node_name: String,
    /// Record the joint states the arm reports while drawing into this
    /// CSV file (t_s, then one column per joint; `nik view ROBOT
    /// --recording FILE` plays it). Written also when the move does not
    /// complete.
    #[arg(long, value_name = "FILE.csv")]
    record: Option<std::path::PathBuf>,
    /// How long to wait for the joint state and the controller, s (DDS
    /// discovery repeats every 10 s, so a missed first announcement costs
    /// a whole period).
    #[arg(
        long,
        default_value_t = 30.0,
        value_name = "S",
        allow_negative_numbers = true
    )]
    wait: f64,
    #[command(flatten)]
    net: NetArgs,
}

#[derive(Debug, Args)]
pub struct MockArmArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Joint-state rate, Hz.
    #[arg(
        long,
        default_value_t = 100.0,
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    rate: f64,
    /// Starting joints, comma-separated (default: the robot's home).
    #[arg(long, allow_hyphen_values = true, value_name = "Q1,Q2,…")]
    initial: Option<String>,
    /// Joint values are in degrees.
    #[arg(long)]
    deg: bool,
    #[command(flatten)]
    controller: ControllerArgs,
    /// The node's name.
    #[arg(long, default_value = "mock_arm", value_name = "NAME")]
    node_name: String,
    /// Where a URDF robot's description (the file's text) is published,
    /// reliable and transient local as robot_state_publisher does; a DH
    /// robot publishes none.
    #[arg(
        long,
        default_value = nik_ros2::ROBOT_DESCRIPTION_TOPIC,
        value_name = "TOPIC"
    )]
    robot_description_topic: String,
    #[command(flatten)]
    net: NetArgs,
}

#[derive(Debug, Args)]
pub struct TargetArgs {
    /// Target x, y, z in metres.
    #[arg(num_args = 3, allow_negative_numbers = true, value_names = ["X", "Y", "Z"])]
    point: Vec<f64>,
    /// The tool's orientation as a quaternion: publishes a pose
    /// (geometry_msgs/PoseStamped) instead of a point.
    #[arg(long, allow_hyphen_values = true, value_name = "QX,QY,QZ,QW")]
    orientation: Option<String>,
    /// Topic (`~` is the default IK node, /nik_ik; default `~/target`, or
    /// `~/target_pose` with --orientation).
    #[arg(long, value_name = "TOPIC")]
    topic: Option<String>,
    /// header.frame_id.
    #[arg(long, default_value = "world", value_name = "FRAME")]
    frame: String,
    /// How long to wait for a subscriber, s (DDS discovery repeats every
    /// 10 s, so a missed first announcement costs a whole period).
    #[arg(
        long,
        default_value_t = 30.0,
        value_name = "S",
        allow_negative_numbers = true
    )]
    wait: f64,
    #[command(flatten)]
    net: NetArgs,
}

pub fn run(command: Ros2Command) -> Result<()> {
    let stop = nik_ros2::stop_flag();
    match command {
        Ros2Command::Ik(a) => run_ik(a, &stop),
        Ros2Command::Draw(a) => {
            let robot = a.robot.load()?;
            let planner = a.motion.planner(&robot)?;
            if !(a.wait.is_finite() && a.wait > 0.0 && a.wait <= 86_400.0) {
                bail!("--wait must be a positive number of seconds (at most 86400)");
            }
            if a.every == 0 {
                bail!("--every must be at least 1");
            }
            if !(a.duration.is_finite() && a.duration > 0.0) {
                bail!(
                    "--duration must be a positive number of seconds, got {}",
                    a.duration
                );
            }
            let mut paths = nik_eval::paths_named(&robot, &a.path)?;
            if paths.len() != 1 {
                bail!("--path must name one path (circle, ellipse, star or a CSV file)");
            }
            let path = paths.remove(0);
            let points = nik_ros2::thin_path(&path.points, a.every);
            let inputs = [a.robot.file(), Some(std::path::Path::new(&a.path))];
            let record_out = match &a.record {
                Some(file) => {
                    let set = crate::files::outputs(inputs.into_iter().flatten())?;
                    set.check(file)?;
                    Some((set, file.clone()))
                }
                None => None,
            };
            let config = DrawConfig {
                node_name: a.node_name,
                joint_states_topic: a.motion.controller.joint_states_topic.clone(),
                controller: a.motion.controller.controller.clone(),
                via: a.motion.via.into(),
                assume_home: a.motion.assume_home,
                network: a.net.options()?,
                service_mapping: a.motion.controller.mapping()?,
                discovery_timeout: a.wait,
                record: a.record.is_some(),
            };
            let outcome = nik_ros2::run_draw(planner, &points, a.duration, &config, &stop)
                .map_err(|e| match e {
                    nik_ros2::Ros2Error::Timeout(m) => {
                        anyhow::anyhow!("{m}; pass --assume-home to start from home")
                    }
                    e => e.into(),
                })
                .with_context(|| format!("drawing `{}`", path.name))?;
            if let (Some((mut set, file)), Some(rec)) = (record_out, &outcome.recording) {
                let recording = nik_view::Recording {
                    times_s: rec.times_s.clone(),
                    joints: rec.joints.clone(),
                };
                set.stage(&file, recording.to_csv(robot.joint_names()).as_bytes())?;
                set.commit()?;
                tracing::info!(
                    "recorded {} joint states ({:.2} s) into {}",
                    rec.times_s.len(),
                    rec.times_s.last().copied().unwrap_or(0.0),
                    file.display()
                );
            }
            if let Some(code) = outcome.result_code {
                println!("result: {} ({code})", nik_ros2::msg::error_code::name(code));
            }
            if let Some(e) = outcome.final_error_m {
                println!("final tool error: {:.3} mm", e * 1e3);
            }
            if !outcome.succeeded {
                bail!("the drawing of `{}` did not complete", path.name);
            }
            Ok(())
        }
        Ros2Command::MockArm(a) => {
            let robot = a.robot.load()?;
            let initial = match &a.initial {
                Some(text) => {
                    let values: Vec<f64> = text
                        .split(',')
                        .map(|s| {
                            s.trim()
                                .parse::<f64>()
                                .with_context(|| format!("--initial: `{s}` is not a number"))
                        })
                        .collect::<Result<_>>()?;
                    Some(joints_from_user(&robot, &values, a.deg, "--initial")?)
                }
                None => None,
            };
            // A URDF arm's description goes out as robot_state_publisher
            // would send it (the file's text); a DH robot has none.
            let robot_description = if crate::args::is_urdf(&a.robot.robot) {
                Some(
                    std::fs::read_to_string(&a.robot.robot)
                        .with_context(|| format!("cannot read {}", a.robot.robot))?,
                )
            } else {
                None
            };
            let config = MockArmConfig {
                robot_description,
                robot_description_topic: a.robot_description_topic.clone(),
                node_name: a.node_name,
                controller: a.controller.controller.clone(),
                joint_states_topic: a.controller.joint_states_topic.clone(),
                rate_hz: a.rate,
                initial,
                network: a.net.options()?,
                service_mapping: a.controller.mapping()?,
            };
            config.validate(&robot).context("--rate / --initial")?;
            if config.robot_description.is_none() {
                tracing::info!(
                    "`{}` is a DH robot: nothing is published on {} (give a .urdf file for that)",
                    robot.name(),
                    config.robot_description_topic
                );
            }
            let stats = nik_ros2::run_mock_arm(&robot, &config, &stop)?;
            eprintln!(
                "nik ros2 mock-arm: {} trajectories, {} goals, {} refused, {} joint states published",
                stats.trajectories, stats.goals, stats.rejected, stats.joint_states
            );
            Ok(())
        }
        Ros2Command::Target(a) => {
            let p = [a.point[0], a.point[1], a.point[2]];
            if p.iter().any(|v| !v.is_finite()) {
                // Publishing a non-finite target is allowed (the node must
                // refuse it), but say so.
                tracing::warn!("sending a non-finite target {p:?}");
            }
            if !(a.wait.is_finite() && a.wait > 0.0 && a.wait <= 86_400.0) {
                bail!("--wait must be a positive number of seconds (at most 86400)");
            }
            let net = a.net.options()?;
            match &a.orientation {
                None => {
                    let topic = a.topic.as_deref().unwrap_or("~/target");
                    nik_ros2::send_target(p, &a.frame, topic, &net, a.wait).map_err(with_hint)?;
                }
                Some(text) => {
                    let q = parse_quaternion(text)?;
                    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if !(n.is_finite() && n >= 1e-9) {
                        // Allowed as above: the node must refuse it.
                        tracing::warn!("sending an orientation that is not a rotation {q:?}");
                    }
                    let topic = a.topic.as_deref().unwrap_or("~/target_pose");
                    nik_ros2::send_pose_target(p, q, &a.frame, topic, &net, a.wait)
                        .map_err(with_hint)?;
                }
            }
            Ok(())
        }
    }
}

/// `nik ros2 ik`: every setting checked before the node joins DDS; with
/// --robot-description the robot comes from the topic, on the node itself.
fn run_ik(a: IkArgs, stop: &std::sync::atomic::AtomicBool) -> Result<()> {
    if !(a.stale_timeout.is_finite() && a.stale_timeout > 0.0) {
        bail!("--stale-timeout must be a positive number of seconds");
    }
    let r = &a.robot;
    if r.robot_description
        && !(r.robot_description_wait.is_finite()
            && r.robot_description_wait > 0.0
            && r.robot_description_wait <= 86_400.0)
    {
        bail!("--robot-description-wait must be a positive number of seconds (at most 86400)");
    }
    let config = IkNodeConfig {
        node_name: a.node_name.clone(),
        target_topic: a.target_topic.clone(),
        pose_target_topic: a.target_pose_topic.clone(),
        joint_states_topic: a.motion.controller.joint_states_topic.clone(),
        controller: a.motion.controller.controller.clone(),
        via: a.motion.via.into(),
        stale_timeout: a.stale_timeout,
        assume_home: a.motion.assume_home,
        network: a.net.options()?,
        service_mapping: a.motion.controller.mapping()?,
        max_trajectories: a.max_trajectories,
    };
    let stats = match &r.robot {
        Some(name) => {
            let robot = crate::args::load_robot(name, &r.ends)?;
            let planner = a.motion.planner(&robot)?;
            nik_ros2::run_ik(planner, &config, stop)?
        }
        None => {
            a.motion.preflight()?;
            let mut ros = nik_ros2::RosNode::open(&config.node_name, &config.network)?;
            let (text, topic) = nik_ros2::receive_robot_description(
                &mut ros,
                &r.robot_description_topic,
                r.robot_description_wait,
                stop,
            )
            .map_err(with_hint)?;
            let robot = nik_ros2::robot_from_description(
                &text,
                &topic,
                r.ends.base.as_deref(),
                r.ends.tip.as_deref(),
            )?;
            tracing::info!("{} (from {topic})", nik_ros2::describe_robot(&robot));
            let planner = a
                .motion
                .planner(&robot)
                .with_context(|| format!("the robot from {topic}"))?;
            nik_ros2::run_ik_on(ros, planner, &config, stop)?
        }
    };
    let latency = stats
        .latency_us
        .map(|(m, p, x)| format!(", receive-to-send µs median {m:.0} p99 {p:.0} max {x:.0}"))
        .unwrap_or_default();
    eprintln!(
        "nik ros2 ik: {} targets, {} superseded, {} rejected, {} trajectories sent ({} by the network in steps, {} by the exact fallback); {} pose targets, {} answers by global restarts{latency}",
        stats.targets,
        stats.superseded,
        stats.rejected,
        stats.published,
        stats.stepped,
        stats.fallbacks,
        stats.pose_targets,
        stats.global
    );
    Ok(())
}

/// The library says what is missing; the command that provides it is the
/// CLI's to name.
fn with_hint(e: nik_ros2::Ros2Error) -> anyhow::Error {
    match e {
        e @ nik_ros2::Ros2Error::NoSubscriber { .. } => {
            anyhow::anyhow!("{e}; is `nik ros2 ik` running?")
        }
        e @ nik_ros2::Ros2Error::NoRobotDescription { .. } => {
            anyhow::anyhow!("{e}; `nik ros2 mock-arm ARM.urdf` publishes one for a URDF arm")
        }
        e => e.into(),
    }
}

/// `--orientation QX,QY,QZ,QW`: four numbers (not checked for being a
/// rotation: that is the node's job).
fn parse_quaternion(text: &str) -> Result<[f64; 4]> {
    let values: Vec<f64> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .with_context(|| format!("--orientation: `{}` is not a number", s.trim()))
        })
        .collect::<Result<_>>()?;
    match values[..] {
        [x, y, z, w] => Ok([x, y, z, w]),
        _ => bail!(
            "--orientation takes 4 numbers QX,QY,QZ,QW, got {} in `{text}`",
            values.len()
        ),
    }
}
