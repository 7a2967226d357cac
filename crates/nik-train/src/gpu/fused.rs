//! Fused, vectorised swish / sigmoid / tanh for burn's flex (CPU) backend,
//! with their own autodiff backward, on the CPU engine's scalar `sigmoid`
//! (`crate::cpu::kernels`), so burn's oracle computes the same formulas.
//!
//! Why: flex evaluates `sigmoid` element by element through libm `expf`
//! behind a sign branch, and burn's autodiff recomputes it in the
//! backward pass, so `silu = x * sigmoid(x)` cost more than all the
//! matrix products of this small network. Here one pass computes the
//! activation and its derivative with a branch-free polynomial `exp`
//! (Cephes `expf`, relative error ~1e-7) that the compiler vectorises
//! (AVX2 when the CPU has it), and the backward pass is one multiply.
//!
//! The ops are a burn backend extension for `Flex` and `Autodiff<Flex>`;
//! other backends (the `cuda` feature) use burn's composite activations.

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind, unary};
use burn::backend::flex::{FlexTensor, Layout};
use burn::backend::tensor::FloatTensor;
use burn::backend::{
    Autodiff, Backend, Bytes, DType, Dispatch, Flex, TensorData, backend_extension,
};
use burn::tensor::Tensor;

use crate::cpu::kernels::sigmoid_f32;

/// Which fused activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Fused {
    Swish,
    Sigmoid,
    Tanh,
}

#[backend_extension(Flex, Autodiff)]
pub trait FusedActivations: Backend {
    /// `x * sigmoid(x)`.
    fn fused_swish(x: FloatTensor<Self>) -> FloatTensor<Self>;
    /// `1 / (1 + exp(-x))`.
    fn fused_sigmoid(x: FloatTensor<Self>) -> FloatTensor<Self>;
    /// `tanh(x) = 2 sigmoid(2x) - 1`.
    fn fused_tanh(x: FloatTensor<Self>) -> FloatTensor<Self>;
}

/// The value-and-derivative kernel an autodiff wrapper needs from the inner backend.
pub trait FusedKernels: Backend {
    /// `(f(x), f'(x))` element-wise.
    fn fused_with_derivative(
        kind: Fused,
        x: FloatTensor<Self>,
    ) -> (FloatTensor<Self>, FloatTensor<Self>);
    /// `f(x)` element-wise.
    fn fused_value(kind: Fused, x: FloatTensor<Self>) -> FloatTensor<Self>;
}

// ---------------------------------------------------------------- kernels

