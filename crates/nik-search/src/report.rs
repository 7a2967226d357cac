//! Aggregating a results table over repeats: one heat-map figure per path
//! and `summary.md` (the seed's Table 4.1 and its context).

use std::path::{Path, PathBuf};

use crate::error::{SearchError, io_err};
use crate::fsutil;
use crate::run::read_failures;
use crate::spec::read_spec;
use crate::table::{Table, merge};

mod summary;
use summary::{Summary, sig};

/// The seed's best configuration per path, its Table 4.1 as SPEC 3 quotes
/// it: (path, optimizer, activation, loss).
pub const SEED_TABLE_4_1: [(&str, &str, &str, &str); 3] = [
    ("ellipse", "nadam", "swish", "mae"),
    ("star", "adam", "swish", "log_cosh"),
    ("circle", "adam", "swish", "mse"),
];

/// Mean and spread over the repeats of one configuration on one path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathStats {
    pub ise_mean: f64,
    /// Sample standard deviation (n - 1); NaN with one repeat.
    pub ise_std: f64,
    pub rmse_mm_mean: f64,
    pub mean_mm_mean: f64,
    /// Mean over repeats of each run's largest error on the path.
    pub max_mm_mean: f64,
    pub success_1mm_mean: f64,
    /// Repeats whose ISE is NaN or infinite.
    pub diverged: usize,
}

/// One configuration aggregated over its repeats. Means include every
/// repeat: a diverged repeat (NaN or infinite ISE) makes the mean NaN or
/// infinite rather than being dropped, so an unstable configuration never
/// looks better than it is.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigStats {
    pub optimizer: String,
    pub activation: String,
    pub loss: String,
    /// Repeats in the table.
    pub repeats: usize,
    /// Per path, in the table's path order.
    pub paths: Vec<PathStats>,
    /// Mean over paths of the per-path mean ISE, m²: the overall ranking.
    pub ise_over_paths: f64,
    /// Mean over repeats of the epochs trained.
    pub epochs_mean: f64,
    /// Mean over repeats of `train_seconds`.
    pub seconds_mean: f64,
}

/// The best configuration for one path (lowest mean ISE over repeats).
#[derive(Debug, Clone, PartialEq)]
pub struct BestConfig {
    pub path: String,
    pub optimizer: String,
    pub activation: String,
    pub loss: String,
    pub repeats: usize,
    pub ise_mean: f64,
    pub ise_std: f64,
    /// Means over repeats of the mean and the largest error, mm.
    pub mean_mm: f64,
    pub max_mm: f64,
    pub epochs_mean: f64,
}

/// Where the seed's choice for a path ([`SEED_TABLE_4_1`]) stands in this grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedChoice {
    pub path: String,
    pub optimizer: String,
    pub activation: String,
    pub loss: String,
    /// 1-based place among the configurations with results, by this
    /// path's mean ISE (NaN last); None if the configuration has no result.
    pub rank: Option<usize>,
    /// Configurations ranked.
    pub of: usize,
    pub repeats: usize,
    pub stats: Option<PathStats>,
}

/// Epochs and wall time over every finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStats {
    pub runs: usize,
    pub epochs_mean: f64,
    pub epochs_min: usize,
    pub epochs_max: usize,
    pub seconds_mean: f64,
    pub seconds_median: f64,
    pub seconds_min: f64,
    pub seconds_max: f64,
    pub seconds_total: f64,
}

/// A configuration of the grid with fewer results than planned.
#[derive(Debug, Clone, PartialEq)]
pub struct Incomplete {
    pub optimizer: String,
    pub activation: String,
    pub loss: String,
    pub results: usize,
    pub planned: usize,
    /// Runs of it in the failures tables without a result.
    pub failed: usize,
}

