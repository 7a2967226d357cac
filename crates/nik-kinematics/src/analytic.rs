//! Exact inverse kinematics for 3-joint arms whose first joint axis is
//! perpendicular to two parallel ones (base yaw/roll + shoulder + elbow).
//!
//! Both presets have this shape, and so do most hobby 3-DoF arms. The
//! solver reads the DH table rather than the preset's name, so a user's TOML
//! arm of the same shape gets it too. Geometry (standard DH, SPEC 1.3):
//! with `alpha1 = ±pi/2` and `alpha2 ∈ {0, pi}`, joints 2 and 3 form a planar
//! two-link arm at a fixed height `h` along joint 2's axis, and joint 1
//! turns that plane. Up to four branches: the sign of the in-plane reach
//! (`w` in SPEC 1.2) times elbow up/down.

use crate::error::IkError;
use crate::robot::Robot;
use crate::solver::{SolveInfo, Solver, check_query};
use crate::{Vec3, distance, wrap_angle};

const STRUCTURE_TOL: f64 = 1e-12;
/// A branch must reproduce the target this well to be returned, m.
const ACCEPT_RESIDUAL: f64 = 1e-9;
/// Joints this close outside a limit count as inside (and are clamped), rad.
const LIMIT_TOL: f64 = 1e-9;

/// The closed-form solver for one robot.
#[derive(Debug, Clone)]
pub struct ClosedForm {
    robot: Robot,
    /// World-to-frame-0 rotation (the transpose of the base rotation).
    base_inv: [[f64; 3]; 3],
    sigma: f64,
    kappa: f64,
    a1: f64,
    d1: f64,
    a2: f64,
    h: f64,
    l3: f64,
    phi3: f64,
}

