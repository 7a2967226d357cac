//! The nik model file: the contract between the trainer (writer) and this
//! crate (owner, reader and writer). See `docs/MODEL_FORMAT.md`.
//!
//! On disk a model is one safetensors file (conventional extension
//! `.nikm`): F32 little-endian tensors `layers.{k}.weight` `[outputs, inputs]`
//! and `layers.{k}.bias` `[outputs]`, and a `__metadata__` entry `"nik"`
//! holding the JSON of [`ModelMeta`]. Loading checks everything and every
//! error names the file and the tensor or field at fault.

use std::collections::HashMap;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

use nik_kinematics::Robot;
use safetensors::{Dtype, SafeTensors, View};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The model-file format version this nik writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Conventional file extension of model files (any name is accepted).
pub const MODEL_EXTENSION: &str = "nikm";
/// The safetensors `__metadata__` key holding the JSON of [`ModelMeta`].
pub const METADATA_KEY: &str = "nik";

/// The source name used in errors of models that are not (yet) files.
const IN_MEMORY: &str = "<in-memory model>";

/// Hidden-layer activation; the last layer is always linear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    Relu,
    Tanh,
    /// `swish(x) = x * sigmoid(x)`.
    Swish,
    Sigmoid,
}

impl Activation {
    pub const ALL: [Activation; 4] = [
        Activation::Relu,
        Activation::Tanh,
        Activation::Swish,
        Activation::Sigmoid,
    ];

    /// The name used in files, tables and command lines.
    pub fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
            Activation::Swish => "swish",
            Activation::Sigmoid => "sigmoid",
        }
    }

    /// The activation in f64 (the reference for the SIMD versions).
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Activation::Relu => x.max(0.0),
            Activation::Tanh => x.tanh(),
            Activation::Swish => x / (1.0 + (-x).exp()),
            Activation::Sigmoid => 1.0 / (1.0 + (-x).exp()),
        }
    }
}

impl fmt::Display for Activation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of the accepted ones.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{got}`; expected one of: {expected}")]
pub struct ParseNameError {
    pub what: &'static str,
    pub got: String,
    pub expected: String,
}

impl FromStr for Activation {
    type Err = ParseNameError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Activation::ALL
            .into_iter()
            .find(|a| a.name() == s.trim().to_ascii_lowercase())
            .ok_or_else(|| ParseNameError {
                what: "activation",
                got: s.to_string(),
                expected: names(Activation::ALL.map(Activation::name)),
            })
    }
}

/// How the network output becomes joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputMode {
    /// `joints = de-normalised network output`.
    Absolute,
    /// `joints = q_in + de-normalised network output`.
    Residual,
}

impl OutputMode {
    pub const ALL: [OutputMode; 2] = [OutputMode::Absolute, OutputMode::Residual];

    pub fn name(self) -> &'static str {
        match self {
            OutputMode::Absolute => "absolute",
            OutputMode::Residual => "residual",
        }
    }
}

impl fmt::Display for OutputMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for OutputMode {
    type Err = ParseNameError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        OutputMode::ALL
            .into_iter()
            .find(|m| m.name() == s.trim().to_ascii_lowercase())
            .ok_or_else(|| ParseNameError {
                what: "output mode",
                got: s.to_string(),
                expected: names(OutputMode::ALL.map(OutputMode::name)),
            })
    }
}

fn names<const N: usize>(n: [&str; N]) -> String {
    n.join(", ")
}

/// One dense layer: `y = W x + b`, `W` row-major outputs × inputs:
/// `weight[o * inputs + i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

/// `x_norm = (x - input_mean) / input_std` (length `3 + dof`: x, y, z,
/// q1_in..qn_in); `joints = y * output_std + output_mean (+ q_in when
/// Residual)` (length `dof`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    pub input_mean: Vec<f32>,
    pub input_std: Vec<f32>,
    pub output_mean: Vec<f32>,
    pub output_std: Vec<f32>,
}

