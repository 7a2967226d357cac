//! Aggregating a results table over repeats: heat maps and `summary.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{SearchError, io_err};
use crate::fsutil;
use crate::run::read_failures;
use crate::spec::read_spec;
use crate::table::{Table, merge};

/// Mean and spread over the repeats of one configuration on one path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathStats {
    pub ise_mean: f64,
    /// Sample standard deviation (n - 1); NaN with one repeat.
    pub ise_std: f64,
    pub rmse_mm_mean: f64,
    pub mean_mm_mean: f64,
    pub max_mm_mean: f64,
    pub success_1mm_mean: f64,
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
    pub mean_mm: f64,
}

/// What [`report`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    pub runs: usize,
    pub configs: Vec<ConfigStats>,
    pub best: Vec<BestConfig>,
    /// Every heat map written, as (path, optimizer, files).
    pub heatmaps: Vec<(String, String, nik_plot::Written)>,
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

/// `listed` values that occur in `present`, in listed order, then the other
/// present values sorted.
fn order_labels(listed: &[String], present: impl Iterator<Item = String>) -> Vec<String> {
    let mut present: Vec<String> = present.collect();
    present.sort();
    present.dedup();
    let mut out: Vec<String> = listed
        .iter()
        .filter(|l| present.contains(l))
        .cloned()
        .collect();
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
            let paths: Vec<PathStats> = (0..table.paths.len())
                .map(|p| {
                    let col = |f: fn(&crate::PathMetrics) -> f64| -> Vec<f64> {
                        idx.iter()
                            .map(|&i| f(&table.rows[i].outcome.paths[p]))
                            .collect()
                    };
                    let ise = col(|m| m.ise);
                    PathStats {
                        ise_mean: mean(&ise),
                        ise_std: sample_std(&ise),
                        rmse_mm_mean: mean(&col(|m| m.rmse_mm)),
                        mean_mm_mean: mean(&col(|m| m.mean_mm)),
                        max_mm_mean: mean(&col(|m| m.max_mm)),
                        success_1mm_mean: mean(&col(|m| m.success_1mm)),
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
            })
        })
        .collect()
}

fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else if v.is_nan() {
        "–".into()
    } else {
        format!("{v}")
    }
}

fn fixed(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else if v.is_nan() {
        "–".into()
    } else {
        format!("{v}")
    }
}

/// Merges every results table in `dir` and writes to `out_dir`:
/// * `heatmap-{path}-{optimizer}.png/.svg` for every path and optimizer:
///   rows = activations, columns = losses, colour = mean ISE over repeats
///   on a log scale (ISE spans decades), each cell annotated;
/// * `summary.md`: the run count, the best configuration per path (the
///   seed's Table 4.1, with mean ± std ISE over repeats and mean error in
///   mm) and every configuration sorted by mean ISE over paths.
///
/// Label order follows `dir/search.json` where there is one. A heat map
/// without a single finite cell (every run of that optimizer diverged) is
/// skipped with a note in `summary.md`.
pub fn report(dir: &Path, out_dir: &Path) -> Result<ReportSummary, SearchError> {
    let table = merge(&[dir])?;
    if table.rows.is_empty() {
        return Err(SearchError::Empty {
            file: dir.to_path_buf(),
            message: "no finished run to report on".into(),
        });
    }
    std::fs::create_dir_all(out_dir).map_err(io_err(out_dir))?;
    let spec = read_spec(dir)?;
    let listed = |f: fn(&crate::SearchSpec) -> &Vec<String>| {
        spec.as_ref().map(f).cloned().unwrap_or_default()
    };
    let optimizers = order_labels(
        &listed(|s| &s.optimizers),
        table.rows.iter().map(|r| r.optimizer.clone()),
    );
    let activations = order_labels(
        &listed(|s| &s.activations),
        table.rows.iter().map(|r| r.activation.clone()),
    );
    let losses = order_labels(
        &listed(|s| &s.losses),
        table.rows.iter().map(|r| r.loss.clone()),
    );

    let configs = aggregate(&table);
    let best = best_per_path(&table, &configs);
    let find = |o: &str, a: &str, l: &str| {
        configs
            .iter()
            .find(|c| c.optimizer == o && c.activation == a && c.loss == l)
    };

    let mut heatmaps = Vec::new();
    let mut skipped = Vec::new();
    for (p, path) in table.paths.iter().enumerate() {
        for opt in &optimizers {
            let values: Vec<Vec<f64>> = activations
                .iter()
                .map(|a| {
                    losses
                        .iter()
                        .map(|l| find(opt, a, l).map_or(f64::NAN, |c| c.paths[p].ise_mean))
                        .collect()
                })
                .collect();
            let stem = format!("heatmap-{path}-{opt}");
            if !values.iter().flatten().any(|v| v.is_finite() && *v > 0.0) {
                tracing::warn!(%stem, "no finite positive mean ISE: heat map skipped");
                skipped.push(stem);
                continue;
            }
            let title = format!("{path}: mean ISE over repeats, optimizer {opt}");
            let mut map = nik_plot::Heatmap::new(&title, &activations, &losses, &values);
            map.row_title = "activation";
            map.col_title = "loss";
            map.colour_label = "ISE [m^2]";
            map.log_colour = true;
            map.format = nik_plot::CellFormat::Sci(2);
            let written = nik_plot::heatmap_with(&map, out_dir, &stem)?;
            heatmaps.push((path.clone(), opt.clone(), written));
        }
    }

    let failures = read_failures(dir)?;
    let mut outstanding: Vec<&String> = failures
        .iter()
        .map(|(k, _)| k)
        .filter(|k| table.get(k).is_none())
        .collect();
    outstanding.sort();
    outstanding.dedup();

    let md = summary_markdown(
        &table,
        spec.as_ref(),
        &configs,
        &best,
        &outstanding,
        &skipped,
    );
    let summary_md = out_dir.join("summary.md");
    fsutil::write_atomic(&summary_md, md.as_bytes())?;
    Ok(ReportSummary {
        runs: table.rows.len(),
        configs,
        best,
        heatmaps,
        summary_md,
    })
}

