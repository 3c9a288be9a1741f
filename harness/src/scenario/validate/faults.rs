//! The fault an `inject` step names: each fault takes its own parameters and no others.
//! The faults and their parameters are the twin's ([`twin::injection::InjectionKind`]);
//! here they are only read from the file, with their bounds.

use serde_saphyr::Location;

use super::values::{signal, within};
use super::{ErrorKind, Issue, V, invalid, issue, join};
use crate::scenario::bounds::{self, Bound};
use twin::Injection;
use twin::injection::InjectionKind;

use crate::scenario::raw::{FaultKind, RawInject, Sp};
use crate::scenario::steps::Fault;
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
    let Signal::Theta { finger, joint } = signal(j, &join(p, "joint"))? else {
        return Err(invalid(
            j.loc,
            &join(p, "joint"),
            format!("`{}` is not a joint angle", j.value.0),
            "name a joint signal such as `left.theta2_deg`",
        ));
    };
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
        joint: joint.number(),
        offset_deg,
    })
}
