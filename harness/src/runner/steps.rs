//! The steps: one function per step kind, each given the same small context, called once
//! per tick until it is done or has failed. [`tick`] only dispatches.

use can_protocol::CanFrame;
use hil_time::{DurationNs, TimeNs};
use transport::TransportError;
use twin::injection::FaultChange;

use super::master::{Drives, HEARTBEAT_PERIOD, Master, Setpoint};
use can_protocol::vocab::{BoardState, DriveRequest, EStopSource};

use crate::observe::{DriveStatus, FaultEvent, Observed};
use crate::scenario::model::{BoardId, FaultCode};
use crate::scenario::model::{
    Checks, Condition, Fault, FaultClear, GraspTarget, Signal, SignalCondition, StepKind,
};

/// How far a `grasp until` reels at most: past full bend (9.35 mm), inside the reel travel.
const GRASP_UNTIL_REEL_MM: f64 = 12.0;
/// Position tolerances for "arrived".
const STROKE_TOL_MM: f64 = 0.1;
const ANGLE_TOL_DEG: f64 = 0.5;
const DEPTH_TOL_MM: f64 = 0.5;

/// Where a step stands after a tick.
#[derive(Debug)]
pub(crate) enum Progress {
    Running,
    Done,
    Failed(String),
}

/// What a step remembers between ticks.
#[derive(Debug)]
pub(crate) struct StepState {
    pub start: TimeNs,
    /// Set on the step's first tick (its deadline, or its end for a timed step).
    pub deadline: Option<TimeNs>,
    frozen: bool,
    next_resend: TimeNs,
    /// The drives' status reports counted when the step began, in [`DRIVES`]' order.
    reports_at_start: [u64; 3],
}

impl StepState {
    pub fn new(start: TimeNs) -> Self {
        Self {
            start,
            deadline: None,
            frozen: false,
            next_resend: start,
            reports_at_start: [0; 3],
        }
    }
}

/// The boards that report a drive status, in [`BoardId`]'s order.
const DRIVES: [BoardId; 3] = [BoardId::Servo, BoardId::Gear, BoardId::Stage];

/// What a step's failure adds for drives that sent no status since it began.
const NO_STATUS_HINT: &str = "is the board powered, on the bus, and at 500 kbit/s?";

/// Everything a step may look at or act on in one tick.
pub(crate) struct StepCtx<'a> {
    pub now: TimeNs,
    pub st: &'a mut StepState,
    pub master: &'a mut Master,
    /// The measured state at the end of the last tick.
    pub obs: &'a Observed,
    /// Every fault event seen so far.
    pub faults: &'a [(TimeNs, FaultEvent)],
    /// The checks in force during this step.
    pub checks: &'a Checks,
    /// Frames to send in this tick, besides the master's cyclic ones.
    pub tx: &'a mut Vec<CanFrame>,
    /// Starts or ends a fault in the twin behind the transport.
    pub inject: &'a mut dyn FnMut(&FaultChange) -> Result<(), TransportError>,
}

impl StepCtx<'_> {
    fn first(&self) -> bool {
        self.st.deadline.is_none()
    }

    fn late(&self) -> bool {
        self.st.deadline.is_some_and(|d| self.now > d)
    }

    /// Counts the drives' status reports so far (on a step's first tick): see
    /// [`StepCtx::fresh`].
    fn mark_reports(&mut self) {
        let o = self.obs;
        self.st.reports_at_start = DRIVES.map(|b| o.drive(b).map_or(0, |s| s.reports));
    }

    /// Whether the drive `board` has reported since the step began. A step that ends on a
    /// drive's status ends on a fresh one: the last may predate a fault the board latched,
    /// or the board falling silent.
    fn fresh(&self, board: BoardId) -> bool {
        let at_start = self.st.reports_at_start.get(board as usize);
        matches!((self.obs.drive(board), at_start), (Some(s), Some(&n)) if s.reports > n)
    }

    /// Sets the deadline `within` after the start, once.
    fn deadline(&mut self, within: DurationNs) {
        if self.first() {
            self.st.deadline = Some(self.st.start + within);
        }
    }
}

