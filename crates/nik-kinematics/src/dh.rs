//! The DH fast path: forward kinematics, the positional and the 6×n
//! Jacobian of a [`Robot`] in standard DH form, walked directly on its DH
//! table. These are the numbers every dataset, model and closed-form test
//! was made with; [`Robot::to_chain`] gives the same arm as a general
//! [`crate::Chain`], which agrees to 1e-12 (tests/chain.rs).

use crate::Vec3;
use crate::chain::MAX_JOINTS;
use crate::error::IkError;
use crate::robot::Robot;
use crate::transform::{Mat3, Pose, add, cross, mat_mul, mat_vec};

impl Robot {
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

    /// Tool position for joints `q` (rad).
    pub fn fk(&self, q: &[f64]) -> Result<Vec3, IkError> {
        self.check_dof(q)?;
        Ok(self.walk(q, |_, _, _| {}).0)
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
            p.copy_from_slice(&self.walk(q, |_, _, _| {}).0);
        }
        Ok(())
    }

    /// Tool position and the positional Jacobian `d p / d q`, written
    /// row-major (3 rows of `dof` columns) into `jac`.
    pub fn fk_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Vec3, IkError> {
        Ok(self.jacobian::<false>(q, jac)?.0)
    }

    /// The tool pose for joints `q`: the tool point (exactly [`Robot::fk`])
    /// and the last DH frame's orientation (the tool has no rotation of
    /// its own).
    pub fn fk_pose(&self, q: &[f64]) -> Result<Pose, IkError> {
        self.check_dof(q)?;
        let (tool, _, rot) = self.walk(q, |_, _, _| {});
        Ok(Pose::new(rot, tool))
    }

    /// The tool pose and the 6×n Jacobian, row-major into `jac`: rows 0–2
    /// exactly those of [`Robot::fk_jacobian`], rows 3–5 the world angular
    /// velocity per joint velocity.
    pub fn fk_pose_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Pose, IkError> {
        let (tool, rot) = self.jacobian::<true>(q, jac)?;
        Ok(Pose::new(rot, tool))
    }

    /// The one Jacobian walk behind [`Robot::fk_jacobian`] (`ANGULAR`
    /// false: 3 rows) and [`Robot::fk_pose_jacobian`] (true: 6 rows, the
    /// first 3 the same numbers): returns the tool point and the last
    /// frame's rotation. `ANGULAR` is a constant, so each caller compiles
    /// to its own loop with no branch in it.
    #[inline]
    fn jacobian<const ANGULAR: bool>(
        &self,
        q: &[f64],
        jac: &mut [f64],
    ) -> Result<(Vec3, Mat3), IkError> {
        self.check_dof(q)?;
        let n = self.dof();
        let rows = if ANGULAR { 6 } else { 3 };
        if jac.len() != rows * n {
            return Err(IkError::WrongJointCount {
                expected: rows * n,
                got: jac.len(),
            });
        }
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
        Ok((tool, rot))
    }

    /// World positions for drawing the arm: the base origin, every frame
    /// origin after each joint, and the tool point (`dof + 2` points; the
    /// tool point repeats the last origin when the tool offset is zero).
    pub fn joint_positions(&self, q: &[f64]) -> Result<Vec<Vec3>, IkError> {
        self.check_dof(q)?;
        let mut points = Vec::with_capacity(self.dof() + 2);
        let (tool, last, _) = self.walk(q, |_, _, o| points.push(o));
        points.push(last);
        points.push(tool);
        Ok(points)
    }
}
