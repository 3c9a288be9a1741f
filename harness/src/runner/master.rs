//! The master's side of the protocol: the heartbeat, the cyclic commands built from the
//! current setpoints, drive control and the emergency stop, each frame sealed with its
//! message's rolling counter.

use can_protocol::catalog;
use can_protocol::e2e::Sequencer;
use can_protocol::messages::Messages;
use can_protocol::vocab::{
    DriveControlValues, DriveRequest, EStopActive, EStopSource, EStopValues, GearCommandValues,
    MasterHeartbeatValues, MasterState, ServoCommandValues, StageCommandValues,
};
use can_protocol::{CanFrame, encode};
use hil_time::{DurationNs, TimeNs};

/// Current limits the harness commands (the paper gives no motor data; these match the
/// twin's stated motors).
const SERVO_CURRENT_A: f64 = 2.5;
const GEAR_CURRENT_A: f64 = 2.0;
/// Commands go out every 10 ms and the heartbeat every 20 ms, as the DBC says.
pub(crate) const COMMAND_PERIOD: DurationNs = DurationNs::from_ms(10);
pub(crate) const HEARTBEAT_PERIOD: DurationNs = DurationNs::from_ms(20);

/// Where a drive is told to go, and how fast.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Setpoint {
    pub target: f64,
    pub speed: f64,
}

/// Which drives a request addresses.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Drives {
    pub servo: bool,
    pub gear: bool,
    pub stage: bool,
}

impl Drives {
    pub const ALL: Self = Self {
        servo: true,
        gear: true,
        stage: true,
    };
}

/// The master's side of the protocol.
pub(crate) struct Master {
    seq: Vec<Sequencer>,
    next_heartbeat: TimeNs,
    next_command: TimeNs,
    pub heartbeat_on: bool,
    running: bool,
    pub servo: Setpoint,
    pub gear: Setpoint,
    pub stage: Setpoint,
    refused: Option<String>,
}

impl Master {
    pub fn new() -> Self {
        Self {
            seq: vec![Sequencer::default(); catalog::MESSAGES.len()],
            next_heartbeat: TimeNs::ZERO,
            next_command: TimeNs::ZERO,
            heartbeat_on: true,
            running: true,
            servo: Setpoint::default(),
            gear: Setpoint::default(),
            stage: Setpoint::default(),
            refused: None,
        }
    }

    fn frame(&mut self, message: Messages) -> Option<CanFrame> {
        let counter = self.seq[message.index()].next_counter();
        encode(&message, counter).ok()
    }

    /// The frames due at `now`: the heartbeat, then the commands (or, once stopped, the
    /// repeated emergency stop instead).
    pub fn due(&mut self, now: TimeNs, out: &mut Vec<CanFrame>) {
        if self.heartbeat_on && now >= self.next_heartbeat {
            self.next_heartbeat = now + HEARTBEAT_PERIOD;
            let heartbeat = MasterHeartbeatValues {
                state: if self.running {
                    MasterState::Running
                } else {
                    MasterState::Aborting
                },
                uptime_ms: (now.0 / 1_000_000 % (1 << 32)) as f64,
            };
            if let Ok(m) = heartbeat.build() {
                out.extend(self.frame(m));
            }
        }
        if now >= self.next_command {
            self.next_command = now + COMMAND_PERIOD;
            if self.running {
                self.commands(out);
            } else {
                // After an emergency stop no motion command goes out: the stop is repeated
                // instead, every command period, until the run ends.
                out.extend(self.estop_frame(EStopActive::Stop, EStopSource::HarnessAbort));
            }
        }
    }

    /// The three position commands from the setpoints, exactly as set (rounded to the
    /// signal's step as the DBC scales it, never clamped): validation keeps every scenario
    /// target inside the DBC's command ranges, so a setpoint outside one is a harness bug —
    /// it is not sent, and [`Master::refused`] says why (the run then aborts with the stop).
    fn commands(&mut self, out: &mut Vec<CanFrame>) {
        let (s, g, d) = (self.servo, self.gear, self.stage);
        let commands = [
            ServoCommandValues {
                target_stroke_mm: s.target,
                speed_limit_mm_s: s.speed,
                current_limit_a: SERVO_CURRENT_A,
            }
            .build(),
            GearCommandValues {
                target_angle_deg: g.target,
                speed_limit_deg_s: g.speed,
                current_limit_a: GEAR_CURRENT_A,
            }
            .build(),
            StageCommandValues {
                target_depth_mm: d.target,
                speed_limit_mm_s: d.speed,
            }
            .build(),
        ];
        for command in commands {
            match command {
                Ok(m) => out.extend(self.frame(m)),
                Err(e) => {
                    self.refused.get_or_insert_with(|| e.to_string());
                }
            }
        }
    }

    /// Why a command was not sent (a setpoint outside its DBC range), once it happened.
    pub fn refused(&self) -> Option<&str> {
        self.refused.as_deref()
    }

    /// A `DriveControl` request to the addressed drives.
    pub fn drive_control(&mut self, request: DriveRequest, drives: Drives) -> Option<CanFrame> {
        let m = DriveControlValues {
            request,
            servo: drives.servo,
            gear: drives.gear,
            stage: drives.stage,
        }
        .build()
        .ok()?;
        self.frame(m)
    }

    /// Releases a latched E-stop and resets faults on the addressed drives (they stay
    /// disabled until the next enable request).
    pub fn release_and_reset(&mut self, drives: Drives) -> Vec<CanFrame> {
        self.running = true;
        let release = self.estop_frame(EStopActive::Released, EStopSource::Operator);
        let reset = self.drive_control(DriveRequest::FaultReset, drives);
        release.into_iter().chain(reset).collect()
    }

    /// Stops everything: from now on only the E-stop (and the heartbeat) go out.
    pub fn estop(&mut self, source: EStopSource) -> Option<CanFrame> {
        self.running = false;
        self.estop_frame(EStopActive::Stop, source)
    }

    fn estop_frame(&mut self, active: EStopActive, source: EStopSource) -> Option<CanFrame> {
        let m = EStopValues { active, source }.build().ok()?;
        self.frame(m)
    }
}
