//! `summary.md`: the text half of the report.

use std::fmt::Write as _;
use std::path::Path;

use super::{BestConfig, Grid, RunStats, SeedChoice};
use crate::table::Table;

/// `v` with `n` significant digits: positional for magnitudes in
/// [1e-3, 1e5), scientific otherwise; "–" for NaN.
pub(super) fn sig(v: f64, n: usize) -> String {
    if v.is_nan() {
        return "–".into();
    }
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.*e}", n.max(1) - 1);
    }
    let d = (n as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.d$}")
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

/// The scalar entries of `extra` (and short lists of scalars) as key/value
/// pairs, and the keys of what is too large to show.
fn extra_entries(extra: &serde_json::Value) -> (Vec<(String, String)>, Vec<String>) {
    use serde_json::Value;
    let scalar = |v: &Value| match v {
        Value::String(s) => Some(s.clone()),
        Value::Null | Value::Bool(_) | Value::Number(_) => Some(v.to_string()),
        _ => None,
    };
    let text = |v: &Value| match v {
        Value::Array(a) if a.len() <= 8 => a
            .iter()
            .map(scalar)
            .collect::<Option<Vec<_>>>()
            .map(|s| format!("[{}]", s.join(", "))),
        _ => scalar(v),
    };
    let (mut shown, mut hidden) = (Vec::new(), Vec::new());
    match extra {
        Value::Null => {}
        Value::Object(m) => {
            for (k, v) in m {
                match (text(v), v) {
                    (Some(t), _) => shown.push((k.clone(), t)),
                    // A group of plain settings (e.g. `training`) is shown
                    // one level down; anything deeper is only named.
                    (None, Value::Object(inner)) if inner.values().all(|x| text(x).is_some()) => {
                        for (k2, v2) in inner {
                            shown.extend(text(v2).map(|t| (format!("{k}.{k2}"), t)));
                        }
                    }
                    (None, _) => hidden.push(k.clone()),
                }
            }
        }
        v => shown.extend(scalar(v).map(|t| ("extra".to_string(), t))),
    }
    (shown, hidden)
}

pub(super) struct Summary<'a> {
    pub(super) table: &'a Table,
    pub(super) spec: Option<&'a crate::SearchSpec>,
    pub(super) grid: &'a Grid<'a>,
    pub(super) best: &'a [BestConfig],
    pub(super) seed: &'a [SeedChoice],
    pub(super) stats: &'a RunStats,
    pub(super) outstanding: &'a [&'a String],
    pub(super) heatmaps: &'a [(String, nik_plot::Written)],
    pub(super) skipped: &'a [String],
}

