//! What the bus says about the machine: the latest decoded value of every signal the
//! checks and steps watch, built only from frames, so the same code runs against real
//! boards.

use can_protocol::messages::Messages;
use can_protocol::vocab::{BoardState, ValueTable};

use crate::scenario::model::Signal;
use crate::scenario::model::{BoardId, FaultCode};

/// State of a drive board as reported in its status frames.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveStatus {
    /// Position (stroke mm, θ1 deg, depth mm).
    pub position: f64,
    /// Speed in the same unit per second.
    pub speed: f64,
    /// Current.
    pub current_a: f64,
    /// Raw `State`, as on the bus ([`DriveStatus::board_state`] reads it).
    pub state: u8,
    /// Whether a status frame has been seen.
    pub seen: bool,
    /// Status frames received so far: a step tells a report that came after it began
    /// (a fresh one) from an older one.
    pub reports: u64,
}

/// A fault event seen on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaultEvent {
    /// From which board.
    pub board: BoardId,
    /// Which fault.
    pub code: FaultCode,
    /// Raised (true) or cleared.
    pub active: bool,
}

/// The latest measured values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observed {
    /// Joint angles per finger (middle, left, right) × (θ1, θ2, θ3), degrees.
    pub theta_deg: [[f64; 3]; 3],
    /// Whether joint-angle frames have been seen for each finger.
    pub theta_seen: [bool; 3],
    /// Servo board status (stroke).
    pub servo: DriveStatus,
    /// Gear board status (θ1 of the left finger).
    pub gear: DriveStatus,
    /// Stage board status (depth).
    pub stage: DriveStatus,
    /// Minimum knuckle clearance between fingers, from the measured pose.
    pub finger_clearance_mm: f64,
    /// Minimum knuckle clearance to the carcass, from the measured pose.
    pub carcass_clearance_mm: f64,
    /// Tendon tension (twin ground truth only; NaN on real boards).
    pub tension_n: f64,
    /// Contact and grip: the contact forces from the knuckle force sensors (`FingerContact`),
    /// the viscera's state from the twin's ground truth only. NaN when unknown.
    pub grasp: GraspObserved,
}

/// The grasp. Contact forces, the grip and whether the viscera are held come from the
/// knuckle force sensors' `FingerContact` frames (on the twin and on a bench that has them);
/// the joint torques, the viscera's depth and slip only from the twin's ground truth (no
/// board measures them: README § Signals). NaN when unknown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspObserved {
    /// Total grip force on the viscera, N.
    pub grip_n: f64,
    /// Per finger (middle, left, right): normal force on the viscera, N.
    pub contact_n: [f64; 3],
    /// Per finger: contact torque on θ2, θ3, N·mm.
    pub torque_n_mm: [[f64; 2]; 3],
    /// Depth of the viscera's top below the vent plane, mm (negative: out).
    pub viscera_depth_mm: f64,
    /// Axial distance the hand moved against the held viscera, mm.
    pub slip_mm: f64,
    /// The viscera are held (two fingers or more press on them).
    pub held: bool,
    /// Whether the twin's ground truth filled the viscera's state (torques, depth, slip).
    pub known: bool,
    /// Whether contact forces have been read (a `FingerContact` frame, or the twin's truth).
    pub contact_seen: bool,
    /// Per finger and knuckle: contact point (hand frame, mm) and force on the knuckle
    /// (viscera and wall, N), for the 3D view.
    pub arrows: [[([f64; 3], [f64; 3]); 3]; 3],
}

impl Default for GraspObserved {
    fn default() -> Self {
        Self {
            grip_n: f64::NAN,
            contact_n: [f64::NAN; 3],
            torque_n_mm: [[f64::NAN; 2]; 3],
            viscera_depth_mm: f64::NAN,
            slip_mm: f64::NAN,
            held: false,
            known: false,
            contact_seen: false,
            arrows: [[([0.0; 3], [0.0; 3]); 3]; 3],
        }
    }
}

