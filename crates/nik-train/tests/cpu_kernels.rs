//! The CPU engine's checks on its AVX-512 paths (nik's matrix products,
//! 16-lane activations and transposes); the unit tests run the same checks
//! on the portable paths.
//!
//! Its own harness (`harness = false`, libtest-mimic): on a CPU without
//! AVX-512 every test here reports `ignored (needs avx512f; this CPU lacks
//! it)`, never `ok`, and `--include-ignored` (scripts/test) cannot turn it
//! into a pass: the decision is taken at run time, from the CPU.

use libtest_mimic::{Arguments, Completion, Trial};
use nik_infer::Kernel;
use nik_train::cpu::MatKernel;
use nik_train::cpu::checks;

/// A test that needs AVX-512 and reports itself ignored, with the reason,
/// where this CPU lacks it.
fn avx512(name: &str, check: fn()) -> Trial {
    Trial::ignorable_test(format!("avx512_{name}"), move || {
        if !Kernel::Avx512.is_available() {
            return Ok(Completion::ignored_with(format!(
                "needs {}; this CPU lacks it",
                Kernel::Avx512.features()
            )));
        }
        check();
        Ok(Completion::Completed)
    })
}

fn main() {
    let args = Arguments::from_args();
    let trials = vec![
        avx512("matmul_matches_f64", || {
            checks::matmul_matches_f64(MatKernel::Avx512)
        }),
        avx512("activations_match_f64", || {
            checks::activations_match_f64(Kernel::Avx512)
        }),
        avx512("transposes_are_transposes", || {
            checks::transposes_are_transposes(Kernel::Avx512)
        }),
        avx512("gradients_match_finite_differences", || {
            checks::gradients_match_finite_differences(MatKernel::Avx512)
        }),
        avx512("parts_sum_to_the_whole_batch", || {
            checks::parts_sum_to_the_whole_batch(MatKernel::Avx512)
        }),
    ];
    // Against burn's autodiff where the `gpu` feature brings burn (the
    // test command turns it on).
    #[cfg(feature = "gpu")]
    let trials: Vec<Trial> = trials
        .into_iter()
        .chain([
            avx512("forward_matches_burn", || {
                nik_train::cpu::burn_checks::forward_matches_burn(MatKernel::Avx512)
            }),
            avx512("gradients_match_burn", || {
                nik_train::cpu::burn_checks::gradients_match_burn(MatKernel::Avx512)
            }),
        ])
        .collect();
    libtest_mimic::run(&args, trials).exit();
}
