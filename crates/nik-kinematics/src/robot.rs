//! [`Robot`]: one arm, a DH table or a chain, with the robot file forms
//! it reads and writes ([`RobotSpec`], [`ChainSpec`], [`RobotFile`]), its
//! constructors and checks, and the joint-space helpers solvers use.
//!
//! Just over 600 lines on purpose: the robot and its file forms are one
//! unit, each constructor beside the spec it checks.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::bounds::{MAX_LENGTH_M, check_angle, check_length, norm};
use crate::chain::{Chain, ChainJoint, JointKind, MAX_JOINTS};
use crate::error::{IkError, RobotError};
use crate::kinematics::Kinematics;
use crate::transform::{Pose, axis_angle};
use crate::urdf::UrdfError;

/// One joint as written in a robot file (SPEC 1.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Link length along the new x axis, m.
    pub a: f64,
    /// Link twist about the new x axis, rad.
    pub alpha: f64,
    /// Link offset along the previous z axis, m.
    pub d: f64,
    /// Added to the (signed) joint variable, rad.
    pub offset: f64,
    /// `-1` for a reversed joint; `1` when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sign: Option<i64>,
    /// Lower joint limit, rad.
    pub min: f64,
    /// Upper joint limit, rad.
    pub max: f64,
}

/// A robot file as written (SPEC 1.4): the serialisable form of a [`Robot`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_names: Option<Vec<String>>,
    /// Home pose, rad.
    pub home: Vec<f64>,
    /// Rows of the rotation from DH frame 0 to the world; identity when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_rotation: Option<[[f64; 3]; 3]>,
    /// Tool point in the last DH frame, m; the last frame's origin when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool: Option<Vec3>,
    pub joint: Vec<JointSpec>,
}

/// One validated revolute joint: `theta = sign * q + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    pub a: f64,
    pub alpha: f64,
    pub d: f64,
    pub offset: f64,
    /// `1.0` or `-1.0`.
    pub sign: f64,
    pub min: f64,
    pub max: f64,
}

/// A validated serial arm: a DH table (TOML robot files and the presets)
/// or a general [`Chain`] (URDF files), behind one interface.
///
/// Built only through [`Robot::from_spec`], [`Robot::from_chain`] (or a
/// preset or file), so every robot in nik has finite parameters,
/// `min <= max`, orthonormal rotations and a home pose inside the limits.
/// A DH robot runs FK on its DH table (the numbers every dataset and
/// model was made with); a chain robot on [`Chain`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RobotFile", into = "RobotFile")]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) joint_names: Vec<String>,
    pub(crate) home: Vec<f64>,
    pub(crate) form: Form,
}

/// How a [`Robot`] is described.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Form {
    Dh(DhTable),
    Chain(Chain),
}

/// The DH description of a [`Robot`]: revolute joints in standard DH form
/// behind a fixed base rotation, and a tool point in the last frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DhTable {
    pub(crate) joints: Vec<Joint>,
    pub(crate) base_rotation: [[f64; 3]; 3],
    pub(crate) tool: Vec3,
    /// `(cos alpha, sin alpha)` per joint, cached for the FK hot loop.
    pub(crate) alpha_cs: Vec<(f64, f64)>,
}

impl DhTable {
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Rows of the rotation from DH frame 0 to the world.
    pub fn base_rotation(&self) -> &[[f64; 3]; 3] {
        &self.base_rotation
    }
    /// Tool point in the last DH frame, m.
    pub fn tool(&self) -> Vec3 {
        self.tool
    }
}

/// How a robot is written inside other files (a model's metadata): the
/// DH robot file's fields, or a chain with its transforms as rotation
/// matrices (exact, unlike URDF's rpy).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged, try_from = "RobotFileFields")]
pub enum RobotFile {
    Dh(RobotSpec),
    Chain(ChainSpec),
}

