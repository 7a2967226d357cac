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
}

pub struct Builder<'a> {
    pub rng: &'a mut Rng,
    pub fix: &'a Fixtures,
    pub dir: PathBuf,
    pub args: Vec<String>,
    pub marks: Vec<Mark>,
    /// Hostile choices left for this case (so most cases have one, and
    /// one refusal does not hide what else would be wrong).
    pub budget: usize,
    pub hostile_used: usize,
    pub json: bool,
    pub label: Option<String>,
}

impl<'a> Builder<'a> {
    pub fn new(index: usize, rng: &'a mut Rng, fix: &'a Fixtures, root: &Path) -> Builder<'a> {
        let dir = root.join(format!("case-{index:04}"));
        std::fs::create_dir_all(&dir).unwrap();
        let mut b = Builder {
            rng,
            fix,
            dir,
            args: Vec::new(),
            marks: Vec::new(),
            budget: 0,
            hostile_used: 0,
            json: false,
            label: None,
        };
        // 15 % of the cases sane, 70 % with one hostile choice, 15 % with up to four.
        b.budget = match b.rng.below(100) {
            0..=14 => 0,
            15..=84 => 1,
            _ => 4,
        };
        b
    }

    /// A pinned case `label` (its folder `known-LABEL`): no random
    /// choices of its own; `hostile` says how many hostile values it has.
    pub fn pinned(
        label: &str,
        hostile: usize,
        rng: &'a mut Rng,
        fix: &'a Fixtures,
        root: &Path,
    ) -> Builder<'a> {
        let dir = root.join(format!("known-{label}"));
        std::fs::create_dir_all(&dir).unwrap();
        Builder {
            rng,
            fix,
            dir,
            args: Vec::new(),
            marks: Vec::new(),
            budget: 0,
            hostile_used: hostile,
            json: false,
            label: Some(label.to_string()),
        }
    }

    pub fn finish(self, index: usize) -> Case {
        Case {
            index,
            label: self.label,
            dir: self.dir,
            args: self.args,
            marks: self.marks,
            hostile: self.hostile_used,
            json: self.json,
        }
    }

    /// Whether to make a hostile choice now (`percent` when any is left).
    pub fn hostile(&mut self, percent: u64) -> bool {
        if self.budget > 0 && self.rng.chance(percent) {
            self.budget -= 1;
            self.hostile_used += 1;
            true
        } else {
            false
        }
    }
    pub fn arg(&mut self, a: impl Into<String>) {
        self.args.push(a.into());
    }
    pub fn mark(&mut self, class: Class, what: impl Into<String>) {
        if class != Fine {
            self.marks.push(Mark {
                class,
                what: what.into(),
                names: None,
            });
        }
    }
    /// An absurd choice whose refusal must name `word`.
    pub fn mark_naming(&mut self, what: impl Into<String>, word: impl Into<String>) {
        self.marks.push(Mark {
            class: Absurd,
            what: what.into(),
            names: Some(word.into()),
        });
    }
    /// A value from `pool` (mostly a sane one) for `what`.
    pub fn value(&mut self, pool: Pool, what: &str) -> String {
        let (v, c) = if self.hostile(35) {
            *self.rng.pick(pool)
        } else {
            pool[0]
        };
        self.mark(c, format!("{what} {v}"));
        v.to_string()
    }
    pub fn opt(&mut self, percent: u64, flag: &str, pool: Pool) {
        if self.rng.chance(percent) {
            let v = self.value(pool, flag);
            self.arg(flag);
            self.arg(v);
        }
    }
    pub fn list(&mut self, n: usize, pool: Pool, what: &str) -> String {
        (0..n)
            .map(|_| self.value(pool, what))
            .collect::<Vec<_>>()
            .join(",")
    }
    /// A corrupted copy of fixture `name` in the case folder.
    pub fn corrupt(&mut self, name: &str) -> String {
        let b = std::fs::read(self.fix.root.join(name)).unwrap();
        let ext = Path::new(name)
            .extension()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        self.corrupt_bytes(b, &ext)
    }
    /// `bytes` corrupted, in the case folder: bytes flipped, cut short or
    /// a number replaced by a hostile one. Its outcome is not fixed (the
    /// damage may be harmless), so it is marked Fine.
    pub fn corrupt_bytes(&mut self, mut b: Vec<u8>, ext: &str) -> String {
        for _ in 0..1 + self.rng.below(3) {
            match self.rng.below(4) {
                0 if !b.is_empty() => {
                    let i = self.rng.below(b.len());
                    b[i] ^= 1 << self.rng.below(8);
                }
                1 => {
                    let n = self.rng.below(b.len() + 1);
                    b.truncate(n);
                }
                _ => {
                    // Replace the k-th ASCII number with a hostile one.
                    let text = String::from_utf8_lossy(&b).into_owned();
                    let starts: Vec<usize> = text
                        .char_indices()
                        .filter(|&(i, c)| {
                            c.is_ascii_digit()
                                && (i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric())
                        })
                        .map(|(i, _)| i)
                        .collect();
                    if !starts.is_empty() && text.len() == b.len() {
                        let s = starts[self.rng.below(starts.len())];
                        let e = s + text[s..]
                            .find(|c: char| !(c.is_ascii_digit() || ".eE-+".contains(c)))
                            .unwrap_or(text.len() - s);
                        let with = self
                            .rng
                            .pick(&["1e308", "nan", "-inf", "-0", "1e999", "-1"]);
                        b.splice(s..e, with.bytes());
                    }
                }
            }
        }
        let out = self.dir.join(format!("corrupt-{}.{ext}", self.args.len()));
        std::fs::write(&out, b).unwrap();
        out.display().to_string()
    }
    /// A file of the case's own.
    pub fn write(&mut self, name: &str, bytes: impl AsRef<[u8]>) -> String {
        let p = self.dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    }
    /// An output path of extension `ext`: mostly a fresh file, else
    /// something that must not be replaced. `inputs` are this command's
    /// input files (one may come back as the output, copied into the case
    /// folder first so the fixture stays intact).
    pub fn out(&mut self, ext: &str, inputs: &mut [&mut String]) -> String {
        let fresh = self.dir.join(format!("out.{ext}"));
        let k = if self.hostile(40) {
            7 + self.rng.below(7)
        } else {
            0
        };
        match k {
            0..=6 => fresh.display().to_string(),
            // An existing output folder is fine.
            7 if ext == "d" => {
                let d = self.dir.join("dir.d");
                std::fs::create_dir(&d).unwrap();
                d.display().to_string()
            }
            7 => {
                self.mark(Absurd, "--out: a directory");
                let d = self.dir.join(format!("dir.{ext}"));
                std::fs::create_dir(&d).unwrap();
                std::fs::write(d.join("keep.txt"), "keep").unwrap();
                d.display().to_string()
            }
            8 => {
                self.mark(Absurd, "--out: a FIFO");
                let f = self.dir.join(format!("fifo.{ext}"));
                crate::common::mkfifo(&f);
                f.display().to_string()
            }
            9 => {
                // A symlink to a file of the user's: following it is a
                // choice nik documents, so not marked; a failure must
                // leave both the link and its target as they were.
                let target = self.dir.join(format!("target.{ext}"));
                std::fs::write(&target, "the user's file\n").unwrap();
                let link = self.dir.join(format!("link.{ext}"));
                std::os::unix::fs::symlink(&target, &link).unwrap();
                link.display().to_string()
            }
            10 => {
                // A device node of the case's own (like /dev/full: every
                // write fails), never the machine's.
                self.mark(Absurd, "--out: a device node (full)");
                let f = self.dir.join(format!("full.{ext}"));
                let ok = Command::new("mknod")
                    .arg(&f)
                    .args(["c", "1", "7"])
                    .stderr(Stdio::null())
                    .status()
                    .is_ok_and(|s| s.success());
                if !ok {
                    // No right to make device nodes here: a FIFO instead.
                    crate::common::mkfifo(&f);
                }
                f.display().to_string()
            }
            // Output folders are created when missing.
            11 if ext == "d" => self.dir.join("no/such/out.d").display().to_string(),
            11 => {
                self.mark(Absurd, "--out: in a missing folder");
                self.dir
                    .join("no/such")
                    .join(format!("out.{ext}"))
                    .display()
                    .to_string()
            }
            12 if !inputs.is_empty() => {
                self.mark(Absurd, "--out: one of the inputs");
                let i = self.rng.below(inputs.len());
                let src = PathBuf::from(inputs[i].as_str());
                if src.is_file() {
                    let copy = self.dir.join(format!(
                        "input-{}",
                        src.file_name().unwrap().to_string_lossy()
                    ));
                    std::fs::copy(&src, &copy).unwrap();
                    *inputs[i] = copy.display().to_string();
                }
                inputs[i].clone()
            }
            // Only datasets and predictions pick their format by the
            // extension; a model, ONNX, path or answers file may have any
            // name.
            _ if !["parquet", "csv"].contains(&ext)
                || self.args.first().is_some_and(|a| a == "path")
                || self.args.first().is_some_and(|a| a == "ik") =>
            {
                self.dir.join("out.xlsx").display().to_string()
            }
            _ => {
                self.mark(Absurd, "--out: a wrong extension");
                self.dir.join("out.xlsx").display().to_string()
            }
        }
    }
}