impl ClosedForm {
    /// The solver for `robot`, or why its shape has no closed form here.
    pub fn new(robot: &Robot) -> Result<ClosedForm, IkError> {
        let not = |reason: &str| IkError::NotApplicable {
            solver: "analytic".into(),
            reason: reason.into(),
        };
        let Some(dh) = robot.dh() else {
            return Err(not(
                "closed-form IK needs a DH robot (a preset or TOML robot file); damped least \
                 squares handles any chain",
            ));
        };
        if robot.dof() != 3 {
            return Err(not(
                "closed-form IK needs exactly 3 joints; damped least squares handles any chain",
            ));
        }
        let j = dh.joints();
        let (c1, s1) = (j[0].alpha.cos(), j[0].alpha.sin());
        let (c2, s2) = (j[1].alpha.cos(), j[1].alpha.sin());
        if c1.abs() > STRUCTURE_TOL || s2.abs() > STRUCTURE_TOL {
            return Err(not(
                "closed-form IK needs joint 1 perpendicular to parallel joints 2 and 3 \
                 (alpha1 = ±pi/2, alpha2 = 0 or pi); damped least squares handles any chain",
            ));
        }
        let kappa = c2.signum();
        // The tool in frame 2 coordinates before joint 3 turns: w = (a3,0,d3) + Rx(alpha3) t.
        let t = dh.tool();
        let (c3, s3) = (j[2].alpha.cos(), j[2].alpha.sin());
        let w = [
            j[2].a + t[0],
            c3 * t[1] - s3 * t[2],
            j[2].d + s3 * t[1] + c3 * t[2],
        ];
        let l3 = (w[0] * w[0] + w[1] * w[1]).sqrt();
        if j[1].a.abs() < 1e-9 || l3 < 1e-9 {
            return Err(not(
                "closed-form IK needs two links of non-zero length; damped least squares handles any chain",
            ));
        }
        let b = dh.base_rotation();
        let mut base_inv = [[0.0; 3]; 3];
        for (r, row) in base_inv.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                *cell = b[c][r];
            }
        }
        Ok(ClosedForm {
            robot: robot.clone(),
            base_inv,
            sigma: s1.signum(),
            kappa,
            a1: j[0].a,
            d1: j[0].d,
            a2: j[1].a,
            h: j[1].d + kappa * w[2],
            l3,
            phi3: (kappa * w[1]).atan2(w[0]),
        })
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Every branch inside the joint limits, each reproducing `target`.
    /// `reference` picks joint 1 when the target lies on its axis.
    /// Empty when the target is unreachable inside the limits.
    pub fn solve_all(&self, target: Vec3, reference: &[f64]) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(4);
        if target.iter().any(|v| !v.is_finite()) {
            return out;
        }
        let m = &self.base_inv;
        let p: Vec3 = std::array::from_fn(|r| {
            m[r][0] * target[0] + m[r][1] * target[1] + m[r][2] * target[2]
        });
        let joints = self.robot.dh().expect("ClosedForm::new checked").joints();
        let rho2 = p[0] * p[0] + p[1] * p[1];
        let u_mag2 = rho2 - self.h * self.h;
        if u_mag2 < -1e-12 {
            return out;
        }
        let u_mag = u_mag2.max(0.0).sqrt();
        let y_plane = self.sigma * (p[2] - self.d1);
        for u in [u_mag, -u_mag] {
            let theta1 = if rho2 < 1e-24 {
                // On joint 1's axis: any theta1 works; keep the reference's.
                joints[0].sign * reference.first().copied().unwrap_or(0.0) + joints[0].offset
            } else {
                p[1].atan2(p[0]) - (-self.sigma * self.h).atan2(u)
            };
            let x_plane = u - self.a1;
            let r2 = x_plane * x_plane + y_plane * y_plane;
            let cos_beta = (r2 - self.a2 * self.a2 - self.l3 * self.l3) / (2.0 * self.a2 * self.l3);
            if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&cos_beta) {
                continue;
            }
            let beta0 = cos_beta.clamp(-1.0, 1.0).acos();
            for beta in [beta0, -beta0] {
                let theta2 = y_plane.atan2(x_plane)
                    - (self.l3 * beta.sin()).atan2(self.a2 + self.l3 * beta.cos());
                let theta3 = self.kappa * (beta - self.phi3);
                let mut q = [0.0; 3];
                for (i, th) in [theta1, theta2, theta3].into_iter().enumerate() {
                    q[i] = wrap_angle((th - joints[i].offset) * joints[i].sign);
                }
                self.robot.wrap_into_limits(&mut q, LIMIT_TOL);
                if !self.robot.within_limits(&q, LIMIT_TOL) {
                    continue;
                }
                self.robot.clamp(&mut q);
                let reached = self.robot.fk(&q).map(|x| distance(x, target));
                if !matches!(reached, Ok(r) if r < ACCEPT_RESIDUAL) {
                    continue;
                }
                let duplicate = out
                    .iter()
                    .any(|o: &[f64; 3]| o.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-12));
                if !duplicate {
                    out.push(q);
                }
            }
        }
        out
    }

    /// The branch nearest `reference` (Euclidean in joint space).
    pub fn nearest(&self, target: Vec3, reference: &[f64]) -> Option<[f64; 3]> {
        self.solve_all(target, reference)
            .into_iter()
            .min_by(|a, b| joint_distance2(a, reference).total_cmp(&joint_distance2(b, reference)))
    }

    /// How far `target` lies from the reachable set, ignoring joint limits,
    /// m (0 when the limit-free arm reaches it).
    pub fn distance_outside(&self, target: Vec3) -> f64 {
        let m = &self.base_inv;
        let p: Vec3 = std::array::from_fn(|r| {
            m[r][0] * target[0] + m[r][1] * target[1] + m[r][2] * target[2]
        });
        // Reachable set without limits: a torus-like shell. Work in the
        // (radial, axial) half-plane of joint 1, where the arm reaches the
        // annulus of radii |a2 - l3|..a2 + l3 around (a1, d1) at offset h.
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let y = self.sigma * (p[2] - self.d1);
        let (r_min, r_max) = ((self.a2 - self.l3).abs(), self.a2 + self.l3);
        // Distance of a point at radial coordinate u (|u| >= 0) from the annulus.
        let annulus = |u: f64| {
            let r = ((u - self.a1).powi(2) + y * y).sqrt();
            if r > r_max {
                r - r_max
            } else if r < r_min {
                r_min - r
            } else {
                0.0
            }
        };
        let h = self.h.abs();
        if rho >= h {
            let u = (rho * rho - h * h).sqrt();
            annulus(u).min(annulus(-u))
        } else {
            // Inside the cylinder the arm's offset h keeps it out of: at least h - rho away.
            (h - rho).max(annulus(0.0))
        }
    }
}

fn joint_distance2(a: &[f64; 3], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

impl Solver for ClosedForm {
    fn name(&self) -> &str {
        "analytic"
    }
    fn dof(&self) -> usize {
        3
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        check_query(3, target, current, out.len())?;
        match self.nearest(target, current) {
            Some(q) => {
                out.copy_from_slice(&q);
                let residual = distance(self.robot.fk(&q)?, target);
                Ok(SolveInfo {
                    residual,
                    iterations: 0,
                    converged: true,
                })
            }
            None => {
                let d = self.distance_outside(target);
                Err(IkError::Unreachable {
                    target,
                    distance_m: (d > 0.0).then_some(d),
                })
            }
        }
    }
}
