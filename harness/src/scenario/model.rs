//! The validated scenario the runner plays: units converted (durations in integer
//! nanoseconds), signals parsed, check defaults filled in and merged per step, every bound
//! checked against what the machine can physically do.
//!
//! Durations are plain `u64` nanoseconds (`*_ns` fields) so this module needs nothing from the
//! twin; `twin::time::DurationNs(ns)` wraps them without conversion.

use std::fmt;
use std::str::FromStr;

use serde_saphyr::Location;

use super::error::ErrorKind;
use super::raw::{self, Sp};
pub use super::raw::{Board, CarcassPreset, CheckName, FaultCode};

/// Nanoseconds in a second.
const NS_PER_S: f64 = 1e9;
/// Longest duration any timing field may have, seconds: a cell cycle is a few seconds, an hour
/// is certainly a typo.
const MAX_DURATION_S: f64 = 3600.0;
/// Default whole-run deadline, seconds.
pub const DEFAULT_TIMEOUT_S: f64 = 30.0;

/// Physical envelope of the machine, used to reject impossible commands with a hint.
pub mod limits {
    /// Tendon stroke from rest to full bend by eq. 3 of the paper, mm.
    pub const FULL_BEND_STROKE_MM: f64 = 9.4;
    /// Largest tendon stroke a command may ask for, mm (full bend plus margin for
    /// over-stroke tests; beyond this the roller cannot reel).
    pub const MAX_STROKE_MM: f64 = 15.0;
    /// Smallest stroke a command may ask for, mm (eq. 3 lengthens slightly near rest).
    pub const MIN_STROKE_MM: f64 = -1.0;
    /// Stage travel, mm.
    pub const MAX_DEPTH_MM: f64 = 250.0;
    /// Fastest stage speed, mm/s.
    pub const MAX_STAGE_SPEED_MM_S: f64 = 500.0;
    /// Fastest tendon speed, mm/s.
    pub const MAX_SERVO_SPEED_MM_S: f64 = 100.0;
    /// Fastest rotation, degrees/s.
    pub const MAX_GEAR_SPEED_DEG_S: f64 = 720.0;
    /// Largest theta1 the gears can be commanded to, degrees.
    pub const MAX_THETA1_DEG: f64 = 180.0;
    /// Largest magnitude of any joint angle or joint-limit bound, degrees.
    pub const MAX_JOINT_DEG: f64 = 180.0;
    /// Largest overlap with soft tissue a scenario may allow, mm (the cavity is 73 mm wide).
    pub const MAX_TISSUE_OVERLAP_MM: f64 = 50.0;
    /// Largest clearance a scenario may demand, mm.
    pub const MAX_CLEARANCE_MM: f64 = 100.0;
}

/// A finger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Finger {
    /// The fixed middle finger (no theta1).
    Middle,
    /// The left side finger.
    Left,
    /// The right side finger.
    Right,
}

impl Finger {
    /// All fingers, in report order.
    pub const ALL: [Finger; 3] = [Finger::Middle, Finger::Left, Finger::Right];

    /// Name as used in signal names.
    pub const fn name(self) -> &'static str {
        match self {
            Finger::Middle => "middle",
            Finger::Left => "left",
            Finger::Right => "right",
        }
    }
}

/// A joint of a finger (D-H numbering).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Joint {
    /// Rotation about the base axis.
    Theta1,
    /// Middle knuckle.
    Theta2,
    /// Distal knuckle.
    Theta3,
}

impl Joint {
    /// All joints.
    pub const ALL: [Joint; 3] = [Joint::Theta1, Joint::Theta2, Joint::Theta3];

    /// Name as used in signal names (with the unit).
    pub const fn name(self) -> &'static str {
        match self {
            Joint::Theta1 => "theta1_deg",
            Joint::Theta2 => "theta2_deg",
            Joint::Theta3 => "theta3_deg",
        }
    }

    /// Table 1 range, degrees.
    pub const fn table1_deg(self) -> Range {
        match self {
            Joint::Theta1 => Range {
                lo: -90.0,
                hi: 90.0,
            },
            Joint::Theta2 => Range {
                lo: 86.0,
                hi: 100.0,
            },
            Joint::Theta3 => Range { lo: -37.0, hi: 0.0 },
        }
    }
}

/// A signal a step or check can watch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Signal {
    /// A joint angle, degrees (the middle finger has no theta1).
    Theta {
        /// The finger.
        finger: Finger,
        /// The joint.
        joint: Joint,
    },
    /// Tendon stroke, mm (0 = rest, positive = reeled in).
    StrokeMm,
    /// Tendon tension, N (twin ground truth only).
    TensionN,
    /// Tendon servo speed, mm/s.
    ServoSpeedMmS,
    /// Tendon servo current, A.
    ServoCurrentA,
    /// Rotation gear angle, degrees.
    GearAngleDeg,
    /// Rotation gear speed, degrees/s.
    GearSpeedDegS,
    /// Rotation motor current, A.
    GearCurrentA,
    /// Insertion depth past the vent, mm.
    StageDepthMm,
    /// Stage speed, mm/s.
    StageSpeedMmS,
    /// Stage motor current, A.
    StageCurrentA,
    /// Smallest distance between knuckles of different fingers, mm.
    FingerClearanceMm,
    /// Smallest distance between a finger and the carcass, mm.
    CarcassClearanceMm,
}

impl Signal {
    /// Every signal, in a stable order.
    pub const ALL: [Signal; 20] = [
        Signal::Theta {
            finger: Finger::Middle,
            joint: Joint::Theta2,
        },
        Signal::Theta {
            finger: Finger::Middle,
            joint: Joint::Theta3,
        },
        Signal::Theta {
            finger: Finger::Left,
            joint: Joint::Theta1,
        },
        Signal::Theta {
            finger: Finger::Left,
            joint: Joint::Theta2,
        },
        Signal::Theta {
            finger: Finger::Left,
            joint: Joint::Theta3,
        },
        Signal::Theta {
            finger: Finger::Right,
            joint: Joint::Theta1,
        },
        Signal::Theta {
            finger: Finger::Right,
            joint: Joint::Theta2,
        },
        Signal::Theta {
            finger: Finger::Right,
            joint: Joint::Theta3,
        },
        Signal::StrokeMm,
        Signal::TensionN,
        Signal::ServoSpeedMmS,
        Signal::ServoCurrentA,
        Signal::GearAngleDeg,
        Signal::GearSpeedDegS,
        Signal::GearCurrentA,
        Signal::StageDepthMm,
        Signal::StageSpeedMmS,
        Signal::StageCurrentA,
        Signal::FingerClearanceMm,
        Signal::CarcassClearanceMm,
    ];