/// Every field of either form, read first so that a bad field is named by
/// serde (an untagged enum would only say that no form matched); the
/// `chain` field tells the forms apart.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFileFields {
    name: String,
    home: Vec<f64>,
    #[serde(default)]
    joint_names: Option<Vec<String>>,
    #[serde(default)]
    base_rotation: Option<[[f64; 3]; 3]>,
    #[serde(default)]
    tool: Option<Vec3>,
    #[serde(default)]
    joint: Option<Vec<JointSpec>>,
    #[serde(default)]
    base_link: Option<String>,
    #[serde(default)]
    tip_link: Option<String>,
    #[serde(default)]
    chain: Option<Vec<ChainJointSpec>>,
    #[serde(default)]
    tip_rotation: Option<[[f64; 3]; 3]>,
    #[serde(default)]
    tip_translation: Option<Vec3>,
}

impl TryFrom<RobotFileFields> for RobotFile {
    type Error = String;
    fn try_from(f: RobotFileFields) -> Result<RobotFile, String> {
        let Some(chain) = f.chain else {
            let dh_only = [
                ("base_link", f.base_link.is_some()),
                ("tip_link", f.tip_link.is_some()),
                ("tip_rotation", f.tip_rotation.is_some()),
                ("tip_translation", f.tip_translation.is_some()),
            ];
            if let Some((field, _)) = dh_only.iter().find(|(_, present)| *present) {
                return Err(format!(
                    "field `{field}` belongs to a chain robot, which has a `chain` field"
                ));
            }
            return Ok(RobotFile::Dh(RobotSpec {
                name: f.name,
                joint_names: f.joint_names,
                home: f.home,
                base_rotation: f.base_rotation,
                tool: f.tool,
                joint: f
                    .joint
                    .ok_or("missing field `joint` (or `chain` for a chain robot)")?,
            }));
        };
        let chain_only = [
            ("joint", f.joint.is_some()),
            ("joint_names", f.joint_names.is_some()),
            ("base_rotation", f.base_rotation.is_some()),
            ("tool", f.tool.is_some()),
        ];
        if let Some((field, _)) = chain_only.iter().find(|(_, present)| *present) {
            return Err(format!(
                "field `{field}` belongs to a DH robot, not to a chain robot"
            ));
        }
        let missing = |field: &str| format!("missing field `{field}` of a chain robot");
        Ok(RobotFile::Chain(ChainSpec {
            name: f.name,
            home: f.home,
            base_link: f.base_link.ok_or_else(|| missing("base_link"))?,
            tip_link: f.tip_link.ok_or_else(|| missing("tip_link"))?,
            chain,
            tip_rotation: f.tip_rotation.ok_or_else(|| missing("tip_rotation"))?,
            tip_translation: f
                .tip_translation
                .ok_or_else(|| missing("tip_translation"))?,
        }))
    }
}

/// A chain robot as written inside other files (see [`RobotFile`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainSpec {
    pub name: String,
    pub home: Vec<f64>,
    pub base_link: String,
    pub tip_link: String,
    pub chain: Vec<ChainJointSpec>,
    /// Rows of the tip's fixed rotation in the last joint's frame.
    pub tip_rotation: [[f64; 3]; 3],
    pub tip_translation: Vec3,
}

/// One joint of a [`ChainSpec`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainJointSpec {
    pub name: String,
    /// `revolute`, `continuous` or `prismatic`.
    pub kind: String,
    pub origin_rotation: [[f64; 3]; 3],
    pub origin_translation: Vec3,
    pub axis: Vec3,
    pub min: f64,
    pub max: f64,
}

impl TryFrom<RobotFile> for Robot {
    type Error = RobotError;
    fn try_from(file: RobotFile) -> Result<Self, RobotError> {
        match file {
            RobotFile::Dh(spec) => Robot::from_spec(spec, "<inline>"),
            RobotFile::Chain(spec) => Robot::from_chain_spec(spec, "<inline>"),
        }
    }
}

