//! The margins of one run: how far inside its checks' limits the measured state stayed.
//!
//! A margin is named `CHECK.QUANTITY_UNIT` and is positive inside the limit, zero on it,
//! negative beyond it. Each is the smallest value over the run's samples (the measured state
//! the runner records at each new pose, every 10 ms), each sample against the limits in
//! force at it (a step's `checks:` override the scenario's, as the checks themselves see
//! them), only while its check is enabled and has its data:
//!
//! | margin | value at a sample |
//! |---|---|
//! | `joint_limits.angle_deg` | the smallest distance of a joint angle inside its range widened by `tolerance_deg` |
//! | `stroke.max_mm` | `range_mm.hi` − stroke |
//! | `stroke.min_mm` | stroke − `range_mm.lo` |
//! | `stroke.rate_mm_s` | `max_rate_mm_s` − \|stroke rate\| |
//! | `interference.finger_clearance_mm` | finger–finger clearance − `min_finger_clearance_mm` |
//! | `interference.carcass_clearance_mm` | finger–carcass clearance − `min_carcass_clearance_mm` |
//! | `grip.squeeze_n` | `max_squeeze_n` − grip, where a finger presses on the viscera (grip > 0) |
//! | `grip.hold_n` | grip − `min_hold_n`, while the viscera are held (as the grip check holds them), from the step after the one in which the hold began |
//!
//! A hold begins at the first sample whose grip reaches `min_hold_n`, so the samples of the
//! step in which it begins say where the sampling caught the rising grip, not how firmly the
//! viscera are held: the hold margin starts with the next step (a pull-out, a hold).
//!
//! The margins are of the measured state, what the bus shows, as the measured checks judge
//! it; a check on the twin's ground truth (`interference (ground truth)`) can fail where the
//! measured margin is still positive. Samples after the run's end (the last step's, or the
//! first failed step's, or the first sample beyond a safety limit, where the runner stops
//! the machine) are left out, as the checks leave them out. A margin without a single sample
//! (its check disabled, or its data never seen: no grasp, no `FingerContact`) is absent.

use std::collections::BTreeMap;

use hil_time::{DurationNs, TimeNs};

use crate::observe::Observed;
use crate::runner::{Judged, Sink};
use crate::scenario::model::{Checks, Finger, Joint, Scenario};

/// The runner's tick: the sample of the tick in which the last step ends comes one tick
/// after that step's verdict, and is still checked.
const TICK: DurationNs = DurationNs::from_ms(1);

/// One margin (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Margin {
    /// `joint_limits.angle_deg`.
    JointAngle,
    /// `stroke.max_mm`.
    StrokeMax,
    /// `stroke.min_mm`.
    StrokeMin,
    /// `stroke.rate_mm_s`.
    StrokeRate,
    /// `interference.finger_clearance_mm`.
    FingerClearance,
    /// `interference.carcass_clearance_mm`.
    CarcassClearance,
    /// `grip.squeeze_n`.
    GripSqueeze,
    /// `grip.hold_n`.
    GripHold,
}

impl Margin {
    /// Every margin, in the order of the module docs' table.
    pub const ALL: [Margin; 8] = [
        Margin::JointAngle,
        Margin::StrokeMax,
        Margin::StrokeMin,
        Margin::StrokeRate,
        Margin::FingerClearance,
        Margin::CarcassClearance,
        Margin::GripSqueeze,
        Margin::GripHold,
    ];

    /// Its name, `CHECK.QUANTITY_UNIT`.
    pub const fn name(self) -> &'static str {
        match self {
            Margin::JointAngle => "joint_limits.angle_deg",
            Margin::StrokeMax => "stroke.max_mm",
            Margin::StrokeMin => "stroke.min_mm",
            Margin::StrokeRate => "stroke.rate_mm_s",
            Margin::FingerClearance => "interference.finger_clearance_mm",
            Margin::CarcassClearance => "interference.carcass_clearance_mm",
            Margin::GripSqueeze => "grip.squeeze_n",
            Margin::GripHold => "grip.hold_n",
        }
    }

    /// Whether the runner stops the machine when this margin goes below zero (joint limits,
    /// stroke and interference are its safety checks).
    const fn is_fatal(self) -> bool {
        !matches!(self, Margin::GripSqueeze | Margin::GripHold)
    }
}

