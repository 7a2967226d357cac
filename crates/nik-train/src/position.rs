//! The loss on the tool position the predicted joints reach (nik's recipe):
//! `weight * |FK(q) - p|² / scale²` per row, averaged over the batch's rows.

use nik_infer::{Normalisation, OutputMode};
use nik_kinematics::{MAX_JOINTS, Robot};

/// Its gradient with respect to the network output is computed on the host
/// from the Jacobian (`2 weight J^T e / scale²`, chained through the output
/// standardisation), whichever engine runs the network.
pub(crate) struct PositionLoss<'a> {
    pub(crate) robot: &'a Robot,
    pub(crate) norm: &'a Normalisation,
    pub(crate) mode: OutputMode,
    pub(crate) weight: f64,
    /// Length that makes the position error comparable to a standardised
    /// joint error: the arm's reach times the mean output std.
    pub(crate) scale: f64,
}

impl PositionLoss<'_> {
    /// The loss of one row (normalised inputs `x`, network outputs `out`);
    /// adds `grad_scale * d loss / d out` into `grad`. A row whose joints
    /// have no forward kinematics (non-finite) contributes nothing.
    pub(crate) fn row(&self, x: &[f32], out: &[f32], grad: &mut [f32], grad_scale: f64) -> f64 {
        let n = out.len();
        let mut q = [0.0f64; MAX_JOINTS];
        let mut jac = [0.0f64; 3 * MAX_JOINTS];
        let input =
            |c: usize| x[c] as f64 * self.norm.input_std[c] as f64 + self.norm.input_mean[c] as f64;
        for j in 0..n {
            q[j] = out[j] as f64 * self.norm.output_std[j] as f64 + self.norm.output_mean[j] as f64;
            if self.mode == OutputMode::Residual {
                q[j] += input(3 + j);
            }
        }
        let Ok(p) = self.robot.fk_jacobian(&q[..n], &mut jac[..3 * n]) else {
            return 0.0;
        };
        let e = [p[0] - input(0), p[1] - input(1), p[2] - input(2)];
        let k = self.weight / (self.scale * self.scale);
        for (j, g) in grad.iter_mut().enumerate() {
            let dq = 2.0 * k * (0..3).map(|i| jac[i * n + j] * e[i]).sum::<f64>();
            *g += (grad_scale * dq * self.norm.output_std[j] as f64) as f32;
        }
        k * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    }

    /// Loss sum and `d loss_sum / d output` (into `grad`, resized) of the
    /// rows of `x` (normalised inputs) and `out` (outputs), row-major.
    pub(crate) fn loss_and_gradient(&self, x: &[f32], out: &[f32], grad: &mut Vec<f32>) -> f64 {
        let n = self.norm.output_mean.len();
        let inputs = 3 + n;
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
}
