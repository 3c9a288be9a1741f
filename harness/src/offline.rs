//! `harness check`: a scenario's whole-run checks re-run on a recorded log — a candump log
//! (from this harness, `candump -L` on a bench, or python-can) or an MCAP recording.
//!
//! Only the frames are needed, so bench logs work too. An MCAP recording of this harness
//! also holds the step timeline (the step verdicts on `/verdicts`), so step-level check
//! overrides apply where each step ran; a candump log has none, and the report lists the
//! steps whose overrides were left out. The steps' own expectations are not re-checked;
//! the scenario's outcome follows its `expected_failure` as a run's does
//! ([`OfflineReport::outcome`]).
//!
//! A log is streamed through the [`FramePath`] frame by frame ([`check_frames`] takes an
//! iterator), in bounded memory whatever its size; an MCAP is read twice, first for its
//! step timeline and metadata. No verdict comes from part of a log without saying so:
//! - a damaged log (a bad CRC, a record or line that does not parse, …) is an error
//!   ([`OfflineError::Read`]) saying where;
//! - a log that ends early ([`recorder::Shortfall`]: an MCAP cut short or without its
//!   end-of-run record, a candump log cut mid-line or with `DROPCOUNT` lines) is refused
//!   ([`OfflineError::Incomplete`]) unless [`CheckOptions::allow_incomplete`]; then the
//!   report says how much was checked ([`OfflineReport::label`]);
//! - an MCAP recorded for another scenario is refused ([`OfflineError::WrongScenario`]);
//! - a log holding several runs ([`RunStart`]: time goes back, or the harness's
//!   `MasterHeartbeat` uptime restarts, as in a whole-bus log of a CI session) is refused
//!   naming where each run starts, unless [`CheckOptions::run`] picks one;
//! - a candump log of two interfaces is refused.
//!
//! What the log carries that is not classic CAN: error frames (`candump -e`) are counted
//! over the whole run, as the live transport counts them, for the bus-health check's
//! `max_error_frames`; CAN FD and CAN XL frames are foreign to this classic-CAN protocol
//! and count as malformed frames (limit `max_error_frames` too), and into the bus load as
//! classic frames of their length.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use can_protocol::messages::Messages;
use can_protocol::{CanFrame, catalog};
use embedded_can::Frame;
use hil_time::{DurationNs, TimeNs};
use recorder::{LogFrame, McapItem, Shortfall};
use transport::{Direction, TimedFrame};

use crate::checks::{BusCounters, CheckOutcome};
use crate::frame_path::FramePath;
use crate::runner::Outcome;
use crate::scenario::model::{Checks, Scenario};

/// How to check a log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CheckOptions {
    /// Check what a log that ends early holds (crash-recovered bench logs), and say so.
    pub allow_incomplete: bool,
    /// The run to check (1-based) in a log holding several.
    pub run: Option<usize>,
}

/// Where in a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogPos {
    /// A line of a candump log.
    Line(u64),
    /// A byte offset in an MCAP file.
    Byte(u64),
}

impl std::fmt::Display for LogPos {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Line(n) => write!(f, "line {n}"),
            Self::Byte(n) => write!(f, "byte {n}"),
        }
    }
}

/// Why a new run starts at a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunBreak {
    /// The log's first frame.
    First,
    /// The frame's time is before the previous frame's.
    TimeBack {
        /// The previous frame's time, ns.
        from_ns: u64,
    },
    /// The harness's `MasterHeartbeat` says it started again: its uptime went down. (The
    /// run starts at that heartbeat: what the new harness sent before it in the same tick,
    /// its first `DriveControl`, counts to the run before.)
    UptimeRestart {
        /// The previous heartbeat's uptime, ms.
        from_ms: u32,
        /// This one's.
        to_ms: u32,
    },
}

/// Where a run starts in a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunStart {
    /// Its first frame.
    pub at: LogPos,
    /// That frame's time, ns (the log's clock).
    pub t_ns: u64,
    /// Why a run starts there.
    pub why: RunBreak,
}

impl std::fmt::Display for RunStart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = self.t_ns as f64 * 1e-9;
        write!(f, "from {} at {at:.6} s", self.at)?;
        match self.why {
            RunBreak::First => Ok(()),
            RunBreak::TimeBack { from_ns } => {
                write!(f, " (time goes back from {:.6} s)", from_ns as f64 * 1e-9)
            }
            RunBreak::UptimeRestart { from_ms, to_ms } => write!(
                f,
                " (the harness's MasterHeartbeat uptime restarts: {from_ms} → {to_ms} ms)"
            ),
        }
    }
}

