//! The fuzz engine shared by `fuzz_cli` (presets and TOML robots) and
//! `fuzz_urdf` (URDF arms, pose targets, every solver, pose models, batch
//! targets, search specs): a seeded generator's building blocks, the
//! runner that replays each case under a memory limit and a timeout, and
//! the oracle every invocation is judged by.
//!
//! Each case is checked for:
//!
//! - no panic (`panicked` on stderr), no abort (death by a signal), no hang
//!   (killed after [`TIMEOUT`]);
//! - a refusal exits non-zero with a message (`error: ...`) on stderr, and
//!   where the case's one hostile value has a word the message must name
//!   (the offending value, the joint), that word is in it;
//! - a failed command leaves its case folder exactly as it was;
//! - a successful one prints no non-finite number on stdout or in the
//!   files it wrote, and the datasets and models it wrote read back;
//! - no silent acceptance: a case with an absurd value must be refused,
//!   one with a clampable value refused or warned about;
//! - every IK answer (`nik ik`, single or batch) checked by forward
//!   kinematics computed here, in-process with nik-kinematics (not the
//!   CLI's ik code path): the residuals it claims are the ones FK gives,
//!   the joints are inside the limits, `converged` (an exit 0 of a
//!   converging solver, a batch row's flag) means FK's residual is within
//!   the requested tolerance (position and orientation), a direct network
//!   answer that misses by over 1 mm (0.5°) says so on stderr, and a
//!   batch's summary counts exactly its converged rows.
//!
//! [`run_corpus`] runs the fixed corpus (the caller's pinned cases, one per
//! known finding, and `NIK_FUZZ_CASES` cases of seed `NIK_FUZZ_SEED`,
//! default the caller's), then, when
//! `NIK_FUZZ_FRESH_SEED` is set (scripts/test sets a fresh one each run)
//! and `NIK_FUZZ_SEED` is not, `NIK_FUZZ_FRESH_CASES` cases (default half
//! the corpus) of that seed;
//! every pass prints its seed, size and counts, and every finding its
//! exact command line (`$FIX` for the fixture folder, `$CASE` for the
//! case's own).
//!
//! This file holds the shared types and the corpus runner; the case
//! builder, the runner of one case and the FK oracle are its submodules.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::os::unix::fs::FileTypeExt;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nik_infer::SolverKind;
use nik_kinematics::{Pose, Robot, transform::angle_between};

mod builder;
mod oracle;
mod run;
pub use builder::Builder;
use run::{Outcome, run_case, snapshot};

/// The binary under test: `NIK_FUZZ_BIN` (a frozen copy, for a long run
/// while the tree is rebuilt), else cargo's.
pub fn nik_bin() -> PathBuf {
    std::env::var_os("NIK_FUZZ_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(crate::common::nik_bin)
}

/// IK answers checked by FK (single answers and batch rows), this process.
static CHECKED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn checked_one() {
    CHECKED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

/// A case still running after this is a hang.
pub const TIMEOUT: Duration = Duration::from_secs(60);

pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(default)
}

/// SplitMix64: a tiny seeded generator (no dependency).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// How a value must be treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    /// Anything goes (a sane value, or one whose outcome is not fixed).
    Fine,
    /// May be accepted with a warning, or refused (clamped current joints).
    Clamp,
    /// Must be refused.
    Absurd,
}
pub use Class::{Absurd, Clamp, Fine};

pub type Pool = &'static [(&'static str, Class)];

/// The shared inputs of a test binary, made once (with `nik` itself).
pub struct Fixtures {
    _dir: tempfile::TempDir,
    pub root: PathBuf,
}

impl Fixtures {
    pub fn new() -> Fixtures {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().to_path_buf();
        Fixtures { _dir: dir, root }
    }

