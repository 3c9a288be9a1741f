//! [`Twin`]: the physics model and the virtual boards behind one CAN interface.
//!
//! Feed it received frames with [`Twin::handle`], advance it with [`Twin::step`], and
//! send on what `step` returns. Same config, seed and inputs give bit-identical frames.

use can_protocol::catalog::{self, MessageSpec};
use can_protocol::codec::DecodeError;
use can_protocol::e2e::{Freshness, Sequencer};
use can_protocol::messages::Messages;
use can_protocol::vocab::{
    BoardState, DriveRequest, FaultCode, FingerContactValues, GearCommandValues, GearFaultValues,
    GearHeartbeatValues, GearStatusValues, JointAnglesLeftValues, JointAnglesMiddleValues,
    JointAnglesRightValues, MessageValues, SensorFaultValues, SensorHeartbeatValues,
    ServoCommandValues, ServoFaultValues, ServoHeartbeatValues, ServoStatusValues,
    StageCommandValues, StageFaultValues, StageHeartbeatValues, StageStatusValues, ValueTable,
};
use can_protocol::{CanFrame, decode, encode};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::boards::{BoardId, BoardsConfig, Drive, DriveReading, fault_bit, in_dbc_range};
use crate::injection::{Clear, FaultChange, Injection, ScheduledFault, SensorJoint};
use crate::model::{self, Plant};
use hil_time::{DurationNs, TimeNs};

/// Period of the boards' firmware loop (and of the plant's outer step).
pub const FIRMWARE_TICK: DurationNs = DurationNs::from_ms(1);

/// Everything a twin is made from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The physics.
    pub model: model::TwinConfig,
    /// The firmware.
    pub boards: BoardsConfig,
    /// Faults that start by themselves.
    pub faults: Vec<ScheduledFault>,
}

