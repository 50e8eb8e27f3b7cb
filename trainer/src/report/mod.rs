//! `lawer report`: trial results aggregated into CSV, figures (PNG and SVG, plotters) and a
//! markdown page.
//!
//! Confidence intervals are 95% Student-t intervals of the mean over trials. Figures: the
//! learning curves per task (mean and interval band, the paper's Figs. 1a/b, 2b, 3a/b), the
//! action trajectory of each algorithm's first trial (Figs. 1c/d, 3c/d), the tau sweep when
//! `lawer-tauX` runs are present (Fig. 2a) and the smoothness `mean |u_t - u_{t-1}|`.

mod figures;
mod load;
mod markdown;
mod stats;

pub use load::{load, Loaded, Missing};
pub use stats::{group, mean_ci, summarise, Summary, PAPER_SECONDS};

use crate::experiment::TrialResult;
use figures::{register_font, save, Band, Lines};
use markdown::markdown_page;
use serde::Serialize;
use stats::curve;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What [`write()`] produced.
#[derive(Clone, Debug, Serialize)]
pub struct ReportFiles {
    /// The summary CSV.
    pub summary_csv: PathBuf,
    /// Per-collection means and intervals.
    pub curves_csv: PathBuf,
    /// The markdown page.
    pub markdown: PathBuf,
    /// Every figure written.
    pub figures: Vec<PathBuf>,
    /// Whether PNGs were written (a TrueType font was found).
    pub png: bool,
}

fn csv_line(cols: &[String]) -> String {
    let mut s = cols.join(",");
    s.push('\n');
    s
}

/// Writes the CSVs, figures and `report.md` for `results` into `out`; `missing` (the
/// planned trials without a result) are listed on the page.
pub fn write(
    results: &[TrialResult],
    missing: &[Missing],
    out: &Path,
) -> Result<ReportFiles, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let rows = summarise(results);
    let groups = group(results);
    let png = register_font();
    let mut figures = Vec::new();
    let summary = summary_csv(&rows);
    let mut curves = csv_line(
        &[
            "task",
            "algorithm",
            "cycle",
            "mean",
            "ci95_low",
            "ci95_high",
        ]
        .map(String::from),
    );
    for (task, algos) in &groups {
        figures.extend(task_figures(task, algos, out, png, &mut curves)?);
    }
    let smooth = smoothness_figure(&rows, &groups);
    figures.extend(save(&smooth, &out.join("smoothness"), png)?);
    let summary_csv = out.join("summary.csv");
    let curves_csv = out.join("curves.csv");
    std::fs::write(&summary_csv, summary).map_err(|e| e.to_string())?;
    std::fs::write(&curves_csv, curves).map_err(|e| e.to_string())?;
    let markdown = out.join("report.md");
    std::fs::write(
        &markdown,
        markdown_page(&rows, results, missing, &figures, out),
    )
    .map_err(|e| e.to_string())?;
    Ok(ReportFiles {
        summary_csv,
        curves_csv,
        markdown,
        figures,
        png,
    })
}

/// `summary.csv`: one line per (task, algorithm).
fn summary_csv(rows: &[Summary]) -> String {
    let mut summary = csv_line(
        &[
            "task",
            "algorithm",
            "trials",
            "cycles",
            "final_return",
            "final_ci95",
            "last_return",
            "smoothness",
            "smoothness_ci95",
            "success_rate",
            "seconds",
        ]
        .map(String::from),
    );
    for r in rows {
        summary.push_str(&csv_line(&[
            r.task.clone(),
            r.algorithm.clone(),
            r.trials.to_string(),
            r.cycles.to_string(),
            format!("{:.4}", r.final_return),
            format!("{:.4}", r.final_ci),
            format!("{:.4}", r.last_return),
            format!("{:.5}", r.smoothness),
            format!("{:.5}", r.smoothness_ci),
            format!("{:.3}", r.success_rate),
            format!("{:.2}", r.seconds),
        ]));
    }
    summary
}

