//! A model run on many rows at once (`nik predict`): the batch forward
//! pass over the rayon pool, each answer clamped to the joint limits, and
//! the position (and, for a pose network, orientation) error its joints
//! reach.

use std::time::Instant;

use nik_kinematics::{IkError, Pose, distance, transform::angle_between};

use crate::model::{SCALED_POSE_FEATURES, Target, encode_pose};
use crate::{Model, Network};

/// The answers of a model for a batch of rows (see [`predict_rows`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Predictions {
    /// Joints per row, `dof` values each, clamped to the model's robot's limits.
    pub joints: Vec<f64>,
    /// `|FK(joints) - (x, y, z)|` per row, m.
    pub errors_m: Vec<f64>,
    /// The angle between the tool orientation the joints reach and the
    /// row's, rad, per row; `None` for position rows.
    pub errors_rad: Option<Vec<f64>>,
    /// Wall time of the forward pass alone, s.
    pub forward_seconds: f64,
    dof: usize,
}

/// Rows that are not rows of the model's inputs.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// The rows are narrower than the model's inputs or not whole.
    #[error(
        "rows of {width} values cannot hold the model's {needed} inputs ({inputs}), or {len} \
         values are not whole rows"
    )]
    Shape {
        width: usize,
        needed: usize,
        inputs: String,
        len: usize,
    },
    /// The rows are targets of the other kind than the network's.
    #[error(
        "the model is a {model} network: it needs {model} rows ({wants}), but these rows are \
         {rows} targets"
    )]
    Target {
        model: Target,
        rows: Target,
        wants: &'static str,
    },
    /// A row's quaternion is no rotation, or the forward kinematics of
    /// its joints or of an answer failed.
    #[error("row {row}: {source}")]
    Kinematics {
        row: usize,
        #[source]
        source: IkError,
    },
}

/// What rows of `target` hold before the joints, in words.
fn row_layout(target: Target) -> &'static str {
    match target {
        Target::Position => "x, y, z, q1_in...",
        Target::Pose => "x, y, z, qx, qy, qz, qw, q1_in...",
    }
}