/// Everything under `dir`: kind, size, content hash, link target.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, String> {
    fn walk(dir: &Path, out: &mut BTreeMap<PathBuf, String>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let Ok(meta) = std::fs::symlink_metadata(&p) else {
                continue;
            };
            let ft = meta.file_type();
            let desc = if ft.is_symlink() {
                format!("link -> {}", std::fs::read_link(&p).unwrap().display())
            } else if ft.is_dir() {
                walk(&p, out);
                "dir".into()
            } else if ft.is_fifo() {
                "fifo".into()
            } else if ft.is_file() {
                let bytes = std::fs::read(&p).unwrap_or_default();
                let mut h: u64 = 0xcbf2_9ce4_8422_2325;
                for b in &bytes {
                    h = (h ^ *b as u64).wrapping_mul(0x100_0000_01b3);
                }
                format!("file {} {h:016x}", bytes.len())
            } else {
                "other".into()
            };
            out.insert(p, desc);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, &mut out);
    out
}

/// Non-finite numbers in text: `NaN`, `inf`, `infinity` as words.
pub fn non_finite_words(text: &str) -> Option<String> {
    text.split(|c: char| {
        !(c.is_ascii_alphanumeric() || c == '_' || c == '.' || c == '-' || c == '+')
    })
    .map(|w| w.trim_matches(|c| c == '.' || c == '+' || c == '-'))
    .find(|w| {
        let l = w.to_ascii_lowercase();
        l == "nan" || l == "inf" || l == "infinity"
    })
    .map(str::to_string)
}

