//! What a search is: the grid, its run list and seeds, and shards of it.

use std::collections::HashSet;
use std::fmt;
use std::path::Path;

use nik_names::Named;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{SearchError, io_err};
use crate::fsutil;

/// The name of the file in a search directory that records its spec.
pub const SPEC_FILE: &str = "search.json";

/// A grid search: every (optimizer, activation, loss) configuration trained
/// `repeats` times. `robot`, `epochs` and `extra` are passed through to the
/// [`crate::Runner`], which is built from the same spec; this crate only
/// records them, so that a directory never mixes results of different
/// searches.
///
/// `extra` is the runner's side of the spec, of a type the runner's crate
/// defines ([`SpecExtra`]): the settings that change a run's result, and
/// the names the grid's axes accept, so that a spec naming an optimizer
/// the runner does not know is refused when it is built or read, not when
/// its runs fail. The default, [`serde_json::Value`], accepts any plain
/// names and any settings (reports and tests, which need no runner).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(serialize = "E: Serialize", deserialize = "E: DeserializeOwned"))]
pub struct SearchSpec<E = serde_json::Value> {
    pub robot: String,
    pub optimizers: Vec<String>,
    pub activations: Vec<String>,
    pub losses: Vec<String>,
    pub repeats: usize,
    pub base_seed: u64,
    /// Maximum epochs (None = the trainer's default).
    pub epochs: Option<usize>,
    /// Anything else that changes a run's result (learning rate, data set
    /// size, ...), compared as a whole when a directory is reused. Read as
    /// `null` from a file that has none.
    pub extra: E,
}

/// The runner's side of a [`SearchSpec`]: settings recorded in
/// `search.json` (as JSON, compared field by field when a directory is
/// reused) and the names the grid axes accept.
pub trait SpecExtra: Clone + PartialEq + fmt::Debug + Serialize + DeserializeOwned {
    /// The names each grid axis accepts; `None` accepts any plain name
    /// (letters, digits, `_`, `-`, `.`).
    fn grid_names() -> Option<GridNames> {
        None
    }
}

/// Untyped settings: any JSON, any plain grid names.
impl SpecExtra for serde_json::Value {}

/// The names each grid axis of a search accepts, supplied by the runner's
/// side (this crate does not know what an optimizer is).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GridNames {
    pub optimizers: Vec<&'static str>,
    pub activations: Vec<&'static str>,
    pub losses: Vec<&'static str>,
}

impl GridNames {
    /// The names of three enums named with `nik_names` (the runner's
    /// optimizer, activation and loss types), in declaration order.
    pub fn of<O: Named, A: Named, L: Named>() -> GridNames {
        fn names<T: Named>() -> Vec<&'static str> {
            T::ALL.iter().map(|v| v.name()).collect()
        }
        GridNames {
            optimizers: names::<O>(),
            activations: names::<A>(),
            losses: names::<L>(),
        }
    }
}

/// One training run of a search.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct RunSpec {
    /// Position in [`SearchSpec::runs`]; shards are defined on it.
    pub index: usize,
    pub optimizer: String,
    pub activation: String,
    pub loss: String,
    /// 0-based repeat number.
    pub repeat: usize,
    /// The seed of everything random in the run (data split, shuffling,
    /// initial weights): see [`run_seed`].
    pub seed: u64,
}

impl RunSpec {
    /// The run's unique name in a search, `optimizer/activation/loss/r{repeat}`,
    /// e.g. `adam/swish/mse/r3`.
    pub fn key(&self) -> String {
        run_key(&self.optimizer, &self.activation, &self.loss, self.repeat)
    }
}

pub(crate) fn run_key(optimizer: &str, activation: &str, loss: &str, repeat: usize) -> String {
    format!("{optimizer}/{activation}/{loss}/r{repeat}")
}

