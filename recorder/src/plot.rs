//! The SVG summary plot: joint angles per finger, gear angle, stroke and depth vs time,
//! and the grip and contact forces when the poses carry a grasp.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::foxglove::FINGER_RGB;
use crate::{Pose, RecordError, Verdict};

/// Samples kept for the plot. Beyond this the series is decimated 2:1 (and the stride
/// doubled), so memory stays bounded for long runs; 2048 points is finer than the
/// plot's pixels.
const MAX_SAMPLES: usize = 2048;

/// One plotted instant.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    t_s: f64,
    theta_deg: [[f64; 3]; 3],
    gear_deg: f64,
    stroke_mm: f64,
    depth_mm: f64,
    /// Grip and per-finger contact forces (middle, left, right), N, with a grasp.
    force_n: Option<[f64; 4]>,
}

/// Poses thinned to at most [`MAX_SAMPLES`], evenly in arrival order.
#[derive(Debug, Default)]
pub struct Samples {
    kept: Vec<Sample>,
    stride: u64,
    seen: u64,
}

impl Samples {
    pub fn push(&mut self, p: &Pose) {
        let stride = self.stride.max(1);
        if self.seen.is_multiple_of(stride) {
            self.kept.push(Sample {
                t_s: p.t_ns as f64 * 1e-9,
                theta_deg: p.theta_deg,
                gear_deg: p.gear_deg,
                stroke_mm: p.stroke_mm,
                depth_mm: p.depth_mm,
                force_n: p.grasp.map(|g| {
                    let [m, l, r] = g.contact_n;
                    [g.grip_n, m, l, r]
                }),
            });
            if self.kept.len() >= MAX_SAMPLES {
                let mut i = 0;
                self.kept.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride = stride * 2;
            }
        }
        self.seen += 1;
    }
}

/// What the plot shows, collected as the run goes: the poses (thinned) and the times of
/// failed checks.
#[derive(Debug)]
pub struct Plot {
    path: std::path::PathBuf,
    title: String,
    samples: Samples,
    failures_s: Vec<f64>,
}

impl Plot {
    /// A plot to be drawn to `path` under `title`.
    pub fn new(path: std::path::PathBuf, title: String) -> Self {
        Self {
            path,
            title,
            samples: Samples::default(),
            failures_s: Vec::new(),
        }
    }

    pub fn pose(&mut self, p: &Pose) {
        self.samples.push(p);
    }

    pub fn verdict(&mut self, v: &Verdict) {
        if !v.passed {
            self.failures_s.push(v.t_ns as f64 * 1e-9);
        }
    }

    /// Draws the SVG.
    pub fn draw(&self) -> Result<(), RecordError> {
        draw(&self.path, &self.title, &self.samples, &self.failures_s)
    }
}

const JOINT_COLORS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];
const GEAR_COLOR: RGBColor = RGBColor(90, 90, 90);
const STROKE_COLOR: RGBColor = RGBColor(148, 103, 189);
const DEPTH_COLOR: RGBColor = RGBColor(140, 86, 75);
const FAIL_COLOR: RGBColor = RGBColor(214, 39, 40);
const GRIP_COLOR: RGBColor = RGBColor(30, 30, 30);
const FONT: &str = "sans-serif";
const WIDTH_PX: u32 = 1400;
/// Height of one row of the plot (three fingers, stroke and depth, forces if any).
const ROW_PX: u32 = 300;
const LEGEND_PX: u32 = 190;
/// Light grid lines between two labelled ones (plotters' default of 10 made a dense grid
/// and a third of the SVG's bytes: 155 kB vs 110 kB for the full cycle).
const LIGHT_LINES: usize = 1;

struct Legend<'a> {
    entries: Vec<(&'a str, RGBColor)>,
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Failure = Box<dyn std::error::Error>;

/// A chart's coordinates: time and one value axis.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The legend's label of the failed-check markers.
const FAIL_LABEL: &str = "failed check";

/// The grid, the time axis and the value axis `y_desc`, in the plot's style.
fn draw_mesh(chart: &mut Chart<'_, '_>, y_desc: &str) -> Result<(), Failure> {
    chart
        .configure_mesh()
        .max_light_lines(LIGHT_LINES)
        .x_desc("time (s)")
        .y_desc(y_desc)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()?;
    Ok(())
}

/// A vertical marker across `y` at each failed check's time.
fn draw_failures(
    chart: &mut Chart<'_, '_>,
    failures: &[f64],
    y: &std::ops::Range<f64>,
) -> Result<(), Failure> {
    for &tf in failures {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(tf, y.start), (tf, y.end)],
            FAIL_COLOR.stroke_width(2),
        )))?;
    }
    Ok(())
}

