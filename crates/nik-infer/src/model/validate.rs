//! Validation: everything a model must satisfy, checked on every load and
//! before every write.

use nik_kinematics::LIMIT_SLACK_RAD;

use super::error::{invalid, newer_format, tensor_err};
use super::vocab::{OutputMode, Target};
use super::{
    COLD_START_TENSOR, FORMAT_VERSION, IN_MEMORY, Model, ModelError, ModelMeta,
    OLDEST_FORMAT_VERSION, bias_name, weight_name,
};

impl Model {
    /// Checks that the layers chain, their sizes match `layer_sizes` and the
    /// robot, every value is finite and every std is positive.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.check(IN_MEMORY)
    }

    pub(crate) fn check(&self, path: &str) -> Result<(), ModelError> {
        check_meta(&self.meta, path)?;
        let sizes = &self.meta.layer_sizes;
        if self.layers.len() != sizes.len() - 1 {
            return Err(invalid(
                path,
                "layer_sizes",
                format!(
                    "{sizes:?} describes {} layers but the model has {}",
                    sizes.len() - 1,
                    self.layers.len()
                ),
            ));
        }
        for (k, layer) in self.layers.iter().enumerate() {
            let (want_in, want_out) = (sizes[k], sizes[k + 1]);
            let w = weight_name(k);
            if layer.inputs != want_in || layer.outputs != want_out {
                return Err(tensor_err(
                    path,
                    w,
                    format!(
                        "layer is {} -> {} but layer_sizes {sizes:?} says {want_in} -> {want_out}",
                        layer.inputs, layer.outputs
                    ),
                ));
            }
            if Some(layer.weight.len()) != want_in.checked_mul(want_out) {
                return Err(tensor_err(
                    path,
                    w,
                    format!(
                        "has {} values, expected {want_out} x {want_in}",
                        layer.weight.len()
                    ),
                ));
            }
            if layer.bias.len() != want_out {
                return Err(tensor_err(
                    path,
                    bias_name(k),
                    format!("has {} values, expected {want_out}", layer.bias.len()),
                ));
            }
            if let Some(i) = layer.weight.iter().position(|v| !v.is_finite()) {
                return Err(tensor_err(
                    path,
                    w,
                    format!(
                        "value [{}, {}] is {} (weights must be finite)",
                        i / want_in,
                        i % want_in,
                        layer.weight[i]
                    ),
                ));
            }
            if let Some(i) = layer.bias.iter().position(|v| !v.is_finite()) {
                return Err(tensor_err(
                    path,
                    bias_name(k),
                    format!("value [{i}] is {} (biases must be finite)", layer.bias[i]),
                ));
            }
        }
        self.check_cold_start(path)
    }

    /// The table and its `cold_start` field agree; every joint is finite and
    /// inside the robot's limits.
    fn check_cold_start(&self, path: &str) -> Result<(), ModelError> {
        let dof = self.meta.robot.dof();
        match (&self.meta.cold_start, &self.cold_start_joints) {
            (None, None) => Ok(()),
            (Some(_), None) => Err(tensor_err(
                path,
                COLD_START_TENSOR,
                "missing (the cold_start field names a table)",
            )),
            (None, Some(_)) => Err(invalid(
                path,
                "cold_start",
                "missing (the model holds a cold-start table)",
            )),
            (Some(meta), Some(joints)) => {
                if meta.rows == 0 || Some(joints.len()) != meta.rows.checked_mul(dof) {
                    return Err(tensor_err(
                        path,
                        COLD_START_TENSOR,
                        format!(
                            "has {} values, expected cold_start.rows {} x {dof} joints (at least one row)",
                            joints.len(),
                            meta.rows
                        ),
                    ));
                }
                if let Some(i) = joints.iter().position(|v| !v.is_finite()) {
                    return Err(tensor_err(
                        path,
                        COLD_START_TENSOR,
                        format!(
                            "value [{}, {}] is {} (joints must be finite)",
                            i / dof,
                            i % dof,
                            joints[i]
                        ),
                    ));
                }
                // The table's rows are starts of the solver: joints the
                // arm cannot take (another arm's table, a damaged file)
                // are refused, f32 rounding at a limit allowed.
                let robot = &self.meta.robot;
                for (i, &v) in joints.iter().enumerate() {
                    let (row, j) = (i / dof, i % dof);
                    let (lo, hi) = robot.limit(j);
                    let slack = LIMIT_SLACK_RAD.max(lo.abs().max(hi.abs()) * f32::EPSILON as f64);
                    let v = v as f64;
                    if !(lo - slack..=hi + slack).contains(&v) {
                        return Err(tensor_err(
                            path,
                            COLD_START_TENSOR,
                            format!(
                                "value [{row}, {j}] (row {row}, joint {} `{}`) is {v:e}, outside \
                                 the joint's limits [{lo}, {hi}] of robot `{}`",
                                j + 1,
                                robot.joint_names()[j],
                                robot.name()
                            ),
                        ));
                    }
                }
                if !(0.0..=1.0).contains(&meta.held_out_success) {
                    return Err(invalid(
                        path,
                        "cold_start.held_out_success",
                        format!("{} is not a share in [0, 1]", meta.held_out_success),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// The first field of `meta` that format 1 lacks (see the model module's
/// doc), as the file names it; `None` when the metadata is all format 1.
pub(crate) fn format_2_field(meta: &ModelMeta) -> Option<&'static str> {
    let orientation = meta.metrics.as_ref().is_some_and(|m| {
        m.val_orientation_error_deg_max.is_some() || m.val_orientation_error_deg_mean.is_some()
    });
    [
        (meta.target != Target::Position, "target"),
        (meta.output_mode == OutputMode::Scaled, "output_mode"),
        (meta.cold_start.is_some(), "cold_start"),
        (meta.urdf_sha256.is_some(), "urdf_sha256"),
        (orientation, "metrics.val_orientation_error_deg_mean"),
    ]
    .into_iter()
    .find_map(|(present, field)| present.then_some(field))
}

/// The checks that need only the metadata.
pub(crate) fn check_meta(meta: &ModelMeta, path: &str) -> Result<(), ModelError> {
    if meta.format_version > FORMAT_VERSION {
        let writer = format!("nik {}", meta.nik_version);
        return Err(newer_format(path, meta.format_version.into(), writer));
    }
    if meta.format_version < OLDEST_FORMAT_VERSION {
        return Err(invalid(
            path,
            "format_version",
            format!(
                "{} is not a model format version (this nik reads formats \
                 {OLDEST_FORMAT_VERSION}–{FORMAT_VERSION})",
                meta.format_version
            ),
        ));
    }
    // A file's format-1 label on format-2 fields was corrected when it was
    // read (parse_meta); a model built in memory that says format 1 must
    // not write a file an older nik would refuse field by field.
    if meta.format_version == 1
        && let Some(field) = format_2_field(meta)
    {
        return Err(invalid(
            path,
            field,
            "is part of format 2 but format_version says 1 (set it to 2)",
        ));
    }
    let dof = meta.robot.dof();
    let sizes = &meta.layer_sizes;
    if sizes.len() < 2 {
        return Err(invalid(
            path,
            "layer_sizes",
            format!("{sizes:?} needs at least an input and an output size"),
        ));
    }
    if let Some(k) = sizes.iter().position(|&s| s == 0) {
        return Err(invalid(
            path,
            format!("layer_sizes[{k}]"),
            format!("{sizes:?}: a layer cannot have zero units"),
        ));
    }
    if let Some(hash) = &meta.urdf_sha256
        && !(hash.len() == 64 && hash.bytes().all(|b| b.is_ascii_hexdigit()))
    {
        return Err(invalid(
            path,
            "urdf_sha256",
            format!("{hash:?} is not a SHA-256 (64 hexadecimal digits)"),
        ));
    }
    if meta.output_mode == OutputMode::Scaled && meta.target == Target::Position {
        return Err(invalid(
            path,
            "output_mode",
            "`scaled` outputs need a pose network (its inputs carry the size of the tool's \
             error); this one's target is `position`"
                .to_string(),
        ));
    }
    let width = meta.target.width(meta.output_mode);
    if sizes[0] != width + dof {
        let encoding = meta.target.encoding(meta.output_mode);
        return Err(invalid(
            path,
            "layer_sizes[0]",
            format!(
                "{sizes:?}: the network takes {} inputs but robot `{}` has {dof} joints, \
                 so a {} network needs {width} + {dof} = {} ({encoding})",
                sizes[0],
                meta.robot.name(),
                meta.target,
                width + dof
            ),
        ));
    }
    if sizes[sizes.len() - 1] != dof {
        return Err(invalid(
            path,
            format!("layer_sizes[{}]", sizes.len() - 1),
            format!(
                "{sizes:?}: the network outputs {} joints but robot `{}` has {dof}",
                sizes[sizes.len() - 1],
                meta.robot.name()
            ),
        ));
    }
    let norm = &meta.normalisation;
    for (name, values, want, is_std) in [
        ("input_mean", &norm.input_mean, width + dof, false),
        ("input_std", &norm.input_std, width + dof, true),
        ("output_mean", &norm.output_mean, dof, false),
        ("output_std", &norm.output_std, dof, true),
    ] {
        if values.len() != want {
            return Err(invalid(
                path,
                format!("normalisation.{name}"),
                format!("has {} values, expected {want}", values.len()),
            ));
        }
        for (i, &v) in values.iter().enumerate() {
            if !v.is_finite() || (is_std && v <= 0.0) {
                return Err(invalid(
                    path,
                    format!("normalisation.{name}[{i}]"),
                    if is_std {
                        format!("{v}: a standard deviation must be finite and > 0")
                    } else {
                        format!("{v} is not finite")
                    },
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::model::ColdStartMeta;
    use crate::testing::random_model;
    use crate::{Activation, OutputMode};

    #[test]
    fn cold_start_joints_outside_the_limits_are_refused_by_row_and_joint() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let mut model = random_model(&robot, &[4], Activation::Tanh, OutputMode::Residual, 1);
        model.meta.cold_start = Some(ColdStartMeta {
            rows: 2,
            seed: 0,
            held_out_success: 0.5,
        });
        // Each row a joint vector inside the limits; a limit itself (in
        // f32) is inside.
        let (lo, hi) = robot.limit(2);
        let good = vec![0.1, 1.0, lo as f32, 0.0, 1.2, hi as f32];
        model.cold_start_joints = Some(good.clone());
        model.validate().unwrap();
        for (at, v) in [
            (4, 1e30f32),
            (2, (lo - 0.01) as f32),
            (5, (hi + 0.01) as f32),
        ] {
            let mut bad = model.clone();
            bad.cold_start_joints.as_mut().unwrap()[at] = v;
            let e = bad.validate().unwrap_err().to_string();
            let (row, joint) = (at / 3, at % 3);
            assert!(
                e.contains("cold_start.joints")
                    && e.contains(&format!("row {row}, joint {}", joint + 1))
                    && e.contains("outside the joint's limits"),
                "{e}"
            );
        }
    }
}