impl Config {
    /// Reads a YAML or JSON file of the whole twin (`model:`, `boards:`, `faults:`; missing
    /// keys keep their defaults), the format of `twin serve --config`, and validates its
    /// model. I/O for the command lines' edge, like [`model::TwinConfig::from_file`].
    pub fn from_file(path: &std::path::Path) -> Result<Self, model::ConfigError> {
        let cfg: Self = model::config::parse_config_file(path)?;
        cfg.model.validate()?;
        Ok(cfg)
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Sensor {
    noise_std_deg: f64,
    offset_deg: [[f64; 3]; 3],
}

/// What a cyclic frame of the boards reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Report {
    /// A drive's status (`ServoStatus`, …).
    Status(BoardId),
    /// A board's heartbeat (`ServoHeartbeat`, …, `SensorHeartbeat`).
    Heartbeat(BoardId),
    /// A finger's joint angles (`JointAnglesMiddle`, …).
    Joints(Finger),
    /// The fingers' contact forces (`FingerContact`).
    Contact,
}

/// Every cyclic message the boards send, with its DBC entry (test: exactly the DBC's
/// cyclic messages not sent by the harness).
fn reports() -> [(Report, &'static MessageSpec); 11] {
    use BoardId::{Gear, Sensor, Servo, Stage};
    [
        (Report::Status(Servo), ServoStatusValues::spec()),
        (Report::Status(Gear), GearStatusValues::spec()),
        (Report::Status(Stage), StageStatusValues::spec()),
        (
            Report::Joints(Finger::Middle),
            JointAnglesMiddleValues::spec(),
        ),
        (Report::Joints(Finger::Left), JointAnglesLeftValues::spec()),
        (
            Report::Joints(Finger::Right),
            JointAnglesRightValues::spec(),
        ),
        (Report::Contact, FingerContactValues::spec()),
        (Report::Heartbeat(Servo), ServoHeartbeatValues::spec()),
        (Report::Heartbeat(Gear), GearHeartbeatValues::spec()),
        (Report::Heartbeat(Stage), StageHeartbeatValues::spec()),
        (Report::Heartbeat(Sensor), SensorHeartbeatValues::spec()),
    ]
}

#[derive(Debug, Clone, Copy)]
struct Cyclic {
    report: Report,
    period: DurationNs,
    next_due: TimeNs,
}

/// The twin: plant + boards + bus interface.
#[derive(Debug)]
pub struct Twin {
    cfg: Config,
    plant: Plant,
    now: TimeNs,
    servo: Drive,
    gear: Drive,
    stage: Drive,
    sensor: Sensor,
    silent: [bool; 4],
    estop_latched: bool,
    last_master_heartbeat: Option<TimeNs>,
    master_freshness: Freshness,
    sequencers: Vec<Sequencer>,
    cyclic: Vec<Cyclic>,
    pending_faults: Vec<ScheduledFault>,
    rng: ChaCha8Rng,
    out: Vec<CanFrame>,
    rejected: u64,
}

impl Twin {
    /// A freshly powered twin: boards booting, fingers at rest, stage at depth 0.
    pub fn new(cfg: Config, seed: u64) -> Self {
        let plant = Plant::new(&cfg.model);
        // In DBC order, as the frames of one tick go out.
        let mut reports = reports();
        reports.sort_by_key(|(_, spec)| spec.id);
        let cyclic = reports
            .into_iter()
            .map(|(report, spec)| {
                let period = DurationNs::from_ms(u64::from(spec.cycle_time_ms));
                Cyclic {
                    report,
                    period,
                    next_due: TimeNs::at(period),
                }
            })
            .collect();
        let mut pending_faults = cfg.faults.clone();
        pending_faults.sort_by_key(|f| std::cmp::Reverse(f.at_ms));
        Self {
            plant,
            now: TimeNs::ZERO,
            servo: Drive::new(BoardId::Servo),
            gear: Drive::new(BoardId::Gear),
            stage: Drive::new(BoardId::Stage),
            sensor: Sensor::default(),
            silent: [false; 4],
            estop_latched: false,
            last_master_heartbeat: None,
            master_freshness: Freshness::default(),
            sequencers: vec![Sequencer::default(); catalog::MESSAGES.len()],
            cyclic,
            pending_faults,
            rng: ChaCha8Rng::seed_from_u64(seed),
            out: Vec::with_capacity(32),
            rejected: 0,
            cfg,
        }
    }

    /// The twin's clock.
    pub fn now(&self) -> TimeNs {
        self.now
    }

    /// Ground truth of the physics (what no sensor on a real bench shows).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Frames received that were not acted on (bad CRC, out of range, stale, foreign).
    pub fn rejected_frames(&self) -> u64 {
        self.rejected
    }

    /// State of a drive board (`None` for the sensor board, which has no drive).
    pub fn drive_state(&self, board: BoardId) -> Option<BoardState> {
        match board {
            BoardId::Servo => Some(self.servo.state),
            BoardId::Gear => Some(self.gear.state),
            BoardId::Stage => Some(self.stage.state),
            BoardId::Sensor => None,
        }
    }

    /// Starts a fault now.
    pub fn inject(&mut self, fault: &Injection) {
        let mut faults = *self.plant.faults();
        match *fault {
            Injection::ServoStall => faults.servo_stall = true,
            Injection::TendonSlack { extra_mm } => faults.tendon_slack_mm = [extra_mm; 3],
            Injection::TendonBreak => faults.tendon_broken = [true; 3],
            Injection::GearStall => faults.gear_stall = true,
            Injection::StageStall => faults.stage_stall = true,
            Injection::SensorNoise { std_deg } => self.sensor.noise_std_deg = std_deg,
            Injection::SensorOffset {
                finger,
                joint,
                offset_deg,
            } => {
                if let Some(j) = usize::from(joint).checked_sub(1).filter(|j| *j < 3) {
                    self.sensor.offset_deg[finger.index()][j] = offset_deg;
                }
            }
            Injection::BoardSilent { board } => self.silent[board as usize] = true,
        }
        self.plant.set_faults(faults);
    }

    /// Ends a fault now: what it changed goes back to nominal (see [`Clear`]). Only the
    /// cause ends: a board keeps what it latched (a stalled drive stays in `Fault` with
    /// its `Stall` bit until `DriveControl FaultReset`). A drive that speaks again
    /// resumes in the state it went silent in and runs its firmware loop once before it
    /// hears the bus: enabled, with no command heard for longer than its command timeout,
    /// it trips its watchdog (`Fault`, `Watchdog`) — as a drive must that lost its
    /// master for a while — whatever frame comes next.
    pub fn clear(&mut self, clear: &Clear) {
        let mut faults = *self.plant.faults();
        match *clear {
            Clear::ServoStall => faults.servo_stall = false,
            Clear::TendonSlack => faults.tendon_slack_mm = [0.0; 3],
            Clear::GearStall => faults.gear_stall = false,
            Clear::StageStall => faults.stage_stall = false,
            Clear::SensorNoise => self.sensor.noise_std_deg = 0.0,
            Clear::SensorOffset { joint: None } => self.sensor.offset_deg = [[0.0; 3]; 3],
            Clear::SensorOffset {
                joint: Some(SensorJoint { finger, joint }),
            } => {
                if let Some(j) = usize::from(joint).checked_sub(1).filter(|j| *j < 3) {
                    self.sensor.offset_deg[finger.index()][j] = 0.0;
                }
            }
            Clear::BoardSilent { board } => {
                self.silent[board as usize] = false;
                if board != BoardId::Sensor {
                    // Its events go out with the next tick's frames.
                    let (now, reading, alive) =
                        (self.now, self.reading(board), self.master_alive());
                    let cfg = self.cfg.boards.clone();
                    self.drive_mut(board).tick(now, reading, alive, &cfg);
                }
            }
        }
        self.plant.set_faults(faults);
    }

    /// Starts ([`Twin::inject`]) or ends ([`Twin::clear`]) a fault now.
    pub fn apply(&mut self, change: &FaultChange) {
        match change {
            FaultChange::Start(injection) => self.inject(injection),
            FaultChange::Clear(clear) => self.clear(clear),
        }
    }

    fn master_alive(&self) -> bool {
        let timeout = DurationNs::from_ms(self.cfg.boards.heartbeat_timeout_ms);
        self.last_master_heartbeat
            .is_some_and(|t| self.now.since(t) <= timeout)
    }

    fn reading(&self, board: BoardId) -> DriveReading {
        let s = self.plant.state();
        match board {
            BoardId::Servo => reading(&s.servo),
            BoardId::Gear => reading(&s.gear),
            BoardId::Stage => reading(&s.stage),
            BoardId::Sensor => DriveReading::default(),
        }
    }

    fn drive_mut(&mut self, board: BoardId) -> &mut Drive {
        match board {
            BoardId::Servo => &mut self.servo,
            BoardId::Gear => &mut self.gear,
            _ => &mut self.stage,
        }
    }

    /// Acts on one received frame, at the twin's current time.
    pub fn handle(&mut self, frame: &CanFrame) {
        let decoded = match decode(frame) {
            Ok(d) => d,
            Err(DecodeError::Crc { id, .. } | DecodeError::Length { id, .. }) => {
                return self.reject(id);
            }
            Err(_) => {
                self.rejected += 1;
                return;
            }
        };
        let spec = decoded.message.spec();
        if !in_dbc_range(spec, &decoded.message) {
            return self.reject(spec.id);
        }
        let counter = decoded.counter;
        match &decoded.message {
            Messages::MasterHeartbeat(_) => {
                if self.master_freshness.observe(counter).is_fresh() {
                    self.last_master_heartbeat = Some(self.now);
                }
            }
            Messages::EStop(m) => self.estop(m.active_raw_val() == 1),
            Messages::DriveControl(m) => {
                let request =
                    DriveRequest::from_raw(m.request_raw_val()).unwrap_or(DriveRequest::None);
                let addressed = [m.servo(), m.gear(), m.stage()];
                self.drive_control(request, addressed);
            }
            m => match command_setpoint(m, self.cfg.boards.stage_current_limit_a) {
                Some((board, setpoint)) if !self.silent[board as usize] => {
                    let now = self.now;
                    self.drive_mut(board).command(now, counter, setpoint);
                }
                _ => self.rejected += 1,
            },
        }
    }

    /// A frame not acted on: counted, and a command for a board that listens is flagged
    /// by that board (`FaultCommand`, `CommandInvalid`).
    fn reject(&mut self, id: u16) {
        self.rejected += 1;
        if let Some(board) = command_target(id).filter(|b| !self.silent[*b as usize]) {
            self.drive_mut(board).reject_command(false);
        }
    }

    /// An emergency stop (`active`) latches and stops every listening drive; a release
    /// unlatches (the drives stay stopped until reset and enabled).
    fn estop(&mut self, active: bool) {
        self.estop_latched = active;
        if active {
            for b in [BoardId::Servo, BoardId::Gear, BoardId::Stage] {
                if !self.silent[b as usize] {
                    self.drive_mut(b).estop();
                }
            }
        }
    }

    /// `request` to the drives addressed (servo, gear, stage).
    fn drive_control(&mut self, request: DriveRequest, addressed: [bool; 3]) {
        let (now, master_alive, latched) = (self.now, self.master_alive(), self.estop_latched);
        for (b, addressed) in [BoardId::Servo, BoardId::Gear, BoardId::Stage]
            .into_iter()
            .zip(addressed)
        {
            if addressed && !self.silent[b as usize] {
                let reading = self.reading(b);
                self.drive_mut(b)
                    .control(request, now, reading, master_alive, latched);
            }
        }
    }

    /// Advances by `dt` and returns the frames the boards sent in that time.
    pub fn step(&mut self, dt: DurationNs) -> &[CanFrame] {
        self.out.clear();
        let end = self.now + dt;
        // The boards' firmware loop runs at 1 kHz; the plant sub-steps inside each tick.
        let tick = FIRMWARE_TICK;
        while self.now < end {
            let h = DurationNs(tick.0.min(end.0 - self.now.0));
            self.tick(h);
        }
        &self.out
    }

    fn tick(&mut self, h: DurationNs) {
        while self
            .pending_faults
            .last()
            .is_some_and(|f| DurationNs::from_ms(f.at_ms).0 <= self.now.0)
        {
            if let Some(f) = self.pending_faults.pop() {
                self.inject(&f.fault);
            }
        }
        let inputs = model::PlantInputs {
            servo: self.servo.output,
            gear: self.gear.output,
            stage: self.stage.output,
        };
        self.plant.step(h, &inputs);
        self.now += h;
        let master_alive = self.master_alive();
        let cfg = self.cfg.boards.clone();
        for b in [BoardId::Servo, BoardId::Gear, BoardId::Stage] {
            if self.silent[b as usize] {
                continue;
            }
            let reading = self.reading(b);
            let now = self.now;
            self.drive_mut(b).tick(now, reading, master_alive, &cfg);
            let events = self.drive_mut(b).take_events();
            for (code, active) in events {
                self.emit_fault(b, code, active);
            }
        }
        for i in 0..self.cyclic.len() {
            if self.cyclic[i].next_due <= self.now {
                let c = &mut self.cyclic[i];
                c.next_due += c.period;
                let report = c.report;
                if let Some(message) = self.report(report) {
                    self.emit(&message);
                }
            }
        }
    }

    fn emit_fault(&mut self, board: BoardId, code: FaultCode, active: bool) {
        let message = match board {
            BoardId::Servo => ServoFaultValues { code, active }.build_saturating(),
            BoardId::Gear => GearFaultValues { code, active }.build_saturating(),
            BoardId::Stage => StageFaultValues { code, active }.build_saturating(),
            BoardId::Sensor => SensorFaultValues { code, active }.build_saturating(),
        };
        self.emit(&message);
    }

    /// The message a cyclic report carries now; `None` from a silent board. Values outside
    /// the DBC range saturate, as an ADC would.
    fn report(&mut self, report: Report) -> Option<Messages> {
        let board = match report {
            Report::Status(b) | Report::Heartbeat(b) => b,
            Report::Joints(_) | Report::Contact => BoardId::Sensor,
        };
        if self.silent[board as usize] {
            return None;
        }
        match report {
            Report::Status(b) => self.status(b),
            Report::Heartbeat(b) => Some(self.heartbeat(b)),
            Report::Joints(f) => Some(self.joint_angles(f)),
            Report::Contact => Some(self.contact_forces()),
        }
    }

    fn status(&self, board: BoardId) -> Option<Messages> {
        let r = self.reading(board);
        /// A drive's status: its position and speed under their DBC names, and the fault
        /// bits, the fifth of which each drive names after what it guards.
        macro_rules! status {
            ($values:ident, $d:expr, $position:ident, $speed:ident, $fifth:ident) => {{
                let (d, bit) = (&$d, |b: u8| $d.faults & b != 0);
                $values {
                    $position: r.position,
                    $speed: r.speed,
                    current_a: r.current_a,
                    fault_stall: bit(fault_bit::STALL),
                    fault_overcurrent: bit(fault_bit::OVERCURRENT),
                    fault_watchdog: bit(fault_bit::WATCHDOG),
                    fault_command: bit(fault_bit::COMMAND),
                    $fifth: bit(fault_bit::TENDON_OR_LIMIT),
                    fault_e_stop: bit(fault_bit::ESTOP),
                    state: d.state,
                }
                .build_saturating()
            }};
        }
        Some(match board {
            BoardId::Servo => status!(
                ServoStatusValues,
                self.servo,
                stroke_mm,
                speed_mm_s,
                fault_tendon
            ),
            BoardId::Gear => status!(
                GearStatusValues,
                self.gear,
                angle_deg,
                speed_deg_s,
                fault_limit
            ),
            BoardId::Stage => status!(
                StageStatusValues,
                self.stage,
                depth_mm,
                speed_mm_s,
                fault_limit
            ),
            BoardId::Sensor => return None,
        })
    }

    fn heartbeat(&self, board: BoardId) -> Messages {
        let uptime_ms = self.now.0 as f64 / 1e6;
        match board {
            BoardId::Servo => ServoHeartbeatValues {
                state: self.servo.state,
                uptime_ms,
            }
            .build_saturating(),
            BoardId::Gear => GearHeartbeatValues {
                state: self.gear.state,
                uptime_ms,
            }
            .build_saturating(),
            BoardId::Stage => StageHeartbeatValues {
                state: self.stage.state,
                uptime_ms,
            }
            .build_saturating(),
            BoardId::Sensor => {
                let booted = self.now >= TimeNs::at(DurationNs::from_ms(self.cfg.boards.boot_ms));
                SensorHeartbeatValues {
                    state: if booted {
                        BoardState::Enabled
                    } else {
                        BoardState::Boot
                    },
                    uptime_ms,
                }
                .build_saturating()
            }
        }
    }

    /// A finger's joint angles as its sensors read them: offset, then noise (one draw per
    /// angle, in joint order, when noise is on).
    fn joint_angles(&mut self, finger: Finger) -> Messages {
        let i = finger.index();
        let theta = self.plant.state().fingers[i].theta_deg;
        let noise = Normal::new(0.0, self.sensor.noise_std_deg.max(0.0)).ok();
        let first = if finger == Finger::Middle { 1 } else { 0 };
        let mut read = [0.0; 3];
        for (j, r) in read.iter_mut().enumerate().skip(first) {
            let n = match noise {
                Some(d) if self.sensor.noise_std_deg > 0.0 => d.sample(&mut self.rng),
                _ => 0.0,
            };
            *r = theta[j] + self.sensor.offset_deg[i][j] + n;
        }
        let [theta1_deg, theta2_deg, theta3_deg] = read;
        match finger {
            Finger::Middle => JointAnglesMiddleValues {
                theta2_deg,
                theta3_deg,
            }
            .build_saturating(),
            Finger::Left => JointAnglesLeftValues {
                theta1_deg,
                theta2_deg,
                theta3_deg,
            }
            .build_saturating(),
            Finger::Right => JointAnglesRightValues {
                theta1_deg,
                theta2_deg,
                theta3_deg,
            }
            .build_saturating(),
        }
    }

    /// The fingers' contact normal forces as their sensors read them (saturating at the
    /// DBC's range).
    fn contact_forces(&self) -> Messages {
        let [middle_n, left_n, right_n] = self.plant.state().grasp.contact_n;
        FingerContactValues {
            middle_n,
            left_n,
            right_n,
        }
        .build_saturating()
    }

    /// Seals and queues a frame with its message's next counter.
    fn emit(&mut self, message: &Messages) {
        let counter = self.sequencers[message.index()].next_counter();
        if let Ok(frame) = encode::<CanFrame>(message, counter) {
            self.out.push(frame);
        }
    }
}

fn reading(r: &model::DriveReading) -> DriveReading {
    DriveReading {
        position: r.position,
        speed: r.speed,
        current_a: r.current_a.abs(),
    }
}

/// A finger of the hand, in the order the model and the bus use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Finger {
    /// The fixed middle finger.
    Middle,
    /// The left side finger (θ1 = +gear angle).
    Left,
    /// The right side finger (θ1 = −gear angle).
    Right,
}

impl Finger {
    /// All fingers, in the order of per-finger arrays and reports.
    pub const ALL: [Finger; 3] = [Finger::Middle, Finger::Left, Finger::Right];

