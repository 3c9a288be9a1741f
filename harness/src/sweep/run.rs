//! The sweep's driver: each sample a full run against a fresh in-process twin, on all
//! cores, reduced at once to its [`SampleOutcome`]; then the failing samples re-run with
//! recording, and the outputs written.
//!
//! # What a sample is
//! With `S` scenarios and a [`Plan`] of `P` samples, the sweep has `S × P` samples: sample
//! `i` runs scenario `i / P` with the plan's sample `i % P` (every scenario the same values
//! and seeds: common random numbers). Its twin is the base configuration (`--twin-config`,
//! else the defaults) with each `--vary` path set to its value in `--vary` order, each set
//! validated ([`twin::model::TwinConfig::with_path`]), then the scenario's `carcass:` in place
//! of the carcass section, as `harness run` builds it. It runs with the scenario's own
//! `seed:` when the file fixes one (as `harness run` does, so that the replay command
//! replays it), else with the plan's seed for it.
//!
//! # When a sample fails
//! A failed check is named as `harness run` names it (`grip`, `interference (ground
//! truth)`); a failed step as `step`. A sample that did not get as far as a verdict names a
//! pseudo-check: [`CONFIG_CHECK`] (its values make a configuration the twin refuses, e.g. a
//! negative stiffness drawn from a wide normal: the sample fails, nothing is clamped),
//! [`RUN_CHECK`] (the run itself failed), [`PANIC_CHECK`] (a bug: the run panicked), and
//! [`ABORTED_CHECK`] / [`EXPECTED_FAILURE_CHECK`] when the verdict names no check or step
//! (a timeout; a negative scenario that passed).
//!
//! # Memory
//! A run's report and margins are dropped as soon as its outcome is made: the sweep keeps
//! one [`SampleOutcome`] (a few hundred bytes) per sample, and a line of why per failing
//! sample, nothing per frame.

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError};

use hil_time::DurationNs;
use serde::Serialize;
use transport::inprocess::InProcessBus;
use twin::Twin;
use twin::model::{ConfigValue, PathError, TwinConfig};

use super::dist::Vary;
use super::margins::MarginSink;
use super::plan::{MAX_TOTAL_SAMPLES, Plan, PlanError, SamplePoint, Shard};
use super::report::{ReportError, SweepReport};
use super::result::{ResultError, SampleOutcome, ShardResults, SweepHeader, write_csv_file};
use super::svg::{SvgError, write_svg};
use crate::runner::{self, Outcome, RunError, ScenarioReport};
use crate::suite::{self, Job};

/// The pseudo-check of a sample whose values the twin's configuration refuses.
pub const CONFIG_CHECK: &str = "config";
/// The pseudo-check of a sample whose run failed (the in-process bus).
pub const RUN_CHECK: &str = "run";
/// The pseudo-check of a sample whose run panicked.
pub const PANIC_CHECK: &str = "panic";
/// The pseudo-check of a sample aborted without a failed check or step (a timeout).
pub const ABORTED_CHECK: &str = "aborted";
/// The pseudo-check of a negative scenario's sample that passed.
pub const EXPECTED_FAILURE_CHECK: &str = "expected_failure";

