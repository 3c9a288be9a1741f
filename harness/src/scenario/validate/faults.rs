//! The fault an `inject` step names: each fault takes its own parameters and no others.
//! The faults and their parameters are the twin's ([`twin::injection::InjectionKind`]);
//! here they are only read from the file, with their bounds. A `clear_fault` step names a
//! fault an earlier step injects, with what picks the one to end (a board, a joint).

use serde_saphyr::Location;

use super::values::{signal, within};
use super::{ErrorKind, Issue, V, invalid, issue, join};
use crate::scenario::bounds::{self, Bound};
use twin::Injection;
use twin::injection::{Clear, InjectionKind, SensorJoint};

use crate::scenario::raw::{FaultKind, RawClearFault, RawInject, SignalName, Sp};
use crate::scenario::steps::{Fault, FaultClear, Step, StepKind};
use crate::scenario::vocab::Signal;

/// The fault of the `inject` step at key path `p`.
pub(super) fn inject(s: &RawInject, p: &str) -> V<Fault> {
    let kind = s.fault.value.0;
    let name = kind.name();
    let wanted = kind.parameters();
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
    let present: [(&str, Option<Location>); 5] = [
        ("extra_mm", s.extra_mm.as_ref().map(|v| v.loc)),
        ("std_deg", s.std_deg.as_ref().map(|v| v.loc)),
        ("joint", s.joint.as_ref().map(|v| v.loc)),
        ("offset_deg", s.offset_deg.as_ref().map(|v| v.loc)),
        ("board", s.board.as_ref().map(|v| v.loc)),
    ];
    for (key, loc) in present {
        if let Some(loc) = loc
            && !wanted.contains(&key)
        {
            let message = format!("`{key}` does not apply to fault `{name}`");
            return Err(invalid(loc, &join(p, key), message, &needs));
        }
    }
    let missing = |key: &str| {
        invalid(
            s.fault.loc,
            &join(p, "fault"),
            format!("fault `{name}` needs `{key}`"),
            &needs,
        )
    };
    fault(s, p, missing)
}

/// The fault with its parameters checked; `missing(key)` is the issue of a parameter not given.
fn fault(s: &RawInject, p: &str, missing: impl Fn(&str) -> Issue) -> V<Fault> {
    // A parameter that must be given, inside its bound.
    let param = |v: &Option<Sp<f64>>, key: &str, bound: &Bound| {
        let v = v.as_ref().ok_or_else(|| missing(key))?;
        within(v, &join(p, key), bound)
    };
    let kind = match s.fault.value.0 {
        FaultKind::HeartbeatStop => return Ok(Fault::HeartbeatStop),
        FaultKind::Twin(kind) => kind,
    };
    Ok(Fault::Twin(match kind {
        InjectionKind::ServoStall => Injection::ServoStall,
        InjectionKind::TendonBreak => Injection::TendonBreak,
        InjectionKind::GearStall => Injection::GearStall,
        InjectionKind::StageStall => Injection::StageStall,
        InjectionKind::TendonSlack => Injection::TendonSlack {
            extra_mm: param(&s.extra_mm, "extra_mm", &bounds::slack())?,
        },
        InjectionKind::SensorNoise => Injection::SensorNoise {
            std_deg: param(&s.std_deg, "std_deg", &bounds::noise())?,
        },
        InjectionKind::SensorOffset => sensor_offset(s, p, &missing)?,
        InjectionKind::BoardSilent => Injection::BoardSilent {
            board: s.board.as_ref().ok_or_else(|| missing("board"))?.value.0,
        },
    }))
}

/// `sensor_offset`: a joint (a joint-angle signal) and an offset within ±180 degrees.
fn sensor_offset(s: &RawInject, p: &str, missing: &impl Fn(&str) -> Issue) -> V<Injection> {
    let j = s.joint.as_ref().ok_or_else(|| missing("joint"))?;
    let o = s.offset_deg.as_ref().ok_or_else(|| missing("offset_deg"))?;
    let SensorJoint { finger, joint } = sensor_joint(j, p)?;
    let offset_deg = within(o, &join(p, "offset_deg"), &bounds::offset())?;
    if offset_deg == 0.0 {
        return Err(issue(
            ErrorKind::Contradiction,
            o.loc,
            &join(p, "offset_deg"),
            "an offset of 0 injects nothing".to_owned(),
            Some("give the offset in degrees, e.g. `offset_deg: 5`".to_owned()),
        ));
    }
    Ok(Injection::SensorOffset {
        finger,
        joint,
        offset_deg,
    })
}

