//! The loss on the tool position the predicted joints reach (nik's recipe):
//! `weight * |FK(q) - p|² / scale²` per row, averaged over the batch's rows.
//! For a pose network the orientation error joins it, as the arc a point
//! [`ORIENTATION_LEVER_M`] from the tool would travel:
//! `weight * (|e_p|² + (lever |e_R|)²) / scale²`.

use nik_infer::{Normalisation, OutputMode, Target};
use nik_kinematics::transform::orientation_error;
use nik_kinematics::{MAX_JOINTS, Robot};

/// Lever that weighs the orientation error against the position error,
/// m per rad: 0.1 m makes 0.5°, the accuracy issue's orientation target,
/// weigh like 0.9 mm, about its 1 mm position target.
pub(crate) const ORIENTATION_LEVER_M: f64 = 0.1;

/// Its gradient with respect to the network output is computed on the host
/// from the Jacobian (`2 weight J^T e / scale²`, chained through the output
/// standardisation), whichever engine runs the network.
pub(crate) struct PositionLoss<'a> {
    pub(crate) robot: &'a Robot,
    pub(crate) norm: &'a Normalisation,
    pub(crate) mode: OutputMode,
    /// The network's kind: its inputs' layout, and whether the orientation
    /// counts.
    pub(crate) target: Target,
    pub(crate) weight: f64,
    /// Length that makes the position error comparable to a standardised
    /// joint error: the arm's reach times the mean output std (times the
    /// row's error size for a scaled network).
    pub(crate) scale: f64,
}