/// A JSON `null` or a non-finite string where a number belongs.
pub fn json_non_finite(v: &serde_json::Value, at: &str) -> Option<String> {
    // A model's training record holds its settings, and an unset optional
    // one (no EMA, the optimizer's default rate, no fresh rows) is null:
    // not a number that went non-finite (a non-finite setting is refused
    // before training).
    let unset_setting = at.starts_with("$.training.") && at.matches('.').count() == 2;
    match v {
        serde_json::Value::Null if unset_setting => None,
        serde_json::Value::Null => Some(format!("{at} is null")),
        serde_json::Value::String(s) if non_finite_words(s).is_some() && s.len() < 12 => {
            Some(format!("{at} is \"{s}\""))
        }
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| json_non_finite(x, &format!("{at}[{i}]"))),
        serde_json::Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| json_non_finite(x, &format!("{at}.{k}"))),
        _ => None,
    }
}

/// Checks a file a successful command wrote.
fn check_written(path: &Path, command: &str) -> Option<String> {
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    match ext.as_deref() {
        Some("csv") | Some("md") | Some("toml") | Some("svg") | Some("urdf") => {
            let text = std::fs::read_to_string(path).ok()?;
            if ext.as_deref() == Some("svg") {
                return None;
            }
            non_finite_words(&text).map(|w| format!("{} holds `{w}`", path.display()))
        }
        Some("json") => {
            let text = std::fs::read_to_string(path).ok()?;
            match serde_json::from_str::<serde_json::Value>(&text) {
                Ok(v) => json_non_finite(&v, "$").map(|w| format!("{}: {w}", path.display())),
                Err(e) => Some(format!("{} is not JSON: {e}", path.display())),
            }
        }
        // A dataset written by `nik dataset` reads back (a prediction
        // table has other columns).
        Some("parquet") if command == "dataset" => nik_data::read(path)
            .err()
            .map(|e| format!("{} does not read back: {e}", path.display())),
        Some("nikm") => nik_infer::Model::load(path)
            .err()
            .map(|e| format!("{} does not load: {e}", path.display())),
        _ => None,
    }
}

pub struct Outcome {
    pub findings: Vec<(Finding, String)>,
    pub ok: bool,
}

