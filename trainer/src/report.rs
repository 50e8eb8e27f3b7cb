//! `lawer report`: trial results aggregated into CSV, figures (PNG and SVG, plotters) and a
//! markdown page.
//!
//! Confidence intervals are 95% Student-t intervals of the mean over trials. Figures: the
//! learning curves per task (mean and interval band, the paper's Figs. 1a/b, 2b, 3a/b), the
//! action trajectory of each algorithm's first trial (Figs. 1c/d, 3c/d), the tau sweep when
//! `lawer-tauX` runs are present (Fig. 2a) and the smoothness `mean |u_t - u_{t-1}|`.

use crate::experiment::TrialResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The paper's seconds per trial on a 3.2 GHz Pentium 4 (section 5): `(task, LAWER, CE-Tree)`.
pub const PAPER_SECONDS: [(&str, f64, f64); 4] = [
    ("pendulum", 2780.0, 59900.0),
    ("acrobot", 17600.0, 201900.0),
    ("puddle-2d", 13700.0, 134400.0),
    ("puddle-3d", 24200.0, 212000.0),
];

/// Two-sided 97.5% quantiles of Student's t for 1..=30 degrees of freedom.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// Mean and half-width of its 95% confidence interval (0 for a single value).
pub fn mean_ci(xs: &[f64]) -> (f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let t = T975.get(n - 2).copied().unwrap_or(1.96);
    (mean, t * (var / n as f64).sqrt())
}

/// One (task, algorithm) row of the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Task.
    pub task: String,
    /// Algorithm.
    pub algorithm: String,
    /// Trials found.
    pub trials: usize,
    /// Collections per trial (the shortest trial's).
    pub cycles: usize,
    /// Mean final (kept policy's) return.
    pub final_return: f64,
    /// Half-width of its 95% interval.
    pub final_ci: f64,
    /// Mean return after the last collection.
    pub last_return: f64,
    /// Mean `|u_t - u_{t-1}|`.
    pub smoothness: f64,
    /// Half-width of its 95% interval.
    pub smoothness_ci: f64,
    /// Fraction of trials that reach and hold the goal without a forbidden state.
    pub success_rate: f64,
    /// Mean wall seconds per trial.
    pub seconds: f64,
}

