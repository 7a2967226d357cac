//! Model files bound to the robot asked for, and solvers built from the
//! library's registry ([`nik_infer::SolverKind`]) with the CLI's hints.

use anyhow::{Context, Result, bail};
use nik_infer::{Model, SolverKind, SolverSettings};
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
    let model = Model::load(std::path::Path::new(path))
        .with_context(|| format!("cannot load model {path}"))?;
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
        } else if let (Some(recorded), Some(source)) = (&model.meta.urdf_sha256, source)
            && let Some(now) = crate::args::urdf_sha256(source)?
            && now != *recorded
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

/// The solvers `kinds` for `robot` (the network of `model` where a kind
/// needs one), built by the library's registry.
pub fn build_all(
    kinds: &[SolverKind],
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
) -> Result<Vec<Box<dyn Solver + Send>>> {
    kinds
        .iter()
        .map(|&kind| {
            nik_infer::build(kind, robot, model, settings).with_context(|| {
                if kind.needs_model() && model.is_none() {
                    format!("--solver {kind} needs --model")
                } else {
                    format!("cannot build solver {kind}")
                }
            })
        })
        .collect()
}

/// The solvers that need `--model`, in words (`cold, net, net+refine and
/// cascade`): from the library's registry, so a message cannot drift.
pub fn model_solvers() -> String {
    let names: Vec<&str> = SolverKind::ALL
        .iter()
        .filter(|k| k.needs_model())
        .map(|k| k.name())
        .collect();
    match names.split_last() {
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    }
}
