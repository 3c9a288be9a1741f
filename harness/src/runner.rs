//! Runs one scenario against a target: the master's side of the protocol (heartbeat,
//! commands), the steps, the checks as observers, and the abort path.

use std::time::Instant;

use can_protocol::catalog;
use can_protocol::e2e::Sequencer;
use can_protocol::messages::{GearCommand, Messages, ServoCommand, StageCommand};
use can_protocol::{CanFrame, codec, decode, encode};
use serde::Serialize;
use transport::{Direction, TimedFrame, Transport, TransportError};
use twin::time::{DurationNs, TimeNs};

use crate::checks::{BusCounters, CheckOutcome, Monitor, Violation};
use crate::kin;
use crate::observe::{FaultEvent, Observed, state};
use crate::scenario::model::{Checks, GraspTarget, Scenario, SignalCondition, StepKind};
use crate::scenario::raw::{Board, CheckName, FaultCode};

/// Current limits the harness commands (the paper gives no motor data; these match the
/// twin's stated motors).
const SERVO_CURRENT_A: f64 = 2.5;
const GEAR_CURRENT_A: f64 = 2.0;
/// Commands go out every 10 ms and the heartbeat every 20 ms, as the DBC says.
const COMMAND_PERIOD: DurationNs = DurationNs::from_ms(10);
const HEARTBEAT_PERIOD: DurationNs = DurationNs::from_ms(20);
/// Time recorded after an abort, so the recording shows the boards stopping.
const AFTER_ABORT: DurationNs = DurationNs::from_ms(300);

/// Set by the Ctrl-C handler: every running scenario aborts at its next tick, sends the
/// emergency stop and finishes its recording.
pub static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// What became of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every check and step passed.
    Passed,
    /// A check or step failed.
    Failed,
    /// A negative scenario failed for its stated reason.
    ExpectedFailure,
    /// A negative scenario passed: the harness did not see what it should have.
    UnexpectedPass,
    /// A negative scenario failed, but not for its stated reason.
    WrongFailure,
}

impl Outcome {
    /// Whether this counts as success for the suite.
    pub fn ok(self) -> bool {
        matches!(self, Self::Passed | Self::ExpectedFailure)
    }
}

/// One step's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepReport {
    /// Index in the scenario.
    pub index: usize,
    /// Line in the scenario file.
    pub line: u64,
    /// Step kind.
    pub kind: &'static str,
    /// Start and end times.
    pub start_ns: u64,
    /// End time.
    pub end_ns: u64,
    /// `None` if it passed, else why not.
    pub failure: Option<String>,
}

/// The result of one scenario run.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioReport {
    /// Scenario name.
    pub name: String,
    /// Seed of the twin.
    pub seed: u64,
    /// The verdict.
    pub outcome: Outcome,
    /// Why, in one line (first failure, or the expected failure seen).
    pub summary: String,
    /// Each check's verdict.
    pub checks: Vec<CheckOutcome>,
    /// Each step's result (steps after an abort are missing).
    pub steps: Vec<StepReport>,
    /// Run time on the target's clock.
    pub sim_ns: u64,
    /// Wall-clock time.
    pub wall_s: f64,
    /// What the bus carried.
    pub counters: BusCounters,
    /// Why the run was aborted, if it was.
    pub aborted: Option<String>,
    /// The MCAP recording, when recording.
    pub recording: Option<String>,
}

impl ScenarioReport {
    /// Simulated time per wall time.
    pub fn real_time_factor(&self) -> f64 {
        (self.sim_ns as f64 * 1e-9) / self.wall_s.max(1e-9)
    }
}

/// What the runner tells its recorders, as the run goes.
pub trait Sink {
    /// A frame on the bus, either way.
    fn frame(&mut self, _frame: &TimedFrame) {}
    /// The measured state at the end of a tick.
    fn sample(&mut self, _t: TimeNs, _measured: &Observed) {}
    /// A check or step verdict.
    fn verdict(&mut self, _t: TimeNs, _check: &str, _passed: bool, _message: &str) {}
}

/// A sink that keeps nothing.
pub struct NullSink;
impl Sink for NullSink {}

