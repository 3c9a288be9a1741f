//! The virtual controller boards: what the servo, gear-motor, stage and joint-sensor
//! firmware does with the bus, as pure state machines.
//!
//! # Safe state
//! A drive that loses its master (no `MasterHeartbeat` for [`BoardsConfig::heartbeat_timeout_ms`])
//! or its commands (none for [`BoardsConfig::command_timeout_ms`] while enabled) goes to
//! `Fault` with the `Watchdog` bit and **de-energises**: the servo gives no torque, so the
//! torsion springs open the fingers to their rest posture and release the viscera (the
//! springs store little energy, so this motion is gentle and bounded); the gear motor
//! gives no torque and its gearbox friction holds the side fingers where they are (turning
//! them blind inside a carcass could tear it); the stage brakes where it is (retracting
//! blind with closed fingers would pull tissue). Nothing moves under power until the
//! harness sends `DriveControl FaultReset` and then `Enable`. An emergency stop does the
//! same and latches `EStop` until it is released and reset.

use can_protocol::catalog::MessageSpec;
use can_protocol::e2e::{Freshness, Sequence};
use can_protocol::vocab::{BoardState, DriveRequest, FaultCode, ValueTable};
use serde::{Deserialize, Serialize};

use crate::model::DriveInput;
use hil_time::{DurationNs, TimeNs};

/// Firmware timing and thresholds. Values are choices (the paper has no electronics);
/// each says why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoardsConfig {
    /// Time from power-on to `Disabled` (boards report `Boot` until then).
    pub boot_ms: u64,
    /// Master heartbeat silence that trips the watchdog: 5 missed 20 ms heartbeats, so a
    /// single delayed frame on a loaded bus does not stop a grasp.
    pub heartbeat_timeout_ms: u64,
    /// Command silence that trips an enabled drive's watchdog: 5 missed 10 ms commands.
    pub command_timeout_ms: u64,
    /// Position error, speed and current that, held for `stall_ms`, mean a stall.
    pub stall_ms: u64,
    /// Fraction of the current limit above which a drive that does not move is stalled.
    pub stall_current_fraction: f64,
    /// The servo reports `TendonSlack` when it has reeled at least this far ...
    pub tendon_check_min_stroke_mm: f64,
    /// ... yet draws less than this current (the springs alone load the tendon more).
    pub tendon_slack_current_a: f64,
    /// The servo reports `TendonBreak` when it has reeled this far past full bend: an
    /// intact tendon stops at the chamfers long before.
    pub tendon_break_overtravel_mm: f64,
    /// Full-bend tendon stroke (eq. 3 at the Table 1 limits, rest → θ2 = 86°, θ3 = −37°).
    pub full_bend_stroke_mm: f64,
    /// Soft limit of the side-finger rotation |θ1| (Table 1).
    pub gear_limit_deg: f64,
    /// Soft limit of the stage depth.
    pub stage_limit_mm: f64,
    /// Current limit of the stage drive (its command carries none).
    pub stage_current_limit_a: f64,
}

impl Default for BoardsConfig {
    fn default() -> Self {
        Self {
            boot_ms: 50,
            heartbeat_timeout_ms: 100,
            command_timeout_ms: 50,
            stall_ms: 200,
            stall_current_fraction: 0.9,
            tendon_check_min_stroke_mm: 2.0,
            tendon_slack_current_a: 0.02,
            tendon_break_overtravel_mm: 2.0,
            full_bend_stroke_mm: 9.4,
            gear_limit_deg: 90.0,
            stage_limit_mm: 250.0,
            stage_current_limit_a: 3.0,
        }
    }
}

/// The nodes the twin emulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoardId {
    /// Tendon roller servo.
    Servo,
    /// Side-finger gear motor.
    Gear,
    /// Insertion stage.
    Stage,
    /// Knuckle angle sensors.
    Sensor,
}