/// What [`report`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    pub runs: usize,
    pub configs: Vec<ConfigStats>,
    pub best: Vec<BestConfig>,
    pub seed: Vec<SeedChoice>,
    pub run_stats: RunStats,
    pub incomplete: Vec<Incomplete>,
    /// Every heat-map figure written, as (path, files).
    pub heatmaps: Vec<(String, nik_plot::Written)>,
    pub summary_md: PathBuf,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn sample_std(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Ascending with NaN last.
fn cmp_nan_last(a: f64, b: f64) -> std::cmp::Ordering {
    a.is_nan().cmp(&b.is_nan()).then(a.total_cmp(&b))
}

/// Every `listed` value (a configuration without a result is still part
/// of the grid), in listed order, then the other `present` values sorted.
fn order_labels(listed: &[String], present: impl Iterator<Item = String>) -> Vec<String> {
    let mut present: Vec<String> = present.collect();
    present.sort();
    present.dedup();
    let mut out = listed.to_vec();
    out.extend(present.into_iter().filter(|p| !listed.contains(p)));
    out
}

/// Groups the rows by configuration and aggregates over repeats, in the
/// table's (sorted) configuration order, then sorts by
/// [`ConfigStats::ise_over_paths`] (stable; NaN last).
pub fn aggregate(table: &Table) -> Vec<ConfigStats> {
    let mut groups: Vec<((String, String, String), Vec<usize>)> = Vec::new();
    for (i, r) in table.rows.iter().enumerate() {
        let k = (r.optimizer.clone(), r.activation.clone(), r.loss.clone());
        match groups.iter_mut().find(|(g, _)| *g == k) {
            Some((_, v)) => v.push(i),
            None => groups.push((k, vec![i])),
        }
    }
    let mut out: Vec<ConfigStats> = groups
        .into_iter()
        .map(|((optimizer, activation, loss), idx)| {
            let rows = || idx.iter().map(|&i| &table.rows[i].outcome);
            let paths: Vec<PathStats> = (0..table.paths.len())
                .map(|p| {
                    let col = |f: fn(&crate::PathMetrics) -> f64| -> Vec<f64> {
                        rows().map(|o| f(&o.paths[p])).collect()
                    };
                    let ise = col(|m| m.ise);
                    PathStats {
                        ise_mean: mean(&ise),
                        ise_std: sample_std(&ise),
                        rmse_mm_mean: mean(&col(|m| m.rmse_mm)),
                        mean_mm_mean: mean(&col(|m| m.mean_mm)),
                        max_mm_mean: mean(&col(|m| m.max_mm)),
                        success_1mm_mean: mean(&col(|m| m.success_1mm)),
                        diverged: ise.iter().filter(|v| !v.is_finite()).count(),
                    }
                })
                .collect();
            let ise_over_paths = mean(&paths.iter().map(|p| p.ise_mean).collect::<Vec<_>>());
            ConfigStats {
                optimizer,
                activation,
                loss,
                repeats: idx.len(),
                paths,
                ise_over_paths,
                epochs_mean: mean(&rows().map(|o| o.epochs as f64).collect::<Vec<_>>()),
                seconds_mean: mean(&rows().map(|o| o.train_seconds).collect::<Vec<_>>()),
            }
        })
        .collect();
    out.sort_by(|a, b| cmp_nan_last(a.ise_over_paths, b.ise_over_paths));
    out
}

/// The lowest mean ISE per path (ties: the earlier configuration in
/// [`aggregate`] order). Paths where every mean is NaN get no entry.
pub fn best_per_path(table: &Table, configs: &[ConfigStats]) -> Vec<BestConfig> {
    table
        .paths
        .iter()
        .enumerate()
        .filter_map(|(p, name)| {
            let c = configs
                .iter()
                .filter(|c| !c.paths[p].ise_mean.is_nan())
                .min_by(|a, b| cmp_nan_last(a.paths[p].ise_mean, b.paths[p].ise_mean))?;
            Some(BestConfig {
                path: name.clone(),
                optimizer: c.optimizer.clone(),
                activation: c.activation.clone(),
                loss: c.loss.clone(),
                repeats: c.repeats,
                ise_mean: c.paths[p].ise_mean,
                ise_std: c.paths[p].ise_std,
                mean_mm: c.paths[p].mean_mm_mean,
                max_mm: c.paths[p].max_mm_mean,
                epochs_mean: c.epochs_mean,
            })
        })
        .collect()
}

/// The seed's choice for every path of the table that [`SEED_TABLE_4_1`]
/// names, in the table's path order, ranked among `configs`.
pub fn seed_choices(table: &Table, configs: &[ConfigStats]) -> Vec<SeedChoice> {
    let mut out = Vec::new();
    for (p, path) in table.paths.iter().enumerate() {
        let Some(&(_, o, a, l)) = SEED_TABLE_4_1.iter().find(|s| s.0 == path) else {
            continue;
        };
        let mut order: Vec<&ConfigStats> = configs.iter().collect();
        order.sort_by(|x, y| cmp_nan_last(x.paths[p].ise_mean, y.paths[p].ise_mean));
        let at = order
            .iter()
            .position(|c| c.optimizer == o && c.activation == a && c.loss == l);
        out.push(SeedChoice {
            path: path.clone(),
            optimizer: o.into(),
            activation: a.into(),
            loss: l.into(),
            rank: at.map(|i| i + 1),
            of: order.len(),
            repeats: at.map_or(0, |i| order[i].repeats),
            stats: at.map(|i| order[i].paths[p].clone()),
        });
    }
    out
}

/// Epochs and `train_seconds` over every row.
pub fn run_stats(table: &Table) -> RunStats {
    let epochs: Vec<usize> = table.rows.iter().map(|r| r.outcome.epochs).collect();
    let mut secs: Vec<f64> = table.rows.iter().map(|r| r.outcome.train_seconds).collect();
    secs.sort_by(|a, b| cmp_nan_last(*a, *b));
    let n = secs.len();
    let median = match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => secs[n / 2],
        _ => (secs[n / 2 - 1] + secs[n / 2]) / 2.0,
    };
    RunStats {
        runs: n,
        epochs_mean: mean(&epochs.iter().map(|&e| e as f64).collect::<Vec<_>>()),
        epochs_min: epochs.iter().copied().min().unwrap_or(0),
        epochs_max: epochs.iter().copied().max().unwrap_or(0),
        seconds_mean: mean(&secs),
        seconds_median: median,
        seconds_min: secs.first().copied().unwrap_or(f64::NAN),
        seconds_max: secs.last().copied().unwrap_or(f64::NAN),
        seconds_total: secs.iter().sum(),
    }
}

