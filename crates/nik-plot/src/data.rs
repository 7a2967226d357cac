//! Pure data preparation shared by the figures: filtering non-finite values,
//! deterministic thinning, axis ranges and tick values. No drawing here, so
//! everything is testable against hand-computed answers.

use crate::Vec3;

/// Runs of consecutive finite points: a non-finite point ends a run, so a
/// path with a gap is drawn with a gap rather than a line across it.
pub(crate) fn finite_runs3(points: &[Vec3]) -> Vec<Vec<Vec3>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for p in points {
        if p.iter().all(|c| c.is_finite()) {
            run.push(*p);
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// As [`finite_runs3`] for 2-D points; `keep` decides which finite points are
/// usable (a log axis drops non-positive values).
pub(crate) fn finite_runs2(
    points: &[(f64, f64)],
    keep: impl Fn(f64, f64) -> bool,
) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() && keep(x, y) {
            run.push((x, y));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

fn gcd(mut a: usize, mut b: usize) -> usize {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// At most `max` distinct indices of `0..n`, sorted, spread over the whole
/// range without following any period of the data.
///
/// Plain "every k-th point" aliases with grid-ordered data sets (seed
/// Algorithm 1 writes the grid in nested-loop order, `samples` rows per grid
/// point): a stride equal to a loop length would keep one joint value only.
/// Instead take `j * s mod n` for `j < max`, with `s` close to `n / phi`
/// (Fibonacci hashing, maximally uniform) and coprime to `n` so the indices
/// are distinct. Deterministic: same `n` and `max`, same indices.
pub(crate) fn scatter_indices(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    let mut step = ((n as f64) * 0.618_033_988_749_894_8) as usize;
    step = step.max(1);
    while gcd(step, n) != 1 {
        step += 1;
    }
    let mut idx: Vec<usize> = (0..max)
        .map(|j| ((j as u128 * step as u128) % n as u128) as usize)
        .collect();
    idx.sort_unstable();
    idx
}

/// At most `max` (>= 2) indices of `0..n`, evenly spaced, first and last
/// included: thinning a path keeps its shape and its ends.
pub(crate) fn path_indices(n: usize, max: usize) -> Vec<usize> {
    let max = max.max(2);
    if n <= max {
        return (0..n).collect();
    }
    let mut idx: Vec<usize> = (0..max)
        .map(|j| (j as u128 * (n as u128 - 1) / (max as u128 - 1)) as usize)
        .collect();
    idx.dedup();
    idx
}

/// Closed interval `[lo, hi]` of finite values, or `None` when there are none.
pub(crate) fn bounds(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut it = values.into_iter().filter(|v| v.is_finite());
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))))
}

/// Axis-aligned bounds of 3-D points: `[(lo, hi); 3]`.
pub(crate) fn bounds3<'a>(
    points: impl IntoIterator<Item = &'a Vec3> + Clone,
) -> Option<[(f64, f64); 3]> {
    Some([
        bounds(points.clone().into_iter().map(|p| p[0]))?,
        bounds(points.clone().into_iter().map(|p| p[1]))?,
        bounds(points.into_iter().map(|p| p[2]))?,
    ])
}

/// Ranges for a plot of `w` x `h` pixels that contain `x` and `y` (padded by
/// `pad` of the larger span on each side) with the same metres per pixel on
/// both axes, centred on the data.
pub(crate) fn equal_aspect(
    x: (f64, f64),
    y: (f64, f64),
    w: u32,
    h: u32,
    pad: f64,
) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (mut sx, mut sy) = (x.1 - x.0, y.1 - y.0);
    let big = sx.max(sy);
    // A single point (or a degenerate cloud) still gets a readable window.
    let big = if big > 1e-9 { big } else { 0.1 };
    sx = sx.max(1e-9) + 2.0 * pad * big;
    sy = sy.max(1e-9) + 2.0 * pad * big;
    let mpp = (sx / w).max(sy / h);
    let (cx, cy) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
    let (hx, hy) = (mpp * w / 2.0, mpp * h / 2.0);
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