/// Where the grip check is in a grasp, followed as `checks.rs` follows it: nothing held
/// yet, held (the hold margin counts), or let go by a `release`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hold {
    Free,
    Held,
    Released,
}

/// A [`Sink`] that keeps each margin's smallest value over a run, and nothing else.
#[derive(Debug)]
pub struct MarginSink<'a> {
    scenario: &'a Scenario,
    steps_ended: usize,
    ended_at: Option<TimeNs>,
    hold: Hold,
    /// Steps ended when the current hold began.
    hold_from: usize,
    least: [f64; Margin::ALL.len()],
}

impl<'a> MarginSink<'a> {
    /// A sink for a run of `scenario`.
    pub fn new(scenario: &'a Scenario) -> Self {
        Self {
            scenario,
            steps_ended: 0,
            ended_at: None,
            hold: Hold::Free,
            hold_from: 0,
            least: [f64::INFINITY; Margin::ALL.len()],
        }
    }

    /// The smallest value of each margin that had a sample, by name.
    pub fn finish(self) -> BTreeMap<String, f64> {
        Margin::ALL
            .iter()
            .zip(self.least)
            .filter(|(_, v)| v.is_finite())
            .map(|(m, v)| (m.name().to_owned(), v))
            .collect()
    }

    /// The checks in force now: the running step's, the scenario's once every step ended
    /// (as the runner picks them).
    fn checks(&self) -> &'a Checks {
        let s = self.scenario;
        s.steps
            .get(self.steps_ended)
            .map_or(&s.checks, |step| &step.checks)
    }

    fn note(&mut self, t: TimeNs, margin: Margin, value: f64) {
        if value.is_nan() {
            return;
        }
        let slot = &mut self.least[margin as usize];
        *slot = slot.min(value);
        if value < 0.0 && margin.is_fatal() {
            self.ended_at.get_or_insert(t);
        }
    }

    fn grip(&mut self, t: TimeNs, m: &Observed, checks: &Checks) {
        let g = &checks.grip;
        if !g.enabled || !m.grasp.contact_seen {
            return;
        }
        let (grip_n, held) = (m.grasp.grip_n, m.grasp.held);
        let before = self.hold;
        self.hold = match self.hold {
            _ if g.releasing => Hold::Released,
            Hold::Released if held => Hold::Released,
            Hold::Free | Hold::Released if held && grip_n >= g.min_hold_n => Hold::Held,
            Hold::Released => Hold::Free,
            h => h,
        };
        if grip_n > 0.0 {
            self.note(t, Margin::GripSqueeze, g.max_squeeze_n - grip_n);
        }
        if self.hold == Hold::Held && before != Hold::Held {
            self.hold_from = self.steps_ended;
        }
        if self.hold == Hold::Held && self.steps_ended > self.hold_from {
            self.note(t, Margin::GripHold, grip_n - g.min_hold_n);
        }
    }
}

/// The smallest distance of a joint angle inside its range, widened by the tolerance.
fn joint_margin_deg(m: &Observed, checks: &Checks) -> f64 {
    let jl = &checks.joint_limits;
    let mut least = f64::INFINITY;
    for finger in Finger::ALL {
        for joint in Joint::ALL {
            if finger == Finger::Middle && joint == Joint::Theta1 {
                continue;
            }
            let r = jl.range(finger, joint);
            let v = m.theta_deg[finger.index()][joint.index()];
            least = least.min((v - (r.lo - jl.tolerance_deg)).min(r.hi + jl.tolerance_deg - v));
        }
    }
    least
}

