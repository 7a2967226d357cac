//! Fixtures for tests and benchmarks, here and in the crates above: random
//! models, a sample training record, model files with other metadata, and
//! the lane functions and kernel
//! outputs that the kernel tests compare. Hidden from the documentation:
//! not part of nik-infer's API, and free to change with its tests.

use nik_kinematics::Robot;

use crate::Kernel;
use crate::kernels::oracle;
use crate::simd::{self, Fused, Lane, Variant};

use crate::model::{
    Activation, Dense, FORMAT_VERSION, LossKind, Model, ModelMeta, Normalisation, OptimizerKind,
    OutputMode, Protocol, Schedule, Target, TrainDevice, TrainRows, TrainingMetrics,
    TrainingRecord, glorot_limit,
};
use crate::rng::SplitMix64;

/// A randomly initialised model for `robot` (Glorot-uniform weights,
/// small biases, normalisation from the robot's limits and reach), with no
/// training record. `hidden` are the hidden widths, e.g. `[128, 128, 64]`
/// (a zero width becomes 1). Deterministic in `seed`.
pub fn random_model(
    robot: &Robot,
    hidden: &[usize],
    activation: Activation,
    output_mode: OutputMode,
    seed: u64,
) -> Model {
    random_model_for(
        robot,
        Target::Position,
        hidden,
        activation,
        output_mode,
        seed,
    )
}

/// [`random_model`] for either kind of target (a pose network's rotation
/// inputs are normalised as mean 0, std 0.6).
pub fn random_model_for(
    robot: &Robot,
    target: Target,
    hidden: &[usize],
    activation: Activation,
    output_mode: OutputMode,
    seed: u64,
) -> Model {
    let dof = robot.dof();
    let mut rng = SplitMix64::new(seed);
    let mut layer_sizes = vec![target.width(output_mode) + dof];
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
    let reach: f64 = robot.summed_reach().max(0.05);
    let mid = |(lo, hi): (f64, f64)| 0.5 * (lo + hi);
    let half = |(lo, hi): (f64, f64)| (0.5 * (hi - lo)).max(0.1);
    let mut input_mean = vec![0.0f32; target.width(output_mode)];
    let mut input_std = vec![(0.5 * reach) as f32; 3];
    input_std.resize(target.width(output_mode), 0.6);
    for lim in robot.limits() {
        input_mean.push(mid(lim) as f32);
        input_std.push(half(lim) as f32);
    }
    let (output_mean, output_std) = match output_mode {
        OutputMode::Absolute => (
            robot.limits().map(|l| mid(l) as f32).collect(),
            robot.limits().map(|l| half(l) as f32).collect(),
        ),
        OutputMode::Residual => (vec![0.0; dof], vec![0.05; dof]),
        // rad per metre of error
        OutputMode::Scaled => (vec![0.0; dof], vec![1.0; dof]),
    };
    Model {
        meta: ModelMeta {
            format_version: FORMAT_VERSION,
            nik_version: env!("CARGO_PKG_VERSION").to_string(),
            robot: robot.clone(),
            urdf_sha256: None,
            target,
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
            training: None,
            metrics: None,
            cold_start: None,
        },
        layers,
        cold_start_joints: None,
    }
}

/// A model file's bytes with its `nik` metadata entry replaced by `json`
/// (the safetensors header rewritten, tensors untouched): files as other
/// writers, or other nik versions, wrote them.
///
/// # Panics
/// If `file` is not a safetensors file with a JSON header.
pub fn with_metadata(file: &[u8], json: &str) -> Vec<u8> {
    let n = u64::from_le_bytes(file[..8].try_into().expect("an 8-byte header length")) as usize;
    let mut header: serde_json::Value =
        serde_json::from_slice(&file[8..8 + n]).expect("a JSON header");
    header["__metadata__"][crate::METADATA_KEY] = json.into();
    let mut h = serde_json::to_vec(&header).expect("JSON");
    // safetensors pads the header to 8 bytes with spaces.
    while !h.len().is_multiple_of(8) {
        h.push(b' ');
    }
    let mut out = (h.len() as u64).to_le_bytes().to_vec();
    out.extend(h);
    out.extend(&file[8 + n..]);
    out
}

