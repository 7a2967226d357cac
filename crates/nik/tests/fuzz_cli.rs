//! Fuzz: seeded hostile invocations of the `nik` binary.
//!
//! Each case is one command line built from a seeded generator: odd
//! numbers (1e308, -0, nan, inf, subnormals, integers past 64 bits),
//! huge, zero and negative counts, missing files, directories, FIFOs,
//! symlinks and device nodes (the case's own, never the machine's) as
//! `--out`, an input given again as the
//! output, and corrupted robot, dataset, model and path files. Every
//! invocation is checked for:
//!
//! - no panic (`panicked` on stderr) and no abort (death by a signal), no
//!   hang (killed after [`TIMEOUT`]);
//! - a refusal exits non-zero with a message (`error: ...`) on stderr;
//! - a failed command leaves its case folder exactly as it was: no new or
//!   half-written output, no replaced FIFO, symlink or input file;
//! - a successful one prints no non-finite number (`NaN`, `inf`, JSON
//!   `null`) on stdout or in the files it wrote, and the datasets and
//!   models it wrote read back;
//! - no silent acceptance: a case with an absurd value (a NaN target, a
//!   zero grid, a 1e308 tolerance, ...) must be refused; one with a value
//!   that may be clamped (current joints far outside the limits) must be
//!   refused or warned about.
//!
//! `NIK_FUZZ_CASES` sets the number of invocations (default
//! [`DEFAULT_CASES`], CI's size), `NIK_FUZZ_SEED` the seed (default
//! [`DEFAULT_SEED`]), `NIK_FUZZ_JOBS` how many run at once (default 2).
//! The summary line and every finding (the exact command line, with
//! `$FIX` for the fixture folder and `$CASE` for the case's own folder)
//! are printed.
//!
//! Over 600 lines on purpose: the generator and its oracle are one unit; the
//! cases are data, not code paths.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::os::unix::fs::FileTypeExt;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{mkfifo, nik_bin};

const DEFAULT_CASES: usize = 300;
const DEFAULT_SEED: u64 = 20_251_215;
/// A case still running after this is a hang.
const TIMEOUT: Duration = Duration::from_secs(60);

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(default)
}

/// SplitMix64: a tiny seeded generator (no dependency).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// How a value must be treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    /// Anything goes (a sane value, or one whose outcome is not fixed).
    Fine,
    /// May be accepted with a warning, or refused (clamped current joints).
    Clamp,
    /// Must be refused.
    Absurd,
}
use Class::{Absurd, Clamp, Fine};

type Pool = &'static [(&'static str, Class)];

