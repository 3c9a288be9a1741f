//! Steps: [`step`] merges a step's check overrides and dispatches to one function per step
//! kind, which checks the step's keys and converts them to the [`StepKind`] the runner plays.

use hil_time::DurationNs;
use serde_saphyr::Location;

use super::condition::condition;
use super::values::{bounded, duration, positive, signal, speed};
use super::{ErrorKind, V, checks, faults, invalid, issue, join};
use crate::scenario::params::Checks;
use crate::scenario::raw::{self, ConditionKeys, RawStep, Sp};
use crate::scenario::steps::{GraspTarget, Step, StepKind};
use crate::scenario::vocab::{SignalCondition, limits};

/// Where a step's mapping is: its location and its key path (`steps[3].grasp`).
#[derive(Clone, Copy)]
struct At<'a> {
    loc: Location,
    path: &'a str,
}

impl At<'_> {
    /// The key path of `key` in this step.
    fn key(&self, key: &str) -> String {
        join(self.path, key)
    }
}

/// Step `index` of the scenario, with the `base` checks and its own overrides.
pub(super) fn step(raw: &Sp<RawStep>, index: usize, base: &Checks) -> V<Step> {
    let (name, overrides) = name_and_checks(&raw.value);
    let path = join(&format!("steps[{index}]"), name);
    let at = At {
        loc: raw.loc,
        path: &path,
    };
    let checks = match overrides {
        Some(o) => checks::apply(base, o, &at.key("checks"))?,
        None => base.clone(),
    };
    let kind = match &raw.value {
        RawStep::Enable(s) => enable(s, at),
        RawStep::Insert(s) => insert(s, at),
        RawStep::Rotate(s) => rotate(s, at),
        RawStep::Grasp(s) => grasp(s, at),
        RawStep::Release(s) => release(s, at),
        RawStep::Retract(s) => retract(s, at),
        RawStep::Expect(s) => expect(s, at),
        RawStep::Hold(s) => hold(s, at),
        RawStep::Wait(s) => wait(s, at),
        RawStep::Estop(_) => Ok(StepKind::EStop),
        RawStep::Inject(s) => faults::inject(s, at.path).map(|fault| StepKind::Inject { fault }),
        RawStep::ExpectFault(s) => expect_fault(s, at),
    }?;
    Ok(Step {
        index,
        line: raw.loc.line(),
        kind,
        checks,
    })
}

/// The step's key and its check overrides.
fn name_and_checks(raw: &RawStep) -> (&'static str, &Option<raw::RawChecks>) {
    match raw {
        RawStep::Enable(s) => ("enable", &s.checks),
        RawStep::Insert(s) => ("insert", &s.checks),
        RawStep::Rotate(s) => ("rotate", &s.checks),
        RawStep::Grasp(s) => ("grasp", &s.checks),
        RawStep::Release(s) => ("release", &s.checks),
        RawStep::Retract(s) => ("retract", &s.checks),
        RawStep::Expect(s) => ("expect", &s.checks),
        RawStep::Hold(s) => ("hold", &s.checks),
        RawStep::Wait(s) => ("wait", &s.checks),
        RawStep::Estop(s) => ("estop", &s.checks),
        RawStep::Inject(s) => ("inject", &s.checks),
        RawStep::ExpectFault(s) => ("expect_fault", &s.checks),
    }
}

fn enable(s: &raw::RawEnable, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Enable {
        servo: s.servo.unwrap_or(true),
        gear: s.gear.unwrap_or(true),
        stage: s.stage.unwrap_or(true),
        within: match &s.within_s {
            Some(w) => duration(w, &at.key("within_s"))?,
            None => DurationNs::from_ms(1000),
        },
    })
}

