//! A [`Robot`]'s forward kinematics, the positional and the 6×n Jacobian:
//! a DH robot walks its DH table directly (the DH fast path: the numbers
//! every dataset, model and closed-form test was made with; its
//! [`Robot::to_chain`] agrees to 1e-12, tests/chain.rs), a chain robot
//! its [`crate::Chain`].

use crate::Vec3;
use crate::chain::MAX_JOINTS;
use crate::error::IkError;
use crate::robot::{DhTable, Form, Robot};
use crate::transform::{Mat3, Pose, add, cross, mat_mul, mat_vec};

impl DhTable {
    /// Walks the chain, calling `visit(i, z_axis, origin)` with the world
    /// z axis and origin of frame `i - 1` before joint `i` moves it, and
    /// returns the tool point, the last frame's origin and its rotation.
    #[inline]
    fn walk(&self, q: &[f64], mut visit: impl FnMut(usize, Vec3, Vec3)) -> (Vec3, Vec3, Mat3) {
        let mut rot = self.base_rotation;
        let mut origin = [0.0; 3];
        for (i, (j, &(ca, sa))) in self.joints.iter().zip(&self.alpha_cs).enumerate() {
            visit(i, [rot[0][2], rot[1][2], rot[2][2]], origin);
            let theta = j.sign * q[i] + j.offset;
            let (st, ct) = theta.sin_cos();
            let local: Mat3 = [
                [ct, -st * ca, st * sa],
                [st, ct * ca, -ct * sa],
                [0.0, sa, ca],
            ];
            origin = add(origin, mat_vec(&rot, [j.a * ct, j.a * st, j.d]));
            rot = mat_mul(&rot, &local);
        }
        (add(origin, mat_vec(&rot, self.tool)), origin, rot)
    }

    /// The one Jacobian walk behind [`Robot::fk_jacobian`] (`ANGULAR`
    /// false: 3 rows) and [`Robot::fk_pose_jacobian`] (true: 6 rows, the
    /// first 3 the same numbers): returns the tool point and the last
    /// frame's rotation. `ANGULAR` is a constant, so each caller compiles
    /// to its own loop with no branch in it. The caller checks the sizes.
    #[inline]
    fn jacobian<const ANGULAR: bool>(&self, q: &[f64], jac: &mut [f64]) -> (Vec3, Mat3) {
        let n = self.joints.len();
        let mut axes = [[0.0; 3]; MAX_JOINTS];
        let mut origins = [[0.0; 3]; MAX_JOINTS];
        let (tool, _, rot) = self.walk(q, |i, z, o| {
            axes[i] = z;
            origins[i] = o;
        });
        for (i, j) in self.joints.iter().enumerate() {
            let r = [
                tool[0] - origins[i][0],
                tool[1] - origins[i][1],
                tool[2] - origins[i][2],
            ];
            let c = cross(axes[i], r);
            for row in 0..3 {
                jac[row * n + i] = j.sign * c[row];
                if ANGULAR {
                    jac[(3 + row) * n + i] = j.sign * axes[i][row];
                }
            }
        }
        (tool, rot)
    }
}

impl Robot {
    fn check_jacobian_len(&self, rows: usize, jac: &[f64]) -> Result<(), IkError> {
        if jac.len() != rows * self.dof() {
            return Err(IkError::WrongJointCount {
                expected: rows * self.dof(),
                got: jac.len(),
            });
        }
        Ok(())
    }

    /// Tool position for joints `q` (rad; m for prismatic joints).
    pub fn fk(&self, q: &[f64]) -> Result<Vec3, IkError> {
        self.check_dof(q)?;
        Ok(match &self.form {
            Form::Dh(dh) => dh.walk(q, |_, _, _| {}).0,
            Form::Chain(chain) => chain.fk_pose(q)?.translation,
        })
    }

    /// FK for many joint vectors: `qs` holds `dof` values per row, `out` 3 per row.
    pub fn fk_batch(&self, qs: &[f64], out: &mut [f64]) -> Result<(), IkError> {
        let n = self.dof();
        if !qs.len().is_multiple_of(n)
            || qs.len() / n != out.len() / 3
            || !out.len().is_multiple_of(3)
        {
            return Err(IkError::WrongJointCount {
                expected: out.len() / 3 * n,
                got: qs.len(),
            });
        }
        for (q, p) in qs.chunks_exact(n).zip(out.chunks_exact_mut(3)) {
            p.copy_from_slice(&self.fk(q)?);
        }
        Ok(())
    }

