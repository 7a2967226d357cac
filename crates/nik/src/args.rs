//! Flag groups that several commands share, flattened into their argument
//! structs. Defaults come from the libraries' constants and `Default`s, so
//! a changed default changes every command at once.

use std::path::Path;

use anyhow::{Context, Result, bail};
use clap::Args;
use nik_data::{DatasetConfig, Sampling};
use nik_infer::Model;
use nik_kinematics::Robot;

/// Whether a ROBOT argument names a URDF file: it ends in `.urdf`, in any
/// case.
pub fn is_urdf(name_or_path: &str) -> bool {
    Path::new(name_or_path)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

/// Loads a preset, a TOML robot file or a URDF file (the chain from
/// `ends.base` to `ends.tip`), with the argument in the error. `--base`
/// and `--tip` with a DH robot are refused, naming the flag.
pub fn load_robot(name_or_path: &str, ends: &ChainEnds) -> Result<Robot> {
    if is_urdf(name_or_path) {
        return Robot::from_urdf_file(
            Path::new(name_or_path),
            ends.base.as_deref(),
            ends.tip.as_deref(),
        )
        .with_context(|| format!("cannot load robot `{name_or_path}`"));
    }
    for (flag, value) in [("--base", &ends.base), ("--tip", &ends.tip)] {
        if let Some(link) = value {
            bail!(
                "{flag} {link}: {flag} chooses a link of a URDF robot (a `.urdf` file); \
                 `{name_or_path}` is a DH robot, which has no links to choose"
            );
        }
    }
    Robot::load(name_or_path).with_context(|| format!("cannot load robot `{name_or_path}`"))
}

/// `--package-path NAME=DIR` values (repeatable), then ROS_PACKAGE_PATH:
/// where `package://` meshes are looked up.
pub fn package_paths(values: &[String]) -> Result<nik_scene::PackagePaths> {
    let mut pairs = Vec::new();
    for p in values {
        let Some((name, dir)) = p
            .split_once('=')
            .filter(|(n, d)| !n.is_empty() && !d.is_empty())
        else {
            bail!("--package-path {p:?}: expected NAME=DIR");
        };
        pairs.push((name.to_string(), std::path::PathBuf::from(dir)));
    }
    Ok(nik_scene::PackagePaths::new(pairs))
}

/// Where a URDF robot's chain starts and ends.
#[derive(Debug, Clone, Default, Args)]
pub struct ChainEnds {
    /// URDF only: the link the chain starts at (default: the root link).
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
    /// URDF only: the link the chain ends at (default: the one leaf link
    /// below the base; where the tree branches, e.g. at a gripper, the
    /// message lists the candidates).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
}

impl ChainEnds {
    /// The flags as they were given, for a command line that repeats them.
    pub fn to_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (flag, value) in [("--base", &self.base), ("--tip", &self.tip)] {
            if let Some(link) = value {
                out.extend([flag.to_string(), link.clone()]);
            }
        }
        out
    }
}

/// The robot a command works on: the positional ROBOT.
#[derive(Debug, Clone, Args)]
pub struct RobotArg {
    /// Preset name, TOML robot file or URDF file (`.urdf`).
    pub robot: String,
    #[command(flatten)]
    pub ends: ChainEnds,
}

impl RobotArg {
    pub fn load(&self) -> Result<Robot> {
        load_robot(&self.robot, &self.ends)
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
    /// Model file (.nikm): the solvers cold, net, net+refine and cascade
    /// need one (cold: a model trained with --cold-start).
    #[arg(long, value_name = "MODEL")]
    pub model: Option<String>,
    /// Use a model trained for an arm of other geometry (refused
    /// otherwise); answers and errors are for ROBOT.
    #[arg(long, requires = "model")]
    pub allow_other_robot: bool,
}

impl ModelArgs {
    /// The model, if one is given, bound to `robot` (loaded from `arg`).
    pub fn load(&self, robot: &Robot, arg: &RobotArg) -> Result<Option<Model>> {
        self.model
            .as_deref()
            .map(|m| {
                crate::solvers::load_model(
                    m,
                    Some((robot, Some(arg.robot.as_str()))),
                    self.allow_other_robot,
                )
            })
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

/// The command line with `--flag -0.2,0.7,0.9` written `--flag=-0.2,0.7,0.9`.
///
/// clap reads a token after a flag as a value when it starts with `-` only
/// if the whole token is a number; a comma-separated list of numbers that
/// starts negative (`--current -0.2,0.7,0.9`, what users type) would be
/// taken for short flags. Joining it to its flag makes it the flag's value
/// whatever the flag's settings. Tokens after `--` are left alone.
pub fn join_negative_lists(
    args: impl IntoIterator<Item = std::ffi::OsString>,
) -> Vec<std::ffi::OsString> {
    fn is_negative_list(s: &str) -> bool {
        s.starts_with('-')
            && s.contains(',')
            && s.split(',').all(|v| v.trim().parse::<f64>().is_ok())
    }
    fn is_bare_long_flag(s: &str) -> bool {
        s.len() > 2 && s.starts_with("--") && !s.contains('=')
    }
    let mut out: Vec<std::ffi::OsString> = Vec::new();
    let mut escaped = false;
    for arg in args {
        escaped |= arg == "--";
        let joined = match (arg.to_str(), out.last().and_then(|p| p.to_str())) {
            (Some(value), Some(flag))
                if !escaped && is_negative_list(value) && is_bare_long_flag(flag) =>
            {
                Some(format!("{flag}={value}"))
            }
            _ => None,
        };
        match joined {
            Some(j) => *out.last_mut().expect("a flag precedes") = j.into(),
            None => out.push(arg),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::join_negative_lists;

    fn joined(args: &[&str]) -> Vec<String> {
        join_negative_lists(args.iter().map(Into::into))
            .into_iter()
            .map(|a| a.into_string().unwrap())
            .collect()
    }

    #[test]
    fn a_negative_list_joins_its_flag_and_nothing_else_changes() {
        assert_eq!(
            joined(&["nik", "ik", "sim", "--current", "-0.2,0.7,0.9", "--json"]),
            ["nik", "ik", "sim", "--current=-0.2,0.7,0.9", "--json"]
        );
        // A single negative number, a list not after a flag, a short flag,
        // a flag that already has its value, and anything after `--`.
        for args in [
            &["nik", "ik", "--current", "-0.2", "0.7"][..],
            &["nik", "fk", "sim", "-0.2,0.7,0.9"],
            &["nik", "ik", "-q", "-0.2,0.7"],
            &["nik", "ik", "--target=1,2,3", "-0.2,0.7"],
            &["nik", "fk", "--", "--x", "-0.2,0.7"],
            &["nik", "ik", "--current", "-a,0.7"],
        ] {
            assert_eq!(joined(args), args, "{args:?}");
        }
    }
}
