//! What a run prints, and the JUnit report.

use std::io::Write;
use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};

use crate::checks::CheckOutcome;
use crate::exit;
use crate::runner::{Outcome, RunError, ScenarioReport, TickLateness};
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
    /// Ran, but the recording could not be written.
    pub output_errors: usize,
}

impl Summary {
    /// The process exit code for this result: an unavailable target first (the suite is
    /// incomplete), then outputs that could not be written, then failed checks.
    pub fn exit_code(&self) -> u8 {
        if self.errors > 0 {
            exit::TARGET_UNAVAILABLE
        } else if self.output_errors > 0 {
            exit::OUTPUT_FAILED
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
    twin_config: Option<&Path>,
    out: &mut impl Write,
) -> Summary {
    let mut s = Summary::default();
    let mut sim_s = 0.0;
    let mut ticks: Option<TickLateness> = None;
    for (job, r) in jobs.iter().zip(results) {
        match r {
            Ok(rep) => {
                sim_s += rep.sim.as_secs_f64();
                if let Some(t) = &rep.ticks {
                    ticks.get_or_insert_with(TickLateness::new).add(t);
                }
                if rep.outcome.ok() {
                    s.passed += 1;
                } else {
                    s.failed += 1;
                }
                scenario(job, rep, twin_config, out);
            }
            Err(e) => {
                match e {
                    RunError::Record(_) => s.output_errors += 1,
                    RunError::Transport(_) | RunError::TwinConfig(_) => s.errors += 1,
                }
                let _ = writeln!(out, "ERROR {:<28} {e}", job.scenario.name);
            }
        }
    }
    let errors = match s.errors + s.output_errors {
        0 => String::new(),
        n => format!(", {n} errors"),
    };
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{} passed, {} failed{errors} in {wall_s:.2} s: {sim_s:.1} s simulated, {:.0}× real time",
        s.passed,
        s.failed,
        sim_s / wall_s.max(1e-9)
    );
    // A real-time run's ticks, every scenario's pooled: how well this host kept the 1 ms
    // loop (a late tick delays the commands sent in it).
    if let Some(t) = ticks.as_ref().and_then(TickLateness::summary) {
        let _ = writeln!(out, "harness ticks: {t}");
    }
    s
}

/// One scenario's verdict line; like a test runner, details only where something failed
/// (or had to): each check, the failed step, the command that replays it.
fn scenario(job: &Job, rep: &ScenarioReport, twin_config: Option<&Path>, out: &mut impl Write) {
    let _ = writeln!(
        out,
        "{} {:<28} {:>7.2} s sim  {}",
        rep.outcome.label(),
        rep.name,
        rep.sim.as_secs_f64(),
        rep.summary
    );
    if let Some(line) = &rep.shadow {
        let _ = writeln!(out, "      {line}");
    }
    if let Some(ticks) = rep.ticks.as_ref().and_then(TickLateness::summary) {
        let _ = writeln!(out, "      ticks: {ticks}");
    }
    if rep.outcome == Outcome::Passed {
        not_evaluated(&rep.checks, out);
        return;
    }
    checks(&rep.checks, out);
    if let Some(step) = rep.failed_step() {
        let _ = writeln!(
            out,
            "      ✗ {} (line {}): {}",
            step.title(),
            step.line,
            step.failure.as_deref().unwrap_or("")
        );
    }
    if !rep.outcome.ok() {
        let _ = writeln!(out, "      replay: {}", replay(job, rep.seed, twin_config));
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
    not_evaluated(checks, out);
}

/// A line per check that could not judge its data: not evaluated, and why.
pub fn not_evaluated(checks: &[CheckOutcome], out: &mut impl Write) {
    for c in checks {
        if let Some(why) = c.not_evaluated {
            let _ = writeln!(out, "      – {}: not evaluated: {why}", c.check.name());
        }
    }
}

/// What became of one scenario of the suite, for the JUnit report.
#[derive(Debug)]
pub enum Case<'a> {
    /// It ran (or could not: the error).
    Ran(&'a Result<ScenarioReport, RunError>),
    /// It was not run, and why (a bus without a twin for its fault injection; the target
    /// gone before its turn).
    Skipped(String),
}

/// The command that replays a scenario's run: its file, its case (a file with
/// `parameters:` holds several, named `name[key=value,…]`), its seed, and the twin's
/// configuration file when the run had one.
pub fn replay(job: &Job, seed: u64, twin_config: Option<&Path>) -> String {
    let config = twin_config.map_or(String::new(), |c| format!(" --twin-config {}", c.display()));
    // Only a case's name holds `[` (scenario names cannot); quoted for the shell's globs.
    let case = if job.scenario.name.contains('[') {
        format!(" --only '{}'", job.scenario.name)
    } else {
        String::new()
    };
    format!(
        "harness run {}{case} --seed {seed}{config}",
        job.path.display()
    )
}

/// Writes one JUnit test case per scenario: passed, failed (with the replay command), an
/// error (the target or the recording), or skipped with the reason. The class name is the
/// scenario's folder (`scenarios.negative`), as JUnit viewers group by it.
pub fn write_junit(
    path: &Path,
    cases: &[(&Job, Case<'_>)],
    twin_config: Option<&Path>,
) -> std::io::Result<()> {
    let tests = cases.iter().map(|(job, case)| {
        let mut test = TestCase::new(job.scenario.name.clone(), status(job, case, twin_config));
        test.set_classname(classname(&job.path));
        if let Case::Ran(Ok(rep)) = case {
            test.set_time(std::time::Duration::from_secs_f64(rep.wall_s));
            test.set_system_out(rep.summary.clone());
        }
        test
    });
    write_suite(path, "scenarios", tests)
}

/// One JUnit test case of another command (`harness conform`: one per log): passed, or
/// failed with `message` and the `detail` (the figures of each signal).
pub fn junit_case(
    name: &str,
    classname: &str,
    passed: bool,
    message: &str,
    detail: &str,
) -> TestCase {
    let status = if passed {
        TestCaseStatus::success()
    } else {
        let mut st = TestCaseStatus::non_success(NonSuccessKind::Failure);
        st.set_message(message.to_owned());
        st.set_description(detail.to_owned());
        st
    };
    let mut test = TestCase::new(name.to_owned(), status);
    test.set_classname(classname.to_owned());
    test.set_system_out(detail.to_owned());
    test
}

/// Writes `tests` as one suite named `suite` of a JUnit report at `path` (its folder made
/// if needed), in the form Jenkins' xUnit schema validates.
pub fn write_suite(
    path: &Path,
    suite: &str,
    tests: impl IntoIterator<Item = TestCase>,
) -> std::io::Result<()> {
    let mut report = Report::new("effector-hil");
    let mut test_suite = TestSuite::new(suite.to_owned());
    for test in tests {
        test_suite.add_test_case(test);
    }
    report.add_test_suite(test_suite);
    let xml = without_suites_skipped(&report.to_string().map_err(std::io::Error::other)?);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, xml)
}

/// Jenkins' xUnit schema (`junit-10.xsd`, which pytest also tests against) allows the
/// `skipped` count on `<testsuite>` but not on `<testsuites>`, where quick-junit writes it
/// too: the root element's copy is dropped.
fn without_suites_skipped(xml: &str) -> String {
    let Some(start) = xml.find("<testsuites ") else {
        return xml.to_string();
    };
    let end = xml[start..].find('>').map_or(xml.len(), |e| start + e);
    let tag = &xml[start..end];
    match tag.find(" skipped=\"") {
        Some(at) => {
            let value_end = tag[at + 10..]
                .find('"')
                .map_or(tag.len(), |e| at + 10 + e + 1);
            format!("{}{}{}", &xml[..start + at], &tag[value_end..], &xml[end..])
        }
        None => xml.to_string(),
    }
}

fn status(job: &Job, case: &Case, twin_config: Option<&Path>) -> TestCaseStatus {
    let (kind, message, description) = match case {
        Case::Ran(Ok(rep)) if rep.outcome.ok() => return TestCaseStatus::success(),
        Case::Ran(Ok(rep)) => (
            NonSuccessKind::Failure,
            rep.summary.clone(),
            Some(format!("replay: {}", replay(job, rep.seed, twin_config))),
        ),
        Case::Ran(Err(e)) => (NonSuccessKind::Error, e.to_string(), None),
        Case::Skipped(why) => {
            let mut st = TestCaseStatus::skipped();
            st.set_message(why.clone());
            return st;
        }
    };
    let mut st = TestCaseStatus::non_success(kind);
    st.set_message(message);
    if let Some(d) = description {
        st.set_description(d);
    }
    st
}

/// The scenario file's folder as a dotted name (`scenarios/negative/x.yaml` →
/// `scenarios.negative`), without the parts above the working directory.
fn classname(path: &Path) -> String {
    let cwd = std::env::current_dir().ok();
    let dir = path.parent().unwrap_or(Path::new(""));
    let dir = cwd
        .as_deref()
        .and_then(|c| dir.strip_prefix(c).ok())
        .unwrap_or(dir);
    let parts: Vec<String> = dir
        .components()
        .filter_map(|c| match c {
            std::path::Component::Normal(p) => Some(p.to_string_lossy().replace('.', "_")),
            _ => None,
        })
        .collect();
    if parts.is_empty() {
        "scenarios".into()
    } else {
        parts.join(".")
    }
}