/// Failures of the run itself (not of the device under test).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The target or bus failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The recording could not be written.
    #[error(transparent)]
    Record(recorder::RecordError),
}

#[derive(Debug, Clone, Copy, Default)]
struct Setpoint {
    target: f64,
    speed: f64,
}

/// The master's side of the protocol.
struct Master {
    seq: Vec<Sequencer>,
    next_heartbeat: TimeNs,
    next_command: TimeNs,
    heartbeat_on: bool,
    running: bool,
    servo: Setpoint,
    gear: Setpoint,
    stage: Setpoint,
}

impl Master {
    fn new() -> Self {
        Self {
            seq: vec![Sequencer::default(); catalog::MESSAGES.len()],
            next_heartbeat: TimeNs::ZERO,
            next_command: TimeNs::ZERO,
            heartbeat_on: true,
            running: true,
            servo: Setpoint::default(),
            gear: Setpoint::default(),
            stage: Setpoint::default(),
        }
    }

    fn frame(&mut self, message: Messages) -> Option<CanFrame> {
        let counter = self.seq[message.index()].next_counter();
        encode(&message, counter).ok()
    }

    /// The frames due at `now`. Setpoints are clamped into the DBC ranges: the harness
    /// never puts a command on the bus that a board must reject.
    fn due(&mut self, now: TimeNs, out: &mut Vec<CanFrame>) {
        if self.heartbeat_on && now >= self.next_heartbeat {
            self.next_heartbeat = now + HEARTBEAT_PERIOD;
            let state = if self.running { 2 } else { 3 };
            let uptime_ms = (now.0 / 1_000_000 % (1 << 32)) as f64;
            if let Some(m) = by_name(
                "MasterHeartbeat",
                &[("State", state as f64), ("Uptime_ms", uptime_ms)],
            ) {
                out.extend(self.frame(m));
            }
        }
        if now >= self.next_command {
            self.next_command = now + COMMAND_PERIOD;
            if !self.running {
                // After an emergency stop no motion command goes out: the stop is repeated
                // instead, every command period, until the run ends.
                out.extend(self.estop_frame(1));
                return;
            }
            let (s, g, d) = (self.servo, self.gear, self.stage);
            let servo = ServoCommand::new(
                clamp(s.target, 0.0, 20.0),
                clamp(s.speed, 0.0, 200.0),
                SERVO_CURRENT_A as f32,
                0,
                0,
            );
            let gear = GearCommand::new(
                clamp(g.target, -90.0, 90.0),
                clamp(g.speed, 0.0, 360.0),
                GEAR_CURRENT_A as f32,
                0,
                0,
            );
            let stage = StageCommand::new(
                clamp(d.target, 0.0, 300.0),
                clamp(d.speed, 0.0, 500.0),
                0,
                0,
            );
            if let Ok(m) = servo {
                out.extend(self.frame(Messages::ServoCommand(m)));
            }
            if let Ok(m) = gear {
                out.extend(self.frame(Messages::GearCommand(m)));
            }
            if let Ok(m) = stage {
                out.extend(self.frame(Messages::StageCommand(m)));
            }
        }
    }

    fn drive_control(
        &mut self,
        request: u8,
        servo: bool,
        gear: bool,
        stage: bool,
    ) -> Option<CanFrame> {
        let bit = |b: bool| f64::from(u8::from(b));
        let m = by_name(
            "DriveControl",
            &[
                ("Request", f64::from(request)),
                ("Servo", bit(servo)),
                ("Gear", bit(gear)),
                ("Stage", bit(stage)),
            ],
        )?;
        self.frame(m)
    }

    /// Releases a latched E-stop and resets faults on the addressed drives (they stay
    /// disabled until the next enable request).
    fn release_and_reset(&mut self, servo: bool, gear: bool, stage: bool) -> Vec<CanFrame> {
        self.running = true;
        let release =
            by_name("EStop", &[("Active", 0.0), ("Source", 0.0)]).and_then(|m| self.frame(m));
        let reset = self.drive_control(3, servo, gear, stage);
        release.into_iter().chain(reset).collect()
    }

