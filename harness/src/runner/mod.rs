//! Runs one scenario against a target, tick by tick (1 ms):
//!
//! ```text
//!  step logic (steps::tick) ─▶ master.due ─▶ send ─▶ advance 1 ms ─▶ frames ─▶ FramePath
//!        ▲                                                                        │
//!        └──────────── measured state, fault events, fatal check ◀────────────────┘
//! ```
//!
//! - [`master`]: the master's side of the protocol (heartbeat, commands, stop);
//! - [`steps`]: one function per step kind;
//! - [`verdict`]: the report and the outcome;
//! - here: the loop, the abort (E-stop at once, repeated, the boards recorded stopping)
//!   and the wind-down.
//!
//! Every frame, either way, takes the one [`FramePath`]; the twin's ground truth comes in
//! through [`GroundTruth`], which only the in-process target provides.

pub(crate) mod master;
mod steps;
pub mod verdict;

use std::time::Instant;

use can_protocol::CanFrame;
use hil_time::{DurationNs, TimeNs};
use transport::inprocess::InProcessBus;
use transport::{Direction, TimedFrame, Transport, TransportError};
use twin::model::HandGeometry;

use self::master::{Drives, Master};
use self::steps::{Progress, StepCtx, StepState};
pub use self::verdict::{
    Outcome, ScenarioReport, StepReport, StepsSeen, TickLateness, TickSummary, checks_outcome,
};
use crate::checks::CheckOutcome;
use crate::conform::shadow::Shadow;
use crate::frame_path::FramePath;
use crate::kin;
use crate::observe::Observed;
use crate::scenario::model::{Checks, Scenario, Step};
use can_protocol::vocab::{DriveRequest, EStopSource};

/// The runner's tick: the firmware's loop period.
const TICK: DurationNs = DurationNs::from_ms(1);
/// Time recorded after an abort, so the recording shows the boards stopping.
const AFTER_ABORT: DurationNs = DurationNs::from_ms(300);
/// Time recorded after a normal end, while the drives are disabled.
const AFTER_END: DurationNs = DurationNs::from_ms(50);

/// Set by the Ctrl-C handler: every running scenario aborts at its next tick, sends the
/// emergency stop and finishes its recording.
pub static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// What a verdict is about.
#[derive(Debug, Clone, Copy)]
pub enum Judged<'a> {
    /// A step, once it has ended.
    Step(&'a StepReport),
    /// A whole-run check, at the end of the run.
    Check(&'a CheckOutcome),
}

/// What the runner tells its recorders, as the run goes.
pub trait Sink {
    /// A frame on the bus, either way.
    fn frame(&mut self, _frame: &TimedFrame) {}
    /// The measured state at the end of a tick.
    fn sample(&mut self, _t: TimeNs, _measured: &Observed) {}
    /// A frame a shadow twin predicted the boards would send (`--shadow`).
    fn predicted(&mut self, _frame: &TimedFrame) {}
    /// A step's or a check's verdict, decided at `t`.
    fn verdict(&mut self, _t: TimeNs, _judged: Judged<'_>) {}
}

/// A sink that keeps nothing.
pub struct NullSink;
impl Sink for NullSink {}

/// What a target knows beyond its bus: the in-process twin's physics, checked beside the
/// measured state at every tick. A real bus has none.
pub trait GroundTruth<T: ?Sized> {
    /// The true state now; the finger–finger clearance exact wherever it could be below
    /// `floor_mm` (the interference check's limit).
    fn observe(&mut self, target: &T, floor_mm: f64) -> Observed;

    /// The hand as the target is built (its configured fingers, mounting and carcass): the
    /// measured clearances use it too, so a twin configured otherwise is judged as built.
    fn hand(&self, target: &T) -> HandGeometry;
}

/// The in-process twin's ground truth ([`InProcessBus::twin`]).
#[derive(Debug, Default)]
pub struct TwinTruth {
    tracker: twin::model::ClearanceTracker,
}

impl GroundTruth<InProcessBus> for TwinTruth {
    fn observe(&mut self, bus: &InProcessBus, floor_mm: f64) -> Observed {
        kin::truth(bus.twin(), &mut self.tracker, floor_mm)
    }

    fn hand(&self, bus: &InProcessBus) -> HandGeometry {
        bus.twin().plant().geometry().clone()
    }
}

/// Failures of the run itself (not of the device under test).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The target or bus failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The recording could not be written.
    #[error(transparent)]
    Record(#[from] recorder::RecordError),
    /// The scenario's `twin:` values do not fit the twin configuration given
    /// (`--twin-config`).
    #[error(
        "the scenario's `twin:` values do not fit the twin configuration given: {0}; change \
         the value in the scenario or in the --twin-config file"
    )]
    TwinConfig(String),
}

