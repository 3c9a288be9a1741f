//! The one path every frame takes, whatever its source — the live run, its wind-down
//! after a stop, or a recorded log read back by `harness check`: decoded, folded into the
//! measured state, checked, and its fault events sorted into expected and unexpected.
//!
//! ```text
//!  TimedFrame ─▶ on_frame ─▶ decode ─▶ Monitor::on_frame (bus health, cycle time)
//!                              │
//!                              ├─ Rx ─▶ Observed::update ─▶ FaultEvent ─▶ Monitor::on_fault
//!                              └─ Tx ─▶ the harness stopping the machine? (E-stop, disable all)
//!  end of tick ─▶ end_tick ─▶ clearances from the measured pose ─▶ Monitor::on_sample
//!                                       (plus the twin's ground truth, when there is one)
//! ```
//!
//! What a source adds is only its own: the live run sends, records and steps; the offline
//! check infers each frame's direction from the DBC and picks the checks of the step a
//! frame fell in. The checks cover the run until the harness stops the machine: after an
//! emergency stop or the final disable the springs move the fingers on their own.

use can_protocol::decode;
use can_protocol::messages::Messages;
use hil_time::TimeNs;
use transport::{Direction, TimedFrame};
use twin::model::HandGeometry;

use crate::checks::{BusCounters, CheckOutcome, Monitor};
use crate::kin;
use crate::observe::{FaultEvent, Observed};
use crate::scenario::model::{BoardId, FaultCode};
use crate::scenario::model::{Checks, Scenario, StepKind};

/// Cycle-time checks start once the boards have booted.
const WARMUP: hil_time::DurationNs = hil_time::DurationNs::from_ms(200);

/// What the end of a tick showed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TickSeen {
    /// The measured pose moved: a joint angle, the stroke, the gear or the stage depth.
    pub moved: bool,
    /// A safety check (joint limits, stroke, interference) failed in this tick.
    pub fatal: bool,
}

/// Frames in; measured state, clearances, check outcomes and fault events out.
#[derive(Debug)]
pub struct FramePath {
    measured: Observed,
    monitor: Monitor,
    geometry: HandGeometry,
    last_pose: ([[f64; 3]; 3], f64),
    last_drives: (f64, f64),
    expected: Vec<(BoardId, FaultCode)>,
    faults: Vec<(TimeNs, FaultEvent)>,
    stopped_at: Option<TimeNs>,
}