    /// Stops everything: from now on only the E-stop (and the heartbeat) go out.
    fn estop(&mut self, source: u8) -> Option<CanFrame> {
        self.running = false;
        self.estop_frame(source)
    }

    fn estop_frame(&mut self, source: u8) -> Option<CanFrame> {
        let m = by_name("EStop", &[("Active", 1.0), ("Source", f64::from(source))])?;
        self.frame(m)
    }
}

/// A message from physical values by signal name (the DBC's names).
fn by_name(name: &str, values: &[(&str, f64)]) -> Option<Messages> {
    let spec = catalog::message_by_name(name)?;
    codec::build(spec, |s| {
        values.iter().find(|(k, _)| *k == s.name).map(|(_, v)| *v)
    })
    .ok()
}

fn clamp(v: f64, lo: f64, hi: f64) -> f32 {
    v.clamp(lo, hi) as f32
}

/// How far a `grasp until` reels at most: past full bend (9.35 mm), inside the reel travel.
const GRASP_UNTIL_REEL_MM: f64 = 12.0;

/// Why a motion step's target lies outside the envelope of `checks`, if it does.
fn envelope_violation(kind: &StepKind, checks: &Checks) -> Option<String> {
    use crate::scenario::model::{Finger, Joint};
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

/// Position tolerances for "arrived".
const STROKE_TOL_MM: f64 = 0.1;
const ANGLE_TOL_DEG: f64 = 0.5;
const DEPTH_TOL_MM: f64 = 0.5;

/// Bound on a `grasp until` without `within_s`: 1.5× the time at the commanded speed + 1 s.
fn motion_deadline(distance: f64, speed: f64) -> DurationNs {
    DurationNs::from_secs_f64(distance.abs() / speed.max(1e-6) * 1.5 + 1.0)
}

#[derive(Debug)]
enum Progress {
    Running,
    Done,
    Failed(String),
}

struct StepState {
    start: TimeNs,
    deadline: Option<TimeNs>,
    frozen: bool,
    next_resend: TimeNs,
}

/// Runs `scenario` on `transport` and reports. A transport failure aborts with
/// [`RunError`] after telling the boards to stop (as far as the bus still works).
///
/// A panic inside the run (a bug) still tells the boards to stop: the E-stop goes out
/// before the panic continues (and the recording, owned by the caller, finishes as it
/// unwinds).
pub fn run<T: Transport + ?Sized>(
    scenario: &Scenario,
    seed: u64,
    transport: &mut T,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_inner(scenario, seed, transport, sink)
    }));
    let stop_now = |transport: &mut T| {
        let mut master = Master::new();
        for _ in 0..3 {
            if let Some(frame) = master.estop(1) {
                let _ = transport.send(&frame);
            }
        }
    };
    match outcome {
        Ok(Err(e)) => {
            // Best effort: the bus may be what failed.
            stop_now(transport);
            Err(e)
        }
        Ok(report) => report,
        Err(panic) => {
            stop_now(transport);
            std::panic::resume_unwind(panic)
        }
    }
}

