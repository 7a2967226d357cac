use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::bounds::{MAX_LENGTH_M, check_angle, check_length, norm};
use crate::chain::{Chain, ChainJoint, JointKind, MAX_JOINTS};
use crate::error::{IkError, RobotError};
use crate::kinematics::Kinematics;
use crate::transform::{Pose, axis_angle};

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

/// A validated serial arm of revolute joints in standard DH form.
///
/// Built only through [`Robot::from_spec`] (or a preset or file), so every
/// robot in nik has finite parameters, `min <= max`, an orthonormal base
/// rotation and a home pose inside the limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RobotSpec", into = "RobotSpec")]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) joint_names: Vec<String>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) home: Vec<f64>,
    pub(crate) base_rotation: [[f64; 3]; 3],
    pub(crate) tool: Vec3,
    /// `(cos alpha, sin alpha)` per joint, cached for the FK hot loop.
    pub(crate) alpha_cs: Vec<(f64, f64)>,
}

impl TryFrom<RobotSpec> for Robot {
    type Error = RobotError;
    fn try_from(spec: RobotSpec) -> Result<Self, RobotError> {
        Robot::from_spec(spec, "<inline>")
    }
}

impl From<Robot> for RobotSpec {
    fn from(robot: Robot) -> Self {
        robot.to_spec()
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
        if spec.home.len() != n {
            return Err(invalid(
                "home".into(),
                format!("{} values for {n} joints", spec.home.len()),
            ));
        }
        for (i, (&h, j)) in spec.home.iter().zip(&joints).enumerate() {
            if !h.is_finite() {
                return Err(invalid(
                    format!("home[{}]", i + 1),
                    format!("{h} is not finite"),
                ));
            }
            if h < j.min - 1e-9 || h > j.max + 1e-9 {
                return Err(invalid(
                    format!("home[{}]", i + 1),
                    format!("{h} is outside the joint limits [{}, {}]", j.min, j.max),
                ));
            }
        }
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
            joints,
            home: spec.home,
            base_rotation,
            tool,
            alpha_cs,
        })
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

    /// The serialisable description (round-trips through [`Robot::from_spec`]).
    pub fn to_spec(&self) -> RobotSpec {
        RobotSpec {
            name: self.name.clone(),
            joint_names: Some(self.joint_names.clone()),
            home: self.home.clone(),
            base_rotation: Some(self.base_rotation),
            tool: Some(self.tool),
            joint: self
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
        }
    }

    /// The same arm as a general [`Chain`]: joint `i` is a revolute joint
    /// about `(0, 0, sign_i)` behind the fixed transform
    /// `Tz(d) Tx(a) Rx(alpha)` of joint `i - 1` (the base rotation for the
    /// first) and `Rz(offset_i)`; the tip is the last joint's fixed part
    /// and the tool point. Its FK agrees with the DH fast path
    /// ([`Robot::fk_pose`]) to rounding.
    pub fn to_chain(&self) -> Chain {
        let z = [0.0, 0.0, 1.0];
        let x = [1.0, 0.0, 0.0];
        let mut before = Pose::new(self.base_rotation, [0.0; 3]);
        let mut joints = Vec::with_capacity(self.dof());
        for (j, name) in self.joints.iter().zip(&self.joint_names) {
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
        let tip = before.compose(&Pose::new(crate::transform::IDENTITY, self.tool));
        Chain::new(&self.name, joints, tip, "base", "tool")
            .expect("a validated DH robot is a valid chain")
    }

    /// The robot file text of this robot.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_spec()).expect("a robot spec always serialises")
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    pub fn home(&self) -> &[f64] {
        &self.home
    }
    /// The arm's summed reach, m: `Σ|a_i| + |d_i|` plus the tool offset
    /// (a bound on how far the tool gets from the base, and a length
    /// scale for paths and steps).
    pub fn summed_reach(&self) -> f64 {
        let t = self.tool();
        self.joints()
            .iter()
            .map(|j| j.a.abs() + j.d.abs())
            .sum::<f64>()
            + (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
    }

    pub fn base_rotation(&self) -> &[[f64; 3]; 3] {
        &self.base_rotation
    }
    pub fn tool(&self) -> Vec3 {
        self.tool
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
        q.len() == self.dof()
            && q.iter()
                .zip(&self.joints)
                .all(|(&v, j)| v >= j.min - tol && v <= j.max + tol)
    }

    /// The first joint outside its limits, as `(index, value)`.
    pub fn limit_violation(&self, q: &[f64], tol: f64) -> Option<(usize, f64)> {
        Kinematics::limit_violation(self, q, tol)
    }

    /// Clamps each joint into its limits in place.
    pub fn clamp(&self, q: &mut [f64]) {
        for (v, j) in q.iter_mut().zip(&self.joints) {
            *v = v.clamp(j.min, j.max);
        }
    }

    /// Maps each angle to a 2-pi equivalent inside its limits when one exists
    /// (closed-form solvers produce angles in `(-pi, pi]`).
    pub fn wrap_into_limits(&self, q: &mut [f64], tol: f64) {
        let tau = std::f64::consts::TAU;
        for (v, j) in q.iter_mut().zip(&self.joints) {
            if *v >= j.min - tol && *v <= j.max + tol {
                continue;
            }
            let k = ((j.min - *v) / tau).ceil();
            let cand = *v + k * tau;
            if cand <= j.max + tol {
                *v = cand;
            }
        }
    }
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
