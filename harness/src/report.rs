//! What a run prints, and the JUnit report.

use std::io::Write;
use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};

use crate::checks::CheckOutcome;
use crate::exit;
use crate::runner::{Outcome, RunError, ScenarioReport};
use crate::suite::Job;

/// A progress bar on a terminal, nothing elsewhere.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar for `n` scenarios.
    pub fn new(n: u64, terminal: bool) -> Self {
        let bar = if terminal {
            ProgressBar::new(n)
        } else {
            ProgressBar::hidden()
        };
        if let Ok(style) = ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}") {
            bar.set_style(style);
        }
        Self { bar }
    }

    /// One scenario finished.
    pub fn finished(&self, job: &Job, _r: &Result<ScenarioReport, RunError>) {
        self.bar.set_message(job.scenario.name.clone());
        self.bar.inc(1);
    }

    /// Removes the bar.
    pub fn clear(&self) {
        self.bar.finish_and_clear();
    }
}

/// Totals of a suite run.
#[derive(Debug, Clone, Copy, Default)]
pub struct Summary {
    /// Passed (including expected failures).
    pub passed: usize,
    /// Failed.
    pub failed: usize,
    /// Could not run (target unavailable).
    pub errors: usize,
}

impl Summary {
    /// The process exit code for this result.
    pub fn exit_code(&self) -> u8 {
        if self.errors > 0 {
            exit::TARGET_UNAVAILABLE
        } else if self.failed > 0 {
            exit::CHECK_FAILED
        } else {
            exit::OK
        }
    }
}

/// Prints a verdict per scenario and per check, then the summary; returns the totals.
pub fn print(
    jobs: &[Job],
    results: &[Result<ScenarioReport, RunError>],
    wall_s: f64,
    out: &mut impl Write,
) -> Summary {
    let mut s = Summary::default();
    let mut sim_s = 0.0;
    for (job, r) in jobs.iter().zip(results) {
        match r {
            Ok(rep) => {
                sim_s += rep.sim.as_secs_f64();
                if rep.outcome.ok() {
                    s.passed += 1;
                } else {
                    s.failed += 1;
                }
                scenario(job, rep, out);
            }
            Err(e) => {
                s.errors += 1;
                let _ = writeln!(out, "ERROR {:<28} {e}", job.scenario.name);
            }
        }
    }
    let errors = if s.errors > 0 {
        format!(", {} errors", s.errors)
    } else {
        String::new()
    };
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{} passed, {} failed{errors} in {wall_s:.2} s: {sim_s:.1} s simulated, {:.0}× real time",
        s.passed,
        s.failed,
        sim_s / wall_s.max(1e-9)
    );
    s
}

/// One scenario's verdict line; like a test runner, details only where something failed
/// (or had to): each check, the failed step, the command that replays it.
fn scenario(job: &Job, rep: &ScenarioReport, out: &mut impl Write) {
    let _ = writeln!(
        out,
        "{} {:<28} {:>7.2} s sim  {}",
        rep.outcome.label(),
        rep.name,
        rep.sim.as_secs_f64(),
        rep.summary
    );
    if rep.outcome == Outcome::Passed {
        return;
    }
    checks(&rep.checks, out);
    if let Some(step) = rep.failed_step() {
        let _ = writeln!(
            out,
            "      ✗ step {} `{}` (line {}): {}",
            step.index,
            step.kind,
            step.line,
            step.failure.as_deref().unwrap_or("")
        );
    }
    if !rep.outcome.ok() {
        let _ = writeln!(
            out,
            "      replay: harness run {} --seed {}",
            job.path.display(),
            rep.seed
        );
    }
}

/// A line per check that ran: ✓, or ✗ with the count and the first violation.
pub fn checks(checks: &[CheckOutcome], out: &mut impl Write) {
    for c in checks.iter().filter(|c| c.enabled) {
        let mark = if c.failed() { "✗" } else { "✓" };
        let truth = if c.truth { " (ground truth)" } else { "" };
        let _ = match &c.first {
            Some(v) => writeln!(
                out,
                "      {mark} {}{truth}: {} violation(s), first {v}",
                c.check.name(),
                c.violations
            ),
            None => writeln!(out, "      {mark} {}{truth}", c.check.name()),
        };
    }
}

/// Writes one JUnit test case per scenario.
pub fn write_junit(
    path: &Path,
    jobs: &[Job],
    results: &[Result<ScenarioReport, RunError>],
) -> std::io::Result<()> {
    let mut report = Report::new("effector-hil");
    let mut suite = TestSuite::new("scenarios");
    for (job, r) in jobs.iter().zip(results) {
        let status = match r {
            Ok(rep) if rep.outcome.ok() => TestCaseStatus::success(),
            Ok(rep) => {
                let mut st = TestCaseStatus::non_success(NonSuccessKind::Failure);
                st.set_message(rep.summary.clone());
                st.set_description(format!(
                    "replay: harness run {} --seed {}",
                    job.path.display(),
                    rep.seed
                ));
                st
            }
            Err(e) => {
                let mut st = TestCaseStatus::non_success(NonSuccessKind::Error);
                st.set_message(e.to_string());
                st
            }
        };
        let mut case = TestCase::new(job.scenario.name.clone(), status);
        case.set_classname(job.path.display().to_string());
        if let Ok(rep) = r {
            case.set_time(std::time::Duration::from_secs_f64(rep.wall_s));
            case.set_system_out(rep.summary.clone());
        }
        suite.add_test_case(case);
    }
    report.add_test_suite(suite);
    let xml = report.to_string().map_err(std::io::Error::other)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, xml)
}