fn run_inner<T: Transport + ?Sized>(
    scenario: &Scenario,
    seed: u64,
    transport: &mut T,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    let wall = Instant::now();
    let t0 = transport.now();
    let tick = DurationNs::from_ms(1);
    let mut master = Master::new();
    let mut measured = Observed {
        tension_n: f64::NAN,
        ..Observed::default()
    };
    let mut monitor = Monitor::new(DurationNs::from_ms(200));
    let mut rx: Vec<TimedFrame> = Vec::with_capacity(64);
    let mut tx: Vec<CanFrame> = Vec::with_capacity(8);
    let mut faults_seen: Vec<(TimeNs, FaultEvent)> = Vec::new();
    let mut steps: Vec<StepReport> = Vec::new();
    let mut expected_codes = expected_fault_codes(scenario);
    let deadline = t0 + DurationNs(scenario.timeout_ns);
    let mut aborted: Option<String> = None;
    let mut step_failed = false;
    let mut index = 0usize;
    let mut st: Option<StepState> = None;
    let mut last_checks: &Checks;
    let geometry = kin::default_geometry();
    let mut truth_clearances = twin::model::ClearanceTracker::new();
    let mut last_pose = ([[f64::NAN; 3]; 3], f64::NAN);

    loop {
        let now = transport.now();
        let checks = scenario
            .steps
            .get(index)
            .map_or(&scenario.checks, |s| &s.checks);
        last_checks = checks;
        if aborted.is_none() && INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed) {
            aborted = Some("interrupted (Ctrl-C)".to_string());
            step_failed = true;
            expect_own_estop(&mut expected_codes);
            tx.extend(master.estop(1));
        }
        if aborted.is_none() && now >= deadline {
            aborted = Some(format!(
                "scenario timeout of {} reached",
                DurationNs(scenario.timeout_ns)
            ));
            step_failed = true;
        }
        // Step logic.
        if aborted.is_none() {
            let Some(step) = scenario.steps.get(index) else {
                break;
            };
            let state = st.get_or_insert(StepState {
                start: now,
                deadline: None,
                frozen: false,
                next_resend: now,
            });
            // Bench safety: where physical boards may be listening, a motion whose target lies
            // outside the envelope the scenario's checks describe is refused before anything
            // is sent (the twin, in-process or on vcan, takes it, so negative scenarios can
            // show the checks catching it).
            let refused = (state.deadline.is_none() && transport.is_bench())
                .then(|| envelope_violation(&step.kind, &step.checks))
                .flatten();
            let progress = match refused {
                Some(why) => Progress::Failed(format!("refused before sending: {why}")),
                None => step_tick(
                    &step.kind,
                    &step.checks,
                    state,
                    now,
                    &mut master,
                    &measured,
                    &faults_seen,
                    transport,
                    &mut tx,
                    &mut expected_codes,
                ),
            };
            match progress {
                Progress::Running => {}
                Progress::Done | Progress::Failed(_) => {
                    let failure = match progress {
                        Progress::Failed(why) => Some(why),
                        _ => None,
                    };
                    let passed = failure.is_none();
                    sink.verdict(
                        now,
                        &format!("step {} {}", step.index, step.kind.name()),
                        passed,
                        failure.as_deref().unwrap_or("ok"),
                    );
                    steps.push(StepReport {
                        index: step.index,
                        line: step.line,
                        kind: step.kind.name(),
                        start_ns: state.start.0,
                        end_ns: now.0,
                        failure: failure.clone(),
                    });
                    st = None;
                    index += 1;
                    if let Some(why) = failure {
                        step_failed = true;
                        aborted = Some(format!(
                            "step {} ({}) failed: {why}",
                            step.index,
                            step.kind.name()
                        ));
                    }
                }
            }
            if aborted.is_some() {
                expect_own_estop(&mut expected_codes);
                tx.extend(master.estop(1));
            }
        }
        master.due(now, &mut tx);
        for frame in tx.drain(..) {
            transport.send(&frame)?;
            rx.push(TimedFrame {
                at: now,
                dir: Direction::Tx,
                frame,
            });
        }
        transport.advance(now + tick, &mut rx)?;
        let now = transport.now();
        for tf in rx.drain(..) {
            sink.frame(&tf);
            let decoded = decode(&tf.frame);
            monitor.on_frame(&tf, &decoded, checks);
            if let (Direction::Rx, Ok(d)) = (tf.dir, &decoded)
                && let Some(ev) = measured.update(&d.message)
            {
                let expected = expected_codes
                    .iter()
                    .any(|&(b, c)| b == ev.board && c == ev.code);
                monitor.on_fault(tf.at, ev, expected, checks);
                faults_seen.push((tf.at, ev));
            }
        }
        // The measured pose only changes when a joint-angle or stage frame arrives.
        let pose = (measured.theta_deg, measured.stage.position);
        let new_pose = pose != last_pose;
        if new_pose {
            kin::update_clearances(&geometry, &mut measured);
            last_pose = pose;
        }
        let floor_mm = if checks.interference.enabled {
            checks.interference.min_finger_clearance_mm
        } else {
            f64::NEG_INFINITY
        };
        let truth = transport
            .twin()
            .map(|t| kin::truth(t, &mut truth_clearances, floor_mm));
        let before = fatal_count(&monitor);
        monitor.on_sample(now, &measured, truth.as_ref(), checks);
        if let Some(t) = &truth {
            measured.tension_n = t.tension_n;
        }
        // Recorded when the bus brought a new pose (joint-angle frames come every 10 ms).
        if new_pose && measured.theta_seen.iter().all(|s| *s) {
            sink.sample(now, &measured);
        }
        if aborted.is_none() && fatal_count(&monitor) > before {
            aborted = Some("a safety check failed".to_string());
            expect_own_estop(&mut expected_codes);
            tx.extend(master.estop(2));
        }
        if aborted.is_some() {
            break;
        }
    }

    // Wind down: on an abort keep the E-stop going and record the boards stopping; after a
    // normal end disable the drives.
    let end_at = transport.now()
        + if aborted.is_some() {
            AFTER_ABORT
        } else {
            DurationNs::from_ms(50)
        };
    if aborted.is_none() {
        tx.extend(master.drive_control(2, true, true, true));
    }
    while transport.now() < end_at {
        let now = transport.now();
        master.due(now, &mut tx);
        for frame in tx.drain(..) {
            transport.send(&frame)?;
            rx.push(TimedFrame {
                at: now,
                dir: Direction::Tx,
                frame,
            });
        }
        transport.advance(now + tick, &mut rx)?;
        for tf in rx.drain(..) {
            sink.frame(&tf);
            let decoded = decode(&tf.frame);
            monitor.on_frame(&tf, &decoded, last_checks);
            if let (Direction::Rx, Ok(d)) = (tf.dir, &decoded)
                && let Some(ev) = measured.update(&d.message)
            {
                faults_seen.push((tf.at, ev));
            }
        }
        if measured.theta_seen.iter().all(|s| *s) {
            sink.sample(transport.now(), &measured);
        }
    }
    let end = transport.now();
    let (checks, counters) = monitor.finish(end, last_checks, transport.stats().error_frames);
    for c in &checks {
        if c.enabled {
            let msg = c
                .first
                .as_ref()
                .map_or_else(|| "ok".to_string(), |v| v.to_string());
            sink.verdict(end, c.check, !c.failed(), &msg);
        }
    }
    let (outcome, summary) = verdict(scenario, &checks, &steps, step_failed, aborted.as_deref());
    Ok(ScenarioReport {
        name: scenario.name.clone(),
        seed,
        outcome,
        summary,
        checks,
        steps,
        sim_ns: end.since(t0).0,
        wall_s: wall.elapsed().as_secs_f64(),
        counters,
        aborted,
        recording: None,
    })
}