/// The grid's labels and plan, and what is known about each configuration.
struct Grid<'a> {
    optimizers: Vec<String>,
    activations: Vec<String>,
    losses: Vec<String>,
    /// Repeats planned per configuration.
    planned: usize,
    configs: &'a [ConfigStats],
    incomplete: Vec<Incomplete>,
}

impl Grid<'_> {
    fn find(&self, o: &str, a: &str, l: &str) -> Option<&ConfigStats> {
        self.configs
            .iter()
            .find(|c| c.optimizer == o && c.activation == a && c.loss == l)
    }

    /// Panel, row and column of a configuration in the path figure.
    fn cell_of(&self, o: &str, a: &str, l: &str) -> Option<(usize, usize, usize)> {
        let at = |v: &[String], x: &str| v.iter().position(|y| y == x);
        Some((
            at(&self.optimizers, o)?,
            at(&self.activations, a)?,
            at(&self.losses, l)?,
        ))
    }

    /// The cell of one configuration on path `p`.
    fn cell(&self, p: usize, o: &str, a: &str, l: &str) -> nik_plot::HeatCell {
        let Some(c) = self.find(o, a, l) else {
            let failed = self
                .incomplete
                .iter()
                .any(|i| i.optimizer == o && i.activation == a && i.loss == l && i.failed > 0);
            let what = if failed { "failed" } else { "missing" };
            return nik_plot::HeatCell::marked(vec![what.into(), format!("0/{}", self.planned)]);
        };
        let s = &c.paths[p];
        if !s.ise_mean.is_finite() {
            let lines = vec![
                "diverged".into(),
                format!("{} of {} runs", s.diverged, c.repeats),
            ];
            return nik_plot::HeatCell::marked(lines);
        }
        let mut lines = vec![
            format!("{:.1e}", s.ise_mean),
            format!("{} mm", sig(s.mean_mm_mean, 3)),
        ];
        let short = c.repeats < self.planned;
        if short {
            lines.push(format!("{}/{}", c.repeats, self.planned));
        }
        nik_plot::HeatCell {
            value: s.ise_mean,
            lines,
            hatched: short,
        }
    }
}

/// Draws `heatmap-{path}` (one panel per optimizer), or None when no cell
/// has a finite positive mean ISE.
fn path_figure(
    grid: &Grid<'_>,
    p: usize,
    path: &str,
    best: Option<&BestConfig>,
    seed: Option<&SeedChoice>,
    out_dir: &Path,
) -> Result<Option<nik_plot::Written>, SearchError> {
    let panels: Vec<nik_plot::HeatPanel> = grid
        .optimizers
        .iter()
        .map(|o| nik_plot::HeatPanel {
            title: format!("optimizer: {o}"),
            cells: (grid.activations.iter())
                .map(|a| grid.losses.iter().map(|l| grid.cell(p, o, a, l)).collect())
                .collect(),
        })
        .collect();
    let colourable = |c: &nik_plot::HeatCell| c.value.is_finite() && c.value > 0.0;
    if !panels
        .iter()
        .flat_map(|q| q.cells.iter().flatten())
        .any(colourable)
    {
        return Ok(None);
    }
    let mut outlines = Vec::new();
    let mut outline = |o: &str, a: &str, l: &str, colour, legend: String| {
        if let Some((panel, row, col)) = grid.cell_of(o, a, l) {
            outlines.push(nik_plot::Outline {
                panel,
                row,
                col,
                colour,
                legend,
            });
        }
    };
    if let Some(b) = best {
        outline(
            &b.optimizer,
            &b.activation,
            &b.loss,
            (230, 30, 30),
            "lowest mean ISE".into(),
        );
    }
    if let Some(s) = seed {
        outline(
            &s.optimizer,
            &s.activation,
            &s.loss,
            (255, 160, 0),
            "the seed's choice (its Table 4.1)".into(),
        );
    }
    let title = format!(
        "{path}: mean ISE and mean error over {} repeats",
        grid.planned
    );
    let mut fig = nik_plot::HeatPanels::new(&title, &grid.activations, &grid.losses, &panels);
    fig.row_title = "activation";
    fig.col_title = "loss";
    fig.colour_label = "mean ISE [m²]";
    fig.log_colour = true;
    fig.outlines = &outlines;
    fig.hatch_legend = "fewer results than planned (n/N), failed, diverged or missing";
    let written = nik_plot::heat_panels(&fig, out_dir, &format!("heatmap-{path}"))?;
    Ok(Some(written))
}

