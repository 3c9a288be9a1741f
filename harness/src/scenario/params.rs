//! The parameters of the whole-run checks, with their defaults: joint limits, stroke,
//! interference, cycle time, bus health, board faults and grip, gathered in [`Checks`].

use super::raw::CheckName;
use super::vocab::{BoardId, FaultCode, Finger, Joint, Range, Signal};

/// Joint limit check parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    /// Whether the check runs.
    pub enabled: bool,
    /// Slack beyond a limit before it counts, degrees.
    pub tolerance_deg: f64,
    /// Ranges indexed `[finger][joint]` in [`Finger::ALL`] / [`Joint::ALL`] order; the
    /// middle finger's theta1 entry is unused.
    pub ranges: [[Range; 3]; 3],
}

impl JointLimits {
    /// The range of one joint.
    pub fn range(&self, finger: Finger, joint: Joint) -> Range {
        self.ranges[finger.index()][joint.index()]
    }
}

impl Default for JointLimits {
    fn default() -> Self {
        let table1 = Joint::ALL.map(Joint::table1_deg);
        Self {
            enabled: true,
            tolerance_deg: 0.5,
            ranges: [table1; 3],
        }
    }
}

/// Stroke check parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeCheck {
    /// Whether the check runs.
    pub enabled: bool,
    /// Allowed stroke, mm.
    pub range_mm: Range,
    /// Highest stroke rate, mm/s.
    pub max_rate_mm_s: f64,
}

impl Default for StrokeCheck {
    fn default() -> Self {
        Self {
            enabled: true,
            range_mm: Range { lo: -0.5, hi: 9.5 },
            max_rate_mm_s: 40.0,
        }
    }
}

/// Interference check parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Interference {
    /// Whether the check runs.
    pub enabled: bool,
    /// Smallest distance between knuckles of different fingers, mm.
    pub min_finger_clearance_mm: f64,
    /// Smallest distance between a finger and the carcass, mm.
    pub min_carcass_clearance_mm: f64,
}

impl Default for Interference {
    fn default() -> Self {
        Self {
            enabled: true,
            min_finger_clearance_mm: 0.5,
            min_carcass_clearance_mm: 0.0,
        }
    }
}

/// Cycle time check parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleTime {
    /// Whether the check runs.
    pub enabled: bool,
    /// Allowed deviation from the DBC cycle time, percent.
    pub tolerance_pct: f64,
}

impl Default for CycleTime {
    fn default() -> Self {
        Self {
            enabled: true,
            tolerance_pct: 50.0,
        }
    }
}

/// Bus health check parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct BusHealth {
    /// Whether the check runs.
    pub enabled: bool,
    /// Error frames allowed.
    pub max_error_frames: u32,
    /// Unknown ids allowed.
    pub max_unknown_ids: u32,
    /// Counter gaps allowed.
    pub max_counter_gaps: u32,
    /// CRC failures allowed.
    pub max_crc_failures: u32,
    /// Highest bus load, percent.
    pub max_load_pct: f64,
}

impl Default for BusHealth {
    fn default() -> Self {
        Self {
            enabled: true,
            max_error_frames: 0,
            max_unknown_ids: 0,
            max_counter_gaps: 0,
            max_crc_failures: 0,
            max_load_pct: 50.0,
        }
    }
}

/// A board fault pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FaultMatch {
    /// The board, or any board.
    pub board: Option<BoardId>,
    /// The code.
    pub code: FaultCode,
}

impl FaultMatch {
    /// Whether a fault `code` reported by `board` matches.
    pub fn matches(self, board: BoardId, code: FaultCode) -> bool {
        self.code == code && self.board.is_none_or(|b| b == board)
    }
}

/// Board fault check parameters.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Faults {
    /// Whether the check runs.
    pub enabled: bool,
    /// Faults that do not fail the run.
    pub allowed: Vec<FaultMatch>,
}