/// The seed of repeat `repeat`: output number `repeat + 1` of a SplitMix64
/// generator seeded with `base_seed` (Steele, Lea & Flood 2014, the
/// generator Java's `SplittableRandom` and the xoshiro authors use to seed
/// other generators). It depends on the repeat only, not on the
/// configuration, so within one repeat every configuration sees the same
/// data split, shuffles and initial-weight stream and configurations are
/// compared on equal footing; repeats get well-mixed distinct seeds even for
/// consecutive or small base seeds.
pub fn run_seed(base_seed: u64, repeat: usize) -> u64 {
    nik_rng::nth_output(base_seed, repeat as u64 + 1)
}

/// Characters a grid value may contain: it becomes part of run keys (which
/// use `/`), CSV cells and file names, so it is kept to a plain alphabet.
pub(crate) fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

fn check_list(
    field: &str,
    values: &[String],
    allowed: Option<&[&'static str]>,
) -> Result<(), SearchError> {
    let err = |message: String| SearchError::Spec {
        field: field.to_string(),
        message,
    };
    if values.is_empty() {
        return Err(err("empty: at least one value is needed".into()));
    }
    let mut seen = HashSet::new();
    for v in values {
        if !valid_name(v) {
            return Err(err(format!(
                "{v:?} is not a name (letters, digits, '_', '-', '.')"
            )));
        }
        if let Some(allowed) = allowed
            && !allowed.contains(&v.as_str())
        {
            return Err(err(format!(
                "unknown value {v:?}; expected one of: {}",
                allowed.join(", ")
            )));
        }
        if !seen.insert(v.as_str()) {
            return Err(err(format!("{v:?} is listed twice")));
        }
    }
    Ok(())
}

impl SearchSpec {
    /// The report's grid: sgd, rmsprop, adam, nadam × relu, tanh, swish,
    /// sigmoid × mse, mae, huber, log_cosh, 10 repeats, base seed 0.
    pub fn default_grid(robot: &str) -> SearchSpec {
        let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
        SearchSpec {
            robot: robot.to_string(),
            optimizers: v(&["sgd", "rmsprop", "adam", "nadam"]),
            activations: v(&["relu", "tanh", "swish", "sigmoid"]),
            losses: v(&["mse", "mae", "huber", "log_cosh"]),
            repeats: 10,
            base_seed: 0,
            epochs: None,
            extra: serde_json::Value::Null,
        }
    }
}

impl<E: SpecExtra> SearchSpec<E> {
    /// Checks that the spec describes a non-empty grid of distinct plain
    /// names, each one the runner's side accepts ([`SpecExtra::grid_names`]).
    pub fn validate(&self) -> Result<(), SearchError> {
        if self.robot.is_empty() || self.robot.contains(['\n', '\r']) {
            return Err(SearchError::Spec {
                field: "robot".into(),
                message: format!("{:?} is not a robot name", self.robot),
            });
        }
        let names = E::grid_names();
        let names = names.as_ref();
        check_list(
            "optimizers",
            &self.optimizers,
            names.map(|n| n.optimizers.as_slice()),
        )?;
        check_list(
            "activations",
            &self.activations,
            names.map(|n| n.activations.as_slice()),
        )?;
        check_list("losses", &self.losses, names.map(|n| n.losses.as_slice()))?;
        if self.repeats == 0 {
            return Err(SearchError::Spec {
                field: "repeats".into(),
                message: "0: at least one repeat is needed".into(),
            });
        }
        if self.epochs == Some(0) {
            return Err(SearchError::Spec {
                field: "epochs".into(),
                message: "0: at least one epoch is needed".into(),
            });
        }
        Ok(())
    }

    /// Number of configurations (optimizer × activation × loss).
    pub fn configs(&self) -> usize {
        self.optimizers.len() * self.activations.len() * self.losses.len()
    }

    /// Every run, `repeats × optimizers × activations × losses` of them, in
    /// this order: repeat outermost, then optimizer, activation, loss (each
    /// in the order listed), so that
    /// `index = ((repeat * O + o) * A + a) * L + l`. Repeat outermost means
    /// the first `configs()` runs are a complete grid, which a partial
    /// search can already report on, and a round-robin shard gets every
    /// configuration in equal measure.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut out = Vec::with_capacity(self.configs() * self.repeats);
        for repeat in 0..self.repeats {
            let seed = run_seed(self.base_seed, repeat);
            for o in &self.optimizers {
                for a in &self.activations {
                    for l in &self.losses {
                        out.push(RunSpec {
                            index: out.len(),
                            optimizer: o.clone(),
                            activation: a.clone(),
                            loss: l.clone(),
                            repeat,
                            seed,
                        });
                    }
                }
            }
        }
        out
    }

    /// The spec with its settings as JSON: what `search.json` holds and
    /// what reused directories are compared on.
    pub fn to_untyped(&self) -> SearchSpec {
        SearchSpec {
            robot: self.robot.clone(),
            optimizers: self.optimizers.clone(),
            activations: self.activations.clone(),
            losses: self.losses.clone(),
            repeats: self.repeats,
            base_seed: self.base_seed,
            epochs: self.epochs,
            // A derived Serialize of plain fields cannot fail.
            extra: serde_json::to_value(&self.extra).unwrap_or(serde_json::Value::Null),
        }
    }

    /// Parses `search.json` text (`file` names it in errors): the JSON,
    /// then the grid's names ([`SearchSpec::validate`]), then the settings
    /// as `E`. Each error names the file and the field.
    pub fn parse(file: &Path, text: &str) -> Result<Self, SearchError> {
        let json_err = |message: String| SearchError::Json {
            file: file.to_path_buf(),
            message,
        };
        let mut value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| json_err(format!("not a search spec: {e}")))?;
        if let Some(obj) = value.as_object_mut() {
            obj.entry("extra").or_insert(serde_json::Value::Null);
        }
        let untyped: SearchSpec = serde_json::from_value(value)
            .map_err(|e| json_err(format!("not a search spec: {e}")))?;
        let spec = SearchSpec {
            robot: untyped.robot,
            optimizers: untyped.optimizers,
            activations: untyped.activations,
            losses: untyped.losses,
            repeats: untyped.repeats,
            base_seed: untyped.base_seed,
            epochs: untyped.epochs,
            extra: serde_json::from_value::<E>(untyped.extra).map_err(|e| {
                SearchError::SpecFile {
                    file: file.to_path_buf(),
                    field: "extra".into(),
                    message: e.to_string(),
                }
            })?,
        };
        spec.validate().map_err(|e| match e {
            SearchError::Spec { field, message } => SearchError::SpecFile {
                file: file.to_path_buf(),
                field,
                message,
            },
            other => other,
        })?;
        Ok(spec)
    }

    /// Reads `dir/search.json` as a spec of this runner's side, if there
    /// is one (see [`SearchSpec::parse`]).
    pub fn read(dir: &Path) -> Result<Option<Self>, SearchError> {
        let file = dir.join(SPEC_FILE);
        let text = match std::fs::read_to_string(&file) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io_err(&file)(e)),
        };
        Self::parse(&file, &text).map(Some)
    }
}