/// A plausible training record and metrics for `model` (nik's protocol,
/// three epochs), for tests of the metadata.
pub fn sample_training(model: &Model) -> (TrainingRecord, TrainingMetrics) {
    let meta = &model.meta;
    let record = TrainingRecord {
        activation: meta.activation,
        batch: 450,
        device: TrainDevice::Cpu,
        early_stopping: false,
        ema: None,
        epochs: 3,
        fresh_eps: vec![0.2, 0.02, 0.02, 0.02],
        fresh_rows: None,
        hidden: meta.layer_sizes[1..meta.layer_sizes.len() - 1].to_vec(),
        loss: LossKind::Mse,
        lr: 0.001,
        min_delta: 0.0005,
        optimizer: OptimizerKind::Adam,
        output_mode: meta.output_mode,
        patience: 10,
        position_loss: 100.0,
        protocol: Protocol::Nik,
        rows: TrainRows::Fresh,
        schedule: Schedule::OneCycle,
        seed: meta.seed,
        threads: 2,
        train_rows: 1382,
        val_fraction: 0.1,
        val_rows: 154,
    };
    let metrics = TrainingMetrics {
        best_epoch: 2,
        best_val_loss: 0.97,
        best_val_mae_rad: 0.0123,
        epochs_run: 3,
        final_train_loss: 25.2,
        final_val_loss: 0.96,
        seconds: 0.03,
        stopped_early: false,
        val_orientation_error_deg_max: None,
        val_orientation_error_deg_mean: None,
        val_position_error_mm_max: 63.2,
        val_position_error_mm_mean: 22.9,
    };
    (record, metrics)
}

// ------------------------------------------------------ the kernels' bits
//
// What the tests of every kernel compare and pin (`simd/tests.rs`,
// `kernels/tests.rs`, and `tests/kernels.rs` for the kernels a CPU may
// lack): each SIMD lane and kernel bit-equal to its portable reference
// (`simd::Fused`), whose bits any machine can pin.

/// The lane functions of [`kernel_lanes`], in its order: nik-infer's exp,
/// sigmoid, swish and tanh (`Variant::Infer`), then nik-train's AVX-512
/// exp and sigmoid (`Variant::TrainFma`).
pub const LANE_FUNCTIONS: [&str; 6] = [
    "exp",
    "sigmoid",
    "swish",
    "tanh",
    "exp (TrainFma)",
    "sigmoid (TrainFma)",
];

/// A dense grid over [-100, 100] plus the integers to ±120 and edge values
/// (clamp bounds, tanh's branch point, huge and tiny values).
pub fn lane_grid() -> Vec<f32> {
    let mut xs: Vec<f32> = (-20_000..=20_000).map(|i| i as f32 * 0.005).collect();
    xs.extend((-120..=120).map(|i| i as f32));
    xs.extend([
        0.0, -0.0, 1e-30, -1e-30, 1e-8, -1e-8, 0.624_999, 0.625, -0.625, 0.625_001, 86.9, 87.0,
        87.1, 88.0, 88.1, -86.9, -87.0, -87.1, -88.0, -88.1, 1e6, -1e6, 3.4e38, -3.4e38,
    ]);
    xs
}

/// Every 65,537th bit pattern (NaNs, infinities, subnormals, both signs),
/// then [`lane_grid`], in chunks of 16 (the last one zero-padded).
pub fn lane_inputs() -> Vec<[f32; 16]> {
    let mut xs: Vec<f32> = (0..1u64 << 32)
        .step_by(65_537)
        .map(|b| f32::from_bits(b as u32))
        .collect();
    xs.extend(lane_grid());
    xs.chunks(16)
        .map(|c| {
            let mut a = [0.0f32; 16];
            a[..c.len()].copy_from_slice(c);
            a
        })
        .collect()
}

