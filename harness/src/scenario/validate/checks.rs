//! Check overrides: a `checks:` mapping applied over the checks in force, at the top level
//! (over the defaults) or under a step (over the whole-run checks). One function per check;
//! every number within its [`bounds`] so that no number can switch a check off.

use super::values::{count, range, within};
use super::{ErrorKind, V, invalid, issue, join};
use crate::scenario::bounds;
use crate::scenario::params::{
    BusHealth, Checks, CycleTime, FaultMatch, Faults, Grip, Interference, JointLimits, StrokeCheck,
};
use crate::scenario::raw::{self, Sp};
use crate::scenario::vocab::{FaultCode, Finger, Joint, Range};

/// `base` with the overrides in `raw` (at key path `path`) applied.
pub(super) fn apply(base: &Checks, raw: &raw::RawChecks, path: &str) -> V<Checks> {
    let mut c = base.clone();
    if let Some(j) = &raw.joint_limits {
        joint_limits(&mut c.joint_limits, &j.value, &join(path, "joint_limits"))?;
    }
    if let Some(s) = &raw.stroke {
        stroke(&mut c.stroke, &s.value, &join(path, "stroke"))?;
    }
    if let Some(i) = &raw.interference {
        interference(&mut c.interference, &i.value, &join(path, "interference"))?;
    }
    if let Some(t) = &raw.cycle_time {
        cycle_time(&mut c.cycle_time, &t.value, &join(path, "cycle_time"))?;
    }
    if let Some(b) = &raw.bus_health {
        bus_health(&mut c.bus_health, &b.value, &join(path, "bus_health"))?;
    }
    if let Some(f) = &raw.faults {
        faults(&mut c.faults, &f.value, &join(path, "faults"))?;
    }
    if let Some(g) = &raw.grip {
        grip(&mut c.grip, &g.value, &join(path, "grip"))?;
    }
    Ok(c)
}

fn joint_limits(c: &mut JointLimits, raw: &raw::RawJointLimits, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(t) = &raw.tolerance_deg {
        c.tolerance_deg = within(t, &join(p, "tolerance_deg"), &bounds::joint_tolerance())?;
    }
    let fingers = [
        (Finger::Middle, &raw.middle),
        (Finger::Left, &raw.left),
        (Finger::Right, &raw.right),
    ];
    // `ranges` is indexed in `Finger::ALL` order, as `fingers` is listed.
    for (ranges, (finger, raw_f)) in c.ranges.iter_mut().zip(fingers) {
        if let Some(raw_f) = raw_f {
            finger_limits(ranges, finger, &raw_f.value, &join(p, finger.name()))?;
        }
    }
    Ok(())
}

/// The joint ranges of one finger, indexed in `Joint::ALL` order.
fn finger_limits(
    ranges: &mut [Range; 3],
    finger: Finger,
    raw: &raw::RawFingerLimits,
    p: &str,
) -> V<()> {
    let joints = [
        (Joint::Theta1, &raw.theta1_deg),
        (Joint::Theta2, &raw.theta2_deg),
        (Joint::Theta3, &raw.theta3_deg),
    ];
    for (to, (joint, r)) in ranges.iter_mut().zip(joints) {
        let Some(r) = r else { continue };
        let jp = join(p, joint.name());
        if finger == Finger::Middle && joint == Joint::Theta1 {
            return Err(invalid(
                r.loc,
                &jp,
                "the middle finger has no theta1".to_owned(),
                "the middle finger is fixed; only the side fingers (left, right) rotate",
            ));
        }
        *to = range(r, &jp, &bounds::joint_limit())?;
    }
    Ok(())
}

fn stroke(c: &mut StrokeCheck, raw: &raw::RawStrokeCheck, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    let limit = bounds::stroke_limit();
    if let Some(v) = &raw.min_mm {
        c.range_mm.lo = within(v, &join(p, "min_mm"), &limit)?;
    }
    if let Some(v) = &raw.max_mm {
        c.range_mm.hi = within(v, &join(p, "max_mm"), &limit)?;
    }
    // Point at the bound given here (`max_mm` if both are); without either the range in
    // force stays as valid as it was.
    let given = (raw.max_mm.as_ref().map(|v| ("max_mm", v)))
        .or_else(|| raw.min_mm.as_ref().map(|v| ("min_mm", v)));
    if let Some((key, given)) = given
        && c.range_mm.lo >= c.range_mm.hi
    {
        return Err(issue(
            ErrorKind::Contradiction,
            given.loc,
            &join(p, key),
            format!(
                "min_mm {} is not below max_mm {}",
                c.range_mm.lo, c.range_mm.hi
            ),
            Some(
                "min_mm must be less than max_mm (defaults -0.5 and 9.5; a step's override is \
                 merged with the whole-run values)"
                    .to_owned(),
            ),
        ));
    }
    if let Some(v) = &raw.max_rate_mm_s {
        c.max_rate_mm_s = within(v, &join(p, "max_rate_mm_s"), &bounds::stroke_rate())?;
    }
    Ok(())
}