/// Runs `scenario` on the in-process twin, with its ground truth checked too.
pub fn run_twin(
    scenario: &Scenario,
    seed: u64,
    bus: &mut InProcessBus,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    run_with(scenario, seed, bus, Some(&mut TwinTruth::default()), sink)
}

/// Runs `scenario` on any target, from what its bus shows alone.
pub fn run<T: Transport + ?Sized>(
    scenario: &Scenario,
    seed: u64,
    target: &mut T,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    run_with(scenario, seed, target, None, sink)
}

/// Runs `scenario` on `target` and reports. A transport failure aborts with [`RunError`]
/// after telling the boards to stop (as far as the bus still works).
///
/// A panic inside the run (a bug) still tells the boards to stop: the E-stop goes out
/// before the panic continues (and the recording, owned by the caller, finishes as it
/// unwinds).
pub fn run_with<T: Transport + ?Sized>(
    scenario: &Scenario,
    seed: u64,
    target: &mut T,
    truth: Option<&mut dyn GroundTruth<T>>,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    run_inner(scenario, seed, target, truth, None, sink)
}

/// Runs `scenario` on any target with a twin in lockstep beside it ([`Shadow`]): fed every
/// command, its predictions recorded, divergence reported — and with
/// [`Shadow::abort`] the run aborted at the first, as by a failed safety check.
pub fn run_shadowed<T: Transport + ?Sized>(
    scenario: &Scenario,
    seed: u64,
    target: &mut T,
    shadow: &mut Shadow,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    run_inner(scenario, seed, target, None, Some(shadow), sink)
}

fn run_inner<T: Transport + ?Sized>(
    scenario: &Scenario,
    seed: u64,
    target: &mut T,
    truth: Option<&mut dyn GroundTruth<T>>,
    shadow: Option<&mut Shadow>,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // Shortens the trait objects' lifetimes to this run's borrow.
        let truth = truth.map(|t| -> &mut dyn GroundTruth<T> { t });
        let mut run = Run::new(scenario, target, truth, sink);
        if let Some(s) = shadow {
            s.start(run.t0);
            run.shadow = Some(s);
        }
        run.play(seed)
    }));
    match outcome {
        Ok(Ok(report)) => Ok(report),
        Ok(Err(e)) => {
            // Best effort: the bus may be what failed.
            stop_now(target);
            Err(e)
        }
        Err(panic) => {
            stop_now(target);
            std::panic::resume_unwind(panic)
        }
    }
}

/// Three emergency stops with a fresh counter, whatever state the run was in.
fn stop_now<T: Transport + ?Sized>(target: &mut T) {
    let mut master = Master::new();
    for _ in 0..3 {
        if let Some(frame) = master.estop(EStopSource::HarnessAbort) {
            let _ = target.send(&frame);
        }
    }
}

/// One run in progress.
struct Run<'a, T: ?Sized> {
    scenario: &'a Scenario,
    target: &'a mut T,
    truth: Option<&'a mut dyn GroundTruth<T>>,
    shadow: Option<&'a mut Shadow>,
    sink: &'a mut dyn Sink,
    master: Master,
    path: FramePath,
    rx: Vec<TimedFrame>,
    tx: Vec<CanFrame>,
    steps: Vec<StepReport>,
    /// The step being played, and its state.
    index: usize,
    step: Option<StepState>,
    /// The checks in force at the last tick.
    checks: &'a Checks,
    aborted: Option<String>,
    failed: bool,
    wall: Instant,
    t0: TimeNs,
}

impl<'a, T: Transport + ?Sized> Run<'a, T> {
    fn new(
        scenario: &'a Scenario,
        target: &'a mut T,
        truth: Option<&'a mut dyn GroundTruth<T>>,
        sink: &'a mut dyn Sink,
    ) -> Self {
        let t0 = target.now();
        let mut path = FramePath::new(scenario);
        if let Some(t) = truth.as_deref() {
            path.set_hand(t.hand(target));
        }
        Self {
            scenario,
            target,
            truth,
            shadow: None,
            sink,
            master: Master::new(),
            path,
            rx: Vec::with_capacity(64),
            tx: Vec::with_capacity(8),
            steps: Vec::new(),
            index: 0,
            step: None,
            checks: &scenario.checks,
            aborted: None,
            failed: false,
            wall: Instant::now(),
            t0,
        }
    }

    fn play(mut self, seed: u64) -> Result<ScenarioReport, RunError> {
        self.live()?;
        self.wind_down()?;
        Ok(self.finish(seed))
    }

