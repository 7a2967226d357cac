//! ONNX export, written as protobuf by hand (varints and length-delimited
//! fields; field numbers from onnx.proto), so no protobuf dependency.
//!
//! Graph: `input` `[N, w + dof]` float (`w` = 3 for a position network, the
//! 15 pose features for a pose network, 16 for a scaled one,
//! docs/MODEL_FORMAT.md) -> one `Gemm`
//! (transB = 1) per layer,
//! with the normalisation folded into the first and last as in
//! [`crate::Network`] -> the hidden activation (`Relu`, `Tanh`, `Sigmoid`;
//! swish is `Sigmoid` then `Mul`) -> in residual mode `Add` of
//! `Slice(input, w .. w + dof, axis 1)`, in scaled mode the same after a
//! `Mul` by `Slice(input, w - 1 .. w, axis 1)` (the error size) ->
//! `joints` `[N, dof]`.
//! IR version 8, opset 17.

use std::path::Path;

use crate::model::{Activation, Model, ModelError, OutputMode};
use crate::network::folded_layers;

/// IR version and default-domain opset of the exported file.
pub const ONNX_IR_VERSION: i64 = 8;
pub const ONNX_OPSET: i64 = 17;
/// Names of the graph's input and output.
pub const ONNX_INPUT: &str = "input";
pub const ONNX_OUTPUT: &str = "joints";

// onnx.proto field numbers.
mod field {
    pub const MODEL_IR_VERSION: u32 = 1;
    pub const MODEL_PRODUCER_NAME: u32 = 2;
    pub const MODEL_PRODUCER_VERSION: u32 = 3;
    pub const MODEL_DOC_STRING: u32 = 6;
    pub const MODEL_GRAPH: u32 = 7;
    pub const MODEL_OPSET_IMPORT: u32 = 8;
    pub const MODEL_METADATA_PROPS: u32 = 14;
    pub const ENTRY_KEY: u32 = 1;
    pub const ENTRY_VALUE: u32 = 2;
    pub const OPSET_VERSION: u32 = 2;
    pub const GRAPH_NODE: u32 = 1;
    pub const GRAPH_NAME: u32 = 2;
    pub const GRAPH_INITIALIZER: u32 = 5;
    pub const GRAPH_INPUT: u32 = 11;
    pub const GRAPH_OUTPUT: u32 = 12;
    pub const NODE_INPUT: u32 = 1;
    pub const NODE_OUTPUT: u32 = 2;
    pub const NODE_NAME: u32 = 3;
    pub const NODE_OP_TYPE: u32 = 4;
    pub const NODE_ATTRIBUTE: u32 = 5;
    pub const ATTR_NAME: u32 = 1;
    pub const ATTR_F: u32 = 2;
    pub const ATTR_I: u32 = 3;
    pub const ATTR_TYPE: u32 = 20;
    pub const TENSOR_DIMS: u32 = 1;
    pub const TENSOR_DATA_TYPE: u32 = 2;
    pub const TENSOR_NAME: u32 = 8;
    pub const TENSOR_RAW_DATA: u32 = 9;
    pub const VALUE_NAME: u32 = 1;
    pub const VALUE_TYPE: u32 = 2;
    pub const TYPE_TENSOR: u32 = 1;
    pub const TENSOR_TYPE_ELEM: u32 = 1;
    pub const TENSOR_TYPE_SHAPE: u32 = 2;
    pub const SHAPE_DIM: u32 = 1;
    pub const DIM_VALUE: u32 = 1;
    pub const DIM_PARAM: u32 = 2;
}
const ATTR_FLOAT: i64 = 1;
const ATTR_INT: i64 = 2;
const DT_FLOAT: i64 = 1;
const DT_INT64: i64 = 7;

/// A protobuf message being written.
#[derive(Default)]
struct Pb(Vec<u8>);

impl Pb {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.0.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.0.push(v as u8);
    }
    fn key(&mut self, field: u32, wire: u8) {
        self.varint(((field as u64) << 3) | wire as u64);
    }
    /// An int32/int64/enum field (negative values as 10-byte two's complement).
    fn int(&mut self, field: u32, v: i64) -> &mut Self {
        self.key(field, 0);
        self.varint(v as u64);
        self
    }
    fn float(&mut self, field: u32, v: f32) -> &mut Self {
        self.key(field, 5);
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn bytes(&mut self, field: u32, b: &[u8]) -> &mut Self {
        self.key(field, 2);
        self.varint(b.len() as u64);
        self.0.extend_from_slice(b);
        self
    }
    fn str(&mut self, field: u32, s: &str) -> &mut Self {
        self.bytes(field, s.as_bytes())
    }
    fn msg(&mut self, field: u32, m: Pb) -> &mut Self {
        self.bytes(field, &m.0)
    }
}

