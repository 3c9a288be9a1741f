//! The master's side of the protocol: the heartbeat, the cyclic commands built from the
//! current setpoints, drive control and the emergency stop, each frame sealed with its
//! message's rolling counter.

use can_protocol::catalog;
use can_protocol::codec;
use can_protocol::e2e::Sequencer;
use can_protocol::messages::{GearCommand, Messages, ServoCommand, StageCommand};
use can_protocol::{CanFrame, encode};
use hil_time::{DurationNs, TimeNs};

/// Current limits the harness commands (the paper gives no motor data; these match the
/// twin's stated motors).
const SERVO_CURRENT_A: f64 = 2.5;
const GEAR_CURRENT_A: f64 = 2.0;
/// Commands go out every 10 ms and the heartbeat every 20 ms, as the DBC says.
pub(crate) const COMMAND_PERIOD: DurationNs = DurationNs::from_ms(10);
pub(crate) const HEARTBEAT_PERIOD: DurationNs = DurationNs::from_ms(20);

/// `DriveControl.Request` values.
pub(crate) mod request {
    pub const ENABLE: u8 = 1;
    pub const DISABLE: u8 = 2;
    pub const FAULT_RESET: u8 = 3;
}

/// `EStop.Source` values.
pub(crate) mod source {
    pub const OPERATOR: u8 = 0;
    pub const HARNESS_ABORT: u8 = 1;
    pub const CHECK_FAILED: u8 = 2;
}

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
            let state = if self.running { 2 } else { 3 };
            let uptime_ms = (now.0 / 1_000_000 % (1 << 32)) as f64;
            if let Some(m) = by_name(
                "MasterHeartbeat",
                &[("State", f64::from(state)), ("Uptime_ms", uptime_ms)],
            ) {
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
                out.extend(self.estop_frame(source::HARNESS_ABORT));
            }
        }
    }

    /// The three position commands from the setpoints. Setpoints are clamped into the
    /// DBC ranges: the harness never puts a command on the bus that a board must reject.
    fn commands(&mut self, out: &mut Vec<CanFrame>) {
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

    /// A `DriveControl` request to the addressed drives.
    pub fn drive_control(&mut self, request: u8, drives: Drives) -> Option<CanFrame> {
        let bit = |b: bool| f64::from(u8::from(b));
        let m = by_name(
            "DriveControl",
            &[
                ("Request", f64::from(request)),
                ("Servo", bit(drives.servo)),
                ("Gear", bit(drives.gear)),
                ("Stage", bit(drives.stage)),
            ],
        )?;
        self.frame(m)
    }

    /// Releases a latched E-stop and resets faults on the addressed drives (they stay
    /// disabled until the next enable request).
    pub fn release_and_reset(&mut self, drives: Drives) -> Vec<CanFrame> {
        self.running = true;
        let release =
            by_name("EStop", &[("Active", 0.0), ("Source", 0.0)]).and_then(|m| self.frame(m));
        let reset = self.drive_control(request::FAULT_RESET, drives);
        release.into_iter().chain(reset).collect()
    }

    /// Stops everything: from now on only the E-stop (and the heartbeat) go out.
    pub fn estop(&mut self, source: u8) -> Option<CanFrame> {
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
