//! What `harness conform` leaves behind per log: an MCAP with the measured signals on
//! `/can/<Message>` and the twin's beside them on `/twin/<Message>`, a verdict per signal,
//! and an SVG per signal with the band the residual had to stay in.

use std::path::{Path, PathBuf};

use recorder::{Recording, RecordingMeta, ResidualPlot, RunEnd, Subject, Verdict};
use transport::{Direction, TimedFrame};

use super::compare::{self, SignalResult};
use super::{ConformReport, Replayed, replay};
use crate::scenario::model::ConformSignal;
use crate::suite::Job;

/// Where a log's outputs go: `<out>/<log's name up to its first dot>/`
/// (`bench-1.candump.log` → `<out>/bench-1/`).
pub fn dir_for(out: &Path, log: &Path) -> PathBuf {
    let name = log
        .file_name()
        .map_or_else(|| "log".to_owned(), |n| n.to_string_lossy().into_owned());
    let stem = name
        .split('.')
        .next()
        .filter(|s| !s.is_empty())
        .unwrap_or("log");
    out.join(recorder::file_stem(stem))
}

/// Writes the MCAP (`<dir>/<scenario>.mcap`, with its candump log of the measured
/// frames) and one SVG per compared signal (`<dir>/<Message.Signal>.svg`).
///
/// # Errors
/// The first file that could not be written.
pub fn write(
    dir: &Path,
    job: &Job,
    seed: u64,
    replayed: &Replayed,
    report: &ConformReport,
) -> Result<PathBuf, recorder::RecordError> {
    let meta = RecordingMeta {
        scenario_name: job.scenario.name.clone(),
        scenario_path: job.path.display().to_string(),
        scenario_yaml: job.scenario.text.clone(),
        seed,
        target: "conform: bench log against the twin".to_owned(),
        harness_version: env!("CARGO_PKG_VERSION").to_owned(),
        iface: "can0".to_owned(),
    };
    let mut rec = Recording::create(dir, &meta)?;
    record_frames(&mut rec, &replayed.measured, &replayed.predicted)?;
    let end_ns = report.span.0;
    for s in &report.signals {
        rec.verdict(&Verdict {
            t_ns: end_ns,
            subject: Subject::Check(format!("conformance {}", s.signal.name())),
            passed: !s.verdict.failed(),
            message: line(s),
        })?;
    }
    rec.end_run(&RunEnd {
        t_ns: end_ns,
        outcome: report.label(),
        aborted: None,
    })?;
    let files = rec.finish()?;
    plots(dir, replayed, report)?;
    Ok(files.mcap)
}

/// Both streams, merged in time order (the twin's after the log's at one instant).
fn record_frames(
    rec: &mut Recording,
    measured: &[TimedFrame],
    predicted: &[TimedFrame],
) -> Result<(), recorder::RecordError> {
    let (mut i, mut j) = (0, 0);
    while i < measured.len() || j < predicted.len() {
        let take_measured = match (measured.get(i), predicted.get(j)) {
            (Some(m), Some(p)) => m.at <= p.at,
            (m, _) => m.is_some(),
        };
        if take_measured {
            let f = &measured[i];
            rec.frame(f.at.0, f.dir == Direction::Tx, &f.frame)?;
            i += 1;
        } else {
            let f = &predicted[j];
            rec.predicted(f.at.0, &f.frame)?;
            j += 1;
        }
    }
    Ok(())
}

/// A signal's figures in one line.
pub fn line(s: &SignalResult) -> String {
    let verdict = match &s.verdict {
        compare::Verdict::Pass => "ok".to_owned(),
        compare::Verdict::Fail(why) => why.clone(),
        compare::Verdict::NotEvaluated(why) => format!("not evaluated: {why}"),
    };
    let lag = s
        .lag_ms
        .map_or_else(|| "—".to_owned(), |l| format!("{l:+.0} ms"));
    format!(
        "RMS {:.4}, p95 {:.4}, max {:.4} {} (band {}/{}/{}), lag {lag}: {verdict}",
        s.rms, s.p95, s.max, s.signal.signal.unit, s.band.rms, s.band.p95, s.band.max
    )
}

fn plots(
    dir: &Path,
    replayed: &Replayed,
    report: &ConformReport,
) -> Result<(), recorder::RecordError> {
    let measured = replay::traces(&replayed.measured);
    let predicted = replay::traces(&replayed.predicted);
    let seconds = |t: &[(hil_time::TimeNs, f64)]| -> Vec<(f64, f64)> {
        t.iter().map(|(at, v)| (at.as_secs_f64(), *v)).collect()
    };
    for (i, s) in ConformSignal::all().iter().enumerate() {
        let Some(result) = report.signals.get(i).filter(|r| r.points > 0) else {
            continue;
        };
        let title = format!("{} — {}", s.name(), line(result));
        recorder::draw_residual(
            &dir.join(format!("{}.svg", s.name())),
            &ResidualPlot {
                title: &title,
                unit: s.signal.unit,
                measured: &seconds(&measured.signals[i]),
                predicted: &seconds(&predicted.signals[i]),
                band: result.band.max,
            },
        )?;
    }
    Ok(())
}
