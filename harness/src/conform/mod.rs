//! `harness conform`: is the twin this bench? A bench log's commands (the frames the
//! harness sent, at their times) are replayed into a fresh twin in virtual time, and what
//! the boards answered is compared with what the twin predicts, signal by signal, with
//! the thresholds of the scenario's `conformance:` section.
//!
//! ```text
//!  log ─▶ offline::read_run (the strict readers, the run split, direction from the DBC)
//!           ├─ Tx frames ─▶ replay (fresh twin, 1 ms ticks, integer ns) ─▶ predicted frames
//!           └─ Rx frames ───────────────────────────────────────────────▶ measured frames
//!  both ─▶ Tracer (decoded DBC signals, state changes, fault events) ─▶ compare ─▶ verdict
//! ```
//!
//! [`fit`] estimates twin parameters from the same replays; [`shadow`] runs a twin beside
//! a live run on a real bus.

pub mod compare;
pub mod fit;
pub mod output;
pub mod replay;
pub mod shadow;
pub mod synth;

use std::path::Path;

use hil_time::TimeNs;

use self::compare::{EventResult, SignalResult, Verdict};
use crate::offline::{CheckOptions, LoggedRun, OfflineError};
use crate::scenario::model::{Conformance, Scenario};

/// The twin a scenario's replay runs on: `base` with the scenario's carcass and `twin:`
/// values, as `harness run` builds it.
///
/// # Errors
/// The scenario's `twin:` values do not fit `base`.
pub fn twin_for(scenario: &Scenario, base: &twin::Config) -> Result<twin::Config, String> {
    Ok(twin::Config {
        model: scenario
            .twin_model(&base.model)
            .map_err(|e| e.to_string())?,
        ..base.clone()
    })
}

/// The seed of a replay: the scenario's, else 1 (the twin's randomness is only its
/// injected sensor noise).
pub fn seed_of(scenario: &Scenario) -> u64 {
    scenario.seed.unwrap_or(1)
}

/// One log against the twin.
#[derive(Debug, Clone)]
pub struct ConformReport {
    /// Per compared signal.
    pub signals: Vec<SignalResult>,
    /// The events.
    pub events: EventResult,
    /// Frames read from the log's run.
    pub frames: usize,
    /// The run's span.
    pub span: hil_time::DurationNs,
    /// For a log that ends early (read with `--allow-incomplete`): what it lacks.
    pub incomplete: Option<String>,
}

impl ConformReport {
    /// Whether the twin conforms: no signal and no event failed, and at least one signal
    /// was compared (a PASS is earned).
    pub fn passed(&self) -> bool {
        !self.signals.iter().any(|s| s.verdict.failed())
            && !self.events.verdict.failed()
            && self.signals.iter().any(|s| s.points > 0)
    }

    /// `PASS`, `FAIL`, or either with `(INCOMPLETE: …)`: never a bare verdict for part of
    /// a log.
    pub fn label(&self) -> String {
        let label = if self.passed() { "PASS" } else { "FAIL" };
        match &self.incomplete {
            Some(what) => format!("{label} (INCOMPLETE: {what})"),
            None => label.to_owned(),
        }
    }

    /// The first failure, in one line (or what passed).
    pub fn summary(&self) -> String {
        let first = self.signals.iter().find_map(|s| match &s.verdict {
            Verdict::Fail(why) => Some(format!("{}: {why}", s.signal.name())),
            _ => None,
        });
        let events = match &self.events.verdict {
            Verdict::Fail(why) => Some(format!("events: {why}")),
            _ => None,
        };
        let compared = self.signals.iter().filter(|s| s.points > 0).count();
        match first.or(events) {
            Some(why) => why,
            None if compared == 0 => "no signal of the log could be compared".into(),
            None => format!(
                "{compared} signals and {} events within the thresholds",
                self.events.matched.len()
            ),
        }
    }
}

/// The measured and predicted frames of a run, and its end.
#[derive(Debug, Clone)]
pub struct Replayed {
    /// The log's frames (both ways), times from the run's first frame.
    pub measured: Vec<transport::TimedFrame>,
    /// The twin's frames.
    pub predicted: Vec<transport::TimedFrame>,
}

/// Replays `run` into a twin made from `cfg`.
pub fn replay_run(run: &LoggedRun, cfg: &twin::Config, seed: u64) -> Replayed {
    let measured: Vec<_> = run.frames().collect();
    let end = TimeNs(run.span().0);
    let predicted = replay::replay(&measured, end, cfg, seed);
    Replayed {
        measured,
        predicted,
    }
}

/// Compares a replayed run with `c`'s thresholds.
pub fn judge(run: &LoggedRun, replayed: &Replayed, c: &Conformance) -> ConformReport {
    let measured = replay::traces(&replayed.measured);
    let predicted = replay::traces(&replayed.predicted);
    ConformReport {
        signals: compare::signals(&measured, &predicted, c),
        events: compare::events(&measured.events, &predicted.events, c),
        frames: run.items.len(),
        span: run.span(),
        incomplete: run.incomplete(),
    }
}

/// Reads `log` (the strict readers of `harness check`) and conforms it against `cfg`.
///
/// # Errors
/// What [`crate::offline::read_run`] refuses: damage, an early end (unless allowed), a
/// recording of another scenario, several runs (unless one is picked), no frames.
pub fn conform_log(
    log: &Path,
    scenario: &Scenario,
    cfg: &twin::Config,
    options: &CheckOptions,
    c: &Conformance,
) -> Result<(ConformReport, Replayed), OfflineError> {
    let run = crate::offline::read_run(log, scenario, options)?;
    let replayed = replay_run(&run, cfg, seed_of(scenario));
    Ok((judge(&run, &replayed, c), replayed))
}