/// Why a sweep cannot start. Every one is found before the first sample runs.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// No scenario to run.
    #[error("plan the sweep: no scenario given")]
    NoScenario,
    /// A `--vary` path the twin's configuration does not have (with did-you-mean).
    #[error("--vary {path}=…: {source}")]
    Path {
        /// The path.
        path: String,
        /// Why it names no number.
        source: Box<PathError>,
    },
    /// A path that names a flag.
    #[error("--vary {path}=…: `{path}` is a flag (true or false); a sweep varies numbers")]
    Flag {
        /// The path.
        path: String,
    },
    /// A path in the carcass section, which each scenario replaces.
    #[error(
        "--vary {path}=…: each scenario's `carcass:` replaces the twin's whole `carcass` \
         section (as `harness run` does), so a value varied there would never reach the \
         twin; sweep the carcass with one scenario per preset or viscera_scale instead"
    )]
    Carcass {
        /// The path.
        path: String,
    },
    /// A path a scenario sets itself (`twin:`).
    #[error(
        "--vary {path}: {scenario} sets `{path}` itself under `twin:`, so a varied value \
         would never reach the twin; drop it from the scenario's `twin:` to sweep it"
    )]
    SetByScenario {
        /// The path.
        path: String,
        /// The scenario's file.
        scenario: String,
    },
    /// Fractional values for a field that takes whole numbers.
    #[error(
        "--vary {vary}: `{path}` takes whole numbers, and {what}; vary it with list(…) of \
         whole numbers"
    )]
    WholeNumbers {
        /// The whole `PATH=DIST`.
        vary: String,
        /// The path.
        path: String,
        /// What gives fractions.
        what: &'static str,
    },
    /// The plan could not be made.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// Too many samples with all scenarios.
    #[error(
        "plan the sweep: {scenarios} scenarios × {per_scenario} samples is more than {} \
         samples; expected fewer scenarios or samples",
        MAX_TOTAL_SAMPLES
    )]
    TooLarge {
        /// Scenarios given.
        scenarios: usize,
        /// Samples of each.
        per_scenario: u64,
    },
    /// The report could not be computed from the outcomes.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// Why an output of the sweep could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A folder could not be made.
    #[error("create the folder {}: {source}", path.display())]
    Dir {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A value could not be put as text.
    #[error("write {}: {message}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// The serializer's message.
        message: String,
    },
    /// The results or the table.
    #[error(transparent)]
    Results(#[from] ResultError),
    /// The plot.
    #[error(transparent)]
    Svg(#[from] SvgError),
    /// A failing sample's recording.
    #[error("record failing sample {index} in {}: {source}", dir.display())]
    Record {
        /// The sample.
        index: u64,
        /// Its folder.
        dir: PathBuf,
        /// Why.
        source: RunError,
    },
}

/// A failing sample: why, and once recorded, where and how to replay it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    /// Its index.
    pub index: u64,
    /// Its scenario's file, as the header names it.
    pub scenario: String,
    /// The seed it ran with.
    pub seed: u64,
    /// The checks (or pseudo-checks) it failed.
    pub failed_checks: Vec<String>,
    /// Why, in one line (the run's summary, or the configuration's refusal).
    pub why: String,
    /// The folder of its recording and twin configuration, once recorded.
    pub recording: Option<PathBuf>,
    /// The command that replays it, once recorded.
    pub replay: Option<String>,
    /// Whether its recorded re-run failed again (`false` would mean a run that is not
    /// deterministic: a bug).
    pub failed_again: Option<bool>,
}

/// What the samples gave.
#[derive(Debug, Clone)]
pub struct Swept {
    /// The outcomes, in index order, as a shard's results.
    pub results: ShardResults,
    /// The failing samples, in index order.
    pub failures: Vec<Failure>,
    /// Ctrl-C stopped the sweep: samples not run (or cut short) are missing.
    pub interrupted: bool,
}

/// A sweep, checked and planned, ready to run.
#[derive(Debug)]
pub struct Sweep {
    jobs: Vec<Job>,
    base: twin::Config,
    vary: Vec<Vary>,
    plan: Plan,
    header: SweepHeader,
    shard: Option<Shard>,
}

impl Sweep {
    /// Checks every `--vary` path against `base` (unknown paths with did-you-mean, flags,
    /// the carcass, fractions for whole-number fields) and plans `samples` per list/grid
    /// combination with `seed`, for each of `jobs`; `shard` picks this machine's samples.
    pub fn new(
        jobs: Vec<Job>,
        base: twin::Config,
        vary: Vec<Vary>,
        samples: u64,
        seed: u64,
        shard: Option<Shard>,
    ) -> Result<Self, SweepError> {
        if jobs.is_empty() {
            return Err(SweepError::NoScenario);
        }
        // A scenario's own `twin:` value would replace the varied one in every run.
        for v in &vary {
            if let Some(job) = jobs
                .iter()
                .find(|j| j.scenario.twin.iter().any(|(p, _)| p == &v.path))
            {
                return Err(SweepError::SetByScenario {
                    path: v.path.clone(),
                    scenario: job.path.display().to_string(),
                });
            }
        }
        let defaults = vary
            .iter()
            .map(|v| default_of(&base.model, v))
            .collect::<Result<Vec<f64>, _>>()?;
        let plan = Plan::new(&vary, &defaults, samples, seed)?;
        let total = plan
            .total()
            .checked_mul(jobs.len() as u64)
            .filter(|t| *t <= MAX_TOTAL_SAMPLES)
            .ok_or(SweepError::TooLarge {
                scenarios: jobs.len(),
                per_scenario: plan.total(),
            })?;
        let header = SweepHeader {
            scenarios: labels(&jobs),
            vary: vary.iter().map(ToString::to_string).collect(),
            samples,
            seed,
            total,
        };
        Ok(Self {
            jobs,
            base,
            vary,
            plan,
            header,
            shard,
        })
    }