    /// The name used in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            Signal::Theta { finger, joint } => match (finger, joint) {
                (Finger::Middle, Joint::Theta1) => "middle.theta1_deg",
                (Finger::Middle, Joint::Theta2) => "middle.theta2_deg",
                (Finger::Middle, Joint::Theta3) => "middle.theta3_deg",
                (Finger::Left, Joint::Theta1) => "left.theta1_deg",
                (Finger::Left, Joint::Theta2) => "left.theta2_deg",
                (Finger::Left, Joint::Theta3) => "left.theta3_deg",
                (Finger::Right, Joint::Theta1) => "right.theta1_deg",
                (Finger::Right, Joint::Theta2) => "right.theta2_deg",
                (Finger::Right, Joint::Theta3) => "right.theta3_deg",
            },
            Signal::StrokeMm => "stroke_mm",
            Signal::TensionN => "tension_n",
            Signal::ServoSpeedMmS => "servo.speed_mm_s",
            Signal::ServoCurrentA => "servo.current_a",
            Signal::GearAngleDeg => "gear.angle_deg",
            Signal::GearSpeedDegS => "gear.speed_deg_s",
            Signal::GearCurrentA => "gear.current_a",
            Signal::StageDepthMm => "stage.depth_mm",
            Signal::StageSpeedMmS => "stage.speed_mm_s",
            Signal::StageCurrentA => "stage.current_a",
            Signal::FingerClearanceMm => "clearance.finger_mm",
            Signal::CarcassClearanceMm => "clearance.carcass_mm",
        }
    }

    /// Whether only the twin can provide this signal (no sensor on the real machine).
    pub const fn twin_only(self) -> bool {
        matches!(
            self,
            Signal::TensionN | Signal::FingerClearanceMm | Signal::CarcassClearanceMm
        )
    }

    /// The physically meaningful range of this signal, for checking thresholds in files.
    const fn plausible(self) -> Range {
        match self {
            Signal::Theta { .. } | Signal::GearAngleDeg => Range {
                lo: -limits::MAX_JOINT_DEG,
                hi: limits::MAX_JOINT_DEG,
            },
            Signal::StrokeMm => Range {
                lo: -limits::MAX_STROKE_MM,
                hi: limits::MAX_STROKE_MM,
            },
            Signal::StageDepthMm => Range {
                lo: -limits::MAX_DEPTH_MM,
                hi: limits::MAX_DEPTH_MM,
            },
            _ => Range {
                lo: f64::MIN,
                hi: f64::MAX,
            },
        }
    }
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a signal name was not accepted; `Display` says what to write instead.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownSignal {
    /// The nearest valid name, if one is close.
    pub suggestion: Option<&'static str>,
    /// The middle finger was given a theta1.
    pub middle_theta1: bool,
}

impl fmt::Display for UnknownSignal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.middle_theta1 {
            write!(f, "the middle finger is fixed and has no theta1; ")?;
        }
        if let Some(s) = self.suggestion {
            write!(f, "did you mean `{s}`? ")?;
        }
        write!(f, "signals are: {}", signal_list())
    }
}

fn signal_list() -> String {
    Signal::ALL
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}

impl FromStr for Signal {
    type Err = UnknownSignal;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if let Some(sig) = Signal::ALL.iter().find(|sig| sig.name() == s) {
            return Ok(*sig);
        }
        let middle_theta1 = s == "middle.theta1_deg";
        let suggestion = if middle_theta1 {
            None
        } else {
            did_you_mean(s, Signal::ALL.iter().map(|sig| sig.name()))
        };
        Err(UnknownSignal {
            suggestion,
            middle_theta1,
        })
    }
}

/// The candidate closest to `word`, if it is close enough to be a typo: a candidate that
/// starts with `word` (a name without its unit, `stroke` for `stroke_mm`), else the nearest by
/// edit distance within a third of the word's length.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let candidates: Vec<&'a str> = candidates.into_iter().collect();
    if word.len() >= 3
        && let Some(c) = candidates
            .iter()
            .filter(|c| c.starts_with(word))
            .min_by_key(|c| c.len())
    {
        return Some(c);
    }
    let budget = (word.chars().count() / 3).max(2);
    candidates
        .into_iter()
        .map(|c| (levenshtein(word, c), c))
        .filter(|(d, _)| *d <= budget)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = Vec::with_capacity(b.len() + 1);
        cur.push(i + 1);
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// A closed interval `[lo, hi]`, `lo < hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Range {
    /// Whether `x` is inside, bounds included.
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// A condition on a signal value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Condition {
    /// `|x - value| <= tolerance`.
    Near {
        /// Target.
        value: f64,
        /// Allowed distance, > 0.
        tolerance: f64,
    },
    /// `x <= value`.
    Below(f64),
    /// `x >= value`.
    Above(f64),
    /// `lo <= x <= hi`.
    Between(Range),
}

impl Condition {
    /// Whether `x` satisfies the condition.
    pub fn holds(self, x: f64) -> bool {
        match self {
            Condition::Near { value, tolerance } => (x - value).abs() <= tolerance,
            Condition::Below(v) => x <= v,
            Condition::Above(v) => x >= v,
            Condition::Between(r) => r.contains(x),
        }
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Condition::Near { value, tolerance } => write!(f, "{value} ± {tolerance}"),
            Condition::Below(v) => write!(f, "≤ {v}"),
            Condition::Above(v) => write!(f, "≥ {v}"),
            Condition::Between(r) => write!(f, "in [{}, {}]", r.lo, r.hi),
        }
    }
}