/// One tick of the step `kind`.
pub(crate) fn tick(kind: &StepKind, cx: &mut StepCtx) -> Progress {
    match *kind {
        StepKind::Enable {
            servo,
            gear,
            stage,
            within,
        } => enable(cx, Drives { servo, gear, stage }, within),
        StepKind::Insert {
            depth_mm,
            speed_mm_s,
            within,
        }
        | StepKind::Retract {
            depth_mm,
            speed_mm_s,
            within,
        } => move_to(cx, Axis::Stage, depth_mm, speed_mm_s, within),
        StepKind::Rotate {
            theta1_deg,
            speed_deg_s,
            within,
        } => move_to(cx, Axis::Gear, theta1_deg, speed_deg_s, within),
        StepKind::Grasp {
            target: GraspTarget::Stroke { stroke_mm },
            speed_mm_s,
            within,
        } => reel_to(cx, Reel::Grasp(stroke_mm), speed_mm_s, within),
        StepKind::Grasp {
            target: GraspTarget::Until(until),
            speed_mm_s,
            within,
        } => grasp_until(cx, until, speed_mm_s, within),
        StepKind::Release {
            to_stroke_mm,
            speed_mm_s,
            within,
        } => reel_to(cx, Reel::Release(to_stroke_mm), speed_mm_s, within),
        StepKind::Expect { expect, within } => expect_within(cx, expect, within),
        StepKind::Hold { hold, duration } => hold_for(cx, hold, duration),
        StepKind::Wait { duration } => wait(cx, duration),
        StepKind::EStop => {
            cx.tx.extend(cx.master.estop(EStopSource::Operator));
            Progress::Done
        }
        StepKind::Inject { ref fault } => inject(cx, fault),
        StepKind::ExpectFault {
            board,
            code,
            within,
        } => expect_fault(cx, board, code, within),
        StepKind::ClearFault { ref fault } => clear_fault(cx, fault),
    }
}

fn enable(cx: &mut StepCtx, drives: Drives, within: DurationNs) -> Progress {
    let obs = cx.obs;
    if cx.first() {
        cx.deadline(within);
        // Hold where each drive is: enabling never moves anything.
        cx.master.servo = hold_at(obs.servo.position.max(0.0));
        cx.master.gear = hold_at(obs.gear.position);
        cx.master.stage = hold_at(obs.stage.position.max(0.0));
        cx.mark_reports();
    }
    let wanted = [
        (drives.servo, &obs.servo),
        (drives.gear, &obs.gear),
        (drives.stage, &obs.stage),
    ];
    // Enabled by a report that came after the step began: an older one may predate a
    // fault (or a board gone silent) that the next report would show.
    let fresh = DRIVES.map(|b| cx.fresh(b));
    if wanted
        .iter()
        .zip(fresh)
        .all(|((w, s), f)| !*w || (f && s.board_state() == Some(BoardState::Enabled)))
    {
        return Progress::Done;
    }
    // Requests are resent every 20 ms until the boards report enabled (one may be lost, or
    // a board still booting). A board left in E-stop or fault by an earlier run is
    // released and reset first: `enable` is the operator's reset.
    if cx.now >= cx.st.next_resend {
        cx.st.next_resend = cx.now + HEARTBEAT_PERIOD;
        let stuck = wanted.iter().any(|(w, s)| {
            *w && matches!(s.board_state(), Some(BoardState::Fault | BoardState::EStop))
        });
        if stuck {
            cx.tx.extend(cx.master.release_and_reset(drives));
        } else {
            cx.tx
                .extend(cx.master.drive_control(DriveRequest::Enable, drives));
        }
    }
    if cx.late() {
        let silent: Vec<&str> = wanted
            .iter()
            .zip(fresh)
            .zip(DRIVES)
            .filter(|(((w, _), f), _)| *w && !f)
            .map(|(_, b)| b.name())
            .collect();
        let silent = match silent.as_slice() {
            [] => String::new(),
            names => format!(
                " (no status from {} since the step began: {NO_STATUS_HINT})",
                names.join(", ")
            ),
        };
        return Progress::Failed(format!(
            "drives not enabled within {}: {}{silent}",
            within,
            states(&wanted)
        ));
    }
    Progress::Running
}

fn hold_at(target: f64) -> Setpoint {
    Setpoint { target, speed: 0.0 }
}

