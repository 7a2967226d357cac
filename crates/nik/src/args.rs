//! Flag groups that several commands share, flattened into their argument
//! structs. Defaults come from the libraries' constants and `Default`s, so
//! a changed default changes every command at once.

use std::path::Path;

use anyhow::{Context, Result};
use clap::Args;
use nik_data::{DatasetConfig, Sampling};
use nik_infer::Model;
use nik_kinematics::Robot;

/// Loads a preset or robot file, with the argument in the error.
pub fn load_robot(name_or_path: &str) -> Result<Robot> {
    Robot::load(name_or_path).with_context(|| format!("cannot load robot `{name_or_path}`"))
}

/// The robot a command works on: the positional ROBOT.
#[derive(Debug, Clone, Args)]
pub struct RobotArg {
    /// Preset name or TOML robot file.
    pub robot: String,
}

impl RobotArg {
    pub fn load(&self) -> Result<Robot> {
        load_robot(&self.robot)
    }

    /// The robot file, an input of the command (none for a preset).
    pub fn file(&self) -> Option<&Path> {
        crate::files::robot_file(&self.robot)
    }
}

/// A trained network for the commands that can solve with one (`nik ik`,
/// `nik eval`).
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Model file (.nikm): the solvers net, net+refine and cascade need one.
    #[arg(long, value_name = "MODEL")]
    pub model: Option<String>,
    /// Use a model trained for an arm of other geometry (refused
    /// otherwise); answers and errors are for ROBOT.
    #[arg(long, requires = "model")]
    pub allow_other_robot: bool,
}

impl ModelArgs {
    /// The model, if one is given, bound to `robot`.
    pub fn load(&self, robot: &Robot) -> Result<Option<Model>> {
        self.model
            .as_deref()
            .map(|m| crate::solvers::load_model(m, Some(robot), self.allow_other_robot))
            .transpose()
    }

    /// The model file, an input of the command.
    pub fn file(&self) -> Option<&Path> {
        self.model.as_deref().map(Path::new)
    }
}

/// The SPEC 2 grid dataset (`nik dataset`, `nik search`).
#[derive(Debug, Clone, Args)]
pub struct GridDataArgs {
    /// Dataset grid values per joint, both limits included (SPEC 2).
    #[arg(long, default_value_t = nik_data::SPEC_GRID)]
    pub grid: usize,
    /// Dataset rows per target (each a different current-joint input).
    #[arg(long, default_value_t = nik_data::SPEC_SAMPLES)]
    pub samples: usize,
    /// Dataset perturbation width: q_in = q + eps * (U(0,1) - 0.5) per
    /// joint, rad. Larger values train the network for larger jumps.
    #[arg(long, default_value_t = DatasetConfig::default().eps)]
    pub eps: f64,
}

impl GridDataArgs {
    /// The grid dataset, or `random` targets drawn inside the limits
    /// instead, with `seed`.
    pub fn config(&self, random: Option<usize>, seed: u64) -> DatasetConfig {
        let sampling = match random {
            Some(targets) => Sampling::Random {
                targets,
                samples: self.samples,
            },
            None => Sampling::Grid {
                points_per_joint: self.grid,
                samples: self.samples,
            },
        };
        DatasetConfig {
            sampling,
            eps: self.eps,
            seed,
        }
    }
}
