//! Steps: [`step`] merges a step's check overrides and dispatches to one function per step
//! kind, which checks the step's keys and converts them to the [`StepKind`] the runner plays.

use hil_time::DurationNs;
use serde_saphyr::Location;

use super::condition::condition;
use super::values::{count, duration, signal, speed, within};
use super::{ErrorKind, Issue, V, checks, faults, invalid, issue, join};
use crate::scenario::bounds;
use crate::scenario::params::Checks;
use crate::scenario::raw::{self, ConditionKeys, RawStep, Sp};
use crate::scenario::steps::{GraspTarget, Step, StepKind};
use crate::scenario::text;
use crate::scenario::vocab::SignalCondition;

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

/// What surrounds a step: the checks in force there and the `repeat` iterations it is in
/// (`cycle 3/5`; empty at the top level).
#[derive(Clone, Copy)]
pub(super) struct Around<'a> {
    pub checks: &'a Checks,
    pub loops: &'a str,
    /// The file the steps are in, and the sequence files that led to it.
    pub files: &'a super::sequence::Files,
}

/// The steps `raw` at key path `path` (`steps`, `steps[2].repeat.steps`), validated into
/// `out` in playing order, each `repeat` unrolled.
pub(super) fn expand(
    raw: &Sp<Vec<Sp<RawStep>>>,
    path: &str,
    around: Around<'_>,
    out: &mut Vec<Step>,
) -> V<()> {
    for (i, s) in raw.value.iter().enumerate() {
        let at = format!("{path}[{i}]");
        if let RawStep::Repeat(r) = &s.value {
            repeat(r, &join(&at, "repeat"), around, out)?;
            continue;
        }
        if let RawStep::Use(u) = &s.value {
            super::sequence::use_steps(u, s.loc, &join(&at, "use"), around, out)?;
            continue;
        }
        if out.len() >= bounds::MAX_STEPS {
            return Err(too_many_steps(s.loc, &at));
        }
        let step = step(s, &at, out, around)?;
        out.push(step);
    }
    Ok(())
}

fn too_many_steps(loc: Location, path: &str) -> Issue {
    issue(
        ErrorKind::TooLarge,
        loc,
        path,
        format!(
            "the scenario expands to more than {} steps (`repeat`s unrolled)",
            bounds::MAX_STEPS
        ),
        Some("run fewer iterations, or split the soak into several scenarios".to_owned()),
    )
}

/// A `repeat`: its steps validated once per iteration, each labelled with the iteration.
fn repeat(r: &raw::RawRepeat, path: &str, around: Around<'_>, out: &mut Vec<Step>) -> V<()> {
    let times = count(&r.times, &join(path, "times"), &bounds::repeat_times())?;
    let name = match &r.name {
        Some(n) => step_name(n, &join(path, "name"))?,
        None => "repeat".to_owned(),
    };
    let checks = match &r.checks {
        Some(o) => checks::apply(around.checks, o, &join(path, "checks"))?,
        None => around.checks.clone(),
    };
    if r.steps.value.is_empty() {
        return Err(issue(
            ErrorKind::EmptySteps,
            r.steps.loc,
            &join(path, "steps"),
            "a `repeat` needs at least one step".to_owned(),
            Some("list the steps of one iteration under `steps:`, or drop the `repeat`".to_owned()),
        ));
    }
    let steps_path = join(path, "steps");
    for it in 1..=times {
        let here = format!("{name} {it}/{times}");
        let loops = if around.loops.is_empty() {
            here
        } else {
            format!("{}, {here}", around.loops)
        };
        let inner = Around {
            checks: &checks,
            loops: &loops,
            files: around.files,
        };
        expand(&r.steps, &steps_path, inner, out)?;
    }
    Ok(())
}

/// A step's or a loop's `name:` ([`text::step_name_problem`]).
pub(super) fn step_name(v: &Sp<String>, path: &str) -> V<String> {
    match text::step_name_problem(&v.value) {
        None => Ok(v.value.clone()),
        Some(problem) => Err(issue(
            ErrorKind::InvalidText,
            v.loc,
            path,
            format!("{problem}: `{}`", text::shown(&v.value)),
            Some(
                "name a step with a few words on one line, e.g. `name: pull out`; reports \
                 quote it"
                    .to_owned(),
            ),
        )),
    }
}