/// Cube bounds for a 3-D view: every axis gets the largest span (padded),
/// centred on its own data, so the default equal pixel lengths of plotters'
/// 3-D axes give an undistorted picture.
pub(crate) fn equal_cube(b: [(f64, f64); 3], pad: f64) -> [(f64, f64); 3] {
    let big = b.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max);
    let big = if big > 1e-9 { big } else { 0.1 };
    let half = big * (0.5 + pad);
    b.map(|(lo, hi)| {
        let c = (lo + hi) / 2.0;
        (c - half, c + half)
    })
}

/// Linear axis range: the data padded by `pad` of its span; a flat series
/// gets a window of its own magnitude (or one unit around zero).
pub(crate) fn padded_linear((lo, hi): (f64, f64), pad: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        (lo - pad * span, hi + pad * span)
    } else {
        let half = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        (lo - half, hi + half)
    }
}

/// Log axis range: out to whole powers of ten, so at least two labelled
/// decades are visible, kept inside the finite positive doubles.
pub(crate) fn decade_range((lo, hi): (f64, f64)) -> (f64, f64) {
    let mut a = 10f64.powf(lo.log10().floor());
    let mut b = 10f64.powf(hi.log10().ceil());
    if b <= a {
        a /= 10.0;
        b *= 10.0;
    }
    (a.max(f64::MIN_POSITIVE), b.min(f64::MAX))
}

/// A "nice" tick spacing: `mult * 10^exp` with `mult` 1, 2 or 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Step {
    mult: i64,
    exp: i32,
}

impl Step {
    /// The nice spacing giving about `target` intervals over `span` (> 0).
    pub(crate) fn for_span(span: f64, target: usize) -> Step {
        let raw = span / target.max(1) as f64;
        let exp = if raw.is_finite() && raw > 0.0 {
            raw.log10().floor() as i32
        } else {
            0
        };
        match [1i64, 2, 5]
            .into_iter()
            .find(|m| scaled(*m as f64, exp) >= raw)
        {
            Some(mult) => Step { mult, exp },
            None => Step {
                mult: 1,
                exp: exp + 1,
            },
        }
    }

    pub(crate) fn value(self) -> f64 {
        scaled(self.mult as f64, self.exp)
    }

    /// The finer spacing for light grid lines: 1 -> 0.2, 2 -> 0.5, 5 -> 1.
    pub(crate) fn minor(self) -> Step {
        match self.mult {
            1 => Step {
                mult: 2,
                exp: self.exp - 1,
            },
            2 => Step {
                mult: 5,
                exp: self.exp - 1,
            },
            _ => Step {
                mult: 1,
                exp: self.exp,
            },
        }
    }

    /// Every multiple of this step inside `[lo, hi]`, each computed from an
    /// exact integer so 0.6 is 0.6 and not 3 * 0.2 = 0.6000000000000001.
    pub(crate) fn ticks(self, lo: f64, hi: f64) -> Vec<f64> {
        let step = self.value();
        if !(lo.is_finite() && hi.is_finite() && hi >= lo) || (hi - lo) / step > 10_000.0 {
            return vec![];
        }
        let first = (lo / step - 1e-9).ceil() as i64;
        let last = (hi / step + 1e-9).floor() as i64;
        // `+ 0.0` turns -0.0 into 0.0.
        (first..=last)
            .map(|k| scaled((k * self.mult) as f64, self.exp) + 0.0)
            .collect()
    }
}

/// About `target` nice linear ticks inside `[lo, hi]`.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    // Also catches NaN ends.
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    Step::for_span(hi - lo, target).ticks(lo, hi)
}

