//! A study: nik's grid search with real runs. A run trains a network with
//! `nik-train` on the search's dataset (`nik-data`) and evaluates it with
//! `nik-eval` on the robot's paths: [`StudyRunner`] is the
//! [`nik_search::Runner`] that `nik-search` is given, since that crate must
//! not know what a run does (its tests use a fake runner and finish in
//! milliseconds).
//!
//! [`Study`] is what a search is made of (robot, grid, repeats, training
//! settings, dataset); [`Study::spec`] gives its typed
//! [`nik_search::SearchSpec`], whose `extra` is [`StudySettings`] and whose
//! grid names are checked against the optimizers, activations and losses
//! nik trains ([`StudySettings`]'s [`nik_search::SpecExtra`]), so that a
//! `search.json` naming an unknown one is refused when it is read.
//!
//! This crate must not depend on clap, on a terminal or on ROS, and prints
//! nothing: the CLI parses flags into a [`Study`] and reports.

use nik_data::{DataError, Dataset, DatasetConfig, Sampling};
use nik_eval::{EvalError, Metrics, Path as EvalPath};
use nik_infer::{Activation, NetSolver};
use nik_kinematics::Robot;
use nik_search::{GridNames, PathMetrics, RunOutcome, RunSpec, Runner, SearchSpec, SpecExtra};
use nik_train::{LossKind, OptimizerKind, Protocol, TrainConfig, TrainError, TrainOutcome};
use serde::{Deserialize, Serialize};

/// The [`SearchSpec`] of a study.
pub type StudySpec = SearchSpec<StudySettings>;

/// The `TrainConfig` fields a search varies or that do not change a run's
/// result; they are left out of [`StudySettings::training`].
const PER_RUN_FIELDS: [&str; 7] = [
    "protocol",
    "optimizer",
    "activation",
    "loss",
    "seed",
    "threads",
    "device",
];

/// Why a study could not be set up or one of its runs failed; each message
/// is the library's own.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A run names an optimizer, activation or loss nik does not train.
    #[error("{0}")]
    Name(String),
    #[error(transparent)]
    Data(#[from] DataError),
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// The trainer returned no epoch record.
    #[error("training ran no epoch")]
    NoEpoch,
}

/// The settings of a study besides its grid: the `extra` of its
/// `search.json`, compared field by field when a search directory is
/// reused, so that a search is never resumed under another protocol, other
/// training settings, another dataset or another robot geometry. Fields in
/// the order of their JSON keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySettings {
    /// Dataset perturbation width, rad (SPEC 2).
    pub eps: f64,
    /// Dataset grid values per joint (SPEC 2).
    pub grid: usize,
    /// The training protocol, recorded on its own so that resuming under
    /// another one names it rather than one of its defaults.
    pub protocol: Protocol,
    /// The robot, in full: a robot file edited between two invocations is
    /// another search.
    pub robot_definition: Robot,
    /// Dataset rows per grid point (SPEC 2).
    pub samples: usize,
    /// Threads per training: results are bit-identical only for the same
    /// value.
    pub train_threads: usize,
    /// The run-independent training settings as resolved for the protocol:
    /// the `TrainConfig` of every run without the fields a run sets
    /// (optimizer, activation, loss, seed) or that do not change its result
    /// (threads, device).
    pub training: serde_json::Map<String, serde_json::Value>,
}

impl SpecExtra for StudySettings {
    /// The optimizers, activations and losses nik trains.
    fn grid_names() -> Option<GridNames> {
        Some(GridNames::of::<OptimizerKind, Activation, LossKind>())
    }
}

/// A grid search with real runs: every (optimizer, activation, loss)
/// trained `repeats` times from `base`, on one dataset of the robot.
#[derive(Debug, Clone)]
pub struct Study {
    pub robot: Robot,
    pub optimizers: Vec<OptimizerKind>,
    pub activations: Vec<Activation>,
    pub losses: Vec<LossKind>,
    /// Trainings per configuration, with distinct seeds.
    pub repeats: usize,
    /// The base of the runs' seeds (see [`nik_search::run_seed`]), and the
    /// dataset's seed.
    pub base_seed: u64,
    /// The training config every run starts from; a run sets its
    /// optimizer, activation, loss and seed. Its `threads` are each
    /// training's.
    pub base: TrainConfig,
    /// Dataset grid values per joint (SPEC 2).
    pub grid: usize,
    /// Dataset rows per grid point.
    pub samples: usize,
    /// Dataset perturbation width, rad.
    pub eps: f64,
}