impl PositionLoss<'_> {
    /// The loss of one row (normalised inputs `x`, network outputs `out`);
    /// adds `grad_scale * d loss / d out` into `grad`. A row whose joints
    /// have no forward kinematics (non-finite) contributes nothing.
    pub(crate) fn row(&self, x: &[f32], out: &[f32], grad: &mut [f32], grad_scale: f64) -> f64 {
        let n = out.len();
        let width = self.target.width(self.mode);
        let mut q = [0.0f64; MAX_JOINTS];
        let mut jac = [0.0f64; 6 * MAX_JOINTS];
        let input =
            |c: usize| x[c] as f64 * self.norm.input_std[c] as f64 + self.norm.input_mean[c] as f64;
        // d q / d out: the output std, times the error size when scaled.
        let mut dq_dout = [0.0f64; MAX_JOINTS];
        let size = match self.mode {
            OutputMode::Scaled => input(width - 1),
            _ => 1.0,
        };
        for j in 0..n {
            let step =
                out[j] as f64 * self.norm.output_std[j] as f64 + self.norm.output_mean[j] as f64;
            dq_dout[j] = self.norm.output_std[j] as f64 * size;
            q[j] = match self.mode {
                OutputMode::Absolute => step,
                OutputMode::Residual => input(width + j) + step,
                OutputMode::Scaled => input(width + j) + size * step,
            };
        }
        // A scaled network's step is measured in the error size, and so is
        // its miss: the loss weighs each row's error relative to it.
        let length = match self.mode {
            OutputMode::Scaled if size < 1e-12 => return 0.0,
            OutputMode::Scaled => self.scale * size,
            _ => self.scale,
        };
        let k = self.weight / (length * length);
        let (p, turn) = match self.target {
            Target::Position => match self.robot.fk_jacobian(&q[..n], &mut jac[..3 * n]) {
                Ok(p) => (p, None),
                Err(_) => return 0.0,
            },
            Target::Pose => {
                let Ok(reached) = self.robot.fk_pose_jacobian(&q[..n], &mut jac[..6 * n]) else {
                    return 0.0;
                };
                // The target rotation from its two encoded columns: the
                // third is their cross product (they are orthonormal up to
                // f32 rounding, which the loss does not notice).
                let c0 = [input(3), input(4), input(5)];
                let c1 = [input(6), input(7), input(8)];
                let c2 = [
                    c0[1] * c1[2] - c0[2] * c1[1],
                    c0[2] * c1[0] - c0[0] * c1[2],
                    c0[0] * c1[1] - c0[1] * c1[0],
                ];
                let target = [
                    [c0[0], c1[0], c2[0]],
                    [c0[1], c1[1], c2[1]],
                    [c0[2], c1[2], c2[2]],
                ];
                let e = orientation_error(&target, &reached.rotation);
                (reached.translation, Some(e))
            }
        };
        let e = [p[0] - input(0), p[1] - input(1), p[2] - input(2)];
        let mut loss = k * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        let lever2 = ORIENTATION_LEVER_M * ORIENTATION_LEVER_M;
        for (j, g) in grad.iter_mut().enumerate() {
            let mut dq = 2.0 * k * (0..3).map(|i| jac[i * n + j] * e[i]).sum::<f64>();
            // e_R = log(R_target R^T) shrinks as the tool turns by J_w dq.
            if let Some(t) = turn {
                dq -= 2.0 * k * lever2 * (0..3).map(|i| jac[(3 + i) * n + j] * t[i]).sum::<f64>();
            }
            *g += (grad_scale * dq * dq_dout[j]) as f32;
        }
        if let Some(t) = turn {
            loss += k * lever2 * (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        }
        loss
    }

    /// Loss sum and `d loss_sum / d output` (into `grad`, resized) of the
    /// rows of `x` (normalised inputs) and `out` (outputs), row-major: for
    /// burn's engine, which takes the gradient whole (the CPU engine calls
    /// [`Self::row`] per row), and the tests.
    #[cfg(any(test, feature = "gpu"))]
    pub(crate) fn loss_and_gradient(&self, x: &[f32], out: &[f32], grad: &mut Vec<f32>) -> f64 {
        let n = self.norm.output_mean.len();
        let inputs = self.target.width(self.mode) + n;
        grad.clear();
        grad.resize(out.len(), 0.0);
        x.chunks_exact(inputs)
            .zip(out.chunks_exact(n))
            .zip(grad.chunks_exact_mut(n))
            .map(|((x, o), g)| self.row(x, o, g, 1.0))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn position_loss_gradient_matches_finite_differences() {
        // d/d(output) of sum_rows weight |FK(q(output)) - p|² / scale², with
        // q de-standardised (and q_in added for residual outputs).
        let robot = nik_kinematics::preset("real").unwrap();
        let norm = Normalisation {
            input_mean: vec![0.05, -0.02, 0.2, -0.3, 0.1, 0.4],
            input_std: vec![0.1, 0.12, 0.08, 0.9, 0.8, 0.7],
            output_mean: vec![0.01, -0.2, 0.3],
            output_std: vec![0.06, 0.5, 0.4],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut u = || ((rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0;
        let rows = 5;
        let x: Vec<f32> = (0..rows * 6).map(|_| u()).collect();
        let out: Vec<f32> = (0..rows * 3).map(|_| u()).collect();
        for mode in [OutputMode::Residual, OutputMode::Absolute] {
            let pos = PositionLoss {
                robot: &robot,
                norm: &norm,
                mode,
                target: Target::Position,
                weight: 2.0,
                scale: 0.01,
            };
            let mut g = Vec::new();
            let l0 = pos.loss_and_gradient(&x, &out, &mut g);
            assert!(l0 > 0.0);
            assert_eq!(g.len(), out.len());
            let h = 1e-3f32;
            let mut scratch = Vec::new();
            for i in 0..out.len() {
                let (mut plus, mut minus) = (out.clone(), out.clone());
                plus[i] += h;
                minus[i] -= h;
                let fd = (pos.loss_and_gradient(&x, &plus, &mut scratch)
                    - pos.loss_and_gradient(&x, &minus, &mut scratch))
                    / (plus[i] - minus[i]) as f64;
                assert!(
                    (g[i] as f64 - fd).abs() <= 1e-3 * fd.abs().max(1.0),
                    "{mode} output {i}: analytic {} vs finite difference {fd}",
                    g[i]
                );
            }
            // `row` adds into what is there, scaled.
            let mut acc = vec![1.0f32; 3];
            pos.row(&x[..6], &out[..3], &mut acc, 0.5);
            for j in 0..3 {
                assert!((acc[j] - (1.0 + 0.5 * g[j])).abs() <= 1e-5 * (1.0 + g[j].abs()));
            }
        }
    }

    /// Four rows of the six-axis chain whose joints are near (0.02 rad) a
    /// solution of their target: normalised-as-raw inputs of `mode`'s
    /// encoding, and outputs near the answer (`std` the output std) plus
    /// noise.
    fn rows_near_solutions(mode: OutputMode, std: f64, seed: u64) -> (Robot, Vec<f32>, Vec<f32>) {
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
        let robot = Robot::from_urdf_file(std::path::Path::new(urdf), None, None).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let (mut x, mut out) = (Vec::new(), Vec::new());
        for _ in 0..4 {
            let q: Vec<f64> = robot
                .limits()
                .map(|(lo, hi)| lo + (hi - lo) * (0.25 + 0.5 * unit()))
                .collect();
            let tool = robot.fk_pose(&q).unwrap();
            let q_in: Vec<f64> = q.iter().map(|&v| v + 0.02 * (unit() - 0.5)).collect();
            let mut features = [0.0; nik_infer::SCALED_POSE_FEATURES];
            let w =
                nik_infer::encode_pose(&tool, &robot.fk_pose(&q_in).unwrap(), mode, &mut features);
            // The step's unit: radians, or the error size when scaled.
            let unit_step = if mode == OutputMode::Scaled {
                features[w - 1]
            } else {
                1.0
            };
            assert!(unit_step > 0.0);
            x.extend(features[..w].iter().map(|&v| v as f32));
            x.extend(q_in.iter().map(|&v| v as f32));
            out.extend(
                q.iter()
                    .zip(&q_in)
                    .map(|(a, b)| ((a - b) / (unit_step * std) + 0.1 * (unit() - 0.5)) as f32),
            );
        }
        (robot, x, out)
    }

    /// The analytic gradient of `pos` at `(x, out)` against central
    /// differences of step 1e-2; returns the loss and the gradient.
    fn check_against_finite_differences(
        pos: &PositionLoss,
        x: &[f32],
        out: &[f32],
    ) -> (f64, Vec<f32>) {
        let mut g = Vec::new();
        let l0 = pos.loss_and_gradient(x, out, &mut g);
        assert!(l0 > 0.0);
        let h = 1e-2f32;
        let mut scratch = Vec::new();
        for i in 0..out.len() {
            let (mut plus, mut minus) = (out.to_vec(), out.to_vec());
            plus[i] += h;
            minus[i] -= h;
            let fd = (pos.loss_and_gradient(x, &plus, &mut scratch)
                - pos.loss_and_gradient(x, &minus, &mut scratch))
                / (plus[i] - minus[i]) as f64;
            assert!(
                (g[i] as f64 - fd).abs() <= 2e-2 * fd.abs().max(1e-2),
                "{} output {i}: analytic {} vs finite difference {fd}",
                pos.mode,
                g[i]
            );
        }
        (l0, g)
    }

    #[test]
    fn pose_loss_gradient_matches_finite_differences_near_the_target() {
        // The orientation term's gradient uses d log(R_t R^T) = -J_w dq,
        // exact as the error goes to 0.
        let (robot, x, out) = rows_near_solutions(OutputMode::Residual, 0.05, 4);
        let n = robot.dof();
        let norm = Normalisation {
            input_mean: vec![0.0; 15 + n],
            input_std: vec![1.0; 15 + n],
            output_mean: vec![0.0; n],
            output_std: vec![0.05; n],
        };
        let pos = PositionLoss {
            robot: &robot,
            norm: &norm,
            mode: OutputMode::Residual,
            target: Target::Pose,
            weight: 1.0,
            scale: 0.01,
        };
        let (l0, g) = check_against_finite_differences(&pos, &x, &out);
        // Without the orientation term the gradient differs: it counts.
        let position_only = PositionLoss {
            target: Target::Position,
            ..pos
        };
        let x3: Vec<f32> = x
            .chunks_exact(15 + n)
            .flat_map(|r| r[..3].iter().chain(&r[15..]).copied().collect::<Vec<_>>())
            .collect();
        let norm3 = Normalisation {
            input_mean: vec![0.0; 3 + n],
            input_std: vec![1.0; 3 + n],
            ..norm.clone()
        };
        let position_only = PositionLoss {
            norm: &norm3,
            ..position_only
        };
        let mut g3 = Vec::new();
        let l3 = position_only.loss_and_gradient(&x3, &out, &mut g3);
        assert!(l0 > l3, "the orientation adds to the loss: {l0} vs {l3}");
        assert!(
            g.iter()
                .zip(&g3)
                .any(|(a, b)| (a - b).abs() > 1e-3 * a.abs().max(1.0))
        );
    }

    #[test]
    fn scaled_loss_gradient_matches_finite_differences() {
        // joints = q_in + s * (output * std + mean), s the error size the
        // inputs carry; the loss is measured relative to s.
        let (robot, x, out) = rows_near_solutions(OutputMode::Scaled, 2.0, 5);
        let n = robot.dof();
        let w = nik_infer::SCALED_POSE_FEATURES;
        let norm = Normalisation {
            input_mean: vec![0.0; w + n],
            input_std: vec![1.0; w + n],
            output_mean: vec![0.0; n],
            output_std: vec![2.0; n],
        };
        let pos = PositionLoss {
            robot: &robot,
            norm: &norm,
            mode: OutputMode::Scaled,
            target: Target::Pose,
            weight: 1.0,
            scale: 1.0,
        };
        check_against_finite_differences(&pos, &x, &out);
        // A row without an error (s = 0) adds nothing: its step is zero.
        let mut still = x[..w + n].to_vec();
        still[w - 1] = 0.0;
        let mut g0 = Vec::new();
        assert_eq!(pos.loss_and_gradient(&still, &out[..n], &mut g0), 0.0);
        assert!(g0.iter().all(|&v| v == 0.0));
    }
}