/// Grip check parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Grip {
    /// Whether the check runs.
    pub enabled: bool,
    /// Smallest grip on held viscera, N.
    pub min_hold_n: f64,
    /// Largest grip, N.
    pub max_squeeze_n: f64,
    /// Largest slip of held viscera, mm.
    pub max_slip_mm: f64,
    /// The step lets go (a `release`): the hold ends, and neither grip nor slip is held to
    /// its limit until the viscera are held again. Set by validation, not in files.
    pub releasing: bool,
}

impl Default for Grip {
    fn default() -> Self {
        Self {
            enabled: true,
            min_hold_n: 1.0,
            max_squeeze_n: 15.0,
            max_slip_mm: 10.0,
            releasing: false,
        }
    }
}

/// Every check's parameters, defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct Checks {
    /// Joint limits.
    pub joint_limits: JointLimits,
    /// Stroke.
    pub stroke: StrokeCheck,
    /// Interference.
    pub interference: Interference,
    /// Cycle time.
    pub cycle_time: CycleTime,
    /// Bus health.
    pub bus_health: BusHealth,
    /// Board faults.
    pub faults: Faults,
    /// Grip on the viscera.
    pub grip: Grip,
}

impl Default for Checks {
    fn default() -> Self {
        Self {
            joint_limits: JointLimits::default(),
            stroke: StrokeCheck::default(),
            interference: Interference::default(),
            cycle_time: CycleTime::default(),
            bus_health: BusHealth::default(),
            faults: Faults {
                enabled: true,
                allowed: Vec::new(),
            },
            grip: Grip::default(),
        }
    }
}

impl Checks {
    /// Whether the named check runs (`Step` always does).
    pub fn is_enabled(&self, check: CheckName) -> bool {
        match check {
            CheckName::JointLimits => self.joint_limits.enabled,
            CheckName::Stroke => self.stroke.enabled,
            CheckName::Interference => self.interference.enabled,
            CheckName::CycleTime => self.cycle_time.enabled,
            CheckName::BusHealth => self.bus_health.enabled,
            CheckName::Faults => self.faults.enabled,
            CheckName::Grip => self.grip.enabled,
            CheckName::Step => true,
        }
    }
}