/// A signal and a condition on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalCondition {
    /// The signal.
    pub signal: Signal,
    /// The condition.
    pub condition: Condition,
}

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
        self.ranges[finger as usize][joint as usize]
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
    pub board: Option<Board>,
    /// The code.
    pub code: FaultCode,
}

impl FaultMatch {
    /// Whether a fault `code` reported by `board` matches.
    pub fn matches(self, board: Board, code: FaultCode) -> bool {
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
            CheckName::Step => "step",
        }
    }
}

/// How far a grasp reels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GraspTarget {
    /// To a tendon stroke, mm.
    Stroke {
        /// Target stroke, mm.
        stroke_mm: f64,
    },
    /// Until a condition holds (`Below` or `Above` only).
    Until(SignalCondition),
}

/// A fault to inject into the twin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The tendon servo stalls.
    ServoStall,
    /// The tendon gains slack.
    TendonSlack {
        /// Extra length, mm (> 0).
        extra_mm: f64,
    },
    /// The tendon breaks.
    TendonBreak,
    /// The rotation motor stalls.
    GearStall,
    /// The stage stalls.
    StageStall,
    /// Joint sensors get Gaussian noise.
    SensorNoise {
        /// Standard deviation, degrees (> 0).
        std_deg: f64,
    },
    /// One joint sensor reads with an offset.
    SensorOffset {
        /// The finger.
        finger: Finger,
        /// The joint.
        joint: Joint,
        /// Offset, degrees.
        offset_deg: f64,
    },
    /// A board stops sending.
    BoardSilent {
        /// The board.
        board: Board,
    },
    /// The harness stops its own heartbeat.
    HeartbeatStop,
}

/// What a step does.
#[derive(Debug, Clone, PartialEq)]
pub enum StepKind {
    /// Enable drives.
    Enable {
        /// Tendon servo.
        servo: bool,
        /// Rotation motor.
        gear: bool,
        /// Stage.
        stage: bool,
        /// Deadline for the boards to report enabled.
        within_ns: u64,
    },
    /// Stage in to a depth.
    Insert {
        /// Depth, mm.
        depth_mm: f64,
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within_ns: Option<u64>,
    },
    /// Side fingers to theta1 (left +, right −).
    Rotate {
        /// Target theta1, degrees.
        theta1_deg: f64,
        /// Speed, degrees/s.
        speed_deg_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within_ns: Option<u64>,
    },
    /// Reel the tendon in.
    Grasp {
        /// How far.
        target: GraspTarget,
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within_ns: Option<u64>,
    },
    /// Let the tendon out to rest.
    Release {
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within_ns: Option<u64>,
    },
    /// Stage back out.
    Retract {
        /// Target depth, mm.
        depth_mm: f64,
        /// Speed, mm/s.
        speed_mm_s: f64,
        /// Deadline for the motion to finish; `None` (`no_wait`): start it and go on.
        within_ns: Option<u64>,
    },
    /// A signal must satisfy a condition before the deadline.
    Expect {
        /// Signal and condition.
        expect: SignalCondition,
        /// Deadline.
        within_ns: u64,
    },
    /// A signal must satisfy a condition throughout.
    Hold {
        /// Signal and condition.
        hold: SignalCondition,
        /// Duration.
        for_ns: u64,
    },
    /// Do nothing.
    Wait {
        /// Duration.
        for_ns: u64,
    },
    /// Emergency stop.
    EStop,
    /// Inject a fault (twin only).
    Inject {
        /// The fault.
        fault: Fault,
    },
    /// A board must report a fault before the deadline.
    ExpectFault {
        /// Board.
        board: Board,
        /// Code.
        code: FaultCode,
        /// Deadline.
        within_ns: u64,
    },
}

impl StepKind {
    /// The step's key in scenario files.
    pub const fn name(&self) -> &'static str {
        match self {
            StepKind::Enable { .. } => "enable",
            StepKind::Insert { .. } => "insert",
            StepKind::Rotate { .. } => "rotate",
            StepKind::Grasp { .. } => "grasp",
            StepKind::Release { .. } => "release",
            StepKind::Retract { .. } => "retract",
            StepKind::Expect { .. } => "expect",
            StepKind::Hold { .. } => "hold",
            StepKind::Wait { .. } => "wait",
            StepKind::EStop => "estop",
            StepKind::Inject { .. } => "inject",
            StepKind::ExpectFault { .. } => "expect_fault",
        }
    }

    /// The step's deadline or duration, if it has one.
    pub const fn duration_ns(&self) -> Option<u64> {
        match *self {
            StepKind::Insert { within_ns, .. }
            | StepKind::Rotate { within_ns, .. }
            | StepKind::Grasp { within_ns, .. }
            | StepKind::Release { within_ns, .. }
            | StepKind::Retract { within_ns, .. } => within_ns,
            StepKind::Enable { within_ns, .. }
            | StepKind::Expect { within_ns, .. }
            | StepKind::ExpectFault { within_ns, .. } => Some(within_ns),
            StepKind::Hold { for_ns, .. } | StepKind::Wait { for_ns } => Some(for_ns),
            StepKind::EStop | StepKind::Inject { .. } => None,
        }
    }
}

/// One validated step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Index in `steps` (0-based, as in key paths `steps[3]`).
    pub index: usize,
    /// Line of the step in the file (1-based), for reports.
    pub line: u64,
    /// What it does.
    pub kind: StepKind,
    /// Checks in force during this step: the whole-run checks with the step's overrides.
    pub checks: Checks,
}

/// The failure a negative scenario must produce.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExpectedFailure {
    /// The check that must fail.
    pub check: CheckName,
    /// The signal the violation must name, if given.
    pub signal: Option<Signal>,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// What it proves.
    pub description: String,
    /// The file it was loaded from (or the name given to `load_str`).
    pub source: String,
    /// The YAML text it was loaded from (recorded with every run).
    pub text: String,
    /// Carcass preset.
    pub carcass: CarcassPreset,
    /// Twin seed, if the file fixes one.
    pub seed: Option<u64>,
    /// Whole-run deadline.
    pub timeout_ns: u64,
    /// Whole-run checks.
    pub checks: Checks,
    /// Steps, in order (never empty).
    pub steps: Vec<Step>,
    /// For a negative scenario, the failure it must produce.
    pub expected_failure: Option<ExpectedFailure>,
}