/// Reads every `TASK/ALGORITHM/trial-K.json` under `dir`.
pub fn load(dir: &Path) -> Result<Vec<TrialResult>, String> {
    let mut out = Vec::new();
    let read_dir = |d: &Path| -> Result<Vec<PathBuf>, String> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(d)
            .map_err(|e| format!("cannot read {}: {e}", d.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        v.sort();
        Ok(v)
    };
    for task in read_dir(dir)?.into_iter().filter(|p| p.is_dir()) {
        for algo in read_dir(&task)?.into_iter().filter(|p| p.is_dir()) {
            for file in read_dir(&algo)? {
                let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
                if !(name.starts_with("trial-") && name.ends_with(".json")) {
                    continue;
                }
                let text = std::fs::read_to_string(&file)
                    .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
                let r: TrialResult = serde_json::from_str(&text)
                    .map_err(|e| format!("{}: not a trial result: {e}", file.display()))?;
                out.push(r);
            }
        }
    }
    if out.is_empty() {
        return Err(format!("no trial results under {}", dir.display()));
    }
    out.sort_by(|a, b| (&a.task, &a.algorithm, a.trial).cmp(&(&b.task, &b.algorithm, b.trial)));
    Ok(out)
}

/// Groups results by task, then algorithm (sorted).
pub fn group(results: &[TrialResult]) -> BTreeMap<&str, BTreeMap<&str, Vec<&TrialResult>>> {
    let mut g: BTreeMap<&str, BTreeMap<&str, Vec<&TrialResult>>> = BTreeMap::new();
    for r in results {
        g.entry(&r.task)
            .or_default()
            .entry(&r.algorithm)
            .or_default()
            .push(r);
    }
    g
}

/// The summary rows.
pub fn summarise(results: &[TrialResult]) -> Vec<Summary> {
    let mut rows = Vec::new();
    for (task, algos) in group(results) {
        for (algo, trials) in algos {
            let finals: Vec<f64> = trials.iter().map(|r| r.final_return).collect();
            let lasts: Vec<f64> = trials
                .iter()
                .filter_map(|r| r.curve.last().copied())
                .collect();
            let smooth: Vec<f64> = trials.iter().map(|r| r.smoothness).collect();
            let (final_return, final_ci) = mean_ci(&finals);
            let (smoothness, smoothness_ci) = mean_ci(&smooth);
            rows.push(Summary {
                task: task.to_string(),
                algorithm: algo.to_string(),
                trials: trials.len(),
                cycles: trials.iter().map(|r| r.curve.len()).min().unwrap_or(0),
                final_return,
                final_ci,
                last_return: mean_ci(&lasts).0,
                smoothness,
                smoothness_ci,
                success_rate: trials.iter().filter(|r| r.success).count() as f64
                    / trials.len() as f64,
                seconds: mean_ci(&trials.iter().map(|r| r.seconds).collect::<Vec<_>>()).0,
            });
        }
    }
    rows
}

/// `(collection, mean, lo, hi)` of the learning curve of `trials`.
fn curve(trials: &[&TrialResult]) -> Vec<Band> {
    let n = trials.iter().map(|r| r.curve.len()).min().unwrap_or(0);
    (0..n)
        .map(|c| {
            let xs: Vec<f64> = trials.iter().map(|r| r.curve[c]).collect();
            let (m, h) = mean_ci(&xs);
            ((c + 1) as f64, m, m - h, m + h)
        })
        .collect()
}

type DrawResult = Result<(), String>;

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// A figure that can be drawn on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// Draws `fig` into `stem.svg` and, when a font is available, `stem.png`.
/// `stem` plus `.ext`; not `with_extension`, which would cut a task name such as
/// `pendulum-c2-0.025` at its dot.
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem.as_os_str().to_owned();
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

fn save(fig: &impl Figure, stem: &Path, png: bool) -> Result<Vec<PathBuf>, String> {
    let size = (900, 560);
    let svg = with_suffix(stem, "svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    let mut out = vec![svg];
    if png {
        let path = with_suffix(stem, "png");
        {
            let root = BitMapBackend::new(&path, size).into_drawing_area();
            fig.draw(&root)?;
            root.present().map_err(err)?;
        }
        out.push(path);
    }
    Ok(out)
}

/// A point with its interval: `(x, y, low, high)`.
type Band = (f64, f64, f64, f64);

/// Line series with optional bands: `(label, points (x, y, lo, hi))`.
struct Lines {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<(String, Vec<Band>)>,
    /// Draw points with error bars instead of bands (few x values).
    error_bars: bool,
    /// Join the points with lines (false: categories on the x axis).
    joined: bool,
    /// Label the x axis with whole numbers.
    integer_x: bool,
    /// Names for the whole x values `0, 1, ..` (categories on the x axis); empty: numbers.
    categories: Vec<String>,
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

impl Figure for Lines {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(err)?;
        let pts = || self.series.iter().flat_map(|(_, p)| p.iter());
        let (x0, x1) = bounds(pts().map(|p| p.0));
        let (y0, y1) = bounds(pts().flat_map(|p| [p.2, p.3]));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        // Only whole ticks get a label (plotters may place ticks at halves).
        let whole = |x: &f64| {
            if (x - x.round()).abs() > 1e-9 {
                return String::new();
            }
            if self.categories.is_empty() {
                return format!("{x:.0}");
            }
            let k = x.round();
            if k >= 0.0 {
                self.categories.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let plain = |x: &f64| format!("{x}");
        chart
            .configure_mesh()
            .x_label_formatter(if self.integer_x { &whole } else { &plain })
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .draw()
            .map_err(err)?;
        for (i, (label, p)) in self.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            if self.error_bars {
                chart
                    .draw_series(p.iter().map(|&(x, y, lo, hi)| {
                        ErrorBar::new_vertical(x, lo, y, hi, color.filled(), 8)
                    }))
                    .map_err(err)?;
            } else if p.iter().any(|q| q.3 > q.2) {
                let mut band: Vec<(f64, f64)> = p.iter().map(|q| (q.0, q.3)).collect();
                band.extend(p.iter().rev().map(|q| (q.0, q.2)));
                chart
                    .draw_series(std::iter::once(Polygon::new(band, color.mix(0.18))))
                    .map_err(err)?;
            }
            let drawn = if self.joined {
                chart
                    .draw_series(LineSeries::new(
                        p.iter().map(|q| (q.0, q.1)),
                        color.stroke_width(2),
                    ))
                    .map_err(err)?
            } else {
                chart
                    .draw_series(p.iter().map(|q| Circle::new((q.0, q.1), 5, color.filled())))
                    .map_err(err)?
            };
            drawn.label(label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(4))
            });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(if self.joined {
                SeriesLabelPosition::LowerRight
            } else {
                SeriesLabelPosition::UpperRight
            })
            .draw()
            .map_err(err)?;
        Ok(())
    }
}

/// Finds a TrueType font for PNG text (`LAWER_FONT`, else DejaVu Sans or any `.ttf` under
/// /usr/share/fonts) and registers it; `false` if there is none.
fn register_font() -> bool {
    let mut candidates: Vec<PathBuf> = std::env::var_os("LAWER_FONT")
        .map(PathBuf::from)
        .into_iter()
        .collect();
    candidates.push("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf".into());
    let mut stack = vec![PathBuf::from("/usr/share/fonts")];
    while let Some(d) = stack.pop() {
        if let Ok(rd) = std::fs::read_dir(&d) {
            let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
            entries.sort();
            for p in entries {
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|e| e == "ttf") {
                    candidates.push(p);
                }
            }
        }
    }
    for path in candidates {
        if let Ok(bytes) = std::fs::read(&path) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
    }
    false
}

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

fn rel(path: &Path, base: &Path) -> String {
    path.strip_prefix(base)
        .unwrap_or(path)
        .display()
        .to_string()
}

/// Writes the CSVs, figures and `report.md` for `results` into `out`.
pub fn write(results: &[TrialResult], out: &Path) -> Result<ReportFiles, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let rows = summarise(results);
    let groups = group(results);
    let png = register_font();
    let mut figures = Vec::new();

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
    for r in &rows {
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
            let a: Vec<Band> = first
                .trajectory
                .actions
                .iter()
                .enumerate()
                .filter_map(|(t, a)| a.first().map(|&u| (t as f64, u, u, u)))
                .collect();
            actions.push((format!("{algo} (trial {})", first.trial), a));
            // Every action dim of that trial (paper Fig. 3c/3d), where there are several.
            let dims = first.trajectory.actions.first().map_or(0, Vec::len);
            if dims > 1 {
                let per_dim = (0..dims)
                    .map(|k| {
                        let band = first
                            .trajectory
                            .actions
                            .iter()
                            .enumerate()
                            .filter_map(|(t, a)| a.get(k).map(|&u| (t as f64, u, u, u)))
                            .collect();
                        (format!("u{}", k + 1), band)
                    })
                    .collect();
                let fig = Lines {
                    title: format!("{task}: {algo} trial {}, every action dim", first.trial),
                    x_label: "time step".into(),
                    y_label: "u".into(),
                    series: per_dim,
                    error_bars: false,
                    joined: true,
                    integer_x: true,
                    categories: Vec::new(),
                };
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
        // The tau sweep, when several LAWER greedinesses ran.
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
        if taus.len() > 1 {
            taus.sort_by(|a, b| a.0.total_cmp(&b.0));
            let fig = Lines {
                title: format!("{task}: final return vs tau (mean, 95% CI)"),
                x_label: "tau".into(),
                y_label: "final return".into(),
                series: vec![("lawer".into(), taus)],
                error_bars: true,
                joined: true,
                integer_x: false,
                categories: Vec::new(),
            };
            figures.extend(save(&fig, &out.join(format!("tau-{task}")), png)?);
        }
    }
    // Smoothness: one series per task over the algorithms (x = algorithm index).
    let algo_names: Vec<String> = {
        let mut v: Vec<String> = rows.iter().map(|r| r.algorithm.clone()).collect();
        v.sort();
        v.dedup();
        v
    };
    let smooth = Lines {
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
    };
    figures.extend(save(&smooth, &out.join("smoothness"), png)?);

    let summary_csv = out.join("summary.csv");
    let curves_csv = out.join("curves.csv");
    std::fs::write(&summary_csv, summary).map_err(|e| e.to_string())?;
    std::fs::write(&curves_csv, curves).map_err(|e| e.to_string())?;
    let markdown = out.join("report.md");
    std::fs::write(&markdown, markdown_page(&rows, results, &figures, out))
        .map_err(|e| e.to_string())?;
    Ok(ReportFiles {
        summary_csv,
        curves_csv,
        markdown,
        figures,
        png,
    })
}

fn markdown_page(
    rows: &[Summary],
    results: &[TrialResult],
    figures: &[PathBuf],
    base: &Path,
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Summary (mean and 95% confidence half-width over trials)\n"
    );
    let _ = writeln!(md, "| task | algorithm | trials | collections | final return | last collection | smoothness mean abs(du) | success | seconds per trial |");
    let _ = writeln!(
        md,
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} +- {:.2} | {:.2} | {:.4} +- {:.4} | {:.0}% | {:.1} |",
            r.task,
            r.algorithm,
            r.trials,
            r.cycles,
            r.final_return,
            r.final_ci,
            r.last_return,
            r.smoothness,
            r.smoothness_ci,
            100.0 * r.success_rate,
            r.seconds
        );
    }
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

/// The LAWER kernels the trials recorded: per task and algorithm, the median and range over
/// trials of each diagonal entry (`D` then `D_A`); the paper's for `lawer`, the chosen ones
/// for `lawer-auto`.
fn kernel_table(md: &mut String, results: &[TrialResult]) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confidence_interval_uses_student_t() {
        let (m, h) = mean_ci(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        // sd 1, n 3, t(2) = 4.303
        assert!((h - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean_ci(&[5.0]), (5.0, 0.0));
    }

    fn trial(algorithm: &str, trial: usize, bandwidth: Option<Vec<f64>>) -> TrialResult {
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
        let files = write(&results, &out).unwrap();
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
        let _ = std::fs::remove_dir_all(&out);
    }
}