/// Everything about a model except its weights (the `"nik"` JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelMeta {
    /// [`FORMAT_VERSION`] of the writer.
    pub format_version: u32,
    /// `CARGO_PKG_VERSION` of the writer.
    pub nik_version: String,
    /// The full robot definition (serialises as its `RobotSpec`).
    pub robot: Robot,
    /// `[inputs, hidden..., dof]`, e.g. `[6, 128, 128, 64, 3]`.
    pub layer_sizes: Vec<usize>,
    /// Activation of the hidden layers; the last layer is linear.
    pub activation: Activation,
    pub output_mode: OutputMode,
    pub normalisation: Normalisation,
    pub seed: u64,
    /// Training configuration (optimizer, loss, lr, schedule, epochs, batch, ...).
    pub training: Value,
    /// Final metrics (epochs run, best epoch, val mae rad, losses, seconds).
    pub metrics: Value,
}

/// Glorot-uniform's bound (Keras's `Dense` default): weights are drawn from
/// `U(-l, l)` with `l = sqrt(6 / (fan_in + fan_out))`.
pub fn glorot_limit(fan_in: usize, fan_out: usize) -> f64 {
    (6.0 / (fan_in + fan_out) as f64).sqrt()
}

/// A trained (or randomly initialised) network with its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub meta: ModelMeta,
    pub layers: Vec<Dense>,
}

/// What is wrong with a model or its file.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read model file {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("model file {path} is not a valid safetensors file: {message}")]
    Format { path: String, message: String },
    #[error("model file {path}: metadata: {message}")]
    Metadata { path: String, message: String },
    #[error(
        "model file {path} has format version {found} but this nik reads version {supported}: \
         it was written by a newer nik ({writer}); upgrade nik to load it"
    )]
    NewerFormat {
        path: String,
        found: u64,
        supported: u32,
        writer: String,
    },
    #[error("model file {path}: tensor `{tensor}`: {message}")]
    Tensor {
        path: String,
        tensor: String,
        message: String,
    },
    /// The model was trained for an arm whose geometry differs from the
    /// robot it is asked to serve (see [`Model::check_robot`]).
    #[error(
        "the model was trained for robot `{trained}`, whose geometry differs from robot `{robot}` \
         ({difference}): its answers are for the other arm"
    )]
    OtherRobot {
        trained: String,
        robot: String,
        difference: String,
    },
    #[error("model file {path}: field `{field}`: {message}")]
    Invalid {
        path: String,
        field: String,
        message: String,
    },
}

