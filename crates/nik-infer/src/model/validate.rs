//! Validation: everything a model must satisfy, checked on every load and
//! before every write.

use super::error::{invalid, tensor_err};
use super::{FORMAT_VERSION, IN_MEMORY, Model, ModelError, ModelMeta, bias_name, weight_name};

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
        Ok(())
    }
}

/// The checks that need only the metadata.
pub(crate) fn check_meta(meta: &ModelMeta, path: &str) -> Result<(), ModelError> {
    if meta.format_version > FORMAT_VERSION {
        return Err(ModelError::NewerFormat {
            path: path.to_string(),
            found: meta.format_version as u64,
            supported: FORMAT_VERSION,
            writer: format!("nik {}", meta.nik_version),
        });
    }
    if meta.format_version != FORMAT_VERSION {
        return Err(invalid(
            path,
            "format_version",
            format!(
                "{} is not a model format version (this nik reads {FORMAT_VERSION})",
                meta.format_version
            ),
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
    if sizes[0] != 3 + dof {
        return Err(invalid(
            path,
            "layer_sizes[0]",
            format!(
                "{sizes:?}: the network takes {} inputs but robot `{}` has {dof} joints, \
                 so it needs 3 + {dof} = {} (x, y, z, q_in...)",
                sizes[0],
                meta.robot.name(),
                3 + dof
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
        ("input_mean", &norm.input_mean, 3 + dof, false),
        ("input_std", &norm.input_std, 3 + dof, true),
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