/// Validates a shard `(i, n)`: `n >= 1` and `0 <= i < n`.
pub fn check_shard(i: usize, n: usize) -> Result<(), SearchError> {
    let text = format!("{i}/{n}");
    if n == 0 {
        return Err(SearchError::Shard {
            text,
            message: "N = 0: there must be at least one shard".into(),
        });
    }
    if i >= n {
        return Err(SearchError::Shard {
            text,
            message: format!(
                "shard index I = {i} is out of range: I is 0-based, 0..={} for N = {n}",
                n - 1
            ),
        });
    }
    Ok(())
}

/// Parses `--shard I/N`: N shards, I the 0-based index in `0..N` (the
/// numbering of `$SLURM_ARRAY_TASK_ID` for `--array=0-(N-1)`).
pub fn parse_shard(text: &str) -> Result<(usize, usize), SearchError> {
    let err = |message: &str| SearchError::Shard {
        text: text.to_string(),
        message: message.to_string(),
    };
    let (a, b) = text
        .trim()
        .split_once('/')
        .ok_or_else(|| err("expected I/N, e.g. 0/4 (I is 0-based)"))?;
    let i = a
        .trim()
        .parse::<usize>()
        .map_err(|_| err("I is not a non-negative integer"))?;
    let n = b
        .trim()
        .parse::<usize>()
        .map_err(|_| err("N is not a positive integer"))?;
    check_shard(i, n).map_err(|e| match e {
        SearchError::Shard { message, .. } => SearchError::Shard {
            text: text.to_string(),
            message,
        },
        other => other,
    })?;
    Ok((i, n))
}