    /// Tool position and the positional Jacobian `d p / d q`, written
    /// row-major (3 rows of `dof` columns) into `jac`.
    pub fn fk_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Vec3, IkError> {
        self.check_dof(q)?;
        self.check_jacobian_len(3, jac)?;
        match &self.form {
            Form::Dh(dh) => Ok(dh.jacobian::<false>(q, jac).0),
            Form::Chain(chain) => {
                let n = self.dof();
                let mut full = [0.0; 6 * MAX_JOINTS];
                let pose = chain.fk_pose_jacobian(q, &mut full[..6 * n])?;
                jac.copy_from_slice(&full[..3 * n]);
                Ok(pose.translation)
            }
        }
    }

    /// The tool pose for joints `q`. For a DH robot: the tool point
    /// (exactly [`Robot::fk`]) and the last DH frame's orientation (the
    /// tool has no rotation of its own).
    pub fn fk_pose(&self, q: &[f64]) -> Result<Pose, IkError> {
        self.check_dof(q)?;
        match &self.form {
            Form::Dh(dh) => {
                let (tool, _, rot) = dh.walk(q, |_, _, _| {});
                Ok(Pose::new(rot, tool))
            }
            Form::Chain(chain) => chain.fk_pose(q),
        }
    }

    /// The tool pose of every row of `qs` (`dof` joints per row,
    /// concatenated) and its quaternion, passed to `emit(row, pose,
    /// quaternion)` in order, each with exactly the bits [`Robot::fk_pose`]
    /// and [`Pose::quaternion`] give that row: a chain robot
    /// runs four rows at a time in vector lanes ([`crate::Chain::fk_pose_rows`]),
    /// a DH robot one at a time.
    pub fn fk_pose_rows(
        &self,
        qs: &[f64],
        mut emit: impl FnMut(usize, &Pose, [f64; 4]),
    ) -> Result<(), IkError> {
        match &self.form {
            Form::Dh(dh) => {
                let n = self.dof();
                if !qs.len().is_multiple_of(n) {
                    return Err(IkError::WrongJointCount {
                        expected: qs.len().div_ceil(n) * n,
                        got: qs.len(),
                    });
                }
                for (row, q) in qs.chunks_exact(n).enumerate() {
                    let (tool, _, rot) = dh.walk(q, |_, _, _| {});
                    let pose = Pose::new(rot, tool);
                    emit(row, &pose, pose.quaternion());
                }
                Ok(())
            }
            Form::Chain(chain) => chain.fk_pose_rows(qs, emit),
        }
    }

    /// The tool pose and the 6×n Jacobian, row-major into `jac`: rows 0–2
    /// exactly those of [`Robot::fk_jacobian`], rows 3–5 the world angular
    /// velocity per joint velocity.
    pub fn fk_pose_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Pose, IkError> {
        self.check_dof(q)?;
        self.check_jacobian_len(6, jac)?;
        match &self.form {
            Form::Dh(dh) => {
                let (tool, rot) = dh.jacobian::<true>(q, jac);
                Ok(Pose::new(rot, tool))
            }
            Form::Chain(chain) => chain.fk_pose_jacobian(q, jac),
        }
    }

    /// World positions for drawing the arm (`dof + 2` points): for a DH
    /// robot the base origin, every frame origin after each joint, and the
    /// tool point (repeating the last origin when the tool offset is
    /// zero); for a chain the base origin, every joint's origin and the
    /// tip.
    pub fn joint_positions(&self, q: &[f64]) -> Result<Vec<Vec3>, IkError> {
        self.check_dof(q)?;
        match &self.form {
            Form::Dh(dh) => {
                let mut points = Vec::with_capacity(self.dof() + 2);
                let (tool, last, _) = dh.walk(q, |_, _, o| points.push(o));
                points.push(last);
                points.push(tool);
                Ok(points)
            }
            Form::Chain(chain) => chain.joint_positions(q),
        }
    }
}
