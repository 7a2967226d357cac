//! Checking a file's header against the SPEC 2 column layout.

use std::path::Path;

use crate::{DataError, column_names, pose_column_names};

/// Number of joints a header describes and whether its targets are poses
/// (`qx` after `z`), or an error naming the first unexpected or missing
/// column.
pub(crate) fn dof_from_columns(path: &Path, names: &[String]) -> Result<(usize, bool), DataError> {
    let pose = names.get(3).is_some_and(|n| n == "qx");
    // Guess the arm from the `q<i>_in` columns so that one stray or missing
    // column is reported as such rather than as a different arm.
    let ins = names
        .iter()
        .filter(|n| {
            n.strip_prefix('q')
                .and_then(|s| s.strip_suffix("_in"))
                .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
        })
        .count();
    let dof = if ins > 0 {
        ins
    } else {
        (names.len().saturating_sub(if pose { 7 } else { 3 }) / 2).max(1)
    };
    let expected = if pose {
        pose_column_names(dof)
    } else {
        column_names(dof)
    };
    let Some(i) = (0..names.len().max(expected.len())).find(|&i| names.get(i) != expected.get(i))
    else {
        return Ok((dof, pose));
    };
    let problem = match (names.get(i), expected.get(i)) {
        (None, Some(want)) => format!(
            "missing column `{want}` (the file has {} columns)",
            names.len()
        ),
        (Some(got), None) => format!(
            "unexpected column `{got}` (column {}) after the last joint",
            i + 1
        ),
        (Some(got), Some(want)) => {
            format!("column {} is `{got}`, expected `{want}`", i + 1)
        }
        (None, None) => unreachable!("i < max(len)"),
    };
    // Without a single `q<i>_in` column the file says nothing about the
    // arm: describe the layout instead of guessing a joint count.
    let layout = if ins > 0 {
        format!(
            "its {ins} q<i>_in columns describe a {ins}-joint arm, whose dataset has the columns {}",
            expected.join(",")
        )
    } else {
        "a dataset for an n-joint arm has 3 + 2n columns: x,y,z, then q1_in..qn_in, \
         then q1..qn (for 3 joints: x,y,z,q1_in,q2_in,q3_in,q1,q2,q3); a pose dataset \
         has qx,qy,qz,qw after z"
            .to_string()
    };
    Err(DataError::Columns {
        path: path.to_path_buf(),
        message: format!("{problem}; {layout}"),
    })
}