fn insert(s: &raw::RawInsert, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Insert {
        depth_mm: positive(
            &s.depth_mm,
            &at.key("depth_mm"),
            limits::MAX_DEPTH_MM,
            "the stage travels up to 250 mm past the vent; the viscera top is at 180 mm",
        )?,
        speed_mm_s: stage_speed(&s.speed_mm_s, at)?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

fn rotate(s: &raw::RawRotate, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Rotate {
        theta1_deg: bounded(
            &s.theta1_deg,
            &at.key("theta1_deg"),
            -limits::MAX_THETA1_DEG,
            limits::MAX_THETA1_DEG,
            "theta1 is the side fingers' rotation in degrees; Table 1 allows -90…90, \
             the grasp uses about ±60",
        )?,
        speed_deg_s: speed(
            &s.speed_deg_s,
            &at.key("speed_deg_s"),
            90.0,
            limits::MAX_GEAR_SPEED_DEG_S,
            "degrees/s",
        )?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

fn grasp(s: &raw::RawGrasp, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Grasp {
        target: grasp_target(s, at)?,
        speed_mm_s: servo_speed(&s.speed_mm_s, 15.0, at)?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

/// Exactly one of `stroke_mm` and `until`.
fn grasp_target(s: &raw::RawGrasp, at: At<'_>) -> V<GraspTarget> {
    match (&s.stroke_mm, &s.until) {
        (Some(st), None) => Ok(GraspTarget::Stroke {
            stroke_mm: bounded(
                st,
                &at.key("stroke_mm"),
                limits::MIN_STROKE_MM,
                limits::MAX_STROKE_MM,
                "the tendon stroke runs from 0 (rest) to about 9.4 mm (full bend, \
                 eq. 3); the roller cannot reel past 15 mm",
            )?,
        }),
        (None, Some(u)) => {
            let until = At {
                loc: u.loc,
                path: &at.key("until"),
            };
            signal_condition(&u.value.signal, u.value.condition_keys(), until)
                .map(GraspTarget::Until)
                .map_err(|mut e| {
                    if e.message == "no condition given" || e.message.starts_with("more than") {
                        e.help = Some("give exactly one of `below` or `above`".to_owned());
                    }
                    e
                })
        }
        _ => Err(invalid(
            at.loc,
            at.path,
            "a grasp needs exactly one of `stroke_mm` and `until`".to_owned(),
            "e.g. `grasp: { stroke_mm: 7.5, within_s: 2 }` or \
             `grasp: { until: { signal: middle.theta3_deg, below: -30 }, within_s: 3 }`",
        )),
    }
}

fn release(s: &raw::RawRelease, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Release {
        speed_mm_s: servo_speed(&s.speed_mm_s, 20.0, at)?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

fn retract(s: &raw::RawRetract, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Retract {
        depth_mm: match &s.depth_mm {
            None => 0.0,
            Some(d) => bounded(
                d,
                &at.key("depth_mm"),
                0.0,
                limits::MAX_DEPTH_MM,
                "a depth past the vent in mm, 0 (clear) to 250",
            )?,
        },
        speed_mm_s: stage_speed(&s.speed_mm_s, at)?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

fn expect(s: &raw::RawExpect, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Expect {
        expect: signal_condition(&s.signal, s.condition_keys(), at)?,
        within: duration(&s.within_s, &at.key("within_s"))?,
    })
}

fn hold(s: &raw::RawHold, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Hold {
        hold: signal_condition(&s.signal, s.condition_keys(), at)?,
        duration: duration(&s.for_s, &at.key("for_s"))?,
    })
}

fn wait(s: &raw::RawWait, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Wait {
        duration: duration(&s.for_s, &at.key("for_s"))?,
    })
}

fn expect_fault(s: &raw::RawExpectFault, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::ExpectFault {
        board: s.board.0,
        code: s.code.0,
        within: duration(&s.within_s, &at.key("within_s"))?,
    })
}

/// The signal of a mapping and the condition its `keys` give on it.
fn signal_condition(
    sig: &Sp<raw::SignalName>,
    keys: ConditionKeys<'_>,
    at: At<'_>,
) -> V<SignalCondition> {
    let signal = signal(sig, &at.key("signal"))?;
    let condition = condition(keys, at.loc, at.path, signal)?;
    Ok(SignalCondition { signal, condition })
}

/// A stage speed (`insert`, `retract`), 120 mm/s when not given.
fn stage_speed(v: &Option<Sp<f64>>, at: At<'_>) -> V<f64> {
    let max = limits::MAX_STAGE_SPEED_MM_S;
    speed(v, &at.key("speed_mm_s"), 120.0, max, "mm/s")
}

/// A tendon speed (`grasp`, `release`), `default` when not given.
fn servo_speed(v: &Option<Sp<f64>>, default: f64, at: At<'_>) -> V<f64> {
    let max = limits::MAX_SERVO_SPEED_MM_S;
    speed(v, &at.key("speed_mm_s"), default, max, "mm/s")
}

/// A motion step's deadline: `within_s`, or `None` with `no_wait: true` — exactly one of them.
fn motion_deadline(
    within: &Option<Sp<f64>>,
    no_wait: &Option<Sp<bool>>,
    at: At<'_>,
) -> V<Option<DurationNs>> {
    let no_wait_set = no_wait.as_ref().is_some_and(|n| n.value);
    match (within, no_wait_set) {
        (Some(w), false) => Ok(Some(duration(w, &at.key("within_s"))?)),
        (None, true) => Ok(None),
        (Some(w), true) => Err(invalid(
            w.loc,
            &at.key("within_s"),
            "`within_s` has no meaning with `no_wait: true`".to_owned(),
            "a `no_wait` motion is started and not waited for; drop `within_s`",
        )),
        (None, false) => Err(issue(
            ErrorKind::MissingKey,
            no_wait.as_ref().map_or(at.loc, |n| n.loc),
            at.path,
            "missing key `within_s`".to_owned(),
            Some(
                "give the motion a deadline, e.g. `within_s: 2`, or start it without waiting \
                 with `no_wait: true`"
                    .to_owned(),
            ),
        )),
    }
}
