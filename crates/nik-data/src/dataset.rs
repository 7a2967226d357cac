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

/// A training set: one row per sample, `3 + 2 * dof` values a row in the
/// column order of [`column_names`], stored row-major.
///
/// Every value is finite and there is at least one joint; the constructor
/// checks both, so code holding a `Dataset` need not.
#[derive(Clone, PartialEq)]
pub struct Dataset {
    dof: usize,
    values: Vec<f64>,
}

impl fmt::Debug for Dataset {
    // The values can be millions long: print the shape only.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Dataset")
            .field("dof", &self.dof)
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
        if dof == 0 {
            return Err(DataError::Shape {
                message: "a dataset needs at least one joint (dof = 0)".into(),
            });
        }
        let width = 3 + 2 * dof;
        if !values.len().is_multiple_of(width) {
            return Err(DataError::Shape {
                message: format!(
                    "{} values is not a whole number of rows of {width} ({dof} joints)",
                    values.len()
                ),
            });
        }
        if let Some((row, col, value)) = first_non_finite(&values, width) {
            return Err(DataError::NonFiniteValue {
                row,
                column: column_names(dof).swap_remove(col),
                value,
            });
        }
        Ok(Dataset { dof, values })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.values.len() / self.width()
    }

    /// Values per row: `3 + 2 * dof`.
    pub fn width(&self) -> usize {
        3 + 2 * self.dof
    }

    /// Row `i`: `[x, y, z, q1_in … qn_in, q1 … qn]`. Panics if `i >= rows()`.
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
        column_names(self.dof)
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
        &self.row(i)[3..3 + self.dof]
    }

    /// The target joints `q` of row `i`.
    pub fn targets(&self, i: usize) -> &[f64] {
        &self.row(i)[3 + self.dof..]
    }
}
