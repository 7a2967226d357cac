//! Fuzz, round two (issue 22): seeded hostile invocations of `nik` on URDF
//! arms, full poses and every solver.
//!
//! Each case is one command line on a URDF file of its own, generated from
//! the seed: serial chains of 1–7 revolute, continuous and prismatic
//! joints about any axis, fixed joints folded in, side branches, odd
//! names; or a broken one: malformed, truncated or non-UTF-8 XML, 20,000
//! and 100,000 nested elements, entity bombs, joint cycles and self
//! loops (with `--base` inside them), NaN, infinite, 1e308 and 1e400
//! origins, rpy and axes, zero and subnormal axes, inverted, NaN and huge
//! limits, mimic, planar and floating joints on the chain, links that do
//! not exist, duplicate names, two roots, chains of 17–40 moving joints,
//! runs of 2,000 and 20,000 fixed joints, 100,000 links off the chain,
//! 64 KiB joint and robot names, `--base`/`--tip` that name no link, the
//! base or a link above it. On them and on the
//! six-axis arm (with a pose network, its cold-start table, a
//! position network): `robot show` (`--json`, `--urdf`, checked to give
//! the same arm back), `fk`, `ik` with position and pose targets and odd
//! quaternions, every solver (`dls`, `global`, `analytic`, `cold`, `net`,
//! `net+refine`, `cascade`), `--all`, `--deg`, tolerances; the batch form
//! with generated targets files (position and pose rows, current joints,
//! NaN, missing and non-numeric cells, zero quaternions, unknown columns,
//! joints outside the limits, CRLF, BOM); pose datasets, training with a
//! cold-start table, `predict`, `eval`, `plot workspace`, `model show` /
//! `export` of pose models and of cold-start tables holding 1e30, NaN and
//! 50 rad; and `nik search` on a search folder whose spec (search.json)
//! is corrupted, replaced or resumed with other settings.
//!
//! The fixed corpus starts with pinned cases, one per finding of the
//! issue (see [`pinned`]), so that each stays guarded whatever the seed
//! draws. Every invocation is judged by the oracle of `common/fuzz/`;
//! every IK answer is checked by forward kinematics computed in this
//! process.
//! `NIK_FUZZ_CASES` (default [`DEFAULT_CASES`]), `NIK_FUZZ_SEED` (default
//! [`DEFAULT_SEED`]), `NIK_FUZZ_JOBS`, `NIK_FUZZ_FRESH_SEED` and
//! `NIK_FUZZ_FRESH_CASES` as in `fuzz_cli`.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use nik_kinematics::Robot;

#[path = "../common/mod.rs"]
mod common;
#[path = "../common/fuzz/mod.rs"]
mod fuzz;
use fuzz::{Absurd, Builder, Case, Clamp, Fine, Fixtures, Pool, Rng};

mod arms;
mod broken;
mod cases;
mod check;
mod commands;
mod findings;
mod picks;
mod setup;
use cases::build;
use findings::pinned;
use setup::fixtures;

const DEFAULT_CASES: usize = 1500;
const DEFAULT_SEED: u64 = 20_260_422;

const COORD: Pool = &[
    ("0.1", Fine),
    ("-0", Fine),
    ("1e-320", Fine),
    ("1e308", Absurd),
    ("nan", Absurd),
    ("-inf", Absurd),
    ("17000", Absurd),
    ("abc", Absurd),
];
const TOLERANCE: Pool = &[
    ("1e-6", Fine),
    ("1e-10", Fine),
    ("1e-3", Fine),
    ("0", Absurd),
    ("-1", Absurd),
    ("nan", Absurd),
    ("inf", Absurd),
    ("2", Absurd),
];
const ORIENTATION_TOLERANCE: Pool = &[
    ("1e-6", Fine),
    ("1e-10", Fine),
    ("1e-2", Fine),
    ("0", Absurd),
    ("-1e-3", Absurd),
    ("nan", Absurd),
    ("4", Absurd),
    ("1e308", Absurd),
];
const ITERATIONS: Pool = &[
    ("200", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("18446744073709551616", Absurd),
];
const QUATERNION: Pool = &[
    ("0,0,0,2", Fine),
    ("1e-320,0,0,0", Fine),
    ("1e308,1e308,0,0", Fine),
    ("0,0,0,0", Absurd),
    ("nan,0,0,1", Absurd),
    ("inf,0,0,1", Absurd),
    ("0,0,1", Absurd),
    ("0,0,0,1,0", Absurd),
    ("a,b,c,d", Absurd),
];
const REFINE: Pool = &[("2", Fine), ("0", Fine), ("50", Fine), ("-1", Absurd)];
const RANDOM: Pool = &[
    ("40", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("-5", Absurd),
    ("1000000000000", Absurd),
];
const COLD_ROWS: Pool = &[
    ("256", Fine),
    ("1", Fine),
    ("0", Absurd),
    ("-1", Absurd),
    ("99999999999", Absurd),
];
const SAMPLES: Pool = &[("1", Fine), ("2", Fine), ("0", Absurd), ("-3", Absurd)];
const EPS: Pool = &[
    ("0.2", Fine),
    ("0", Fine),
    ("-0.2", Absurd),
    ("nan", Absurd),
];
const GRID: Pool = &[("2", Fine), ("3", Fine), ("0", Absurd), ("1000000", Absurd)];

#[test]
fn hostile_urdf_pose_and_solver_invocations_are_refused_or_answered_truly() {
    let started = std::time::Instant::now();
    let fix = fixtures();
    eprintln!(
        "fuzz_urdf: fixtures in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    fuzz::run_corpus(
        "fuzz_urdf",
        &fix,
        &build,
        Some(&pinned),
        DEFAULT_CASES,
        DEFAULT_SEED,
    );
}