fn tensor_f32(name: &str, dims: &[usize], values: &[f32]) -> Pb {
    let mut t = Pb::default();
    for &d in dims {
        t.int(field::TENSOR_DIMS, d as i64);
    }
    t.int(field::TENSOR_DATA_TYPE, DT_FLOAT);
    t.str(field::TENSOR_NAME, name);
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    t.bytes(field::TENSOR_RAW_DATA, &raw);
    t
}

fn tensor_i64(name: &str, values: &[i64]) -> Pb {
    let mut t = Pb::default();
    t.int(field::TENSOR_DIMS, values.len() as i64);
    t.int(field::TENSOR_DATA_TYPE, DT_INT64);
    t.str(field::TENSOR_NAME, name);
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    t.bytes(field::TENSOR_RAW_DATA, &raw);
    t
}

enum Attr {
    Int(&'static str, i64),
    Float(&'static str, f32),
}

fn node(op: &str, name: &str, inputs: &[&str], outputs: &[&str], attrs: &[Attr]) -> Pb {
    let mut n = Pb::default();
    for i in inputs {
        n.str(field::NODE_INPUT, i);
    }
    for o in outputs {
        n.str(field::NODE_OUTPUT, o);
    }
    n.str(field::NODE_NAME, name);
    n.str(field::NODE_OP_TYPE, op);
    for a in attrs {
        let mut m = Pb::default();
        match *a {
            Attr::Int(name, v) => {
                m.str(field::ATTR_NAME, name)
                    .int(field::ATTR_I, v)
                    .int(field::ATTR_TYPE, ATTR_INT);
            }
            Attr::Float(name, v) => {
                m.str(field::ATTR_NAME, name)
                    .float(field::ATTR_F, v)
                    .int(field::ATTR_TYPE, ATTR_FLOAT);
            }
        }
        n.msg(field::NODE_ATTRIBUTE, m);
    }
    n
}

/// A float tensor value `[N, width]` with a symbolic batch dimension.
fn value_info(name: &str, width: usize) -> Pb {
    let mut shape = Pb::default();
    let mut batch = Pb::default();
    batch.str(field::DIM_PARAM, "N");
    let mut w = Pb::default();
    w.int(field::DIM_VALUE, width as i64);
    shape.msg(field::SHAPE_DIM, batch).msg(field::SHAPE_DIM, w);
    let mut tensor = Pb::default();
    tensor
        .int(field::TENSOR_TYPE_ELEM, DT_FLOAT)
        .msg(field::TENSOR_TYPE_SHAPE, shape);
    let mut ty = Pb::default();
    ty.msg(field::TYPE_TENSOR, tensor);
    let mut v = Pb::default();
    v.str(field::VALUE_NAME, name).msg(field::VALUE_TYPE, ty);
    v
}

/// The ONNX file's bytes for `model` (validated first).
pub fn onnx_bytes(model: &Model) -> Result<Vec<u8>, ModelError> {
    model.validate()?;
    let dof = model.outputs();
    let layers = folded_layers(model);
    let last = layers.len() - 1;
    let residual = model.meta.output_mode.is_step();
    let scaled = model.meta.output_mode == OutputMode::Scaled;

    let mut graph = Pb::default();
    let mut x = ONNX_INPUT.to_string();
    for k in 0..layers.len() {
        let (w, b) = (format!("W{k}"), format!("B{k}"));
        let h = if k < last {
            format!("h{k}")
        } else if residual {
            "delta".to_string()
        } else {
            ONNX_OUTPUT.to_string()
        };
        graph.msg(
            field::GRAPH_NODE,
            node(
                "Gemm",
                &format!("gemm{k}"),
                &[&x, &w, &b],
                &[&h],
                &[
                    Attr::Float("alpha", 1.0),
                    Attr::Float("beta", 1.0),
                    Attr::Int("transB", 1),
                ],
            ),
        );
        x = h;
        if k < last {
            let a = format!("a{k}");
            let op = match model.meta.activation {
                Activation::Relu => "Relu",
                Activation::Tanh => "Tanh",
                Activation::Sigmoid | Activation::Swish => "Sigmoid",
            };
            if model.meta.activation == Activation::Swish {
                let s = format!("s{k}");
                graph.msg(
                    field::GRAPH_NODE,
                    node(op, &format!("sigmoid{k}"), &[&x], &[&s], &[]),
                );
                graph.msg(
                    field::GRAPH_NODE,
                    node("Mul", &format!("swish{k}"), &[&x, &s], &[&a], &[]),
                );
            } else {
                graph.msg(
                    field::GRAPH_NODE,
                    node(op, &format!("{}{k}", op.to_lowercase()), &[&x], &[&a], &[]),
                );
            }
            x = a;
        }
    }
    if scaled {
        graph.msg(
            field::GRAPH_NODE,
            node(
                "Slice",
                "error_size",
                &[ONNX_INPUT, "size_starts", "slice_starts", "slice_axes"],
                &["error_size"],
                &[],
            ),
        );
        graph.msg(
            field::GRAPH_NODE,
            node("Mul", "scale", &["delta", "error_size"], &["step"], &[]),
        );
    }
    if residual {
        let step = if scaled { "step" } else { "delta" };
        graph.msg(
            field::GRAPH_NODE,
            node(
                "Slice",
                "q_in",
                &[ONNX_INPUT, "slice_starts", "slice_ends", "slice_axes"],
                &["q_in"],
                &[],
            ),
        );
        graph.msg(
            field::GRAPH_NODE,
            node("Add", "residual", &[step, "q_in"], &[ONNX_OUTPUT], &[]),
        );
    }
    graph.str(field::GRAPH_NAME, "nik_ik");
    for (k, d) in layers.iter().enumerate() {
        graph.msg(
            field::GRAPH_INITIALIZER,
            tensor_f32(&format!("W{k}"), &[d.outputs, d.inputs], &d.weight),
        );
        graph.msg(
            field::GRAPH_INITIALIZER,
            tensor_f32(&format!("B{k}"), &[d.outputs], &d.bias),
        );
    }
    let inputs = model.inputs();
    let width = (inputs - dof) as i64;
    if residual {
        graph.msg(
            field::GRAPH_INITIALIZER,
            tensor_i64("slice_starts", &[width]),
        );
        graph.msg(
            field::GRAPH_INITIALIZER,
            tensor_i64("slice_ends", &[inputs as i64]),
        );
        graph.msg(field::GRAPH_INITIALIZER, tensor_i64("slice_axes", &[1]));
    }
    if scaled {
        graph.msg(
            field::GRAPH_INITIALIZER,
            tensor_i64("size_starts", &[width - 1]),
        );
    }
    graph.msg(field::GRAPH_INPUT, value_info(ONNX_INPUT, inputs));
    graph.msg(field::GRAPH_OUTPUT, value_info(ONNX_OUTPUT, dof));

    let meta_json = serde_json::to_string(&model.meta).map_err(|e| ModelError::Invalid {
        path: "<in-memory model>".into(),
        field: "meta".into(),
        message: format!("cannot serialise: {e}"),
    })?;
    let mut entry = Pb::default();
    entry
        .str(field::ENTRY_KEY, "nik")
        .str(field::ENTRY_VALUE, &meta_json);
    let mut opset = Pb::default();
    opset.int(field::OPSET_VERSION, ONNX_OPSET);
    let mut m = Pb::default();
    m.int(field::MODEL_IR_VERSION, ONNX_IR_VERSION)
        .str(field::MODEL_PRODUCER_NAME, "nik")
        .str(field::MODEL_PRODUCER_VERSION, env!("CARGO_PKG_VERSION"))
        .str(
            field::MODEL_DOC_STRING,
            &format!(
                "nik IK network for robot `{}`: input [N, {inputs}] = {}, q_in (rad); \
                 output [N, {dof}] joints (rad)",
                model.robot().name(),
                match (model.target(), model.meta.output_mode) {
                    (crate::Target::Position, _) => "x, y, z (m)",
                    (crate::Target::Pose, OutputMode::Scaled) =>
                        "the 16 scaled pose features of docs/MODEL_FORMAT.md (target position, \
                         two rotation columns, the direction and size of the tool's error at q_in)",
                    (crate::Target::Pose, _) =>
                        "the 15 pose features of docs/MODEL_FORMAT.md (target position, \
                         two rotation columns, the tool's error at q_in)",
                }
            ),
        )
        .msg(field::MODEL_GRAPH, graph)
        .msg(field::MODEL_OPSET_IMPORT, opset)
        .msg(field::MODEL_METADATA_PROPS, entry);
    Ok(m.0)
}

/// Writes `model` as an ONNX file through nik-fs (atomically, fsynced; a
/// path that is not a regular file, e.g. `/dev/full`, is refused).
pub fn export_onnx(model: &Model, path: &Path) -> Result<(), ModelError> {
    let mut set = nik_fs::OutputSet::new();
    export_onnx_into(&mut set, model, path)?;
    set.commit()?;
    Ok(())
}

/// [`export_onnx`] staged into an output set.
pub fn export_onnx_into(
    set: &mut nik_fs::OutputSet,
    model: &Model,
    path: &Path,
) -> Result<(), ModelError> {
    let bytes = onnx_bytes(model)?;
    Ok(set.stage(path, &bytes)?)
}
