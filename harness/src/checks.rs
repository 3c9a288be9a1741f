//! The whole-run checks, as observers of the bus: they watch every frame and every
//! sample from outside the runner's loop and keep the first violation of each.

use std::collections::BTreeMap;

use can_protocol::catalog;
use can_protocol::codec::{DecodeError, Decoded};
use can_protocol::e2e::{Freshness, Sequence};
use embedded_can::Frame;
use hil_time::{DurationNs, TimeNs};
use transport::{Direction, TimedFrame};

use crate::observe::{FaultEvent, Observed};
use crate::scenario::model::{BoardId, FaultCode};
use crate::scenario::model::{Checks, Finger, Joint, Signal};
use crate::scenario::raw::CheckName;

/// What a violation is about: a scenario signal, or something the bus showed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// A scenario signal (joint angle, stroke, stroke rate, clearance).
    Signal(Signal),
    /// The time between two frames of a cyclic message (its DBC name).
    Period(&'static str),
    /// The time since a cyclic message was last seen, at the end of the run.
    Silence(&'static str),
    /// A bus-health counter (`unknown_ids`, …) that passed its limit at a frame.
    BusCounter {
        /// The counter's name, as in the scenario's `bus_health` keys.
        counter: &'static str,
        /// The frame that passed it.
        frame_id: u32,
    },
    /// The bus load over the run.
    BusLoad,
    /// Error frames over the run.
    ErrorFrames,
    /// A board fault nobody expected.
    Fault {
        /// The board.
        board: BoardId,
        /// The fault.
        code: FaultCode,
    },
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Signal(s) => f.write_str(s.name()),
            Self::Period(m) => write!(f, "{m} period"),
            Self::Silence(m) => write!(f, "{m} silence"),
            Self::BusCounter { counter, frame_id } => {
                write!(f, "{counter} (frame {frame_id:#05x})")
            }
            Self::BusLoad => f.write_str("bus load"),
            Self::ErrorFrames => f.write_str("error frames"),
            Self::Fault { board, code } => {
                write!(f, "{}", format!("{board:?} fault {code:?}").to_lowercase())
            }
        }
    }
}

/// One violation: when, which signal, what value, against what limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Time of the run.
    pub t_ns: u64,
    /// The signal or message concerned.
    pub signal: Quantity,
    /// Its value.
    pub value: f64,
    /// The limit it broke, in words.
    pub limit: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "at {} {} = {:.3} (limit {})",
            TimeNs(self.t_ns),
            self.signal,
            self.value,
            self.limit
        )
    }
}

/// The verdict of one check over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckOutcome {
    /// Which check.
    pub check: CheckName,
    /// Checked on the twin's ground truth rather than on the bus.
    pub truth: bool,
    /// Whether it ran (disabled checks are reported as skipped).
    pub enabled: bool,
    /// Why an enabled check could not judge anything (its data are the twin's ground truth
    /// and the target has none): reported as not evaluated, never as passed.
    pub not_evaluated: Option<&'static str>,
    /// How many samples or frames broke it.
    pub violations: u64,
    /// The first of them.
    pub first: Option<Violation>,
}

impl CheckOutcome {
    fn new(check: CheckName, truth: bool) -> Self {
        Self {
            check,
            truth,
            enabled: false,
            not_evaluated: None,
            violations: 0,
            first: None,
        }
    }

    /// Whether the check failed.
    pub fn failed(&self) -> bool {
        self.violations > 0
    }

    fn violate(&mut self, v: impl FnOnce() -> Violation) {
        if self.violations == 0 {
            self.first = Some(v());
        }
        self.violations += 1;
    }
}

/// Counters of what the bus carried.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BusCounters {
    /// Frames sent by the harness.
    pub tx_frames: u64,
    /// Frames received.
    pub rx_frames: u64,
    /// Frames with an ID the DBC does not define.
    pub unknown_ids: u64,
    /// Frames whose CRC failed.
    pub crc_failures: u64,
    /// Frames of the wrong length, remote or extended frames.
    pub malformed: u64,
    /// Frames missing according to the rolling counters.
    pub counter_gaps: u64,
    /// Repeated counters (stale frames).
    pub repeated: u64,
    /// Error frames the transport saw.
    pub error_frames: u64,
    /// Worst-case bits on the wire.
    pub bits: u64,
}