/// The [`LANE_FUNCTIONS`] of `v`.
///
/// # Safety
/// The CPU has `L`'s instructions.
#[inline(always)]
unsafe fn six<L: Lane>(v: L) -> [L; 6] {
    // SAFETY: the caller's guarantee.
    unsafe {
        [
            simd::exp(Variant::Infer, v),
            simd::sigmoid(Variant::Infer, v),
            simd::swish(v),
            simd::tanh(v),
            simd::exp(Variant::TrainFma, v),
            simd::sigmoid(Variant::TrainFma, v),
        ]
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn six_avx512(a: &[f32; 16]) -> [[f32; 16]; 6] {
    use std::arch::x86_64::*;
    let mut out = [[0.0f32; 16]; 6];
    // SAFETY: AVX-512F is enabled here; arrays of 16 floats, unaligned
    // loads and stores.
    unsafe {
        for (o, r) in out.iter_mut().zip(six(_mm512_loadu_ps(a.as_ptr()))) {
            _mm512_storeu_ps(o.as_mut_ptr(), r);
        }
    }
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn six_avx2(a: &[f32; 16]) -> [[f32; 16]; 6] {
    use std::arch::x86_64::*;
    let mut out = [[0.0f32; 16]; 6];
    for h in 0..2 {
        // SAFETY: AVX2 and FMA are enabled here; 8 floats at offset 8h of
        // 16-float arrays, unaligned loads and stores.
        unsafe {
            let v = _mm256_loadu_ps(a.as_ptr().add(8 * h));
            for (o, r) in out.iter_mut().zip(six(v)) {
                _mm256_storeu_ps(o.as_mut_ptr().add(8 * h), r);
            }
        }
    }
    out
}

/// The [`LANE_FUNCTIONS`] of 16 floats on `kernel`'s lane (`__m512`, two
/// `__m256`, or the portable kernel's `f32` one at a time), or `None`
/// where this CPU lacks the kernel.
pub fn kernel_lanes(kernel: Kernel, a: &[f32; 16]) -> Option<[[f32; 16]; 6]> {
    if !kernel.is_available() {
        return None;
    }
    Some(match kernel {
        // SAFETY (both): the CPU has the kernel's instructions (checked above).
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { six_avx512(a) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => unsafe { six_avx2(a) },
        _ => {
            let mut out = [[0.0f32; 16]; 6];
            for (l, &x) in a.iter().enumerate() {
                // SAFETY: f32 needs no instructions.
                for (o, r) in out.iter_mut().zip(unsafe { six(x) }) {
                    o[l] = r;
                }
            }
            out
        }
    })
}

/// The [`LANE_FUNCTIONS`] of 16 floats on `simd::Fused`: what the SIMD
/// lanes compute, on any CPU.
pub fn fused_lanes(a: &[f32; 16]) -> [[f32; 16]; 6] {
    // SAFETY: Fused needs no instructions.
    unsafe { six(Fused(*a)) }.map(|v| v.0)
}

/// The outputs of the kernels' fixed test networks (every activation,
/// one row at a time and in tiles) on `kernel`, or `None` where this CPU
/// lacks it.
pub fn kernel_outputs(kernel: Kernel) -> Option<Vec<f32>> {
    let (single, tile, tile_rows) = kernel.forwards();
    // SAFETY: the CPU has the kernel's instructions (checked first).
    kernel
        .is_available()
        .then(|| unsafe { oracle::outputs(kernel.lanes(), single, tile, tile_rows) })
}

/// `kernel`'s shape: floats per vector and rows per tile.
pub fn kernel_shape(kernel: Kernel) -> (usize, usize) {
    (kernel.lanes(), kernel.forwards().2)
}

/// [`kernel_outputs`] on `simd::Fused` lanes for a kernel of this shape
/// ([`kernel_shape`]: 8 lanes in tiles of 4, or 16 in tiles of 6; the
/// same inputs): what that SIMD kernel computes, on any CPU.
pub fn fused_outputs(lanes: usize, tile_rows: usize) -> Vec<f32> {
    let (single, tile) = oracle::forwards(lanes, tile_rows);
    // SAFETY: Fused needs no instructions; the passes take `tile_rows`
    // rows of layers packed for `lanes`.
    unsafe { oracle::outputs(lanes, single, tile, tile_rows) }
}
