//! The report's markdown page.

use super::stats::{group, Summary, PAPER_SECONDS};
use super::Missing;
use crate::experiment::TrialResult;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub(super) fn rel(path: &Path, base: &Path) -> String {
    path.strip_prefix(base)
        .unwrap_or(path)
        .display()
        .to_string()
}

pub(super) fn markdown_page(
    rows: &[Summary],
    results: &[TrialResult],
    missing: &[Missing],
    figures: &[PathBuf],
    base: &Path,
) -> String {
    let mut md = String::new();
    if !missing.is_empty() {
        let _ = writeln!(
            md,
            "**{} planned trials have no result** (the recorded grids name them; run their shards again):\n",
            missing.len()
        );
        for m in missing {
            let _ = writeln!(md, "- {}: `{}`", m.label(), m.command_line());
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "## Summary (mean and 95% confidence half-width over trials)\n"
    );
    let _ = writeln!(md, "| task | algorithm | trials | collections | final return | last collection | held-out (last) | smoothness mean abs(du) | success | seconds per trial | plant steps per trial | resets per trial |");
    let _ = writeln!(
        md,
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    let show =
        |x: Option<f64>, digits: usize| x.map_or("-".to_string(), |v| format!("{v:.digits$}"));
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} +- {:.2} | {:.2} | {} | {:.4} +- {:.4} | {:.0}% | {:.1} | {} | {} |",
            r.task,
            r.algorithm,
            r.trials,
            r.cycles,
            r.final_return,
            r.final_ci,
            r.last_return,
            show(r.held_out, 2),
            r.smoothness,
            r.smoothness_ci,
            100.0 * r.success_rate,
            r.seconds,
            show(r.plant_steps, 0),
            show(r.resets, 0)
        );
    }
    time_table(&mut md, rows);
    kernel_table(&mut md, results);
    let _ = writeln!(md, "\n## Figures\n");
    for f in figures
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
    {
        let name = rel(f, base);
        let _ = writeln!(md, "![{name}]({name})\n");
    }
    md
}

/// Seconds per trial of LAWER and CE-Tree here beside the paper's.
fn time_table(md: &mut String, rows: &[Summary]) {
    let _ = writeln!(
        md,
        "\n## Time per trial beside the paper's (3.2 GHz Pentium 4)\n"
    );
    let _ = writeln!(md, "| task | LAWER s (here) | LAWER-auto s (here) | CE-Tree s (here) | CE-Tree / LAWER (here) | CE-Tree / LAWER-auto (here) | LAWER s (paper) | CE-Tree s (paper) | ratio (paper) |");
    let _ = writeln!(
        md,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for (task, pl, pt) in PAPER_SECONDS {
        let find = |a: &str| {
            rows.iter()
                .find(|r| r.task == task && r.algorithm == a)
                .map(|r| r.seconds)
        };
        let (l, la, t) = (find("lawer"), find("lawer-auto"), find("ce-tree"));
        let show = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.1}"));
        let ratio = |l: Option<f64>| match (l, t) {
            (Some(l), Some(t)) if l > 0.0 => format!("{:.1}x", t / l),
            _ => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {task} | {} | {} | {} | {} | {} | {pl:.0} | {pt:.0} | {:.1}x |",
            show(l),
            show(la),
            show(t),
            ratio(l),
            ratio(la),
            pt / pl
        );
    }
}

/// The LAWER kernels the trials recorded: per task and algorithm, the median and range over
/// trials of each diagonal entry (`D` then `D_A`); the paper's for `lawer`, the chosen ones
/// for `lawer-auto`.
pub(super) fn kernel_table(md: &mut String, results: &[TrialResult]) {
    let mut rows = Vec::new();
    for (task, algos) in group(results) {
        for (algo, trials) in algos {
            let kernels: Vec<&Vec<f64>> =
                trials.iter().filter_map(|r| r.bandwidth.as_ref()).collect();
            let Some(dims) = kernels.first().map(|k| k.len()) else {
                continue;
            };
            let cells: Vec<String> = (0..dims)
                .map(|d| {
                    let mut xs: Vec<f64> =
                        kernels.iter().filter_map(|k| k.get(d).copied()).collect();
                    xs.sort_by(f64::total_cmp);
                    let (lo, hi, mid) = (xs[0], xs[xs.len() - 1], xs[xs.len() / 2]);
                    if hi > lo {
                        format!("{mid:.3} ({lo:.3}..{hi:.3})")
                    } else {
                        format!("{mid:.3}")
                    }
                })
                .collect();
            rows.push(format!(
                "| {task} | {algo} | {} | {} |",
                kernels.len(),
                cells.join(", ")
            ));
        }
    }
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "\n## Kernels (diagonals of D, then D_A: median over trials, range)\n"
    );
    let _ = writeln!(md, "| task | algorithm | trials | D, D_A |");
    let _ = writeln!(md, "| --- | --- | ---: | --- |");
    for r in rows {
        let _ = writeln!(md, "{r}");
    }
}