/// Shard `i` of `n`: the runs whose `index % n == i` (round robin), in
/// their original order. Shards `0..n` partition any run list; with the
/// order of [`SearchSpec::runs`] every shard gets a near-equal share of
/// every configuration and repeat. A shard may be empty when `n` exceeds
/// the run count.
pub fn shard(runs: &[RunSpec], i: usize, n: usize) -> Result<Vec<RunSpec>, SearchError> {
    check_shard(i, n)?;
    Ok(runs.iter().filter(|r| r.index % n == i).cloned().collect())
}

/// Fields that change the result of a run with a given key; the others
/// (the grid lists and `repeats`) only say which runs exist, so a directory
/// may be reused to grow or shrink the grid.
const RUN_RELEVANT: [&str; 4] = ["robot", "base_seed", "epochs", "extra"];

/// The first difference between two JSON values, as (dotted path, a, b).
fn first_difference(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
) -> Option<(String, String, String)> {
    use serde_json::Value;
    if let (Value::Object(x), Value::Object(y)) = (a, b) {
        let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
        keys.sort();
        keys.dedup();
        for k in keys {
            let (va, vb) = (
                x.get(k).unwrap_or(&Value::Null),
                y.get(k).unwrap_or(&Value::Null),
            );
            if let Some(d) = first_difference(&format!("{path}.{k}"), va, vb) {
                return Some(d);
            }
        }
        return None;
    }
    (a != b).then(|| (path.to_string(), a.to_string(), b.to_string()))
}

/// Checks `spec` against the first run-relevant field that differs from
/// `recorded`.
pub(crate) fn compare_specs<E: SpecExtra>(
    file: &Path,
    recorded: &SearchSpec<E>,
    spec: &SearchSpec<E>,
) -> Result<(), SearchError> {
    let (r, s) = (to_value(recorded), to_value(spec));
    for field in RUN_RELEVANT {
        let (a, b) = (&r[field], &s[field]);
        if let Some((field, recorded, now)) = first_difference(field, a, b) {
            return Err(SearchError::SpecMismatch {
                file: file.to_path_buf(),
                field,
                recorded,
                now,
            });
        }
    }
    Ok(())
}

fn to_value<E: SpecExtra>(spec: &SearchSpec<E>) -> serde_json::Value {
    // A derived Serialize of plain fields cannot fail.
    serde_json::to_value(spec).unwrap_or(serde_json::Value::Null)
}

/// Reads `dir/search.json`, if there is one, with its settings as JSON
/// (any runner's search: what reports read). [`SearchSpec::read`] reads
/// it as one runner's spec, its names and settings checked.
pub fn read_spec(dir: &Path) -> Result<Option<SearchSpec>, SearchError> {
    SearchSpec::read(dir)
}

/// Checks `spec` against the one recorded in `dir`, if any, without
/// writing anything: a search is refused before any work when it would
/// resume a directory under different run-relevant settings.
pub fn check_resumable<E: SpecExtra>(dir: &Path, spec: &SearchSpec<E>) -> Result<(), SearchError> {
    spec.validate()?;
    match SearchSpec::<E>::read(dir)? {
        Some(recorded) => compare_specs(&dir.join(SPEC_FILE), &recorded, spec),
        None => Ok(()),
    }
}