    /// Runs `nik ARGS` in the fixture folder; it must succeed.
    pub fn run(&self, args: &[&str]) {
        let out = Command::new(nik_bin())
            .args(args)
            .current_dir(&self.root)
            .env("NIK_LOG", "warn")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "fixture {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    /// The stdout of `nik ARGS` in the fixture folder; it must succeed.
    pub fn output(&self, args: &[&str]) -> String {
        let out = Command::new(nik_bin())
            .args(args)
            .current_dir(&self.root)
            .env("NIK_LOG", "warn")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "fixture {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    }

    pub fn file(&self, name: &str) -> String {
        self.root.join(name).display().to_string()
    }
}

impl Default for Fixtures {
    fn default() -> Self {
        Fixtures::new()
    }
}

/// One hostile choice: its class, what it was for, and a word a refusal
/// must name when it is the case's only hostile choice.
#[derive(Debug, Clone)]
pub struct Mark {
    pub class: Class,
    pub what: String,
    pub names: Option<String>,
}

/// One generated invocation.
pub struct Case {
    pub index: usize,
    /// A pinned case's name (a known finding it guards), else None.
    pub label: Option<String>,
    pub dir: PathBuf,
    pub args: Vec<String>,
    pub marks: Vec<Mark>,
    /// Hostile choices made (marked or not).
    pub hostile: usize,
    /// Whether stdout is JSON.
    pub json: bool,
}

/// What went wrong with one case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Finding {
    Panic,
    Abort,
    Hang,
    NoMessage,
    VagueMessage,
    OutputLeft,
    NonFinite,
    SilentAcceptance,
    FalseConverged,
    WrongResidual,
    OutsideLimits,
    BadSummary,
    RoundTrip,
    WrongVerdict,
}

// --- The runner -------------------------------------------------------------

pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,+:$".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// A generator: case `index` of a corpus drawn from `rng`, its folder
/// under `root`.
pub type Build<'f> = dyn Fn(usize, &mut Rng, &Fixtures, &Path) -> Case + Sync + 'f;

/// The pinned cases of the fixed corpus (one per known finding), their
/// folders under `root`.
pub type Pinned<'f> = dyn Fn(&Fixtures, &Path) -> Vec<Case> + Sync + 'f;

/// One pass: `cases_n` cases of `seed`. Returns the summary line, the
/// report of findings and whether the pass was clean.
fn run_pass(
    name: &str,
    fix: &Fixtures,
    build: &Build,
    pinned: Option<&Pinned>,
    seed: u64,
    cases_n: usize,
    jobs: usize,
) -> (String, String, bool) {
    let work = tempfile::tempdir().unwrap();
    let mut rng = Rng(seed);
    let mut cases: Vec<Case> = pinned.map(|p| p(fix, work.path())).unwrap_or_default();
    let n_pinned = cases.len();
    cases.extend((0..cases_n).map(|i| build(i, &mut rng, fix, work.path())));
    let started = Instant::now();
    let checked_before = CHECKED.load(std::sync::atomic::Ordering::Relaxed);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<(usize, Outcome)>> = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    if i >= cases.len() {
                        break;
                    }
                    let o = run_case(&cases[i]);
                    results.lock().unwrap().push((i, o));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|(i, _)| *i);
    let fix_s = fix.root.display().to_string();
    let mut counts: BTreeMap<Finding, usize> = BTreeMap::new();
    let (mut succeeded, mut refused) = (0, 0);
    let mut report = String::new();
    for (i, o) in &results {
        let case = &cases[*i];
        if o.ok {
            succeeded += 1;
        } else {
            refused += 1;
        }
        if o.findings.is_empty() {
            continue;
        }
        let case_s = case.dir.display().to_string();
        let line: Vec<String> = case
            .args
            .iter()
            .map(|a| {
                let a = a.replace(&case_s, "$CASE").replace(&fix_s, "$FIX");
                // A huge argument (a 64 KiB name) is shown by its length.
                if a.len() > 300 {
                    let head: String = a.chars().take(60).collect();
                    format!("<{} bytes: {head}…>", a.len())
                } else {
                    shell_quote(&a)
                }
            })
            .collect();
        for (f, detail) in &o.findings {
            *counts.entry(*f).or_default() += 1;
            let detail = detail.replace(&case_s, "$CASE").replace(&fix_s, "$FIX");
            let which = match &case.label {
                Some(l) => format!("known case {l}"),
                None => format!("case {}", case.index),
            };
            let _ = writeln!(
                report,
                "{which} [{f:?}]: nik {}\n    {detail}",
                line.join(" ")
            );
        }
    }
    let c = |f: Finding| counts.get(&f).copied().unwrap_or(0);
    let summary = format!(
        "{name}: seed {seed}, {cases_n} invocations{} ({succeeded} succeeded, {refused} refused; \
         {} IK answers checked by FK) in {:.1} s: \
         {} panics, {} aborts, {} hangs, {} refusals without a message, {} vague refusals, \
         {} outputs left after a failure, {} non-finite outputs, {} silent acceptances, \
         {} false `converged`, {} wrong residuals, {} answers outside the limits, {} bad summaries, \
         {} URDF exports that differ, {} inconsistent collision verdicts",
        if n_pinned > 0 {
            format!(" and {n_pinned} pinned cases")
        } else {
            String::new()
        },
        CHECKED.load(std::sync::atomic::Ordering::Relaxed) - checked_before,
        started.elapsed().as_secs_f64(),
        c(Finding::Panic),
        c(Finding::Abort),
        c(Finding::Hang),
        c(Finding::NoMessage),
        c(Finding::VagueMessage),
        c(Finding::OutputLeft),
        c(Finding::NonFinite),
        c(Finding::SilentAcceptance),
        c(Finding::FalseConverged),
        c(Finding::WrongResidual),
        c(Finding::OutsideLimits),
        c(Finding::BadSummary),
        c(Finding::RoundTrip),
        c(Finding::WrongVerdict),
    );
    // The case folders go with `work`; keep them for a look when asked.
    if std::env::var_os("NIK_FUZZ_KEEP").is_some() {
        let kept = work.keep();
        let _ = writeln!(report, "(case folders kept in {})", kept.display());
    }
    (summary, report, counts.is_empty())
}