    /// Index into per-finger arrays (middle 0, left 1, right 2).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its name in signal names and files (`middle`), as serde writes it.
    pub const fn name(self) -> &'static str {
        match self {
            Finger::Middle => "middle",
            Finger::Left => "left",
            Finger::Right => "right",
        }
    }
}

/// The drive a command message is for and its setpoint (target, speed limit, current
/// limit); the stage's command carries no current limit, its board has one configured.
fn command_setpoint(m: &Messages, stage_current_a: f64) -> Option<(BoardId, (f64, f64, f64))> {
    let (board, target, speed, current_a) = match m {
        Messages::ServoCommand(c) => (
            BoardId::Servo,
            c.target_stroke_mm(),
            c.speed_limit_mm_s(),
            c.current_limit_a().into(),
        ),
        Messages::GearCommand(c) => (
            BoardId::Gear,
            c.target_angle_deg(),
            c.speed_limit_deg_s(),
            c.current_limit_a().into(),
        ),
        Messages::StageCommand(c) => (
            BoardId::Stage,
            c.target_depth_mm(),
            c.speed_limit_mm_s(),
            stage_current_a,
        ),
        _ => return None,
    };
    Some((board, (target.into(), speed.into(), current_a)))
}

/// The drive a command frame (by ID) is for.
fn command_target(id: u16) -> Option<BoardId> {
    [
        (ServoCommandValues::spec(), BoardId::Servo),
        (GearCommandValues::spec(), BoardId::Gear),
        (StageCommandValues::spec(), BoardId::Stage),
    ]
    .into_iter()
    .find(|(spec, _)| spec.id == id)
    .map(|(_, board)| board)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_boards_send_exactly_the_dbcs_cyclic_messages_of_theirs() {
        let mut ours: Vec<u16> = reports().iter().map(|(_, s)| s.id).collect();
        ours.sort_unstable();
        let dbc: Vec<u16> = catalog::MESSAGES
            .iter()
            .filter(|m| m.is_cyclic() && m.sender != "Harness")
            .map(|m| m.id)
            .collect();
        assert_eq!(ours, dbc);
    }

    #[test]
    fn commands_go_to_their_drive() {
        for (name, board) in [
            ("ServoCommand", BoardId::Servo),
            ("GearCommand", BoardId::Gear),
            ("StageCommand", BoardId::Stage),
        ] {
            let id = catalog::message_by_name(name).unwrap().id;
            assert_eq!(command_target(id), Some(board), "{name}");
        }
        assert_eq!(command_target(0x210), None);
    }
}