/// Records `spec` in `dir/search.json`, or checks it against the one there.
/// Creating the file is race-free between shards started at once (hard
/// link of a complete temporary file, which fails if the name exists); a
/// grid change replaces the recorded spec.
pub(crate) fn record_spec<E: SpecExtra>(
    dir: &Path,
    spec: &SearchSpec<E>,
) -> Result<(), SearchError> {
    let file = dir.join(SPEC_FILE);
    // Settings as JSON (keys sorted), the spec's fields in their order.
    let mut text =
        serde_json::to_string_pretty(&spec.to_untyped()).map_err(|e| SearchError::Json {
            file: file.clone(),
            message: e.to_string(),
        })?;
    text.push('\n');
    if fsutil::create_new_atomic(&file, text.as_bytes())? {
        return Ok(());
    }
    let recorded = SearchSpec::<E>::read(dir)?.ok_or_else(|| SearchError::Json {
        file: file.clone(),
        message: "vanished while being read".into(),
    })?;
    compare_specs(&file, &recorded, spec)?;
    if recorded != *spec {
        tracing::info!(file = %file.display(), "the grid changed (lists or repeats); recording the new spec");
        fsutil::write_atomic(&file, text.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A runner's side that knows two optimizers.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Known {
        lr: f64,
    }

    impl SpecExtra for Known {
        fn grid_names() -> Option<GridNames> {
            Some(GridNames {
                optimizers: vec!["sgd", "adam"],
                activations: vec!["relu"],
                losses: vec!["mse"],
            })
        }
    }

    fn spec() -> SearchSpec<Known> {
        SearchSpec {
            robot: "sim".into(),
            optimizers: vec!["adam".into()],
            activations: vec!["relu".into()],
            losses: vec!["mse".into()],
            repeats: 1,
            base_seed: 0,
            epochs: Some(2),
            extra: Known { lr: 0.5 },
        }
    }

    #[test]
    fn names_the_runner_does_not_know_are_refused_when_built_and_read() {
        let mut s = spec();
        s.validate().unwrap();
        s.optimizers.push("adamw".into());
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("optimizers") && e.contains("adamw") && e.contains("sgd, adam"),
            "{e}"
        );

        let text = serde_json::to_string(&s.to_untyped()).unwrap();
        let e = SearchSpec::<Known>::parse(Path::new("d/search.json"), &text).unwrap_err();
        assert!(
            matches!(&e, SearchError::SpecFile { field, .. } if field == "optimizers"),
            "{e}"
        );
        assert!(e.to_string().contains("d/search.json"), "{e}");
        // Read untyped (a report), any plain name is a name.
        assert!(SearchSpec::<serde_json::Value>::parse(Path::new("x"), &text).is_ok());
    }

    #[test]
    fn typed_settings_round_trip_and_a_missing_extra_reads_as_null() {
        let s = spec();
        let text = serde_json::to_string_pretty(&s.to_untyped()).unwrap();
        assert_eq!(
            SearchSpec::<Known>::parse(Path::new("x"), &text).unwrap(),
            s
        );
        let e = SearchSpec::<Known>::parse(Path::new("x"), &text.replace("\"lr\"", "\"rate\""))
            .unwrap_err();
        assert!(
            matches!(&e, SearchError::SpecFile { field, .. } if field == "extra"),
            "{e}"
        );
        let mut v = serde_json::to_value(s.to_untyped()).unwrap();
        v.as_object_mut().unwrap().remove("extra");
        let untyped =
            SearchSpec::<serde_json::Value>::parse(Path::new("x"), &v.to_string()).unwrap();
        assert_eq!(untyped.extra, serde_json::Value::Null);
    }
}