fn list_runs(runs: &[RunStart]) -> String {
    let runs: Vec<String> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| format!("run {} {r}", i + 1))
        .collect();
    runs.join("; ")
}

/// Why a log could not be checked.
#[derive(Debug, thiserror::Error)]
pub enum OfflineError {
    /// The log could not be read, or is damaged (where is in the message).
    #[error(transparent)]
    Read(#[from] recorder::RecordError),
    /// The log (or the run picked) holds no frames.
    #[error("{path}: the log holds no CAN frames{}", if .why.is_empty() { String::new() } else { format!(" ({})", .why) })]
    Empty {
        /// The log.
        path: PathBuf,
        /// What it lacks, if anything.
        why: String,
    },
    /// The log ends early, and incomplete logs were not allowed.
    #[error("{path} is incomplete: {}. It holds {frames} frames up to {until:.3} s; `--allow-incomplete` checks what is there (and the verdict says so)", Shortfall::list(.shortfalls))]
    Incomplete {
        /// The log.
        path: PathBuf,
        /// Frames read (of the run checked).
        frames: u64,
        /// The last one's time since the run's first, s.
        until: f64,
        /// What it lacks.
        shortfalls: Vec<Shortfall>,
    },
    /// The recording says it ran another scenario.
    #[error(
        "{path} is a recording of scenario `{recorded}`, not of `{given}` (the --scenario file's name)"
    )]
    WrongScenario {
        /// The recording.
        path: PathBuf,
        /// The scenario it names.
        recorded: String,
        /// The scenario given.
        given: String,
    },
    /// The recording does not name its scenario.
    #[error(
        "{path} does not say which scenario it recorded (no `{}` metadata with a `scenario`): not a recording of this harness",
        recorder::RUN_METADATA
    )]
    NoScenarioName {
        /// The recording.
        path: PathBuf,
    },
    /// The log holds several runs and none was picked.
    #[error("{path} holds {} runs, and one scenario's checks apply to one run: {}. Check one with `--run N`", .runs.len(), list_runs(.runs))]
    SeveralRuns {
        /// The log.
        path: PathBuf,
        /// Where each starts.
        runs: Vec<RunStart>,
    },
    /// The run picked is not in the log.
    #[error("{path} holds {} run(s), there is no run {asked}: {}", .runs.len(), list_runs(.runs))]
    NoSuchRun {
        /// The log.
        path: PathBuf,
        /// The run asked for.
        asked: usize,
        /// Where each run starts.
        runs: Vec<RunStart>,
    },
    /// A candump log of more than one interface.
    #[error(
        "{path} holds frames of two interfaces, `{first}` (from line {first_line}) and `{other}` (line {other_line}): a check is of one bus"
    )]
    SeveralBuses {
        /// The log.
        path: PathBuf,
        /// The first interface.
        first: String,
        /// Its first line.
        first_line: u64,
        /// Another.
        other: String,
        /// Its first line.
        other_line: u64,
    },
}

/// The result of an offline check.
#[derive(Debug, Clone)]
pub struct OfflineReport {
    /// Each whole-run check's verdict.
    pub checks: Vec<CheckOutcome>,
    /// What the log carried.
    pub counters: BusCounters,
    /// Frames read (of the run checked): classic, CAN FD/XL and error frames.
    pub frames: u64,
    /// Time span checked (up to the harness's stop).
    pub span: DurationNs,
    /// The last frame read, from the run's first.
    pub read_until: DurationNs,
    /// Steps whose check overrides were not applied (index, kind).
    pub overrides_skipped: Vec<(usize, &'static str)>,
    /// Error frames in the run (counted by bus health).
    pub error_frames: u64,
    /// CAN FD and CAN XL frames in the run (malformed to bus health).
    pub foreign_frames: u64,
    /// Where each run of the log starts (one entry: a log of one run).
    pub runs: Vec<RunStart>,
    /// The run checked (1-based).
    pub run: usize,
    /// What the log is known to lack: checked anyway ([`CheckOptions::allow_incomplete`]).
    pub shortfalls: Vec<Shortfall>,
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

    /// For a log that ends early: how much was checked and what is missing.
    pub fn incomplete(&self) -> Option<String> {
        (!self.shortfalls.is_empty())
            .then(|| recorder::incomplete_summary(self.frames, self.read_until.0, &self.shortfalls))
    }

    /// The verdict as reported: `PASS`, or `PASS (INCOMPLETE: 2345 frames up to 1.234 s;
    /// …)` — never a bare verdict for part of a log.
    pub fn label(&self, outcome: Outcome) -> String {
        let label = outcome.label().trim_end();
        match self.incomplete() {
            Some(what) => format!("{label} (INCOMPLETE: {what})"),
            None => label.to_owned(),
        }
    }
}

/// One frame of a log, for the offline check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogItem {
    /// Its time, ns (the log's clock).
    pub t_ns: u64,
    /// Where it is in the log.
    pub at: LogPos,
    /// The frame.
    pub frame: LogFrame,
}