    /// Ticks until every step has ended or the run is aborted.
    fn live(&mut self) -> Result<(), RunError> {
        let deadline = self.t0 + self.scenario.timeout;
        loop {
            let now = self.target.now();
            let scenario = self.scenario;
            self.checks = scenario
                .steps
                .get(self.index)
                .map_or(&scenario.checks, |s| &s.checks);
            if INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed) {
                self.failed = true;
                self.abort("interrupted (Ctrl-C)".into(), EStopSource::HarnessAbort);
            } else if now >= deadline {
                self.failed = true;
                let why = format!("scenario timeout of {} reached", scenario.timeout);
                self.abort(why, EStopSource::HarnessAbort);
            } else if self.index < scenario.steps.len() {
                self.play_steps(now);
            } else {
                return Ok(());
            }
            let now = self.exchange(now)?;
            self.observe(now);
            if self.aborted.is_some() {
                return Ok(());
            }
        }
    }

    /// Aborts the run (once): the E-stop goes out in this tick.
    fn abort(&mut self, why: String, source: EStopSource) {
        if self.aborted.is_none() {
            self.aborted = Some(why);
            self.tx.extend(self.master.estop(source));
        }
    }

    /// This tick of the steps: the current step, and when it ends the next one in the same
    /// tick, so a step boundary costs no time (100 waits of 10 ms take 1.000 s). The checks
    /// of the tick are those of the step left running.
    fn play_steps(&mut self, now: TimeNs) {
        let steps = &self.scenario.steps;
        while let Some(step) = steps.get(self.index) {
            self.checks = &step.checks;
            if !self.play_step(step, now) || self.aborted.is_some() {
                return;
            }
        }
        self.checks = &self.scenario.checks;
    }

    /// One tick of `step`; when it ends (`true`), its verdict (and on failure the abort).
    fn play_step(&mut self, step: &'a Step, now: TimeNs) -> bool {
        let state = self.step.get_or_insert_with(|| StepState::new(now));
        // Bench safety: where physical boards may be listening, a motion whose target lies
        // outside the envelope the scenario's checks describe is refused before anything
        // is sent (the twin, in-process or on vcan, takes it, so negative scenarios can
        // show the checks catching it).
        let refused = (state.deadline.is_none() && self.target.is_bench())
            .then(|| envelope::violation(&step.kind, &step.checks))
            .flatten();
        let progress = match refused {
            Some(why) => Progress::Failed(format!("refused before sending: {why}")),
            None => {
                let target = &mut *self.target;
                let mut cx = StepCtx {
                    now,
                    st: state,
                    master: &mut self.master,
                    obs: self.path.measured(),
                    faults: self.path.faults(),
                    checks: &step.checks,
                    tx: &mut self.tx,
                    inject: &mut |i| target.inject(i),
                };
                steps::tick(&step.kind, &mut cx)
            }
        };
        let failure = match progress {
            Progress::Running => return false,
            Progress::Done => None,
            Progress::Failed(why) => Some(why),
        };
        let start = self.step.take().map_or(now, |s| s.start);
        self.end_step(step, start, now, failure);
        true
    }

    fn end_step(&mut self, step: &Step, start: TimeNs, now: TimeNs, failure: Option<String>) {
        let report = StepReport {
            index: step.index,
            line: step.line,
            name: step.name.clone(),
            label: step.label.clone(),
            kind: step.kind.name(),
            start,
            end: now,
            failure,
        };
        self.sink.verdict(now, Judged::Step(&report));
        self.index += 1;
        if let Some(why) = &report.failure {
            self.failed = true;
            let why = format!("{} failed: {why}", report.title());
            self.abort(why, EStopSource::HarnessAbort);
        }
        self.steps.push(report);
    }

    /// Sends what is due and lets one tick pass; the time after it.
    fn exchange(&mut self, now: TimeNs) -> Result<TimeNs, RunError> {
        self.master.due(now, &mut self.tx);
        for frame in self.tx.drain(..) {
            self.target.send(&frame)?;
            self.rx.push(TimedFrame {
                at: now,
                dir: Direction::Tx,
                frame,
            });
        }
        self.target.advance(now + TICK, &mut self.rx)?;
        Ok(self.target.now())
    }

    /// The tick's frames down the frame path, the samples checked (with the ground truth
    /// when there is one), the pose recorded; a failed safety check aborts.
    fn observe(&mut self, now: TimeNs) {
        for tf in self.rx.drain(..) {
            self.sink.frame(&tf);
            self.path.on_frame(&tf, self.checks);
            if let Some(shadow) = self.shadow.as_deref_mut() {
                shadow.frame(&tf);
            }
        }
        self.shadow_tick(now);
        let interference = &self.checks.interference;
        let floor_mm = if interference.enabled {
            interference.min_finger_clearance_mm
        } else {
            f64::NEG_INFINITY
        };
        let truth = self
            .truth
            .as_mut()
            .map(|t| t.observe(self.target, floor_mm));
        let seen = self.path.end_tick(now, truth.as_ref(), self.checks);
        // Recorded when the bus brought a new pose: joint angles, stroke, gear or depth
        // (their frames come every 10 ms).
        if seen.moved && self.path.measured().theta_seen.iter().all(|s| *s) {
            self.sink.sample(now, self.path.measured());
        }
        if seen.fatal {
            self.abort("a safety check failed".into(), EStopSource::CheckFailed);
        }
        if let Some(why) = self.master.refused() {
            self.failed = true;
            let why = format!("a command was not sent: {why}");
            self.abort(why, EStopSource::HarnessAbort);
        }
    }

    /// The shadow twin's tick: stepped to `now`, its predictions recorded; its first
    /// divergence aborts the run through the one abort path when it is to.
    fn shadow_tick(&mut self, now: TimeNs) {
        let Some(shadow) = self.shadow.as_deref_mut() else {
            return;
        };
        let diverged = shadow.end_tick(now);
        for tf in shadow.predictions() {
            self.sink.predicted(&tf);
        }
        if let Some(d) = diverged.filter(|_| shadow.abort) {
            self.failed = true;
            self.abort(
                format!("the shadow twin diverged: {d}"),
                EStopSource::CheckFailed,
            );
        }
    }

    /// After an abort the E-stop keeps going and the recording shows the boards stopping;
    /// after a normal end the drives are disabled. The frames still take the frame path
    /// (bus health, cycle times, fault events); the samples are no longer checked.
    fn wind_down(&mut self) -> Result<(), RunError> {
        let end_at = self.target.now()
            + if self.aborted.is_some() {
                AFTER_ABORT
            } else {
                AFTER_END
            };
        if self.aborted.is_none() {
            self.tx.extend(
                self.master
                    .drive_control(DriveRequest::Disable, Drives::ALL),
            );
        }
        while self.target.now() < end_at {
            let now = self.exchange(self.target.now())?;
            for tf in self.rx.drain(..) {
                self.sink.frame(&tf);
                self.path.on_frame(&tf, self.checks);
            }
            let seen = self.path.end_tick_unchecked();
            if seen.moved && self.path.measured().theta_seen.iter().all(|s| *s) {
                self.sink.sample(now, self.path.measured());
            }
        }
        Ok(())
    }

    fn finish(self, seed: u64) -> ScenarioReport {
        let end = self.target.now();
        let error_frames = self.target.stats().error_frames;
        let (checks, counters) = self.path.finish(end, self.checks, error_frames);
        // A failed check's verdict is dated at its first violation, where the recording,
        // the log and the plot show it; a passed one at the end of the run.
        for c in checks.iter().filter(|c| c.enabled) {
            let at = c.first.as_ref().map_or(end, |v| TimeNs(v.t_ns));
            self.sink.verdict(at, Judged::Check(c));
        }
        let run = StepsSeen {
            steps: &self.steps,
            failed: self.failed,
            aborted: self.aborted.as_deref(),
        };
        let (outcome, summary) = verdict::verdict(self.scenario, &checks, run);
        ScenarioReport {
            name: self.scenario.name.clone(),
            seed,
            outcome,
            summary,
            checks,
            steps: self.steps,
            sim: end.since(self.t0),
            wall_s: self.wall.elapsed().as_secs_f64(),
            counters,
            aborted: self.aborted,
            recording: None,
            shadow: None,
            ticks: None,
        }
    }
}

