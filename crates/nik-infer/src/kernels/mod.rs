//! The dense-layer kernels: one panel algorithm (`panel`), and per
//! instruction set a module choosing its lane and register budget.
//!
//! Every kernel computes, for a tile of `R` rows, `y = act(W x + b)` for each
//! layer in turn, with the weights in the panel layout of [`Packed`]. For
//! one output lane the accumulation order is always bias, then inputs
//! `0..I` in order (one FMA each in the SIMD kernels), so within one kernel
//! a row gives bit-identical results alone or in any batch, and the AVX2
//! and AVX-512 kernels give the same bits (`oracle`: both are the panel
//! algorithm on `simd::Fused`, whatever the lane count).

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
pub(crate) mod oracle;
mod panel;
pub(crate) mod scalar;

/// The activation applied after a layer (hidden layers use the model's,
/// the last layer none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Act {
    Identity,
    Relu,
    Tanh,
    Swish,
    Sigmoid,
}

impl From<crate::Activation> for Act {
    fn from(a: crate::Activation) -> Act {
        match a {
            crate::Activation::Relu => Act::Relu,
            crate::Activation::Tanh => Act::Tanh,
            crate::Activation::Swish => Act::Swish,
            crate::Activation::Sigmoid => Act::Sigmoid,
        }
    }
}

/// One cache line of floats: gives buffers 64-byte alignment so every
/// panel load and store is aligned.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Line([f32; 16]);

/// A zero-initialised, 64-byte-aligned `f32` buffer.
#[derive(Debug, Clone)]
pub(crate) struct AlignedBuf {
    lines: Vec<Line>,
    len: usize,
}

impl AlignedBuf {
    pub(crate) fn zeros(len: usize) -> AlignedBuf {
        AlignedBuf {
            lines: vec![Line([0.0; 16]); len.div_ceil(16).max(1)],
            len,
        }
    }
    pub(crate) fn len(&self) -> usize {
        self.len
    }
    pub(crate) fn as_mut_slice(&mut self) -> &mut [f32] {
        // SAFETY: `lines` holds at least `len` contiguous, initialised f32s
        // (`Line` is `repr(C)` over `[f32; 16]`); unique access through
        // `&mut self`.
        unsafe { std::slice::from_raw_parts_mut(self.lines.as_mut_ptr().cast::<f32>(), self.len) }
    }
    pub(crate) fn as_ptr(&self) -> *const f32 {
        self.lines.as_ptr().cast::<f32>()
    }
    pub(crate) fn as_mut_ptr(&mut self) -> *mut f32 {
        self.lines.as_mut_ptr().cast::<f32>()
    }
}

/// A dense layer laid out for a kernel with `lanes` floats per vector.
///
/// The outputs are cut into `panels` of `lanes` (the last one zero-padded);
/// `weight[(i * panels + p) * lanes + l] = W[p * lanes + l][i]`, so one
/// aligned vector load gives one input's weights for a whole panel and
/// the weights are read front to back.
#[derive(Debug, Clone)]
pub(crate) struct Packed {
    pub(crate) inputs: usize,
    pub(crate) outputs: usize,
    pub(crate) panels: usize,
    pub(crate) weight: AlignedBuf,
    pub(crate) bias: AlignedBuf,
    pub(crate) act: Act,
}

impl Packed {
    /// Packs a row-major `outputs x inputs` weight matrix.
    pub(crate) fn new(
        inputs: usize,
        outputs: usize,
        weight: &[f32],
        bias: &[f32],
        act: Act,
        lanes: usize,
    ) -> Packed {
        let panels = outputs.div_ceil(lanes);
        let mut w = AlignedBuf::zeros(inputs * panels * lanes);
        let mut b = AlignedBuf::zeros(panels * lanes);
        let ws = w.as_mut_slice();
        for o in 0..outputs {
            let (p, l) = (o / lanes, o % lanes);
            for i in 0..inputs {
                ws[(i * panels + p) * lanes + l] = weight[o * inputs + i];
            }
        }
        b.as_mut_slice()[..outputs].copy_from_slice(bias);
        Packed {
            inputs,
            outputs,
            panels,
            weight: w,
            bias: b,
            act,
        }
    }
}

#[cfg(test)]
mod tests;
