//! Every number a scenario can hold, with the interval it must lie in and why: one
//! [`Bound`] per key, used by the validator (which states the reason in its hint) and by the
//! JSON Schema (`minimum`, `exclusiveMaximum`, …), so the two cannot drift.
//!
//! Where a number reaches the bus, its bound is the command range of the DBC (the generated
//! `ServoCommand::TARGET_STROKE_MM_MIN` and so on) cut to what the machine can do: the runner
//! never has to clamp or round a target or a speed to zero. Where a number sets a check, its
//! bound keeps the check able to fail: a tolerance, a clearance or a count past its bound
//! would switch the check off.

use can_protocol::catalog;
use can_protocol::messages::{
    GearCommand, GearStatus, JointAnglesLeft, ServoCommand, ServoStatus, StageCommand, StageStatus,
};

use super::vocab::{Signal, limits};

/// An interval a number must lie in, its unit and the reason for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// Lower end.
    pub lo: f64,
    /// Whether `lo` itself is outside.
    pub lo_open: bool,
    /// Upper end.
    pub hi: f64,
    /// Whether `hi` itself is outside.
    pub hi_open: bool,
    /// Unit, for messages (`mm`, `deg/s`, empty for counts).
    pub unit: &'static str,
    /// Why the number must lie inside, for the hint.
    pub reason: String,
}

impl Bound {
    const fn closed(lo: f64, hi: f64, unit: &'static str, reason: String) -> Self {
        Self {
            lo,
            lo_open: false,
            hi,
            hi_open: false,
            unit,
            reason,
        }
    }

    /// The same bound with an open lower end.
    const fn above(mut self) -> Self {
        self.lo_open = true;
        self
    }

    /// The same bound with an open upper end.
    const fn below(mut self) -> Self {
        self.hi_open = true;
        self
    }

    /// Whether `x` lies inside (never for NaN).
    pub fn contains(&self, x: f64) -> bool {
        let lo_ok = if self.lo_open {
            x > self.lo
        } else {
            x >= self.lo
        };
        let hi_ok = if self.hi_open {
            x < self.hi
        } else {
            x <= self.hi
        };
        lo_ok && hi_ok
    }

    /// The interval in words: `(0, 360] deg/s`.
    pub fn interval(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!(
            "{}{}, {}{}{unit}",
            if self.lo_open { '(' } else { '[' },
            self.lo,
            self.hi,
            if self.hi_open { ')' } else { ']' },
        )
    }

    /// The hint for a value outside: the interval and the reason.
    pub fn hint(&self) -> String {
        format!("allowed: {}; {}", self.interval(), self.reason)
    }

    /// The JSON Schema keywords of this bound (draft-07).
    pub fn schema(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut m = serde_json::Map::new();
        let lo = if self.lo_open {
            "exclusiveMinimum"
        } else {
            "minimum"
        };
        let hi = if self.hi_open {
            "exclusiveMaximum"
        } else {
            "maximum"
        };
        m.insert(lo.to_owned(), number(self.lo));
        m.insert(hi.to_owned(), number(self.hi));
        m
    }
}

/// `x` as a JSON number, an integer when it is one (so the schema reads `90`, not `90.0`).
pub(crate) fn number(x: f64) -> serde_json::Value {
    if x.fract() == 0.0 && x.abs() < 9.0e15 {
        serde_json::Value::from(x as i64)
    } else {
        serde_json::Value::from(x)
    }
}

