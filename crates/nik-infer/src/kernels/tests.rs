//! Every kernel's outputs, bit for bit, on fixed layers (`oracle::outputs`):
//! the portable kernel's pinned, and the SIMD kernels' reference
//! (`simd::Fused` lanes with each kernel's lane count and tile) pinned.
//! `tests/kernels.rs` holds the AVX2 and AVX-512 kernels bit-equal to that
//! reference (and reports a kernel this CPU lacks as ignored), so these
//! pins, which any machine checks, pin them too.

use crate::Kernel;
use crate::testing::{fused_outputs, kernel_outputs};

/// FNV-1a over the bits.
fn hash(v: &[f32]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for x in v {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// Unchanged since the pin was taken from the hand-written scalar kernel
/// that the one panel body replaced.
#[test]
fn scalar_outputs_are_pinned() {
    let h = hash(&kernel_outputs(Kernel::Scalar).unwrap());
    assert_eq!(h, 0x43bb_ec5e_c075_0140, "scalar: {h:#x}");
}

/// Taken on an AVX2-only AMD CPU, valid on any (`Fused` is exactly
/// rounded IEEE arithmetic). The AVX2 shape (8 lanes, tiles of 4) and the
/// AVX-512 one (16 lanes, tiles of 6) draw their tiles' inputs apart,
/// hence two pins.
#[test]
fn fused_outputs_are_pinned() {
    let avx2 = hash(&fused_outputs(8, 4));
    let avx512 = hash(&fused_outputs(16, 6));
    assert_eq!(avx2, 0xefef_0a7f_18ee_c24d, "Fused, AVX2 shape: {avx2:#x}");
    assert_eq!(
        avx512, 0x4200_4f03_9e04_e158,
        "Fused, AVX-512 shape: {avx512:#x}"
    );
}

/// What each value of `NIK_KERNEL` selects on this CPU (pure: the
/// variable itself is read once per process, by `Kernel::detect`).
#[test]
fn nik_kernel_values() {
    use std::ffi::OsStr;

    use crate::KernelChoiceError;
    let choose = |v: &str| Kernel::choose(Some(OsStr::new(v)));
    let best = Kernel::best();
    assert!(best.is_available());
    assert_eq!(Kernel::choose(None), Ok(best));
    for v in ["", "auto", " AUTO "] {
        assert_eq!(choose(v), Ok(best), "{v:?}");
    }
    for k in Kernel::ALL {
        let got = choose(&format!(" {} ", k.name().to_uppercase()));
        if k.is_available() {
            assert_eq!(got, Ok(k));
        } else {
            let e = got.unwrap_err();
            assert_eq!(e, KernelChoiceError::Unavailable { kernel: k });
            assert_eq!(
                e.to_string(),
                format!(
                    "NIK_KERNEL={k}: this CPU lacks {}; unset it or choose auto, or a kernel this CPU has",
                    k.features()
                )
            );
        }
    }
    assert!(Kernel::Scalar.is_available());
    let e = choose("avx3").unwrap_err();
    assert_eq!(
        e.to_string(),
        "NIK_KERNEL=\"avx3\" is not a kernel; expected auto, avx512, avx2, scalar"
    );
}