fn fatal_count(m: &Monitor) -> u64 {
    m.fatal_violations()
}

fn first_failure(
    checks: &[CheckOutcome],
    steps: &[StepReport],
    aborted: Option<&str>,
) -> Option<(String, Option<String>)> {
    if let Some(c) = checks.iter().find(|c| c.failed()) {
        let v = c.first.as_ref();
        let what = format!(
            "{}{}: {}",
            c.check,
            if c.truth { " (ground truth)" } else { "" },
            v.map_or(String::new(), Violation::to_string)
        );
        return Some((
            c.check.to_string(),
            Some(what)
                .filter(|_| v.is_some())
                .or(Some(c.check.to_string())),
        ));
    }
    if let Some(s) = steps.iter().find(|s| s.failure.is_some()) {
        return Some((
            "step".into(),
            Some(format!(
                "step {} {} (line {}): {}",
                s.index,
                s.kind,
                s.line,
                s.failure.clone().unwrap_or_default()
            )),
        ));
    }
    aborted.map(|a| ("step".into(), Some(a.to_string())))
}

/// The scenario's outcome from its whole-run checks alone (no steps ran), as for a log
/// checked offline: a negative scenario passes when its expected check failed.
pub fn checks_outcome(scenario: &Scenario, checks: &[CheckOutcome]) -> (Outcome, String) {
    verdict(scenario, checks, &[], false, None)
}

