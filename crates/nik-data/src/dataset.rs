use std::fmt;

use crate::DataError;

/// Column names in SPEC 2 order for an arm of `dof` joints:
/// `x, y, z, q1_in … qn_in, q1 … qn`.
pub fn column_names(dof: usize) -> Vec<String> {
    let mut names = Vec::with_capacity(3 + 2 * dof);
    names.extend(["x", "y", "z"].map(String::from));
    names.extend((1..=dof).map(|i| format!("q{i}_in")));
    names.extend((1..=dof).map(|i| format!("q{i}")));
    names
}

/// Column names of a pose dataset (issue 14): `x, y, z, qx, qy, qz, qw`
/// (the tool orientation as a unit quaternion), then `q1_in … qn_in,
/// q1 … qn`.
pub fn pose_column_names(dof: usize) -> Vec<String> {
    let mut names = column_names(dof);
    names.splice(3..3, ["qx", "qy", "qz", "qw"].map(String::from));
    names
}

/// Largest deviation from 1 of a stored quaternion's norm: what a unit
/// quaternion written with 17 significant digits keeps, with room.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// A training set: one row per sample, `t + 2 * dof` values a row in the
/// column order of [`column_names`] (`t = 3`, a position target) or
/// [`pose_column_names`] (`t = 7`, a pose target), stored row-major.
///
/// Every value is finite, every quaternion has unit norm and there is at
/// least one joint; the constructor checks them, so code holding a
/// `Dataset` need not.
#[derive(Clone, PartialEq)]
pub struct Dataset {
    dof: usize,
    pose: bool,
    values: Vec<f64>,
}

impl fmt::Debug for Dataset {
    // The values can be millions long: print the shape only.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Dataset")
            .field("dof", &self.dof)
            .field("pose", &self.pose)
            .field("rows", &self.rows())
            .finish_non_exhaustive()
    }
}

/// The first non-finite value of a row-major table: `(row, column, value)`.
pub(crate) fn first_non_finite(values: &[f64], width: usize) -> Option<(usize, usize, f64)> {
    let i = values.iter().position(|v| !v.is_finite())?;
    Some((i / width, i % width, values[i]))
}

impl Dataset {
    /// Wraps row-major `values` (`3 + 2 * dof` per row, SPEC column order).
    pub fn new(dof: usize, values: Vec<f64>) -> Result<Dataset, DataError> {
        Dataset::with_target(dof, false, values)
    }

    /// Wraps row-major `values` of a pose dataset (`7 + 2 * dof` per row,
    /// [`pose_column_names`] order).
    pub fn new_pose(dof: usize, values: Vec<f64>) -> Result<Dataset, DataError> {
        Dataset::with_target(dof, true, values)
    }

    /// [`Dataset::new`] (`pose` false) or [`Dataset::new_pose`].
    pub fn with_target(dof: usize, pose: bool, values: Vec<f64>) -> Result<Dataset, DataError> {
        if dof == 0 {
            return Err(DataError::Shape {
                message: "a dataset needs at least one joint (dof = 0)".into(),
            });
        }
        let width = if pose { 7 } else { 3 } + 2 * dof;
        let names = || {
            if pose {
                pose_column_names(dof)
            } else {
                column_names(dof)
            }
        };
        if !values.len().is_multiple_of(width) {
            return Err(DataError::Shape {
                message: format!(
                    "{} values is not a whole number of rows of {width} ({dof} joints{})",
                    values.len(),
                    if pose { ", pose targets" } else { "" }
                ),
            });
        }
        if let Some((row, col, value)) = first_non_finite(&values, width) {
            return Err(DataError::NonFiniteValue {
                row,
                column: names().swap_remove(col),
                value,
            });
        }
        if pose
            && let Some((row, r)) = values.chunks_exact(width).enumerate().find(|(_, r)| {
                let norm = r[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
                (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE
            })
        {
            return Err(DataError::Shape {
                message: format!(
                    "row {row}: the orientation (qx, qy, qz, qw) = ({}, {}, {}, {}) has norm {}, \
                     not 1 (a unit quaternion, x y z w)",
                    r[3],
                    r[4],
                    r[5],
                    r[6],
                    r[3..7].iter().map(|v| v * v).sum::<f64>().sqrt()
                ),
            });
        }
        Ok(Dataset { dof, pose, values })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Whether the rows target full poses (orientation columns after `z`).
    pub fn is_pose(&self) -> bool {
        self.pose
    }

    /// Values of a row's target: 3 (position) or 7 (position, quaternion).
    pub fn target_width(&self) -> usize {
        if self.pose { 7 } else { 3 }
    }

    /// The target orientation of row `i` as `[qx, qy, qz, qw]`; `None` in a
    /// position dataset.
    pub fn quaternion(&self, i: usize) -> Option<[f64; 4]> {
        self.pose.then(|| {
            let r = self.row(i);
            [r[3], r[4], r[5], r[6]]
        })
    }

    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.values.len() / self.width()
    }

    /// Values per row: `target_width() + 2 * dof`.
    pub fn width(&self) -> usize {
        self.target_width() + 2 * self.dof
    }

    /// Row `i`: `[x, y, z, (qx, qy, qz, qw,) q1_in … qn_in, q1 … qn]`.
    /// Panics if `i >= rows()`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.width();
        &self.values[i * w..(i + 1) * w]
    }

    /// All values, row-major.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Takes the values out, row-major.
    pub fn into_values(self) -> Vec<f64> {
        self.values
    }

    /// Column names in storage order, see [`column_names`].
    pub fn column_names(&self) -> Vec<String> {
        if self.pose {
            pose_column_names(self.dof)
        } else {
            column_names(self.dof)
        }
    }

    /// Iterates over the rows.
    pub fn iter_rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.values.chunks_exact(self.width())
    }

    /// The target positions `(x, y, z)` of every row, e.g. for a workspace plot.
    pub fn positions(&self) -> impl ExactSizeIterator<Item = [f64; 3]> + '_ {
        self.iter_rows().map(|r| [r[0], r[1], r[2]])
    }

    /// The input joints `q_in` of row `i`.
    pub fn inputs(&self, i: usize) -> &[f64] {
        let t = self.target_width();
        &self.row(i)[t..t + self.dof]
    }

    /// The target joints `q` of row `i`.
    pub fn targets(&self, i: usize) -> &[f64] {
        &self.row(i)[self.target_width() + self.dof..]
    }
}