fn summary_markdown(
    table: &Table,
    spec: Option<&crate::SearchSpec>,
    configs: &[ConfigStats],
    best: &[BestConfig],
    outstanding: &[&String],
    skipped: &[String],
) -> String {
    let mut s = String::new();
    let robot = spec.map_or("?", |s| s.robot.as_str());
    let _ = writeln!(s, "# Grid search on robot `{robot}`\n");
    let min_r = configs.iter().map(|c| c.repeats).min().unwrap_or(0);
    let max_r = configs.iter().map(|c| c.repeats).max().unwrap_or(0);
    let repeats = if min_r == max_r {
        format!("{max_r}")
    } else {
        format!("{min_r} to {max_r}")
    };
    let _ = writeln!(
        s,
        "{} runs: {} configurations × {repeats} repeats.",
        table.rows.len(),
        configs.len()
    );
    if let Some(spec) = spec {
        let planned = spec.configs() * spec.repeats;
        if planned != table.rows.len() {
            let _ = writeln!(
                s,
                "The search planned {planned} runs ({} × {}).",
                spec.configs(),
                spec.repeats
            );
        }
    }
    if !outstanding.is_empty() {
        let list: Vec<&str> = outstanding.iter().take(20).map(|k| k.as_str()).collect();
        let more = if outstanding.len() > 20 { ", …" } else { "" };
        let _ = writeln!(
            s,
            "{} failed run{} without a result yet: {}{more}.",
            outstanding.len(),
            if outstanding.len() == 1 { "" } else { "s" },
            list.join(", ")
        );
    }
    if !skipped.is_empty() {
        let _ = writeln!(
            s,
            "Heat maps without a finite cell, not drawn: {}.",
            skipped.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\nISE is the mean squared position error along the path (m²), averaged over repeats; ± is the sample standard deviation over repeats.\n"
    );

    let _ = writeln!(s, "## Best configuration per path\n");
    let _ = writeln!(
        s,
        "| path | optimizer | activation | loss | ISE mean ± std (m²) | mean error (mm) | repeats |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for b in best {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} ± {} | {} | {} |",
            b.path,
            b.optimizer,
            b.activation,
            b.loss,
            sci(b.ise_mean),
            sci(b.ise_std),
            fixed(b.mean_mm, 3),
            b.repeats
        );
    }

    let _ = writeln!(s, "\n## Every configuration, by mean ISE over paths\n");
    let mut head = String::from(
        "| rank | optimizer | activation | loss | repeats | mean ISE over paths (m²) |",
    );
    let mut rule = String::from("|---|---|---|---|---|---|");
    for p in &table.paths {
        let _ = write!(head, " {p} ISE (m²) | {p} mean (mm) |");
        rule.push_str("---|---|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    for (i, c) in configs.iter().enumerate() {
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            i + 1,
            c.optimizer,
            c.activation,
            c.loss,
            c.repeats,
            sci(c.ise_over_paths)
        );
        for p in &c.paths {
            let _ = write!(
                s,
                " {} ± {} | {} |",
                sci(p.ise_mean),
                sci(p.ise_std),
                fixed(p.mean_mm_mean, 3)
            );
        }
        s.push('\n');
    }
    s
}