/// `servo=disabled, gear=enabled` for the drives asked for.
fn states(wanted: &[(bool, &DriveStatus); 3]) -> String {
    let names: Vec<String> = wanted
        .iter()
        .zip(["servo", "gear", "stage"])
        .filter(|((w, _), _)| *w)
        .map(|((_, s), n)| format!("{n}={}", s.state_name()))
        .collect();
    names.join(", ")
}

/// A motion: on the first tick the setpoint goes out; without a deadline (`no_wait`) the
/// step is done at once, else when the drive has arrived, or failed past the deadline.
///
/// Arrival is judged on a status the drive (`drive`) reported after the step began
/// ([`StepCtx::fresh`]).
fn motion(
    cx: &mut StepCtx,
    (within, drive): (Option<DurationNs>, BoardId),
    set: impl FnOnce(&mut Master),
    arrived: bool,
    describe: impl FnOnce() -> String,
) -> Progress {
    if cx.first() {
        set(cx.master);
        cx.mark_reports();
        match within {
            Some(ns) => cx.deadline(ns),
            None => return Progress::Done,
        }
    }
    let fresh = cx.fresh(drive);
    if arrived && fresh {
        Progress::Done
    } else if cx.late() {
        let took = cx
            .st
            .deadline
            .map_or(DurationNs::ZERO, |d| d.since(cx.st.start));
        let silent = if fresh {
            String::new()
        } else {
            format!(
                " (no status from the drive since the step began: the {} board; {NO_STATUS_HINT})",
                drive.name()
            )
        };
        Progress::Failed(format!("deadline of {took} missed: {}{silent}", describe()))
    } else {
        Progress::Running
    }
}

/// A drive moved to a position: the stage (depth, mm) or the gear (θ1, degrees).
#[derive(Clone, Copy)]
enum Axis {
    Stage,
    Gear,
}

fn move_to(
    cx: &mut StepCtx,
    axis: Axis,
    target: f64,
    speed: f64,
    within: Option<DurationNs>,
) -> Progress {
    let (at, tolerance) = match axis {
        Axis::Stage => (cx.obs.stage.position, DEPTH_TOL_MM),
        Axis::Gear => (cx.obs.gear.position, ANGLE_TOL_DEG),
    };
    let set = |m: &mut Master| match axis {
        Axis::Stage => m.stage = setpoint(target, speed),
        Axis::Gear => m.gear = setpoint(target, speed),
    };
    let arrived = (at - target).abs() <= tolerance;
    let drive = match axis {
        Axis::Stage => BoardId::Stage,
        Axis::Gear => BoardId::Gear,
    };
    motion(cx, (within, drive), set, arrived, || match axis {
        Axis::Stage => format!("stage at {at:.2} mm, target {target} mm"),
        Axis::Gear => format!("θ1 at {at:.2}°, target {target}°"),
    })
}

/// Where the tendon goes.
#[derive(Clone, Copy)]
enum Reel {
    /// In to a stroke.
    Grasp(f64),
    /// Out to a stroke, 0 mm for rest ("arrived" is one-sided, and twice as loose at rest:
    /// the springs settle the last tenth of a millimetre slowly).
    Release(f64),
}

fn reel_to(cx: &mut StepCtx, reel: Reel, speed_mm_s: f64, within: Option<DurationNs>) -> Progress {
    let at = cx.obs.servo.position;
    let (stroke_mm, arrived) = match reel {
        Reel::Grasp(s) => (s, (at - s).abs() <= STROKE_TOL_MM),
        Reel::Release(s) if s <= 0.0 => (0.0, at <= STROKE_TOL_MM * 2.0),
        Reel::Release(s) => (s, at <= s + STROKE_TOL_MM),
    };
    let set = |m: &mut Master| m.servo = setpoint(stroke_mm, speed_mm_s);
    motion(cx, (within, BoardId::Servo), set, arrived, || {
        format!("stroke at {at:.3} mm, target {stroke_mm} mm")
    })
}

fn setpoint(target: f64, speed: f64) -> Setpoint {
    Setpoint { target, speed }
}

/// Bound on a `grasp until` without `within_s`: 1.5× the time at the commanded speed + 1 s.
fn until_deadline(distance: f64, speed: f64) -> DurationNs {
    DurationNs::from_secs_f64(distance.abs() / speed.max(1e-6) * 1.5 + 1.0)
}