impl BoardId {
    /// All boards, in ID order.
    pub const ALL: [BoardId; 4] = [
        BoardId::Servo,
        BoardId::Gear,
        BoardId::Stage,
        BoardId::Sensor,
    ];
    /// Their names ([`BoardId::name`]), in the same order.
    pub const NAMES: [&'static str; 4] = ["servo", "gear", "stage", "sensor"];

    /// Its name in files and the control channel (`servo`), as serde writes it.
    pub const fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// Fault bits of a status frame (`FaultStall` = bit 0 … `FaultEStop` = bit 5). Bit 4 is
/// `FaultTendon` on the servo and `FaultLimit` on the other drives.
pub mod fault_bit {
    /// Stall.
    pub const STALL: u8 = 1 << 0;
    /// Overcurrent.
    pub const OVERCURRENT: u8 = 1 << 1;
    /// Watchdog.
    pub const WATCHDOG: u8 = 1 << 2;
    /// Invalid or stale command.
    pub const COMMAND: u8 = 1 << 3;
    /// Tendon (servo) or limit (gear, stage).
    pub const TENDON_OR_LIMIT: u8 = 1 << 4;
    /// Emergency stop.
    pub const ESTOP: u8 = 1 << 5;
}

/// What a drive measures, handed to its firmware every tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveReading {
    /// Position (stroke mm, θ1 deg or depth mm).
    pub position: f64,
    /// Speed in the same unit per second.
    pub speed: f64,
    /// Motor current.
    pub current_a: f64,
}

/// The firmware of one drive board (servo, gear or stage).
#[derive(Debug, Clone)]
pub struct Drive {
    /// Which board.
    pub id: BoardId,
    /// Its state.
    pub state: BoardState,
    /// Latched fault bits (see [`fault_bit`]).
    pub faults: u8,
    /// Fault codes raised and not yet cleared, one bit per `FaultCode` value: a status
    /// bit can stand for two codes (`FaultTendon`: slack, then break), each is reported.
    active_codes: u16,
    /// Follows commands while enabled.
    pub output: DriveInput,
    last_command: Option<TimeNs>,
    command_freshness: Freshness,
    stall_since: Option<TimeNs>,
    slack_since: Option<TimeNs>,
    events: Vec<(FaultCode, bool)>,
}

impl Drive {
    /// A board that has just been powered.
    pub fn new(id: BoardId) -> Self {
        Self {
            id,
            state: BoardState::Boot,
            faults: 0,
            active_codes: 0,
            output: DriveInput::default(),
            last_command: None,
            command_freshness: Freshness::default(),
            stall_since: None,
            slack_since: None,
            events: Vec::new(),
        }
    }

    /// Fault events raised or cleared since the last call (usually none: then nothing is
    /// allocated).
    pub fn take_events(&mut self) -> Vec<(FaultCode, bool)> {
        std::mem::take(&mut self.events)
    }

    fn report(&mut self, code: FaultCode) {
        let mask = 1u16 << code.raw();
        if self.active_codes & mask == 0 {
            self.active_codes |= mask;
            self.events.push((code, true));
        }
    }

    fn raise(&mut self, code: FaultCode, bit: u8, to_fault: bool) {
        self.report(code);
        self.faults |= bit;
        if to_fault && !matches!(self.state, BoardState::EStop) {
            self.state = BoardState::Fault;
            self.output.enabled = false;
        }
    }

    /// A command frame with a bad CRC, a range violation or a stale counter: not acted
    /// on, flagged, and reported once.
    pub fn reject_command(&mut self, stale: bool) {
        let code = if stale {
            FaultCode::CommandStale
        } else {
            FaultCode::CommandInvalid
        };
        if self.faults & fault_bit::COMMAND == 0 {
            self.events.push((code, true));
        }
        self.faults |= fault_bit::COMMAND;
    }

    /// A checked position command: (target, speed limit, current limit).
    pub fn command(&mut self, now: TimeNs, counter: u8, setpoint: (f64, f64, f64)) {
        match self.command_freshness.observe(counter) {
            Sequence::Repeated => return self.reject_command(true),
            Sequence::First | Sequence::Fresh { .. } | Sequence::Broken { .. } => {}
        }
        self.last_command = Some(now);
        if self.state == BoardState::Enabled {
            (
                self.output.target,
                self.output.speed_limit,
                self.output.current_limit_a,
            ) = setpoint;
        }
    }

    /// Enable / disable / fault reset. `master_alive` gates enabling.
    pub fn control(
        &mut self,
        request: DriveRequest,
        now: TimeNs,
        reading: DriveReading,
        master_alive: bool,
        estop_latched: bool,
    ) {
        match request {
            DriveRequest::Enable if self.state == BoardState::Disabled && master_alive => {
                self.state = BoardState::Enabled;
                // Hold where it is until the first command arrives: never jump.
                self.output = DriveInput {
                    enabled: true,
                    target: reading.position,
                    speed_limit: 0.0,
                    current_limit_a: 0.0,
                };
                self.last_command = Some(now);
                self.stall_since = None;
            }
            DriveRequest::Disable if self.state == BoardState::Enabled => {
                self.state = BoardState::Disabled;
                self.output.enabled = false;
            }
            DriveRequest::FaultReset
                if matches!(self.state, BoardState::Fault | BoardState::EStop)
                    && !estop_latched =>
            {
                self.state = BoardState::Disabled;
                self.clear_faults();
            }
            DriveRequest::FaultReset if self.state == BoardState::Disabled && !estop_latched => {
                self.clear_faults()
            }
            _ => {}
        }
    }

