//! The CPU engine allocates nothing per batch once its buffers exist
//! (with its own AVX-512 kernel; the `gemm` crate allocates per call).
//! Its own test binary: the counting allocator sees this test only.
//!
//! Its own harness too (`harness = false`, libtest-mimic): on a CPU
//! without AVX-512 the test reports `ignored (needs avx512f; this CPU
//! lacks it)`, never `ok`, whatever `--include-ignored` says. It runs on
//! the harness's main thread (one test thread), so nothing else of the
//! harness allocates while it counts.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use libtest_mimic::{Arguments, Completion, Trial};
use nik_infer::{Activation, Dense, Kernel};
use nik_train::cpu::{CpuMlp, CpuOptimizer, DataParallel, MatKernel};
use nik_train::{KerasConfig, LossKind, OptimizerKind};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    let mut args = Arguments::from_args();
    args.test_threads = Some(1);
    let trial = Trial::ignorable_test("batches_allocate_nothing", || {
        if !Kernel::Avx512.is_available() {
            return Ok(Completion::ignored_with(format!(
                "needs {}; this CPU lacks it, and the gemm fallback allocates",
                Kernel::Avx512.features()
            )));
        }
        batches_allocate_nothing();
        Ok(Completion::Completed)
    });
    libtest_mimic::run(&args, vec![trial]).exit();
}

/// With nik's AVX-512 products (named: `NIK_KERNEL` may choose `gemm` for
/// the rest of the process).
fn batches_allocate_nothing() {
    let sizes = [6usize, 128, 128, 64, 3];
    let layers: Vec<Dense> = sizes
        .windows(2)
        .enumerate()
        .map(|(k, w)| Dense {
            inputs: w[0],
            outputs: w[1],
            weight: (0..w[0] * w[1])
                .map(|i| ((i * 7 + k) % 13) as f32 / 13.0 - 0.5)
                .collect(),
            bias: vec![0.01; w[1]],
        })
        .collect();
    let mut mlp = CpuMlp::from_dense(&layers);
    let rows = 450;
    let x: Vec<f32> = (0..rows * 6)
        .map(|i| (i % 17) as f32 / 17.0 - 0.5)
        .collect();
    let y: Vec<f32> = (0..rows * 3).map(|i| (i % 5) as f32 / 5.0).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut dp = DataParallel::with_kernel(&mlp, 2, rows, MatKernel::Avx512);
    let mut opt = CpuOptimizer::new(KerasConfig::new(OptimizerKind::Adam), mlp.len());
    let mut grads = vec![0.0; mlp.len()];
    let mut batch = |mlp: &mut CpuMlp, dp: &mut DataParallel| {
        let l = dp.gradients(
            &pool,
            mlp,
            Activation::Swish,
            LossKind::Mse,
            &x,
            &y,
            rows,
            &mut grads,
        );
        opt.step(1e-3, mlp.params_mut(), &grads);
        l
    };
    // As `train` does: the loop runs on one of the pool's threads, so a
    // batch's parts go to the pool's own deques (a call from outside would
    // go through rayon's global injector, which allocates a block every 63
    // jobs). Warm up first: the threads start, lazily initialised statics
    // and the deques' buffers settle.
    // Every worker has started (its thread-local set-up allocates) before
    // anything is counted: under load a worker may start late.
    pool.broadcast(|_| ());
    let (before, first, last) = pool.install(|| {
        for _ in 0..3 {
            batch(&mut mlp, &mut dp);
        }
        pool.broadcast(|_| ());
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut first = 0.0;
        let mut last = 0.0;
        for i in 0..20 {
            let l = batch(&mut mlp, &mut dp);
            if i == 0 {
                first = l;
            }
            last = l;
        }
        (before, first, last)
    });
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations during 20 batches");
    assert!(last < first, "training lowers the loss: {first} -> {last}");
}