/// Runs `model` on every row of `rows` (row-major, `width` values a row,
/// as in a SPEC 2 dataset: `x, y, z`, for `Target::Pose` rows then `qx,
/// qy, qz, qw`, then `q_in`; further values are ignored): the network's
/// joints, clamped to the limits of the model's robot, and the errors of
/// the tool pose they reach. `rows_target` says which kind the rows are;
/// it must be the network's. A pose network's inputs are built as in
/// training ([`encode_pose`] of the row's pose and FK of its `q_in`); one
/// pass of the network, not the solver's repeated passes.
pub fn predict_rows(
    model: &Model,
    rows: &[f64],
    width: usize,
    rows_target: Target,
) -> Result<Predictions, PredictError> {
    let robot = model.robot();
    let n = robot.dof();
    if rows_target != model.target() {
        return Err(PredictError::Target {
            model: model.target(),
            rows: rows_target,
            wants: row_layout(model.target()),
        });
    }
    let target_width = match rows_target {
        Target::Position => 3,
        Target::Pose => 7,
    };
    let needed = target_width + n;
    if width < needed || !rows.len().is_multiple_of(width) {
        return Err(PredictError::Shape {
            width,
            needed,
            inputs: row_layout(rows_target).replace("q1_in...", &format!("{n} joints")),
            len: rows.len(),
        });
    }
    let count = rows.len() / width;
    let kin = |row: usize| move |source: IkError| PredictError::Kinematics { row, source };
    // The target poses (pose rows), kept for the orientation errors.
    let mut poses = Vec::new();
    let mut inputs: Vec<f32> = Vec::with_capacity(count * model.inputs());
    let mut features = [0.0; SCALED_POSE_FEATURES];
    for (k, r) in rows.chunks_exact(width).enumerate() {
        let q_in = &r[target_width..needed];
        match rows_target {
            Target::Position => inputs.extend(r[..3].iter().map(|&v| v as f32)),
            Target::Pose => {
                let pose = Pose::from_quaternion([r[0], r[1], r[2]], [r[3], r[4], r[5], r[6]])
                    .map_err(kin(k))?;
                let reached = robot.fk_pose(q_in).map_err(kin(k))?;
                let w = encode_pose(&pose, &reached, model.meta.output_mode, &mut features);
                inputs.extend(features[..w].iter().map(|&v| v as f32));
                poses.push(pose);
            }
        }
        inputs.extend(q_in.iter().map(|&v| v as f32));
    }
    let mut outputs = vec![0f32; count * n];
    let net = Network::new(model);
    let start = Instant::now();
    net.forward_batch(&inputs, &mut outputs);
    let forward_seconds = start.elapsed().as_secs_f64();
    let mut joints = Vec::with_capacity(count * n);
    let mut errors_m = Vec::with_capacity(count);
    let mut errors_rad = (rows_target == Target::Pose).then(|| Vec::with_capacity(count));
    let mut q = vec![0.0; n];
    for (k, (row, out)) in rows
        .chunks_exact(width)
        .zip(outputs.chunks_exact(n))
        .enumerate()
    {
        for (qi, &o) in q.iter_mut().zip(out) {
            *qi = o as f64;
        }
        robot.clamp(&mut q);
        let reached = robot.fk_pose(&q).map_err(kin(k))?;
        errors_m.push(distance(reached.translation, [row[0], row[1], row[2]]));
        if let Some(e) = &mut errors_rad {
            e.push(angle_between(&poses[k].rotation, &reached.rotation));
        }
        joints.extend_from_slice(&q);
    }
    Ok(Predictions {
        joints,
        errors_m,
        errors_rad,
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
    /// `q1_pred..qn_pred, err_m`, and `err_rad` for pose rows.
    pub fn column_names(&self) -> Vec<String> {
        let mut names: Vec<String> = (1..=self.dof).map(|j| format!("q{j}_pred")).collect();
        names.push("err_m".into());
        if self.errors_rad.is_some() {
            names.push("err_rad".into());
        }
        names
    }

    /// The mean of [`Predictions::errors_rad`], rad (`None` for position
    /// rows, NaN for no rows).
    pub fn mean_error_rad(&self) -> Option<f64> {
        let e = self.errors_rad.as_ref()?;
        Some(e.iter().sum::<f64>() / e.len() as f64)
    }

    /// `rows` (the rows predicted, `width` values each) with each row's
    /// joints and errors appended, row-major.
    pub fn append_to(&self, rows: &[f64], width: usize) -> Vec<f64> {
        let extra = self.column_names().len();
        let mut table = Vec::with_capacity(self.rows() * (width + extra));
        for (k, ((row, q), err)) in rows
            .chunks_exact(width)
            .zip(self.joints.chunks_exact(self.dof))
            .zip(&self.errors_m)
            .enumerate()
        {
            table.extend_from_slice(row);
            table.extend_from_slice(q);
            table.push(*err);
            if let Some(e) = &self.errors_rad {
                table.push(e[k]);
            }
        }
        table
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{random_model, random_model_for};
    use crate::{Activation, NetSolver, OutputMode};
    use nik_kinematics::Solver;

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
        let p = predict_rows(&model, &data, width, Target::Position).unwrap();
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
            predict_rows(&model, &[0.0; 10], 5, Target::Position),
            Err(PredictError::Shape { needed: 6, .. })
        ));
        assert!(matches!(
            predict_rows(&model, &[0.0; 13], 6, Target::Position),
            Err(PredictError::Shape { .. })
        ));
        assert_eq!(
            predict_rows(&model, &[], 6, Target::Position)
                .unwrap()
                .rows(),
            0
        );
    }

    fn six_axis() -> nik_kinematics::Robot {
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
        nik_kinematics::Robot::from_urdf_file(std::path::Path::new(urdf), None, None).unwrap()
    }

    #[test]
    fn a_pose_network_predicts_pose_rows_as_its_solver_does_one_pass() {
        let robot = six_axis();
        let n = robot.dof();
        for mode in [OutputMode::Residual, OutputMode::Scaled] {
            let model = random_model_for(&robot, Target::Pose, &[16], Activation::Tanh, mode, 2);
            // Rows of a pose dataset: x, y, z, qx, qy, qz, qw, q_in, q.
            let (mut data, mut poses) = (Vec::new(), Vec::new());
            for k in 0..20 {
                let q: Vec<f64> = robot
                    .limits()
                    .map(|(lo, hi)| lo + (hi - lo) * (k as f64 + 0.5) / 20.0)
                    .collect();
                let reached = robot.fk_pose(&q).unwrap();
                data.extend(reached.translation);
                data.extend(reached.quaternion());
                // The pose the row's numbers describe, bit for bit.
                let pose =
                    Pose::from_quaternion(reached.translation, reached.quaternion()).unwrap();
                data.extend(q.iter().map(|v| v + 0.01));
                data.extend(&q);
                poses.push(pose);
            }
            let width = 7 + 2 * n;
            let p = predict_rows(&model, &data, width, Target::Pose).unwrap();
            assert_eq!(p.rows(), 20);
            // The oracle: the solver's network alone (one pass), and FK.
            let mut net = NetSolver::new(&model, 0).with_passes(1);
            let mut out = vec![0.0; n];
            for (k, row) in data.chunks_exact(width).enumerate() {
                net.solve_pose_into(&poses[k], &row[7..7 + n], &mut out)
                    .unwrap();
                assert_eq!(out, p.joints[k * n..(k + 1) * n], "{mode} row {k}");
                let reached = robot.fk_pose(&out).unwrap();
                let rad = angle_between(&poses[k].rotation, &reached.rotation);
                assert_eq!(p.errors_rad.as_ref().unwrap()[k], rad);
                assert_eq!(
                    p.errors_m[k],
                    distance(reached.translation, poses[k].translation)
                );
            }
            assert_eq!(p.column_names().last().unwrap(), "err_rad");
            assert_eq!(p.append_to(&data, width).len(), 20 * (width + n + 2));
        }
    }

    #[test]
    fn rows_of_the_other_kind_of_target_are_refused_by_name() {
        let robot = six_axis();
        let pose = random_model_for(
            &robot,
            Target::Pose,
            &[4],
            Activation::Relu,
            OutputMode::Scaled,
            0,
        );
        let e = predict_rows(&pose, &[0.0; 15], 15, Target::Position).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("a pose network")
                && text.contains("qx, qy, qz, qw")
                && text.contains("position targets"),
            "{text}"
        );
        let position = random_model(&robot, &[4], Activation::Relu, OutputMode::Absolute, 0);
        let e = predict_rows(&position, &[0.0; 19], 19, Target::Pose).unwrap_err();
        assert!(e.to_string().contains("a position network"), "{e}");
        // A zero quaternion: the row named, no panic.
        let mut row = vec![0.0; 19];
        row[0] = 0.3;
        let e = predict_rows(&pose, &row, 19, Target::Pose).unwrap_err();
        assert!(e.to_string().starts_with("row 0: "), "{e}");
    }
}
