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
mod faults;
mod steps;
mod values;

use hil_time::DurationNs;
use serde_saphyr::Location;

use super::error::ErrorKind;
use super::params::Checks;
use super::raw::{self, Sp};
use super::steps::{DEFAULT_TIMEOUT_S, ExpectedFailure, STEP_KINDS, Scenario, Step, StepKind};
use values::signal;

/// A validation failure before it is given its file and source text.
#[derive(Debug, Clone)]
pub(crate) struct Issue {
    pub kind: ErrorKind,
    pub loc: Location,
    pub path: String,
    pub message: String,
    pub help: Option<String>,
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
    let name = text(&raw.name, "name")?;
    let description = text(&raw.description, "description")?;
    let timeout = match &raw.timeout_s {
        Some(t) => values::timeout(t, "timeout_s")?,
        None => DurationNs::from_secs_f64(DEFAULT_TIMEOUT_S),
    };
    let checks = checks::apply(&Checks::default(), &raw.checks, "checks")?;
    let steps = all_steps(&raw.steps, &checks)?;
    let expected_failure = match &raw.expected_failure {
        None => None,
        Some(f) => Some(expected_failure(&f.value, &checks)?),
    };
    fits_timeout(&steps, timeout, raw.timeout_s.as_ref())?;
    Ok(Scenario {
        name,
        description,
        source: source.to_owned(),
        text: String::new(),
        carcass: raw.carcass.value,
        seed: raw.seed,
        timeout,
        checks,
        steps,
        expected_failure,
    })
}

/// A text field, trimmed, that must not be empty.
fn text(v: &Sp<String>, key: &str) -> V<String> {
    let t = v.value.trim();
    if t.is_empty() {
        Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            key,
            format!("`{key}` is empty"),
            Some(format!("write a {key} for reports")),
        ))
    } else {
        Ok(t.to_owned())
    }
}

/// Every step, each with the whole-run `checks` and its own overrides; at least one.
fn all_steps(raw: &Sp<Vec<Sp<raw::RawStep>>>, checks: &Checks) -> V<Vec<Step>> {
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
    raw.value
        .iter()
        .enumerate()
        .map(|(i, s)| steps::step(s, i, checks))
        .collect()
}

/// The expected failure, whose check must be enabled.
fn expected_failure(raw: &raw::RawExpectedFailure, checks: &Checks) -> V<ExpectedFailure> {
    let check = raw.check.value;
    if !checks.is_enabled(check) {
        return Err(issue(
            ErrorKind::InvalidValue,
            raw.check.loc,
            "expected_failure.check",
            format!(
                "the expected failure names check `{}`, which is disabled",
                check.name()
            ),
            Some(format!(
                "enable `checks.{}` or expect another check",
                check.name()
            )),
        ));
    }
    let signal = match &raw.signal {
        None => None,
        Some(s) => Some(signal(s, "expected_failure.signal")?),
    };
    Ok(ExpectedFailure { check, signal })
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
