//! Fuzz: seeded hostile invocations of the `nik` binary on the presets and
//! TOML robots (URDF arms, pose targets and models, batch targets and
//! search specs: `fuzz_urdf`).
//!
//! Each case is one command line built from a seeded generator: odd
//! numbers (1e308, -0, nan, inf, subnormals, integers past 64 bits),
//! huge, zero and negative counts, missing files, directories, FIFOs,
//! symlinks and device nodes (the case's own, never the machine's) as
//! `--out`, an input given again as the
//! output, and corrupted robot, dataset, model and path files. Every
//! invocation is judged by the oracle of `common/fuzz/`: no panic,
//! abort or hang; a refusal with a message and nothing left behind; no
//! non-finite output; no silent acceptance of an absurd value; every IK
//! answer checked by forward kinematics against what it claims.
//!
//! `NIK_FUZZ_CASES` sets the number of invocations (default
//! [`DEFAULT_CASES`], CI's size), `NIK_FUZZ_SEED` the seed (default
//! [`DEFAULT_SEED`]), `NIK_FUZZ_JOBS` how many run at once (default 2);
//! `NIK_FUZZ_FRESH_SEED` (set by scripts/test) adds a pass of that seed
//! (`NIK_FUZZ_FRESH_CASES` cases, default half as many). The summary line
//! and every finding (the exact command line, with `$FIX` for the fixture
//! folder and `$CASE` for the case's own folder) are printed.
//! `NIK_FUZZ_BIN` runs another `nik` (a frozen copy, while the tree is
//! rebuilt), `NIK_FUZZ_VERBOSE` prints every case and its exit,
//! `NIK_FUZZ_KEEP` keeps the case folders.
//!
//! Over 600 lines on purpose: the generator is one unit; the cases are
//! data, not code paths.

use std::path::Path;

mod common;
#[path = "common/fuzz/mod.rs"]
mod fuzz;
use fuzz::{Absurd, Builder, Case, Clamp, Fine, Fixtures, Pool, Rng};

const DEFAULT_CASES: usize = 300;
const DEFAULT_SEED: u64 = 20_251_215;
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
fn fixtures() -> Fixtures {
    let fix = Fixtures::new();
    let root = fix.root.clone();
    fix.run(&[
        "dataset",
        "sim",
        "--grid",
        "5",
        "--samples",
        "2",
        "--out",
        "d.parquet",
    ]);
    fix.run(&[
        "dataset",
        "sim",
        "--grid",
        "4",
        "--samples",
        "1",
        "--out",
        "d.csv",
    ]);
    fix.run(&[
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
    fix.run(&["path", "sim", "star", "--out", "star.csv"]);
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
    fix
}

/// The presets', TOML robots' and sim model's picks of a case.
trait Picks {
    fn robot(&mut self) -> (String, usize);
    fn model(&mut self) -> String;
    fn data(&mut self) -> String;
}

impl Picks for Builder<'_> {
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
}

fn build(index: usize, rng: &mut Rng, fix: &Fixtures, root: &Path) -> Case {
    let mut b = Builder::new(index, rng, fix, root);
    let dir = b.dir.clone();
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
                b.marks.retain(|m| m.class != Clamp);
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
    b.json = json;
    b.finish(index)
}

#[test]
fn hostile_invocations_never_panic_leave_outputs_or_print_non_finite_numbers() {
    let fix = fixtures();
    fuzz::run_corpus("fuzz_cli", &fix, &build, None, DEFAULT_CASES, DEFAULT_SEED);
}
