//! What became of a scenario: the report of a run, and the verdict — from the checks and
//! the steps, against what a negative scenario expects to fail.

use hil_time::{DurationNs, TimeNs};

use crate::checks::{BusCounters, CheckOutcome, Quantity, Violation};
use crate::scenario::model::{ExpectedFailure, Scenario};
use crate::scenario::raw::CheckName;

/// What became of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every check and step passed.
    Passed,
    /// A check or step failed.
    Failed,
    /// A negative scenario failed for its stated reason.
    ExpectedFailure,
    /// A negative scenario passed: the harness did not see what it should have.
    UnexpectedPass,
    /// A negative scenario failed, but not for its stated reason.
    WrongFailure,
}

impl Outcome {
    /// Whether this counts as success for the suite.
    pub fn ok(self) -> bool {
        matches!(self, Self::Passed | Self::ExpectedFailure)
    }

    /// The five-letter label a run or an offline check prints.
    pub fn label(self) -> &'static str {
        match self {
            Self::Passed => "PASS ",
            Self::Failed | Self::WrongFailure => "FAIL ",
            Self::ExpectedFailure => "XFAIL",
            Self::UnexpectedPass => "XPASS",
        }
    }
}

/// One step's result.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Index in the scenario.
    pub index: usize,
    /// Line in the scenario file.
    pub line: u64,
    /// Step kind, as in the file.
    pub kind: &'static str,
    /// When it started.
    pub start: TimeNs,
    /// When it ended.
    pub end: TimeNs,
    /// `None` if it passed, else why not.
    pub failure: Option<String>,
}

/// The result of one scenario run.
#[derive(Debug, Clone)]
pub struct ScenarioReport {
    /// Scenario name.
    pub name: String,
    /// Seed of the twin.
    pub seed: u64,
    /// The verdict.
    pub outcome: Outcome,
    /// Why, in one line (first failure, or the expected failure seen).
    pub summary: String,
    /// Each check's verdict.
    pub checks: Vec<CheckOutcome>,
    /// Each step's result (steps after an abort are missing).
    pub steps: Vec<StepReport>,
    /// Run time on the target's clock.
    pub sim: DurationNs,
    /// Wall-clock time.
    pub wall_s: f64,
    /// What the bus carried.
    pub counters: BusCounters,
    /// Why the run was aborted, if it was.
    pub aborted: Option<String>,
    /// The MCAP recording, when recording.
    pub recording: Option<String>,
}

impl ScenarioReport {
    /// Simulated time per wall time.
    pub fn real_time_factor(&self) -> f64 {
        self.sim.as_secs_f64() / self.wall_s.max(1e-9)
    }

    /// The first failed step, if one failed.
    pub fn failed_step(&self) -> Option<&StepReport> {
        self.steps.iter().find(|s| s.failure.is_some())
    }
}

/// How the steps went, for the verdict.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepsSeen<'a> {
    /// The steps that ran.
    pub steps: &'a [StepReport],
    /// A step failed, or the run was aborted without a failed check.
    pub failed: bool,
    /// Why the run was aborted, if it was.
    pub aborted: Option<&'a str>,
}

/// The scenario's outcome from its whole-run checks alone (no steps ran), as for a log
/// checked offline: a negative scenario passes when its expected check failed.
pub fn checks_outcome(scenario: &Scenario, checks: &[CheckOutcome]) -> (Outcome, String) {
    verdict(scenario, checks, StepsSeen::default())
}

/// The outcome and its one-line summary.
pub fn verdict(scenario: &Scenario, checks: &[CheckOutcome], run: StepsSeen) -> (Outcome, String) {
    let failed = checks.iter().any(CheckOutcome::failed) || run.failed;
    let first = || first_failure(checks, run).unwrap_or_default();
    match (&scenario.expected_failure, failed) {
        (None, false) => (Outcome::Passed, passed(checks)),
        (None, true) => (Outcome::Failed, first()),
        (Some(ex), false) => (
            Outcome::UnexpectedPass,
            format!(
                "expected `{}` to fail, but every check passed",
                ex.check.name()
            ),
        ),
        (Some(ex), true) => expected(ex, checks, run.failed, first),
    }
}

/// The summary of a pass: every check passed, those that could not see their data named.
fn passed(checks: &[CheckOutcome]) -> String {
    let unseen: Vec<&str> = checks
        .iter()
        .filter(|c| c.not_evaluated.is_some())
        .map(|c| c.check.name())
        .collect();
    if unseen.is_empty() {
        "all checks passed".into()
    } else {
        format!(
            "all checks evaluated passed; not evaluated (no ground truth): {}",
            unseen.join(", ")
        )
    }
}

/// A negative scenario that failed: for its stated reason, or another.
fn expected(
    ex: &ExpectedFailure,
    checks: &[CheckOutcome],
    step_failed: bool,
    first: impl Fn() -> String,
) -> (Outcome, String) {
    let hit = checks
        .iter()
        .find(|c| c.failed() && c.check == ex.check)
        .map(|c| c.first.as_ref());
    let signal_ok = |v: Option<&Violation>| {
        ex.signal
            .is_none_or(|s| v.is_some_and(|v| v.signal == Quantity::Signal(s)))
    };
    match hit {
        Some(v) if signal_ok(v) => (
            Outcome::ExpectedFailure,
            format!(
                "failed as expected: {}",
                v.map_or(String::new(), Violation::to_string)
            ),
        ),
        _ if ex.check == CheckName::Step && step_failed => (
            Outcome::ExpectedFailure,
            format!("failed as expected: {}", first()),
        ),
        _ => (
            Outcome::WrongFailure,
            format!("expected `{}` to fail, but: {}", ex.check.name(), first()),
        ),
    }
}

/// The first failure in words: a failed check, else a failed step, else the abort.
fn first_failure(checks: &[CheckOutcome], run: StepsSeen) -> Option<String> {
    if let Some(c) = checks.iter().find(|c| c.failed()) {
        return Some(match &c.first {
            Some(v) => format!(
                "{}{}: {v}",
                c.check.name(),
                if c.truth { " (ground truth)" } else { "" }
            ),
            None => c.check.name().to_string(),
        });
    }
    if let Some(s) = run.steps.iter().find(|s| s.failure.is_some()) {
        return Some(format!(
            "step {} {} (line {}): {}",
            s.index,
            s.kind,
            s.line,
            s.failure.as_deref().unwrap_or_default()
        ));
    }
    run.aborted.map(str::to_string)
}
