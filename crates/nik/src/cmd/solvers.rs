//! Building any of nik's solvers by name, behind the common trait.

use anyhow::{Context, Result, bail};
use nik_infer::{Model, NetSolver};
use nik_kinematics::{ClosedForm, Dls, DlsConfig, Robot, Solver};

/// Default refinement steps of `net+refine`.
pub const DEFAULT_REFINE: usize = 2;

/// Loads a model file and checks it was trained for `robot`'s joint count.
pub fn load_model(path: &str, robot: Option<&Robot>) -> Result<Model> {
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
        if trained != robot {
            tracing::warn!(
                "model {path} was trained for robot `{}`, whose DH table differs from `{}`",
                trained.name(),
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
            Box::new(NetSolver::new(model, steps))
        }
        "dls" => Box::new(Dls::new(robot, DlsConfig::default())),
        "analytic" => Box::new(ClosedForm::new(robot)?),
        other => bail!("unknown solver `{other}`: use net, net+refine, dls or analytic"),
    })
}