fn grasp_until(
    cx: &mut StepCtx,
    until: SignalCondition,
    speed_mm_s: f64,
    within: Option<DurationNs>,
) -> Progress {
    if cx.first() {
        // Reel towards full travel, never past the stroke bound in force; stop where the
        // condition first holds. `no_wait` makes no sense for "until": wait, bounded.
        let reel_to = GRASP_UNTIL_REEL_MM.min(cx.checks.stroke.range_mm.hi);
        cx.master.servo = setpoint(reel_to, speed_mm_s);
        let within = within.unwrap_or_else(|| until_deadline(GRASP_UNTIL_REEL_MM, speed_mm_s));
        cx.st.deadline = Some(cx.st.start + within);
    }
    let v = cx.obs.get(until.signal);
    if !cx.st.frozen && until.condition.holds(v) {
        cx.st.frozen = true;
        cx.master.servo.target = cx.obs.servo.position;
        return Progress::Done;
    }
    if cx.late() {
        return Progress::Failed(format!(
            "{} = {v:.3} never reached {}",
            until.signal.name(),
            until.condition
        ));
    }
    Progress::Running
}

fn expect_within(cx: &mut StepCtx, expect: SignalCondition, within: DurationNs) -> Progress {
    cx.deadline(within);
    let (signal, condition): (Signal, Condition) = (expect.signal, expect.condition);
    let v = cx.obs.get(signal);
    if condition.holds(v) {
        return Progress::Done;
    }
    if cx.late() {
        return Progress::Failed(format!(
            "{} = {v:.3}, expected {condition} within {}",
            signal.name(),
            within
        ));
    }
    Progress::Running
}

fn hold_for(cx: &mut StepCtx, hold: SignalCondition, duration: DurationNs) -> Progress {
    cx.deadline(duration);
    let elapsed = cx.now.since(cx.st.start);
    let v = cx.obs.get(hold.signal);
    if !hold.condition.holds(v) {
        return Progress::Failed(format!(
            "{} = {v:.3} left {} after {elapsed}",
            hold.signal.name(),
            hold.condition
        ));
    }
    done_after(elapsed, duration)
}

fn wait(cx: &mut StepCtx, duration: DurationNs) -> Progress {
    cx.deadline(duration);
    done_after(cx.now.since(cx.st.start), duration)
}

fn done_after(elapsed: DurationNs, duration: DurationNs) -> Progress {
    if elapsed >= duration {
        Progress::Done
    } else {
        Progress::Running
    }
}

fn inject(cx: &mut StepCtx, fault: &Fault) -> Progress {
    match fault {
        // The harness's own fault: it stops sending its heartbeat.
        Fault::HeartbeatStop => {
            cx.master.heartbeat_on = false;
            Progress::Done
        }
        Fault::Twin(injection) => change_twin(cx, FaultChange::Start(injection.clone())),
    }
}

fn clear_fault(cx: &mut StepCtx, fault: &FaultClear) -> Progress {
    match fault {
        // The heartbeat resumes with the next tick; boards whose watchdog tripped stay in
        // Fault until an `enable` resets them.
        FaultClear::HeartbeatStop => {
            cx.master.heartbeat_on = true;
            Progress::Done
        }
        // What a board latched meanwhile (a stall) stays until an `enable` resets it.
        FaultClear::Twin(clear) => change_twin(cx, FaultChange::Clear(clear.clone())),
    }
}

/// A fault of the twin starts or ends: in-process directly, a spawned twin through its
/// control channel; real boards cannot be told (the step fails with why).
fn change_twin(cx: &mut StepCtx, change: FaultChange) -> Progress {
    match (cx.inject)(&change) {
        Ok(()) => Progress::Done,
        Err(e) => Progress::Failed(e.to_string()),
    }
}

fn expect_fault(cx: &mut StepCtx, board: BoardId, code: FaultCode, within: DurationNs) -> Progress {
    cx.deadline(within);
    // Faults raised since the previous step started count: injection and its effect can
    // land in the same tick.
    let window_start = TimeNs(cx.st.start.0.saturating_sub(within.0));
    let seen = cx
        .faults
        .iter()
        .any(|(t, e)| *t >= window_start && e.active && e.board == board && e.code == code);
    if seen {
        return Progress::Done;
    }
    if cx.late() {
        return Progress::Failed(
            format!("no {board:?} {code:?} fault within {}", within).to_lowercase(),
        );
    }
    Progress::Running
}
