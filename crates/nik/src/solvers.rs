//! Model files bound to the robot asked for, and solvers built from the
//! library's registry ([`nik_infer::SolverKind`]) with the CLI's hints.

use anyhow::{Context, Result, anyhow, bail};
use std::path::Path;

use nik_infer::{
    BuildError, Model, SolverKind, SolverOption, SolverOptions, SolverSettings, Target,
    UrdfProvenance,
};
use nik_kinematics::{Robot, Solver};

/// Loads a model file (validated: weights, metadata, its robot) and, with
/// `robot`, binds it to that robot: a model trained for an arm with
/// another joint count is refused, and one trained for an arm of other
/// geometry (DH table, base rotation, tool) too, unless
/// `allow_other_robot` — then it answers for `robot` with a warning, and
/// every residual is computed on `robot`.
pub fn load_model(
    path: &str,
    robot: Option<(&Robot, Option<&str>)>,
    allow_other_robot: bool,
) -> Result<Model> {
    let model =
        Model::load(Path::new(path)).with_context(|| format!("cannot load model {path}"))?;
    if let Some((robot, source)) = robot {
        let trained = model.robot();
        if trained.dof() != robot.dof() {
            bail!(
                "model {path} was trained for robot `{}` with {} joints, but robot `{}` has {}",
                trained.name(),
                trained.dof(),
                robot.name(),
                robot.dof()
            );
        }
        if let Err(e) = model.check_robot(robot) {
            if !allow_other_robot {
                bail!("model {path}: {e}; pass --allow-other-robot to use it anyway");
            }
            tracing::warn!(
                "model {path}: {e}; using it for `{}` anyway (--allow-other-robot), \
                 residuals on `{}`",
                robot.name(),
                robot.name()
            );
        } else if let Some(source) = source.filter(|s| crate::args::is_urdf(s))
            && let UrdfProvenance::Changed { recorded, now } = model
                .urdf_provenance(Path::new(source))
                .with_context(|| format!("cannot read {source}"))?
        {
            // The chain is what the network learned, and it is the same.
            tracing::info!(
                "model {path} was trained on a URDF file of SHA-256 {recorded}; {source} is \
                 {now}, but its chain from `{}` to `{}` is the same: using the model",
                robot.chain().map_or("?", |c| c.base_link()),
                robot.chain().map_or("?", |c| c.tip_link())
            );
        }
    }
    Ok(model)
}

/// The settings of `kind` on `target`s with the caller's `options`, from
/// the library's registry; a bad option is named by its flag.
pub fn settings(
    kind: SolverKind,
    target: Target,
    options: &SolverOptions,
) -> Result<SolverSettings> {
    SolverSettings::new(kind, target, options).map_err(|e| match e {
        BuildError::BadOption {
            option,
            value,
            range,
        } => anyhow!("{} {value}: the {option} must be {range}", flag(option)),
        e => anyhow!(e),
    })
}

/// The flag that sets `option` (the same in every command that has it).
pub fn flag(option: SolverOption) -> &'static str {
    match option {
        SolverOption::PositionTolerance => "--tolerance",
        SolverOption::OrientationTolerance => "--orientation-tolerance",
        SolverOption::MaxIterations => "--max-iterations",
        SolverOption::NetPasses => "--net-passes",
    }
}

/// The solver of `settings` for `robot` (the network of `model` where the
/// kind needs one), built by the library's registry; the errors say which
/// flag or which training option is missing.
pub fn build(
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
) -> Result<Box<dyn Solver + Send>> {
    nik_infer::build(robot, model, settings).map_err(|e| build_error(settings.kind, e))
}

/// [`build`] `copies` times, for a batch split over threads
/// ([`nik_infer::build_copies`]).
pub fn build_copies(
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
    copies: usize,
) -> Result<Vec<Box<dyn Solver + Send>>> {
    nik_infer::build_copies(robot, model, settings, copies)
        .map_err(|e| build_error(settings.kind, e))
}

/// A registry error in the CLI's words: which flag or training option is
/// missing.
fn build_error(kind: SolverKind, e: BuildError) -> anyhow::Error {
    match e {
        BuildError::NeedsModel(_) => anyhow!("--solver {kind} needs --model"),
        BuildError::NoColdStartTable(_) => anyhow!(
            "--solver {kind} needs a model with a cold-start table (train it with nik train \
             --cold-start); this model has none"
        ),
        e => anyhow!(e).context(format!("cannot build solver {kind}")),
    }
}

/// The solvers that need `--model`, in words (`cold, net, net+refine and
/// cascade`): from the library's registry, so a message cannot drift.
pub fn model_solvers() -> String {
    let names: Vec<&str> = SolverKind::ALL
        .iter()
        .filter(|k| k.needs_model())
        .map(|k| k.name())
        .collect();
    and_list(&names)
}

fn and_list(names: &[&str]) -> String {
    match names.split_last() {
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// `--solver`'s help: every solver of the registry with what it is, and
/// which need --model.
pub fn solver_help(default: &str) -> String {
    let list: Vec<String> = SolverKind::ALL
        .iter()
        .map(|k| format!("{} ({})", k.name(), k.about()))
        .collect();
    format!(
        "Solver: {}. {} need --model. Default: {default}.",
        list.join("; "),
        model_solvers()
    )
}

/// The solvers that answer full poses, in words: those without a model,
/// and with a pose network the learned ones.
pub fn pose_solvers() -> String {
    let names = |model: bool| -> Vec<&'static str> {
        SolverKind::ALL
            .iter()
            .filter(|k| k.solves_poses() && k.needs_model() == model)
            .map(|k| k.name())
            .collect()
    };
    format!(
        "{}, or with a pose model {}",
        names(false).join(", "),
        and_list(&names(true))
    )
}
