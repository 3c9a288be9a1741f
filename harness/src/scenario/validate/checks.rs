//! Check overrides: a `checks:` mapping applied over the checks in force, at the top level
//! (over the defaults) or under a step (over the whole-run checks). One function per check.

use serde_saphyr::Location;

use super::values::{bounded, non_negative, positive, range};
use super::{V, invalid, join};
use crate::scenario::params::{
    BusHealth, Checks, CycleTime, FaultMatch, Faults, Interference, JointLimits, StrokeCheck,
};
use crate::scenario::raw::{self, Sp};
use crate::scenario::vocab::{Finger, Joint, Range, limits};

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
        faults(&mut c.faults, &f.value);
    }
    Ok(c)
}

fn joint_limits(c: &mut JointLimits, raw: &raw::RawJointLimits, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(t) = &raw.tolerance_deg {
        c.tolerance_deg =
            non_negative(t, &join(p, "tolerance_deg"), "a tolerance in degrees, ≥ 0")?;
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
        *to = range(
            r,
            &jp,
            -limits::MAX_JOINT_DEG,
            limits::MAX_JOINT_DEG,
            "joint limits are D-H angles in degrees within ±180",
        )?;
    }
    Ok(())
}

fn stroke(c: &mut StrokeCheck, raw: &raw::RawStrokeCheck, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    let stroke_bound = |v: &Sp<f64>, key: &str| {
        bounded(
            v,
            &join(p, key),
            -limits::MAX_STROKE_MM,
            limits::MAX_STROKE_MM,
            "the tendon stroke runs from about 0 (rest) to 9.4 mm (full bend, eq. 3)",
        )
    };
    if let Some(v) = &raw.min_mm {
        c.range_mm.lo = stroke_bound(v, "min_mm")?;
    }
    if let Some(v) = &raw.max_mm {
        c.range_mm.hi = stroke_bound(v, "max_mm")?;
    }
    if c.range_mm.lo >= c.range_mm.hi {
        // Point at the bound given here (`max_mm` if both are).
        let loc = raw
            .max_mm
            .as_ref()
            .or(raw.min_mm.as_ref())
            .map_or(Location::UNKNOWN, |v| v.loc);
        let key = if raw.max_mm.is_some() {
            "max_mm"
        } else {
            "min_mm"
        };
        return Err(invalid(
            loc,
            &join(p, key),
            format!(
                "min_mm {} is not below max_mm {}",
                c.range_mm.lo, c.range_mm.hi
            ),
            "min_mm must be less than max_mm (defaults -0.5 and 9.5)",
        ));
    }
    if let Some(v) = &raw.max_rate_mm_s {
        c.max_rate_mm_s = positive(
            v,
            &join(p, "max_rate_mm_s"),
            limits::MAX_SERVO_SPEED_MM_S * 10.0,
            "a rate limit in mm/s, > 0",
        )?;
    }
    Ok(())
}

fn interference(c: &mut Interference, raw: &raw::RawInterference, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(v) = &raw.min_finger_clearance_mm {
        c.min_finger_clearance_mm = non_negative(
            v,
            &join(p, "min_finger_clearance_mm"),
            "a clearance in mm, ≥ 0",
        )?;
    }
    if let Some(v) = &raw.min_carcass_clearance_mm {
        c.min_carcass_clearance_mm = bounded(
            v,
            &join(p, "min_carcass_clearance_mm"),
            -limits::MAX_TISSUE_OVERLAP_MM,
            limits::MAX_CLEARANCE_MM,
            "a clearance in mm; negative allows that much overlap with soft tissue (e.g. the vent cut stretching as the viscera come out), at most 50 mm",
        )?;
    }
    Ok(())
}

fn cycle_time(c: &mut CycleTime, raw: &raw::RawCycleTime, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(v) = &raw.tolerance_pct {
        c.tolerance_pct = positive(
            v,
            &join(p, "tolerance_pct"),
            1000.0,
            "a percentage of the DBC cycle time, > 0 (default 50)",
        )?;
    }
    Ok(())
}

fn bus_health(c: &mut BusHealth, raw: &raw::RawBusHealth, p: &str) -> V<()> {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    c.max_error_frames = raw.max_error_frames.unwrap_or(c.max_error_frames);
    c.max_unknown_ids = raw.max_unknown_ids.unwrap_or(c.max_unknown_ids);
    c.max_counter_gaps = raw.max_counter_gaps.unwrap_or(c.max_counter_gaps);
    c.max_crc_failures = raw.max_crc_failures.unwrap_or(c.max_crc_failures);
    if let Some(v) = &raw.max_load_pct {
        c.max_load_pct = positive(
            v,
            &join(p, "max_load_pct"),
            100.0,
            "bus load in percent, in (0, 100]",
        )?;
    }
    Ok(())
}

fn faults(c: &mut Faults, raw: &raw::RawFaults) {
    c.enabled = raw.enabled.unwrap_or(c.enabled);
    if let Some(allowed) = &raw.allowed {
        c.allowed = allowed
            .iter()
            .map(|m| FaultMatch {
                board: m.board.map(|b| b.0),
                code: m.code.0,
            })
            .collect();
    }
}