impl From<Robot> for RobotFile {
    fn from(robot: Robot) -> Self {
        match &robot.form {
            Form::Dh(_) => RobotFile::Dh(robot.to_spec().expect("a DH robot")),
            Form::Chain(chain) => RobotFile::Chain(ChainSpec {
                name: robot.name.clone(),
                home: robot.home.clone(),
                base_link: chain.base_link().to_string(),
                tip_link: chain.tip_link().to_string(),
                chain: chain
                    .joints()
                    .iter()
                    .map(|j| ChainJointSpec {
                        name: j.name.clone(),
                        kind: j.kind.as_str().to_string(),
                        origin_rotation: j.origin.rotation,
                        origin_translation: j.origin.translation,
                        axis: j.axis,
                        min: j.min,
                        max: j.max,
                    })
                    .collect(),
                tip_rotation: chain.tip().rotation,
                tip_translation: chain.tip().translation,
            }),
        }
    }
}

impl Robot {
    /// Validates a spec; `source` names the file in error messages.
    pub fn from_spec(spec: RobotSpec, source: &str) -> Result<Robot, RobotError> {
        let invalid = |field: String, message: String| RobotError::Invalid {
            path: source.to_string(),
            field,
            message,
        };
        if spec.name.trim().is_empty() {
            return Err(invalid("name".into(), "must not be empty".into()));
        }
        let n = spec.joint.len();
        if n == 0 {
            return Err(invalid(
                "joint".into(),
                "the robot has no joints; add at least one [[joint]] table".into(),
            ));
        }
        if n > MAX_JOINTS {
            return Err(invalid(
                "joint".into(),
                format!("{n} joints; nik supports at most {MAX_JOINTS}"),
            ));
        }
        let mut joints = Vec::with_capacity(n);
        for (i, j) in spec.joint.iter().enumerate() {
            let at = |f: &str| format!("joint[{}].{f}", i + 1);
            for (name, v) in [("a", j.a), ("d", j.d)] {
                check_length(v).map_err(|m| invalid(at(name), m))?;
            }
            for (name, v) in [
                ("alpha", j.alpha),
                ("offset", j.offset),
                ("min", j.min),
                ("max", j.max),
            ] {
                check_angle(v).map_err(|m| invalid(at(name), m))?;
            }
            if j.min > j.max {
                return Err(invalid(
                    at("min"),
                    format!("min ({}) is greater than max ({})", j.min, j.max),
                ));
            }
            let sign = match j.sign {
                None | Some(1) => 1.0,
                Some(-1) => -1.0,
                Some(other) => {
                    return Err(invalid(at("sign"), format!("{other} must be 1 or -1")));
                }
            };
            joints.push(Joint {
                a: j.a,
                alpha: j.alpha,
                d: j.d,
                offset: j.offset,
                sign,
                min: j.min,
                max: j.max,
            });
        }
        let joint_names = match spec.joint_names {
            Some(names) => {
                if names.len() != n {
                    return Err(invalid(
                        "joint_names".into(),
                        format!("{} names for {n} joints", names.len()),
                    ));
                }
                for (i, name) in names.iter().enumerate() {
                    if name.trim().is_empty() || names[..i].contains(name) {
                        return Err(invalid(
                            "joint_names".into(),
                            format!("name {:?} is empty or repeated", name),
                        ));
                    }
                }
                names
            }
            None => (1..=n).map(|i| format!("joint{i}")).collect(),
        };
        check_home(&spec.home, joints.iter().map(|j| (j.min, j.max)))
            .map_err(|(field, message)| invalid(field, message))?;
        let base_rotation =
            spec.base_rotation
                .unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        check_rotation(&base_rotation).map_err(|m| invalid("base_rotation".into(), m))?;
        let tool = spec.tool.unwrap_or([0.0; 3]);
        if tool.iter().any(|v| !v.is_finite()) {
            return Err(invalid("tool".into(), format!("{tool:?} is not finite")));
        }
        if norm(tool) > MAX_LENGTH_M {
            return Err(invalid(
                "tool".into(),
                format!(
                    "{tool:?} is not a plausible tool offset: it must be at most {MAX_LENGTH_M} m long"
                ),
            ));
        }
        let alpha_cs = joints
            .iter()
            .map(|j| (j.alpha.cos(), j.alpha.sin()))
            .collect();
        Ok(Robot {
            name: spec.name,
            joint_names,
            home: spec.home,
            form: Form::Dh(DhTable {
                joints,
                base_rotation,
                tool,
                alpha_cs,
            }),
        })
    }