impl CheckName {
    /// The name used in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            CheckName::JointLimits => "joint_limits",
            CheckName::Stroke => "stroke",
            CheckName::Interference => "interference",
            CheckName::CycleTime => "cycle_time",
            CheckName::BusHealth => "bus_health",
            CheckName::Faults => "faults",
            CheckName::Grip => "grip",
            CheckName::Step => "step",
        }
    }

    /// The signals this check's violations can name (`crate::checks` reports joint angles,
    /// stroke and its rate, clearances, grip and slip; the bus checks name messages and
    /// counters, and a failed step its own message).
    pub fn reported_signals(self) -> impl Iterator<Item = Signal> {
        Signal::ALL.into_iter().filter(move |s| match self {
            CheckName::JointLimits => matches!(s, Signal::Theta { .. }),
            CheckName::Stroke => matches!(s, Signal::StrokeMm | Signal::ServoSpeedMmS),
            CheckName::Interference => {
                matches!(s, Signal::FingerClearanceMm | Signal::CarcassClearanceMm)
            }
            CheckName::Grip => matches!(s, Signal::GripN | Signal::VisceraSlipMm),
            CheckName::CycleTime | CheckName::BusHealth | CheckName::Faults | CheckName::Step => {
                false
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_joint_limits_are_table_1() {
        let j = JointLimits::default();
        assert_eq!(
            j.range(Finger::Left, Joint::Theta1),
            Range {
                lo: -90.0,
                hi: 90.0
            }
        );
        assert_eq!(
            j.range(Finger::Middle, Joint::Theta2),
            Range {
                lo: 86.0,
                hi: 100.0
            }
        );
        assert_eq!(
            j.range(Finger::Right, Joint::Theta3),
            Range { lo: -37.0, hi: 0.0 }
        );
    }

    #[test]
    fn fault_matches_any_board_when_none_is_given() {
        let any = FaultMatch {
            board: None,
            code: FaultCode::Stall,
        };
        assert!(any.matches(BoardId::Gear, FaultCode::Stall));
        assert!(!any.matches(BoardId::Gear, FaultCode::Limit));
        let servo = FaultMatch {
            board: Some(BoardId::Servo),
            code: FaultCode::Stall,
        };
        assert!(!servo.matches(BoardId::Gear, FaultCode::Stall));
    }
}

/// The messages whose signals `harness conform` compares: every cyclic report of the
/// boards but the heartbeats (their uptime and state are bookkeeping, not the machine).
pub const CONFORM_MESSAGES: [&str; 7] = [
    "ServoStatus",
    "GearStatus",
    "StageStatus",
    "JointAnglesMiddle",
    "JointAnglesLeft",
    "JointAnglesRight",
    "FingerContact",
];

/// A signal `harness conform` compares: a physical signal (one with a unit) of a
/// [`CONFORM_MESSAGES`] message, named `Message.Signal` as on the MCAP's `/can/<Message>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConformSignal {
    /// Its message.
    pub message: &'static can_protocol::catalog::MessageSpec,
    /// The signal.
    pub signal: &'static can_protocol::catalog::SignalSpec,
}

impl ConformSignal {
    /// Every compared signal, in DBC order.
    pub fn all() -> Vec<ConformSignal> {
        CONFORM_MESSAGES
            .iter()
            .filter_map(|m| can_protocol::catalog::message_by_name(m))
            .flat_map(|message| {
                message
                    .signals
                    .iter()
                    .filter(|s| !s.unit.is_empty())
                    .map(move |signal| ConformSignal { message, signal })
            })
            .collect()
    }

    /// `Message.Signal`.
    pub fn name(&self) -> String {
        format!("{}.{}", self.message.name, self.signal.name)
    }

    /// The signal called `Message.Signal`, if it is compared.
    pub fn by_name(name: &str) -> Option<ConformSignal> {
        Self::all().into_iter().find(|s| s.name() == name)
    }
}

/// How far a measured signal may stray from the twin's prediction, in the signal's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Largest residual RMS.
    pub rms: f64,
    /// Largest 95th percentile of |residual|.
    pub p95: f64,
    /// Largest |residual|.
    pub max: f64,
}

impl Band {
    /// The default band of a signal in `unit` (README § Conformance states them): a few
    /// DBC steps and sensor noise for positions, more for speeds and currents, which a
    /// 10 ms status period samples coarsely.
    pub fn default_for(unit: &str) -> Band {
        let (rms, p95, max) = match unit {
            "deg" => (0.5, 1.0, 3.0),
            "mm" => (0.25, 0.5, 1.5),
            "deg/s" => (10.0, 20.0, 80.0),
            "mm/s" => (3.0, 8.0, 40.0),
            "A" => (0.1, 0.2, 0.5),
            "N" => (0.5, 1.0, 3.0),
            _ => (1.0, 2.0, 5.0),
        };
        Band { rms, p95, max }
    }
}

/// The thresholds of `harness conform` and of shadow runs (`conformance:`).
#[derive(Debug, Clone, PartialEq)]
pub struct Conformance {
    /// Largest time lag of a signal (cross-correlation), either way.
    pub max_lag: hil_time::DurationNs,
    /// Largest offset between a state change or fault event and the twin's.
    pub max_event_offset: hil_time::DurationNs,
    /// Bands set for single signals (`Message.Signal`), over [`Band::default_for`].
    pub bands: Vec<(String, Band)>,
}

impl Default for Conformance {
    fn default() -> Self {
        Self {
            max_lag: hil_time::DurationNs::from_ms(20),
            max_event_offset: hil_time::DurationNs::from_ms(50),
            bands: Vec::new(),
        }
    }
}

impl Conformance {
    /// The band in force for `signal`.
    pub fn band(&self, signal: &ConformSignal) -> Band {
        let name = signal.name();
        self.bands
            .iter()
            .rev()
            .find(|(n, _)| *n == name)
            .map_or_else(|| Band::default_for(signal.signal.unit), |(_, b)| *b)
    }
}
