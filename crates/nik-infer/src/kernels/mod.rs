//! The dense-layer kernels, one module per instruction set.
//!
//! Every kernel computes, for a tile of `R` rows, `y = act(W x + b)` for each
//! layer in turn, with the weights in the panel layout of [`Packed`]. For
//! one output lane the accumulation order is always bias, then inputs
//! `0..I` in order (one FMA each in the SIMD kernels), so within one kernel
//! a row gives bit-identical results alone or in any batch.

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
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
    pub(crate) fn as_slice(&self) -> &[f32] {
        // SAFETY: `lines` holds at least `len` contiguous, initialised f32s
        // (`Line` is `repr(C)` over `[f32; 16]`).
        unsafe { std::slice::from_raw_parts(self.lines.as_ptr().cast::<f32>(), self.len) }
    }
    pub(crate) fn as_mut_slice(&mut self) -> &mut [f32] {
        // SAFETY: as in `as_slice`, with unique access through `&mut self`.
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

/// The f32 exp of Cephes `expf` (Moshier): `x = n ln2 + r`, a degree-6
/// polynomial in `r`, times `2^n`. About 1 ulp over the clamped range.
/// Written for one lane; the SIMD kernels follow it step by step.
pub(crate) mod expf {
    /// Inputs are clamped to this range: `exp(-87)` is still a normal
    /// float and `exp(88)` is finite (`round(88 * log2 e) = 127`).
    pub(crate) const LO: f32 = -87.0;
    pub(crate) const HI: f32 = 88.0;
    /// `swish(x) = max(x, SWISH_LO) * sigmoid(x)`: below -88 the true value
    /// is under 1e-36, but `x * sigmoid(x)` with the clamped exp would grow
    /// with |x|.
    pub(crate) const SWISH_LO: f32 = -88.0;
    pub(crate) const LOG2E: f32 = std::f32::consts::LOG2_E;
    /// `ln 2 = C1 + C2`, C1 exact in few bits so `n * C1` is exact.
    pub(crate) const C1: f32 = 0.693_359_4;
    pub(crate) const C2: f32 = -0.000_212_194_44;
    pub(crate) const P: [f32; 6] = [
        0.000_198_756_91,
        0.001_398_199_9,
        0.008_333_452,
        0.041_665_796,
        0.166_666_66,
        0.5,
    ];
    /// Cephes `tanhf` for `|x| < 0.625`: `x + x^3 * Q(x^2)`.
    pub(crate) const TANH_SMALL: f32 = 0.625;
    pub(crate) const Q: [f32; 5] = [
        -0.005_704_988_7,
        0.020_639_088,
        -0.053_739_715,
        0.133_314_42,
        -0.333_332_8,
    ];

    /// `exp(x)` for one lane, as the SIMD kernels compute it.
    #[inline]
    pub(crate) fn exp(x: f32) -> f32 {
        let x = x.clamp(LO, HI);
        let n = (x * LOG2E).round_ties_even();
        let r = x - n * C1 - n * C2;
        let mut p = P[0];
        for &c in &P[1..] {
            p = p * r + c;
        }
        let y = p * (r * r) + r + 1.0;
        // 2^n by building the exponent bits; n is in [-126, 127].
        y * f32::from_bits(((n as i32 + 127) as u32) << 23)
    }

    #[inline]
    pub(crate) fn sigmoid(x: f32) -> f32 {
        1.0 / (1.0 + exp(-x))
    }

    #[inline]
    pub(crate) fn swish(x: f32) -> f32 {
        x.max(SWISH_LO) * sigmoid(x)
    }

    #[inline]
    pub(crate) fn tanh(x: f32) -> f32 {
        let a = x.abs();
        if a < TANH_SMALL {
            let z = x * x;
            let mut q = Q[0];
            for &c in &Q[1..] {
                q = q * z + c;
            }
            q * z * x + x
        } else {
            (1.0 - 2.0 / (exp(2.0 * a) + 1.0)).copysign(x)
        }
    }
}

#[cfg(test)]
mod tests;
