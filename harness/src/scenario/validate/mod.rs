//! Validation: [`raw`] types in, the model out ([`Scenario`]), or the first [`Issue`] found,
//! with its location and key path. Units are converted (durations to integer nanoseconds),
//! signals parsed, check defaults filled in and merged per step, and every bound checked
//! against what the machine can physically do.
//!
//! - [`values`]: numbers, durations, ranges, speeds and signal names;
//! - [`checks`]: check overrides, at the top level and per step;
//! - [`condition`]: the condition of an `expect`, a `hold` or a grasp's `until`;
//! - [`steps`]: one function per step kind, and motion deadlines;
//! - [`faults`]: the fault an `inject` step names, and its parameters;
//! - this module: the scenario as a whole.

mod checks;
mod condition;
mod conformance;
mod faults;
mod sequence;
mod steps;
mod values;

use hil_time::DurationNs;
use serde_saphyr::Location;

use super::bounds;
use super::error::ErrorKind;
use super::params::Checks;
use super::raw::{self, CheckName, Sp};
use super::steps::{
    Carcass, DEFAULT_TIMEOUT_S, ExpectedFailure, STEP_KINDS, Scenario, Step, StepKind,
};
use super::text;
use super::vocab::Signal;
use values::signal;

/// A validation failure before it is given its file and source text.
#[derive(Debug)]
pub(crate) struct Issue {
    pub kind: ErrorKind,
    pub loc: Location,
    pub path: String,
    pub message: String,
    pub help: Option<String>,
    /// An error in another file (a sequence the scenario `use`s), already complete.
    pub foreign: Option<Box<super::ScenarioError>>,
}

/// A validated value, or the issue that stopped validation.
type V<T> = Result<T, Issue>;

fn issue(
    kind: ErrorKind,
    loc: Location,
    path: &str,
    message: String,
    help: Option<String>,
) -> Issue {
    Issue {
        kind,
        loc,
        path: path.to_owned(),
        message,
        help,
        foreign: None,
    }
}

/// An [`ErrorKind::InvalidValue`] issue with the hint `help`.
fn invalid(loc: Location, path: &str, message: String, help: &str) -> Issue {
    issue(
        ErrorKind::InvalidValue,
        loc,
        path,
        message,
        Some(help.to_owned()),
    )
}

/// The key path `path.key` (just `key` at the root).
fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

/// The validated scenario of `raw`, read from `source`; its `text` is left empty.
pub(crate) fn validate(raw: &raw::RawScenario, source: &str) -> V<Scenario> {
    let files = sequence::Files::new(source);
    let name = name(&raw.name)?;
    let description = description(&raw.description)?;
    let timeout = match &raw.timeout_s {
        Some(t) => values::timeout(t, "timeout_s")?,
        None => DurationNs::from_secs_f64(DEFAULT_TIMEOUT_S),
    };
    let checks = checks::apply(&Checks::default(), &raw.checks, "checks")?;
    let steps = all_steps(&raw.steps, &checks, &files)?;
    let expected_failure = match &raw.expected_failure {
        None => None,
        Some(f) => Some(expected_failure(f, &checks, &steps)?),
    };
    fits_timeout(&steps, timeout, raw.timeout_s.as_ref())?;
    Ok(Scenario {
        name,
        description,
        source: source.to_owned(),
        text: String::new(),
        carcass: carcass(&raw.carcass.value)?,
        twin: twin_values(raw.twin.as_ref())?,
        seed: raw.seed,
        timeout,
        checks,
        steps,
        expected_failure,
        conformance: conformance::conformance(raw.conformance.as_ref())?,
    })
}

/// The carcass: a preset as it is, or with its variations, the viscera's scale in bounds.
fn carcass(raw: &raw::RawCarcass) -> V<Carcass> {
    Ok(match raw {
        raw::RawCarcass::Preset(p) => Carcass::preset(p.0),
        raw::RawCarcass::Map(m) => Carcass {
            preset: m.preset.0,
            viscera_scale: match &m.viscera_scale {
                Some(v) => values::within(v, "carcass.viscera_scale", &bounds::viscera_scale())?,
                None => 1.0,
            },
            empty: m.empty.unwrap_or(false),
        },
    })
}