/// The learning curves (also appended to `curves`), the first trial's actions, every action
/// dim where there are several, and the tau sweep of one task.
fn task_figures(
    task: &str,
    algos: &BTreeMap<&str, Vec<&TrialResult>>,
    out: &Path,
    png: bool,
    curves: &mut String,
) -> Result<Vec<PathBuf>, String> {
    let mut figures = Vec::new();
    let mut series = Vec::new();
    let mut actions = Vec::new();
    for (algo, trials) in algos {
        let c = curve(trials);
        for &(x, m, lo, hi) in &c {
            curves.push_str(&csv_line(&[
                task.to_string(),
                algo.to_string(),
                (x as usize).to_string(),
                format!("{m:.4}"),
                format!("{lo:.4}"),
                format!("{hi:.4}"),
            ]));
        }
        series.push((algo.to_string(), c));
        let first = trials[0];
        actions.push((
            format!("{algo} (trial {})", first.trial),
            action_band(first, 0),
        ));
        if let Some(fig) = action_dims_figure(task, algo, first) {
            figures.extend(save(&fig, &out.join(format!("forces-{task}-{algo}")), png)?);
        }
    }
    let lines = Lines {
        title: format!("{task}: exploration-free return (mean, 95% CI)"),
        x_label: "data collection".into(),
        y_label: "return".into(),
        series,
        error_bars: false,
        joined: true,
        integer_x: true,
        categories: Vec::new(),
    };
    figures.extend(save(&lines, &out.join(format!("curves-{task}")), png)?);
    let traj = Lines {
        title: format!("{task}: first action of the final policy"),
        x_label: "time step".into(),
        y_label: "u".into(),
        series: actions,
        error_bars: false,
        joined: true,
        integer_x: true,
        categories: Vec::new(),
    };
    figures.extend(save(&traj, &out.join(format!("actions-{task}")), png)?);
    if let Some(fig) = tau_sweep(task, algos) {
        figures.extend(save(&fig, &out.join(format!("tau-{task}")), png)?);
    }
    Ok(figures)
}

/// Action dim `k` of a trial's final episode, as a band of zero width.
fn action_band(trial: &TrialResult, k: usize) -> Vec<Band> {
    trial
        .trajectory
        .actions
        .iter()
        .enumerate()
        .filter_map(|(t, a)| a.get(k).map(|&u| (t as f64, u, u, u)))
        .collect()
}

/// Every action dim of a trial (paper Fig. 3c/3d), where there are several.
fn action_dims_figure(task: &str, algo: &str, first: &TrialResult) -> Option<Lines> {
    let dims = first.trajectory.actions.first().map_or(0, Vec::len);
    if dims < 2 {
        return None;
    }
    Some(Lines {
        title: format!("{task}: {algo} trial {}, every action dim", first.trial),
        x_label: "time step".into(),
        y_label: "u".into(),
        series: (0..dims)
            .map(|k| (format!("u{}", k + 1), action_band(first, k)))
            .collect(),
        error_bars: false,
        joined: true,
        integer_x: true,
        categories: Vec::new(),
    })
}

/// The tau sweep (paper Fig. 2a), when several LAWER greedinesses ran on `task`.
fn tau_sweep(task: &str, algos: &BTreeMap<&str, Vec<&TrialResult>>) -> Option<Lines> {
    let mut taus: Vec<Band> = algos
        .iter()
        .filter_map(|(algo, trials)| {
            let tau = match *algo {
                "lawer" => 4.0,
                a => a.strip_prefix("lawer-tau")?.parse().ok()?,
            };
            let (m, h) = mean_ci(&trials.iter().map(|r| r.final_return).collect::<Vec<_>>());
            Some((tau, m, m - h, m + h))
        })
        .collect();
    if taus.len() < 2 {
        return None;
    }
    {
        taus.sort_by(|a, b| a.0.total_cmp(&b.0));
        Some(Lines {
            title: format!("{task}: final return vs tau (mean, 95% CI)"),
            x_label: "tau".into(),
            y_label: "final return".into(),
            series: vec![("lawer".into(), taus)],
            error_bars: true,
            joined: true,
            integer_x: false,
            categories: Vec::new(),
        })
    }
}