fn verdict(
    scenario: &Scenario,
    checks: &[CheckOutcome],
    steps: &[StepReport],
    step_failed: bool,
    aborted: Option<&str>,
) -> (Outcome, String) {
    let failed = checks.iter().any(CheckOutcome::failed) || step_failed;
    let first = first_failure(checks, steps, aborted);
    match (&scenario.expected_failure, failed) {
        (None, false) => (Outcome::Passed, "all checks passed".into()),
        (None, true) => (Outcome::Failed, first.and_then(|f| f.1).unwrap_or_default()),
        (Some(ex), false) => (
            Outcome::UnexpectedPass,
            format!(
                "expected `{}` to fail, but every check passed",
                ex.check.name()
            ),
        ),
        (Some(ex), true) => {
            let hit = checks
                .iter()
                .find(|c| c.failed() && c.check == ex.check.name())
                .map(|c| c.first.clone());
            let step_hit = ex.check == CheckName::Step && step_failed;
            let signal_ok = |v: &Option<Violation>| {
                ex.signal
                    .is_none_or(|s| v.as_ref().is_some_and(|v| v.signal == s.name()))
            };
            match hit {
                Some(v) if signal_ok(&v) => (
                    Outcome::ExpectedFailure,
                    format!(
                        "failed as expected: {}",
                        v.map_or(String::new(), |v| v.to_string())
                    ),
                ),
                _ if step_hit => (
                    Outcome::ExpectedFailure,
                    format!(
                        "failed as expected: {}",
                        first.and_then(|f| f.1).unwrap_or_default()
                    ),
                ),
                _ => (
                    Outcome::WrongFailure,
                    format!(
                        "expected `{}` to fail, but: {}",
                        ex.check.name(),
                        first.and_then(|f| f.1).unwrap_or_default()
                    ),
                ),
            }
        }
    }
}