const COORD: Pool = &[
    ("0.1", Fine),
    ("0.2", Fine),
    ("-0.05", Fine),
    ("0", Fine),
    ("-0", Fine),
    ("1e-320", Fine),
    ("1e308", Absurd),
    ("-1e308", Absurd),
    ("1e400", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
    ("-inf", Absurd),
    ("17", Absurd),
    ("abc", Absurd),
];
const JOINT: Pool = &[
    ("0.3", Fine),
    ("1.2", Fine),
    ("1.5", Fine),
    ("-0", Fine),
    ("0", Fine),
    ("1e-320", Fine),
    ("100", Clamp),
    ("-100", Clamp),
    ("1e308", Absurd),
    ("nan", Absurd),
    ("-inf", Absurd),
];
const TOLERANCE: Pool = &[
    ("1e-10", Fine),
    ("1e-6", Fine),
    ("0", Absurd),
    ("-1", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
    ("1e308", Absurd),
];
const ITERATIONS: Pool = &[
    ("200", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("-1", Absurd),
    ("18446744073709551616", Absurd),
];
const EPS: Pool = &[
    ("0.2", Fine),
    ("0", Fine),
    ("-0", Fine),
    ("-0.2", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
    ("1e308", Absurd),
];
const GRID: Pool = &[
    ("3", Fine),
    ("4", Fine),
    ("2", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("-1", Absurd),
    ("1000000", Absurd),
    ("1e3", Absurd),
    ("18446744073709551616", Absurd),
];
const SAMPLES: Pool = &[
    ("1", Fine),
    ("2", Fine),
    ("0", Absurd),
    ("-3", Absurd),
    ("1000000000", Absurd),
];
const RANDOM: Pool = &[
    ("20", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("-5", Absurd),
    ("1000000000000", Absurd),
];
const SEED: Pool = &[
    ("0", Fine),
    ("7", Fine),
    ("18446744073709551615", Fine),
    ("-1", Absurd),
    ("18446744073709551616", Absurd),
];
const EPOCHS: Pool = &[("1", Fine), ("2", Fine), ("0", Absurd), ("-1", Absurd)];
const BATCH: Pool = &[
    ("64", Fine),
    ("1000000000", Fine),
    ("0", Absurd),
    ("-1", Absurd),
];
const HIDDEN: Pool = &[
    ("8", Fine),
    ("8,4", Fine),
    ("0", Absurd),
    ("8,0", Absurd),
    ("100000,100000", Absurd),
    ("-1", Absurd),
];
const LR: Pool = &[
    ("0.001", Fine),
    ("0.01", Fine),
    ("0", Absurd),
    ("-0.1", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
    ("1e308", Absurd),
];
const PATIENCE: Pool = &[("2", Fine), ("0", Fine), ("-1", Absurd)];
const MIN_DELTA: Pool = &[
    ("0.0005", Fine),
    ("0", Fine),
    ("-1", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
];
const REFINE: Pool = &[("0", Fine), ("2", Fine), ("20", Fine), ("-1", Absurd)];

/// The shared inputs, made once with `nik` itself.
struct Fixtures {
    _dir: tempfile::TempDir,
    root: PathBuf,
}

impl Fixtures {
    fn new() -> Fixtures {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().to_path_buf();
        let run = |args: &[&str]| {
            let out = Command::new(nik_bin())
                .args(args)
                .current_dir(&root)
                .env("NIK_LOG", "warn")
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "fixture {args:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        };
        run(&[
            "dataset",
            "sim",
            "--grid",
            "5",
            "--samples",
            "2",
            "--out",
            "d.parquet",
        ]);
        run(&[
            "dataset",
            "sim",
            "--grid",
            "4",
            "--samples",
            "1",
            "--out",
            "d.csv",
        ]);
        run(&[
            "train",
            "sim",
            "--data",
            "d.parquet",
            "--epochs",
            "2",
            "--hidden",
            "8",
            "--out",
            "m.nikm",
        ]);
        run(&["path", "sim", "star", "--out", "star.csv"]);
        let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
        for f in ["desk-arm.toml", "four-link.toml"] {
            std::fs::copy(robots.join(f), root.join(f)).unwrap();
        }
        std::fs::write(
            root.join("header-only.csv"),
            "x,y,z,q1_in,q2_in,q3_in,q1,q2,q3\n",
        )
        .unwrap();
        std::fs::write(root.join("empty-path.csv"), "x,y,z\n").unwrap();
        // Read-only from here on: nothing may write into the fixtures.
        Fixtures { _dir: dir, root }
    }

    fn file(&self, name: &str) -> String {
        self.root.join(name).display().to_string()
    }
}

/// One generated invocation.
struct Case {
    index: usize,
    dir: PathBuf,
    args: Vec<String>,
    /// The values with a class other than Fine, with what they were for.
    marks: Vec<(Class, String)>,
    /// The output the command was asked to write (for the report).
    json: bool,
}

/// What went wrong with one case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Finding {
    Panic,
    Abort,
    Hang,
    NoMessage,
    OutputLeft,
    NonFinite,
    SilentAcceptance,
}

struct Builder<'a> {
    rng: &'a mut Rng,
    fix: &'a Fixtures,
    dir: PathBuf,
    args: Vec<String>,
    marks: Vec<(Class, String)>,
    /// Hostile choices left for this case (so most cases have one, and
    /// one refusal does not hide what else would be wrong).
    budget: usize,
}

impl Builder<'_> {
    /// Whether to make a hostile choice now (`percent` when any is left).
    fn hostile(&mut self, percent: u64) -> bool {
        if self.budget > 0 && self.rng.chance(percent) {
            self.budget -= 1;
            true
        } else {
            false
        }
    }
    fn arg(&mut self, a: impl Into<String>) {
        self.args.push(a.into());
    }
    fn mark(&mut self, class: Class, what: impl Into<String>) {
        if class != Fine {
            self.marks.push((class, what.into()));
        }
    }
    /// A value from `pool` (mostly a sane one) for `what`.
    fn value(&mut self, pool: Pool, what: &str) -> String {
        let (v, c) = if self.hostile(35) {
            *self.rng.pick(pool)
        } else {
            pool[0]
        };
        self.mark(c, format!("{what} {v}"));
        v.to_string()
    }
    fn opt(&mut self, percent: u64, flag: &str, pool: Pool) {
        if self.rng.chance(percent) {
            let v = self.value(pool, flag);
            self.arg(flag);
            self.arg(v);
        }
    }
    fn list(&mut self, n: usize, pool: Pool, what: &str) -> String {
        (0..n)
            .map(|_| self.value(pool, what))
            .collect::<Vec<_>>()
            .join(",")
    }
    /// A corrupted copy of fixture `name` in the case folder: bytes flipped,
    /// cut short or a number replaced by a hostile one. Its outcome is
    /// not fixed (the damage may be harmless), so it is marked Fine.
    fn corrupt(&mut self, name: &str) -> String {
        let mut b = std::fs::read(self.fix.root.join(name)).unwrap();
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
        let ext = Path::new(name).extension().unwrap().to_string_lossy();
        let out = self.dir.join(format!("corrupt-{}.{ext}", self.args.len()));
        std::fs::write(&out, b).unwrap();
        out.display().to_string()
    }
    fn robot(&mut self) -> (String, usize) {
        let k = if self.hostile(25) {
            7 + self.rng.below(5)
        } else {
            self.rng.below(7)
        };
        match k {
            0..=3 => ("sim".into(), 3),
            4 => ("real".into(), 3),
            5 => (self.fix.file("desk-arm.toml"), 3),
            6 => (self.fix.file("four-link.toml"), 4),
            7 => {
                let which = if self.rng.chance(50) {
                    "desk-arm.toml"
                } else {
                    "four-link.toml"
                };
                (self.corrupt(which), 3)
            }
            8 => {
                self.mark(Absurd, "robot nosuch");
                ("nosuch".into(), 3)
            }
            9 => {
                self.mark(Absurd, "robot: a directory");
                (self.fix.root.display().to_string(), 3)
            }
            10 => {
                self.mark(Absurd, "robot /dev/null");
                ("/dev/null".into(), 3)
            }
            _ => {
                self.mark(Absurd, "robot: a missing file");
                (self.dir.join("missing.toml").display().to_string(), 3)
            }
        }
    }
    fn model(&mut self) -> String {
        let k = if self.hostile(30) {
            5 + self.rng.below(3)
        } else {
            0
        };
        match k {
            0..=4 => self.fix.file("m.nikm"),
            5 => self.corrupt("m.nikm"),
            6 => {
                self.mark(Absurd, "model: a dataset file");
                self.fix.file("d.parquet")
            }
            _ => {
                self.mark(Absurd, "model: a missing file");
                self.dir.join("missing.nikm").display().to_string()
            }
        }
    }
    fn data(&mut self) -> String {
        let k = if self.hostile(30) {
            5 + self.rng.below(4)
        } else {
            self.rng.below(5)
        };
        match k {
            0..=2 => self.fix.file("d.parquet"),
            3 | 4 => self.fix.file("d.csv"),
            5 => {
                let which = if self.rng.chance(50) {
                    "d.csv"
                } else {
                    "d.parquet"
                };
                self.corrupt(which)
            }
            6 => {
                self.mark(Absurd, "data: a header-only file");
                self.fix.file("header-only.csv")
            }
            7 => {
                self.mark(Absurd, "data: a model file");
                self.fix.file("m.nikm")
            }
            _ => {
                self.mark(Absurd, "data: a missing file");
                self.dir.join("missing.parquet").display().to_string()
            }
        }
    }
    /// An output path of extension `ext`: mostly a fresh file, else
    /// something that must not be replaced. `inputs` are this command's
    /// input files (one may come back as the output, copied into the case
    /// folder first so the fixture stays intact).
    fn out(&mut self, ext: &str, inputs: &mut [&mut String]) -> String {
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
                mkfifo(&f);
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
                    .status()
                    .is_ok_and(|s| s.success());
                if !ok {
                    // No right to make device nodes here: a FIFO instead.
                    mkfifo(&f);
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
            // extension; a model, ONNX or path file may have any name.
            _ if !["parquet", "csv"].contains(&ext) || self.args[0] == "path" => {
                self.dir.join("out.xlsx").display().to_string()
            }
            _ => {
                self.mark(Absurd, "--out: a wrong extension");
                self.dir.join("out.xlsx").display().to_string()
            }
        }
    }
}

fn build(index: usize, rng: &mut Rng, fix: &Fixtures, root: &Path) -> Case {
    let dir = root.join(format!("case-{index:04}"));
    std::fs::create_dir_all(&dir).unwrap();
    let mut b = Builder {
        rng,
        fix,
        dir: dir.clone(),
        args: Vec::new(),
        marks: Vec::new(),
        budget: 0,
    };
    // 15 % of the cases sane, 70 % with one hostile choice, 15 % with up to four.
    b.budget = match b.rng.below(100) {
        0..=14 => 0,
        15..=84 => 1,
        _ => 4,
    };
    let mut json = false;
    let kind = b.rng.below(20);
    match kind {
        // fk ROBOT Q...
        0..=2 => {
            b.arg("fk");
            let (robot, n) = b.robot();
            b.arg(robot);
            let n = if b.hostile(10) {
                b.mark(Absurd, "fk: wrong joint count");
                n + 1
            } else {
                n
            };
            if b.rng.chance(30) {
                b.arg("--json");
                json = true;
            }
            let deg = b.rng.chance(15);
            if deg {
                b.arg("--deg");
            }
            b.arg("--");
            for _ in 0..n {
                let v = b.value(JOINT, "joint");
                b.arg(v);
            }
            if deg {
                // 100 degrees is an ordinary angle.
                b.marks.retain(|(c, _)| *c != Clamp);
            }
        }
        // ik ROBOT --target ...
        3..=7 => {
            b.arg("ik");
            let (robot, n) = b.robot();
            b.arg(robot);
            let target = b.list(3, COORD, "--target");
            b.arg(format!("--target={target}"));
            if b.rng.chance(40) {
                let cur = b.list(n, JOINT, "--current");
                b.arg(format!("--current={cur}"));
            }
            if b.rng.chance(35) {
                let m = b.model();
                b.arg("--model");
                b.arg(m);
                b.opt(60, "--refine", REFINE);
            } else {
                if b.rng.chance(50) {
                    b.arg("--solver");
                    let s = if b.hostile(15) {
                        "bogus"
                    } else {
                        *b.rng.pick(&["analytic", "dls", "dls"])
                    };
                    if s == "bogus" {
                        b.mark(Absurd, "--solver bogus");
                    }
                    b.arg(s);
                }
                b.opt(30, "--tolerance", TOLERANCE);
                b.opt(20, "--max-iterations", ITERATIONS);
                if b.rng.chance(15) {
                    b.arg("--all");
                }
            }
            if b.rng.chance(60) {
                b.arg("--json");
                json = true;
            }
        }
        // dataset ROBOT --out OUT
        8..=9 => {
            b.arg("dataset");
            let (robot, _) = b.robot();
            b.arg(robot);
            if b.rng.chance(30) {
                b.opt(100, "--random", RANDOM);
            } else {
                let g = b.value(GRID, "--grid");
                b.arg("--grid");
                b.arg(g);
            }
            b.opt(60, "--samples", SAMPLES);
            b.opt(40, "--eps", EPS);
            b.opt(20, "--seed", SEED);
            let ext = if b.rng.chance(50) { "parquet" } else { "csv" };
            let out = b.out(ext, &mut []);
            b.arg("--out");
            b.arg(out);
        }
        // path ROBOT SHAPE --out OUT.csv
        10 => {
            b.arg("path");
            let (robot, _) = b.robot();
            b.arg(robot);
            let shape = if b.hostile(15) {
                "square"
            } else {
                *b.rng.pick(&["circle", "ellipse", "star"])
            };
            if shape == "square" {
                b.mark(Absurd, "path shape square");
            }
            b.arg(shape);
            let out = b.out("csv", &mut []);
            b.arg("--out");
            b.arg(out);
        }
        // eval ROBOT [--model M] [--path P] [--solver LIST] [--json] [--out DIR]
        11..=13 => {
            b.arg("eval");
            let (robot, _) = b.robot();
            b.arg(robot);
            let with_model = b.rng.chance(60);
            if with_model {
                let m = b.model();
                b.arg("--model");
                b.arg(m);
            }
            b.arg("--path");
            let k = if b.hostile(40) {
                4 + b.rng.below(4)
            } else {
                b.rng.below(4)
            };
            let p = match k {
                0 => "circle".to_string(),
                1 => "star".into(),
                2 | 3 => fix.file("star.csv"),
                4 => b.corrupt("star.csv"),
                5 => {
                    b.mark(Absurd, "--path: a header-only file");
                    fix.file("empty-path.csv")
                }
                6 => {
                    b.mark(Absurd, "--path square");
                    "square".into()
                }
                _ => {
                    b.mark(Absurd, "--path: a missing file");
                    dir.join("missing.csv").display().to_string()
                }
            };
            b.arg(p);
            if b.rng.chance(60) {
                let mut solvers = Vec::new();
                for _ in 0..1 + b.rng.below(3) {
                    let s = if b.hostile(10) {
                        "bogus"
                    } else if with_model {
                        *b.rng.pick(&["net", "net+refine", "dls", "analytic"])
                    } else if b.hostile(20) {
                        "net"
                    } else {
                        *b.rng.pick(&["dls", "analytic"])
                    };
                    if s == "bogus" {
                        b.mark(Absurd, "--solver bogus");
                    }
                    if s.starts_with("net") && !with_model {
                        b.mark(Absurd, "--solver net without --model");
                    }
                    solvers.push(s);
                }
                b.arg(format!("--solver={}", solvers.join(",")));
            } else if !with_model {
                b.arg("--solver=dls");
            }
            b.opt(20, "--refine", REFINE);
            if b.rng.chance(50) {
                b.arg("--json");
                json = true;
            }
            if b.rng.chance(25) {
                let d = b.out("d", &mut []);
                b.arg("--out");
                b.arg(d);
            }
        }
        // predict MODEL --data D --out OUT
        14 => {
            b.arg("predict");
            let mut m = b.model();
            let mut d = b.data();
            let ext = if b.rng.chance(50) { "csv" } else { "parquet" };
            let out = b.out(ext, &mut [&mut m, &mut d]);
            b.args.extend([m, "--data".into(), d, "--out".into(), out]);
        }
        // model show / export
        15 => {
            let mut m = b.model();
            if b.rng.chance(50) {
                b.args.extend(["model".into(), "show".into(), m]);
                if b.rng.chance(50) {
                    b.arg("--json");
                    json = true;
                }
            } else {
                let out = b.out("onnx", &mut [&mut m]);
                b.args
                    .extend(["model".into(), "export".into(), m, "--onnx".into(), out]);
            }
        }
        // train sim --data D --out OUT.nikm ...
        16..=17 => {
            b.arg("train");
            b.arg("sim");
            let mut d = b.data();
            let out = b.out("nikm", &mut [&mut d]);
            b.args.extend(["--data".into(), d, "--out".into(), out]);
            let e = b.value(EPOCHS, "--epochs");
            b.args.extend(["--epochs".into(), e]);
            let h = b.value(HIDDEN, "--hidden");
            b.arg(format!("--hidden={h}"));
            b.opt(30, "--batch", BATCH);
            b.opt(30, "--lr", LR);
            b.opt(20, "--patience", PATIENCE);
            b.opt(20, "--min-delta", MIN_DELTA);
            if b.rng.chance(20) {
                let o = if b.hostile(20) {
                    "lion"
                } else {
                    *b.rng.pick(&["sgd", "rmsprop", "nadam"])
                };
                if o == "lion" {
                    b.mark(Absurd, "--optimizer lion");
                }
                b.args.extend(["--optimizer".into(), o.into()]);
            }
        }
        // robot show FILE
        18 => {
            b.args.extend(["robot".into(), "show".into()]);
            let (robot, _) = b.robot();
            b.arg(robot);
            match b.rng.below(3) {
                0 => b.arg("--toml"),
                1 => {
                    b.arg("--json");
                    json = true;
                }
                _ => {}
            }
        }
        // plot workspace ROBOT --grid G --out DIR
        _ => {
            b.args.extend(["plot".into(), "workspace".into()]);
            let (robot, _) = b.robot();
            b.arg(robot);
            let g = b.value(GRID, "--grid");
            b.args.extend(["--grid".into(), g]);
            let d = b.out("d", &mut []);
            b.args.extend(["--out".into(), d]);
        }
    }
    let Builder { args, marks, .. } = b;
    Case {
        index,
        dir,
        args,
        marks,
        json,
    }
}

/// Everything under `dir`: kind, size, content hash, link target.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, String> {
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
fn non_finite_words(text: &str) -> Option<String> {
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
fn json_non_finite(v: &serde_json::Value, at: &str) -> Option<String> {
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
        Some("csv") | Some("md") | Some("toml") | Some("svg") => {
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

struct Outcome {
    findings: Vec<(Finding, String)>,
    ok: bool,
}

fn run_case(case: &Case) -> Outcome {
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
    if stderr.contains("panicked") {
        findings.push((Finding::Panic, short(&stderr)));
    }
    let ok = status.success();
    if !ok
        && !hung
        && status.signal().is_none()
        && (!stderr.contains("error") || stderr.trim().is_empty())
    {
        findings.push((
            Finding::NoMessage,
            format!("exit {status}, stderr `{}`", short(&stderr)),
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
            .filter(|(c, _)| *c == Absurd)
            .map(|(_, w)| w.as_str())
            .collect();
        let clamp: Vec<&str> = case
            .marks
            .iter()
            .filter(|(c, _)| *c == Clamp)
            .map(|(_, w)| w.as_str())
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
    }
    if std::env::var_os("NIK_FUZZ_VERBOSE").is_some() {
        eprintln!(
            "case {} exit {:?}: nik {}\n    {}",
            case.index,
            status.code(),
            case.args.join(" "),
            stderr.lines().last().unwrap_or("")
        );
    }
    Outcome { findings, ok }
}

fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,+:$".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[test]
fn hostile_invocations_never_panic_leave_outputs_or_print_non_finite_numbers() {
    let cases_n: usize = env_or("NIK_FUZZ_CASES", DEFAULT_CASES);
    let seed: u64 = env_or("NIK_FUZZ_SEED", DEFAULT_SEED);
    let jobs: usize = env_or("NIK_FUZZ_JOBS", 2usize).max(1);
    let fix = Fixtures::new();
    let work = tempfile::tempdir().unwrap();
    let fixtures_before = snapshot(&fix.root);
    let mut rng = Rng(seed);
    let cases: Vec<Case> = (0..cases_n)
        .map(|i| build(i, &mut rng, &fix, work.path()))
        .collect();
    let started = Instant::now();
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
            .map(|a| shell_quote(&a.replace(&case_s, "$CASE").replace(&fix_s, "$FIX")))
            .collect();
        for (f, detail) in &o.findings {
            *counts.entry(*f).or_default() += 1;
            let detail = detail.replace(&case_s, "$CASE").replace(&fix_s, "$FIX");
            let _ = writeln!(
                report,
                "case {} [{f:?}]: nik {}\n    {detail}",
                case.index,
                line.join(" ")
            );
        }
    }
    // The fixtures are inputs only: nothing may have touched them.
    let fixtures_after = snapshot(&fix.root);
    let fixtures_changed = fixtures_before != fixtures_after;
    let c = |f: Finding| counts.get(&f).copied().unwrap_or(0);
    let summary = format!(
        "fuzz_cli: seed {seed}, {cases_n} invocations ({succeeded} succeeded, {refused} refused) in {:.1} s: \
         {} panics, {} aborts, {} hangs, {} refusals without a message, {} outputs left after a failure, \
         {} non-finite outputs, {} silent acceptances{}",
        started.elapsed().as_secs_f64(),
        c(Finding::Panic),
        c(Finding::Abort),
        c(Finding::Hang),
        c(Finding::NoMessage),
        c(Finding::OutputLeft),
        c(Finding::NonFinite),
        c(Finding::SilentAcceptance),
        if fixtures_changed {
            "; THE FIXTURES WERE MODIFIED"
        } else {
            ""
        }
    );
    // Straight to stderr, past the test harness's capture: the counts show
    // in every run, passed or not.
    let _ = writeln!(std::io::stderr(), "{summary}");
    if !report.is_empty() {
        let _ = writeln!(std::io::stderr(), "{report}");
    }
    assert!(
        counts.is_empty() && !fixtures_changed,
        "{summary}\n(rerun: NIK_FUZZ_SEED={seed} NIK_FUZZ_CASES={cases_n})\n{report}"
    );
}