/// `m * 10^e`, correctly rounded: parsing the decimal literal is exact
/// where `powi` accumulates error (`10f64.powi(-308)` is not `1e-308`), so
/// ticks print as the clean numbers they are.
fn scaled(m: f64, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

/// The decades `e0..=e1` whose powers of ten bound `[lo, hi]`, limited to
/// the exponents of finite doubles (so a range reaching 1e308 cannot turn
/// into billions of ticks).
fn decades(lo: f64, hi: f64) -> (i32, i32) {
    let e = |v: f64, f: fn(f64) -> f64| {
        let x = f(v.log10());
        if x.is_finite() {
            (x as i32).clamp(-307, 308)
        } else if x > 0.0 {
            308
        } else {
            -307
        }
    };
    (e(lo, f64::floor), e(hi, f64::ceil))
}

/// Log ticks inside `[lo, hi]` (both > 0): the powers of ten when at least
/// three fit (every k-th power over more than 12 decades), else the 1-2-5
/// multiples, else just the two ends.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (e0, e1) = decades(lo, hi);
    let inside = |v: &f64| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9);
    let every = ((e1 - e0) as usize).div_ceil(12).max(1);
    let powers: Vec<f64> = (e0..=e1)
        .step_by(every)
        .map(|e| scaled(1.0, e))
        .filter(inside)
        .collect();
    if powers.len() >= 3 {
        return powers;
    }
    let multiples: Vec<f64> = (e0..=e1)
        .flat_map(|e| [1.0, 2.0, 5.0].map(|m| scaled(m, e)))
        .filter(inside)
        .collect();
    if multiples.len() >= 2 {
        multiples
    } else {
        vec![lo, hi]
    }
}

/// Light grid lines of a log axis: 1..9 times every power of ten in range
/// (none over more than 12 decades, where they would merge into a smear).
pub(crate) fn log_minor(lo: f64, hi: f64) -> Vec<f64> {
    let (e0, e1) = decades(lo, hi);
    if e1 - e0 > 12 {
        return vec![];
    }
    (e0..=e1)
        .flat_map(|e| (1..10).map(move |m| scaled(f64::from(m), e)))
        .filter(|v| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9))
        .collect()
}