impl Scenario {
    /// Whether a step injects a fault, so the scenario needs a twin target.
    pub fn needs_twin(&self) -> bool {
        self.steps
            .iter()
            .any(|s| matches!(s.kind, StepKind::Inject { .. }))
    }
}

/// A validation failure before it is given its file and source text.
#[derive(Debug, Clone)]
pub(crate) struct Issue {
    pub kind: ErrorKind,
    pub loc: Location,
    pub path: String,
    pub message: String,
    pub help: Option<String>,
}

type V<T> = Result<T, Issue>;

fn issue(
    kind: ErrorKind,
    loc: Location,
    path: &str,
    message: String,
    help: Option<String>,
) -> Issue {
    Issue {
        kind,
        loc,
        path: path.to_owned(),
        message,
        help,
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

fn finite(v: &Sp<f64>, path: &str) -> V<f64> {
    if v.value.is_finite() {
        Ok(v.value)
    } else {
        Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("{} is not a finite number", v.value),
            None,
        ))
    }
}

/// A value in `[lo, hi]`; `what` explains the bound in the hint.
fn bounded(v: &Sp<f64>, path: &str, lo: f64, hi: f64, hint: &str) -> V<f64> {
    let x = finite(v, path)?;
    if lo <= x && x <= hi {
        Ok(x)
    } else {
        Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("{x} is outside the possible range [{lo}, {hi}]"),
            Some(hint.to_owned()),
        ))
    }
}

fn positive(v: &Sp<f64>, path: &str, max: f64, hint: &str) -> V<f64> {
    let x = finite(v, path)?;
    if x > 0.0 && x <= max {
        Ok(x)
    } else if x <= 0.0 {
        Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("{x} must be greater than 0"),
            Some(hint.to_owned()),
        ))
    } else {
        Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("{x} is larger than the possible {max}"),
            Some(hint.to_owned()),
        ))
    }
}

fn non_negative(v: &Sp<f64>, path: &str, hint: &str) -> V<f64> {
    let x = finite(v, path)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("{x} must not be negative"),
            Some(hint.to_owned()),
        ))
    }
}

fn duration(v: &Sp<f64>, path: &str) -> V<u64> {
    let s = positive(
        v,
        path,
        MAX_DURATION_S,
        "durations are seconds, greater than 0 and at most 3600 (e.g. `within_s: 1.5`)",
    )?;
    Ok((s * NS_PER_S).round() as u64)
}

fn range(v: &Sp<[f64; 2]>, path: &str, lo_max: f64, hi_max: f64, hint: &str) -> V<Range> {
    let [lo, hi] = v.value;
    if !lo.is_finite() || !hi.is_finite() {
        return Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("[{lo}, {hi}] has a bound that is not a finite number"),
            None,
        ));
    }
    if lo >= hi {
        return Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("[{lo}, {hi}] is empty: the lower bound must be less than the upper"),
            Some("write ranges as `[lo, hi]` with lo < hi".to_owned()),
        ));
    }
    if lo < lo_max || hi > hi_max {
        return Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("[{lo}, {hi}] reaches outside the possible range [{lo_max}, {hi_max}]"),
            Some(hint.to_owned()),
        ));
    }
    Ok(Range { lo, hi })
}

fn signal(v: &Sp<raw::SignalName>, path: &str) -> V<Signal> {
    v.value.0.parse::<Signal>().map_err(|e| {
        issue(
            ErrorKind::UnknownSignal,
            v.loc,
            path,
            format!("unknown signal `{}`", v.value.0),
            Some(e.to_string()),
        )
    })
}