/// All whole-run checks of one scenario.
#[derive(Debug)]
pub struct Monitor {
    joint_limits: CheckOutcome,
    joint_limits_truth: CheckOutcome,
    stroke: CheckOutcome,
    interference: CheckOutcome,
    interference_truth: CheckOutcome,
    cycle_time: CheckOutcome,
    bus_health: CheckOutcome,
    faults: CheckOutcome,
    grip: CheckOutcome,
    grip_hold: Hold,
    grip_truth: CheckOutcome,
    grip_truth_hold: Hold,
    grip_wanted: bool,
    last_seen: BTreeMap<u16, TimeNs>,
    freshness: BTreeMap<u16, Freshness>,
    /// What the bus carried.
    pub counters: BusCounters,
    start_cycle_checks: TimeNs,
}

impl Monitor {
    /// Checks start watching cycle times once the boards have booted (`warmup` after start).
    pub fn new(warmup: DurationNs) -> Self {
        Self {
            joint_limits: CheckOutcome::new(CheckName::JointLimits, false),
            joint_limits_truth: CheckOutcome::new(CheckName::JointLimits, true),
            stroke: CheckOutcome::new(CheckName::Stroke, false),
            interference: CheckOutcome::new(CheckName::Interference, false),
            interference_truth: CheckOutcome::new(CheckName::Interference, true),
            cycle_time: CheckOutcome::new(CheckName::CycleTime, false),
            bus_health: CheckOutcome::new(CheckName::BusHealth, false),
            faults: CheckOutcome::new(CheckName::Faults, false),
            grip: CheckOutcome::new(CheckName::Grip, false),
            grip_hold: Hold::Free,
            grip_truth: CheckOutcome::new(CheckName::Grip, true),
            grip_truth_hold: Hold::Free,
            grip_wanted: false,
            last_seen: BTreeMap::new(),
            freshness: BTreeMap::new(),
            counters: BusCounters::default(),
            start_cycle_checks: TimeNs(warmup.0),
        }
    }

    /// One frame as seen on the bus, with its decoding.
    pub fn on_frame(
        &mut self,
        tf: &TimedFrame,
        decoded: &Result<Decoded, DecodeError>,
        checks: &Checks,
    ) {
        match tf.dir {
            Direction::Tx => self.counters.tx_frames += 1,
            Direction::Rx => self.counters.rx_frames += 1,
        }
        self.counters.bits += worst_case_bits(tf.frame.data().len() as u64);
        if let (Ok(d), Direction::Rx) = (decoded, tf.dir) {
            self.check_cycle(tf.at, d.message.id(), checks);
        }
        let c = &mut self.counters;
        match decoded {
            Ok(d) => {
                let id = d.message.id();
                if tf.dir == Direction::Rx {
                    match self.freshness.entry(id).or_default().observe(d.counter) {
                        Sequence::Fresh { lost } => c.counter_gaps += u64::from(lost),
                        Sequence::Broken { delta } => c.counter_gaps += u64::from(delta - 1),
                        Sequence::Repeated => c.repeated += 1,
                        Sequence::First => {}
                    }
                }
            }
            Err(DecodeError::UnknownId(_)) => c.unknown_ids += 1,
            Err(DecodeError::Crc { .. }) => c.crc_failures += 1,
            Err(_) => c.malformed += 1,
        }
        self.check_counters(tf.at, tf.frame.raw_id(), checks);
    }

    /// A frame that is not classic CAN (CAN FD or XL, read from a bench log) with `len`
    /// data bytes: foreign to this protocol, a malformed frame to bus health, and bus
    /// load as a classic frame of that length would be.
    pub fn on_foreign(&mut self, at: TimeNs, raw_id: u32, len: usize, checks: &Checks) {
        self.counters.rx_frames += 1;
        self.counters.bits += worst_case_bits(len as u64);
        self.counters.malformed += 1;
        self.check_counters(at, raw_id, checks);
    }