impl Summary<'_> {
    pub(super) fn markdown(&self) -> String {
        let mut s = String::new();
        self.head(&mut s);
        self.best_tables(&mut s);
        self.training(&mut s);
        self.ranking(&mut s);
        s
    }

    fn head(&self, s: &mut String) {
        let (table, configs) = (self.table, self.grid.configs);
        let robot = self.spec.map_or("?", |s| s.robot.as_str());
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
        if let Some(spec) = self.spec {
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
        let out = self.outstanding;
        if !out.is_empty() {
            let list: Vec<&str> = out.iter().take(20).map(|k| k.as_str()).collect();
            let more = if out.len() > 20 { ", …" } else { "" };
            let _ = writeln!(
                s,
                "{} failed run{} without a result yet: {}{more}.",
                out.len(),
                if out.len() == 1 { "" } else { "s" },
                list.join(", ")
            );
        }
        if let Some(spec) = self.spec {
            let _ = writeln!(s, "\n## Settings\n");
            let _ = writeln!(s, "- robot: `{}`", spec.robot);
            let _ = writeln!(
                s,
                "- grid: {} optimizers × {} activations × {} losses, {} repeats, base seed {}",
                spec.optimizers.len(),
                spec.activations.len(),
                spec.losses.len(),
                spec.repeats,
                spec.base_seed
            );
            let epochs = spec
                .epochs
                .map_or("the trainer's default".into(), |e| e.to_string());
            let _ = writeln!(s, "- epochs at most: {epochs}");
            let (shown, hidden) = extra_entries(&spec.extra);
            for (k, v) in shown {
                let _ = writeln!(s, "- {k}: {v}");
            }
            if !hidden.is_empty() {
                let _ = writeln!(s, "- not shown (nested): {}", hidden.join(", "));
            }
        }
        let _ = writeln!(
            s,
            "\nISE is the mean squared position error along the path (m²), averaged over repeats; ± is the sample standard deviation over repeats; errors in mm are means over repeats of each run's mean and largest error.\n"
        );
    }

    fn best_tables(&self, s: &mut String) {
        let _ = writeln!(s, "## Best configuration per path (Table 4.1)\n");
        let _ = writeln!(
            s,
            "| path | optimizer | activation | loss | ISE mean ± std (m²) | mean error (mm) | max error (mm) | epochs (mean) | repeats | the seed's choice |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for b in self.best {
            let seed = match self.seed.iter().find(|c| c.path == b.path) {
                Some(c) => format!("{}/{}/{}", c.optimizer, c.activation, c.loss),
                None => "–".into(),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} ± {} | {} | {} | {} | {} | {seed} |",
                b.path,
                b.optimizer,
                b.activation,
                b.loss,
                sci(b.ise_mean),
                sci(b.ise_std),
                sig(b.mean_mm, 3),
                sig(b.max_mm, 3),
                sig(b.epochs_mean, 3),
                b.repeats
            );
        }
        if self.seed.is_empty() {
            return;
        }
        let _ = writeln!(s, "\n## The seed's Table 4.1 in this grid\n");
        let _ = writeln!(
            s,
            "The seed's best configurations (SPEC 3), ranked among this search's configurations by mean ISE on that path.\n"
        );
        let _ = writeln!(
            s,
            "| path | optimizer | activation | loss | rank here | ISE mean ± std (m²) | mean error (mm) | max error (mm) | repeats | ISE / best ISE |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for c in self.seed {
            let rank = c
                .rank
                .map_or("no result".into(), |r| format!("{r} of {}", c.of));
            let best = self.best.iter().find(|b| b.path == c.path);
            let (ise, std, mm, max) = c
                .stats
                .as_ref()
                .map_or((f64::NAN, f64::NAN, f64::NAN, f64::NAN), |p| {
                    (p.ise_mean, p.ise_std, p.mean_mm_mean, p.max_mm_mean)
                });
            let ratio = best.map_or(f64::NAN, |b| ise / b.ise_mean);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {rank} | {} ± {} | {} | {} | {} | {} |",
                c.path,
                c.optimizer,
                c.activation,
                c.loss,
                sci(ise),
                sci(std),
                sig(mm, 3),
                sig(max, 3),
                c.repeats,
                sig(ratio, 3)
            );
        }
    }

    fn training(&self, s: &mut String) {
        let st = self.stats;
        let limit = self
            .spec
            .and_then(|s| s.epochs)
            .map_or(String::new(), |e| format!(" (at most {e})"));
        let _ = writeln!(s, "\n## Epochs and wall time\n");
        let _ = writeln!(
            s,
            "- epochs run{limit}: mean {}, min–max {}–{}, over {} runs",
            sig(st.epochs_mean, 3),
            st.epochs_min,
            st.epochs_max,
            st.runs
        );
        let _ = writeln!(
            s,
            "- wall time per run (train_seconds): mean {} s, median {} s, min–max {}–{} s; total {} s ({} h)",
            sig(st.seconds_mean, 3),
            sig(st.seconds_median, 3),
            sig(st.seconds_min, 3),
            sig(st.seconds_max, 3),
            sig(st.seconds_total, 4),
            sig(st.seconds_total / 3600.0, 3)
        );
        let inc = &self.grid.incomplete;
        if !inc.is_empty() {
            let _ = writeln!(s, "\n## Incomplete configurations\n");
            let _ = writeln!(
                s,
                "Hatched in the heat maps: fewer results than the {} planned repeats.\n",
                self.grid.planned
            );
            let _ = writeln!(
                s,
                "| optimizer | activation | loss | results | failed without a result | state |"
            );
            let _ = writeln!(s, "|---|---|---|---|---|---|");
            for i in inc {
                let state = match (i.results, i.failed) {
                    (0, 0) => "missing",
                    (0, _) => "failed",
                    _ => "partial",
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {}/{} | {} | {state} |",
                    i.optimizer, i.activation, i.loss, i.results, i.planned, i.failed
                );
            }
        }
        let _ = writeln!(s, "\n## Heat maps\n");
        for (path, w) in self.heatmaps {
            let name = |p: &Path| {
                p.file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into())
            };
            let _ = writeln!(s, "- {path}: `{}`, `{}`", name(&w.png), name(&w.svg));
        }
        if !self.skipped.is_empty() {
            let _ = writeln!(
                s,
                "- not drawn (no finite mean ISE): {}",
                self.skipped.join(", ")
            );
        }
    }

    fn ranking(&self, s: &mut String) {
        let planned = self.grid.planned;
        let _ = writeln!(s, "\n## Every configuration, by mean ISE over paths\n");
        let mut head = String::from(
            "| rank | optimizer | activation | loss | repeats | epochs (mean) | s/run (mean) | mean ISE over paths (m²) |",
        );
        let mut rule = String::from("|---|---|---|---|---|---|---|---|");
        for p in &self.table.paths {
            let _ = write!(head, " {p} ISE (m²) | {p} mean (mm) |");
            rule.push_str("---|---|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for (i, c) in self.grid.configs.iter().enumerate() {
            let repeats = if c.repeats < planned {
                format!("{}/{planned}", c.repeats)
            } else {
                c.repeats.to_string()
            };
            let _ = write!(
                s,
                "| {} | {} | {} | {} | {repeats} | {} | {} | {} |",
                i + 1,
                c.optimizer,
                c.activation,
                c.loss,
                sig(c.epochs_mean, 3),
                sig(c.seconds_mean, 3),
                sci(c.ise_over_paths)
            );
            for p in &c.paths {
                let _ = write!(
                    s,
                    " {} ± {} | {} |",
                    sci(p.ise_mean),
                    sci(p.ise_std),
                    sig(p.mean_mm_mean, 3)
                );
            }
            s.push('\n');
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(1.4234, 3), "1.42");
        assert_eq!(sig(15.34, 3), "15.3");
        assert_eq!(sig(0.04234, 3), "0.0423");
        assert_eq!(sig(2.1e-6, 2), "2.1e-6");
        assert_eq!(sig(123456.0, 3), "1.23e5");
        assert_eq!(sig(f64::NAN, 3), "–");
        assert_eq!(sig(0.0, 3), "0");
    }

    #[test]
    fn extra_shows_scalars_and_names_nested_values() {
        let v = serde_json::json!({"protocol": "seed", "lr": 0.001, "schedule": null,
            "sizes": [1, 2], "robot_definition": {"joints": [{"a": 1}]},
            "training": {"batch": 450, "hidden": [128, 64]}});
        let (shown, hidden) = extra_entries(&v);
        assert_eq!(
            shown,
            [
                ("lr".to_string(), "0.001".to_string()),
                ("protocol".into(), "seed".into()),
                ("schedule".into(), "null".into()),
                ("sizes".into(), "[1, 2]".into()),
                ("training.batch".into(), "450".into()),
                ("training.hidden".into(), "[128, 64]".into())
            ]
        );
        assert_eq!(hidden, ["robot_definition"]);
    }
}