#[inline(always)]
fn kernel(kind: Fused, x: &[f32], y: &mut [f32], d: Option<&mut [f32]>) {
    match (kind, d) {
        (Fused::Swish, None) => {
            for (y, &x) in y.iter_mut().zip(x) {
                *y = x * sigmoid_f32(x);
            }
        }
        (Fused::Swish, Some(d)) => {
            for ((y, d), &x) in y.iter_mut().zip(d.iter_mut()).zip(x) {
                let s = sigmoid_f32(x);
                *y = x * s;
                *d = s * (1.0 + x * (1.0 - s));
            }
        }
        (Fused::Sigmoid, None) => {
            for (y, &x) in y.iter_mut().zip(x) {
                *y = sigmoid_f32(x);
            }
        }
        (Fused::Sigmoid, Some(d)) => {
            for ((y, d), &x) in y.iter_mut().zip(d.iter_mut()).zip(x) {
                let s = sigmoid_f32(x);
                *y = s;
                *d = s * (1.0 - s);
            }
        }
        (Fused::Tanh, None) => {
            for (y, &x) in y.iter_mut().zip(x) {
                *y = 2.0 * sigmoid_f32(2.0 * x) - 1.0;
            }
        }
        (Fused::Tanh, Some(d)) => {
            for ((y, d), &x) in y.iter_mut().zip(d.iter_mut()).zip(x) {
                let t = 2.0 * sigmoid_f32(2.0 * x) - 1.0;
                *y = t;
                *d = 1.0 - t * t;
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn kernel_avx2(kind: Fused, x: &[f32], y: &mut [f32], d: Option<&mut [f32]>) {
    kernel(kind, x, y, d)
}

/// Runs the kernel compiled for AVX2 unless nik-infer's
/// [`nik_infer::Kernel::detect`] (the best of this CPU, or `NIK_KERNEL`'s
/// choice) is the portable one. Both give the same bits (plain Rust, no
/// FMA contraction); AVX2 is only faster.
pub(crate) fn apply_slice(kind: Fused, x: &[f32], y: &mut [f32], d: Option<&mut [f32]>) {
    #[cfg(target_arch = "x86_64")]
    if nik_infer::Kernel::detect() != nik_infer::Kernel::Scalar
        && std::arch::is_x86_feature_detected!("avx2")
    {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { kernel_avx2(kind, x, y, d) };
    }
    kernel(kind, x, y, d)
}

// ------------------------------------------------------------ flex glue

/// The f32 values of a flex tensor in row-major order (copied only when
/// the tensor is strided or not f32), with its shape and dtype.
fn flex_values(x: &FlexTensor) -> (std::borrow::Cow<'_, [f32]>, DType) {
    let dtype = x.dtype();
    if dtype == DType::F32
        && let Some(s) = x.as_slice::<f32>()
    {
        return (std::borrow::Cow::Borrowed(s), dtype);
    }
    let data: TensorData = x.to_contiguous().into_data().convert::<f32>();
    let v = data
        .try_into_vec::<f32>()
        .expect("converted tensor data is f32");
    (std::borrow::Cow::Owned(v), dtype)
}

fn flex_tensor(values: Vec<f32>, like: &FlexTensor, dtype: DType) -> FlexTensor {
    let shape = like.layout().shape().clone();
    let t = FlexTensor::new(
        Bytes::from_elems(values),
        Layout::contiguous(shape.clone()),
        DType::F32,
    );
    if dtype == DType::F32 {
        t
    } else {
        FlexTensor::from_data(t.into_data().convert_dtype(dtype))
    }
}

impl FusedKernels for Flex {
    fn fused_with_derivative(kind: Fused, x: FlexTensor) -> (FlexTensor, FlexTensor) {
        let (v, dtype) = flex_values(&x);
        let mut y = vec![0.0f32; v.len()];
        let mut d = vec![0.0f32; v.len()];
        apply_slice(kind, &v, &mut y, Some(&mut d));
        drop(v);
        (flex_tensor(y, &x, dtype), flex_tensor(d, &x, dtype))
    }

    fn fused_value(kind: Fused, x: FlexTensor) -> FlexTensor {
        let (v, dtype) = flex_values(&x);
        let mut y = vec![0.0f32; v.len()];
        apply_slice(kind, &v, &mut y, None);
        drop(v);
        flex_tensor(y, &x, dtype)
    }
}

impl FusedActivations for Flex {
    fn fused_swish(x: FlexTensor) -> FlexTensor {
        Self::fused_value(Fused::Swish, x)
    }
    fn fused_sigmoid(x: FlexTensor) -> FlexTensor {
        Self::fused_value(Fused::Sigmoid, x)
    }
    fn fused_tanh(x: FlexTensor) -> FlexTensor {
        Self::fused_value(Fused::Tanh, x)
    }
}

// -------------------------------------------------------- autodiff glue

/// Backward of a fused activation: `grad * f'(x)`, with `f'(x)` computed
/// in the forward pass and kept as the state.
#[derive(Debug)]
struct FusedBackward;

impl<B: Backend> Backward<B, 1> for FusedBackward {
    type State = FloatTensor<B>;

    fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, _: &mut Checkpointer) {
        let derivative = ops.state;
        unary::<B, _>(ops.parents, ops.node, grads, |grad| {
            B::float_mul(grad, derivative)
        });
    }
}

fn autodiff_fused<B: Backend + FusedKernels, C: CheckpointStrategy>(
    kind: Fused,
    x: FloatTensor<Autodiff<B, C>>,
) -> FloatTensor<Autodiff<B, C>> {
    match FusedBackward
        .prepare::<C>([x.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => {
            let (y, d) = B::fused_with_derivative(kind, x.into_primitive());
            prep.finish(d, y)
        }
        OpsKind::UnTracked(prep) => prep.finish(B::fused_value(kind, x.into_primitive())),
    }
}

impl<B: Backend + FusedKernels, C: CheckpointStrategy> FusedActivations for Autodiff<B, C> {
    fn fused_swish(x: FloatTensor<Self>) -> FloatTensor<Self> {
        autodiff_fused::<B, C>(Fused::Swish, x)
    }
    fn fused_sigmoid(x: FloatTensor<Self>) -> FloatTensor<Self> {
        autodiff_fused::<B, C>(Fused::Sigmoid, x)
    }
    fn fused_tanh(x: FloatTensor<Self>) -> FloatTensor<Self> {
        autodiff_fused::<B, C>(Fused::Tanh, x)
    }
}

/// Applies a fused activation to a tensor on the flex device (plain or autodiff).
pub(crate) fn fused<const D: usize>(kind: Fused, x: Tensor<D>) -> Tensor<D> {
    let x = x.into_dispatch();
    let y = match kind {
        Fused::Swish => <Dispatch as FusedActivations>::fused_swish(x),
        Fused::Sigmoid => <Dispatch as FusedActivations>::fused_sigmoid(x),
        Fused::Tanh => <Dispatch as FusedActivations>::fused_tanh(x),
    };
    Tensor::from_dispatch(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_and_scalar_kernels_agree_and_match_f64() {
        let xs: Vec<f32> = (0..1001).map(|i| -25.0 + 0.05 * i as f32).collect();
        for kind in [Fused::Swish, Fused::Sigmoid, Fused::Tanh] {
            let (mut y, mut d) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
            apply_slice(kind, &xs, &mut y, Some(&mut d));
            let mut y2 = vec![0.0; xs.len()];
            kernel(kind, &xs, &mut y2, None);
            for (i, &x) in xs.iter().enumerate() {
                let x = x as f64;
                let s = 1.0 / (1.0 + (-x).exp());
                let (fy, fd) = match kind {
                    Fused::Swish => (x * s, s * (1.0 + x * (1.0 - s))),
                    Fused::Sigmoid => (s, s * (1.0 - s)),
                    Fused::Tanh => (x.tanh(), 1.0 - x.tanh().powi(2)),
                };
                assert!(
                    (y[i] as f64 - fy).abs() <= 1e-6 * (1.0 + fy.abs()),
                    "{kind:?}({x})"
                );
                assert!((d[i] as f64 - fd).abs() <= 1e-6, "{kind:?}'({x})");
                assert!((y[i] - y2[i]).abs() <= 1e-6 * (1.0 + y[i].abs()));
            }
        }
    }
}
