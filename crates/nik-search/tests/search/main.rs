//! Behaviour of the orchestration with the deterministic fake runner.
//!
//! Every orchestration behaviour (resume, shards, merge, refusals), grouped
//! in the submodules, against the one wrapped fake runner defined here.

use std::collections::{BTreeSet, HashSet};
use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

use nik_search::fake::FakeRunner;
use nik_search::*;

mod merging;
mod outputs;
mod plan;
mod running;

fn small_spec() -> SearchSpec {
    let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
    SearchSpec {
        robot: "sim".into(),
        optimizers: v(&["sgd", "adam"]),
        activations: v(&["relu", "tanh", "swish"]),
        losses: v(&["mse", "mae"]),
        repeats: 3,
        base_seed: 42,
        epochs: Some(5),
        extra: serde_json::json!({"lr": 0.001}),
    }
}

fn quiet(_: usize, _: usize) {}

/// A runner that records which keys it was asked to run.
struct Counting {
    inner: FakeRunner,
    seen: Mutex<Vec<String>>,
}

impl Counting {
    fn new(inner: FakeRunner) -> Self {
        Counting {
            inner,
            seen: Mutex::new(Vec::new()),
        }
    }
    fn seen(&self) -> Vec<String> {
        let mut v = self.seen.lock().unwrap().clone();
        v.sort();
        v
    }
}

impl Runner for Counting {
    fn path_names(&self) -> Vec<String> {
        self.inner.path_names()
    }
    fn run(&self, run: &RunSpec) -> Result<RunOutcome, String> {
        self.seen.lock().unwrap().push(run.key());
        self.inner.run(run)
    }
}

/// The table a search must produce: the fake runner's oracle for every run.
fn oracle(spec: &SearchSpec, runner: &FakeRunner) -> Table {
    let rows = spec
        .runs()
        .iter()
        .map(|r| Row {
            key: r.key(),
            optimizer: r.optimizer.clone(),
            activation: r.activation.clone(),
            loss: r.loss.clone(),
            repeat: r.repeat,
            seed: r.seed,
            outcome: runner.outcome(r),
        })
        .collect();
    Table {
        paths: runner.paths.clone(),
        rows,
    }
}