/// The step at key path `at` (`steps[3]`), played after `before`, with the checks around it
/// and its own overrides.
fn step(raw: &Sp<RawStep>, at: &str, before: &[Step], around: Around<'_>) -> V<Step> {
    let (kind_name, overrides, name) = name_and_checks(&raw.value);
    let path = join(at, kind_name);
    let at = At {
        loc: raw.loc,
        path: &path,
    };
    let name = match name {
        Some(n) => Some(step_name(n, &at.key("name"))?),
        None => None,
    };
    let mut checks = match overrides {
        Some(o) => checks::apply(around.checks, o, &at.key("checks"))?,
        None => around.checks.clone(),
    };
    checks.grip.releasing = matches!(raw.value, RawStep::Release(_));
    let kind = match &raw.value {
        RawStep::Enable(s) => enable(s, at),
        RawStep::Insert(s) => insert(s, at),
        RawStep::Rotate(s) => rotate(s, at),
        RawStep::Grasp(s) => grasp(s, at, &checks),
        RawStep::Release(s) => release(s, at),
        RawStep::Retract(s) => retract(s, at),
        RawStep::Expect(s) => expect(s, at),
        RawStep::Hold(s) => hold(s, at),
        RawStep::Wait(s) => wait(s, at),
        RawStep::Estop(_) => Ok(StepKind::EStop),
        RawStep::Inject(s) => faults::inject(s, at.path).map(|fault| StepKind::Inject { fault }),
        RawStep::ExpectFault(s) => expect_fault(s, at),
        RawStep::ClearFault(s) => {
            faults::clear(s, at.path, before).map(|fault| StepKind::ClearFault { fault })
        }
        RawStep::Repeat(_) | RawStep::Use(_) => unreachable_repeat(at),
    }?;
    let label = match (&name, around.loops.is_empty()) {
        (Some(n), true) => format!("\"{n}\""),
        (Some(n), false) => format!("\"{n}\", {}", around.loops),
        (None, _) => around.loops.to_owned(),
    };
    Ok(Step {
        index: before.len(),
        line: raw.loc.line(),
        name,
        label,
        kind,
        checks,
    })
}

/// `expand` unrolls every `repeat` and `use` before a step is validated.
fn unreachable_repeat(at: At<'_>) -> V<StepKind> {
    Err(issue(
        ErrorKind::InvalidValue,
        at.loc,
        at.path,
        "internal: a `repeat` reached the step validator".to_owned(),
        Some("report this as a bug".to_owned()),
    ))
}

/// The step's key, its check overrides and its name.
fn name_and_checks(raw: &RawStep) -> (&'static str, &Option<raw::RawChecks>, Option<&Sp<String>>) {
    match raw {
        RawStep::Enable(s) => ("enable", &s.checks, s.name.as_ref()),
        RawStep::Insert(s) => ("insert", &s.checks, s.name.as_ref()),
        RawStep::Rotate(s) => ("rotate", &s.checks, s.name.as_ref()),
        RawStep::Grasp(s) => ("grasp", &s.checks, s.name.as_ref()),
        RawStep::Release(s) => ("release", &s.checks, s.name.as_ref()),
        RawStep::Retract(s) => ("retract", &s.checks, s.name.as_ref()),
        RawStep::Expect(s) => ("expect", &s.checks, s.name.as_ref()),
        RawStep::Hold(s) => ("hold", &s.checks, s.name.as_ref()),
        RawStep::Wait(s) => ("wait", &s.checks, s.name.as_ref()),
        RawStep::Estop(s) => ("estop", &s.checks, s.name.as_ref()),
        RawStep::Inject(s) => ("inject", &s.checks, s.name.as_ref()),
        RawStep::ExpectFault(s) => ("expect_fault", &s.checks, s.name.as_ref()),
        RawStep::ClearFault(s) => ("clear_fault", &s.checks, s.name.as_ref()),
        RawStep::Repeat(s) => ("repeat", &s.checks, s.name.as_ref()),
        RawStep::Use(s) => ("use", &None, s.parts().2),
    }
}

fn enable(s: &raw::RawEnable, at: At<'_>) -> V<StepKind> {
    let (servo, gear, stage) = (
        s.servo.unwrap_or(true),
        s.gear.unwrap_or(true),
        s.stage.unwrap_or(true),
    );
    if !(servo || gear || stage) {
        return Err(issue(
            ErrorKind::Contradiction,
            at.loc,
            at.path,
            "this `enable` enables no drive".to_owned(),
            Some(
                "leave out the drives to enable (`enable: {}` enables all), or drop the step"
                    .to_owned(),
            ),
        ));
    }
    Ok(StepKind::Enable {
        servo,
        gear,
        stage,
        within: match &s.within_s {
            Some(w) => duration(w, &at.key("within_s"))?,
            None => DurationNs::from_ms(1000),
        },
    })
}