impl Sink for MarginSink<'_> {
    fn sample(&mut self, t: TimeNs, m: &Observed) {
        if self.ended_at.is_some_and(|end| t > end + TICK) {
            return;
        }
        let checks = self.checks();
        if checks.joint_limits.enabled && m.theta_seen.iter().all(|s| *s) {
            self.note(t, Margin::JointAngle, joint_margin_deg(m, checks));
        }
        let s = &checks.stroke;
        if s.enabled && m.servo.seen {
            let stroke = m.servo.position;
            self.note(t, Margin::StrokeMax, s.range_mm.hi - stroke);
            self.note(t, Margin::StrokeMin, stroke - s.range_mm.lo);
            self.note(t, Margin::StrokeRate, s.max_rate_mm_s - m.servo.speed.abs());
        }
        let i = &checks.interference;
        if i.enabled && m.theta_seen.iter().all(|s| *s) && m.stage.seen {
            let finger = m.finger_clearance_mm - i.min_finger_clearance_mm;
            self.note(t, Margin::FingerClearance, finger);
            let carcass = m.carcass_clearance_mm - i.min_carcass_clearance_mm;
            self.note(t, Margin::CarcassClearance, carcass);
        }
        self.grip(t, m, checks);
    }

    fn verdict(&mut self, t: TimeNs, judged: Judged<'_>) {
        if let Judged::Step(step) = judged {
            self.steps_ended += 1;
            if step.failure.is_some() || self.steps_ended >= self.scenario.steps.len() {
                self.ended_at.get_or_insert(t);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::StepReport;

    fn scenario(steps: &str) -> Scenario {
        let text = format!(
            "name: t\ndescription: a test\ncarcass: cherry-valley-duck\ntimeout_s: 5\n{steps}"
        );
        crate::scenario::load_str("t.yaml", &text).expect("scenario")
    }

    fn ms(ms: u64) -> TimeNs {
        TimeNs(ms * 1_000_000)
    }

    fn stroke_at(mm: f64) -> Observed {
        let mut m = Observed::default();
        m.servo.seen = true;
        m.servo.position = mm;
        m
    }

    fn ended(index: usize, at_ms: u64) -> StepReport {
        StepReport {
            index,
            line: 1,
            name: None,
            label: String::new(),
            kind: "wait",
            start: TimeNs(0),
            end: ms(at_ms),
            failure: None,
        }
    }

    /// Step 1 narrows the stroke to 5 mm: 7 mm in step 0 is 9.5 − 7 = 2.5 inside, 4 mm in
    /// step 1 is 5 − 4 = 1; after the last step the scenario's 9.5 mm applies again, to the
    /// sample of that tick (8 mm: 1.5) but not to the wind-down's (9.4 mm would be 0.1).
    #[test]
    fn each_sample_meets_the_limits_in_force_and_the_wind_down_is_left_out() {
        let s = scenario(
            "steps:\n  - enable: {}\n  - wait: { for_s: 0.1, checks: { stroke: { max_mm: 5 } } }\n",
        );
        let mut sink = MarginSink::new(&s);
        sink.sample(ms(10), &stroke_at(7.0));
        sink.verdict(ms(20), Judged::Step(&ended(0, 20)));
        sink.sample(ms(30), &stroke_at(4.0));
        sink.verdict(ms(120), Judged::Step(&ended(1, 120)));
        sink.sample(ms(121), &stroke_at(8.0));
        sink.sample(ms(150), &stroke_at(9.4));
        let got = sink.finish();
        assert_eq!(got.get("stroke.max_mm"), Some(&1.0), "{got:?}");
    }

    #[test]
    fn names_are_check_dot_quantity_unit() {
        for m in Margin::ALL {
            let (check, quantity) = m.name().split_once('.').expect("CHECK.QUANTITY");
            assert!(!check.is_empty() && quantity.contains('_'), "{}", m.name());
        }
    }

    /// One sample at the scenario's default limits: stroke 7 mm at 10 mm/s against
    /// [-0.5, 9.5] mm and 40 mm/s gives 2.5, 7.5 and 30; a 12 N grip against 15 N gives 3.
    #[test]
    fn a_sample_against_the_default_limits() {
        let scenario = scenario("steps:\n  - enable: {}\n");
        let mut sink = MarginSink::new(&scenario);
        let mut m = Observed::default();
        m.servo.seen = true;
        m.servo.position = 7.0;
        m.servo.speed = -10.0;
        m.grasp.contact_seen = true;
        m.grasp.grip_n = 12.0;
        sink.sample(TimeNs(0), &m);
        let got = sink.finish();
        assert_eq!(got.get("stroke.max_mm"), Some(&2.5));
        assert_eq!(got.get("stroke.min_mm"), Some(&7.5));
        assert_eq!(got.get("stroke.rate_mm_s"), Some(&30.0));
        assert_eq!(got.get("grip.squeeze_n"), Some(&3.0));
        // Not held (`held` false), no pose seen: no hold, joint or clearance margin.
        assert_eq!(got.len(), 4, "{got:?}");
    }
}
