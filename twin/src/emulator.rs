//! [`Twin`]: the physics model and the virtual boards behind one CAN interface.
//!
//! Feed it received frames with [`Twin::handle`], advance it with [`Twin::step`], and
//! send on what `step` returns. Same config, seed and inputs give bit-identical frames.

use can_protocol::catalog::{self, MessageSpec};
use can_protocol::codec::{self, DecodeError};
use can_protocol::e2e::{Freshness, Sequencer};
use can_protocol::messages::Messages;
use can_protocol::{CanFrame, decode, encode};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::boards::{
    BoardId, BoardState, BoardsConfig, Drive, DriveReading, DriveRequest, FaultCode, in_dbc_range,
};
use crate::injection::{Injection, ScheduledFault};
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

#[derive(Debug, Clone, Copy, Default)]
struct Sensor {
    noise_std_deg: f64,
    offset_deg: [[f64; 3]; 3],
}

#[derive(Debug, Clone, Copy)]
struct Cyclic {
    spec: &'static MessageSpec,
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
        let cyclic = catalog::MESSAGES
            .iter()
            .filter(|m| m.is_cyclic() && m.sender != "Harness")
            .map(|spec| Cyclic {
                spec,
                next_due: TimeNs(DurationNs::from_ms(u64::from(spec.cycle_time_ms)).0),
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
            Err(err) => {
                self.rejected += 1;
                if let DecodeError::Crc { id, .. } | DecodeError::Length { id, .. } = err
                    && let Some(board) = command_target(id).filter(|b| !self.silent[*b as usize])
                {
                    self.drive_mut(board).reject_command(false);
                }
                return;
            }
        };
        let spec = decoded.message.spec();
        if !in_dbc_range(spec, &decoded.message) {
            self.rejected += 1;
            if let Some(board) = command_target(spec.id).filter(|b| !self.silent[*b as usize]) {
                self.drive_mut(board).reject_command(false);
            }
            return;
        }
        let now = self.now;
        let master_alive = self.master_alive();
        let estop_latched = self.estop_latched;
        match &decoded.message {
            Messages::MasterHeartbeat(_) => {
                if self.master_freshness.observe(decoded.counter).is_fresh() {
                    self.last_master_heartbeat = Some(now);
                }
            }
            Messages::EStop(m) => {
                if m.active_raw_val() == 1 {
                    self.estop_latched = true;
                    for b in [BoardId::Servo, BoardId::Gear, BoardId::Stage] {
                        if !self.silent[b as usize] {
                            self.drive_mut(b).estop();
                        }
                    }
                } else {
                    self.estop_latched = false;
                }
            }
            Messages::DriveControl(m) => {
                let request = DriveRequest::from_raw(i64::from(m.request_raw_val()));
                for (b, addressed) in [
                    (BoardId::Servo, m.servo()),
                    (BoardId::Gear, m.gear()),
                    (BoardId::Stage, m.stage()),
                ] {
                    if addressed && !self.silent[b as usize] {
                        let reading = self.reading(b);
                        self.drive_mut(b).control(
                            request,
                            now,
                            reading,
                            master_alive,
                            estop_latched,
                        );
                    }
                }
            }
            Messages::ServoCommand(m) if !self.silent[0] => {
                let (t, v, i) = (
                    m.target_stroke_mm(),
                    m.speed_limit_mm_s(),
                    m.current_limit_a(),
                );
                self.servo.command(
                    now,
                    decoded.counter,
                    f64::from(t),
                    f64::from(v),
                    f64::from(i),
                );
            }
            Messages::GearCommand(m) if !self.silent[1] => {
                let (t, v, i) = (
                    m.target_angle_deg(),
                    m.speed_limit_deg_s(),
                    m.current_limit_a(),
                );
                self.gear.command(
                    now,
                    decoded.counter,
                    f64::from(t),
                    f64::from(v),
                    f64::from(i),
                );
            }
            Messages::StageCommand(m) if !self.silent[2] => {
                let (t, v) = (m.target_depth_mm(), m.speed_limit_mm_s());
                self.stage.command(
                    now,
                    decoded.counter,
                    f64::from(t),
                    f64::from(v),
                    self.cfg.boards.stage_current_limit_a,
                );
            }
            _ => self.rejected += 1,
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
                c.next_due += DurationNs::from_ms(u64::from(c.spec.cycle_time_ms));
                let spec = c.spec;
                self.emit_cyclic(spec);
            }
        }
    }

    fn board_of(sender: &str) -> BoardId {
        match sender {
            "ServoBoard" => BoardId::Servo,
            "GearBoard" => BoardId::Gear,
            "StageBoard" => BoardId::Stage,
            _ => BoardId::Sensor,
        }
    }

    fn emit_fault(&mut self, board: BoardId, code: FaultCode, active: bool) {
        let name = match board {
            BoardId::Servo => "ServoFault",
            BoardId::Gear => "GearFault",
            BoardId::Stage => "StageFault",
            BoardId::Sensor => "SensorFault",
        };
        let values = [
            ("Code", code as u8 as f64),
            ("Active", f64::from(u8::from(active))),
        ];
        self.emit(name, &values);
    }

    fn emit_cyclic(&mut self, spec: &'static MessageSpec) {
        let board = Self::board_of(spec.sender);
        if self.silent[board as usize] {
            return;
        }
        let uptime_ms = self.now.0 as f64 / 1e6;
        let state = |d: &Drive| f64::from(d.state as u8);
        let bits = |d: &Drive, i: u8| f64::from(d.faults >> i & 1);
        let mut values: [(&str, f64); 12] = [("", 0.0); 12];
        let mut n = 0;
        let mut push = |k: &'static str, v: f64| {
            values[n] = (k, v);
            n += 1;
        };
        let drive = match board {
            BoardId::Servo => Some(&self.servo),
            BoardId::Gear => Some(&self.gear),
            BoardId::Stage => Some(&self.stage),
            BoardId::Sensor => None,
        };
        match (spec.name, drive) {
            ("ServoStatus" | "GearStatus" | "StageStatus", Some(d)) => {
                let r = self.reading(board);
                let (pos, speed) = match board {
                    BoardId::Servo => ("Stroke_mm", "Speed_mm_s"),
                    BoardId::Gear => ("Angle_deg", "Speed_deg_s"),
                    _ => ("Depth_mm", "Speed_mm_s"),
                };
                push(pos, r.position);
                push(speed, r.speed);
                push("Current_A", r.current_a);
                for (i, s) in spec
                    .signals
                    .iter()
                    .filter(|s| s.name.starts_with("Fault"))
                    .enumerate()
                {
                    push(s.name, bits(d, i as u8));
                }
                push("State", state(d));
            }
            ("ServoHeartbeat" | "GearHeartbeat" | "StageHeartbeat", Some(d)) => {
                push("State", state(d));
                push("Uptime_ms", uptime_ms);
            }
            ("SensorHeartbeat", _) => {
                let booted = self.now >= TimeNs(DurationNs::from_ms(self.cfg.boards.boot_ms).0);
                push(
                    "State",
                    if booted {
                        BoardState::Enabled as u8 as f64
                    } else {
                        0.0
                    },
                );
                push("Uptime_ms", uptime_ms);
            }
            ("JointAnglesMiddle" | "JointAnglesLeft" | "JointAnglesRight", _) => {
                let finger = match spec.name {
                    "JointAnglesMiddle" => Finger::Middle,
                    "JointAnglesLeft" => Finger::Left,
                    _ => Finger::Right,
                };
                let theta = self.plant.state().fingers[finger.index()].theta_deg;
                let noise = Normal::new(0.0, self.sensor.noise_std_deg.max(0.0)).ok();
                let first = if finger == Finger::Middle { 1 } else { 0 };
                for (j, name) in ["Theta1_deg", "Theta2_deg", "Theta3_deg"]
                    .into_iter()
                    .enumerate()
                    .skip(first)
                {
                    let n = match noise {
                        Some(d) if self.sensor.noise_std_deg > 0.0 => d.sample(&mut self.rng),
                        _ => 0.0,
                    };
                    push(
                        name,
                        theta[j] + self.sensor.offset_deg[finger.index()][j] + n,
                    );
                }
            }
            _ => return,
        }
        let values = values;
        self.emit(spec.name, &values[..n]);
    }

    /// Seals and queues a frame; values outside the DBC range saturate, as an ADC would.
    fn emit(&mut self, name: &str, values: &[(&str, f64)]) {
        let Some(spec) = catalog::message_by_name(name) else {
            return;
        };
        let built = codec::build(spec, |s| {
            values
                .iter()
                .find(|(k, _)| *k == s.name)
                .map(|(_, v)| v.clamp(s.min, s.max))
        });
        let Ok(message) = built else { return };
        let index = message.index();
        let counter = self.sequencers[index].next_counter();
        if let Ok(frame) = encode::<CanFrame>(&message, counter) {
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
    /// Index into per-finger arrays (middle 0, left 1, right 2).
    pub fn index(self) -> usize {
        self as usize
    }
}

fn command_target(id: u16) -> Option<BoardId> {
    match catalog::message(id)?.name {
        "ServoCommand" => Some(BoardId::Servo),
        "GearCommand" => Some(BoardId::Gear),
        "StageCommand" => Some(BoardId::Stage),
        _ => None,
    }
}