/// The fraction of a row's height ([`ROW_PX`], more than its plot area)
/// that a thinned line may be off by: a tenth of a pixel or less, so even a zoomed-in SVG
/// shows the samples' line. (Half a pixel thinned the full cycle's lines hardly more:
/// the gain is in the stretches where a signal holds still.)
const THIN_FRACTION: f64 = 0.1 / ROW_PX as f64;

/// `points` (in increasing `x`) thinned to a polyline within `tol` vertically of every
/// one of them (the first and last are kept exactly, non-finite values and repeated `x`
/// as they are). A cone of slopes from the last vertex narrows with each point; when a
/// point falls outside it, the line ends at the previous `x` with a slope inside the
/// cone. Long flat or straight stretches become one segment: most of the plot's points,
/// and of the time to draw them.
fn thin(points: impl IntoIterator<Item = (f64, f64)>, tol: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    // The segment being grown: from `anchor`, slopes in lo..=hi keep every point since
    // within `tol`; `last` is the latest point.
    let mut anchor = (0.0, 0.0);
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut last: Option<(f64, f64)> = None;
    for (x, y) in points {
        let Some((lx, ly)) = last else {
            out.push((x, y));
            anchor = (x, y);
            last = Some((x, y));
            continue;
        };
        let dx = x - anchor.0;
        let open = lx > anchor.0;
        let ok = y.is_finite() && anchor.1.is_finite() && dx > 0.0 && tol > 0.0;
        let (slo, shi) = ((y - tol - anchor.1) / dx, (y + tol - anchor.1) / dx);
        if ok && slo.max(lo) <= shi.min(hi) {
            lo = lo.max(slo);
            hi = hi.min(shi);
        } else {
            // End the segment at the previous point, on a slope inside the cone (which
            // its own limits are part of, so the vertex is within `tol` of it).
            if open {
                let s = ((ly - anchor.1) / (lx - anchor.0)).clamp(lo, hi);
                let vertex = (lx, anchor.1 + s * (lx - anchor.0));
                let vertex = if vertex.1.is_finite() {
                    vertex
                } else {
                    (lx, ly)
                };
                out.push(vertex);
                anchor = vertex;
            }
            let dx = x - anchor.0;
            if y.is_finite() && anchor.1.is_finite() && dx > 0.0 && tol > 0.0 {
                lo = (y - tol - anchor.1) / dx;
                hi = (y + tol - anchor.1) / dx;
            } else {
                out.push((x, y));
                anchor = (x, y);
                (lo, hi) = (f64::NEG_INFINITY, f64::INFINITY);
            }
        }
        last = Some((x, y));
    }
    if let Some((lx, ly)) = last
        && out.last() != Some(&(lx, ly))
    {
        // The exact last point, after a vertex inside the cone if the straight line to it
        // leaves the cone (the two are at most `tol` apart).
        let s = (ly - anchor.1) / (lx - anchor.0);
        if lx > anchor.0 && !(lo..=hi).contains(&s) && s.is_finite() {
            out.push((lx, anchor.1 + s.clamp(lo, hi) * (lx - anchor.0)));
        }
        out.push((lx, ly));
    }
    out
}

fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.06).max(0.5);
    (lo - pad)..(hi + pad)
}

fn draw_legend(area: &Area, legend: &Legend) -> Result<(), Failure> {
    for (i, (label, color)) in legend.entries.iter().enumerate() {
        let y = 40 + 24 * i as i32;
        area.draw(&PathElement::new(
            vec![(10, y), (40, y)],
            color.stroke_width(3),
        ))?;
        area.draw(&Text::new(
            label.to_string(),
            (48, y - 8),
            (FONT, 16).into_font(),
        ))?;
    }
    Ok(())
}