/// The `twin:` values: each path one of the twin's (checked by setting it on the defaults),
/// not in the carcass section, and a number or a flag.
fn twin_values(
    raw: Option<&Sp<std::collections::BTreeMap<String, Sp<raw::RawParamValue>>>>,
) -> V<Vec<(String, twin::model::ConfigValue)>> {
    use twin::model::{ConfigValue, TwinConfig};
    let Some(raw) = raw else {
        return Ok(Vec::new());
    };
    let defaults = TwinConfig::default();
    let mut out = Vec::new();
    for (path, v) in &raw.value {
        let at = format!("twin.{path}");
        // Inside a map the values keep no position of their own: point at the map.
        let loc = if v.loc == Location::UNKNOWN {
            raw.loc
        } else {
            v.loc
        };
        if path == "carcass" || path.starts_with("carcass.") {
            return Err(invalid(
                loc,
                &at,
                format!("`{path}` is the carcass, which `carcass:` sets"),
                "give the preset, `viscera_scale` or `empty` under `carcass:`",
            ));
        }
        let value = match v.value {
            raw::RawParamValue::Number(x) => ConfigValue::Number(x),
            raw::RawParamValue::Flag(b) => ConfigValue::Bool(b),
            raw::RawParamValue::Name(ref n) => {
                return Err(invalid(
                    loc,
                    &at,
                    format!("`{}` is not a number or a flag", text::shown(n)),
                    "the twin's parameters are numbers (`120`) or flags (`false`)",
                ));
            }
        };
        if let Err(e) = defaults.with_path(path, value) {
            return Err(invalid(
                loc,
                &at,
                e.to_string(),
                "list the twin's parameters with `harness sweep --paths`",
            ));
        }
        out.push((path.clone(), value));
    }
    Ok(out)
}

/// The scenario's name, which must match [`text::NAME_PATTERN`] as written.
fn name(v: &Sp<String>) -> V<String> {
    match text::name_problem(&v.value) {
        None => Ok(v.value.clone()),
        Some(problem) => Err(issue(
            ErrorKind::InvalidText,
            v.loc,
            "name",
            format!("{problem}: `{}`", text::shown(&v.value)),
            Some(format!(
                "a name is 1 to {} lowercase letters, digits, `.`, `_` or `-`, starting and \
                 ending with a letter or digit (it names the recording's files), e.g. `full-cycle`",
                text::NAME_MAX_CHARS
            )),
        )),
    }
}

/// The description, trimmed, on one line of text.
fn description(v: &Sp<String>) -> V<String> {
    text::description(&v.value)
        .map(str::to_owned)
        .map_err(|problem| {
            issue(
            ErrorKind::InvalidText,
            v.loc,
            "description",
            problem,
            Some(
                "write what the scenario proves as one paragraph of text (a folded `>` block is \
                 fine); reports repeat it, so it cannot hold control characters or line breaks"
                    .to_owned(),
            ),
        )
        })
}

/// Every step, each with the whole-run `checks` and its own overrides; at least one.
fn all_steps(
    raw: &Sp<Vec<Sp<raw::RawStep>>>,
    checks: &Checks,
    files: &sequence::Files,
) -> V<Vec<Step>> {
    if raw.value.is_empty() {
        return Err(issue(
            ErrorKind::EmptySteps,
            raw.loc,
            "steps",
            "a scenario needs at least one step".to_owned(),
            Some(format!(
                "add steps such as `- enable: {{}}` or `- insert: {{ depth_mm: 180, within_s: 3 }}`; \
                 step kinds are: {}",
                STEP_KINDS.join(", ")
            )),
        ));
    }
    let mut out = Vec::new();
    let around = steps::Around {
        checks,
        loops: "",
        files,
    };
    steps::expand(raw, "steps", around, &mut out)?;
    Ok(out)
}