fn interference(c: &mut Interference, raw: &raw::RawInterference, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(v) = &raw.min_finger_clearance_mm {
        let path = join(p, "min_finger_clearance_mm");
        c.min_finger_clearance_mm = within(v, &path, &bounds::finger_clearance())?;
    }
    if let Some(v) = &raw.min_carcass_clearance_mm {
        let path = join(p, "min_carcass_clearance_mm");
        c.min_carcass_clearance_mm = within(v, &path, &bounds::carcass_clearance())?;
    }
    Ok(())
}

fn cycle_time(c: &mut CycleTime, raw: &raw::RawCycleTime, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(v) = &raw.tolerance_pct {
        c.tolerance_pct = within(v, &join(p, "tolerance_pct"), &bounds::cycle_tolerance())?;
    }
    Ok(())
}

fn bus_health(c: &mut BusHealth, raw: &raw::RawBusHealth, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    let b = bounds::bus_count();
    let counts = [
        (
            &raw.max_error_frames,
            "max_error_frames",
            &mut c.max_error_frames,
        ),
        (
            &raw.max_unknown_ids,
            "max_unknown_ids",
            &mut c.max_unknown_ids,
        ),
        (
            &raw.max_counter_gaps,
            "max_counter_gaps",
            &mut c.max_counter_gaps,
        ),
        (
            &raw.max_crc_failures,
            "max_crc_failures",
            &mut c.max_crc_failures,
        ),
    ];
    for (v, key, to) in counts {
        if let Some(v) = v {
            *to = count(v, &join(p, key), &b)?;
        }
    }
    if let Some(v) = &raw.max_load_pct {
        c.max_load_pct = within(v, &join(p, "max_load_pct"), &bounds::bus_load())?;
    }
    Ok(())
}

fn grip(c: &mut Grip, raw: &raw::RawGrip, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(v) = &raw.min_hold_n {
        c.min_hold_n = within(v, &join(p, "min_hold_n"), &bounds::grip_min_hold())?;
    }
    if let Some(v) = &raw.max_squeeze_n {
        c.max_squeeze_n = within(v, &join(p, "max_squeeze_n"), &bounds::grip_max_squeeze())?;
    }
    // Point at the limit given here (`max_squeeze_n` if both are).
    let given = (raw.max_squeeze_n.as_ref().map(|v| ("max_squeeze_n", v)))
        .or_else(|| raw.min_hold_n.as_ref().map(|v| ("min_hold_n", v)));
    if let Some((key, given)) = given
        && c.min_hold_n >= c.max_squeeze_n
    {
        return Err(issue(
            ErrorKind::Contradiction,
            given.loc,
            &join(p, key),
            format!(
                "min_hold_n {} is not below max_squeeze_n {}",
                c.min_hold_n, c.max_squeeze_n
            ),
            Some(
                "no grip could pass: min_hold_n must be less than max_squeeze_n (defaults 1 \
                 and 15 N; a step's override is merged with the whole-run values)"
                    .to_owned(),
            ),
        ));
    }
    if let Some(v) = &raw.max_slip_mm {
        c.max_slip_mm = within(v, &join(p, "max_slip_mm"), &bounds::grip_max_slip())?;
    }
    Ok(())
}

fn faults(c: &mut Faults, raw: &raw::RawFaults, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(allowed) = &raw.allowed {
        c.allowed = Vec::with_capacity(allowed.len());
        for (i, m) in allowed.iter().enumerate() {
            let path = join(&format!("{}[{i}]", join(p, "allowed")), "code");
            let code = fault_code(&m.code, &path)?;
            c.allowed.push(FaultMatch {
                board: m.board.map(|b| b.0),
                code,
            });
        }
    }
    Ok(())
}

/// A fault code a board can report: not `None`, which means "no fault".
pub(super) fn fault_code(v: &Sp<raw::Named<FaultCode>>, path: &str) -> V<FaultCode> {
    if v.value.0 == FaultCode::None {
        return Err(issue(
            ErrorKind::Contradiction,
            v.loc,
            path,
            "`None` is the code of no fault".to_owned(),
            Some("name the fault expected, e.g. `Watchdog` or `Stall`".to_owned()),
        ));
    }
    Ok(v.value.0)
}