/// The bench envelope: where a motion step's target lies outside the scenario's checks.
mod envelope {
    use crate::scenario::model::{Checks, Finger, GraspTarget, Joint, StepKind};

    /// Why a motion step's target lies outside the envelope of `checks`, if it does.
    pub(super) fn violation(kind: &StepKind, checks: &Checks) -> Option<String> {
        match *kind {
            StepKind::Rotate { theta1_deg, .. } if checks.joint_limits.enabled => {
                let left = checks.joint_limits.range(Finger::Left, Joint::Theta1);
                let right = checks.joint_limits.range(Finger::Right, Joint::Theta1);
                (!left.contains(theta1_deg) || !right.contains(-theta1_deg)).then(|| {
                    format!(
                        "θ1 = ±{theta1_deg}° is outside the joint limits (left [{}, {}]°, right [{}, {}]°)",
                        left.lo, left.hi, right.lo, right.hi
                    )
                })
            }
            StepKind::Grasp {
                target: GraspTarget::Stroke { stroke_mm },
                ..
            } if checks.stroke.enabled => {
                let r = checks.stroke.range_mm;
                (!r.contains(stroke_mm))
                    .then(|| format!("stroke {stroke_mm} mm is outside [{}, {}] mm", r.lo, r.hi))
            }
            _ => None,
        }
    }
}