impl Study {
    /// Checks the training settings (before any dataset is generated).
    pub fn validate(&self) -> Result<(), StudyError> {
        Ok(self.base.validate()?)
    }

    /// The search's spec, as recorded in `search.json`.
    pub fn spec(&self) -> StudySpec {
        let names = |v: &mut dyn Iterator<Item = &'static str>| {
            v.map(str::to_string).collect::<Vec<String>>()
        };
        let mut training = match serde_json::to_value(&self.base) {
            Ok(serde_json::Value::Object(map)) => map,
            _ => serde_json::Map::new(),
        };
        for per_run in PER_RUN_FIELDS {
            training.remove(per_run);
        }
        SearchSpec {
            robot: self.robot.name().to_string(),
            optimizers: names(&mut self.optimizers.iter().map(|o| o.name())),
            activations: names(&mut self.activations.iter().map(|a| a.name())),
            losses: names(&mut self.losses.iter().map(|l| l.name())),
            repeats: self.repeats,
            base_seed: self.base_seed,
            epochs: Some(self.base.epochs),
            extra: StudySettings {
                eps: self.eps,
                grid: self.grid,
                protocol: self.base.protocol,
                robot_definition: self.robot.clone(),
                samples: self.samples,
                train_threads: self.base.threads,
                training,
            },
        }
    }

    /// The dataset every run trains on (SPEC 2 grid, seeded with the base seed).
    pub fn dataset_config(&self) -> DatasetConfig {
        DatasetConfig {
            sampling: Sampling::Grid {
                points_per_joint: self.grid,
                samples: self.samples,
            },
            eps: self.eps,
            seed: self.base_seed,
        }
    }

    /// The runner of the study's runs: generates the dataset and the
    /// evaluation paths (circle, ellipse, star) once.
    pub fn into_runner(self) -> Result<StudyRunner, StudyError> {
        let data = nik_data::generate(&self.robot, &self.dataset_config())?;
        let paths = nik_eval::paths_named(&self.robot, "all")?;
        Ok(StudyRunner {
            robot: self.robot,
            data,
            paths,
            base: self.base,
        })
    }
}

/// Trains and evaluates the runs of a study (one at a time per call, from
/// several threads at once).
pub struct StudyRunner {
    robot: Robot,
    data: Dataset,
    paths: Vec<EvalPath>,
    base: TrainConfig,
}

impl StudyRunner {
    /// The training config of `run`.
    pub fn config(&self, run: &RunSpec) -> Result<TrainConfig, StudyError> {
        Ok(TrainConfig {
            optimizer: parse(&run.optimizer)?,
            activation: parse(&run.activation)?,
            loss: parse(&run.loss)?,
            seed: run.seed,
            ..self.base.clone()
        })
    }

