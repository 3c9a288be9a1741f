//! The sweep's SVG: one row per margin — its histogram, then its scatter against each
//! parameter, passing and failing samples in two colours — with the margin's zero (the
//! check's limit) marked in each panel.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::report::SweepReport;
use super::result::{SampleOutcome, by_index};
use super::stats::Histogram;

/// Margins (rows) drawn at most: the rest are named in the title as left out.
pub const MAX_MARGIN_ROWS: usize = 64;
/// Parameters (scatter columns) drawn at most.
pub const MAX_PARAMETER_COLUMNS: usize = 16;
/// Points per scatter panel at most, for each of passing and failing: beyond it every
/// k-th sample (by index) is drawn, which keeps a sweep of 10⁵ samples a few MB of SVG.
pub const MAX_POINTS: usize = 4000;

const PANEL_W_PX: u32 = 360;
const PANEL_H_PX: u32 = 280;
const TITLE_PX: u32 = 50;
const FONT: &str = "sans-serif";
const PASS_COLOR: RGBColor = RGBColor(31, 119, 180);
const FAIL_COLOR: RGBColor = RGBColor(214, 39, 40);
const BAR_COLOR: RGBColor = RGBColor(120, 120, 120);

/// Why the SVG was not drawn.
#[derive(Debug, thiserror::Error)]
pub enum SvgError {
    /// Drawing or writing failed.
    #[error("draw the sweep plot {}: {reason}", path.display())]
    Draw {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// The title of a margin's histogram panel.
pub fn histogram_caption(margin: &str) -> String {
    format!("{margin}: histogram")
}

/// The title of a margin-vs-parameter scatter panel.
pub fn scatter_caption(margin: &str, parameter: &str) -> String {
    format!("{margin} vs {parameter}")
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Failure = Box<dyn std::error::Error>;

/// Draws `report`'s histograms and the scatters of `outcomes` (the samples it was computed
/// from) to `path`.
pub fn write_svg(
    report: &SweepReport,
    outcomes: &[SampleOutcome],
    path: &Path,
) -> Result<(), SvgError> {
    draw(report, outcomes, path).map_err(|e| SvgError::Draw {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

fn draw(report: &SweepReport, outcomes: &[SampleOutcome], path: &Path) -> Result<(), Failure> {
    let params = report.header.parameters();
    let margins: Vec<&String> = report.margins.keys().collect();
    let (rows, cols) = (
        margins.len().min(MAX_MARGIN_ROWS),
        params.len().min(MAX_PARAMETER_COLUMNS),
    );
    let size = (
        PANEL_W_PX * (cols as u32 + 1),
        TITLE_PX + PANEL_H_PX * rows.max(1) as u32,
    );
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let mut title = format!(
        "sweep of {}: {}/{} passed (blue: passed, red: failed)",
        report.header.scenarios.join(", "),
        report.passed,
        report.runs
    );
    if rows < margins.len() || cols < params.len() {
        title.push_str(&format!(
            " — first {rows} margins × {cols} parameters shown"
        ));
    }
    let root = root.titled(&title, (FONT, 20))?;
    if rows == 0 {
        root.draw(&Text::new(
            "no margins were recorded",
            (40, 40),
            (FONT, 18).into_font(),
        ))?;
        root.present()?;
        return Ok(());
    }
    let sorted = by_index(outcomes);
    let panels = root.split_evenly((rows, cols + 1));
    for (r, margin) in margins.iter().take(rows).enumerate() {
        let row = &panels[r * (cols + 1)..(r + 1) * (cols + 1)];
        if let Some(stats) = report.margins.get(*margin) {
            draw_histogram(&row[0], margin, &stats.histogram)?;
        }
        for (p, param) in params.iter().take(cols).enumerate() {
            let points = scatter_points(&sorted, p, margin);
            draw_scatter(
                &row[p + 1],
                &scatter_caption(margin, param),
                param,
                margin,
                &points,
            )?;
        }
    }
    root.present()?;
    Ok(())
}

/// The (parameter, margin) pairs of the samples, split into passing and failing, each
/// thinned to at most [`MAX_POINTS`].
fn scatter_points(sorted: &[&SampleOutcome], p: usize, margin: &str) -> [Vec<(f64, f64)>; 2] {
    let mut out = [Vec::new(), Vec::new()];
    for o in sorted {
        let (Some(&x), Some(&y)) = (o.values.get(p), o.margins.get(margin)) else {
            continue;
        };
        if x.is_finite() && y.is_finite() {
            out[usize::from(!o.passed)].push((x, y));
        }
    }
    out.map(|v| {
        let stride = v.len().div_ceil(MAX_POINTS).max(1);
        v.into_iter().step_by(stride).collect()
    })
}

/// `lo..hi` padded by 5 % (or by 0.5 when it is a single value).
fn padded(lo: f64, hi: f64) -> Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return -1.0..1.0;
    }
    let pad = if hi > lo {
        (hi - lo) * 0.05
    } else {
        0.5_f64.max(lo.abs() * 0.05)
    };
    (lo - pad)..(hi + pad)
}

fn extent(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    padded(lo, hi)
}

fn draw_histogram(area: &Area, margin: &str, h: &Histogram) -> Result<(), Failure> {
    let x = padded(h.lo, h.hi);
    let top = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(histogram_caption(margin), (FONT, 15))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(48)
        .build_cartesian_2d(x.clone(), 0.0..top)?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc("margin")
        .y_desc("samples")
        .label_style((FONT, 12))
        .draw()?;
    let w = h.bin_width();
    let single = h.counts.len() == 1 && w == 0.0;
    chart.draw_series(h.counts.iter().enumerate().map(|(k, &c)| {
        let (x0, x1) = if single {
            (
                x.start + (x.end - x.start) * 0.4,
                x.end - (x.end - x.start) * 0.4,
            )
        } else {
            (h.lo + w * k as f64, h.lo + w * (k + 1) as f64)
        };
        Rectangle::new([(x0, 0.0), (x1, c as f64)], BAR_COLOR.filled())
    }))?;
    if x.contains(&0.0) {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (0.0, top)],
            FAIL_COLOR.stroke_width(1),
        )))?;
    }
    Ok(())
}

fn draw_scatter(
    area: &Area,
    caption: &str,
    param: &str,
    margin: &str,
    points: &[Vec<(f64, f64)>; 2],
) -> Result<(), Failure> {
    let all = || points.iter().flatten();
    let x = extent(all().map(|p| p.0));
    let y = extent(all().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 15))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(48)
        .build_cartesian_2d(x.clone(), y.clone())?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc(param)
        .y_desc(margin)
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 12))
        .draw()?;
    if y.contains(&0.0) {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x.start, 0.0), (x.end, 0.0)],
            FAIL_COLOR.stroke_width(1),
        )))?;
    }
    for (points, color) in points.iter().zip([PASS_COLOR, FAIL_COLOR]) {
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 2, color.filled())))?;
    }
    Ok(())
}
