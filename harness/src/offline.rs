//! `harness check`: a scenario's whole-run checks re-run on a recorded log — a candump log
//! (from this harness, `candump -L` on a bench, or python-can) or an MCAP recording.
//!
//! Only the frames are needed, so bench logs work too. An MCAP recording of this harness
//! also holds the step timeline (the step verdicts on `/verdicts`), so step-level check
//! overrides apply where each step ran; a candump log has none, and the report lists the
//! steps whose overrides were left out. The steps' own expectations are not re-checked;
//! the scenario's outcome follows its `expected_failure` as a run's does
//! ([`OfflineReport::outcome`]).

use std::path::{Path, PathBuf};

use can_protocol::{CanFrame, catalog};
use embedded_can::Frame;
use hil_time::TimeNs;
use transport::{Direction, TimedFrame};

use crate::checks::{BusCounters, CheckOutcome};
use crate::frame_path::FramePath;
use crate::runner::Outcome;
use crate::scenario::model::{Checks, Scenario};

/// Why a log could not be checked.
#[derive(Debug, thiserror::Error)]
pub enum OfflineError {
    /// The log could not be read.
    #[error(transparent)]
    Read(#[from] recorder::RecordError),
    /// The log holds no frames.
    #[error("{0}: the log holds no CAN frames")]
    Empty(PathBuf),
}

/// The result of an offline check.
#[derive(Debug, Clone)]
pub struct OfflineReport {
    /// Each whole-run check's verdict.
    pub checks: Vec<CheckOutcome>,
    /// What the log carried.
    pub counters: BusCounters,
    /// Frames read.
    pub frames: usize,
    /// Time span of the log (up to the harness's stop).
    pub span: hil_time::DurationNs,
    /// Steps whose check overrides were not applied (index, kind).
    pub overrides_skipped: Vec<(usize, &'static str)>,
}

impl OfflineReport {
    /// Whether any check failed.
    pub fn failed(&self) -> bool {
        self.checks.iter().any(CheckOutcome::failed)
    }

    /// The scenario's outcome on this log: as a run's, from the checks (a negative
    /// scenario passes when its expected check failed, for the expected signal).
    pub fn outcome(&self, scenario: &Scenario) -> (Outcome, String) {
        crate::runner::checks_outcome(scenario, &self.checks)
    }
}

/// Reads `path` (`.mcap`, else candump) and re-runs the scenario's checks on it.
pub fn check_log(path: &Path, scenario: &Scenario) -> Result<OfflineReport, OfflineError> {
    let is_mcap = path.extension().is_some_and(|e| e == "mcap");
    let (frames, timeline): (Vec<(u64, CanFrame)>, Option<Timeline>) = if is_mcap {
        let frames = recorder::read_mcap_frames(path)?
            .into_iter()
            .map(|(t, _, f)| (t, f))
            .collect();
        (
            frames,
            Some(step_timeline(&recorder::read_mcap_verdicts(path)?)),
        )
    } else {
        (
            recorder::read_candump(path)?
                .into_iter()
                .map(|(t, _, f)| (t, f))
                .collect(),
            None,
        )
    };
    if frames.is_empty() {
        return Err(OfflineError::Empty(path.to_owned()));
    }
    Ok(check_frames(&frames, scenario, timeline.as_deref()))
}

/// When each step ended (time, step index), in time order.
type Timeline = Vec<(u64, usize)>;

/// When each step ended, from the runner's step verdicts, in time order.
fn step_timeline(verdicts: &[recorder::Verdict]) -> Timeline {
    let mut ends: Timeline = verdicts
        .iter()
        .filter_map(|v| Some((v.t_ns, v.subject.step_index()?)))
        .collect();
    ends.sort_unstable();
    ends
}

/// The harness sent it if the DBC says the harness sends that ID.
fn direction(frame: &CanFrame) -> Direction {
    let sent_by_harness = u16::try_from(frame.raw_id())
        .ok()
        .filter(|_| !frame.is_extended())
        .and_then(catalog::message)
        .is_some_and(|m| m.sender == "Harness");
    if sent_by_harness {
        Direction::Tx
    } else {
        Direction::Rx
    }
}

/// Re-runs the checks on timestamped frames. With a `timeline` (step index and the time it
/// ended, on the frames' clock) each frame is checked with the checks of the step it fell
/// in; without one, with the whole-run checks. Frames with the same timestamp are one
/// tick; the checks cover the log until the harness stopped the machine, as in a run.
pub fn check_frames(
    frames: &[(u64, CanFrame)],
    scenario: &Scenario,
    timeline: Option<&[(u64, usize)]>,
) -> OfflineReport {
    let t0 = frames.first().map_or(0, |f| f.0);
    let checks_at = |t: u64| -> &Checks {
        timeline
            .and_then(|tl| tl.iter().find(|(end, _)| *end >= t))
            .and_then(|(_, i)| scenario.steps.get(*i))
            .map_or(&scenario.checks, |s| &s.checks)
    };
    let mut path = FramePath::new(scenario);
    let mut end = TimeNs(frames.last().map_or(0, |f| f.0) - t0);
    for tick in frames.chunk_by(|a, b| a.0 == b.0) {
        let t = tick[0].0;
        let checks = checks_at(t);
        for &(_, frame) in tick {
            let tf = TimedFrame {
                at: TimeNs(t - t0),
                dir: direction(&frame),
                frame,
            };
            path.on_frame(&tf, checks);
        }
        path.end_tick(TimeNs(t - t0), None, checks);
        if let Some(stop) = path.stopped_at() {
            end = stop;
            break;
        }
    }
    let (checks, counters) = path.finish(end, &scenario.checks, 0);
    let overrides_skipped = match timeline {
        Some(_) => Vec::new(),
        None => scenario
            .steps
            .iter()
            .filter(|s| s.checks != scenario.checks)
            .map(|s| (s.index, s.kind.name()))
            .collect(),
    };
    OfflineReport {
        checks,
        counters,
        frames: frames.len(),
        span: end.since_start(),
        overrides_skipped,
    }
}
