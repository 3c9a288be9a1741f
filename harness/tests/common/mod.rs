//! What the scenario error tests share.

use harness::scenario::ScenarioError;
use miette::{GraphicalReportHandler, GraphicalTheme};

/// The error as the CLI renders it (no colour, 120 columns).
pub fn render(e: &ScenarioError) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(120)
        .render_report(&mut out, e)
        .expect("rendering to a String cannot fail");
    out
}