    /// Whether a bus-health counter passed its limit at the frame `frame_id` at `at`.
    fn check_counters(&mut self, at: TimeNs, frame_id: u32, checks: &Checks) {
        let bus = &checks.bus_health;
        if bus.enabled {
            self.bus_health.enabled = true;
            let c = self.counters;
            let at = at.0;
            let over = [
                ("unknown_ids", c.unknown_ids, bus.max_unknown_ids),
                ("crc_failures", c.crc_failures, bus.max_crc_failures),
                (
                    "counter_gaps",
                    c.counter_gaps + c.repeated,
                    bus.max_counter_gaps,
                ),
                (
                    "error_frames",
                    c.error_frames + c.malformed,
                    bus.max_error_frames,
                ),
            ];
            for (name, count, max) in over {
                if count > u64::from(max) {
                    self.bus_health.violate(|| Violation {
                        t_ns: at,
                        signal: Quantity::BusCounter {
                            counter: name,
                            frame_id,
                        },
                        value: count as f64,
                        limit: format!("≤ {max}"),
                    });
                    break;
                }
            }
        }
    }

    fn check_cycle(&mut self, at: TimeNs, id: u16, checks: &Checks) {
        let previous = self.last_seen.insert(id, at);
        let cfg = &checks.cycle_time;
        let Some(spec) = catalog::message(id).filter(|s| s.is_cyclic()) else {
            return;
        };
        if !cfg.enabled {
            return;
        }
        self.cycle_time.enabled = true;
        if let Some(prev) = previous.filter(|p| *p >= self.start_cycle_checks) {
            let period_ms = at.since(prev).0 as f64 / 1e6;
            let max_ms = f64::from(spec.cycle_time_ms) * (1.0 + cfg.tolerance_pct / 100.0);
            if period_ms > max_ms {
                self.cycle_time.violate(|| Violation {
                    t_ns: at.0,
                    signal: Quantity::Period(spec.name),
                    value: period_ms,
                    limit: format!(
                        "≤ {max_ms:.1} ms (GenMsgCycleTime {} ms + {}%)",
                        spec.cycle_time_ms, cfg.tolerance_pct
                    ),
                });
            }
        }
    }

    /// One sample of the measured state (and of the twin's ground truth, when there is one).
    pub fn on_sample(
        &mut self,
        t: TimeNs,
        measured: &Observed,
        truth: Option<&Observed>,
        checks: &Checks,
    ) {
        if checks.joint_limits.enabled {
            self.joint_limits.enabled = true;
            if measured.theta_seen.iter().all(|s| *s) {
                joint_limits(&mut self.joint_limits, t, measured, checks);
            }
            if let Some(truth) = truth {
                self.joint_limits_truth.enabled = true;
                joint_limits(&mut self.joint_limits_truth, t, truth, checks);
            }
        }
        let s = &checks.stroke;
        if s.enabled && measured.servo.seen {
            self.stroke.enabled = true;
            let stroke = measured.servo.position;
            if !s.range_mm.contains(stroke) {
                self.stroke.violate(|| Violation {
                    t_ns: t.0,
                    signal: Quantity::Signal(Signal::StrokeMm),
                    value: stroke,
                    limit: format!("[{}, {}] mm", s.range_mm.lo, s.range_mm.hi),
                });
            } else if measured.servo.speed.abs() > s.max_rate_mm_s {
                let v = measured.servo.speed;
                self.stroke.violate(|| Violation {
                    t_ns: t.0,
                    signal: Quantity::Signal(Signal::ServoSpeedMmS),
                    value: v,
                    limit: format!("|rate| ≤ {} mm/s", s.max_rate_mm_s),
                });
            }
        }
        if checks.interference.enabled {
            self.interference.enabled = true;
            if measured.theta_seen.iter().all(|s| *s) && measured.stage.seen {
                interference(&mut self.interference, t, measured, checks);
            }
            if let Some(truth) = truth {
                self.interference_truth.enabled = true;
                interference(&mut self.interference_truth, t, truth, checks);
            }
        }
        if checks.grip.enabled {
            self.grip_wanted = true;
            // From the knuckle force sensors: crushed or dropped (slip needs the viscera's
            // position, which only the twin knows).
            if measured.grasp.contact_seen {
                self.grip.enabled = true;
                grip(
                    &mut self.grip,
                    &mut self.grip_hold,
                    t,
                    measured,
                    checks,
                    false,
                );
            }
            if let Some(truth) = truth.filter(|o| o.grasp.known) {
                self.grip_truth.enabled = true;
                let hold = &mut self.grip_truth_hold;
                grip(&mut self.grip_truth, hold, t, truth, checks, true);
            }
        }
    }