    /// A robot of a general chain (a URDF arm). `home` defaults to zero
    /// clamped into the limits (URDF has no home pose).
    pub fn from_chain(chain: Chain, home: Option<Vec<f64>>) -> Result<Robot, RobotError> {
        let n = chain.dof();
        let home = match home {
            Some(h) => h,
            None => {
                let mut h = vec![0.0; n];
                Kinematics::clamp(&chain, &mut h);
                h
            }
        };
        let invalid = |field: String, message: String| RobotError::Invalid {
            path: chain.name().to_string(),
            field,
            message,
        };
        if chain.name().trim().is_empty() {
            return Err(invalid("name".into(), "must not be empty".into()));
        }
        check_home(&home, chain.joints().iter().map(|j| (j.min, j.max)))
            .map_err(|(field, message)| invalid(field, message))?;
        Ok(Robot {
            name: chain.name().to_string(),
            joint_names: chain.joints().iter().map(|j| j.name.clone()).collect(),
            home,
            form: Form::Chain(chain),
        })
    }

    /// Validates a written chain robot; `source` names it in errors.
    pub fn from_chain_spec(spec: ChainSpec, source: &str) -> Result<Robot, RobotError> {
        let mut joints = Vec::with_capacity(spec.chain.len());
        for (i, j) in spec.chain.into_iter().enumerate() {
            let kind = match j.kind.as_str() {
                "revolute" => JointKind::Revolute,
                "continuous" => JointKind::Continuous,
                "prismatic" => JointKind::Prismatic,
                other => {
                    return Err(RobotError::Invalid {
                        path: source.to_string(),
                        field: format!("chain[{}].kind", i + 1),
                        message: format!(
                            "`{other}` is not a joint kind (revolute, continuous, prismatic)"
                        ),
                    });
                }
            };
            joints.push(ChainJoint {
                name: j.name,
                kind,
                origin: Pose::new(j.origin_rotation, j.origin_translation),
                axis: j.axis,
                min: j.min,
                max: j.max,
            });
        }
        let tip = Pose::new(spec.tip_rotation, spec.tip_translation);
        let chain = Chain::new(&spec.name, joints, tip, &spec.base_link, &spec.tip_link)?;
        Robot::from_chain(chain, Some(spec.home))
    }