fn apply_checks(base: &Checks, raw: &raw::RawChecks, path: &str) -> V<Checks> {
    let mut c = base.clone();
    if let Some(j) = &raw.joint_limits {
        let p = join(path, "joint_limits");
        let j = &j.value;
        if let Some(e) = j.enabled {
            c.joint_limits.enabled = e;
        }
        if let Some(t) = &j.tolerance_deg {
            c.joint_limits.tolerance_deg =
                non_negative(t, &join(&p, "tolerance_deg"), "a tolerance in degrees, ≥ 0")?;
        }
        for (fi, (finger, raw_f)) in [
            (Finger::Middle, &j.middle),
            (Finger::Left, &j.left),
            (Finger::Right, &j.right),
        ]
        .into_iter()
        .enumerate()
        {
            let Some(raw_f) = raw_f else { continue };
            let fp = join(&p, finger.name());
            for (ji, (joint, r)) in [
                (Joint::Theta1, &raw_f.value.theta1_deg),
                (Joint::Theta2, &raw_f.value.theta2_deg),
                (Joint::Theta3, &raw_f.value.theta3_deg),
            ]
            .into_iter()
            .enumerate()
            {
                let Some(r) = r else { continue };
                let jp = join(&fp, joint.name());
                if finger == Finger::Middle && joint == Joint::Theta1 {
                    return Err(issue(
                        ErrorKind::InvalidValue,
                        r.loc,
                        &jp,
                        "the middle finger has no theta1".to_owned(),
                        Some(
                            "the middle finger is fixed; only the side fingers (left, right) rotate"
                                .to_owned(),
                        ),
                    ));
                }
                c.joint_limits.ranges[fi][ji] = range(
                    r,
                    &jp,
                    -limits::MAX_JOINT_DEG,
                    limits::MAX_JOINT_DEG,
                    "joint limits are D-H angles in degrees within ±180",
                )?;
            }
        }
    }
    if let Some(s) = &raw.stroke {
        let p = join(path, "stroke");
        let s = &s.value;
        if let Some(e) = s.enabled {
            c.stroke.enabled = e;
        }
        let hint = "the tendon stroke runs from about 0 (rest) to 9.4 mm (full bend, eq. 3)";
        if let Some(v) = &s.min_mm {
            c.stroke.range_mm.lo = bounded(
                v,
                &join(&p, "min_mm"),
                -limits::MAX_STROKE_MM,
                limits::MAX_STROKE_MM,
                hint,
            )?;
        }
        if let Some(v) = &s.max_mm {
            c.stroke.range_mm.hi = bounded(
                v,
                &join(&p, "max_mm"),
                -limits::MAX_STROKE_MM,
                limits::MAX_STROKE_MM,
                hint,
            )?;
        }
        if c.stroke.range_mm.lo >= c.stroke.range_mm.hi {
            let loc = s
                .max_mm
                .as_ref()
                .or(s.min_mm.as_ref())
                .map_or(Location::UNKNOWN, |v| v.loc);
            let key = if s.max_mm.is_some() {
                "max_mm"
            } else {
                "min_mm"
            };
            return Err(issue(
                ErrorKind::InvalidValue,
                loc,
                &join(&p, key),
                format!(
                    "min_mm {} is not below max_mm {}",
                    c.stroke.range_mm.lo, c.stroke.range_mm.hi
                ),
                Some("min_mm must be less than max_mm (defaults -0.5 and 9.5)".to_owned()),
            ));
        }
        if let Some(v) = &s.max_rate_mm_s {
            c.stroke.max_rate_mm_s = positive(
                v,
                &join(&p, "max_rate_mm_s"),
                limits::MAX_SERVO_SPEED_MM_S * 10.0,
                "a rate limit in mm/s, > 0",
            )?;
        }
    }
    if let Some(i) = &raw.interference {
        let p = join(path, "interference");
        let i = &i.value;
        if let Some(e) = i.enabled {
            c.interference.enabled = e;
        }
        let hint = "a clearance in mm, ≥ 0";
        if let Some(v) = &i.min_finger_clearance_mm {
            c.interference.min_finger_clearance_mm =
                non_negative(v, &join(&p, "min_finger_clearance_mm"), hint)?;
        }
        if let Some(v) = &i.min_carcass_clearance_mm {
            c.interference.min_carcass_clearance_mm = bounded(
                v,
                &join(&p, "min_carcass_clearance_mm"),
                -limits::MAX_TISSUE_OVERLAP_MM,
                limits::MAX_CLEARANCE_MM,
                "a clearance in mm; negative allows that much overlap with soft tissue (e.g. the vent cut stretching as the viscera come out), at most 50 mm",
            )?;
        }
    }
    if let Some(t) = &raw.cycle_time {
        let p = join(path, "cycle_time");
        if let Some(e) = t.value.enabled {
            c.cycle_time.enabled = e;
        }
        if let Some(v) = &t.value.tolerance_pct {
            c.cycle_time.tolerance_pct = positive(
                v,
                &join(&p, "tolerance_pct"),
                1000.0,
                "a percentage of the DBC cycle time, > 0 (default 50)",
            )?;
        }
    }
    if let Some(b) = &raw.bus_health {
        let p = join(path, "bus_health");
        let b = &b.value;
        let h = &mut c.bus_health;
        if let Some(e) = b.enabled {
            h.enabled = e;
        }
        h.max_error_frames = b.max_error_frames.unwrap_or(h.max_error_frames);
        h.max_unknown_ids = b.max_unknown_ids.unwrap_or(h.max_unknown_ids);
        h.max_counter_gaps = b.max_counter_gaps.unwrap_or(h.max_counter_gaps);
        h.max_crc_failures = b.max_crc_failures.unwrap_or(h.max_crc_failures);
        if let Some(v) = &b.max_load_pct {
            h.max_load_pct = positive(
                v,
                &join(&p, "max_load_pct"),
                100.0,
                "bus load in percent, in (0, 100]",
            )?;
        }
    }
    if let Some(f) = &raw.faults {
        if let Some(e) = f.value.enabled {
            c.faults.enabled = e;
        }
        if let Some(allowed) = &f.value.allowed {
            c.faults.allowed = allowed
                .iter()
                .map(|m| FaultMatch {
                    board: m.board,
                    code: m.code,
                })
                .collect();
        }
    }
    Ok(c)
}

/// Exactly one of `value`+`tolerance`, `below`, `above`, `between`.
#[expect(clippy::too_many_arguments, reason = "one parameter per condition key")]
fn condition(
    loc: Location,
    path: &str,
    value: &Option<Sp<f64>>,
    tolerance: &Option<Sp<f64>>,
    below: &Option<Sp<f64>>,
    above: &Option<Sp<f64>>,
    between: &Option<Sp<[f64; 2]>>,
    sig: Signal,
) -> V<Condition> {
    let plausible = sig.plausible();
    let given = [
        value.is_some(),
        below.is_some(),
        above.is_some(),
        between.is_some(),
    ]
    .into_iter()
    .filter(|g| *g)
    .count();
    let help =
        "give exactly one of `value` (with `tolerance`), `below`, `above` or `between: [lo, hi]`";
    if given != 1 {
        return Err(issue(
            ErrorKind::InvalidValue,
            loc,
            path,
            if given == 0 {
                "no condition given".to_owned()
            } else {
                "more than one condition given".to_owned()
            },
            Some(help.to_owned()),
        ));
    }
    let hint = format!(
        "{} ranges over [{}, {}]",
        sig.name(),
        plausible.lo,
        plausible.hi
    );
    if let Some(v) = value {
        let x = bounded(v, &join(path, "value"), plausible.lo, plausible.hi, &hint)?;
        let Some(t) = tolerance else {
            return Err(issue(
                ErrorKind::InvalidValue,
                v.loc,
                &join(path, "value"),
                "`value` needs a `tolerance`".to_owned(),
                Some("e.g. `value: 60, tolerance: 1` for 60 ± 1".to_owned()),
            ));
        };
        let t = positive(
            t,
            &join(path, "tolerance"),
            f64::MAX,
            "a tolerance must be greater than 0",
        )?;
        return Ok(Condition::Near {
            value: x,
            tolerance: t,
        });
    }
    if let Some(t) = tolerance {
        return Err(issue(
            ErrorKind::InvalidValue,
            t.loc,
            &join(path, "tolerance"),
            "`tolerance` only goes with `value`".to_owned(),
            Some(help.to_owned()),
        ));
    }
    if let Some(v) = below {
        return Ok(Condition::Below(bounded(
            v,
            &join(path, "below"),
            plausible.lo,
            plausible.hi,
            &hint,
        )?));
    }
    if let Some(v) = above {
        return Ok(Condition::Above(bounded(
            v,
            &join(path, "above"),
            plausible.lo,
            plausible.hi,
            &hint,
        )?));
    }
    match between {
        Some(r) => Ok(Condition::Between(range(
            r,
            &join(path, "between"),
            plausible.lo,
            plausible.hi,
            &hint,
        )?)),
        None => Err(issue(
            ErrorKind::InvalidValue,
            loc,
            path,
            "no condition given".to_owned(),
            Some(help.to_owned()),
        )),
    }
}

