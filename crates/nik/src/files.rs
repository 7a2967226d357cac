//! The outputs of one command: a nik-fs output set that knows the
//! command's input files, so that a failure never leaves half the outputs
//! and no output ever overwrites an input.

use std::path::Path;

use anyhow::Result;
use nik_fs::OutputSet;

/// An empty output set with `inputs` registered (paths that do not exist,
/// like preset names, are ignored).
pub fn outputs<P: AsRef<Path>>(inputs: impl IntoIterator<Item = P>) -> Result<OutputSet> {
    let mut set = OutputSet::new();
    for p in inputs {
        set.input(p.as_ref())?;
    }
    Ok(set)
}

/// The file behind a ROBOT argument, if it is one (a preset name is not).
pub fn robot_file(arg: &str) -> Option<&Path> {
    nik_kinematics::preset(arg)
        .is_none()
        .then_some(Path::new(arg))
}
