//! Hostile mutations of a valid file, shared by the fuzz suites of the
//! library crates (`tests/fuzz_*.rs`, which include this file by path).
//!
//! A case is a list of mutations applied in order to the bytes of a valid
//! file: byte flips, inserts, deletions, truncation, duplicated ranges,
//! dropped or repeated lines, and number tokens replaced by hostile
//! numbers (1e308, nan, inf, -0, subnormals, integers past 64 bits...), so
//! both the parsers and the validation behind them are exercised.
//!
//! Cases per suite: `PROPTEST_CASES` (default [`DEFAULT_CASES`]).
#![allow(dead_code)]

use proptest::prelude::*;
use proptest::test_runner::Config;

pub const DEFAULT_CASES: u32 = 384;

/// The suites' proptest config: no regression files in the source tree.
pub fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES);
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}

/// Numbers no robot, dataset, model or path should take at face value.
pub const HOSTILE: &[&str] = &[
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e309",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "-0",
    "-0.0",
    "0",
    "4.9e-324",
    "1e-320",
    "-1",
    "1e9",
    "-1e9",
    "18446744073709551616",
    "-9223372036854775809",
    "4294967297",
    "3.5e38",
    "0x10",
    "1_000",
    "",
    "\"1\"",
    "true",
];

#[derive(Debug, Clone)]
pub enum Mutation {
    Flip { at: usize, xor: u8 },
    Insert { at: usize, bytes: Vec<u8> },
    Delete { at: usize, len: usize },
    Truncate { at: usize },
    Duplicate { at: usize, len: usize },
    Number { which: usize, with: usize },
    DropLine { which: usize },
    RepeatLine { which: usize },
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => (any::<usize>(), 1..=255u8).prop_map(|(at, xor)| Mutation::Flip { at, xor }),
        1 => (
            any::<usize>(),
            prop::collection::vec(
                prop_oneof![
                    Just(b','),
                    Just(b'\n'),
                    Just(b'"'),
                    Just(b'='),
                    Just(b'['),
                    Just(b']'),
                    Just(b'{'),
                    Just(b'}'),
                    Just(b'-'),
                    Just(b'9'),
                    Just(0u8),
                    Just(0xffu8),
                    any::<u8>()
                ],
                1..8
            )
        )
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        1 => (any::<usize>(), 1..64usize).prop_map(|(at, len)| Mutation::Delete { at, len }),
        1 => any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        1 => (any::<usize>(), 1..256usize).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
        // Number replacements are the most useful: weight them up.
        4 => (any::<usize>(), 0..HOSTILE.len()).prop_map(|(which, with)| Mutation::Number { which, with }),
        1 => any::<usize>().prop_map(|which| Mutation::DropLine { which }),
        1 => any::<usize>().prop_map(|which| Mutation::RepeatLine { which }),
    ]
}

/// One to five mutations.
pub fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..=5)
}

/// Byte ranges of the number tokens in `b` (ASCII digits with an optional
/// sign, point and exponent, not inside a word).
pub fn number_tokens(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || ((b[i] == b'-' || b[i] == b'+' || b[i] == b'.')
                && b.get(i + 1).is_some_and(|c| c.is_ascii_digit()));
        let word_before = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !word_before {
            let mut j = i + 1;
            while j < b.len()
                && (b[j].is_ascii_digit()
                    || b[j] == b'.'
                    || b[j] == b'e'
                    || b[j] == b'E'
                    || ((b[j] == b'-' || b[j] == b'+') && (b[j - 1] == b'e' || b[j - 1] == b'E')))
            {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn line_ranges(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < b.len() {
        out.push((start, b.len()));
    }
    out
}

pub fn apply(bytes: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for m in muts {
        let n = b.len();
        match m {
            Mutation::Flip { at, xor } if n > 0 => b[at % n] ^= xor,
            Mutation::Insert { at, bytes } => {
                let at = at % (n + 1);
                b.splice(at..at, bytes.iter().copied());
            }
            Mutation::Delete { at, len } if n > 0 => {
                let at = at % n;
                b.drain(at..(at + len).min(n));
            }
            Mutation::Truncate { at } => b.truncate(at % (n + 1)),
            Mutation::Duplicate { at, len } if n > 0 => {
                let at = at % n;
                let piece = b[at..(at + len).min(n)].to_vec();
                b.splice(at..at, piece);
            }
            Mutation::Number { which, with } => {
                let tokens = number_tokens(&b);
                if !tokens.is_empty() {
                    let (s, e) = tokens[which % tokens.len()];
                    b.splice(s..e, HOSTILE[*with].bytes());
                }
            }
            Mutation::DropLine { which } => {
                let lines = line_ranges(&b);
                if !lines.is_empty() {
                    let (s, e) = lines[which % lines.len()];
                    b.drain(s..e);
                }
            }
            Mutation::RepeatLine { which } => {
                let lines = line_ranges(&b);
                if !lines.is_empty() {
                    let (s, e) = lines[which % lines.len()];
                    let piece = b[s..e].to_vec();
                    b.splice(s..s, piece);
                }
            }
            _ => {}
        }
    }
    b
}

/// Text mutations only (number tokens, lines): for formats whose parser
/// would reject nearly every byte-level change.
pub fn text_mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(
        prop_oneof![
            4 => (any::<usize>(), 0..HOSTILE.len()).prop_map(|(which, with)| Mutation::Number { which, with }),
            1 => any::<usize>().prop_map(|which| Mutation::DropLine { which }),
            1 => any::<usize>().prop_map(|which| Mutation::RepeatLine { which }),
        ],
        1..=4,
    )
}

/// The error of a refused file must say something.
pub fn assert_message(e: &dyn std::fmt::Display, what: &str) -> Result<(), TestCaseError> {
    let text = e.to_string();
    prop_assert!(
        !text.trim().is_empty(),
        "{what}: refused with an empty message"
    );
    Ok(())
}