/// Reads `path` (`.mcap`, else candump) and re-runs the scenario's checks on it.
///
/// # Errors
/// See [`OfflineError`]: a damaged log, one that ends early (unless allowed), of another
/// scenario, of several runs (unless one is picked) or of no frames.
pub fn check_log(
    path: &Path,
    scenario: &Scenario,
    options: &CheckOptions,
) -> Result<OfflineReport, OfflineError> {
    let (mut report, shortfalls) = read_log(path, scenario, |frames, timeline| {
        check_frames(path, frames, scenario, timeline, options.run)
    })?;
    report.shortfalls = shortfalls;
    refuse_incomplete(
        path,
        options,
        report.frames,
        report.read_until,
        &report.shortfalls,
    )?;
    Ok(report)
}

/// A log that ends early is an error unless [`CheckOptions::allow_incomplete`].
fn refuse_incomplete(
    path: &Path,
    options: &CheckOptions,
    frames: u64,
    read_until: DurationNs,
    shortfalls: &[Shortfall],
) -> Result<(), OfflineError> {
    if shortfalls.is_empty() || options.allow_incomplete {
        return Ok(());
    }
    Err(OfflineError::Incomplete {
        path: path.to_owned(),
        frames,
        until: read_until.as_secs_f64(),
        shortfalls: shortfalls.to_vec(),
    })
}

/// The frames of one run of a log, in memory, for a replay (`harness conform`, `fit`):
/// read through the same strict readers and run split as [`check_log`], with the same
/// refusals.
#[derive(Debug, Clone)]
pub struct LoggedRun {
    /// The run's frames, in log order; times as in the log.
    pub items: Vec<LogItem>,
    /// The run's first frame's time, ns (the log's clock).
    pub t0_ns: u64,
    /// Where each run of the log starts.
    pub runs: Vec<RunStart>,
    /// The run read (1-based).
    pub run: usize,
    /// What the log is known to lack (read anyway: [`CheckOptions::allow_incomplete`]).
    pub shortfalls: Vec<Shortfall>,
}

impl LoggedRun {
    /// The run's CAN frames with their direction (from the DBC sender, as [`check_log`]
    /// infers it) and their time since the run's first frame.
    pub fn frames(&self) -> impl Iterator<Item = TimedFrame> + '_ {
        self.items.iter().filter_map(|item| match item.frame {
            LogFrame::Can(frame) => Some(TimedFrame {
                at: TimeNs(item.t_ns.saturating_sub(self.t0_ns)),
                dir: direction(&frame),
                frame,
            }),
            _ => None,
        })
    }

    /// The last frame's time since the first.
    pub fn span(&self) -> DurationNs {
        let last = self.items.last().map_or(self.t0_ns, |i| i.t_ns);
        DurationNs(last.saturating_sub(self.t0_ns))
    }

    /// For a log that ends early: how much was read and what is missing.
    pub fn incomplete(&self) -> Option<String> {
        (!self.shortfalls.is_empty()).then(|| {
            let frames = self.items.len() as u64;
            recorder::incomplete_summary(frames, self.span().0, &self.shortfalls)
        })
    }
}