    /// The chain from `base` to `tip` of a URDF file as a robot (see
    /// [`crate::Urdf::chain`] for the defaults).
    pub fn from_urdf_file(
        path: &Path,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Robot, UrdfError> {
        let chain = Chain::from_urdf_file(path, base, tip)?;
        Ok(Robot::from_chain(chain, None)?)
    }

    /// [`Robot::from_urdf_file`] on URDF text; `source` names it in errors.
    pub fn from_urdf_str(
        text: &str,
        source: &str,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Robot, UrdfError> {
        let chain = Chain::from_urdf_str(text, source, base, tip)?;
        Ok(Robot::from_chain(chain, None)?)
    }

    /// Parses and validates robot-file text; `source` names it in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Robot, RobotError> {
        let spec: RobotSpec = toml::from_str(text).map_err(|e| RobotError::Parse {
            path: source.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        Robot::from_spec(spec, source)
    }

    /// Loads a robot file.
    pub fn from_file(path: &Path) -> Result<Robot, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Robot::from_toml_str(&text, &path.display().to_string())
    }

    /// The robot file of a DH robot (round-trips through
    /// [`Robot::from_spec`]); `None` for a chain robot, which has no DH
    /// table.
    pub fn to_spec(&self) -> Option<RobotSpec> {
        let dh = self.dh()?;
        Some(RobotSpec {
            name: self.name.clone(),
            joint_names: Some(self.joint_names.clone()),
            home: self.home.clone(),
            base_rotation: Some(dh.base_rotation),
            tool: Some(dh.tool),
            joint: dh
                .joints
                .iter()
                .map(|j| JointSpec {
                    a: j.a,
                    alpha: j.alpha,
                    d: j.d,
                    offset: j.offset,
                    sign: Some(j.sign as i64),
                    min: j.min,
                    max: j.max,
                })
                .collect(),
        })
    }

    /// The same arm as a general [`Chain`]: joint `i` is a revolute joint
    /// about `(0, 0, sign_i)` behind the fixed transform
    /// `Tz(d) Tx(a) Rx(alpha)` of joint `i - 1` (the base rotation for the
    /// first) and `Rz(offset_i)`; the tip is the last joint's fixed part
    /// and the tool point. Its FK agrees with the DH fast path
    /// ([`Robot::fk_pose`]) to rounding. A chain robot gives its chain.
    pub fn to_chain(&self) -> Chain {
        let dh = match &self.form {
            Form::Dh(dh) => dh,
            Form::Chain(chain) => return chain.clone(),
        };
        let z = [0.0, 0.0, 1.0];
        let x = [1.0, 0.0, 0.0];
        let mut before = Pose::new(dh.base_rotation, [0.0; 3]);
        let mut joints = Vec::with_capacity(self.dof());
        for (j, name) in dh.joints.iter().zip(&self.joint_names) {
            joints.push(ChainJoint {
                name: name.clone(),
                kind: JointKind::Revolute,
                origin: before.compose(&Pose::new(axis_angle(z, j.offset), [0.0; 3])),
                axis: [0.0, 0.0, j.sign],
                min: j.min,
                max: j.max,
            });
            before = Pose::new(axis_angle(x, j.alpha), [j.a, 0.0, j.d]);
        }
        let tip = before.compose(&Pose::new(crate::transform::IDENTITY, dh.tool));
        Chain::new(&self.name, joints, tip, "base", "tool")
            .expect("a validated DH robot is a valid chain")
    }

    /// The robot file text of a DH robot; `None` for a chain robot.
    pub fn to_toml(&self) -> Option<String> {
        self.to_spec()
            .map(|spec| toml::to_string(&spec).expect("a robot spec always serialises"))
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.home.len()
    }
    /// The DH table of a DH robot; `None` for a chain robot.
    pub fn dh(&self) -> Option<&DhTable> {
        match &self.form {
            Form::Dh(dh) => Some(dh),
            Form::Chain(_) => None,
        }
    }
    /// The chain of a chain robot (a URDF arm); `None` for a DH robot
    /// (see [`Robot::to_chain`]).
    pub fn chain(&self) -> Option<&Chain> {
        match &self.form {
            Form::Dh(_) => None,
            Form::Chain(chain) => Some(chain),
        }
    }
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    pub fn home(&self) -> &[f64] {
        &self.home
    }
    /// `(min, max)` of joint `i` (0-based): rad, or m for a prismatic joint.
    pub fn limit(&self, i: usize) -> (f64, f64) {
        match &self.form {
            Form::Dh(dh) => (dh.joints[i].min, dh.joints[i].max),
            Form::Chain(chain) => (chain.joints()[i].min, chain.joints()[i].max),
        }
    }
    /// Every joint's `(min, max)`, in order.
    pub fn limits(&self) -> impl ExactSizeIterator<Item = (f64, f64)> + '_ {
        (0..self.dof()).map(|i| self.limit(i))
    }
    /// How joint `i` moves (a DH joint is revolute).
    pub fn joint_kind(&self, i: usize) -> JointKind {
        match &self.form {
            Form::Dh(_) => JointKind::Revolute,
            Form::Chain(chain) => chain.joints()[i].kind,
        }
    }
    /// Whether joint `i` turns (rad) rather than slides (m).
    pub fn turns(&self, i: usize) -> bool {
        self.joint_kind(i).is_rotation()
    }
    /// The arm's summed reach, m: for a DH robot `Σ|a_i| + |d_i|` plus
    /// the tool offset, for a chain [`Chain::summed_reach`] (a bound on
    /// how far the tool gets from the base, and a length scale for paths
    /// and steps).
    pub fn summed_reach(&self) -> f64 {
        match &self.form {
            Form::Dh(dh) => {
                let t = dh.tool;
                dh.joints.iter().map(|j| j.a.abs() + j.d.abs()).sum::<f64>()
                    + (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
            }
            Form::Chain(chain) => chain.summed_reach(),
        }
    }

    /// Checks the number of joint values.
    pub fn check_dof(&self, q: &[f64]) -> Result<(), IkError> {
        if q.len() != self.dof() {
            return Err(IkError::WrongJointCount {
                expected: self.dof(),
                got: q.len(),
            });
        }
        Ok(())
    }

    /// Whether every joint is inside its limits, allowing `tol` rad.
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof() && self.limit_violation(q, tol).is_none()
    }

    /// The first joint outside its limits, as `(index, value)`.
    pub fn limit_violation(&self, q: &[f64], tol: f64) -> Option<(usize, f64)> {
        Kinematics::limit_violation(self, q, tol)
    }

    /// Clamps each joint into its limits in place.
    pub fn clamp(&self, q: &mut [f64]) {
        Kinematics::clamp(self, q)
    }

    /// Maps each angle to a 2-pi equivalent inside its limits when one exists
    /// (closed-form solvers produce angles in `(-pi, pi]`); prismatic
    /// joints are left alone.
    pub fn wrap_into_limits(&self, q: &mut [f64], tol: f64) {
        let tau = std::f64::consts::TAU;
        for (i, v) in q.iter_mut().enumerate() {
            let (lo, hi) = self.limit(i);
            if !self.turns(i) || (*v >= lo - tol && *v <= hi + tol) {
                continue;
            }
            let k = ((lo - *v) / tau).ceil();
            let cand = *v + k * tau;
            if cand <= hi + tol {
                *v = cand;
            }
        }
    }
}

/// A home pose has one finite value per joint, inside its limits (up to
/// rounding); the error is `(field, message)`.
fn check_home(
    home: &[f64],
    limits: impl ExactSizeIterator<Item = (f64, f64)>,
) -> Result<(), (String, String)> {
    let n = limits.len();
    if home.len() != n {
        return Err((
            "home".into(),
            format!("{} values for {n} joints", home.len()),
        ));
    }
    for (i, (&h, (min, max))) in home.iter().zip(limits).enumerate() {
        let field = format!("home[{}]", i + 1);
        if !h.is_finite() {
            return Err((field, format!("{h} is not finite")));
        }
        if h < min - 1e-9 || h > max + 1e-9 {
            return Err((
                field,
                format!("{h} is outside the joint limits [{min}, {max}]"),
            ));
        }
    }
    Ok(())
}

fn check_rotation(r: &[[f64; 3]; 3]) -> Result<(), String> {
    if r.iter().flatten().any(|v| !v.is_finite()) {
        return Err("contains a non-finite value".into());
    }
    for i in 0..3 {
        for k in 0..3 {
            let dot: f64 = (0..3).map(|c| r[i][c] * r[k][c]).sum();
            let want = if i == k { 1.0 } else { 0.0 };
            if (dot - want).abs() > 1e-6 {
                return Err(
                    "is not orthonormal (rows must be unit length and perpendicular)".into(),
                );
            }
        }
    }
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    if det < 0.0 {
        return Err("is a reflection (determinant -1), not a rotation".into());
    }
    Ok(())
}
