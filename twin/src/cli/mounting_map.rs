//! The map of `twin model mountings --svg`: for each side-finger spacing a panel of the
//! 14 Table 2 groups against the mounting radius, each cell marked as interfering, clear,
//! or the clear group that closes the hand the tightest there.

use std::path::Path;

use plotters::prelude::*;

use crate::model::analysis::{MountingResult, TABLE2_GROUPS_DEG};

const PANEL_W: u32 = 900;
const PANEL_H: u32 = 340;
const INTERFERES: RGBColor = RGBColor(240, 190, 190);
const CLEAR: RGBColor = RGBColor(205, 205, 205);
const BEST: RGBColor = RGBColor(40, 150, 70);

/// Draws `results` (of [`crate::model::analysis::mounting_study`]) to the SVG `path`.
pub fn draw(
    path: &Path,
    results: &[MountingResult],
    spacings: &[f64],
) -> Result<(), Box<dyn std::error::Error>> {
    let root =
        SVGBackend::new(path, (PANEL_W, PANEL_H * spacings.len() as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    for (panel, &spacing) in root.split_evenly((spacings.len(), 1)).iter().zip(spacings) {
        let rows: Vec<&MountingResult> = results
            .iter()
            .filter(|r| r.side_spacing_deg == spacing)
            .collect();
        let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
            continue;
        };
        let step = if rows.len() > 1 {
            (last.radius_mm - first.radius_mm) / (rows.len() - 1) as f64
        } else {
            1.0
        };
        let (lo, hi) = (first.radius_mm - step / 2.0, last.radius_mm + step / 2.0);
        let groups = TABLE2_GROUPS_DEG.len() as f64;
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("Table 2 groups against the mounting radius, side fingers at ±{spacing}°"),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(lo..hi, 0.5..groups + 0.5)?;
        chart
            .configure_mesh()
            .x_desc("mounting radius, mm")
            .y_desc("group")
            .y_labels(14)
            .y_label_formatter(&|g| format!("{g:.0}"))
            .disable_mesh()
            .draw()?;
        for g in 1..=TABLE2_GROUPS_DEG.len() {
            // One rectangle per run of radii with the same verdict.
            let colour = |r: &MountingResult| {
                if r.best_group == Some(g) {
                    BEST
                } else if r.clear_groups.contains(&g) {
                    CLEAR
                } else {
                    INTERFERES
                }
            };
            let mut start = 0;
            for i in 1..=rows.len() {
                if i < rows.len() && colour(rows[i]) == colour(rows[start]) {
                    continue;
                }
                let (x0, x1) = (
                    rows[start].radius_mm - step / 2.0,
                    rows[i - 1].radius_mm + step / 2.0,
                );
                let y = g as f64;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, y - 0.45), (x1, y + 0.45)],
                    colour(rows[start]).filled(),
                )))?;
                start = i;
            }
        }
        for (label, colour) in [
            ("interferes", INTERFERES),
            ("clear", CLEAR),
            ("best clear", BEST),
        ] {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(lo, 0.0), (lo, 0.0)],
                    colour.filled(),
                )))?
                .label(label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}