/// Reads one run of `path` (`.mcap`, else candump) into memory, refusing what
/// [`check_log`] refuses: damage, another scenario's recording, several runs without
/// [`CheckOptions::run`], no frames, and an early end without
/// [`CheckOptions::allow_incomplete`].
///
/// # Errors
/// See [`OfflineError`].
pub fn read_run(
    path: &Path,
    scenario: &Scenario,
    options: &CheckOptions,
) -> Result<LoggedRun, OfflineError> {
    let (mut run, shortfalls) = read_log(path, scenario, |frames, _| {
        collect_run(path, frames, options.run)
    })?;
    run.shortfalls = shortfalls;
    let frames = run.items.len() as u64;
    refuse_incomplete(path, options, frames, run.span(), &run.shortfalls)?;
    Ok(run)
}

/// A log's frames as its reader yields them.
type Frames<'a> = &'a mut dyn Iterator<Item = Result<LogItem, OfflineError>>;

/// The frames of `path` through `consume`, with the step timeline of an MCAP; what the log
/// lacks is returned beside `consume`'s result (an empty log's error says it too).
fn read_log<R>(
    path: &Path,
    scenario: &Scenario,
    consume: impl FnOnce(Frames<'_>, Option<&[(u64, usize)]>) -> Result<R, OfflineError>,
) -> Result<(R, Vec<Shortfall>), OfflineError> {
    if path.extension().is_some_and(|e| e == "mcap") {
        read_mcap(path, scenario, consume)
    } else {
        read_candump(path, consume)
    }
}

fn read_mcap<R>(
    path: &Path,
    scenario: &Scenario,
    consume: impl FnOnce(Frames<'_>, Option<&[(u64, usize)]>) -> Result<R, OfflineError>,
) -> Result<(R, Vec<Shortfall>), OfflineError> {
    let scan = recorder::scan_mcap(path)?;
    if scan.frame_count == 0 {
        return Err(OfflineError::Empty {
            path: path.to_owned(),
            why: Shortfall::list(&scan.shortfalls),
        });
    }
    match scan.scenario_name() {
        None => {
            return Err(OfflineError::NoScenarioName {
                path: path.to_owned(),
            });
        }
        Some(name) if name != scenario.name => {
            return Err(OfflineError::WrongScenario {
                path: path.to_owned(),
                recorded: name.to_owned(),
                given: scenario.name.clone(),
            });
        }
        Some(_) => {}
    }
    let timeline = step_timeline(&scan.verdicts);
    let mut frames = recorder::McapReader::open(path)?.filter_map(|item| match item {
        Ok(McapItem::Frame(f)) => Some(Ok(LogItem {
            t_ns: f.t_ns,
            at: LogPos::Byte(f.offset),
            frame: LogFrame::Can(f.frame),
        })),
        Ok(_) => None,
        Err(e) => Some(Err(e.into())),
    });
    let consumed = consume(&mut frames, Some(&timeline))?;
    Ok((consumed, scan.shortfalls))
}

fn read_candump<R>(
    path: &Path,
    consume: impl FnOnce(Frames<'_>, Option<&[(u64, usize)]>) -> Result<R, OfflineError>,
) -> Result<(R, Vec<Shortfall>), OfflineError> {
    let mut reader = recorder::CandumpReader::open(path)?;
    let mut bus: Option<(Arc<str>, u64)> = None;
    let mut frames = (&mut reader).map(|line| {
        let line = line?;
        match &bus {
            None => bus = Some((Arc::clone(&line.iface), line.line)),
            Some((first, first_line)) if **first != *line.iface => {
                return Err(OfflineError::SeveralBuses {
                    path: path.to_owned(),
                    first: first.to_string(),
                    first_line: *first_line,
                    other: line.iface.to_string(),
                    other_line: line.line,
                });
            }
            Some(_) => {}
        }
        Ok(LogItem {
            t_ns: line.t_ns,
            at: LogPos::Line(line.line),
            frame: line.frame,
        })
    });
    let consumed = consume(&mut frames, None);
    let shortfalls = reader.shortfalls().to_vec();
    match consumed {
        Err(OfflineError::Empty { path, .. }) => Err(OfflineError::Empty {
            path,
            why: Shortfall::list(&shortfalls),
        }),
        Err(e) => Err(e),
        Ok(consumed) => Ok((consumed, shortfalls)),
    }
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

/// Splits a log into runs, frame by frame.
#[derive(Debug, Default)]
struct Runs {
    starts: Vec<RunStart>,
    last_t: Option<u64>,
    last_uptime: Option<u32>,
}

impl Runs {
    /// The run (1-based) `item` belongs to.
    fn observe(&mut self, item: &LogItem) -> usize {
        let uptime = match item.frame {
            LogFrame::Can(f) if f.raw_id() == 0x100 && !f.is_extended() => {
                match can_protocol::decode(&f) {
                    Ok(d) => match d.message {
                        Messages::MasterHeartbeat(m) => Some(m.uptime_ms()),
                        _ => None,
                    },
                    Err(_) => None,
                }
            }
            _ => None,
        };
        let why = match (self.last_t, self.last_uptime, uptime) {
            (None, ..) => Some(RunBreak::First),
            (Some(from_ns), ..) if item.t_ns < from_ns => Some(RunBreak::TimeBack { from_ns }),
            (_, Some(from_ms), Some(to_ms)) if to_ms < from_ms => {
                Some(RunBreak::UptimeRestart { from_ms, to_ms })
            }
            _ => None,
        };
        if let Some(why) = why {
            self.starts.push(RunStart {
                at: item.at,
                t_ns: item.t_ns,
                why,
            });
            self.last_uptime = None;
        }
        self.last_t = Some(item.t_ns);
        if uptime.is_some() {
            self.last_uptime = uptime;
        }
        self.starts.len()
    }
}

/// The check of one run, fed frame by frame.
struct Checker<'a> {
    scenario: &'a Scenario,
    timeline: Option<&'a [(u64, usize)]>,
    path: FramePath,
    checks: &'a Checks,
    /// The run's first frame's time.
    t0: Option<u64>,
    /// The current tick (frames with one timestamp are one tick), and the last frame.
    tick: Option<u64>,
    last: u64,
    stopped: Option<TimeNs>,
    frames: u64,
    error_frames: u64,
    foreign_frames: u64,
}

impl<'a> Checker<'a> {
    fn new(scenario: &'a Scenario, timeline: Option<&'a [(u64, usize)]>) -> Self {
        Self {
            scenario,
            timeline,
            path: FramePath::new(scenario),
            checks: &scenario.checks,
            t0: None,
            tick: None,
            last: 0,
            stopped: None,
            frames: 0,
            error_frames: 0,
            foreign_frames: 0,
        }
    }

    /// The checks in force at `t`: those of the step it fell in, with a timeline.
    fn checks_at(&self, t: u64) -> &'a Checks {
        let scenario = self.scenario;
        self.timeline
            .and_then(|tl| tl.iter().find(|(end, _)| *end >= t))
            .and_then(|(_, i)| scenario.steps.get(*i))
            .map_or(&scenario.checks, |s| &s.checks)
    }

    /// Time since the run's first frame (a run's time never goes back: [`Runs`]).
    fn since_t0(&self, t: u64) -> TimeNs {
        TimeNs(t.saturating_sub(self.t0.unwrap_or(t)))
    }

    fn end_tick(&mut self, t: u64) {
        let at = self.since_t0(t);
        self.path.end_tick(at, None, self.checks);
        self.stopped = self.path.stopped_at();
    }

    fn feed(&mut self, item: &LogItem) {
        self.frames += 1;
        self.t0.get_or_insert(item.t_ns);
        self.last = item.t_ns;
        if matches!(item.frame, LogFrame::Error { .. }) {
            // Counted over the whole run, as the live transport counts them.
            self.error_frames += 1;
            return;
        }
        if self.stopped.is_some() {
            return;
        }
        if self.tick != Some(item.t_ns) {
            if let Some(prev) = self.tick {
                self.end_tick(prev);
                if self.stopped.is_some() {
                    return;
                }
            }
            self.tick = Some(item.t_ns);
            self.checks = self.checks_at(item.t_ns);
        }
        let at = self.since_t0(item.t_ns);
        match item.frame {
            LogFrame::Can(frame) => {
                let tf = TimedFrame {
                    at,
                    dir: direction(&frame),
                    frame,
                };
                self.path.on_frame(&tf, self.checks);
            }
            LogFrame::Fd { id, len, .. } => self.foreign(at, id, usize::from(len)),
            LogFrame::Xl { prio, len, .. } => self.foreign(at, u32::from(prio), usize::from(len)),
            LogFrame::Error { .. } => {}
        }
    }

    fn foreign(&mut self, at: TimeNs, id: u32, len: usize) {
        self.foreign_frames += 1;
        self.path.on_foreign(at, id, len, self.checks);
    }

    fn finish(mut self, runs: Vec<RunStart>, run: usize) -> OfflineReport {
        if let (None, Some(t)) = (self.stopped, self.tick) {
            self.end_tick(t);
        }
        let read_until = self.since_t0(self.last).since_start();
        let end = self.stopped.unwrap_or(TimeNs(read_until.0));
        let scenario = self.scenario;
        let (checks, counters) = self.path.finish(end, &scenario.checks, self.error_frames);
        let overrides_skipped = match self.timeline {
            Some(_) => Vec::new(),
            None => scenario
                .steps
                .iter()
                // A `release` step's grip flag is no override of the file's.
                .filter(|s| {
                    let mut c = s.checks.clone();
                    c.grip.releasing = scenario.checks.grip.releasing;
                    c != scenario.checks
                })
                .map(|s| (s.index, s.kind.name()))
                .collect(),
        };
        OfflineReport {
            checks,
            counters,
            frames: self.frames,
            span: end.since_start(),
            read_until,
            overrides_skipped,
            error_frames: self.error_frames,
            foreign_frames: self.foreign_frames,
            runs,
            run,
            shortfalls: Vec::new(),
        }
    }
}

/// Re-runs the checks on timestamped frames, streamed: `frames` is read to its end (every
/// frame of every run read and validated), and run `run` (default: the only one) checked.
/// With a `timeline` (step index and the time it ended, on the frames' clock) each frame
/// is checked with the checks of the step it fell in; without one, with the whole-run
/// checks. Frames with the same timestamp are one tick; the checks cover the run until
/// the harness stopped the machine, as in a run. `path` names the log in errors.
///
/// # Errors
/// The first error of `frames`; [`OfflineError::SeveralRuns`] when the log holds several
/// runs and `run` is `None`, [`OfflineError::NoSuchRun`] when it has no run `run`,
/// [`OfflineError::Empty`] when the run has no frames.
pub fn check_frames(
    path: &Path,
    frames: impl IntoIterator<Item = Result<LogItem, OfflineError>>,
    scenario: &Scenario,
    timeline: Option<&[(u64, usize)]>,
    run: Option<usize>,
) -> Result<OfflineReport, OfflineError> {
    let want = run.unwrap_or(1);
    let mut runs = Runs::default();
    let mut checker = Checker::new(scenario, timeline);
    for item in frames {
        let item = item?;
        if runs.observe(&item) == want {
            checker.feed(&item);
        }
    }
    let starts = chosen_run(path, runs.starts, run, checker.frames)?;
    Ok(checker.finish(starts, want))
}

/// The run starts of a log whose run `run` (default: the only one) holds `frames` frames,
/// or why that run cannot be used.
fn chosen_run(
    path: &Path,
    starts: Vec<RunStart>,
    run: Option<usize>,
    frames: u64,
) -> Result<Vec<RunStart>, OfflineError> {
    let want = run.unwrap_or(1);
    let path = path.to_owned();
    if run.is_none() && starts.len() > 1 {
        return Err(OfflineError::SeveralRuns { path, runs: starts });
    }
    if want == 0 || want > starts.len().max(1) {
        return Err(OfflineError::NoSuchRun {
            path,
            asked: want,
            runs: starts,
        });
    }
    if frames == 0 {
        return Err(OfflineError::Empty {
            path,
            why: String::new(),
        });
    }
    Ok(starts)
}

/// Run `run` (default: the only one) of `frames`, in memory; every frame is read and
/// validated.
fn collect_run(
    path: &Path,
    frames: impl IntoIterator<Item = Result<LogItem, OfflineError>>,
    run: Option<usize>,
) -> Result<LoggedRun, OfflineError> {
    let want = run.unwrap_or(1);
    let mut runs = Runs::default();
    let mut items = Vec::new();
    for item in frames {
        let item = item?;
        if runs.observe(&item) == want {
            items.push(item);
        }
    }
    let runs = chosen_run(path, runs.starts, run, items.len() as u64)?;
    Ok(LoggedRun {
        t0_ns: items.first().map_or(0, |i| i.t_ns),
        items,
        runs,
        run: want,
        shortfalls: Vec::new(),
    })
}
