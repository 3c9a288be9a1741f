//! The vocabulary scenarios are written in: fingers, joints and the signals a step or check
//! can watch (with the did-you-mean that suggests a name for a typo), ranges, conditions on a
//! signal, and the machine's physical [`limits`].
//!
//! What is defined elsewhere is used from there, not retyped: fingers and boards are the
//! twin's ([`Finger`], [`BoardId`]), fault codes the DBC's ([`FaultCode`]), the faults a
//! step can inject the twin's ([`twin::Injection`]).

use std::fmt;
use std::str::FromStr;

pub use can_protocol::vocab::FaultCode;
pub use twin::Finger;
pub use twin::boards::BoardId;
pub use twin::model::CarcassPreset;

/// Physical envelope of the machine; `super::bounds` cuts the DBC's command ranges to it.
pub mod limits {
    /// Tendon stroke from rest to full bend by eq. 3 of the paper, mm.
    pub const FULL_BEND_STROKE_MM: f64 = 9.4;
    /// Largest tendon stroke a command may ask for, mm (full bend plus margin for
    /// over-stroke tests; beyond this the roller cannot reel).
    pub const MAX_STROKE_MM: f64 = 15.0;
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
    /// Largest overlap with soft tissue a scenario may allow, mm (the cavity is 73 mm wide).
    pub const MAX_TISSUE_OVERLAP_MM: f64 = 50.0;
    /// Largest clearance a scenario may demand, mm.
    pub const MAX_CLEARANCE_MM: f64 = 100.0;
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
    /// Index in a finger's `[θ1, θ2, θ3]` arrays.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its D-H number, 1 to 3 (how the twin's sensor offset names it).
    pub const fn number(self) -> u8 {
        self as u8 + 1
    }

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
    /// Total grip force on the viscera, N (twin ground truth only).
    GripN,
    /// One finger's normal force on the viscera, N (twin ground truth only).
    ContactN {
        /// The finger.
        finger: Finger,
    },
    /// Contact torque on a finger's θ2 or θ3 (never θ1), N·mm (twin ground truth only).
    TorqueNmm {
        /// The finger.
        finger: Finger,
        /// The knuckle: [`Joint::Theta2`] or [`Joint::Theta3`].
        joint: Joint,
    },
    /// Depth of the viscera's top below the vent plane, mm; 180 at rest, negative once
    /// pulled out past the vent (twin ground truth only).
    VisceraDepthMm,
    /// Axial distance the hand moved against the held viscera, mm (twin ground truth only).
    VisceraSlipMm,
    /// 1 while the viscera are held (two fingers or more press on them), else 0 (twin ground
    /// truth only).
    VisceraHeld,
}

impl Signal {
    /// Every signal, in a stable order.
    pub const ALL: [Signal; 33] = [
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
        Signal::GripN,
        Signal::ContactN {
            finger: Finger::Middle,
        },
        Signal::ContactN {
            finger: Finger::Left,
        },
        Signal::ContactN {
            finger: Finger::Right,
        },
        Signal::TorqueNmm {
            finger: Finger::Middle,
            joint: Joint::Theta2,
        },
        Signal::TorqueNmm {
            finger: Finger::Middle,
            joint: Joint::Theta3,
        },
        Signal::TorqueNmm {
            finger: Finger::Left,
            joint: Joint::Theta2,
        },
        Signal::TorqueNmm {
            finger: Finger::Left,
            joint: Joint::Theta3,
        },
        Signal::TorqueNmm {
            finger: Finger::Right,
            joint: Joint::Theta2,
        },
        Signal::TorqueNmm {
            finger: Finger::Right,
            joint: Joint::Theta3,
        },
        Signal::VisceraDepthMm,
        Signal::VisceraSlipMm,
        Signal::VisceraHeld,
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
            Signal::GripN => "viscera.grip_n",
            Signal::ContactN { finger } => match finger {
                Finger::Middle => "middle.contact_n",
                Finger::Left => "left.contact_n",
                Finger::Right => "right.contact_n",
            },
            // θ1 carries no contact torque: `ALL` lists no such signal, so it never parses.
            Signal::TorqueNmm { finger, joint } => match (finger, joint) {
                (Finger::Middle, Joint::Theta1) => "middle.torque1_n_mm",
                (Finger::Middle, Joint::Theta2) => "middle.torque2_n_mm",
                (Finger::Middle, Joint::Theta3) => "middle.torque3_n_mm",
                (Finger::Left, Joint::Theta1) => "left.torque1_n_mm",
                (Finger::Left, Joint::Theta2) => "left.torque2_n_mm",
                (Finger::Left, Joint::Theta3) => "left.torque3_n_mm",
                (Finger::Right, Joint::Theta1) => "right.torque1_n_mm",
                (Finger::Right, Joint::Theta2) => "right.torque2_n_mm",
                (Finger::Right, Joint::Theta3) => "right.torque3_n_mm",
            },
            Signal::VisceraDepthMm => "viscera.depth_mm",
            Signal::VisceraSlipMm => "viscera.slip_mm",
            Signal::VisceraHeld => "viscera.held",
        }
    }

    /// Whether only the twin can provide this signal (no sensor on the real machine).
    pub const fn twin_only(self) -> bool {
        matches!(
            self,
            Signal::TensionN
                | Signal::FingerClearanceMm
                | Signal::CarcassClearanceMm
                | Signal::TorqueNmm { .. }
                | Signal::VisceraDepthMm
                | Signal::VisceraSlipMm
        )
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
        .map(|c| (strsim::levenshtein(word, c), c))
        .filter(|(d, _)| *d <= budget)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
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
}