    /// A fault event; `expected` when a step or the scenario allows it.
    pub fn on_fault(&mut self, t: TimeNs, ev: FaultEvent, expected: bool, checks: &Checks) {
        if !checks.faults.enabled {
            return;
        }
        self.faults.enabled = true;
        let allowed = expected
            || checks
                .faults
                .allowed
                .iter()
                .any(|m| m.matches(ev.board, ev.code));
        if ev.active && !allowed {
            self.faults.violate(|| Violation {
                t_ns: t.0,
                signal: Quantity::Fault {
                    board: ev.board,
                    code: ev.code,
                },
                value: 1.0,
                limit: "not expected by the scenario".into(),
            });
        }
    }

    /// Final checks at the end of the run (messages that never came, bus load).
    pub fn finish(
        mut self,
        end: TimeNs,
        checks: &Checks,
        error_frames: u64,
    ) -> (Vec<CheckOutcome>, BusCounters) {
        self.counters.error_frames = error_frames;
        self.faults.enabled |= checks.faults.enabled;
        if checks.cycle_time.enabled && end > self.start_cycle_checks + DurationNs::from_ms(200) {
            self.cycle_time.enabled = true;
            for spec in catalog::MESSAGES
                .iter()
                .filter(|m| m.is_cyclic() && m.sender != "Harness")
            {
                let last = self.last_seen.get(&spec.id).copied();
                let silent_ms = last.map_or(end.0, |l| end.since(l).0) as f64 / 1e6;
                let max_ms =
                    f64::from(spec.cycle_time_ms) * (1.0 + checks.cycle_time.tolerance_pct / 100.0);
                if silent_ms > max_ms {
                    self.cycle_time.violate(|| Violation {
                        t_ns: end.0,
                        signal: Quantity::Silence(spec.name),
                        value: silent_ms,
                        limit: format!("≤ {max_ms:.1} ms"),
                    });
                }
            }
        }
        let bus = &checks.bus_health;
        if bus.enabled && end.0 > 0 {
            let load_pct =
                self.counters.bits as f64 / end.as_secs_f64() / f64::from(catalog::BITRATE_BIT_S)
                    * 100.0;
            if load_pct > bus.max_load_pct {
                self.bus_health.violate(|| Violation {
                    t_ns: end.0,
                    signal: Quantity::BusLoad,
                    value: load_pct,
                    limit: format!("≤ {}%", bus.max_load_pct),
                });
            }
            if error_frames > u64::from(bus.max_error_frames) {
                self.bus_health.violate(|| Violation {
                    t_ns: end.0,
                    signal: Quantity::ErrorFrames,
                    value: error_frames as f64,
                    limit: format!("≤ {}", bus.max_error_frames),
                });
            }
        }
        if self.grip_wanted && !self.grip.enabled {
            self.grip.not_evaluated = Some(
                "no FingerContact frame came: this target has no knuckle force sensors, so \
                 nothing measured the grip",
            );
        }
        let mut out = vec![
            self.joint_limits,
            self.stroke,
            self.interference,
            self.cycle_time,
            self.bus_health,
            self.faults,
            self.grip,
        ];
        for truth in [
            self.joint_limits_truth,
            self.interference_truth,
            self.grip_truth,
        ] {
            if truth.enabled {
                out.push(truth);
            }
        }
        (out, self.counters)
    }
}

/// Worst-case stuffed length of a standard data frame of `n` bytes (see
/// `MessageSpec::worst_case_bits`).
fn worst_case_bits(n: u64) -> u64 {
    47 + 8 * n + (34 + 8 * n - 1) / 4
}