fn speed(v: &Option<Sp<f64>>, path: &str, default: f64, max: f64, unit: &str) -> V<f64> {
    match v {
        None => Ok(default),
        Some(v) => positive(
            v,
            path,
            max,
            &format!("a speed in {unit}, greater than 0 and at most {max}"),
        ),
    }
}

fn step(raw: &Sp<raw::RawStep>, index: usize, base: &Checks) -> V<Step> {
    use raw::RawStep as R;
    let sp = format!("steps[{index}]");
    let (name, overrides) = match &raw.value {
        R::Enable(s) => ("enable", &s.checks),
        R::Insert(s) => ("insert", &s.checks),
        R::Rotate(s) => ("rotate", &s.checks),
        R::Grasp(s) => ("grasp", &s.checks),
        R::Release(s) => ("release", &s.checks),
        R::Retract(s) => ("retract", &s.checks),
        R::Expect(s) => ("expect", &s.checks),
        R::Hold(s) => ("hold", &s.checks),
        R::Wait(s) => ("wait", &s.checks),
        R::Estop(s) => ("estop", &s.checks),
        R::Inject(s) => ("inject", &s.checks),
        R::ExpectFault(s) => ("expect_fault", &s.checks),
    };
    let p = join(&sp, name);
    let k = |key: &str| join(&p, key);
    let checks = match overrides {
        Some(o) => apply_checks(base, o, &k("checks"))?,
        None => base.clone(),
    };
    let stage_max = limits::MAX_STAGE_SPEED_MM_S;
    let servo_max = limits::MAX_SERVO_SPEED_MM_S;
    let kind = match &raw.value {
        R::Enable(s) => StepKind::Enable {
            servo: s.servo.unwrap_or(true),
            gear: s.gear.unwrap_or(true),
            stage: s.stage.unwrap_or(true),
            within_ns: match &s.within_s {
                Some(w) => duration(w, &k("within_s"))?,
                None => 1_000_000_000,
            },
        },
        R::Insert(s) => StepKind::Insert {
            depth_mm: positive(
                &s.depth_mm,
                &k("depth_mm"),
                limits::MAX_DEPTH_MM,
                "the stage travels up to 250 mm past the vent; the viscera top is at 180 mm",
            )?,
            speed_mm_s: speed(&s.speed_mm_s, &k("speed_mm_s"), 120.0, stage_max, "mm/s")?,
            within_ns: motion_deadline(&s.within_s, &s.no_wait, raw.loc, &p)?,
        },
        R::Rotate(s) => StepKind::Rotate {
            theta1_deg: bounded(
                &s.theta1_deg,
                &k("theta1_deg"),
                -limits::MAX_THETA1_DEG,
                limits::MAX_THETA1_DEG,
                "theta1 is the side fingers' rotation in degrees; Table 1 allows -90…90, \
                 the grasp uses about ±60",
            )?,
            speed_deg_s: speed(
                &s.speed_deg_s,
                &k("speed_deg_s"),
                90.0,
                limits::MAX_GEAR_SPEED_DEG_S,
                "degrees/s",
            )?,
            within_ns: motion_deadline(&s.within_s, &s.no_wait, raw.loc, &p)?,
        },
        R::Grasp(s) => {
            let target = match (&s.stroke_mm, &s.until) {
                (Some(st), None) => GraspTarget::Stroke {
                    stroke_mm: bounded(
                        st,
                        &k("stroke_mm"),
                        limits::MIN_STROKE_MM,
                        limits::MAX_STROKE_MM,
                        "the tendon stroke runs from 0 (rest) to about 9.4 mm (full bend, \
                         eq. 3); the roller cannot reel past 15 mm",
                    )?,
                },
                (None, Some(u)) => {
                    let up = k("until");
                    let sig = signal(&u.value.signal, &join(&up, "signal"))?;
                    let cond = condition(
                        u.loc,
                        &up,
                        &None,
                        &None,
                        &u.value.below,
                        &u.value.above,
                        &None,
                        sig,
                    )
                    .map_err(|mut e| {
                        if e.message == "no condition given" || e.message.starts_with("more than") {
                            e.help = Some("give exactly one of `below` or `above`".to_owned());
                        }
                        e
                    })?;
                    GraspTarget::Until(SignalCondition {
                        signal: sig,
                        condition: cond,
                    })
                }
                _ => {
                    return Err(issue(
                        ErrorKind::InvalidValue,
                        raw.loc,
                        &p,
                        "a grasp needs exactly one of `stroke_mm` and `until`".to_owned(),
                        Some(
                            "e.g. `grasp: { stroke_mm: 7.5, within_s: 2 }` or \
                             `grasp: { until: { signal: middle.theta3_deg, below: -30 }, within_s: 3 }`"
                                .to_owned(),
                        ),
                    ));
                }
            };
            StepKind::Grasp {
                target,
                speed_mm_s: speed(&s.speed_mm_s, &k("speed_mm_s"), 15.0, servo_max, "mm/s")?,
                within_ns: motion_deadline(&s.within_s, &s.no_wait, raw.loc, &p)?,
            }
        }
        R::Release(s) => StepKind::Release {
            speed_mm_s: speed(&s.speed_mm_s, &k("speed_mm_s"), 20.0, servo_max, "mm/s")?,
            within_ns: motion_deadline(&s.within_s, &s.no_wait, raw.loc, &p)?,
        },
        R::Retract(s) => StepKind::Retract {
            depth_mm: match &s.depth_mm {
                None => 0.0,
                Some(d) => bounded(
                    d,
                    &k("depth_mm"),
                    0.0,
                    limits::MAX_DEPTH_MM,
                    "a depth past the vent in mm, 0 (clear) to 250",
                )?,
            },
            speed_mm_s: speed(&s.speed_mm_s, &k("speed_mm_s"), 120.0, stage_max, "mm/s")?,
            within_ns: motion_deadline(&s.within_s, &s.no_wait, raw.loc, &p)?,
        },
        R::Expect(s) => {
            let sig = signal(&s.signal, &k("signal"))?;
            let cond = condition(
                raw.loc,
                &p,
                &s.value,
                &s.tolerance,
                &s.below,
                &s.above,
                &s.between,
                sig,
            )?;
            StepKind::Expect {
                expect: SignalCondition {
                    signal: sig,
                    condition: cond,
                },
                within_ns: duration(&s.within_s, &k("within_s"))?,
            }
        }
        R::Hold(s) => {
            let sig = signal(&s.signal, &k("signal"))?;
            let cond = condition(
                raw.loc,
                &p,
                &s.value,
                &s.tolerance,
                &s.below,
                &s.above,
                &s.between,
                sig,
            )?;
            StepKind::Hold {
                hold: SignalCondition {
                    signal: sig,
                    condition: cond,
                },
                for_ns: duration(&s.for_s, &k("for_s"))?,
            }
        }
        R::Wait(s) => StepKind::Wait {
            for_ns: duration(&s.for_s, &k("for_s"))?,
        },
        R::Estop(_) => StepKind::EStop,
        R::Inject(s) => StepKind::Inject {
            fault: inject(s, &p)?,
        },
        R::ExpectFault(s) => StepKind::ExpectFault {
            board: s.board,
            code: s.code,
            within_ns: duration(&s.within_s, &k("within_s"))?,
        },
    };
    Ok(Step {
        index,
        line: raw.loc.line(),
        kind,
        checks,
    })
}