/// The `joint:` of a sensor fault at key path `p`: a joint-angle signal.
fn sensor_joint(j: &Sp<SignalName>, p: &str) -> V<SensorJoint> {
    match signal(j, &join(p, "joint"))? {
        Signal::Theta { finger, joint } => Ok(SensorJoint {
            finger,
            joint: joint.number(),
        }),
        _ => Err(invalid(
            j.loc,
            &join(p, "joint"),
            format!("`{}` is not a joint angle", j.value.0),
            "name a joint signal such as `left.theta2_deg`",
        )),
    }
}

/// The fault the `clear_fault` step at key path `p` ends; `before` are the steps played
/// before it, one of which must inject that fault.
pub(super) fn clear(s: &RawClearFault, p: &str, before: &[Step]) -> V<FaultClear> {
    let kind = s.fault.value.0;
    let name = kind.name();
    // The keys it takes, and what it says about them.
    let (takes, needs): (&[&str], String) = match kind {
        FaultKind::Twin(InjectionKind::SensorOffset) => (
            &["joint"],
            "clearing `sensor_offset` takes `joint` (that joint's offset ends) or nothing \
             (every offset ends)"
                .to_owned(),
        ),
        FaultKind::Twin(InjectionKind::BoardSilent) => (
            &["board"],
            "clearing `board_silent` takes `board`, the board that speaks again (e.g. \
             `board: gear`)"
                .to_owned(),
        ),
        _ => (&[], format!("clearing `{name}` takes no parameters")),
    };
    let present = [
        ("joint", s.joint.as_ref().map(|v| v.loc)),
        ("board", s.board.as_ref().map(|v| v.loc)),
    ];
    for (key, loc) in present {
        if let Some(loc) = loc
            && !takes.contains(&key)
        {
            let message = format!("`{key}` does not apply to clearing `{name}`");
            return Err(invalid(loc, &join(p, key), message, &needs));
        }
    }
    let fault_path = join(p, "fault");
    let cleared = cleared(s, p, &fault_path, &needs)?;
    let injected = |step: &Step| match &step.kind {
        StepKind::Inject { fault } => fault_kind(fault) == kind,
        _ => false,
    };
    if !before.iter().any(injected) {
        return Err(issue(
            ErrorKind::Contradiction,
            s.fault.loc,
            &fault_path,
            format!("`{name}` is cleared here, but no earlier step injects it"),
            Some(format!(
                "inject it first (an `inject` of `{name}` before this step), or drop this \
                 `clear_fault`"
            )),
        ));
    }
    Ok(cleared)
}

/// What a `clear_fault` ends, its keys checked; `needs` says which keys it takes.
fn cleared(s: &RawClearFault, p: &str, fault_path: &str, needs: &str) -> V<FaultClear> {
    let name = s.fault.value.0.name();
    let kind = match s.fault.value.0 {
        FaultKind::HeartbeatStop => return Ok(FaultClear::HeartbeatStop),
        FaultKind::Twin(kind) => kind,
    };
    Ok(FaultClear::Twin(match kind {
        InjectionKind::ServoStall => Clear::ServoStall,
        InjectionKind::GearStall => Clear::GearStall,
        InjectionKind::StageStall => Clear::StageStall,
        InjectionKind::TendonSlack => Clear::TendonSlack,
        InjectionKind::SensorNoise => Clear::SensorNoise,
        InjectionKind::SensorOffset => Clear::SensorOffset {
            joint: s.joint.as_ref().map(|j| sensor_joint(j, p)).transpose()?,
        },
        InjectionKind::BoardSilent => Clear::BoardSilent {
            board: match &s.board {
                Some(b) => b.value.0,
                None => {
                    let message = format!("clearing `{name}` needs `board`");
                    return Err(invalid(s.fault.loc, fault_path, message, needs));
                }
            },
        },
        // A broken tendon is not repaired mid-run (twin::injection, "What can be cleared").
        InjectionKind::TendonBreak => {
            return Err(invalid(
                s.fault.loc,
                fault_path,
                "a broken tendon cannot be cleared".to_owned(),
                "repairing it is re-threading and re-tensioning the wire with the hand \
                 stopped, a new run; inject `tendon_slack` for a tendon that can be made \
                 good again",
            ));
        }
    }))
}

/// The kind of fault an `inject` step starts.
fn fault_kind(fault: &Fault) -> FaultKind {
    match fault {
        Fault::Twin(injection) => FaultKind::Twin(injection.kind()),
        Fault::HeartbeatStop => FaultKind::HeartbeatStop,
    }
}