    /// What the sweep is (the same on every shard).
    pub fn header(&self) -> &SweepHeader {
        &self.header
    }

    /// This machine's shard, if the sweep is sharded.
    pub fn shard(&self) -> Option<Shard> {
        self.shard
    }

    /// Samples this machine runs (all of them without a shard).
    pub fn here(&self) -> u64 {
        let total = self.header.total;
        match self.shard {
            None => total,
            Some(s) if s.index > total => 0,
            Some(s) => (total - s.index) / s.of + 1,
        }
    }

    /// The index of this machine's `k`-th sample.
    fn nth(&self, k: u64) -> Option<u64> {
        let i = match self.shard {
            None => k,
            Some(s) => k.checked_mul(s.of)?.checked_add(s.index - 1)?,
        };
        (i < self.header.total).then_some(i)
    }

    /// Sample `index`'s scenario, its label and its plan point.
    fn locate(&self, index: u64) -> Option<(&Job, &str, SamplePoint)> {
        let per = self.plan.total();
        let j = usize::try_from(index / per).ok()?;
        let label = self.header.scenarios.get(j)?;
        Some((self.jobs.get(j)?, label, self.plan.sample(index % per)?))
    }

    /// The twin `job` runs with `values`: the base with each path set (in `--vary` order,
    /// each validated), the scenario's carcass in place of the base's and its `twin:` values
    /// set (a path both vary is refused before the sweep starts).
    fn config(&self, job: &Job, values: &[f64]) -> Result<twin::Config, PathError> {
        let model = self
            .vary
            .iter()
            .zip(values)
            .try_fold(self.base.model.clone(), |m, (v, &x)| {
                m.with_path(&v.path, ConfigValue::Number(x))
            })?;
        Ok(twin::Config {
            model: job.scenario.twin_model(&model)?,
            ..self.base.clone()
        })
    }

    /// Runs this machine's samples on `threads` workers; `done` is called as each
    /// finishes (in completion order, from the workers). Ctrl-C ([`runner::INTERRUPTED`])
    /// stops it: the samples cut short are left out, not counted as failures.
    pub fn run(&self, threads: usize, done: impl Fn(&SampleOutcome) + Sync) -> Swept {
        let next = AtomicU64::new(0);
        let kept: Mutex<(Vec<SampleOutcome>, Vec<Failure>)> = Mutex::default();
        let workers = usize::try_from(self.here()).unwrap_or(usize::MAX);
        std::thread::scope(|s| {
            for _ in 0..threads.clamp(1, workers.max(1)) {
                s.spawn(|| {
                    while let Some(i) = self.nth(next.fetch_add(1, Ordering::Relaxed)) {
                        let Some((outcome, failure)) = self.run_sample(i) else {
                            break;
                        };
                        done(&outcome);
                        let mut k = kept.lock().unwrap_or_else(PoisonError::into_inner);
                        k.0.push(outcome);
                        k.1.extend(failure);
                    }
                });
            }
        });
        let (mut outcomes, mut failures) =
            kept.into_inner().unwrap_or_else(PoisonError::into_inner);
        outcomes.sort_by_key(|o| o.index);
        failures.sort_by_key(|f| f.index);
        Swept {
            results: ShardResults {
                header: self.header.clone(),
                shard: self.shard,
                outcomes,
            },
            failures,
            interrupted: interrupted(),
        }
    }

    /// One sample's outcome (and its failure); `None` when Ctrl-C cut it short.
    fn run_sample(&self, index: u64) -> Option<(SampleOutcome, Option<Failure>)> {
        if interrupted() {
            return None;
        }
        let (job, label, point) = self.locate(index)?;
        let seed = job.scenario.seed.unwrap_or(point.seed);
        let mut outcome = SampleOutcome {
            index,
            seed,
            scenario: label.to_owned(),
            values: point.values,
            passed: false,
            failed_checks: Vec::new(),
            margins: BTreeMap::new(),
        };
        let why = match self.config(job, &outcome.values) {
            Err(e) => {
                outcome.failed_checks.push(CONFIG_CHECK.to_owned());
                Some(e.to_string())
            }
            Ok(cfg) => {
                let run = measured_run(job, seed, cfg);
                if interrupted() {
                    return None;
                }
                judge(run, &mut outcome)
            }
        };
        outcome.passed = outcome.failed_checks.is_empty();
        let failure = why.filter(|_| !outcome.passed).map(|why| Failure {
            index,
            scenario: outcome.scenario.clone(),
            seed,
            failed_checks: outcome.failed_checks.clone(),
            why,
            recording: None,
            replay: None,
            failed_again: None,
        });
        Some((outcome, failure))
    }