/// Draws the plot to `path`; `failures` are the times (s) of failed checks.
fn draw(path: &Path, title: &str, samples: &Samples, failures: &[f64]) -> Result<(), RecordError> {
    draw_inner(path, title, samples, failures).map_err(|e| RecordError::Plot {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

/// One signal as measured against its prediction: the SVG `harness conform` writes per
/// signal, with the band (prediction ± `band`) the residual must stay in.
#[derive(Debug, Clone, Copy)]
pub struct ResidualPlot<'a> {
    /// Title over the plot (`ServoStatus.Stroke_mm — bench.log`).
    pub title: &'a str,
    /// Unit of the values, for the axis.
    pub unit: &'a str,
    /// Measured (time s, value), in time order.
    pub measured: &'a [(f64, f64)],
    /// Predicted (time s, value), in time order.
    pub predicted: &'a [(f64, f64)],
    /// measured − predicted (time s, value), drawn below within ±`band`.
    pub residual: &'a [(f64, f64)],
    /// Half-width of the band around the prediction.
    pub band: f64,
}

const MEASURED_COLOR: RGBColor = RGBColor(31, 119, 180);
const PREDICTED_COLOR: RGBColor = RGBColor(255, 127, 14);
const BAND_COLOR: RGBColor = RGBColor(255, 220, 180);

/// Draws `plot` to `path`: the measured and predicted lines over the band.
///
/// # Errors
/// [`RecordError::Plot`] naming the file.
pub fn draw_residual(path: &Path, plot: &ResidualPlot<'_>) -> Result<(), RecordError> {
    draw_residual_inner(path, plot).map_err(|e| RecordError::Plot {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

/// The residual over time, the band ±`band` shaded around zero.
fn draw_residual_row(
    area: &Area,
    p: &ResidualPlot<'_>,
    t: std::ops::Range<f64>,
) -> Result<(), Failure> {
    let (plot_area, _) = area.split_horizontally(WIDTH_PX - LEGEND_PX);
    let y = range(p.residual.iter().map(|s| s.1).chain([-p.band, p.band]));
    let mut chart = ChartBuilder::on(&plot_area)
        .caption("residual: measured − predicted", (FONT, 16))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(t.clone(), y)?;
    draw_mesh(&mut chart, p.unit)?;
    let band = vec![
        (t.start, -p.band),
        (t.end, -p.band),
        (t.end, p.band),
        (t.start, p.band),
    ];
    chart.draw_series(std::iter::once(Polygon::new(band, BAND_COLOR.filled())))?;
    let tol = THIN_FRACTION * (chart.y_range().end - chart.y_range().start);
    chart.draw_series(LineSeries::new(
        thin(p.residual.iter().copied(), tol),
        MEASURED_COLOR.stroke_width(1),
    ))?;
    Ok(())
}

fn draw_residual_inner(path: &Path, p: &ResidualPlot<'_>) -> Result<(), Failure> {
    let root = SVGBackend::new(path, (WIDTH_PX, 2 * ROW_PX + 60)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(p.title, (FONT, 22))?;
    let all = || p.measured.iter().chain(p.predicted);
    let t0 = all().map(|s| s.0).fold(f64::INFINITY, f64::min);
    let t1 = all().map(|s| s.0).fold(f64::NEG_INFINITY, f64::max);
    if t0.partial_cmp(&t1) != Some(std::cmp::Ordering::Less) {
        root.draw(&Text::new("no samples", (40, 40), (FONT, 20).into_font()))?;
        root.present()?;
        return Ok(());
    }
    let y = range(
        all().map(|s| s.1).chain(
            p.predicted
                .iter()
                .flat_map(|s| [s.1 - p.band, s.1 + p.band]),
        ),
    );
    let (values, residuals) = root.split_vertically(ROW_PX);
    let (plot_area, legend_area) = values.split_horizontally(WIDTH_PX - LEGEND_PX);
    draw_residual_row(&residuals, p, t0..t1)?;
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, y)?;
    draw_mesh(&mut chart, p.unit)?;
    let tol = THIN_FRACTION * (chart.y_range().end - chart.y_range().start);
    let upper = thin(p.predicted.iter().map(|&(t, v)| (t, v + p.band)), tol);
    let lower = thin(p.predicted.iter().map(|&(t, v)| (t, v - p.band)), tol);
    let band: Vec<(f64, f64)> = upper.into_iter().chain(lower.into_iter().rev()).collect();
    chart.draw_series(std::iter::once(Polygon::new(band, BAND_COLOR.filled())))?;
    for (line, color) in [(p.predicted, PREDICTED_COLOR), (p.measured, MEASURED_COLOR)] {
        chart.draw_series(LineSeries::new(
            thin(line.iter().copied(), tol),
            color.stroke_width(2),
        ))?;
    }
    let band_label = format!("prediction ± {}", p.band);
    let legend = Legend {
        entries: vec![
            ("measured", MEASURED_COLOR),
            ("predicted (twin)", PREDICTED_COLOR),
            (band_label.as_str(), BAND_COLOR),
        ],
    };
    draw_legend(&legend_area, &legend)?;
    root.present()?;
    Ok(())
}

fn draw_inner(
    path: &Path,
    title: &str,
    samples: &Samples,
    failures: &[f64],
) -> Result<(), Failure> {
    let s = &samples.kept;
    let with_forces = s.iter().any(|p| p.force_n.is_some());
    let n_rows = if with_forces { 5 } else { 4 };
    let root = SVGBackend::new(path, (WIDTH_PX, ROW_PX * n_rows as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, (FONT, 26))?;
    if s.is_empty() {
        root.draw(&Text::new(
            "no poses were recorded",
            (40, 40),
            (FONT, 20).into_font(),
        ))?;
        root.present()?;
        return Ok(());
    }
    let t0 = s[0].t_s;
    let t = t0..s[s.len() - 1].t_s.max(t0 + 1e-3);
    let rows = root.split_evenly((n_rows, 1));

    for (f, finger) in ["middle", "left", "right"].iter().enumerate() {
        let (plot_area, legend_area) = rows[f].split_horizontally(WIDTH_PX - LEGEND_PX);
        let with_gear = f > 0;
        let y = range(s.iter().flat_map(|p| {
            let gear = if with_gear { Some(p.gear_deg) } else { None };
            p.theta_deg[f].into_iter().chain(gear)
        }));
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(format!("{finger} finger"), (FONT, 18))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(t.clone(), y.clone())?;
        draw_mesh(&mut chart, "angle (deg)")?;
        let mut legend = Legend {
            entries: Vec::new(),
        };
        let tol = (y.end - y.start) * THIN_FRACTION;
        for (j, label) in ["θ1 (deg)", "θ2 (deg)", "θ3 (deg)"].iter().enumerate() {
            chart.draw_series(LineSeries::new(
                thin(s.iter().map(|p| (p.t_s, p.theta_deg[f][j])), tol),
                JOINT_COLORS[j].stroke_width(2),
            ))?;
            legend.entries.push((label, JOINT_COLORS[j]));
        }
        if with_gear {
            chart.draw_series(LineSeries::new(
                thin(s.iter().map(|p| (p.t_s, p.gear_deg)), tol),
                GEAR_COLOR.stroke_width(1),
            ))?;
            legend.entries.push(("gear γ (deg)", GEAR_COLOR));
        }
        draw_failures(&mut chart, failures, &y)?;
        if !failures.is_empty() {
            legend.entries.push((FAIL_LABEL, FAIL_COLOR));
        }
        draw_legend(&legend_area, &legend)?;
    }

    let (plot_area, legend_area) = rows[3].split_horizontally(WIDTH_PX - LEGEND_PX);
    let stroke = range(s.iter().map(|p| p.stroke_mm));
    let depth = range(s.iter().map(|p| p.depth_mm));
    let mut chart = ChartBuilder::on(&plot_area)
        .caption("servo stroke and stage depth", (FONT, 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .right_y_label_area_size(70)
        .build_cartesian_2d(t.clone(), stroke.clone())?
        .set_secondary_coord(t.clone(), depth.clone());
    draw_mesh(&mut chart, "stroke (mm)")?;
    chart
        .configure_secondary_axes()
        .y_desc("depth (mm)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()?;
    chart.draw_series(LineSeries::new(
        thin(
            s.iter().map(|p| (p.t_s, p.stroke_mm)),
            (stroke.end - stroke.start) * THIN_FRACTION,
        ),
        STROKE_COLOR.stroke_width(2),
    ))?;
    chart.draw_secondary_series(LineSeries::new(
        thin(
            s.iter().map(|p| (p.t_s, p.depth_mm)),
            (depth.end - depth.start) * THIN_FRACTION,
        ),
        DEPTH_COLOR.stroke_width(2),
    ))?;
    draw_failures(&mut chart, failures, &stroke)?;
    let mut legend = Legend {
        entries: vec![
            ("stroke (mm, left)", STROKE_COLOR),
            ("depth (mm, right)", DEPTH_COLOR),
        ],
    };
    if !failures.is_empty() {
        legend.entries.push((FAIL_LABEL, FAIL_COLOR));
    }
    draw_legend(&legend_area, &legend)?;
    if with_forces {
        draw_forces(&rows[4], &t, s, failures)?;
    }
    root.present()?;
    Ok(())
}

/// The force row: grip and per-finger contact forces of the samples that have them.
fn draw_forces(
    row: &Area,
    t: &std::ops::Range<f64>,
    s: &[Sample],
    failures: &[f64],
) -> Result<(), Failure> {
    let (plot_area, legend_area) = row.split_horizontally(WIDTH_PX - LEGEND_PX);
    let forces = || s.iter().filter_map(|p| Some((p.t_s, p.force_n?)));
    // Forces are ≥ 0: the axis starts just below 0.
    let top = range(forces().flat_map(|(_, f)| f).chain([0.0])).end;
    let y = -0.03 * top..top;
    let mut chart = ChartBuilder::on(&plot_area)
        .caption("grip and contact forces on the viscera", (FONT, 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(t.clone(), y.clone())?;
    draw_mesh(&mut chart, "force (N)")?;
    let tol = (y.end - y.start) * THIN_FRACTION;
    let finger = |(r, g, b)| RGBColor(r, g, b);
    let series = [
        ("grip (N)", GRIP_COLOR, 3),
        ("middle (N)", finger(FINGER_RGB[0]), 2),
        ("left (N)", finger(FINGER_RGB[1]), 2),
        ("right (N)", finger(FINGER_RGB[2]), 2),
    ];
    let mut legend = Legend {
        entries: Vec::new(),
    };
    for (i, (label, color, width)) in series.into_iter().enumerate() {
        chart.draw_series(LineSeries::new(
            thin(forces().map(|(t, f)| (t, f[i])), tol),
            color.stroke_width(width),
        ))?;
        legend.entries.push((label, color));
    }
    draw_failures(&mut chart, failures, &y)?;
    if !failures.is_empty() {
        legend.entries.push((FAIL_LABEL, FAIL_COLOR));
    }
    draw_legend(&legend_area, &legend)
}

#[cfg(test)]
mod tests {
    use super::thin;
    use proptest::prelude::*;

    /// The polyline's value at `x` (linear between its vertices; at a repeated `x`, the
    /// nearer of the two values).
    fn at(line: &[(f64, f64)], x: f64, y: f64) -> f64 {
        line.windows(2)
            .filter(|w| w[0].0 <= x && x <= w[1].0)
            .map(|w| {
                if w[1].0 == w[0].0 {
                    if (w[0].1 - y).abs() < (w[1].1 - y).abs() {
                        w[0].1
                    } else {
                        w[1].1
                    }
                } else {
                    w[0].1 + (w[1].1 - w[0].1) * (x - w[0].0) / (w[1].0 - w[0].0)
                }
            })
            .min_by(|a, b| (a - y).abs().total_cmp(&(b - y).abs()))
            .unwrap_or(line[0].1)
    }

    proptest! {
        /// Every point is within `tol` of the thinned line, which keeps the ends and
        /// never adds an `x`.
        #[test]
        fn thinned_lines_stay_within_tolerance(
            steps in proptest::collection::vec((0.001f64..0.02, -3.0f64..3.0, 0u8..4), 1..300),
            tol in 0.01f64..1.0,
        ) {
            let mut pts = Vec::new();
            let (mut x, mut y) = (0.0, 0.0);
            for (dx, dy, kind) in steps {
                x += dx;
                // Flat stretches, ramps and jumps.
                y = match kind { 0 => y, 1 => y + dy * 0.1, 2 => y + dy, _ => dy };
                pts.push((x, y));
            }
            let line = thin(pts.iter().copied(), tol);
            prop_assert_eq!(line.first(), pts.first());
            prop_assert_eq!(line.last(), pts.last());
            for &(x, y) in &pts {
                let off = (at(&line, x, y) - y).abs();
                prop_assert!(off <= tol * (1.0 + 1e-9) + 1e-12, "{x}: {y} is {off} off (tol {tol})");
            }
            prop_assert!(line.windows(2).all(|w| w[0].0 <= w[1].0));
            prop_assert!(line.iter().all(|p| pts.iter().any(|q| q.0 == p.0)));
        }
    }

    #[test]
    fn flat_and_straight_stretches_become_one_segment() {
        let flat: Vec<_> = (0..100)
            .map(|i| (f64::from(i), 5.0 + 0.01 * f64::from(i % 2)))
            .collect();
        assert_eq!(thin(flat.iter().copied(), 0.1).len(), 2);
        let ramp: Vec<_> = (0..100)
            .map(|i| (f64::from(i), 2.0 * f64::from(i)))
            .collect();
        assert_eq!(thin(ramp.iter().copied(), 0.1), [(0.0, 0.0), (99.0, 198.0)]);
        // A corner is kept.
        let corner: Vec<_> = (0..100)
            .map(|i| (f64::from(i), f64::from(i.max(50))))
            .collect();
        assert_eq!(thin(corner.iter().copied(), 0.1).len(), 3);
        assert!(thin(std::iter::empty(), 0.1).is_empty());
        assert_eq!(thin([(1.0, f64::NAN), (2.0, 3.0)], 0.1).len(), 2);
    }
}
