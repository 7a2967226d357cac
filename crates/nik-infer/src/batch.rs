//! A model run on many rows at once (`nik predict`): the batch forward
//! pass over the rayon pool, each answer clamped to the joint limits, and
//! the position error its joints reach.

use std::time::Instant;

use nik_kinematics::{IkError, distance};

use crate::{Model, Network};

/// The answers of a model for a batch of rows (see [`predict_rows`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Predictions {
    /// Joints per row, `dof` values each, clamped to the model's robot's limits.
    pub joints: Vec<f64>,
    /// `|FK(joints) - (x, y, z)|` per row, m.
    pub errors_m: Vec<f64>,
    /// Wall time of the forward pass alone, s.
    pub forward_seconds: f64,
    dof: usize,
}

/// Rows that are not rows of the model's inputs.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// The rows are narrower than the inputs `x, y, z, q_in` or not whole.
    #[error(
        "rows of {width} values cannot hold the model's {needed} inputs (x, y, z and {dof} joints), \
         or {len} values are not whole rows"
    )]
    Shape {
        width: usize,
        needed: usize,
        dof: usize,
        len: usize,
    },
    /// The forward kinematics of an answer failed.
    #[error(transparent)]
    Kinematics(#[from] IkError),
}

/// Runs `model` on every row of `rows` (row-major, `width` values a row,
/// the first `3 + dof` of them the inputs `x, y, z, q_in`, as in a SPEC 2
/// dataset): the network's joints, clamped to the limits of the model's
/// robot, and the distance from the tool position they reach to `(x, y, z)`.
pub fn predict_rows(
    model: &Model,
    rows: &[f64],
    width: usize,
) -> Result<Predictions, PredictError> {
    let robot = model.robot();
    let n = robot.dof();
    let needed = 3 + n;
    if width < needed || !rows.len().is_multiple_of(width) {
        return Err(PredictError::Shape {
            width,
            needed,
            dof: n,
            len: rows.len(),
        });
    }
    let count = rows.len() / width;
    let inputs: Vec<f32> = rows
        .chunks_exact(width)
        .flat_map(|r| r[..needed].iter().map(|&v| v as f32))
        .collect();
    let mut outputs = vec![0f32; count * n];
    let net = Network::new(model);
    let start = Instant::now();
    net.forward_batch(&inputs, &mut outputs);
    let forward_seconds = start.elapsed().as_secs_f64();
    let mut joints = Vec::with_capacity(count * n);
    let mut errors_m = Vec::with_capacity(count);
    let mut q = vec![0.0; n];
    for (row, out) in rows.chunks_exact(width).zip(outputs.chunks_exact(n)) {
        for (qi, &o) in q.iter_mut().zip(out) {
            *qi = o as f64;
        }
        robot.clamp(&mut q);
        let p = robot.fk(&q)?;
        errors_m.push(distance(p, [row[0], row[1], row[2]]));
        joints.extend_from_slice(&q);
    }
    Ok(Predictions {
        joints,
        errors_m,
        forward_seconds,
        dof: n,
    })
}

impl Predictions {
    /// Rows answered.
    pub fn rows(&self) -> usize {
        self.errors_m.len()
    }

    /// The mean of [`Predictions::errors_m`], m (NaN for no rows).
    pub fn mean_error_m(&self) -> f64 {
        self.errors_m.iter().sum::<f64>() / self.rows() as f64
    }

    /// The names of the columns [`Predictions::append_to`] adds:
    /// `q1_pred..qn_pred, err_m`.
    pub fn column_names(&self) -> Vec<String> {
        let mut names: Vec<String> = (1..=self.dof).map(|j| format!("q{j}_pred")).collect();
        names.push("err_m".into());
        names
    }

    /// `rows` (the rows predicted, `width` values each) with each row's
    /// joints and error appended, row-major.
    pub fn append_to(&self, rows: &[f64], width: usize) -> Vec<f64> {
        let mut table = Vec::with_capacity(self.rows() * (width + self.dof + 1));
        for ((row, q), err) in rows
            .chunks_exact(width)
            .zip(self.joints.chunks_exact(self.dof))
            .zip(&self.errors_m)
        {
            table.extend_from_slice(row);
            table.extend_from_slice(q);
            table.push(*err);
        }
        table
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::random_model;
    use crate::{Activation, OutputMode};

    /// Rows of a SPEC 2 dataset's shape: x, y, z, q_in, q (the target
    /// joints are not inputs).
    fn rows(robot: &nik_kinematics::Robot, count: usize) -> Vec<f64> {
        let n = robot.dof();
        let mut out = Vec::new();
        for k in 0..count {
            let q: Vec<f64> = robot
                .limits()
                .map(|(lo, hi)| lo + (hi - lo) * (k as f64 + 0.5) / count as f64)
                .collect();
            out.extend(robot.fk(&q).unwrap());
            out.extend(q.iter().map(|v| v + 0.01));
            out.extend(&q);
            assert_eq!(out.len(), (k + 1) * (3 + 2 * n));
        }
        out
    }

    #[test]
    fn answers_are_clamped_and_their_errors_measured() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let model = random_model(&robot, &[8, 8], Activation::Tanh, OutputMode::Residual, 3);
        let width = 3 + 2 * robot.dof();
        let data = rows(&robot, 40);
        let p = predict_rows(&model, &data, width).unwrap();
        assert_eq!(p.rows(), 40);
        assert_eq!(p.joints.len(), 40 * robot.dof());
        for (row, (q, &err)) in data
            .chunks_exact(width)
            .zip(p.joints.chunks_exact(robot.dof()).zip(&p.errors_m))
        {
            assert!(robot.limit_violation(q, 0.0).is_none(), "{q:?}");
            assert_eq!(
                err,
                distance(robot.fk(q).unwrap(), [row[0], row[1], row[2]])
            );
        }
        let mean = p.errors_m.iter().sum::<f64>() / 40.0;
        assert_eq!(p.mean_error_m(), mean);
        // The single-query engine gives the same joints as the batch.
        let net = Network::new(&model);
        let first: Vec<f32> = data[..3 + robot.dof()].iter().map(|&v| v as f32).collect();
        let mut out = vec![0f32; robot.dof()];
        net.forward_batch_single_thread(&first, &mut out);
        let mut q: Vec<f64> = out.iter().map(|&v| v as f64).collect();
        robot.clamp(&mut q);
        assert_eq!(q, p.joints[..robot.dof()]);

        let table = p.append_to(&data, width);
        let w = width + robot.dof() + 1;
        assert_eq!(table.len(), 40 * w);
        assert_eq!(table[..width], data[..width]);
        assert_eq!(table[w - 1], p.errors_m[0]);
        assert_eq!(p.column_names(), ["q1_pred", "q2_pred", "q3_pred", "err_m"]);
    }

    #[test]
    fn rows_narrower_than_the_inputs_are_refused() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let model = random_model(&robot, &[4], Activation::Relu, OutputMode::Absolute, 0);
        assert!(matches!(
            predict_rows(&model, &[0.0; 10], 5),
            Err(PredictError::Shape { needed: 6, .. })
        ));
        assert!(matches!(
            predict_rows(&model, &[0.0; 13], 6),
            Err(PredictError::Shape { .. })
        ));
        assert_eq!(predict_rows(&model, &[], 6).unwrap().rows(), 0);
    }
}
