//! What became of a scenario: the report of a run, and the verdict — from the checks and
//! the steps, against what a negative scenario expects to fail.

use hil_time::{DurationNs, TimeNs};

use crate::checks::{BusCounters, CheckOutcome, Quantity};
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
    /// Index in the scenario, in playing order (`repeat`s unrolled).
    pub index: usize,
    /// Line in the scenario file.
    pub line: u64,
    /// The step's `name:`, if it has one.
    pub name: Option<String>,
    /// Its name and `repeat` iterations for reports (`"pull out", cycle 3/5`), or empty.
    pub label: String,
    /// Step kind, as in the file.
    pub kind: &'static str,
    /// When it started.
    pub start: TimeNs,
    /// When it ended.
    pub end: TimeNs,
    /// `None` if it passed, else why not.
    pub failure: Option<String>,
}

impl StepReport {
    /// The step as reports name it: `step 7 grasp`, with its label when it has one
    /// (`step 7 grasp ["pull out", cycle 3/5]`).
    pub fn title(&self) -> String {
        if self.label.is_empty() {
            format!("step {} {}", self.index, self.kind)
        } else {
            format!("step {} {} [{}]", self.index, self.kind, self.label)
        }
    }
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
    /// A shadow run's verdict in one line (`--shadow`).
    pub shadow: Option<String>,
    /// On a real-time bus: how late the harness's own ticks came back.
    pub ticks: Option<TickLateness>,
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

/// How late a real-time run's ticks came back: for each [`Transport::advance`] to a
/// deadline, how long after the deadline it returned (the OS waking the thread, the
/// runtime's timer, a stalled host). Microseconds, 3 significant digits, up to 60 s, in a
/// few kB whatever the run's length.
#[derive(Debug, Clone, PartialEq)]
pub struct TickLateness {
    us: hdrhistogram::Histogram<u64>,
}

impl TickLateness {
    /// None timed yet.
    pub fn new() -> Self {
        Self {
            us: hdrhistogram::Histogram::new_with_bounds(1, 60_000_000, 3)
                .expect("constant bounds are valid"),
        }
    }

    /// One tick that came back `late` after its deadline (a later one counts as 60 s).
    pub fn record(&mut self, late: DurationNs) {
        self.us.saturating_record(late.0 / 1_000);
    }

    /// Adds `other`'s ticks (a suite's scenarios pooled).
    pub fn add(&mut self, other: &Self) {
        self.us.add(&other.us).expect("same bounds");
    }

    /// The percentiles so far, if a tick was timed.
    pub fn summary(&self) -> Option<TickSummary> {
        let ms = |us: u64| us as f64 / 1_000.0;
        (!self.us.is_empty()).then(|| TickSummary {
            ticks: self.us.len(),
            p50_ms: ms(self.us.value_at_quantile(0.50)),
            p99_ms: ms(self.us.value_at_quantile(0.99)),
            worst_ms: ms(self.us.max()),
        })
    }
}

impl Default for TickLateness {
    fn default() -> Self {
        Self::new()
    }
}

/// A summary of [`TickLateness`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickSummary {
    /// Ticks timed.
    pub ticks: u64,
    /// Median lateness, ms.
    pub p50_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// The latest tick, ms.
    pub worst_ms: f64,
}

impl std::fmt::Display for TickSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of 1 ms, late p50 {:.3} ms, p99 {:.3} ms, worst {:.3} ms",
            self.ticks, self.p50_ms, self.p99_ms, self.worst_ms
        )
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
            format!("expected `{}` to fail, but every check passed", ex.names()),
        ),
        (Some(ex), true) => expected(ex, checks, run, first),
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

/// A negative scenario that failed: for its stated reason (every expected check failed,
/// first inside the named step when there is one), or another.
fn expected(
    ex: &ExpectedFailure,
    checks: &[CheckOutcome],
    run: StepsSeen,
    first: impl Fn() -> String,
) -> (Outcome, String) {
    let mut seen = Vec::new();
    for &check in &ex.checks {
        match expected_one(ex, check, checks, run) {
            Ok(words) => seen.push(words),
            Err(why) => {
                return (
                    Outcome::WrongFailure,
                    format!(
                        "expected `{}` to fail{}, but {why}: {}",
                        ex.names(),
                        during(ex),
                        first()
                    ),
                );
            }
        }
    }
    (
        Outcome::ExpectedFailure,
        format!("failed as expected{}: {}", during(ex), seen.join("; ")),
    )
}

/// ` in step "…"` when the expected failure names a step.
fn during(ex: &ExpectedFailure) -> String {
    ex.step
        .as_deref()
        .map_or(String::new(), |s| format!(" in step \"{s}\""))
}

/// One expected check: how it failed, or why it does not count.
fn expected_one(
    ex: &ExpectedFailure,
    check: CheckName,
    checks: &[CheckOutcome],
    run: StepsSeen,
) -> Result<String, String> {
    let in_step = |t_ns: u64| {
        ex.step.as_deref().is_none_or(|name| {
            run.steps
                .iter()
                .any(|s| s.name.as_deref() == Some(name) && s.start.0 <= t_ns && t_ns <= s.end.0)
        })
    };
    if check == CheckName::Step {
        let failed = run.steps.iter().find(|s| s.failure.is_some());
        return match failed {
            Some(s) if ex.step.is_none() || s.name == ex.step => {
                Ok(s.failure.clone().unwrap_or_default())
            }
            Some(s) => Err(format!("step {} failed instead", s.index)),
            None if run.failed && ex.step.is_none() => Ok(run.aborted.unwrap_or("").to_owned()),
            None => Err("no step failed".to_owned()),
        };
    }
    let Some(outcome) = checks.iter().find(|c| c.failed() && c.check == check) else {
        return Err(format!("`{}` did not fail", check.name()));
    };
    let v = outcome.first.as_ref();
    if ex
        .signal
        .is_some_and(|s| v.is_none_or(|v| v.signal != Quantity::Signal(s)))
    {
        return Err(format!("`{}` failed on another signal", check.name()));
    }
    if ex.step.is_some() && run.steps.is_empty() {
        return Err("there is no step timeline to place its failure in".to_owned());
    }
    match v {
        Some(v) if in_step(v.t_ns) => Ok(v.to_string()),
        Some(v) => Err(format!(
            "`{}` first failed outside that step ({v})",
            check.name()
        )),
        None if ex.step.is_none() => Ok(check.name().to_owned()),
        None => Err(format!(
            "`{}` failed with no time to place it",
            check.name()
        )),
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
            "{} (line {}): {}",
            s.title(),
            s.line,
            s.failure.as_deref().unwrap_or_default()
        ));
    }
    run.aborted.map(str::to_string)
}