/// The expected failure: one check (`check`) or several (`checks`), each enabled somewhere
/// (for the whole run, which is in force after the last step, or in a step); its signal one
/// its single check can report; its step the name of a step.
fn expected_failure(
    raw: &Sp<raw::RawExpectedFailure>,
    checks: &Checks,
    steps: &[Step],
) -> V<ExpectedFailure> {
    let path = "expected_failure";
    let named: Vec<&Sp<CheckName>> = match (&raw.value.check, &raw.value.checks) {
        (Some(c), None) => vec![c],
        (None, Some(list)) if !list.value.is_empty() => list.value.iter().collect(),
        (None, Some(list)) => {
            return Err(issue(
                ErrorKind::Contradiction,
                list.loc,
                "expected_failure.checks",
                "`checks` lists no check".to_owned(),
                Some("name at least one check, e.g. `checks: [grip]`".to_owned()),
            ));
        }
        (c, _) => {
            return Err(issue(
                ErrorKind::Contradiction,
                c.as_ref().map_or(raw.loc, |c| c.loc),
                path,
                "an expected failure needs exactly one of `check` and `checks`".to_owned(),
                Some(
                    "e.g. `expected_failure: { check: grip }` or \
                     `expected_failure: { checks: [grip, interference], step: pull out }`"
                        .to_owned(),
                ),
            ));
        }
    };
    let mut list = Vec::new();
    for c in named {
        if list.contains(&c.value) {
            return Err(issue(
                ErrorKind::Contradiction,
                c.loc,
                "expected_failure.checks",
                format!("check `{}` is named twice", c.value.name()),
                Some("name each check once".to_owned()),
            ));
        }
        enabled_somewhere(c, checks, steps)?;
        list.push(c.value);
    }
    let signal = match &raw.value.signal {
        None => None,
        Some(s) if list.len() > 1 => {
            return Err(issue(
                ErrorKind::Contradiction,
                s.loc,
                "expected_failure.signal",
                "`signal` needs a single expected check, and `checks` names several".to_owned(),
                Some("use `check:` with `signal:`, or drop `signal`".to_owned()),
            ));
        }
        Some(s) => Some(reported_signal(list[0], s)?),
    };
    let step = match &raw.value.step {
        None => None,
        Some(s) => Some(named_step(s, steps)?),
    };
    Ok(ExpectedFailure {
        checks: list,
        signal,
        step,
    })
}

/// A check an expected failure names must be able to fail: enabled for the run or a step.
fn enabled_somewhere(c: &Sp<CheckName>, checks: &Checks, steps: &[Step]) -> V<()> {
    let check = c.value;
    if checks.is_enabled(check) || steps.iter().any(|s| s.checks.is_enabled(check)) {
        return Ok(());
    }
    let name = check.name();
    Err(issue(
        ErrorKind::Contradiction,
        c.loc,
        "expected_failure.check",
        format!(
            "the expected failure names check `{name}`, which is disabled for the whole run \
             and in every step"
        ),
        Some(format!(
            "enable `checks.{name}` for the whole run or in the step that should fail, or \
             expect another check"
        )),
    ))
}

/// `expected_failure.step`: the `name:` of a step.
fn named_step(s: &Sp<String>, steps: &[Step]) -> V<String> {
    let want = s.value.trim();
    if steps.iter().any(|st| st.name.as_deref() == Some(want)) {
        return Ok(want.to_owned());
    }
    let mut names: Vec<&str> = steps.iter().filter_map(|st| st.name.as_deref()).collect();
    names.dedup();
    let help = if names.is_empty() {
        "no step has a `name:`; give the step that should fail one, e.g. \
         `- grasp: { name: pull out, … }`"
            .to_owned()
    } else {
        let shown: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
        format!("the named steps are {}", shown.join(", "))
    };
    Err(issue(
        ErrorKind::Contradiction,
        s.loc,
        "expected_failure.step",
        format!("no step is named `{}`", text::shown(want)),
        Some(help),
    ))
}

/// The signal of an expected failure, which its check must be able to report.
fn reported_signal(check: CheckName, s: &Sp<raw::SignalName>) -> V<Signal> {
    let path = "expected_failure.signal";
    let sig = signal(s, path)?;
    let reported: Vec<Signal> = check.reported_signals().collect();
    if reported.contains(&sig) {
        return Ok(sig);
    }
    let help = if reported.is_empty() {
        format!(
            "`{}` does not name a signal in its violations (a step fails by its own \
             message, the bus checks name messages and counters): drop `signal`",
            check.name()
        )
    } else {
        let names: Vec<String> = reported.iter().map(|r| format!("`{r}`")).collect();
        format!("`{}` reports {}", check.name(), names.join(", "))
    };
    Err(issue(
        ErrorKind::Contradiction,
        s.loc,
        path,
        format!("check `{}` never reports signal `{sig}`", check.name()),
        Some(help),
    ))
}
/// The waits and holds alone must fit in the whole-run timeout.
fn fits_timeout(steps: &[Step], timeout: DurationNs, timeout_s: Option<&Sp<f64>>) -> V<()> {
    let total: DurationNs = steps
        .iter()
        .filter(|s| matches!(s.kind, StepKind::Wait { .. } | StepKind::Hold { .. }))
        .filter_map(|s| s.kind.duration())
        .sum();
    if total <= timeout {
        return Ok(());
    }
    Err(issue(
        ErrorKind::InvalidValue,
        timeout_s.map_or(Location::UNKNOWN, |t| t.loc),
        "timeout_s",
        format!(
            "the waits and holds alone take {:.3} s, longer than the {:.3} s timeout",
            total.as_secs_f64(),
            timeout.as_secs_f64()
        ),
        Some("raise `timeout_s` or shorten the steps".to_owned()),
    ))
}