/// Merges every results table in `dir` and writes to `out_dir`:
/// * `heatmap-{path}.png/.svg` for every path: one panel per optimizer,
///   rows = activations, columns = losses, colour = mean ISE over repeats on
///   one log scale for all panels; each cell gives the mean ISE and mean
///   error (mm); incomplete, failed, diverged and missing configurations
///   are hatched; the best and the seed's choice are framed;
/// * `summary.md`: the settings, the best configuration per path (the
///   seed's Table 4.1, mean ± std ISE over repeats, mean and max error)
///   beside the seed's own choices and their rank here, epochs and wall
///   time per run, incomplete configurations, and every configuration
///   sorted by mean ISE over paths.
///
/// Label order and the planned repeats follow `dir/search.json` where there
/// is one. A path without a single finite cell is not drawn (noted in
/// `summary.md`).
pub fn report(dir: &Path, out_dir: &Path) -> Result<ReportSummary, SearchError> {
    let table = merge(&[dir])?;
    if table.rows.is_empty() {
        return Err(SearchError::Empty {
            file: dir.to_path_buf(),
            message: "no finished run to report on".into(),
        });
    }
    let spec = read_spec(dir)?;
    let labels = |f: fn(&crate::SearchSpec) -> &Vec<String>, g: fn(&crate::Row) -> &String| {
        let listed = spec.as_ref().map(f).cloned().unwrap_or_default();
        order_labels(&listed, table.rows.iter().map(|r| g(r).clone()))
    };
    let configs = aggregate(&table);
    let best = best_per_path(&table, &configs);
    let seed = seed_choices(&table, &configs);
    let failures = read_failures(dir)?;
    // Only once every input has been read: a refused input leaves no folder.
    std::fs::create_dir_all(out_dir).map_err(io_err(out_dir))?;
    let mut outstanding: Vec<&String> = failures
        .iter()
        .map(|(k, _)| k)
        .filter(|k| table.get(k).is_none())
        .collect();
    outstanding.sort();
    outstanding.dedup();

    let mut grid = Grid {
        optimizers: labels(|s| &s.optimizers, |r| &r.optimizer),
        activations: labels(|s| &s.activations, |r| &r.activation),
        losses: labels(|s| &s.losses, |r| &r.loss),
        planned: spec.as_ref().map_or_else(
            || configs.iter().map(|c| c.repeats).max().unwrap_or(0),
            |s| s.repeats,
        ),
        configs: &configs,
        incomplete: Vec::new(),
    };
    for o in &grid.optimizers {
        for a in &grid.activations {
            for l in &grid.losses {
                let results = grid.find(o, a, l).map_or(0, |c| c.repeats);
                if results < grid.planned {
                    let prefix = format!("{o}/{a}/{l}/");
                    grid.incomplete.push(Incomplete {
                        optimizer: o.clone(),
                        activation: a.clone(),
                        loss: l.clone(),
                        results,
                        planned: grid.planned,
                        failed: outstanding
                            .iter()
                            .filter(|k| k.starts_with(&prefix))
                            .count(),
                    });
                }
            }
        }
    }

    let mut heatmaps = Vec::new();
    let mut skipped = Vec::new();
    for (p, path) in table.paths.iter().enumerate() {
        let b = best.iter().find(|b| b.path == *path);
        let s = seed.iter().find(|s| s.path == *path);
        match path_figure(&grid, p, path, b, s, out_dir)? {
            Some(w) => heatmaps.push((path.clone(), w)),
            None => {
                tracing::warn!(%path, "no finite positive mean ISE: heat map skipped");
                skipped.push(path.clone());
            }
        }
    }

    let stats = run_stats(&table);
    let md = Summary {
        table: &table,
        spec: spec.as_ref(),
        grid: &grid,
        best: &best,
        seed: &seed,
        stats: &stats,
        outstanding: &outstanding,
        heatmaps: &heatmaps,
        skipped: &skipped,
    }
    .markdown();
    let summary_md = out_dir.join("summary.md");
    fsutil::write_atomic(&summary_md, md.as_bytes())?;
    let incomplete = std::mem::take(&mut grid.incomplete);
    Ok(ReportSummary {
        runs: table.rows.len(),
        configs,
        best,
        seed,
        run_stats: stats,
        incomplete,
        heatmaps,
        summary_md,
    })
}