#[expect(
    clippy::too_many_arguments,
    reason = "the step's whole context, kept in one place"
)]
fn step_tick<T: Transport + ?Sized>(
    kind: &StepKind,
    checks: &Checks,
    st: &mut StepState,
    now: TimeNs,
    master: &mut Master,
    obs: &Observed,
    faults: &[(TimeNs, FaultEvent)],
    transport: &mut T,
    tx: &mut Vec<CanFrame>,
    expected: &mut Vec<(Board, FaultCode)>,
) -> Progress {
    let first = st.deadline.is_none();
    let elapsed = now.since(st.start);
    let late = |st: &StepState| st.deadline.is_some_and(|d| now > d);
    match *kind {
        StepKind::Enable {
            servo,
            gear,
            stage,
            within_ns,
        } => {
            if first {
                st.deadline = Some(st.start + DurationNs(within_ns));
                master.servo = Setpoint {
                    target: obs.servo.position.max(0.0),
                    speed: 0.0,
                };
                master.gear = Setpoint {
                    target: obs.gear.position,
                    speed: 0.0,
                };
                master.stage = Setpoint {
                    target: obs.stage.position.max(0.0),
                    speed: 0.0,
                };
            }
            let wanted = [(servo, &obs.servo), (gear, &obs.gear), (stage, &obs.stage)];
            if wanted.iter().all(|(w, s)| !*w || s.state == state::ENABLED) {
                return Progress::Done;
            }
            // Requests are resent every 20 ms until the boards report enabled (one may be
            // lost, or a board still booting). A board left in E-stop or fault by an earlier
            // run is released and reset first: `enable` is the operator's reset.
            if now >= st.next_resend {
                st.next_resend = now + HEARTBEAT_PERIOD;
                let stuck = wanted
                    .iter()
                    .any(|(w, s)| *w && matches!(s.state, state::FAULT | state::ESTOP));
                if stuck {
                    tx.extend(master.release_and_reset(servo, gear, stage));
                } else {
                    tx.extend(master.drive_control(1, servo, gear, stage));
                }
            }
            if late(st) {
                let states: Vec<String> = wanted
                    .iter()
                    .zip(["servo", "gear", "stage"])
                    .filter(|((w, _), _)| *w)
                    .map(|((_, s), n)| format!("{n}={}", state_name(s.state)))
                    .collect();
                return Progress::Failed(format!(
                    "drives not enabled within {}: {}",
                    DurationNs(within_ns),
                    states.join(", ")
                ));
            }
            Progress::Running
        }
        StepKind::Insert {
            depth_mm,
            speed_mm_s,
            within_ns,
        }
        | StepKind::Retract {
            depth_mm,
            speed_mm_s,
            within_ns,
        } => {
            if first {
                master.stage = Setpoint {
                    target: depth_mm,
                    speed: speed_mm_s,
                };
                match within_ns {
                    Some(ns) => st.deadline = Some(st.start + DurationNs(ns)),
                    None => return Progress::Done,
                }
            }
            arrive(
                st,
                now,
                (obs.stage.position - depth_mm).abs() <= DEPTH_TOL_MM,
                || {
                    format!(
                        "stage at {:.2} mm, target {depth_mm} mm",
                        obs.stage.position
                    )
                },
            )
        }
        StepKind::Rotate {
            theta1_deg,
            speed_deg_s,
            within_ns,
        } => {
            if first {
                master.gear = Setpoint {
                    target: theta1_deg,
                    speed: speed_deg_s,
                };
                match within_ns {
                    Some(ns) => st.deadline = Some(st.start + DurationNs(ns)),
                    None => return Progress::Done,
                }
            }
            arrive(
                st,
                now,
                (obs.gear.position - theta1_deg).abs() <= ANGLE_TOL_DEG,
                || format!("θ1 at {:.2}°, target {theta1_deg}°", obs.gear.position),
            )
        }
        StepKind::Grasp {
            target,
            speed_mm_s,
            within_ns,
        } => match target {
            GraspTarget::Stroke { stroke_mm } => {
                if first {
                    master.servo = Setpoint {
                        target: stroke_mm,
                        speed: speed_mm_s,
                    };
                    match within_ns {
                        Some(ns) => st.deadline = Some(st.start + DurationNs(ns)),
                        None => return Progress::Done,
                    }
                }
                arrive(
                    st,
                    now,
                    (obs.servo.position - stroke_mm).abs() <= STROKE_TOL_MM,
                    || {
                        format!(
                            "stroke at {:.3} mm, target {stroke_mm} mm",
                            obs.servo.position
                        )
                    },
                )
            }
            GraspTarget::Until(SignalCondition { signal, condition }) => {
                if first {
                    // Reel towards full travel, never past the stroke bound in force; stop
                    // where the condition first holds.
                    let reel_to = GRASP_UNTIL_REEL_MM.min(checks.stroke.range_mm.hi);
                    master.servo = Setpoint {
                        target: reel_to,
                        speed: speed_mm_s,
                    };
                    // `no_wait` makes no sense for "until": wait for the condition, bounded.
                    st.deadline = Some(
                        st.start
                            + within_ns.map_or_else(
                                || motion_deadline(GRASP_UNTIL_REEL_MM, speed_mm_s),
                                DurationNs,
                            ),
                    );
                }
                let v = obs.get(signal);
                if !st.frozen && condition.holds(v) {
                    st.frozen = true;
                    master.servo.target = obs.servo.position;
                    return Progress::Done;
                }
                if late(st) {
                    return Progress::Failed(format!(
                        "{} = {v:.3} never reached {condition}",
                        signal.name()
                    ));
                }
                Progress::Running
            }
        },
        StepKind::Release {
            speed_mm_s,
            within_ns,
        } => {
            if first {
                master.servo = Setpoint {
                    target: 0.0,
                    speed: speed_mm_s,
                };
                match within_ns {
                    Some(ns) => st.deadline = Some(st.start + DurationNs(ns)),
                    None => return Progress::Done,
                }
            }
            arrive(st, now, obs.servo.position <= STROKE_TOL_MM * 2.0, || {
                format!("stroke at {:.3} mm, target 0 mm", obs.servo.position)
            })
        }
        StepKind::Expect {
            expect: SignalCondition { signal, condition },
            within_ns,
        } => {
            if first {
                st.deadline = Some(st.start + DurationNs(within_ns));
            }
            let v = obs.get(signal);
            if condition.holds(v) {
                return Progress::Done;
            }
            if late(st) {
                return Progress::Failed(format!(
                    "{} = {v:.3}, expected {condition} within {}",
                    signal.name(),
                    DurationNs(within_ns)
                ));
            }
            Progress::Running
        }
        StepKind::Hold {
            hold: SignalCondition { signal, condition },
            for_ns,
        } => {
            st.deadline.get_or_insert(st.start + DurationNs(for_ns));
            let v = obs.get(signal);
            if !condition.holds(v) {
                return Progress::Failed(format!(
                    "{} = {v:.3} left {condition} after {}",
                    signal.name(),
                    elapsed
                ));
            }
            if elapsed >= DurationNs(for_ns) {
                Progress::Done
            } else {
                Progress::Running
            }
        }
        StepKind::Wait { for_ns } => {
            st.deadline.get_or_insert(st.start + DurationNs(for_ns));
            if elapsed >= DurationNs(for_ns) {
                Progress::Done
            } else {
                Progress::Running
            }
        }
        StepKind::EStop => {
            expect_own_estop(expected);
            tx.extend(master.estop(0));
            Progress::Done
        }
        StepKind::Inject { fault } => match kin::injection(fault) {
            // The harness's own fault: it stops sending its heartbeat.
            None => {
                master.heartbeat_on = false;
                Progress::Done
            }
            // The twin's: in-process directly, a spawned twin through its control channel;
            // real boards cannot be told to fail (the step fails with why).
            Some(injection) => match transport.inject(&injection) {
                Ok(()) => Progress::Done,
                Err(e) => Progress::Failed(e.to_string()),
            },
        },
        StepKind::ExpectFault {
            board,
            code,
            within_ns,
        } => {
            if first {
                st.deadline = Some(st.start + DurationNs(within_ns));
            }
            // Faults raised since the previous step started count: injection and its
            // effect can land in the same tick.
            let window_start = TimeNs(st.start.0.saturating_sub(within_ns));
            if faults
                .iter()
                .any(|(t, e)| *t >= window_start && e.active && e.board == board && e.code == code)
            {
                return Progress::Done;
            }
            if late(st) {
                return Progress::Failed(
                    format!(
                        "no {board:?} {code:?} fault within {}",
                        DurationNs(within_ns)
                    )
                    .to_lowercase(),
                );
            }
            Progress::Running
        }
    }
}