/// The fixed corpus (the pinned cases, `NIK_FUZZ_CASES` generated ones of
/// `NIK_FUZZ_SEED`), then a fresh seed's pass where `NIK_FUZZ_FRESH_SEED`
/// is set; fails on any finding or on fixtures that changed.
pub fn run_corpus(
    name: &str,
    fix: &Fixtures,
    build: &Build,
    pinned: Option<&Pinned>,
    default_cases: usize,
    default_seed: u64,
) {
    let cases_n: usize = env_or("NIK_FUZZ_CASES", default_cases);
    let jobs: usize = env_or("NIK_FUZZ_JOBS", 2usize).max(1);
    let mut passes = vec![(env_or("NIK_FUZZ_SEED", default_seed), cases_n)];
    if std::env::var_os("NIK_FUZZ_SEED").is_none()
        && let Some(fresh) = std::env::var("NIK_FUZZ_FRESH_SEED")
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok())
    {
        passes.push((fresh, env_or("NIK_FUZZ_FRESH_CASES", cases_n.div_ceil(2))));
    }
    let fixtures_before = snapshot(&fix.root);
    let mut failed = Vec::new();
    for (k, (seed, n)) in passes.into_iter().enumerate() {
        // The pinned cases belong to the fixed corpus.
        let pins = if k == 0 { pinned } else { None };
        let (summary, report, clean) = run_pass(name, fix, build, pins, seed, n, jobs);
        // Straight to stderr, past the test harness's capture: the counts
        // show in every run, passed or not.
        let _ = writeln!(std::io::stderr(), "{summary}");
        if !report.is_empty() {
            let _ = writeln!(std::io::stderr(), "{report}");
        }
        if !clean {
            failed.push(format!(
                "{summary}\n(rerun: NIK_FUZZ_SEED={seed} NIK_FUZZ_CASES={n} cargo test --release -p nik --test {name})\n{report}"
            ));
        }
    }
    // The fixtures are inputs only: nothing may have touched them.
    if snapshot(&fix.root) != fixtures_before {
        failed.push(format!("{name}: THE FIXTURES WERE MODIFIED"));
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}