    /// Trains `run` and evaluates the network alone on every path.
    pub fn train_and_evaluate(&self, run: &RunSpec) -> Result<RunOutcome, StudyError> {
        let cfg = self.config(run)?;
        let outcome = nik_train::train(&self.robot, &self.data, &cfg, &mut |_| {})?;
        let mut solver = NetSolver::new(&outcome.model, 0);
        let paths = self
            .paths
            .iter()
            .map(|path| {
                let (_, m) = nik_eval::evaluate(&self.robot, &mut solver, path)?;
                Ok(path_metrics(&m))
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        run_outcome(&outcome, paths)
    }
}

impl Runner for StudyRunner {
    fn path_names(&self) -> Vec<String> {
        self.paths.iter().map(|p| p.name.clone()).collect()
    }

    fn run(&self, run: &RunSpec) -> Result<RunOutcome, String> {
        self.train_and_evaluate(run).map_err(|e| e.to_string())
    }
}

fn parse<T: std::str::FromStr>(name: &str) -> Result<T, StudyError>
where
    T::Err: std::fmt::Display,
{
    name.parse()
        .map_err(|e: T::Err| StudyError::Name(e.to_string()))
}

/// The search's figures of one path out of nik-eval's metrics. (A
/// function, not `From`: neither type is this crate's, and neither crate
/// may see the other.)
pub fn path_metrics(m: &Metrics) -> PathMetrics {
    PathMetrics {
        ise: m.ise,
        rmse_mm: m.rmse_mm,
        mean_mm: m.mean_mm,
        max_mm: m.max_mm,
        success_1mm: m.success_1mm,
        max_step_rad: m.max_step_rad,
    }
}

/// The results-table figures of a training: epochs run, the last epoch's
/// losses, the validation joint error of the kept (best) weights.
fn run_outcome(outcome: &TrainOutcome, paths: Vec<PathMetrics>) -> Result<RunOutcome, StudyError> {
    let last = outcome.history.last().ok_or(StudyError::NoEpoch)?;
    let best = outcome
        .history
        .iter()
        .find(|r| r.epoch == outcome.best_epoch)
        .unwrap_or(last);
    Ok(RunOutcome {
        epochs: outcome.history.len(),
        train_seconds: outcome.seconds,
        final_train_loss: last.train_loss,
        final_val_loss: last.val_loss,
        val_mae_rad: best.val_mae_rad,
        paths,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study() -> Study {
        Study {
            robot: nik_kinematics::preset("sim").unwrap(),
            optimizers: vec![OptimizerKind::Adam, OptimizerKind::Sgd],
            activations: vec![Activation::Swish],
            losses: vec![LossKind::Mse, LossKind::LogCosh],
            repeats: 2,
            base_seed: 0,
            base: TrainConfig::for_protocol(Protocol::Seed),
            grid: 4,
            samples: 1,
            eps: 0.2,
        }
    }

    #[test]
    fn spec_records_names_and_settings_without_per_run_fields() {
        let spec = study().spec();
        assert_eq!(spec.optimizers, ["adam", "sgd"]);
        assert_eq!(spec.losses, ["mse", "log_cosh"]);
        assert_eq!(spec.epochs, Some(study().base.epochs));
        assert_eq!(spec.extra.protocol, Protocol::Seed);
        for f in PER_RUN_FIELDS {
            assert!(!spec.extra.training.contains_key(f), "{f}");
        }
        assert!(spec.extra.training.contains_key("batch"));
        spec.validate().unwrap();
    }

    #[test]
    fn spec_round_trips_through_search_json() {
        let spec = study().spec();
        let text = serde_json::to_string_pretty(&spec.to_untyped()).unwrap();
        let back = StudySpec::parse(std::path::Path::new("search.json"), &text).unwrap();
        assert_eq!(back, spec);
    }

    #[test]
    fn unknown_names_are_refused_when_parsed() {
        let mut spec = study().spec().to_untyped();
        spec.activations = vec!["swish".into(), "gelu".into()];
        let text = serde_json::to_string(&spec).unwrap();
        let e = StudySpec::parse(std::path::Path::new("dir/search.json"), &text).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("dir/search.json") && m.contains("activations") && m.contains("gelu"),
            "{m}"
        );
        // The untyped reading (reports) accepts any plain name.
        assert!(SearchSpec::<serde_json::Value>::parse(std::path::Path::new("x"), &text).is_ok());
    }

    #[test]
    fn settings_of_another_kind_are_refused() {
        let mut spec = study().spec().to_untyped();
        spec.extra["protocol"] = "keras".into();
        let text = serde_json::to_string(&spec).unwrap();
        let e = StudySpec::parse(std::path::Path::new("search.json"), &text).unwrap_err();
        assert!(
            e.to_string().contains("extra") && e.to_string().contains("keras"),
            "{e}"
        );
    }

    #[test]
    fn metrics_convert_field_for_field() {
        let m = Metrics {
            robot: "sim".into(),
            path: "circle".into(),
            solver: "net".into(),
            ise: 1.0,
            rmse_mm: 2.0,
            mean_mm: 3.0,
            max_mm: 4.0,
            success_1mm: 0.5,
            success_0_01mm: 0.25,
            max_step_rad: 6.0,
            us_per_solve: 7.0,
            failures: 8,
            mean_deg: None,
            max_deg: None,
        };
        let p = path_metrics(&m);
        assert_eq!(
            (
                p.ise,
                p.rmse_mm,
                p.mean_mm,
                p.max_mm,
                p.success_1mm,
                p.max_step_rad
            ),
            (1.0, 2.0, 3.0, 4.0, 0.5, 6.0)
        );
    }
}
