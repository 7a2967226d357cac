//! Inference for nik's learned IK solver.
//!
//! * [`Model`]: the model file (safetensors + JSON metadata), owned here and
//!   written by the trainer; loading validates everything.
//! * [`Network`]: the prepared f32 inference engine — normalisation folded
//!   into the first and last layers, weights re-laid out in SIMD panels,
//!   kernels chosen at run time (AVX-512, AVX2+FMA, portable fallback);
//!   single queries allocate nothing.
//! * [`NetSolver`]: the network as a `nik_kinematics::Solver`, optionally
//!   refined by a few damped Gauss–Newton steps.
//! * [`export_onnx`]: the same network as an ONNX file.
//!
//! This crate must not depend on an ML framework (burn, onnxruntime, ...)
//! or on ROS: it is plain Rust over `nik-kinematics`.

mod files;
mod kernels;
mod model;
mod network;
mod onnx;
mod rng;
mod solver;
mod solvers;

pub use model::{
    Activation, Dense, FORMAT_VERSION, METADATA_KEY, MODEL_EXTENSION, Model, ModelError, ModelMeta,
    Normalisation, OutputMode, ParseNameError, bias_name, glorot_limit, weight_name,
};
pub use network::{Kernel, Network, Scratch};
pub use onnx::{
    ONNX_INPUT, ONNX_IR_VERSION, ONNX_OPSET, ONNX_OUTPUT, export_onnx, export_onnx_into, onnx_bytes,
};
pub use rng::SplitMix64;
pub use solver::{NetSolver, REFINE_DAMPING, REFINE_MAX_STEP, REFINE_TOLERANCE};
pub use solvers::{BuildError, DEFAULT_REFINE, SolverKind, SolverSettings, UnknownSolver, build};