fn inject(s: &raw::RawInject, p: &str) -> V<Fault> {
    use raw::FaultKind as F;
    let kind = s.fault.value;
    let name = match kind {
        F::ServoStall => "servo_stall",
        F::TendonSlack => "tendon_slack",
        F::TendonBreak => "tendon_break",
        F::GearStall => "gear_stall",
        F::StageStall => "stage_stall",
        F::SensorNoise => "sensor_noise",
        F::SensorOffset => "sensor_offset",
        F::BoardSilent => "board_silent",
        F::HeartbeatStop => "heartbeat_stop",
    };
    let wanted: &[&str] = match kind {
        F::TendonSlack => &["extra_mm"],
        F::SensorNoise => &["std_deg"],
        F::SensorOffset => &["joint", "offset_deg"],
        F::BoardSilent => &["board"],
        _ => &[],
    };
    let present: [(&str, Option<Location>); 5] = [
        ("extra_mm", s.extra_mm.as_ref().map(|v| v.loc)),
        ("std_deg", s.std_deg.as_ref().map(|v| v.loc)),
        ("joint", s.joint.as_ref().map(|v| v.loc)),
        ("offset_deg", s.offset_deg.as_ref().map(|v| v.loc)),
        ("board", s.board.as_ref().map(|v| v.loc)),
    ];
    let needs = if wanted.is_empty() {
        format!("`{name}` takes no parameters")
    } else {
        format!(
            "`{name}` takes {}",
            wanted
                .iter()
                .map(|w| format!("`{w}`"))
                .collect::<Vec<_>>()
                .join(" and ")
        )
    };
    for (key, loc) in present {
        if let Some(loc) = loc
            && !wanted.contains(&key)
        {
            return Err(issue(
                ErrorKind::InvalidValue,
                loc,
                &join(p, key),
                format!("`{key}` does not apply to fault `{name}`"),
                Some(needs),
            ));
        }
    }
    let missing = |key: &str| {
        issue(
            ErrorKind::InvalidValue,
            s.fault.loc,
            &join(p, "fault"),
            format!("fault `{name}` needs `{key}`"),
            Some(needs.clone()),
        )
    };
    Ok(match kind {
        F::ServoStall => Fault::ServoStall,
        F::TendonBreak => Fault::TendonBreak,
        F::GearStall => Fault::GearStall,
        F::StageStall => Fault::StageStall,
        F::HeartbeatStop => Fault::HeartbeatStop,
        F::TendonSlack => {
            let v = s.extra_mm.as_ref().ok_or_else(|| missing("extra_mm"))?;
            Fault::TendonSlack {
                extra_mm: positive(
                    v,
                    &join(p, "extra_mm"),
                    50.0,
                    "extra tendon length in mm, in (0, 50]",
                )?,
            }
        }
        F::SensorNoise => {
            let v = s.std_deg.as_ref().ok_or_else(|| missing("std_deg"))?;
            Fault::SensorNoise {
                std_deg: positive(
                    v,
                    &join(p, "std_deg"),
                    90.0,
                    "a standard deviation in degrees, in (0, 90]",
                )?,
            }
        }
        F::SensorOffset => {
            let j = s.joint.as_ref().ok_or_else(|| missing("joint"))?;
            let o = s.offset_deg.as_ref().ok_or_else(|| missing("offset_deg"))?;
            let Signal::Theta { finger, joint } = signal(j, &join(p, "joint"))? else {
                return Err(issue(
                    ErrorKind::InvalidValue,
                    j.loc,
                    &join(p, "joint"),
                    format!("`{}` is not a joint angle", j.value.0),
                    Some("name a joint signal such as `left.theta2_deg`".to_owned()),
                ));
            };
            Fault::SensorOffset {
                finger,
                joint,
                offset_deg: bounded(
                    o,
                    &join(p, "offset_deg"),
                    -limits::MAX_JOINT_DEG,
                    limits::MAX_JOINT_DEG,
                    "an offset in degrees within ±180",
                )?,
            }
        }
        F::BoardSilent => Fault::BoardSilent {
            board: s.board.as_ref().ok_or_else(|| missing("board"))?.value,
        },
    })
}