/// Label style for one axis: plain decimals when every tick is 0 or has a
/// magnitude in [1e-3, 1e4), scientific otherwise, so one axis never mixes
/// `0.001` with `1e-4`. Ticks are exact decimals (see [`Step::ticks`]), so
/// the shortest round-trip form is also the cleanest.
pub(crate) fn tick_labeller(ticks: &[f64]) -> fn(f64) -> String {
    let plain = ticks
        .iter()
        .all(|v| *v == 0.0 || (1e-3..1e4).contains(&v.abs()));
    if plain {
        |v| format!("{}", v + 0.0)
    } else {
        |v| format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_split_at_non_finite_points() {
        let p = [
            [0.0; 3],
            [f64::NAN, 0.0, 0.0],
            [1.0; 3],
            [2.0; 3],
            [0.0, f64::INFINITY, 0.0],
        ];
        let runs = finite_runs3(&p);
        assert_eq!(runs, vec![vec![[0.0; 3]], vec![[1.0; 3], [2.0; 3]]]);
        let q = [(0.0, 1.0), (1.0, -1.0), (2.0, 2.0), (f64::NAN, 1.0)];
        assert_eq!(
            finite_runs2(&q, |_, y| y > 0.0),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0)]]
        );
    }

    #[test]
    fn scatter_indices_are_distinct_sorted_and_do_not_alias_with_a_grid() {
        // A 30x30x30 grid, 5 rows per point, in nested-loop order; keeping 900
        // rows by plain stride (150) would keep the first q3 grid value only.
        let n = 30 * 30 * 30 * 5;
        let idx = scatter_indices(n, 900);
        assert_eq!(idx.len(), 900);
        assert!(idx.windows(2).all(|w| w[0] < w[1]));
        assert!(*idx.last().unwrap() < n);
        let q3_values: std::collections::HashSet<usize> =
            idx.iter().map(|i| (i / 5) % 30).collect();
        assert_eq!(q3_values.len(), 30, "every q3 grid value is represented");
        assert_eq!(scatter_indices(10, 20), (0..10).collect::<Vec<_>>());
        assert_eq!(idx, scatter_indices(n, 900), "deterministic");
    }

    #[test]
    fn path_indices_keep_both_ends_and_spacing() {
        assert_eq!(path_indices(11, 6), vec![0, 2, 4, 6, 8, 10]);
        assert_eq!(path_indices(3, 6), vec![0, 1, 2]);
        let idx = path_indices(100_000, 1000);
        assert_eq!((idx.len(), idx[0], *idx.last().unwrap()), (1000, 0, 99_999));
    }

    #[test]
    fn equal_aspect_gives_same_metres_per_pixel() {
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 1.0), (0.0, 0.2), 600, 400, 0.05);
        let mx = (x1 - x0) / 600.0;
        let my = (y1 - y0) / 400.0;
        assert!((mx - my).abs() < 1e-15, "{mx} vs {my}");
        assert!(x0 < 0.0 && x1 > 1.0 && y0 < 0.0 && y1 > 0.2);
        assert!(((x0 + x1) / 2.0 - 0.5).abs() < 1e-12 && ((y0 + y1) / 2.0 - 0.1).abs() < 1e-12);
        // Degenerate input still gives a finite, non-empty window.
        let ((a, b), (c, d)) = equal_aspect((2.0, 2.0), (3.0, 3.0), 100, 100, 0.05);
        assert!(b > a && d > c && a < 2.0 && b > 2.0);
    }

    #[test]
    fn equal_cube_has_equal_spans_containing_the_data() {
        let c = equal_cube([(0.0, 0.4), (-0.1, 0.1), (1.0, 1.0)], 0.05);
        for ((lo, hi), (dlo, dhi)) in c.iter().zip([(0.0, 0.4), (-0.1, 0.1), (1.0, 1.0)]) {
            assert!((hi - lo - 0.44).abs() < 1e-12);
            assert!(*lo <= dlo && *hi >= dhi);
        }
    }

    #[test]
    fn ranges_and_ticks() {
        assert_eq!(padded_linear((0.0, 10.0), 0.05), (-0.5, 10.5));
        assert_eq!(padded_linear((5.0, 5.0), 0.05), (4.5, 5.5));
        assert_eq!(padded_linear((0.0, 0.0), 0.05), (-1.0, 1.0));
        assert_eq!(decade_range((0.002, 0.004)), (0.001, 0.01));
        assert_eq!(decade_range((0.01, 0.01)), (0.001, 0.1));
        assert_eq!(nice_ticks(0.0, 1.0, 5), vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(nice_ticks(-0.13, 0.27, 4), vec![-0.1, 0.0, 0.1, 0.2]);
        assert_eq!(nice_ticks(-0.3, 0.3, 3), vec![-0.2, 0.0, 0.2]);
        assert!(
            nice_ticks(-0.3, 0.3, 3)[1].is_sign_positive(),
            "no -0 label"
        );
        let s = Step::for_span(0.9, 7);
        assert_eq!((s.value(), s.minor().value()), (0.2, 0.05));
        assert_eq!(Step::for_span(1.0, 10).minor().value(), 0.02);
        assert_eq!(Step::for_span(0.5, 1).value(), 0.5);
        assert_eq!(Step::for_span(0.6, 1).value(), 1.0);
        assert_eq!(log_ticks(1e-4, 0.5), vec![1e-4, 1e-3, 1e-2, 1e-1]);
        assert_eq!(log_ticks(1e-3, 1e-1), vec![1e-3, 1e-2, 1e-1]);
        assert_eq!(log_ticks(1e-3, 1e-2), vec![1e-3, 2e-3, 5e-3, 1e-2]);
        assert_eq!(log_ticks(0.003, 0.04), vec![0.005, 0.01, 0.02]);
        assert_eq!(log_ticks(0.0031, 0.0049), vec![0.0031, 0.0049]);
        assert_eq!(
            log_minor(0.05, 0.3),
            vec![0.05, 0.06, 0.07, 0.08, 0.09, 0.1, 0.2, 0.3]
        );
        let plain = tick_labeller(&[-0.2, 0.0, 0.25, 1000.0]);
        assert_eq!(
            [
                plain(-0.2),
                plain(0.0),
                plain(-0.0),
                plain(0.25),
                plain(1000.0)
            ],
            ["-0.2", "0", "0", "0.25", "1000"]
        );
        let sci = tick_labeller(&[1e-4, 1e-3, 1e-2]);
        assert_eq!(
            [sci(1e-4), sci(2.5e-4), sci(0.01)],
            ["1e-4", "2.5e-4", "1e-2"]
        );
    }
}
