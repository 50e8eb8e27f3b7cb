//! The figures of a report, drawn with plotters into SVG and, when a TrueType font is found,
//! PNG.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

pub(super) type DrawResult = Result<(), String>;

pub(super) fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// A figure that can be drawn on any plotters backend.
pub(super) trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// `stem` plus `.ext`; not `with_extension`, which would cut a task name such as
/// `pendulum-c2-0.025` at its dot.
pub(super) fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem.as_os_str().to_owned();
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

/// Draws `fig` into `stem.svg` and, when a font is available, `stem.png`.
pub(super) fn save(fig: &impl Figure, stem: &Path, png: bool) -> Result<Vec<PathBuf>, String> {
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
pub(super) type Band = (f64, f64, f64, f64);

/// Line series with optional bands: `(label, points (x, y, lo, hi))`.
pub(super) struct Lines {
    pub(super) title: String,
    pub(super) x_label: String,
    pub(super) y_label: String,
    pub(super) series: Vec<(String, Vec<Band>)>,
    /// Draw points with error bars instead of bands (few x values).
    pub(super) error_bars: bool,
    /// Join the points with lines (false: categories on the x axis).
    pub(super) joined: bool,
    /// Label the x axis with whole numbers.
    pub(super) integer_x: bool,
    /// Names for the whole x values `0, 1, ..` (categories on the x axis); empty: numbers.
    pub(super) categories: Vec<String>,
}

pub(super) fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

impl Lines {
    /// The label of an x tick on a whole-number axis: only whole ticks get one (plotters may
    /// place ticks at halves), a category's name where the axis has categories.
    fn whole_tick(&self, x: f64) -> String {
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
    }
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
        let whole = |x: &f64| self.whole_tick(*x);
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
pub(super) fn register_font() -> bool {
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