    fn clear_faults(&mut self) {
        for &code in FaultCode::ALL {
            if self.active_codes & (1u16 << code.raw()) != 0 {
                self.events.push((code, false));
            }
        }
        self.active_codes = 0;
        self.faults = 0;
        self.command_freshness.reset();
    }

    /// Emergency stop: cut the drive and latch.
    pub fn estop(&mut self) {
        if self.state != BoardState::Boot {
            self.raise(FaultCode::EStop, fault_bit::ESTOP, false);
            self.state = BoardState::EStop;
            self.output.enabled = false;
        }
    }

    /// One firmware tick: boot, watchdogs, stall, over-current, limits and tendon checks.
    pub fn tick(
        &mut self,
        now: TimeNs,
        reading: DriveReading,
        master_alive: bool,
        cfg: &BoardsConfig,
    ) {
        if self.state == BoardState::Boot {
            if now >= TimeNs(DurationNs::from_ms(cfg.boot_ms).0) {
                self.state = BoardState::Disabled;
            }
            return;
        }
        if self.state != BoardState::Enabled {
            self.stall_since = None;
            self.slack_since = None;
            return;
        }
        let command_age = self
            .last_command
            .map_or(DurationNs(u64::MAX), |t| now.since(t));
        if !master_alive || command_age > DurationNs::from_ms(cfg.command_timeout_ms) {
            return self.raise(FaultCode::Watchdog, fault_bit::WATCHDOG, true);
        }
        let limit = self.output.current_limit_a;
        if limit > 0.0 && reading.current_a > limit * 1.2 + 0.05 {
            return self.raise(FaultCode::Overcurrent, fault_bit::OVERCURRENT, true);
        }
        let error = (self.output.target - reading.position).abs();
        let stuck = error > self.position_tolerance()
            && reading.speed.abs() < self.position_tolerance()
            && limit > 0.0
            && reading.current_a >= limit * cfg.stall_current_fraction;
        if stuck {
            let since = *self.stall_since.get_or_insert(now);
            if now.since(since) >= DurationNs::from_ms(cfg.stall_ms) {
                return self.raise(FaultCode::Stall, fault_bit::STALL, true);
            }
        } else {
            self.stall_since = None;
        }
        match self.id {
            BoardId::Servo => self.check_tendon(now, reading, cfg),
            BoardId::Gear if reading.position.abs() > cfg.gear_limit_deg + 1.0 => {
                self.raise(FaultCode::Limit, fault_bit::TENDON_OR_LIMIT, true)
            }
            BoardId::Stage if reading.position > cfg.stage_limit_mm => {
                self.raise(FaultCode::Limit, fault_bit::TENDON_OR_LIMIT, true)
            }
            _ => {}
        }
    }

    fn check_tendon(&mut self, now: TimeNs, reading: DriveReading, cfg: &BoardsConfig) {
        if reading.position > cfg.full_bend_stroke_mm + cfg.tendon_break_overtravel_mm {
            return self.raise(FaultCode::TendonBreak, fault_bit::TENDON_OR_LIMIT, true);
        }
        if reading.position > cfg.tendon_check_min_stroke_mm
            && reading.current_a < cfg.tendon_slack_current_a
        {
            let since = *self.slack_since.get_or_insert(now);
            if now.since(since) >= DurationNs::from_ms(50) {
                self.raise(FaultCode::TendonSlack, fault_bit::TENDON_OR_LIMIT, false);
            }
        } else {
            self.slack_since = None;
        }
    }

    fn position_tolerance(&self) -> f64 {
        match self.id {
            BoardId::Servo => 0.2,
            BoardId::Gear => 1.0,
            _ => 1.0,
        }
    }
}

/// Whether a command's physical values lie inside its DBC ranges (the generated decoder
/// accepts every bit pattern; the firmware must not act on what the DBC forbids).
pub fn in_dbc_range(spec: &MessageSpec, message: &can_protocol::messages::Messages) -> bool {
    message.signals().all(|(s, v)| {
        v >= s.min - s.factor / 2.0 && v <= s.max + s.factor / 2.0
            || s.name == "Counter"
            || s.name == "Crc"
    }) && spec.id == message.id()
}