impl Observed {
    /// Updates from one decoded frame; returns a fault event if the frame is one.
    pub fn update(&mut self, message: &Messages) -> Option<FaultEvent> {
        let deg = |a: f32, b: f32, c: f32| [a, b, c].map(f64::from);
        match message {
            Messages::JointAnglesMiddle(m) => {
                self.joints(0, deg(0.0, m.theta2_deg(), m.theta3_deg()));
            }
            Messages::JointAnglesLeft(m) => {
                self.joints(1, deg(m.theta1_deg(), m.theta2_deg(), m.theta3_deg()));
            }
            Messages::JointAnglesRight(m) => {
                self.joints(2, deg(m.theta1_deg(), m.theta2_deg(), m.theta3_deg()));
            }
            Messages::FingerContact(m) => {
                let n = [m.middle_n(), m.left_n(), m.right_n()].map(f64::from);
                self.grasp.contact_n = n;
                self.grasp.grip_n = n.iter().sum();
                self.grasp.held =
                    twin::model::contact::held(&n, twin::model::config::DEFAULT_HOLD_MIN_N);
                self.grasp.contact_seen = true;
            }
            Messages::ServoStatus(m) => {
                let (p, v, i) = (m.stroke_mm(), m.speed_mm_s(), m.current_a());
                self.servo = status(p, v, i, m.state_raw_val(), self.servo.reports + 1);
            }
            Messages::GearStatus(m) => {
                let (p, v, i) = (m.angle_deg(), m.speed_deg_s(), m.current_a());
                self.gear = status(p, v, i, m.state_raw_val(), self.gear.reports + 1);
            }
            Messages::StageStatus(m) => {
                let (p, v, i) = (m.depth_mm(), m.speed_mm_s(), m.current_a());
                self.stage = status(p, v, i, m.state_raw_val(), self.stage.reports + 1);
            }
            _ => return fault_event(message),
        }
        None
    }

    fn joints(&mut self, finger: usize, theta_deg: [f64; 3]) {
        self.theta_deg[finger] = theta_deg;
        self.theta_seen[finger] = true;
    }

    /// The current value of a scenario signal.
    pub fn get(&self, signal: Signal) -> f64 {
        match signal {
            Signal::Theta { finger, joint } => self.theta_deg[finger.index()][joint.index()],
            Signal::StrokeMm => self.servo.position,
            Signal::TensionN => self.tension_n,
            Signal::ServoSpeedMmS => self.servo.speed,
            Signal::ServoCurrentA => self.servo.current_a,
            Signal::GearAngleDeg => self.gear.position,
            Signal::GearSpeedDegS => self.gear.speed,
            Signal::GearCurrentA => self.gear.current_a,
            Signal::StageDepthMm => self.stage.position,
            Signal::StageSpeedMmS => self.stage.speed,
            Signal::StageCurrentA => self.stage.current_a,
            Signal::FingerClearanceMm => self.finger_clearance_mm,
            Signal::CarcassClearanceMm => self.carcass_clearance_mm,
            Signal::GripN => self.grasp.grip_n,
            Signal::ContactN { finger } => self.grasp.contact_n[finger.index()],
            Signal::TorqueNmm { finger, joint } => match joint.index().checked_sub(1) {
                Some(k) => self.grasp.torque_n_mm[finger.index()][k],
                None => f64::NAN,
            },
            Signal::VisceraDepthMm => self.grasp.viscera_depth_mm,
            Signal::VisceraSlipMm => self.grasp.slip_mm,
            Signal::VisceraHeld if !self.grasp.contact_seen => f64::NAN,
            Signal::VisceraHeld => f64::from(u8::from(self.grasp.held)),
        }
    }

    /// The drive status of a board (`None` for the sensor board).
    pub fn drive(&self, board: BoardId) -> Option<&DriveStatus> {
        match board {
            BoardId::Servo => Some(&self.servo),
            BoardId::Gear => Some(&self.gear),
            BoardId::Stage => Some(&self.stage),
            BoardId::Sensor => None,
        }
    }
}

impl DriveStatus {
    /// The state, if the DBC names the raw value.
    pub fn board_state(&self) -> Option<BoardState> {
        BoardState::from_raw(self.state)
    }

    /// The state's name in lower case (`enabled`), `unknown` for a value the DBC does not
    /// name, for reports.
    pub fn state_name(&self) -> String {
        self.board_state()
            .map_or("unknown", BoardState::name)
            .to_lowercase()
    }
}

fn status(position: f32, speed: f32, current_a: f32, state: u8, reports: u64) -> DriveStatus {
    DriveStatus {
        position: f64::from(position),
        speed: f64::from(speed),
        current_a: f64::from(current_a),
        state,
        seen: true,
        reports,
    }
}

/// The fault event a fault message carries; a code the DBC does not name reads as `None`.
fn fault_event(message: &Messages) -> Option<FaultEvent> {
    let (board, code, active) = match message {
        Messages::ServoFault(m) => (BoardId::Servo, m.code_raw_val(), m.active()),
        Messages::GearFault(m) => (BoardId::Gear, m.code_raw_val(), m.active()),
        Messages::StageFault(m) => (BoardId::Stage, m.code_raw_val(), m.active()),
        Messages::SensorFault(m) => (BoardId::Sensor, m.code_raw_val(), m.active()),
        _ => return None,
    };
    Some(FaultEvent {
        board,
        code: FaultCode::from_raw(code).unwrap_or(FaultCode::None),
        active,
    })
}