fn joint_limits(out: &mut CheckOutcome, t: TimeNs, obs: &Observed, checks: &Checks) {
    let jl = &checks.joint_limits;
    for finger in Finger::ALL {
        for joint in Joint::ALL {
            if finger == Finger::Middle && joint == Joint::Theta1 {
                continue;
            }
            let r = jl.range(finger, joint);
            let signal = Signal::Theta { finger, joint };
            let v = obs.get(signal);
            if v < r.lo - jl.tolerance_deg || v > r.hi + jl.tolerance_deg {
                out.violate(|| Violation {
                    t_ns: t.0,
                    signal: Quantity::Signal(signal),
                    value: v,
                    limit: format!("[{}, {}]° ± {}°", r.lo, r.hi, jl.tolerance_deg),
                });
                return;
            }
        }
    }
}

fn interference(out: &mut CheckOutcome, t: TimeNs, obs: &Observed, checks: &Checks) {
    let i = &checks.interference;
    let clearances = [
        (Signal::FingerClearanceMm, i.min_finger_clearance_mm),
        (Signal::CarcassClearanceMm, i.min_carcass_clearance_mm),
    ];
    // The first clearance below its limit, finger–finger before carcass.
    if let Some((signal, min_mm)) = clearances.into_iter().find(|(s, min)| obs.get(*s) < *min) {
        out.violate(|| Violation {
            t_ns: t.0,
            signal: Quantity::Signal(signal),
            value: obs.get(signal),
            limit: format!("≥ {min_mm} mm"),
        });
    }
}

/// Where the grip check is in a grasp: nothing held yet, holding (grip and slip judged),
/// or let go by a `release` (until the fingers are off the viscera, so that what they do
/// after the release is not a drop).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hold {
    Free,
    Held,
    Released,
}

/// The grip on the viscera in one sample (measured by the knuckle force sensors, or the
/// twin's truth): never above the squeeze limit; while held (from the first sample where the
/// viscera are held with at least `min_hold_n` until a `release` step starts), never below
/// `min_hold_n` (dropped) nor, `with_slip` (the truth: no board measures the viscera's
/// position), slipping more than `max_slip_mm`. After a release a new hold begins only once
/// the viscera were free of the fingers.
fn grip(
    out: &mut CheckOutcome,
    hold: &mut Hold,
    t: TimeNs,
    obs: &Observed,
    checks: &Checks,
    with_slip: bool,
) {
    let g = &checks.grip;
    let (grip_n, slip_mm) = (obs.grasp.grip_n, obs.grasp.slip_mm);
    *hold = match *hold {
        _ if g.releasing => Hold::Released,
        Hold::Released if obs.grasp.held => Hold::Released,
        Hold::Free | Hold::Released if obs.grasp.held && grip_n >= g.min_hold_n => Hold::Held,
        Hold::Released => Hold::Free,
        h => h,
    };
    let held = *hold == Hold::Held;
    let broken = if grip_n > g.max_squeeze_n {
        Some((
            Signal::GripN,
            grip_n,
            format!("≤ {} N (crushed)", g.max_squeeze_n),
        ))
    } else if held && (grip_n.is_nan() || grip_n < g.min_hold_n) {
        Some((
            Signal::GripN,
            grip_n,
            format!("≥ {} N while held (dropped)", g.min_hold_n),
        ))
    } else if with_slip && held && slip_mm > g.max_slip_mm {
        Some((
            Signal::VisceraSlipMm,
            slip_mm,
            format!("≤ {} mm while held", g.max_slip_mm),
        ))
    } else {
        None
    };
    if let Some((signal, value, limit)) = broken {
        out.violate(|| Violation {
            t_ns: t.0,
            signal: Quantity::Signal(signal),
            value,
            limit,
        });
    }
}

impl Monitor {
    /// Violations of the checks that abort a run (the machine is outside its safe
    /// envelope): joint limits, stroke and interference, measured or true.
    pub fn fatal_violations(&self) -> u64 {
        [
            &self.joint_limits,
            &self.joint_limits_truth,
            &self.stroke,
            &self.interference,
            &self.interference_truth,
        ]
        .iter()
        .map(|c| c.violations)
        .sum()
    }
}