fn invalid(path: &str, field: impl Into<String>, message: impl Into<String>) -> ModelError {
    ModelError::Invalid {
        path: path.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

fn tensor_err(path: &str, tensor: impl Into<String>, message: impl Into<String>) -> ModelError {
    ModelError::Tensor {
        path: path.to_string(),
        tensor: tensor.into(),
        message: message.into(),
    }
}

/// Names of the tensors of layer `k`.
pub fn weight_name(k: usize) -> String {
    format!("layers.{k}.weight")
}
pub fn bias_name(k: usize) -> String {
    format!("layers.{k}.bias")
}

impl Model {
    /// The robot the model was trained for.
    pub fn robot(&self) -> &Robot {
        &self.meta.robot
    }

    /// Number of network inputs (`3 + dof`).
    pub fn inputs(&self) -> usize {
        self.meta.layer_sizes.first().copied().unwrap_or(0)
    }

    /// Number of network outputs (`dof`).
    pub fn outputs(&self) -> usize {
        self.meta.layer_sizes.last().copied().unwrap_or(0)
    }

    /// Checks that the layers chain, their sizes match `layer_sizes` and the
    /// robot, every value is finite and every std is positive.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.check(IN_MEMORY)
    }

    fn check(&self, path: &str) -> Result<(), ModelError> {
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

    /// Validates, then writes the model file through nik-fs (atomically,
    /// fsynced; a path that is not a regular file is refused).
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let mut set = nik_fs::OutputSet::new();
        self.save_into(&mut set, path)?;
        set.commit().map_err(crate::files::write_error)?;
        Ok(())
    }

    /// The model file staged into an output set (written when `set` is
    /// committed, with the command's other outputs, or not at all).
    pub fn save_into(&self, set: &mut nik_fs::OutputSet, path: &Path) -> Result<(), ModelError> {
        let bytes = self.encode(&path.display().to_string())?;
        set.stage(path, &bytes).map_err(crate::files::write_error)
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
        let expected: Vec<String> = (0..n_layers)
            .flat_map(|k| [weight_name(k), bias_name(k)])
            .collect();
        let mut present = tensors.names();
        present.sort();
        if let Some(extra) = present.iter().find(|n| !expected.iter().any(|e| e == *n)) {
            return Err(tensor_err(
                path,
                *extra,
                format!(
                    "unexpected tensor (layer_sizes {:?} needs exactly layers.0 .. layers.{})",
                    meta.layer_sizes,
                    n_layers - 1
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
        let model = Model { meta, layers };
        model.check(path)?;
        Ok(model)
    }

    /// Naive f64 forward pass, the oracle for tests: `3 + dof` inputs
    /// (x, y, z, q_in...) to `dof` joints.
    ///
    /// # Panics
    /// If `input.len()` is not the model's input count.
    pub fn forward_reference(&self, input: &[f64]) -> Vec<f64> {
        assert_eq!(input.len(), self.inputs(), "forward_reference input length");
        let norm = &self.meta.normalisation;
        let mut x: Vec<f64> = input
            .iter()
            .zip(norm.input_mean.iter().zip(&norm.input_std))
            .map(|(&v, (&m, &s))| (v - m as f64) / s as f64)
            .collect();
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            let mut y = Vec::with_capacity(layer.outputs);
            for o in 0..layer.outputs {
                let row = &layer.weight[o * layer.inputs..(o + 1) * layer.inputs];
                let s: f64 = row.iter().zip(&x).map(|(&w, &v)| w as f64 * v).sum();
                let s = s + layer.bias[o] as f64;
                y.push(if k == last {
                    s
                } else {
                    self.meta.activation.apply(s)
                });
            }
            x = y;
        }
        let dof = self.outputs();
        for (j, v) in x.iter_mut().enumerate() {
            *v = *v * norm.output_std[j] as f64 + norm.output_mean[j] as f64;
            if self.meta.output_mode == OutputMode::Residual {
                *v += input[3 + j];
            }
        }
        debug_assert_eq!(x.len(), dof);
        x
    }

    /// A randomly initialised model for `robot` (Glorot-uniform weights,
    /// small biases, normalisation from the robot's limits and reach): for
    /// tests, benchmarks and as an untrained starting point. `hidden` are
    /// the hidden widths, e.g. `[128, 128, 64]` (a zero width becomes 1).
    /// Deterministic in `seed`.
    pub fn random(
        robot: &Robot,
        hidden: &[usize],
        activation: Activation,
        output_mode: OutputMode,
        seed: u64,
    ) -> Model {
        let dof = robot.dof();
        let mut rng = crate::rng::SplitMix64::new(seed);
        let mut layer_sizes = vec![3 + dof];
        layer_sizes.extend(hidden.iter().map(|&h| h.max(1)));
        layer_sizes.push(dof);
        let layers = layer_sizes
            .windows(2)
            .map(|w| {
                let (inputs, outputs) = (w[0], w[1]);
                let limit = glorot_limit(inputs, outputs);
                Dense {
                    inputs,
                    outputs,
                    weight: (0..inputs * outputs)
                        .map(|_| rng.uniform(-limit, limit) as f32)
                        .collect(),
                    bias: (0..outputs)
                        .map(|_| rng.uniform(-0.1, 0.1) as f32)
                        .collect(),
                }
            })
            .collect();
        let reach: f64 = robot
            .joints()
            .iter()
            .map(|j| j.a.abs() + j.d.abs())
            .sum::<f64>()
            .max(0.05);
        let mid = |j: &nik_kinematics::Joint| 0.5 * (j.min + j.max);
        let half = |j: &nik_kinematics::Joint| (0.5 * (j.max - j.min)).max(0.1);
        let mut input_mean = vec![0.0f32; 3];
        let mut input_std = vec![(0.5 * reach) as f32; 3];
        for j in robot.joints() {
            input_mean.push(mid(j) as f32);
            input_std.push(half(j) as f32);
        }
        let (output_mean, output_std) = match output_mode {
            OutputMode::Absolute => (
                robot.joints().iter().map(|j| mid(j) as f32).collect(),
                robot.joints().iter().map(|j| half(j) as f32).collect(),
            ),
            OutputMode::Residual => (vec![0.0; dof], vec![0.05; dof]),
        };
        Model {
            meta: ModelMeta {
                format_version: FORMAT_VERSION,
                nik_version: env!("CARGO_PKG_VERSION").to_string(),
                robot: robot.clone(),
                layer_sizes,
                activation,
                output_mode,
                normalisation: Normalisation {
                    input_mean,
                    input_std,
                    output_mean,
                    output_std,
                },
                seed,
                training: serde_json::json!({ "init": "glorot_uniform" }),
                metrics: serde_json::json!({}),
            },
            layers,
        }
    }
}

/// The checks that need only the metadata.
fn check_meta(meta: &ModelMeta, path: &str) -> Result<(), ModelError> {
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

/// Parses the `"nik"` JSON field by field, so errors name the field.
fn parse_meta(json: &str, path: &str) -> Result<ModelMeta, ModelError> {
    let value: Value = serde_json::from_str(json).map_err(|e| ModelError::Metadata {
        path: path.to_string(),
        message: format!("the `{METADATA_KEY}` entry is not valid JSON: {e}"),
    })?;
    let Value::Object(mut obj) = value else {
        return Err(ModelError::Metadata {
            path: path.to_string(),
            message: format!("the `{METADATA_KEY}` entry is not a JSON object"),
        });
    };
    // The version decides how to read the rest, so it goes first: a newer
    // file may have fields this nik does not know.
    let version = match obj.get("format_version") {
        None => return Err(invalid(path, "format_version", "missing")),
        Some(v) => v.as_u64().ok_or_else(|| {
            invalid(
                path,
                "format_version",
                format!("{v} is not a non-negative integer"),
            )
        })?,
    };
    if version > FORMAT_VERSION as u64 {
        let writer = match obj.get("nik_version").and_then(Value::as_str) {
            Some(v) => format!("nik {v}"),
            None => "unknown nik version".to_string(),
        };
        return Err(ModelError::NewerFormat {
            path: path.to_string(),
            found: version,
            supported: FORMAT_VERSION,
            writer,
        });
    }
    let mut norm_obj = match obj.remove("normalisation") {
        Some(Value::Object(m)) => m,
        Some(other) => {
            return Err(invalid(
                path,
                "normalisation",
                format!("expected an object, found {}", kind(&other)),
            ));
        }
        None => return Err(invalid(path, "normalisation", "missing")),
    };
    let normalisation = Normalisation {
        input_mean: take(&mut norm_obj, "normalisation.", "input_mean", path)?,
        input_std: take(&mut norm_obj, "normalisation.", "input_std", path)?,
        output_mean: take(&mut norm_obj, "normalisation.", "output_mean", path)?,
        output_std: take(&mut norm_obj, "normalisation.", "output_std", path)?,
    };
    reject_unknown(&norm_obj, "normalisation.", path)?;
    let meta = ModelMeta {
        format_version: take(&mut obj, "", "format_version", path)?,
        nik_version: take(&mut obj, "", "nik_version", path)?,
        robot: take(&mut obj, "", "robot", path)?,
        layer_sizes: take(&mut obj, "", "layer_sizes", path)?,
        activation: take(&mut obj, "", "activation", path)?,
        output_mode: take(&mut obj, "", "output_mode", path)?,
        normalisation,
        seed: take(&mut obj, "", "seed", path)?,
        training: take(&mut obj, "", "training", path)?,
        metrics: take(&mut obj, "", "metrics", path)?,
    };
    reject_unknown(&obj, "", path)?;
    Ok(meta)
}

fn take<T: DeserializeOwned>(
    obj: &mut Map<String, Value>,
    prefix: &str,
    field: &str,
    path: &str,
) -> Result<T, ModelError> {
    let v = obj
        .remove(field)
        .ok_or_else(|| invalid(path, format!("{prefix}{field}"), "missing"))?;
    serde_json::from_value(v).map_err(|e| invalid(path, format!("{prefix}{field}"), e.to_string()))
}

fn reject_unknown(obj: &Map<String, Value>, prefix: &str, path: &str) -> Result<(), ModelError> {
    match obj.keys().next() {
        Some(k) => Err(invalid(
            path,
            format!("{prefix}{k}"),
            "unknown field (a typo, or a file from another program?)",
        )),
        None => Ok(()),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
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
                "has shape {:?}, expected {shape:?} (from layer_sizes)",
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
