//! Where a block's input rows come from: a contiguous block or rows
//! gathered from a table by index (with prefetching).

/// Where a block's input rows come from.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Input<'a> {
    /// `rows × inputs`, contiguous.
    Rows(&'a [f32]),
    /// The rows `index` of the row-major table `data`; the same rows of
    /// `also` (a table `also_width` wide, the targets, say) are prefetched
    /// into the cache on the way.
    Gather {
        data: &'a [f32],
        index: &'a [usize],
        also: &'a [f32],
        also_width: usize,
    },
}

/// Rows ahead that a gather prefetches (a row of a shuffled table is
/// usually a cache miss).
const PREFETCH_AHEAD: usize = 12;

/// Hints the cache to load the line holding `p` (never faults).
#[inline(always)]
fn prefetch(p: *const f32) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is only a hint; it dereferences nothing.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Prefetches the first and last line of row `i` of a `width`-wide table.
#[inline(always)]
fn prefetch_row(table: &[f32], width: usize, i: usize) {
    if width > 0 && (i + 1) * width <= table.len() {
        prefetch(table[i * width..].as_ptr());
        prefetch(table[(i + 1) * width - 1..].as_ptr());
    }
}

impl Input<'_> {
    pub(crate) fn rows(&self, width: usize) -> usize {
        match self {
            Input::Rows(x) => x.len() / width,
            Input::Gather { index, .. } => index.len(),
        }
    }

    /// Copies the rows into `dst` (`rows × width`).
    pub(crate) fn copy_into(&self, width: usize, dst: &mut [f32]) {
        match *self {
            Input::Rows(x) => dst.copy_from_slice(x),
            Input::Gather {
                data,
                index,
                also,
                also_width,
            } => {
                for &i in &index[..index.len().min(PREFETCH_AHEAD)] {
                    prefetch_row(data, width, i);
                    prefetch_row(also, also_width, i);
                }
                for (r, (d, &i)) in dst.chunks_exact_mut(width).zip(index).enumerate() {
                    if let Some(&ahead) = index.get(r + PREFETCH_AHEAD) {
                        prefetch_row(data, width, ahead);
                        prefetch_row(also, also_width, ahead);
                    }
                    d.copy_from_slice(&data[i * width..(i + 1) * width]);
                }
            }
        }
    }

    /// Rows `range` of these rows.
    pub(crate) fn part(&self, width: usize, range: std::ops::Range<usize>) -> Self {
        match *self {
            Input::Rows(x) => Input::Rows(&x[range.start * width..range.end * width]),
            Input::Gather {
                data,
                index,
                also,
                also_width,
            } => Input::Gather {
                data,
                index: &index[range],
                also,
                also_width,
            },
        }
    }
}