pub fn run_case(case: &Case) -> Outcome {
    let before = snapshot(&case.dir);
    let started = Instant::now();
    let mut child = Command::new("prlimit")
        // 8 GB of address space: a huge allocation fails in the process
        // (an abort, reported) instead of taking the machine's memory.
        .arg("--as=8000000000")
        .arg("--")
        .arg(nik_bin())
        .args(&case.args)
        .current_dir(&case.dir)
        .env("NIK_LOG", "warn")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("prlimit (util-linux) runs nik");
    // Read both pipes on threads so a chatty child cannot block.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut so, &mut v).ok();
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut se, &mut v).ok();
        v
    });
    let mut hung = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > TIMEOUT {
            hung = true;
            child.kill().ok();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = String::from_utf8_lossy(&t_out.join().unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&t_err.join().unwrap()).into_owned();
    let mut findings = Vec::new();
    let short = |s: &str| s.chars().take(300).collect::<String>();
    if hung {
        findings.push((Finding::Hang, format!("still running after {TIMEOUT:?}")));
    } else if let Some(sig) = status.signal() {
        findings.push((
            Finding::Abort,
            format!("killed by signal {sig}: {}", short(&stderr)),
        ));
    }
    let panicked = stderr.contains("panicked");
    if panicked {
        // The panic's line and message, not the backtrace.
        let at = stderr.find("panicked").unwrap_or(0);
        let from = stderr[..at].rfind('\n').map_or(0, |i| i + 1);
        let what: String = stderr[from..]
            .lines()
            .take(2)
            .collect::<Vec<_>>()
            .join(" / ");
        findings.push((Finding::Panic, short(&what)));
    }
    let ok = status.success();
    let exited = !hung && status.signal().is_none();
    if !ok && exited && !panicked && (!stderr.contains("error") || stderr.trim().is_empty()) {
        findings.push((
            Finding::NoMessage,
            format!("exit {status}, stderr `{}`", short(&stderr)),
        ));
    }
    // A refusal names what it refuses: checked where the case's one
    // hostile choice says what its message must name.
    if !ok
        && exited
        && case.hostile == 1
        && case.marks.len() == 1
        && let Some(word) = &case.marks[0].names
        && !stderr.to_lowercase().contains(&word.to_lowercase())
    {
        findings.push((
            Finding::VagueMessage,
            format!(
                "refused {} without naming `{word}`: {}",
                case.marks[0].what,
                short(&stderr)
            ),
        ));
    }
    let after = snapshot(&case.dir);
    if !ok {
        let mut changes = Vec::new();
        for (p, d) in &after {
            match before.get(p) {
                None => changes.push(format!("new {} ({d})", p.display())),
                Some(b) if b != d => changes.push(format!("changed {} ({b} -> {d})", p.display())),
                _ => {}
            }
        }
        for p in before.keys().filter(|p| !after.contains_key(*p)) {
            changes.push(format!("removed {}", p.display()));
        }
        if !changes.is_empty() {
            findings.push((Finding::OutputLeft, changes.join("; ")));
        }
    } else {
        if case.json {
            let mut bad = None;
            let docs: Vec<&str> = if stdout.trim_start().starts_with('{')
                && stdout.lines().count() > 1
                && stdout.lines().all(|l| l.trim_start().starts_with('{'))
            {
                stdout.lines().collect()
            } else {
                vec![stdout.as_str()]
            };
            for d in docs {
                match serde_json::from_str::<serde_json::Value>(d) {
                    Ok(v) => {
                        if let Some(w) = json_non_finite(&v, "$") {
                            bad = Some(format!("stdout JSON: {w}"));
                        }
                    }
                    Err(e) => bad = Some(format!("stdout is not JSON ({e}): {}", short(&stdout))),
                }
            }
            if let Some(b) = bad {
                findings.push((Finding::NonFinite, b));
            }
        } else if let Some(w) = non_finite_words(&stdout) {
            findings.push((
                Finding::NonFinite,
                format!("stdout holds `{w}`: {}", short(&stdout)),
            ));
        }
        for (p, d) in &after {
            if d.starts_with("file")
                && before.get(p) != Some(d)
                && let Some(w) = check_written(p, &case.args[0])
            {
                findings.push((Finding::NonFinite, w));
            }
        }
        let absurd: Vec<&str> = case
            .marks
            .iter()
            .filter(|m| m.class == Absurd)
            .map(|m| m.what.as_str())
            .collect();
        let clamp: Vec<&str> = case
            .marks
            .iter()
            .filter(|m| m.class == Clamp)
            .map(|m| m.what.as_str())
            .collect();
        if !absurd.is_empty() {
            findings.push((
                Finding::SilentAcceptance,
                format!("exit 0 with {}", absurd.join(", ")),
            ));
        } else if !clamp.is_empty() && !stderr.contains("WARN") {
            findings.push((
                Finding::SilentAcceptance,
                format!("exit 0 without a warning for {}", clamp.join(", ")),
            ));
        }
        if case.args.len() > 2
            && case.args[0] == "robot"
            && case.args[1] == "show"
            && has_flag(&case.args, "--urdf")
        {
            findings.extend(check_urdf_export(case, &stdout));
        }
        if case.args.first().is_some_and(|a| a == "ik") {
            let checked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                check_ik(case, &stdout, &stderr)
            }));
            match checked {
                Ok(f) => findings.extend(f),
                Err(_) => findings.push((
                    Finding::BadSummary,
                    "the FK oracle panicked on this answer (see the test's stderr)".into(),
                )),
            }
        }
    }
    // A batch's rows share their fault: two of a kind, then a count.
    let mut kept: Vec<(Finding, String)> = Vec::new();
    let mut more: BTreeMap<Finding, usize> = BTreeMap::new();
    for (f, d) in findings {
        if kept.iter().filter(|(k, _)| *k == f).count() < 2 {
            kept.push((f, d));
        } else {
            *more.entry(f).or_default() += 1;
        }
    }
    for (f, n) in more {
        kept.push((f, format!("... and {n} more like these")));
    }
    let findings = kept;
    if std::env::var_os("NIK_FUZZ_VERBOSE").is_some() {
        eprintln!(
            "case {} exit {:?} {:.2}s: nik {}\n    {}",
            case.index,
            status.code(),
            started.elapsed().as_secs_f64(),
            case.args.join(" ").chars().take(400).collect::<String>(),
            stderr.lines().last().unwrap_or("")
        );
    }
    Outcome { findings, ok }
}

