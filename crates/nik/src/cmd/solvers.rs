//! Building any of nik's solvers by name, behind the common trait.

use anyhow::{Context, Result, bail};
use nik_infer::{Model, NetSolver};
use nik_kinematics::{ClosedForm, Dls, DlsConfig, Robot, Solver};

/// Default refinement steps of `net+refine`.
pub const DEFAULT_REFINE: usize = 2;

/// Loads a model file (validated: weights, metadata, its robot) and, with
/// `robot`, binds it to that robot: a model trained for an arm with
/// another joint count is refused, and one trained for an arm of other
/// geometry (DH table, base rotation, tool) too, unless
/// `allow_other_robot` — then it answers for `robot` with a warning, and
/// every residual is computed on `robot`.
pub fn load_model(path: &str, robot: Option<&Robot>, allow_other_robot: bool) -> Result<Model> {
    let model = Model::load(std::path::Path::new(path))
        .with_context(|| format!("cannot load model {path}"))?;
    if let Some(robot) = robot {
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
        }
    }
    Ok(model)
}

/// A solver by name: `net`, `net+refine`, `dls`, `analytic`.
pub fn build(
    name: &str,
    robot: &Robot,
    model: Option<&Model>,
    refine: usize,
) -> Result<Box<dyn Solver>> {
    Ok(match name {
        "net" | "net+refine" => {
            let model = model.with_context(|| format!("solver `{name}` needs --model"))?;
            let steps = if name == "net" { 0 } else { refine.max(1) };
            Box::new(NetSolver::for_robot(model, robot, steps)?)
        }
        "dls" => Box::new(Dls::new(robot, DlsConfig::default())),
        "analytic" => Box::new(ClosedForm::new(robot)?),
        other => bail!("unknown solver `{other}`: use net, net+refine, dls or analytic"),
    })
}
