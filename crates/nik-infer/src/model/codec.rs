//! The safetensors codec: a [`Model`] to and from the bytes of a model
//! file (docs/MODEL_FORMAT.md), through nik-fs for writes.

use std::collections::HashMap;
use std::path::Path;

use safetensors::{Dtype, SafeTensors, View};

use super::error::{invalid, tensor_err};
use super::json::parse_meta;
use super::validate::check_meta;
use super::{
    COLD_START_TENSOR, Dense, IN_MEMORY, METADATA_KEY, Model, ModelError, bias_name, weight_name,
};

impl Model {
    /// Validates, then writes the model file through nik-fs (atomically,
    /// fsynced; a path that is not a regular file is refused).
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let mut set = nik_fs::OutputSet::new();
        self.save_into(&mut set, path)?;
        set.commit()?;
        Ok(())
    }

    /// The model file staged into an output set (written when `set` is
    /// committed, with the command's other outputs, or not at all).
    pub fn save_into(&self, set: &mut nik_fs::OutputSet, path: &Path) -> Result<(), ModelError> {
        let bytes = self.encode(&path.display().to_string())?;
        Ok(set.stage(path, &bytes)?)
    }

    /// The model file's bytes (validated first).
    pub fn to_bytes(&self) -> Result<Vec<u8>, ModelError> {
        self.encode(IN_MEMORY)
    }

    fn encode(&self, path: &str) -> Result<Vec<u8>, ModelError> {
        self.check(path)?;
        let json = serde_json::to_string(&self.meta)
            .map_err(|e| invalid(path, "meta", format!("cannot serialise: {e}")))?;
        let mut tensors = Vec::with_capacity(2 * self.layers.len());
        for (k, layer) in self.layers.iter().enumerate() {
            tensors.push((
                weight_name(k),
                OwnedF32::new(vec![layer.outputs, layer.inputs], &layer.weight),
            ));
            tensors.push((
                bias_name(k),
                OwnedF32::new(vec![layer.outputs], &layer.bias),
            ));
        }
        if let Some(joints) = &self.cold_start_joints {
            let dof = self.meta.robot.dof();
            tensors.push((
                COLD_START_TENSOR.to_string(),
                OwnedF32::new(vec![joints.len() / dof.max(1), dof], joints),
            ));
        }
        let metadata = HashMap::from([(METADATA_KEY.to_string(), json)]);
        safetensors::serialize(tensors.iter().map(|(n, t)| (n.as_str(), t)), Some(metadata))
            .map_err(|e| ModelError::Format {
                path: path.to_string(),
                message: format!("cannot serialise: {e}"),
            })
    }

    /// Loads and fully validates a model file.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ModelError::Io {
            path: shown.clone(),
            source,
        })?;
        Model::from_bytes(&bytes, &shown)
    }

    /// Parses and validates a model file's bytes; `source` names it in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<Model, ModelError> {
        let path = source;
        let format = |message: String| ModelError::Format {
            path: path.to_string(),
            message,
        };
        if bytes.len() < 8 {
            return Err(format(format!(
                "the file is {} bytes, shorter than the 8-byte header length \
                 (truncated, or not a model file)",
                bytes.len()
            )));
        }
        let (_, header) = SafeTensors::read_metadata(bytes)
            .map_err(|e| format(format!("{e} (truncated or corrupt file?)")))?;
        let tensors = SafeTensors::deserialize(bytes)
            .map_err(|e| format(format!("{e} (truncated or corrupt file?)")))?;
        let json = header
            .metadata()
            .as_ref()
            .and_then(|m| m.get(METADATA_KEY))
            .ok_or_else(|| ModelError::Metadata {
                path: path.to_string(),
                message: format!(
                    "no `{METADATA_KEY}` entry in the safetensors __metadata__ \
                     (not a nik model file)"
                ),
            })?;
        let meta = parse_meta(json, path)?;
        check_meta(&meta, path)?;

        let n_layers = meta.layer_sizes.len() - 1;
        let mut expected: Vec<String> = (0..n_layers)
            .flat_map(|k| [weight_name(k), bias_name(k)])
            .collect();
        if meta.cold_start.is_some() {
            expected.push(COLD_START_TENSOR.to_string());
        }
        let mut present = tensors.names();
        present.sort();
        if let Some(extra) = present.iter().find(|n| !expected.iter().any(|e| e == *n)) {
            return Err(tensor_err(
                path,
                *extra,
                format!(
                    "unexpected tensor (layer_sizes {:?} needs exactly layers.0 .. layers.{}{})",
                    meta.layer_sizes,
                    n_layers - 1,
                    if meta.cold_start.is_some() {
                        ", and the cold_start field its table"
                    } else {
                        "; a cold-start table needs the cold_start field"
                    }
                ),
            ));
        }
        let mut layers = Vec::with_capacity(n_layers);
        for k in 0..n_layers {
            let (inputs, outputs) = (meta.layer_sizes[k], meta.layer_sizes[k + 1]);
            let weight = read_f32(&tensors, &weight_name(k), &[outputs, inputs], path)?;
            let bias = read_f32(&tensors, &bias_name(k), &[outputs], path)?;
            layers.push(Dense {
                inputs,
                outputs,
                weight,
                bias,
            });
        }
        let cold_start_joints = match &meta.cold_start {
            Some(cold) => Some(read_f32(
                &tensors,
                COLD_START_TENSOR,
                &[cold.rows, meta.robot.dof()],
                path,
            )?),
            None => None,
        };
        let model = Model {
            meta,
            layers,
            cold_start_joints,
        };
        model.check(path)?;
        Ok(model)
    }
}

fn read_f32(
    tensors: &SafeTensors<'_>,
    name: &str,
    shape: &[usize],
    path: &str,
) -> Result<Vec<f32>, ModelError> {
    let view = tensors
        .tensor(name)
        .map_err(|_| tensor_err(path, name, "missing"))?;
    if view.dtype() != Dtype::F32 {
        return Err(tensor_err(
            path,
            name,
            format!("has dtype {:?}, expected F32", view.dtype()),
        ));
    }
    if view.shape() != shape {
        return Err(tensor_err(
            path,
            name,
            format!(
                "has shape {:?}, expected {shape:?} (from layer_sizes, or cold_start.rows)",
                view.shape()
            ),
        ));
    }
    let data = view.data();
    // The safetensors parser has checked that the byte length matches the
    // shape, so this is exact.
    Ok(data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

/// An owned F32 tensor for the safetensors writer.
struct OwnedF32 {
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

impl OwnedF32 {
    fn new(shape: Vec<usize>, values: &[f32]) -> OwnedF32 {
        OwnedF32 {
            shape,
            bytes: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }
}

impl View for &OwnedF32 {
    fn dtype(&self) -> Dtype {
        Dtype::F32
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> std::borrow::Cow<'_, [u8]> {
        std::borrow::Cow::Borrowed(&self.bytes)
    }
    fn data_len(&self) -> usize {
        self.bytes.len()
    }
}