impl FramePath {
    /// A path for `scenario`: the faults its `expect_fault` steps wait for are expected.
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            measured: Observed {
                tension_n: f64::NAN,
                ..Observed::default()
            },
            monitor: Monitor::new(WARMUP),
            geometry: kin::geometry(scenario),
            last_pose: ([[f64::NAN; 3]; 3], f64::NAN),
            last_drives: (f64::NAN, f64::NAN),
            expected: expected_fault_codes(scenario),
            faults: Vec::new(),
            stopped_at: None,
        }
    }

    /// Measures the clearances against `hand` instead of the default hand in the
    /// scenario's carcass (the target's own hand, when it is known).
    pub fn set_hand(&mut self, hand: HandGeometry) {
        self.geometry = hand;
    }

    /// One frame, either way, checked with `checks`; the fault event it carried, if any.
    pub fn on_frame(&mut self, tf: &TimedFrame, checks: &Checks) -> Option<FaultEvent> {
        let decoded = decode(&tf.frame);
        self.monitor.on_frame(tf, &decoded, checks);
        let message = &decoded.ok()?.message;
        match tf.dir {
            Direction::Tx => {
                if self.stopped_at.is_none() && stops_the_machine(message) {
                    self.stopped_at = Some(tf.at);
                    // The boards' `EStop` events are the expected answer to the stop.
                    self.expected.extend(
                        [BoardId::Servo, BoardId::Gear, BoardId::Stage]
                            .map(|b| (b, FaultCode::EStop)),
                    );
                }
                None
            }
            Direction::Rx => {
                let ev = self.measured.update(message)?;
                let expected = self
                    .expected
                    .iter()
                    .any(|&(b, c)| b == ev.board && c == ev.code);
                self.monitor.on_fault(tf.at, ev, expected, checks);
                self.faults.push((tf.at, ev));
                Some(ev)
            }
        }
    }

    /// A frame that is not classic CAN (CAN FD or XL, in a bench log): foreign to this
    /// protocol, counted by bus health as malformed (`Monitor::on_foreign`).
    pub fn on_foreign(&mut self, at: TimeNs, raw_id: u32, len: usize, checks: &Checks) {
        self.monitor.on_foreign(at, raw_id, len, checks);
    }

    /// The end of a tick at `t`: clearances from the measured pose, then the samples
    /// checked — the measured state, and the twin's ground truth when there is one (its
    /// tendon tension becomes the measured `tension_n`, which no bench sensor gives).
    pub fn end_tick(&mut self, t: TimeNs, truth: Option<&Observed>, checks: &Checks) -> TickSeen {
        let moved = self.refresh();
        let before = self.monitor.fatal_violations();
        self.monitor.on_sample(t, &self.measured, truth, checks);
        if let Some(truth) = truth {
            self.measured.tension_n = truth.tension_n;
            // The viscera's state no board measures; the contact forces stay as the bus
            // reported them.
            let (m, t) = (&mut self.measured.grasp, &truth.grasp);
            m.torque_n_mm = t.torque_n_mm;
            m.viscera_depth_mm = t.viscera_depth_mm;
            m.slip_mm = t.slip_mm;
            m.arrows = t.arrows;
            m.known = t.known;
        }
        TickSeen {
            moved,
            fatal: self.monitor.fatal_violations() > before,
        }
    }

    /// The end of a tick after the harness stopped the machine: the measured pose is
    /// brought up to date, but no longer checked (the springs move the fingers now).
    pub fn end_tick_unchecked(&mut self) -> TickSeen {
        TickSeen {
            moved: self.refresh(),
            fatal: false,
        }
    }

    /// Whether the measured pose moved since the last tick; the clearances, which depend
    /// on the joint angles and the depth alone, are recomputed when those moved.
    fn refresh(&mut self) -> bool {
        let pose = (self.measured.theta_deg, self.measured.stage.position);
        let new_pose = pose != self.last_pose;
        if new_pose {
            kin::update_clearances(&self.geometry, &mut self.measured);
            self.last_pose = pose;
        }
        let drives = (self.measured.servo.position, self.measured.gear.position);
        let drives_moved = drives != self.last_drives;
        self.last_drives = drives;
        new_pose || drives_moved
    }

    /// The measured state so far.
    pub fn measured(&self) -> &Observed {
        &self.measured
    }

    /// Every fault event seen, with its time.
    pub fn faults(&self) -> &[(TimeNs, FaultEvent)] {
        &self.faults
    }

    /// When the harness first stopped the machine (E-stop, or a disable of every drive).
    pub fn stopped_at(&self) -> Option<TimeNs> {
        self.stopped_at
    }

    /// The verdict of every check at `end` (`checks`: those in force then), and what the
    /// bus carried; `error_frames` as the transport counted them.
    pub fn finish(
        self,
        end: TimeNs,
        checks: &Checks,
        error_frames: u64,
    ) -> (Vec<CheckOutcome>, BusCounters) {
        self.monitor.finish(end, checks, error_frames)
    }
}

/// The faults a scenario's `expect_fault` steps wait for: not unexpected when they come.
pub fn expected_fault_codes(scenario: &Scenario) -> Vec<(BoardId, FaultCode)> {
    scenario
        .steps
        .iter()
        .filter_map(|s| match s.kind {
            StepKind::ExpectFault { board, code, .. } => Some((board, code)),
            _ => None,
        })
        .collect()
}

/// An emergency stop, or a disable of every drive.
fn stops_the_machine(m: &Messages) -> bool {
    match m {
        Messages::EStop(e) => e.active_raw_val() == 1,
        Messages::DriveControl(d) => d.request_raw_val() == 2 && d.servo() && d.gear() && d.stage(),
        _ => false,
    }
}
