//! Test support shared by the workspace's test binaries; not part of the
//! API.
//!
//! [`run_python`] runs a Python peer (an oracle script) the way every
//! peer test does: `$PYTHON` (scripts/test's venv) or `python3`, its
//! output in the failure.
//!
//! The zero-allocation tests of this crate and of `nik-infer` need the
//! same counting global allocator. A test binary cannot share code with
//! another crate's tests except through a library, and `nik-infer`
//! depends on this crate, so the one definition lives here: each binary
//! installs it with `#[global_allocator]` and reads [`allocations`].

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// A global allocator that defers to [`System`] and counts the
/// allocations (not the frees) made on each thread. Install it in a test
/// binary with `#[global_allocator] static GLOBAL: CountingAlloc =
/// CountingAlloc;`.
pub struct CountingAlloc;

thread_local! {
    // Per thread, so the test harness's own threads do not count.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    ALLOCATIONS.with(|c| c.set(c.get() + 1));
}

// SAFETY: defers to the system allocator; only counts.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations made so far on this thread while [`CountingAlloc`] is the
/// global allocator (always 0 otherwise).
pub fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

/// Panics unless [`CountingAlloc`] is installed and counting: a test
/// binary calls this in a test of its own, so that a zero count elsewhere
/// means no allocation rather than no counter.
pub fn assert_counting() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 10]);
    assert_eq!(allocations(), before + 1, "CountingAlloc is not installed");
    drop(v);
}

/// Runs the Python script `script` with `args` (the interpreter is
/// `$PYTHON`, or `python3`) and returns its stdout; a script that cannot
/// start or fails panics with its stdout and stderr (a missing peer is a
/// failure, never a pass).
pub fn run_python(script: &std::path::Path, args: &[&str]) -> String {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let out = std::process::Command::new(&python)
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{python} does not run: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{} {args:?} failed:\n{stdout}{}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}
