//! Inference for nik's learned IK solver.
//!
//! * [`Model`]: the model file (safetensors + JSON metadata, see
//!   `docs/MODEL_FORMAT.md`), owned here and written by the trainer; loading
//!   validates everything. Its metadata is typed ([`ModelMeta`],
//!   [`TrainingRecord`], [`TrainingMetrics`]), so the training vocabulary
//!   ([`OptimizerKind`], [`LossKind`], [`Schedule`], [`Protocol`], …) is
//!   defined here and re-exported by nik-train.
//! * [`Network`]: the prepared f32 inference engine — normalisation folded
//!   into the first and last layers, weights re-laid out in SIMD panels,
//!   kernels chosen at run time (AVX-512, AVX2+FMA, portable fallback, or
//!   the one the `NIK_KERNEL` environment variable names: [`Kernel::detect`];
//!   within one kernel the bits do not depend on the CPU's vendor); single
//!   queries allocate nothing.
//! * [`NetSolver`]: the network as a `nik_kinematics::Solver`, optionally
//!   refined by a few damped Gauss–Newton steps.
//! * [`export_onnx`]: the same network as an ONNX file.
//!
//! This crate must not depend on an ML framework (burn, onnxruntime, ...)
//! or on ROS: it is plain Rust over `nik-kinematics`.

mod batch;
mod cold;
mod files;
mod kernels;
mod model;
mod network;
mod onnx;
mod rng;
// The vector math (lanes, Cephes exp, activations), public only for
// nik-train's CPU engine, which must compute the same bits; not an API.
#[doc(hidden)]
pub mod simd;
mod solver;
mod solvers;
#[doc(hidden)]
pub mod testing;

pub use batch::{PredictError, Predictions, predict_rows};
pub use cold::{
    COLD_CANDIDATES, ColdStage, ColdStart, ColdTable, MAX_CANDIDATES, NEARER_STEPS,
    ORIENTATION_WEIGHT_M,
};
pub use model::{
    Activation, COLD_START_TENSOR, ColdStartMeta, Dense, ERROR_LEVER_M, FORMAT_VERSION, LossKind,
    METADATA_KEY, MODEL_EXTENSION, Model, ModelError, ModelMeta, Normalisation,
    OLDEST_FORMAT_VERSION, OptimizerKind, OutputMode, POSE_FEATURES, Protocol,
    SCALED_POSE_FEATURES, Schedule, Target, TrainDevice, TrainRows, TrainingMetrics,
    TrainingRecord, UrdfProvenance, bias_name, encode_pose, glorot_limit, pose_features,
    scaled_pose_features, urdf_sha256, weight_name,
};
pub use network::{KERNEL_ENV, Kernel, KernelChoiceError, Network, Scratch};
pub use nik_names::{Named, ParseNameError};
pub use onnx::{
    ONNX_INPUT, ONNX_IR_VERSION, ONNX_OPSET, ONNX_OUTPUT, export_onnx, export_onnx_into, onnx_bytes,
};
pub use rng::SplitMix64;
pub use solver::{
    NET_ORIENTATION_TOLERANCE_RAD, NET_TOLERANCE_M, NetSolver, POSE_FALLBACK_ITERATIONS,
    POSE_NET_PASSES, REFINE_DAMPING, REFINE_MAX_STEP, REFINE_ORIENTATION_TOLERANCE,
    REFINE_POSE_TOLERANCE_M, REFINE_TOLERANCE,
};
pub use solvers::{
    BuildError, DEFAULT_REFINE, EXACT_TOLERANCE_M, EXACT_TOLERANCE_RAD, MAX_NET_PASSES,
    MAX_TOLERANCE_M, SolverKind, SolverOption, SolverOptions, SolverSettings, build, build_copies,
    build_copies_over, cold_start,
};