pub(crate) fn validate(raw: &raw::RawScenario, source: &str) -> V<Scenario> {
    let text = |v: &Sp<String>, key: &str| -> V<String> {
        let t = v.value.trim();
        if t.is_empty() {
            Err(issue(
                ErrorKind::InvalidValue,
                v.loc,
                key,
                format!("`{key}` is empty"),
                Some(format!("write a {key} for reports")),
            ))
        } else {
            Ok(t.to_owned())
        }
    };
    let name = text(&raw.name, "name")?;
    let description = text(&raw.description, "description")?;
    let timeout_ns = match &raw.timeout_s {
        Some(t) => duration(t, "timeout_s")?,
        None => (DEFAULT_TIMEOUT_S * NS_PER_S) as u64,
    };
    let checks = apply_checks(&Checks::default(), &raw.checks, "checks")?;
    if raw.steps.value.is_empty() {
        return Err(issue(
            ErrorKind::EmptySteps,
            raw.steps.loc,
            "steps",
            "a scenario needs at least one step".to_owned(),
            Some(format!(
                "add steps such as `- enable: {{}}` or `- insert: {{ depth_mm: 180, within_s: 3 }}`; \
                 step kinds are: {}",
                STEP_KINDS.join(", ")
            )),
        ));
    }
    let steps = raw
        .steps
        .value
        .iter()
        .enumerate()
        .map(|(i, s)| step(s, i, &checks))
        .collect::<V<Vec<_>>>()?;
    let expected_failure = match &raw.expected_failure {
        None => None,
        Some(f) => {
            let check = f.value.check.value;
            if !checks.is_enabled(check) {
                return Err(issue(
                    ErrorKind::InvalidValue,
                    f.value.check.loc,
                    "expected_failure.check",
                    format!(
                        "the expected failure names check `{}`, which is disabled",
                        check.name()
                    ),
                    Some(format!(
                        "enable `checks.{}` or expect another check",
                        check.name()
                    )),
                ));
            }
            let signal = match &f.value.signal {
                None => None,
                Some(s) => Some(signal(s, "expected_failure.signal")?),
            };
            Some(ExpectedFailure { check, signal })
        }
    };
    let total_ns: u64 = steps
        .iter()
        .filter(|s| matches!(s.kind, StepKind::Wait { .. } | StepKind::Hold { .. }))
        .filter_map(|s| s.kind.duration_ns())
        .sum();
    if total_ns > timeout_ns {
        let loc = raw.timeout_s.as_ref().map_or(Location::UNKNOWN, |t| t.loc);
        return Err(issue(
            ErrorKind::InvalidValue,
            loc,
            "timeout_s",
            format!(
                "the waits and holds alone take {:.3} s, longer than the {:.3} s timeout",
                total_ns as f64 / NS_PER_S,
                timeout_ns as f64 / NS_PER_S
            ),
            Some("raise `timeout_s` or shorten the steps".to_owned()),
        ));
    }
    Ok(Scenario {
        name,
        description,
        source: source.to_owned(),
        text: String::new(),
        carcass: raw.carcass.value,
        seed: raw.seed,
        timeout_ns,
        checks,
        steps,
        expected_failure,
    })
}

/// Step kinds, as written in scenario files.
pub const STEP_KINDS: [&str; 12] = [
    "enable",
    "insert",
    "rotate",
    "grasp",
    "release",
    "retract",
    "expect",
    "hold",
    "wait",
    "estop",
    "inject",
    "expect_fault",
];

/// A motion step's deadline: `within_s`, or `None` with `no_wait: true` — exactly one of them.
fn motion_deadline(
    within: &Option<Sp<f64>>,
    no_wait: &Option<Sp<bool>>,
    step_loc: Location,
    path: &str,
) -> V<Option<u64>> {
    let no_wait_set = no_wait.as_ref().is_some_and(|n| n.value);
    match (within, no_wait_set) {
        (Some(w), false) => Ok(Some(duration(w, &join(path, "within_s"))?)),
        (None, true) => Ok(None),
        (Some(w), true) => Err(issue(
            ErrorKind::InvalidValue,
            w.loc,
            &join(path, "within_s"),
            "`within_s` has no meaning with `no_wait: true`".to_owned(),
            Some("a `no_wait` motion is started and not waited for; drop `within_s`".to_owned()),
        )),
        (None, false) => Err(issue(
            ErrorKind::MissingKey,
            no_wait.as_ref().map_or(step_loc, |n| n.loc),
            path,
            "missing key `within_s`".to_owned(),
            Some(
                "give the motion a deadline, e.g. `within_s: 2`, or start it without waiting \
                 with `no_wait: true`"
                    .to_owned(),
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_signal_name_parses_back() {
        for s in Signal::ALL {
            assert_eq!(s.name().parse::<Signal>(), Ok(s));
        }
    }

    #[test]
    fn near_misses_get_a_suggestion_and_far_ones_do_not() {
        let e = "stroke".parse::<Signal>().unwrap_err();
        assert_eq!(e.suggestion, Some("stroke_mm"));
        let e = "right.theta2".parse::<Signal>().unwrap_err();
        assert_eq!(e.suggestion, Some("right.theta2_deg"));
        let e = "banana".parse::<Signal>().unwrap_err();
        assert_eq!(e.suggestion, None);
        let e = "middle.theta1_deg".parse::<Signal>().unwrap_err();
        assert!(e.middle_theta1);
        assert!(e.to_string().contains("no theta1"));
    }

    #[test]
    fn conditions_include_their_bounds() {
        assert!(
            Condition::Near {
                value: 60.0,
                tolerance: 1.0
            }
            .holds(61.0)
        );
        assert!(
            !Condition::Near {
                value: 60.0,
                tolerance: 1.0
            }
            .holds(61.1)
        );
        assert!(Condition::Below(-30.0).holds(-30.0));
        assert!(Condition::Above(7.0).holds(7.5));
        assert!(Condition::Between(Range { lo: 7.0, hi: 8.0 }).holds(8.0));
        assert!(!Condition::Between(Range { lo: 7.0, hi: 8.0 }).holds(8.01));
    }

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
        assert!(any.matches(Board::Gear, FaultCode::Stall));
        assert!(!any.matches(Board::Gear, FaultCode::Limit));
        let servo = FaultMatch {
            board: Some(Board::Servo),
            code: FaultCode::Stall,
        };
        assert!(!servo.matches(Board::Gear, FaultCode::Stall));
    }
}