/// A DBC range end (`f32` in the generated code) as the decimal it was written as: `5.1`,
/// not `5.099999904632568`.
fn dbc(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// One step of a command signal (its DBC factor): a speed below it is sent as 0.
fn step_of(message: &str, signal: &str) -> f64 {
    catalog::MESSAGES
        .iter()
        .filter(|m| m.name == message)
        .flat_map(|m| m.signals)
        .find(|s| s.name == signal)
        .map_or(0.0, |s| s.factor)
}

/// A target the runner sends: the DBC's command range cut to the machine's reach.
fn command(dbc_lo: f32, dbc_hi: f32, reach_hi: f64, unit: &'static str, what: &str) -> Bound {
    let (lo, hi) = (dbc(dbc_lo), dbc(dbc_hi));
    let reason = format!(
        "{what} is sent as is, never clamped: the DBC's command range is [{lo}, {hi}] {unit}{}; \
         a negative scenario narrows the check limits below it instead (README, \
         \"Negative scenarios\")",
        if reach_hi < hi {
            format!(" and the machine reaches {reach_hi} {unit}")
        } else {
            String::new()
        }
    );
    Bound::closed(lo, hi.min(reach_hi), unit, reason)
}

/// A speed the runner sends: at least one step of its signal, at most the DBC's range and
/// the drive's top speed.
fn speed(message: &str, signal: &str, dbc_hi: f32, drive_hi: f64, unit: &'static str) -> Bound {
    let step = step_of(message, signal);
    let hi = dbc(dbc_hi);
    let reason = format!(
        "{message}.{signal} carries up to {hi} {unit} in steps of {step} (a slower speed would \
         be sent as 0 and the drive would not move); the drive's top speed is {drive_hi} {unit}"
    );
    Bound::closed(step, hi.min(drive_hi), unit, reason)
}

/// `rotate.theta1_deg`.
pub fn rotate_theta1() -> Bound {
    command(
        GearCommand::TARGET_ANGLE_DEG_MIN,
        GearCommand::TARGET_ANGLE_DEG_MAX,
        limits::MAX_THETA1_DEG,
        "deg",
        "theta1 (GearCommand.TargetAngle_deg)",
    )
}

/// `rotate.speed_deg_s`.
pub fn rotate_speed() -> Bound {
    speed(
        "GearCommand",
        "SpeedLimit_deg_s",
        GearCommand::SPEED_LIMIT_DEG_S_MAX,
        limits::MAX_GEAR_SPEED_DEG_S,
        "deg/s",
    )
}

/// `grasp.stroke_mm`.
pub fn grasp_stroke() -> Bound {
    command(
        ServoCommand::TARGET_STROKE_MM_MIN,
        ServoCommand::TARGET_STROKE_MM_MAX,
        limits::MAX_STROKE_MM,
        "mm",
        "the stroke (ServoCommand.TargetStroke_mm, 0 = rest, about 9.4 = full bend)",
    )
}

/// `grasp.speed_mm_s`, `release.speed_mm_s`.
pub fn servo_speed() -> Bound {
    speed(
        "ServoCommand",
        "SpeedLimit_mm_s",
        ServoCommand::SPEED_LIMIT_MM_S_MAX,
        limits::MAX_SERVO_SPEED_MM_S,
        "mm/s",
    )
}

/// `insert.depth_mm`: past the vent (0 is where `retract` goes).
pub fn insert_depth() -> Bound {
    retract_depth().above()
}

/// `retract.depth_mm`.
pub fn retract_depth() -> Bound {
    command(
        StageCommand::TARGET_DEPTH_MM_MIN,
        StageCommand::TARGET_DEPTH_MM_MAX,
        limits::MAX_DEPTH_MM,
        "mm",
        "the depth (StageCommand.TargetDepth_mm; the viscera top is at 180 mm)",
    )
}

/// `insert.speed_mm_s`, `retract.speed_mm_s`.
pub fn stage_speed() -> Bound {
    speed(
        "StageCommand",
        "SpeedLimit_mm_s",
        StageCommand::SPEED_LIMIT_MM_S_MAX,
        limits::MAX_STAGE_SPEED_MM_S,
        "mm/s",
    )
}

/// The whole-run `timeout_s`.
pub fn timeout() -> Bound {
    Bound::closed(
        0.001,
        86_400.0,
        "s",
        "a soak of a thousand working cycles runs an hour or more; a day is the longest a \
         bench leaves one scenario running"
            .to_owned(),
    )
}

/// Every step duration (`within_s`, `for_s`).
pub fn duration() -> Bound {
    Bound::closed(
        0.001,
        3600.0,
        "s",
        "the runner works in 1 ms ticks, so a shorter time cannot be told from one tick; a \
         cell cycle takes seconds, an hour is a typo"
            .to_owned(),
    )
}

/// A joint-limit range end (`checks.joint_limits.*.theta*_deg`).
pub fn joint_limit() -> Bound {
    let (lo, hi) = (
        dbc(JointAnglesLeft::THETA1_DEG_MIN),
        dbc(JointAnglesLeft::THETA1_DEG_MAX),
    );
    Bound::closed(
        lo,
        hi,
        "deg",
        format!(
            "the JointAngles frames carry D-H angles in [{lo}, {hi}]°: a limit outside could \
             never be reached"
        ),
    )
}

/// `checks.joint_limits.tolerance_deg`.
pub fn joint_tolerance() -> Bound {
    Bound::closed(
        0.0,
        5.0,
        "deg",
        "slack for sensor noise and overshoot (default 0.5°); more than 5° would let theta2 \
         leave Table 1's 14° range by a third unseen"
            .to_owned(),
    )
}

/// `checks.stroke.min_mm`, `max_mm`.
pub fn stroke_limit() -> Bound {
    let lo = dbc(ServoStatus::STROKE_MM_MIN);
    Bound::closed(
        lo,
        limits::MAX_STROKE_MM,
        "mm",
        format!(
            "ServoStatus reports the stroke from {lo} mm and the roller cannot reel past {} mm: \
             a bound outside could never be reached",
            limits::MAX_STROKE_MM
        ),
    )
}

/// `checks.stroke.max_rate_mm_s`.
pub fn stroke_rate() -> Bound {
    let hi = dbc(ServoStatus::SPEED_MM_S_MAX);
    Bound::closed(
        0.0,
        hi,
        "mm/s",
        format!(
            "ServoStatus reports the tendon speed up to ±{hi} mm/s: a limit at or above it \
             could never be exceeded"
        ),
    )
    .above()
    .below()
}

/// `checks.interference.min_finger_clearance_mm`.
pub fn finger_clearance() -> Bound {
    Bound::closed(
        0.0,
        limits::MAX_CLEARANCE_MM,
        "mm",
        format!(
            "below 0 knuckles of different fingers could overlap unseen; more than {} mm is \
             wider than the hand",
            limits::MAX_CLEARANCE_MM
        ),
    )
}

/// `checks.interference.min_carcass_clearance_mm`.
pub fn carcass_clearance() -> Bound {
    Bound::closed(
        -limits::MAX_TISSUE_OVERLAP_MM,
        limits::MAX_CLEARANCE_MM,
        "mm",
        format!(
            "negative allows that much overlap with soft tissue (the vent cut stretching around \
             grasped viscera), at most {} mm of the 73 mm cavity; more than {} mm is wider than \
             the cavity",
            limits::MAX_TISSUE_OVERLAP_MM,
            limits::MAX_CLEARANCE_MM
        ),
    )
}

/// `checks.cycle_time.tolerance_pct`.
pub fn cycle_tolerance() -> Bound {
    Bound::closed(
        0.0,
        100.0,
        "%",
        "at 100 % a message that skips one cycle (its period doubled) would pass: the check \
         would no longer see a lost frame"
            .to_owned(),
    )
    .above()
    .below()
}

/// Frames the cell's cyclic traffic puts on the bus per second (1090).
pub fn cyclic_frames_per_s() -> f64 {
    catalog::MESSAGES
        .iter()
        .filter(|m| m.cycle_time_ms > 0)
        .map(|m| 1000.0 / f64::from(m.cycle_time_ms))
        .sum::<f64>()
        .round()
}

/// `checks.bus_health.max_error_frames`, `max_unknown_ids`, `max_counter_gaps`,
/// `max_crc_failures`.
pub fn bus_count() -> Bound {
    let n = cyclic_frames_per_s();
    Bound::closed(
        0.0,
        n,
        "",
        format!(
            "at most one second of the cell's cyclic traffic ({n} frames/s): a larger allowance \
             would pass a bus that is down or garbled for seconds"
        ),
    )
}

/// `checks.bus_health.max_load_pct`.
pub fn bus_load() -> Bound {
    Bound::closed(
        0.0,
        80.0,
        "%",
        format!(
            "above about 80 % CAN arbitration delays low-priority frames past their cycle \
             times, so a higher limit would pass a bus that already misses deadlines (the \
             cell's own traffic is {:.1} %)",
            catalog::cyclic_bus_load() * 100.0
        ),
    )
    .above()
}

/// `inject.extra_mm` (`tendon_slack`).
pub fn slack() -> Bound {
    Bound::closed(
        0.0,
        50.0,
        "mm",
        "extra tendon length; more than 50 mm, five times the full-bend stroke, would leave the \
         tendon off its roller"
            .to_owned(),
    )
    .above()
}

/// `inject.std_deg` (`sensor_noise`).
pub fn noise() -> Bound {
    Bound::closed(
        0.0,
        90.0,
        "deg",
        "a standard deviation of more than 90° is noise over the sensor's whole ±180° range"
            .to_owned(),
    )
    .above()
}

/// `inject.offset_deg` (`sensor_offset`); 0 is refused apart (it injects nothing).
pub fn offset() -> Bound {
    let mut b = joint_limit();
    b.reason = "an offset moves a reading within the JointAngles frames' ±180°".to_owned();
    b
}

/// The range a signal can read, from the status frame that carries it (or, for what only the
/// twin computes, from its model): thresholds on it must lie inside.
pub fn signal_range(signal: Signal) -> Bound {
    use {GearStatus as G, JointAnglesLeft as J, ServoStatus as S, StageStatus as T};
    let (lo, hi, unit, frame) = match signal {
        Signal::Theta { .. } => (J::THETA1_DEG_MIN, J::THETA1_DEG_MAX, "deg", "JointAngles*"),
        Signal::GearAngleDeg => (G::ANGLE_DEG_MIN, G::ANGLE_DEG_MAX, "deg", "GearStatus"),
        Signal::GearSpeedDegS => (
            G::SPEED_DEG_S_MIN,
            G::SPEED_DEG_S_MAX,
            "deg/s",
            "GearStatus",
        ),
        Signal::GearCurrentA => (G::CURRENT_A_MIN, G::CURRENT_A_MAX, "A", "GearStatus"),
        Signal::StrokeMm => (S::STROKE_MM_MIN, S::STROKE_MM_MAX, "mm", "ServoStatus"),
        Signal::ServoSpeedMmS => (S::SPEED_MM_S_MIN, S::SPEED_MM_S_MAX, "mm/s", "ServoStatus"),
        Signal::ServoCurrentA => (S::CURRENT_A_MIN, S::CURRENT_A_MAX, "A", "ServoStatus"),
        Signal::StageDepthMm => (T::DEPTH_MM_MIN, T::DEPTH_MM_MAX, "mm", "StageStatus"),
        Signal::StageSpeedMmS => (T::SPEED_MM_S_MIN, T::SPEED_MM_S_MAX, "mm/s", "StageStatus"),
        Signal::StageCurrentA => (T::CURRENT_A_MIN, T::CURRENT_A_MAX, "A", "StageStatus"),
        Signal::TensionN
        | Signal::FingerClearanceMm
        | Signal::CarcassClearanceMm
        | Signal::GripN
        | Signal::ContactN { .. }
        | Signal::TorqueNmm { .. }
        | Signal::VisceraDepthMm
        | Signal::VisceraSlipMm
        | Signal::VisceraHeld => return twin_range(signal),
    };
    let (lo, hi) = (dbc(lo), dbc(hi));
    Bound::closed(
        lo,
        hi,
        unit,
        format!("{frame} carries it in [{lo}, {hi}] {unit}"),
    )
}

/// The ranges of what only the twin computes.
fn twin_range(signal: Signal) -> Bound {
    match signal {
        Signal::TensionN => Bound::closed(
            0.0,
            500.0,
            "N",
            "the servo stalls at 1500 N·mm on its 8 mm roller, about 190 N; 500 N leaves room \
             for dynamic peaks"
                .to_owned(),
        ),
        Signal::FingerClearanceMm => Bound::closed(
            -10.0,
            limits::MAX_CLEARANCE_MM,
            "mm",
            "knuckles are capsules of 4–5 mm radius: two overlap by at most 10 mm".to_owned(),
        ),
        Signal::GripN | Signal::ContactN { .. } => grip_force(),
        Signal::TorqueNmm { .. } => Bound::closed(
            -2000.0,
            2000.0,
            "N·mm",
            "the servo stalls at 1500 N·mm: the tendon cannot press a knuckle harder, and \
             ±2000 N·mm leaves room for dynamic peaks"
                .to_owned(),
        ),
        Signal::VisceraDepthMm => Bound::closed(
            -300.0,
            300.0,
            "mm",
            "the hand carries the viscera at most its 250 mm stage travel from where it \
             meets them (180 mm at rest); ±300 mm leaves room for a pack that falls"
                .to_owned(),
        ),
        Signal::VisceraSlipMm => Bound::closed(
            0.0,
            limits::MAX_DEPTH_MM,
            "mm",
            "the hand moves at most its 250 mm stage travel against the viscera".to_owned(),
        ),
        Signal::VisceraHeld => Bound::closed(
            0.0,
            1.0,
            "",
            "1 while the viscera are held, else 0".to_owned(),
        ),
        _ => carcass_clearance(),
    }
}

/// A force the fingers press on the viscera with, N: the grip signals' range, and the
/// `grip` check's limits.
fn grip_force() -> Bound {
    Bound::closed(
        0.0,
        200.0,
        "N",
        "the tendon pulls at most ~190 N at the servo's stall (1500 N·mm on its 8 mm roller), \
         and the fingers press no harder than it pulls"
            .to_owned(),
    )
}

/// Most steps a scenario may expand to, `repeat`s unrolled: a soak of a thousand ten-step
/// working cycles is 10 000; each step holds its own checks (about half a kilobyte).
pub const MAX_STEPS: usize = 100_000;

/// `repeat.times`.
pub fn repeat_times() -> Bound {
    Bound::closed(
        1.0,
        MAX_STEPS as f64,
        "",
        format!(
            "a loop runs at least once, and a scenario expands to at most {MAX_STEPS} steps \
             (a thousand ten-step working cycles are 10 000)"
        ),
    )
}

/// `release.to_stroke_mm`: where a partial release stops, a stroke the servo can be sent.
pub fn release_stroke() -> Bound {
    grasp_stroke()
}

/// `carcass.viscera_scale`: the viscera's size against the preset's.
pub fn viscera_scale() -> Bound {
    Bound::closed(
        0.5,
        1.0,
        "",
        "viscera from half the preset's size up to its own: each preset's viscera already \
         fill its cavity's width (73 mm for the duck), so larger ones would not fit, and \
         smaller would fall between the splayed fingers"
            .to_owned(),
    )
}

/// `checks.grip.min_hold_n`: > 0 (0 would switch the drop test off), at most the grip range.
pub fn grip_min_hold() -> Bound {
    let mut b = grip_force();
    b.reason = format!("a held pack is pressed with > 0 N; {}", b.reason);
    b.above()
}

/// `checks.grip.max_squeeze_n`: > 0, at most the grip range.
pub fn grip_max_squeeze() -> Bound {
    let mut b = grip_force();
    b.reason = format!("a squeeze limit is > 0 N; {}", b.reason);
    b.above()
}

/// `checks.grip.max_slip_mm`: ≥ 0, at most the stage travel.
pub fn grip_max_slip() -> Bound {
    Bound::closed(
        0.0,
        limits::MAX_DEPTH_MM,
        "mm",
        "the hand moves at most its 250 mm stage travel against the viscera".to_owned(),
    )
}

/// `conformance.signals.*.rms|p95|max`: > 0 (0 would fail on the DBC's rounding alone), at
/// most the widest compared signal's span.
pub fn conform_band() -> Bound {
    Bound::closed(
        0.0,
        2000.0,
        "",
        "a residual is > 0 (the DBC rounds every value) and within the widest compared \
         signal's span (StageStatus.Speed_mm_s, ±1000 mm/s), in the signal's unit"
            .to_owned(),
    )
    .above()
}

/// `conformance.max_lag_ms`, `conformance.max_event_offset_ms`: ≥ 0 and at most 1 s.
pub fn conform_time() -> Bound {
    Bound::closed(
        0.0,
        1000.0,
        "ms",
        "a lag or an offset over a second is no agreement; the lag is searched within ±200 ms"
            .to_owned(),
    )
}

/// The largest `tolerance` of a `value` on `signal`: the signal's whole span.
pub fn tolerance(signal: Signal) -> Bound {
    let r = signal_range(signal);
    Bound::closed(
        0.0,
        r.hi - r.lo,
        r.unit,
        format!(
            "a tolerance is > 0 and at most the span of {}",
            signal.name()
        ),
    )
    .above()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_bounds_are_the_dbc_ranges_cut_to_the_machine() {
        let t = rotate_theta1();
        assert_eq!((t.lo, t.hi), (-90.0, 90.0));
        assert!(t.contains(90.0) && !t.contains(90.5) && !t.contains(f64::NAN));
        assert_eq!((grasp_stroke().lo, grasp_stroke().hi), (0.0, 15.0));
        assert_eq!((rotate_speed().lo, rotate_speed().hi), (0.1, 360.0));
        assert_eq!((servo_speed().lo, servo_speed().hi), (0.01, 100.0));
        assert_eq!((stage_speed().lo, stage_speed().hi), (0.1, 500.0));
        assert!(!insert_depth().contains(0.0) && retract_depth().contains(0.0));
        assert_eq!(cyclic_frames_per_s(), 1090.0);
        assert_eq!(signal_range(Signal::ServoCurrentA).hi, 5.1);
        assert_eq!(rotate_speed().interval(), "[0.1, 360] deg/s");
        assert_eq!(stroke_rate().interval(), "(0, 300) mm/s");
    }
}