    /// Re-runs the first `cap` failing samples that ran (by index) with recording on, each
    /// into `out/failures/<scenario>-<index>/` with its `twin.yaml`, and fills in their
    /// recording and replay command. Returns how many were recorded, and what could not
    /// be written.
    pub fn record(
        &self,
        failures: &mut [Failure],
        out: &Path,
        cap: usize,
        threads: usize,
    ) -> (usize, Vec<OutputError>) {
        let chosen: Vec<&mut Failure> = failures
            .iter_mut()
            .filter(|f| f.failed_checks.iter().all(|c| c != CONFIG_CHECK))
            .take(cap)
            .collect();
        let work = Mutex::new(chosen);
        let errors = Mutex::new(Vec::new());
        let recorded = AtomicU64::new(0);
        std::thread::scope(|s| {
            for _ in 0..threads.max(1) {
                s.spawn(|| {
                    loop {
                        let next = work.lock().unwrap_or_else(PoisonError::into_inner).pop();
                        let Some(f) = next else { break };
                        if interrupted() {
                            break;
                        }
                        match self.record_one(f, out) {
                            Ok(()) => {
                                recorded.fetch_add(1, Ordering::Relaxed);
                            }
                            Err(e) => errors
                                .lock()
                                .unwrap_or_else(PoisonError::into_inner)
                                .push(e),
                        }
                    }
                });
            }
        });
        let n = usize::try_from(recorded.into_inner()).unwrap_or(usize::MAX);
        (
            n,
            errors.into_inner().unwrap_or_else(PoisonError::into_inner),
        )
    }

    fn record_one(&self, f: &mut Failure, out: &Path) -> Result<(), OutputError> {
        let Some((job, _, point)) = self.locate(f.index) else {
            return Ok(());
        };
        let Ok(cfg) = self.config(job, &point.values) else {
            return Ok(());
        };
        let dir = out
            .join("failures")
            .join(format!("{}-{}", job.scenario.name, f.index));
        std::fs::create_dir_all(&dir).map_err(|source| OutputError::Dir {
            path: dir.clone(),
            source,
        })?;
        let yaml = dir.join("twin.yaml");
        write_twin_yaml(&cfg, &yaml)?;
        let run = catch_unwind(AssertUnwindSafe(|| {
            suite::run_in_process(job, f.seed, Some(&dir), &cfg)
        }));
        f.failed_again = Some(match run {
            Ok(Ok(report)) => !report.outcome.ok(),
            Ok(Err(source @ RunError::Record(_))) => {
                return Err(OutputError::Record {
                    index: f.index,
                    dir,
                    source,
                });
            }
            Ok(Err(_)) | Err(_) => true,
        });
        f.replay = Some(crate::report::replay(job, f.seed, Some(&yaml)));
        f.recording = Some(dir);
        Ok(())
    }
}

/// Each job's name in the header: its file, and its case's name when the file holds
/// several (a file with `parameters:`).
fn labels(jobs: &[Job]) -> Vec<String> {
    jobs.iter()
        .map(|j| {
            let file = j.path.display().to_string();
            if jobs.iter().filter(|k| k.path == j.path).count() > 1 {
                format!("{file} [{}]", j.scenario.name)
            } else {
                file
            }
        })
        .collect()
}

/// Whether Ctrl-C asked every run to stop.
fn interrupted() -> bool {
    runner::INTERRUPTED.load(Ordering::Relaxed)
}

/// The default of `v`'s path in `model` (for `pct`), or why the path cannot be varied.
fn default_of(model: &TwinConfig, v: &Vary) -> Result<f64, SweepError> {
    let path = v.path.clone();
    if path == "carcass" || path.starts_with("carcass.") {
        return Err(SweepError::Carcass { path });
    }
    let default = match model.get_path(&path) {
        Ok(ConfigValue::Number(x)) => x,
        Ok(ConfigValue::Bool(_)) => return Err(SweepError::Flag { path }),
        Err(source) => {
            return Err(SweepError::Path {
                path,
                source: Box::new(source),
            });
        }
    };
    // A fraction is refused by a whole-number field before any validation of its value.
    let whole_only = matches!(
        model.with_path(&path, ConfigValue::Number(default + 0.5)),
        Err(PathError::Type { .. })
    );
    let what = if !whole_only {
        None
    } else if v.dist.is_random() {
        Some("a drawn distribution gives fractions")
    } else if v
        .dist
        .enumerate()
        .unwrap_or_default()
        .iter()
        .any(|x| x.fract() != 0.0)
    {
        Some("some of these values are fractions")
    } else {
        None
    };
    match what {
        Some(what) => Err(SweepError::WholeNumbers {
            vary: v.to_string(),
            path,
            what,
        }),
        None => Ok(default),
    }
}