// --- The FK oracle of `nik ik` ------------------------------------------

/// The value of `flag` (`--flag V` or `--flag=V`) in `args`.
fn flag_value<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    let eq = format!("{flag}=");
    for (i, a) in args.iter().enumerate() {
        if a == "--" {
            break;
        }
        if a == flag {
            return args.get(i + 1).map(String::as_str);
        }
        if let Some(v) = a.strip_prefix(&eq) {
            return Some(v);
        }
    }
    None
}

fn has_flag(args: &[String], flag: &str) -> bool {
    let eq = format!("{flag}=");
    args.iter()
        .take_while(|a| *a != "--")
        .any(|a| a == flag || a.starts_with(&eq))
}

fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split(',')
        .map(|s| s.trim().parse::<f64>().ok())
        .collect()
}

/// `nik robot show ROBOT --urdf`: the URDF printed is the same arm (FK
/// at seeded joints within 1e-9 m and rad).
fn check_urdf_export(case: &Case, stdout: &str) -> Vec<(Finding, String)> {
    let mut findings = Vec::new();
    let Ok(original) = oracle_robot(&case.args[1..]) else {
        return findings;
    };
    let exported = match Robot::from_urdf_str(stdout, "the exported URDF", None, None) {
        Ok(r) => r,
        Err(e) => {
            findings.push((
                Finding::RoundTrip,
                format!("robot show --urdf printed a URDF that does not load: {e}"),
            ));
            return findings;
        }
    };
    if exported.dof() != original.dof() {
        findings.push((
            Finding::RoundTrip,
            format!(
                "robot show --urdf: {} joints exported for {}",
                exported.dof(),
                original.dof()
            ),
        ));
        return findings;
    }
    let mut rng = Rng(case.index as u64);
    for _ in 0..5 {
        let q: Vec<f64> = original
            .limits()
            .map(|(lo, hi)| rng.range(lo, hi))
            .collect();
        let (Ok(a), Ok(b)) = (original.fk_pose(&q), exported.fk_pose(&q)) else {
            continue;
        };
        let d = (0..3)
            .map(|k| (a.translation[k] - b.translation[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let r = angle_between(&a.rotation, &b.rotation);
        if d > 1e-9 * (1.0 + a.translation.iter().map(|v| v.abs()).sum::<f64>()) || r > 1e-9 {
            findings.push((
                Finding::RoundTrip,
                format!("robot show --urdf: FK at {q:?} differs by {d:e} m, {r:e} rad"),
            ));
            break;
        }
    }
    findings
}

/// The robot of a command line `COMMAND ROBOT ...`, loaded here.
fn oracle_robot(args: &[String]) -> Result<Robot, String> {
    let name = args.get(1).ok_or("no robot")?;
    let base = flag_value(args, "--base");
    let tip = flag_value(args, "--tip");
    if name.to_lowercase().ends_with(".urdf") {
        Robot::from_urdf_file(Path::new(name), base, tip).map_err(|e| e.to_string())
    } else {
        Robot::load(name).map_err(|e| e.to_string())
    }
}

/// What `converged` promises for `kind`: the FK residuals (m, rad) an
/// answer it calls converged is within; `None` where the solver is a
/// direct one that makes no such promise (a network alone, in the single
/// form; the position network's fixed refinement steps).
fn promised(
    kind: SolverKind,
    pose: bool,
    single: bool,
    tol_m: f64,
    tol_rad: f64,
) -> Option<(f64, f64)> {
    match kind {
        SolverKind::Net if single => None,
        SolverKind::NetRefine if single && !pose => None,
        SolverKind::Analytic => Some((1e-8, tol_rad)),
        // The position cascade accepts 1 mm (nik_kinematics::CASCADE_MAX_ERROR_M).
        SolverKind::Cascade if !pose => Some((tol_m.max(1e-3), tol_rad)),
        _ => Some((tol_m, tol_rad)),
    }
}

fn within(value: f64, tol: f64) -> bool {
    value <= tol * (1.0 + 1e-6) + 1e-12
}

fn close(claimed: f64, measured: f64) -> bool {
    (claimed - measured).abs() <= 1e-9 + 1e-6 * measured.abs()
}

/// One answer checked against FK: (residual m, residual rad or None).
struct Checked {
    m: f64,
    rad: Option<f64>,
}

fn fk_check(
    robot: &Robot,
    q: &[f64],
    position: [f64; 3],
    orientation: Option<&Pose>,
    what: &str,
    findings: &mut Vec<(Finding, String)>,
) -> Option<Checked> {
    if q.len() != robot.dof() {
        findings.push((
            Finding::BadSummary,
            format!("{what}: {} joints for a {}-joint arm", q.len(), robot.dof()),
        ));
        return None;
    }
    if q.iter().any(|v| !v.is_finite()) {
        findings.push((Finding::NonFinite, format!("{what}: joints {q:?}")));
        return None;
    }
    if let Some((i, v)) = robot.limit_violation(q, 1e-9) {
        let (lo, hi) = robot.limit(i);
        findings.push((
            Finding::OutsideLimits,
            format!("{what}: joint {} = {v} outside [{lo}, {hi}]", i + 1),
        ));
    }
    let reached = match robot.fk_pose(q) {
        Ok(p) => p,
        Err(e) => {
            findings.push((Finding::BadSummary, format!("{what}: FK refused: {e}")));
            return None;
        }
    };
    checked_one();
    let d = (0..3)
        .map(|k| (reached.translation[k] - position[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    Some(Checked {
        m: d,
        rad: orientation.map(|o| angle_between(&o.rotation, &reached.rotation)),
    })
}

fn check_claims(
    c: &Checked,
    claimed_m: Option<f64>,
    claimed_rad: Option<f64>,
    converged: bool,
    promise: Option<(f64, f64)>,
    what: &str,
    findings: &mut Vec<(Finding, String)>,
) {
    match claimed_m {
        Some(r) if !close(r, c.m) => findings.push((
            Finding::WrongResidual,
            format!("{what}: residual_m {r:e} claimed, FK gives {:e}", c.m),
        )),
        None => findings.push((
            Finding::WrongResidual,
            format!("{what}: no residual_m (FK gives {:e})", c.m),
        )),
        _ => {}
    }
    if let Some(rad) = c.rad {
        match claimed_rad {
            Some(r) if !close(r, rad) => findings.push((
                Finding::WrongResidual,
                format!("{what}: residual_rad {r:e} claimed, FK gives {rad:e}"),
            )),
            None => findings.push((
                Finding::WrongResidual,
                format!("{what}: no residual_rad for a pose target (FK gives {rad:e})"),
            )),
            _ => {}
        }
    }
    if converged && let Some((tm, tr)) = promise {
        let bad_m = !within(c.m, tm);
        let bad_rad = c.rad.is_some_and(|r| !within(r, tr));
        if bad_m || bad_rad {
            findings.push((
                Finding::FalseConverged,
                format!(
                    "{what}: converged, but FK misses by {:e} m{} (tolerance {tm:e} m{})",
                    c.m,
                    c.rad.map(|r| format!(", {r:e} rad")).unwrap_or_default(),
                    if c.rad.is_some() {
                        format!(", {tr:e} rad")
                    } else {
                        String::new()
                    }
                ),
            ));
        }
    }
}

/// The FK oracle of a successful `nik ik`.
fn check_ik(case: &Case, stdout: &str, stderr: &str) -> Vec<(Finding, String)> {
    let args = &case.args;
    let mut findings = Vec::new();
    let robot = match oracle_robot(args) {
        Ok(r) => r,
        Err(e) => {
            findings.push((
                Finding::SilentAcceptance,
                format!("nik ik succeeded on a robot that does not load here: {e}"),
            ));
            return findings;
        }
    };
    let parse = |flag: &str, default: f64| {
        flag_value(args, flag)
            .and_then(|v| v.trim().parse::<f64>().ok())
            .unwrap_or(default)
    };
    let tol_m = parse("--tolerance", 1e-10);
    let tol_rad = parse("--orientation-tolerance", 1e-10);
    let deg = has_flag(args, "--deg");
    let model = has_flag(args, "--model");
    let refine = has_flag(args, "--refine");
    let named = flag_value(args, "--solver").and_then(|s| s.parse::<SolverKind>().ok());
    let kind_for = |pose: bool| match (named, model) {
        (Some(k), _) => k,
        (None, true) if refine => SolverKind::NetRefine,
        (None, true) => SolverKind::Net,
        (None, false) if pose => SolverKind::Dls,
        (None, false) => SolverKind::exact_for(&robot),
    };
    if let Some(targets) = flag_value(args, "--targets") {
        let out = flag_value(args, "--out").unwrap_or_default();
        check_batch(
            case,
            &robot,
            Path::new(targets),
            Path::new(out),
            &kind_for,
            (tol_m, tol_rad),
            stdout,
            &mut findings,
        );
        return findings;
    }
    let Some(target) = flag_value(args, "--target").and_then(numbers) else {
        return findings;
    };
    if target.len() != 3 {
        return findings;
    }
    let position = [target[0], target[1], target[2]];
    let orientation = flag_value(args, "--orientation")
        .and_then(numbers)
        .filter(|q| q.len() == 4)
        .and_then(|q| Pose::from_quaternion(position, [q[0], q[1], q[2], q[3]]).ok());
    if has_flag(args, "--orientation") && orientation.is_none() {
        findings.push((
            Finding::SilentAcceptance,
            format!(
                "exit 0 with --orientation {:?}, which is not a quaternion",
                flag_value(args, "--orientation")
            ),
        ));
        return findings;
    }
    let pose = orientation.is_some();
    let kind = kind_for(pose);
    if !case.json {
        return findings;
    }
    let Ok(v) = serde_json::from_str::<serde_json::Value>(stdout) else {
        return findings;
    };
    let to_rad = |vals: &[f64]| -> Vec<f64> {
        vals.iter()
            .enumerate()
            .map(|(i, &x)| {
                if deg && i < robot.dof() && robot.turns(i) {
                    x.to_radians()
                } else {
                    x
                }
            })
            .collect()
    };
    let as_vec = |v: &serde_json::Value| -> Option<Vec<f64>> {
        v.as_array()?
            .iter()
            .map(serde_json::Value::as_f64)
            .collect()
    };
    if let Some(sols) = v.get("solutions").and_then(|s| s.as_array()) {
        if pose {
            findings.push((
                Finding::SilentAcceptance,
                "--all --orientation listed position branches, ignoring the orientation".into(),
            ));
        }
        for (k, s) in sols.iter().enumerate() {
            let Some(q) = as_vec(s) else { continue };
            let what = format!("branch {}", k + 1);
            if let Some(c) = fk_check(&robot, &to_rad(&q), position, None, &what, &mut findings)
                && !within(c.m, 1e-8)
            {
                findings.push((
                    Finding::FalseConverged,
                    format!("{what}: FK misses the target by {:e} m", c.m),
                ));
            }
        }
        return findings;
    }
    let Some(q) = v.get("joints").and_then(as_vec) else {
        findings.push((
            Finding::BadSummary,
            format!("no joints in the answer: {stdout}"),
        ));
        return findings;
    };
    let what = format!("the answer of {kind}");
    let Some(c) = fk_check(
        &robot,
        &to_rad(&q),
        position,
        orientation.as_ref(),
        &what,
        &mut findings,
    ) else {
        return findings;
    };
    let claimed_m = v.get("residual_m").and_then(serde_json::Value::as_f64);
    let claimed_rad = v.get("residual_rad").and_then(serde_json::Value::as_f64);
    let promise = promised(kind, pose, true, tol_m, tol_rad);
    check_claims(
        &c,
        claimed_m,
        claimed_rad,
        true,
        promise,
        &what,
        &mut findings,
    );
    // A direct network answer may miss, but not silently.
    if promise.is_none() {
        let far = c.m > 1e-3 || c.rad.is_some_and(|r| r > 0.5f64.to_radians());
        if far && !stderr.contains("WARN") {
            findings.push((
                Finding::SilentAcceptance,
                format!(
                    "{what} misses by {:.3} mm{} without a warning",
                    c.m * 1e3,
                    c.rad
                        .map(|r| format!(" and {:.3}°", r.to_degrees()))
                        .unwrap_or_default()
                ),
            ));
        }
    }
    findings
}

/// A targets file as the oracle reads it: position, orientation.
type OracleTarget = ([f64; 3], Option<[f64; 4]>);

fn read_oracle_targets(path: &Path) -> Option<Vec<OracleTarget>> {
    let text = std::fs::read_to_string(path).ok()?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let col = |n: &str| header.iter().position(|h| h == n);
    let (x, y, z) = (col("x")?, col("y")?, col("z")?);
    let quat = match (col("qx"), col("qy"), col("qz"), col("qw")) {
        (Some(a), Some(b), Some(c), Some(d)) => Some([a, b, c, d]),
        _ => None,
    };
    let mut out = Vec::new();
    for l in lines {
        let v: Vec<f64> = l
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .ok()?;
        let get = |i: usize| v.get(i).copied();
        let p = [get(x)?, get(y)?, get(z)?];
        let q = match quat {
            Some(c) => Some([get(c[0])?, get(c[1])?, get(c[2])?, get(c[3])?]),
            None => None,
        };
        out.push((p, q));
    }
    Some(out)
}

#[allow(clippy::too_many_arguments)]
fn check_batch(
    case: &Case,
    robot: &Robot,
    targets: &Path,
    out: &Path,
    kind_for: &dyn Fn(bool) -> SolverKind,
    (tol_m, tol_rad): (f64, f64),
    stdout: &str,
    findings: &mut Vec<(Finding, String)>,
) {
    let resolve = |p: &Path| {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            case.dir.join(p)
        }
    };
    let Some(targets) = read_oracle_targets(&resolve(targets)) else {
        return;
    };
    let pose = targets.iter().any(|t| t.1.is_some());
    let kind = kind_for(pose);
    let promise = promised(kind, pose, false, tol_m, tol_rad);
    let Ok(text) = std::fs::read_to_string(resolve(out)) else {
        findings.push((
            Finding::BadSummary,
            format!("exit 0 but the answers {} do not read", out.display()),
        ));
        return;
    };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let n = robot.dof();
    let want: Vec<String> = (1..=n)
        .map(|k| format!("q{k}"))
        .chain(["residual_m", "residual_rad", "converged", "us"].map(String::from))
        .collect();
    if header != want {
        findings.push((
            Finding::BadSummary,
            format!("answers header {header:?}, expected {want:?}"),
        ));
        return;
    }
    let rows: Vec<&str> = lines.collect();
    if rows.len() != targets.len() {
        findings.push((
            Finding::BadSummary,
            format!("{} answer rows for {} targets", rows.len(), targets.len()),
        ));
        return;
    }
    let mut converged_rows = 0;
    for (k, (row, (position, quat))) in rows.iter().zip(&targets).enumerate() {
        let what = format!("answers row {} ({kind})", k + 1);
        let cells: Vec<&str> = row.split(',').collect();
        if cells.len() != n + 4 {
            findings.push((Finding::BadSummary, format!("{what}: `{row}`")));
            continue;
        }
        let opt = |s: &str| -> Option<f64> { s.parse().ok() };
        let converged = match cells[n + 2] {
            "true" => true,
            "false" => false,
            other => {
                findings.push((
                    Finding::BadSummary,
                    format!("{what}: converged = `{other}`"),
                ));
                continue;
            }
        };
        if converged {
            converged_rows += 1;
        }
        let joints: Option<Vec<f64>> = cells[..n].iter().map(|s| opt(s)).collect();
        let Some(q) = joints else {
            if converged {
                findings.push((
                    Finding::FalseConverged,
                    format!("{what}: converged without joints: `{row}`"),
                ));
            }
            continue;
        };
        let orientation = quat.and_then(|q| Pose::from_quaternion(*position, q).ok());
        if let Some(c) = fk_check(robot, &q, *position, orientation.as_ref(), &what, findings) {
            check_claims(
                &c,
                opt(cells[n]),
                opt(cells[n + 1]),
                converged,
                promise,
                &what,
                findings,
            );
        }
    }
    // The summary counts the converged rows, no others.
    let (sn, solved, rate) = if case.json {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(stdout) else {
            return;
        };
        (
            v["n"].as_u64().map(|x| x as usize),
            v["solved"].as_u64().map(|x| x as usize),
            v["success_rate"].as_f64(),
        )
    } else {
        // "S of N targets solved (P %), ..."
        let w: Vec<&str> = stdout.split_whitespace().collect();
        (
            w.get(2).and_then(|s| s.parse().ok()),
            w.first().and_then(|s| s.parse().ok()),
            w.get(5)
                .and_then(|s| s.trim_start_matches('(').parse::<f64>().ok())
                .map(|p| p / 100.0),
        )
    };
    let rate_ok = rate.is_some_and(|r| {
        let want = converged_rows as f64 / rows.len().max(1) as f64;
        (r - want).abs() <= if case.json { 1e-12 } else { 5e-5 }
    });
    if sn != Some(rows.len()) || solved != Some(converged_rows) || !rate_ok {
        findings.push((
            Finding::BadSummary,
            format!(
                "summary n {sn:?}, solved {solved:?}, rate {rate:?} for {} rows of which {converged_rows} converged",
                rows.len()
            ),
        ));
    }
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
         {} URDF exports that differ",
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
