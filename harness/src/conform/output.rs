//! What `harness conform` leaves behind per log: an MCAP with the measured signals on
//! `/can/<Message>` and the twin's beside them on `/twin/<Message>`, the measured pose
//! (`/joints`, the 3D view), a verdict per signal, and an SVG per signal with the band the
//! residual had to stay in.

use std::path::{Path, PathBuf};

use recorder::ResidualPlot;
use transport::{Direction, TimedFrame};

use super::compare::{self, SignalResult};
use super::{ConformReport, Replayed, replay};
use crate::observe::Observed;
use crate::record::Recorder;
use crate::runner::Sink;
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
/// frames and the plot of the measured pose) through the runner's recorder, and one SVG
/// per compared signal (`<dir>/<Message.Signal>.svg`).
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
    let target = "conform: bench log against the twin";
    let mut rec = Recorder::create(dir, job, seed, target, "can0")?;
    record_frames(&mut rec, &replayed.measured, &replayed.predicted);
    let end = hil_time::TimeNs(report.span.0);
    for s in &report.signals {
        let subject = format!("conformance {}", s.signal.name());
        rec.verdict_on(end, subject, !s.verdict.failed(), line(s));
    }
    let files = rec.finish_as(&report.label())?;
    plots(dir, replayed, report)?;
    Ok(files.mcap)
}

/// Both streams, merged in time order (the twin's after the log's at one instant), and
/// the measured pose whenever it moved, as a run records it.
fn record_frames(rec: &mut Recorder, measured: &[TimedFrame], predicted: &[TimedFrame]) {
    let mut observed = Observed::default();
    let mut last_pose = None;
    let (mut i, mut j) = (0, 0);
    while i < measured.len() || j < predicted.len() {
        let take_measured = match (measured.get(i), predicted.get(j)) {
            (Some(m), Some(p)) => m.at <= p.at,
            (m, _) => m.is_some(),
        };
        if !take_measured {
            rec.predicted(&predicted[j]);
            j += 1;
            continue;
        }
        let f = &measured[i];
        i += 1;
        rec.frame(f);
        if f.dir == Direction::Rx
            && let Ok(d) = can_protocol::decode(&f.frame)
        {
            observed.update(&d.message);
            let pose = (
                observed.theta_deg,
                observed.servo.position,
                observed.gear.position,
                observed.stage.position,
            );
            if observed.theta_seen.iter().all(|s| *s) && last_pose != Some(pose) {
                last_pose = Some(pose);
                rec.sample(f.at, &observed);
            }
        }
    }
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
        let (m, p) = (&measured.signals[i], &predicted.signals[i]);
        let mut cursor = 0;
        let residual: Vec<(f64, f64)> = m
            .iter()
            .filter_map(|&(t, v)| {
                let predicted = super::compare::value_at(p, t, &mut cursor)?;
                Some((t.as_secs_f64(), v - predicted))
            })
            .collect();
        recorder::draw_residual(
            &dir.join(format!("{}.svg", s.name())),
            &ResidualPlot {
                title: &title,
                unit: s.signal.unit,
                measured: &seconds(m),
                predicted: &seconds(p),
                residual: &residual,
                band: result.band.max,
            },
        )?;
    }
    Ok(())
}