/// What a run left: its report (or why not, or its panic's message) and its margins.
type Measured = Result<(Result<ScenarioReport, RunError>, BTreeMap<String, f64>), String>;

/// One run of `job` against a fresh twin made from `cfg`, its margins measured on the way.
fn measured_run(job: &Job, seed: u64, cfg: twin::Config) -> Measured {
    catch_unwind(AssertUnwindSafe(|| {
        let mut bus = InProcessBus::new(Twin::new(cfg, seed), DurationNs::from_ms(1));
        let mut sink = MarginSink::new(&job.scenario);
        let report = runner::run_twin(&job.scenario, seed, &mut bus, &mut sink);
        (report, sink.finish())
    }))
    .map_err(|panic| {
        panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".to_owned())
    })
}

/// Fills `outcome`'s margins and failed checks from a run; the failure's one line, if any.
fn judge(run: Measured, outcome: &mut SampleOutcome) -> Option<String> {
    match run {
        Ok((Ok(report), margins)) => {
            outcome.margins = margins;
            outcome.failed_checks = failed_checks(&report);
            Some(report.summary)
        }
        Ok((Err(e), margins)) => {
            outcome.margins = margins;
            outcome.failed_checks.push(RUN_CHECK.to_owned());
            Some(e.to_string())
        }
        Err(message) => {
            outcome.failed_checks.push(PANIC_CHECK.to_owned());
            Some(format!("the run panicked: {message}"))
        }
    }
}

/// The checks a run failed, named as `harness run` names them; none when it passed (a
/// negative scenario that failed as expected passed).
fn failed_checks(report: &ScenarioReport) -> Vec<String> {
    if report.outcome.ok() {
        return Vec::new();
    }
    let mut names: Vec<String> = report
        .checks
        .iter()
        .filter(|c| c.failed())
        .map(|c| {
            let truth = if c.truth { " (ground truth)" } else { "" };
            format!("{}{truth}", c.check.name())
        })
        .collect();
    if report.failed_step().is_some() {
        names.push("step".to_owned());
    }
    if names.is_empty() {
        let pseudo = match report.outcome {
            Outcome::UnexpectedPass => EXPECTED_FAILURE_CHECK,
            _ => ABORTED_CHECK,
        };
        names.push(pseudo.to_owned());
    }
    names
}

/// Writes `cfg` as the YAML `--twin-config` reads.
pub(crate) fn write_twin_yaml(cfg: &twin::Config, path: &Path) -> Result<(), OutputError> {
    let text = serde_saphyr::to_string(cfg).map_err(|e| OutputError::Encode {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    write_file(path, &text)
}

fn write_file(path: &Path, text: &str) -> Result<(), OutputError> {
    std::fs::write(path, text).map_err(|source| OutputError::Write {
        path: path.to_owned(),
        source,
    })
}

/// The files a sweep writes into its output folder.
pub const OUTPUT_FILES: [&str; 5] = [
    "results.json",
    "samples.csv",
    "report.json",
    "report.txt",
    "sweep.svg",
];

/// Writes `results` (`results.json`), the table of its samples (`samples.csv`), `report`
/// (`report.json`), `text` (`report.txt`) and the plot (`sweep.svg`) into `dir`.
pub fn write_outputs(
    dir: &Path,
    results: &ShardResults,
    report: &SweepReport,
    text: &str,
) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Dir {
        path: dir.to_owned(),
        source,
    })?;
    results.write_json(&dir.join("results.json"))?;
    write_csv_file(&results.header, &results.outcomes, &dir.join("samples.csv"))?;
    write_json(&dir.join("report.json"), report)?;
    write_file(&dir.join("report.txt"), text)?;
    write_svg(report, &results.outcomes, &dir.join("sweep.svg"))?;
    Ok(())
}

/// Writes `value` as pretty JSON to `path`.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| OutputError::Encode {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    write_file(path, &text)
}
