//! The validation pass of every epoch: loss, joint error in radians and,
//! for the final model, the predicted joints.

use nik_data::Dataset;
use nik_infer::OutputMode;

use crate::config::TrainConfig;
use crate::cpu::{CpuMlp, Workspace, loss_gradient};
use crate::rows::Prepared;

/// Rows of the validation set in which errors are computed at once.
pub(crate) const EVAL_CHUNK: usize = 4096;

/// Validation: loss (standardised), joint MAE (rad) and, for the final
/// model, the predicted joints (de-normalised, f64, row-major).
pub(crate) struct Evaluation {
    pub loss: f64,
    pub mae_rad: f64,
    pub joints: Option<Vec<f64>>,
}

pub(crate) fn evaluate(
    model: &CpuMlp,
    ws: &mut Workspace,
    prep: &Prepared,
    data: &Dataset,
    cfg: &TrainConfig,
    keep_joints: bool,
) -> Evaluation {
    let (inputs, dof) = (prep.inputs, prep.dof);
    let n = prep.val_rows.len();
    let mut loss_total = 0.0;
    let mut abs_total = 0.0;
    let mut joints = keep_joints.then(|| Vec::with_capacity(n * dof));
    let mut scratch = vec![0.0f32; ws.max_rows() * dof];
    let norm = &prep.norm;
    let mut start = 0;
    while start < n {
        let end = (start + ws.max_rows()).min(n);
        let rows = end - start;
        let pred = model.forward(
            ws,
            cfg.activation,
            &prep.val_x[start * inputs..end * inputs],
            rows,
        );
        let y = &prep.val_y[start * dof..end * dof];
        loss_total += loss_gradient(cfg.loss, pred, y, 1.0, &mut scratch[..rows * dof]);
        for (k, &row) in prep.val_rows[start..end].iter().enumerate() {
            let (q_in, q_true) = (data.inputs(row), data.targets(row));
            // A scaled network's error size: the input before q_in.
            let size = prep.raw_input(
                &prep.val_x[(start + k) * inputs..][..inputs],
                inputs - dof - 1,
            );
            for j in 0..dof {
                let step = pred[k * dof + j] as f64 * norm.output_std[j] as f64
                    + norm.output_mean[j] as f64;
                let q = match cfg.output_mode {
                    OutputMode::Absolute => step,
                    OutputMode::Residual => q_in[j] + step,
                    OutputMode::Scaled => q_in[j] + step * size,
                };
                abs_total += (q - q_true[j]).abs();
                if let Some(js) = joints.as_mut() {
                    js.push(q);
                }
            }
        }
        start = end;
    }
    let elements = (n * dof) as f64;
    Evaluation {
        loss: loss_total / elements,
        mae_rad: abs_total / elements,
        joints,
    }
}