fn insert(s: &raw::RawInsert, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Insert {
        depth_mm: within(&s.depth_mm, &at.key("depth_mm"), &bounds::insert_depth())?,
        speed_mm_s: stage_speed(&s.speed_mm_s, at)?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

fn rotate(s: &raw::RawRotate, at: At<'_>) -> V<StepKind> {
    let path = at.key("speed_deg_s");
    Ok(StepKind::Rotate {
        theta1_deg: within(
            &s.theta1_deg,
            &at.key("theta1_deg"),
            &bounds::rotate_theta1(),
        )?,
        speed_deg_s: speed(&s.speed_deg_s, &path, 90.0, &bounds::rotate_speed())?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

fn grasp(s: &raw::RawGrasp, at: At<'_>, checks: &Checks) -> V<StepKind> {
    let target = grasp_target(s, at)?;
    // A grasp `until` always waits for its condition: `no_wait` would be ignored.
    if let (GraspTarget::Until(_), Some(n)) = (&target, &s.no_wait)
        && n.value
    {
        return Err(issue(
            ErrorKind::Contradiction,
            n.loc,
            &at.key("no_wait"),
            "a grasp `until` always waits for its condition; `no_wait` would be ignored".to_owned(),
            Some(
                "drop `no_wait` and give `within_s`, or grasp to a `stroke_mm` with \
                 `no_wait: true`"
                    .to_owned(),
            ),
        ));
    }
    let within = motion_deadline(&s.within_s, &s.no_wait, at)?;
    if let GraspTarget::Until(_) = target {
        until_reach(checks, s, at)?;
    }
    Ok(StepKind::Grasp {
        target,
        speed_mm_s: servo_speed(&s.speed_mm_s, 15.0, at)?,
        within,
    })
}

/// A grasp `until` reels towards the stroke bound in force (`checks.stroke.max_mm`): that
/// target must be one the servo command can carry.
fn until_reach(checks: &Checks, s: &raw::RawGrasp, at: At<'_>) -> V<()> {
    let hi = checks.stroke.range_mm.hi;
    let b = bounds::grasp_stroke();
    if b.contains(hi) || hi > b.hi {
        return Ok(());
    }
    let loc = s.until.as_ref().map_or(at.loc, |u| u.loc);
    Err(issue(
        ErrorKind::Contradiction,
        loc,
        &at.key("until"),
        format!(
            "a grasp `until` reels towards the stroke bound in force (max_mm {hi}), which is \
             outside the servo's command range {}",
            b.interval()
        ),
        Some("raise `checks.stroke.max_mm` for this step, or grasp to a `stroke_mm`".to_owned()),
    ))
}

/// Exactly one of `stroke_mm` and `until`.
fn grasp_target(s: &raw::RawGrasp, at: At<'_>) -> V<GraspTarget> {
    match (&s.stroke_mm, &s.until) {
        (Some(st), None) => Ok(GraspTarget::Stroke {
            stroke_mm: within(st, &at.key("stroke_mm"), &bounds::grasp_stroke())?,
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
        _ => Err(issue(
            ErrorKind::Contradiction,
            at.loc,
            at.path,
            "a grasp needs exactly one of `stroke_mm` and `until`".to_owned(),
            Some(
                "e.g. `grasp: { stroke_mm: 7.5, within_s: 2 }` or \
                 `grasp: { until: { signal: middle.theta3_deg, below: -30 }, within_s: 3 }`"
                    .to_owned(),
            ),
        )),
    }
}

fn release(s: &raw::RawRelease, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Release {
        to_stroke_mm: match &s.to_stroke_mm {
            None => 0.0,
            Some(v) => within(v, &at.key("to_stroke_mm"), &bounds::release_stroke())?,
        },
        speed_mm_s: servo_speed(&s.speed_mm_s, 20.0, at)?,
        within: motion_deadline(&s.within_s, &s.no_wait, at)?,
    })
}

fn retract(s: &raw::RawRetract, at: At<'_>) -> V<StepKind> {
    Ok(StepKind::Retract {
        depth_mm: match &s.depth_mm {
            None => 0.0,
            Some(d) => within(d, &at.key("depth_mm"), &bounds::retract_depth())?,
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
        code: checks::fault_code(&s.code, &at.key("code"))?,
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
    speed(v, &at.key("speed_mm_s"), 120.0, &bounds::stage_speed())
}

/// A tendon speed (`grasp`, `release`), `default` when not given.
fn servo_speed(v: &Option<Sp<f64>>, default: f64, at: At<'_>) -> V<f64> {
    speed(v, &at.key("speed_mm_s"), default, &bounds::servo_speed())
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