/// Smoothness: one series per task over the algorithms (x = algorithm index).
fn smoothness_figure(
    rows: &[Summary],
    groups: &BTreeMap<&str, BTreeMap<&str, Vec<&TrialResult>>>,
) -> Lines {
    let algo_names: Vec<String> = {
        let mut v: Vec<String> = rows.iter().map(|r| r.algorithm.clone()).collect();
        v.sort();
        v.dedup();
        v
    };
    Lines {
        title: "mean |u_t - u_(t-1)| of the final episode (mean, 95% CI)".into(),
        x_label: "algorithm".into(),
        y_label: "mean |u_t - u_(t-1)|".into(),
        series: groups
            .keys()
            .map(|task| {
                let pts = rows
                    .iter()
                    .filter(|r| r.task == *task)
                    .map(|r| {
                        let x = algo_names
                            .iter()
                            .position(|a| *a == r.algorithm)
                            .unwrap_or(0) as f64;
                        (
                            x,
                            r.smoothness,
                            r.smoothness - r.smoothness_ci,
                            r.smoothness + r.smoothness_ci,
                        )
                    })
                    .collect();
                (task.to_string(), pts)
            })
            .collect(),
        error_bars: true,
        joined: false,
        integer_x: true,
        categories: algo_names.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use figures::with_suffix;

    #[test]
    fn confidence_interval_uses_student_t() {
        let (m, h) = mean_ci(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        // sd 1, n 3, t(2) = 4.303
        assert!((h - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean_ci(&[5.0]), (5.0, 0.0));
    }

    pub(super) fn trial(algorithm: &str, trial: usize, bandwidth: Option<Vec<f64>>) -> TrialResult {
        let actions: Vec<Vec<f64>> = (0..10).map(|t| vec![t as f64 * 0.1, -0.2]).collect();
        TrialResult {
            task: "puddle-2d".into(),
            algorithm: algorithm.into(),
            trial,
            settings: Default::default(),
            iterations: 5,
            curve: vec![-50.0 - trial as f64, -20.0],
            cycle_seconds: vec![1.0, 1.0],
            final_return: -20.0 - trial as f64,
            best_cycle: 2,
            seconds: 2.0,
            smoothness: crate::experiment::smoothness(&actions),
            success: trial == 1,
            trajectory: crate::experiment::Trajectory {
                states: vec![vec![0.2, 0.2, 0.0, 0.0]; 10],
                actions,
            },
            bandwidth,
            kappa: None,
            beta: None,
            local: None,
            relabelled: None,
            caught: None,
            plant: Some(crate::plant::PlantSteps {
                data: 3000,
                evaluation: 300,
                ..Default::default()
            }),
            cycle_plant: None,
            held_out: Some(vec![-40.0, -30.0 - trial as f64]),
            learning_seconds: Some(2.0),
            diagnosis: None,
            accepted: None,
        }
    }

    #[test]
    fn figure_names_keep_dots_in_task_names() {
        let stem = Path::new("out/curves-pendulum-c2-0.025");
        assert_eq!(
            with_suffix(stem, "svg"),
            Path::new("out/curves-pendulum-c2-0.025.svg")
        );
    }

    #[test]
    fn report_draws_every_action_dim_and_lists_recorded_kernels() {
        let out = std::env::temp_dir().join(format!("lawer-report-{}", std::process::id()));
        let results = vec![
            trial("lawer-auto", 1, Some(vec![20.0, 10.0, 1.0, 3.0, 2.0, 2.0])),
            trial("lawer-auto", 2, Some(vec![40.0, 10.0, 1.0, 3.0, 2.0, 2.0])),
            trial("lawer-auto", 3, Some(vec![80.0, 10.0, 1.0, 3.0, 2.0, 2.0])),
            trial("ce-tree", 1, None),
        ];
        let files = write(&results, &[], &out).unwrap();
        for algo in ["lawer-auto", "ce-tree"] {
            let svg = out.join(format!("forces-puddle-2d-{algo}.svg"));
            assert!(files.figures.contains(&svg), "{:?}", files.figures);
            let text = std::fs::read_to_string(&svg).unwrap();
            assert!(text.contains("u1") && text.contains("u2"));
        }
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(
            md.contains("| puddle-2d | lawer-auto | 3 | 40.000 (20.000..80.000), 10.000,"),
            "{md}"
        );
        assert!(
            md.contains("| puddle-2d | lawer-auto | 3 | 2 | -22.00 +- "),
            "{md}"
        );
        assert!(!md.contains("| puddle-2d | ce-tree | 1 | 20"), "{md}");
        // The held-out mean of the last collections (-31, -32, -33) and the plant steps.
        assert!(md.contains(" | -20.00 | -32.00 | "), "{md}");
        assert!(md.contains(" | 3300 | 0 |"), "{md}");
        let _ = std::fs::remove_dir_all(&out);
    }
}
