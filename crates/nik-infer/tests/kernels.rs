//! The SIMD kernels bit for bit against their portable reference
//! (`simd::Fused`: the same operations, exactly rounded, in portable code),
//! whose bits the unit tests pin on any machine.
//!
//! Its own harness (`harness = false`, libtest-mimic): a test of a kernel
//! this CPU lacks reports `ignored (needs avx512f; this CPU lacks it)`,
//! never `ok`, and `--include-ignored` (scripts/test) cannot turn it into
//! a pass: the decision is taken at run time, from the CPU.

use libtest_mimic::{Arguments, Completion, Failed, Trial};
use nik_infer::testing::{
    LANE_FUNCTIONS, fused_lanes, fused_outputs, kernel_lanes, kernel_outputs, kernel_shape,
    lane_inputs, random_model,
};
use nik_infer::{Activation, KERNEL_ENV, Kernel, Network, OutputMode};

/// A test of `kernel` that reports itself ignored, with the reason, where
/// this CPU lacks the kernel.
fn on(kernel: Kernel, what: &str, check: fn(Kernel) -> Result<(), Failed>) -> Trial {
    Trial::ignorable_test(format!("{kernel}_{what}"), move || {
        if !kernel.is_available() {
            return Ok(Completion::ignored_with(format!(
                "needs {}; this CPU lacks it",
                kernel.features()
            )));
        }
        check(kernel).map(|()| Completion::Completed)
    })
}

/// Equal bits, NaN as one value (its payload means nothing).
fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Every lane function of the kernel's lane on every 65,537th bit pattern
/// and a dense grid: the bits of `Fused`.
fn lanes_are_the_fused_reference(kernel: Kernel) -> Result<(), Failed> {
    let (mut checked, mut wrong, mut first) = (0usize, 0usize, None);
    for a in lane_inputs() {
        let got = kernel_lanes(kernel, &a).expect("available");
        let want = fused_lanes(&a);
        for (f, (g, w)) in got.iter().zip(&want).enumerate() {
            for l in 0..16 {
                checked += 1;
                if !same(g[l], w[l]) {
                    wrong += 1;
                    first.get_or_insert_with(|| {
                        format!(
                            "{} at x = {:e} ({:#010x}): {:e} ({:#010x}), Fused {:e} ({:#010x})",
                            LANE_FUNCTIONS[f],
                            a[l],
                            a[l].to_bits(),
                            g[l],
                            g[l].to_bits(),
                            w[l],
                            w[l].to_bits()
                        )
                    });
                }
            }
        }
    }
    match first {
        None => Ok(()),
        Some(first) => Err(format!("{wrong} of {checked} values differ; first: {first}").into()),
    }
}

/// The kernel's outputs on the fixed test networks (every activation, one
/// row and tiles): the bits of the panel algorithm on `Fused`.
fn outputs_are_the_fused_reference(kernel: Kernel) -> Result<(), Failed> {
    let got = kernel_outputs(kernel).expect("available");
    let (lanes, tile_rows) = kernel_shape(kernel);
    let want = fused_outputs(lanes, tile_rows);
    assert_eq!(got.len(), want.len());
    let wrong: Vec<usize> = (0..got.len()).filter(|&i| !same(got[i], want[i])).collect();
    match wrong.first() {
        None => Ok(()),
        Some(&i) => Err(format!(
            "{} of {} outputs differ; first [{i}]: {:e}, Fused {:e}",
            wrong.len(),
            got.len(),
            got[i],
            want[i]
        )
        .into()),
    }
}

/// A network built without a kernel named runs on `NIK_KERNEL`'s choice
/// (the best of this CPU when unset).
fn networks_run_on_the_chosen_kernel() -> Result<(), Failed> {
    let value = std::env::var_os(KERNEL_ENV);
    let want = Kernel::choose(value.as_deref()).map_err(|e| e.to_string())?;
    assert_eq!(Kernel::detect(), want);
    let robot = nik_kinematics::preset("sim").unwrap();
    let model = random_model(&robot, &[9], Activation::Swish, OutputMode::Residual, 1);
    assert_eq!(Network::new(&model).kernel(), want);
    eprintln!("{KERNEL_ENV}={value:?}: {want}");
    Ok(())
}

fn main() {
    let args = Arguments::from_args();
    let mut trials = vec![Trial::test(
        "networks_run_on_the_chosen_kernel",
        networks_run_on_the_chosen_kernel,
    )];
    for kernel in [Kernel::Avx512, Kernel::Avx2] {
        trials.push(on(
            kernel,
            "lanes_are_the_fused_reference",
            lanes_are_the_fused_reference,
        ));
        trials.push(on(
            kernel,
            "outputs_are_the_fused_reference",
            outputs_are_the_fused_reference,
        ));
    }
    libtest_mimic::run(&args, trials).exit();
}