/// The faults a scenario's `expect_fault` steps wait for: not unexpected when they come.
pub fn expected_fault_codes(scenario: &Scenario) -> Vec<(Board, FaultCode)> {
    scenario
        .steps
        .iter()
        .filter_map(|s| match s.kind {
            StepKind::ExpectFault { board, code, .. } => Some((board, code)),
            _ => None,
        })
        .collect()
}

/// The boards' `EStop` fault events are the expected answer to the harness's own stop.
fn expect_own_estop(expected: &mut Vec<(Board, FaultCode)>) {
    expected.extend([
        (Board::Servo, FaultCode::EStop),
        (Board::Gear, FaultCode::EStop),
        (Board::Stage, FaultCode::EStop),
    ]);
}

fn arrive(
    st: &StepState,
    now: TimeNs,
    arrived: bool,
    describe: impl FnOnce() -> String,
) -> Progress {
    if arrived {
        Progress::Done
    } else if st.deadline.is_some_and(|d| now > d) {
        Progress::Failed(format!(
            "deadline of {} missed: {}",
            st.deadline.map_or(DurationNs::ZERO, |d| d.since(st.start)),
            describe()
        ))
    } else {
        Progress::Running
    }
}

fn state_name(s: u8) -> &'static str {
    match s {
        state::BOOT => "boot",
        state::DISABLED => "disabled",
        state::ENABLED => "enabled",
        state::FAULT => "fault",
        state::ESTOP => "estop",
        _ => "unknown",
    }
}
