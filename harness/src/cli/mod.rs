//! The `harness` command line. `main` only calls [`main`].
//!
//! Every command returns `Ok(exit code)` for what it found (all passed, a check failed,
//! interrupted) or a [`CliError`] for what kept it from finding out; [`CliError::exit_code`]
//! is the one place that maps errors to exit codes.

mod conform;
mod run;
mod sweep;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::exit;
use crate::scenario::{self, ScenarioError};
use crate::suite::Job;

/// HIL test harness for the three-finger tendon-driven gripper.
#[derive(Debug, Parser)]
#[command(name = "harness", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run scenarios (files or folders) against the in-process twin, or a real bus (`--bus`).
    Run(run::RunArgs),
    /// Compare a whole-bus `candump -L` log with the harness's own candump logs, frame
    /// for frame (IDs, data, order per direction).
    CompareLog(crate::compare::CompareArgs),
    /// Compare the joint-angle and stroke traces of recordings (e.g. a `--bus` run) with
    /// reference recordings of the same scenarios (e.g. the in-process run), step by step.
    CompareTraces(crate::traces::TraceArgs),
    /// Print a candump log decoded, one frame a line (or why a frame is rejected).
    DecodeLog(crate::compare::DecodeArgs),
    /// Print `ID#DATA` (for `cansend`) with a valid counter and CRC over any payload.
    Seal(crate::compare::SealArgs),
    /// Re-run a scenario's whole-run checks offline on a recorded candump log or MCAP file
    /// (this harness's recordings, or `candump -L` logs from a bench).
    Check {
        /// The log: `*.mcap`, or a candump log (`(ts) iface ID#DATA` lines).
        log: PathBuf,
        /// The scenario whose checks apply.
        #[arg(long)]
        scenario: PathBuf,
        /// Check a log that ends early (cut, without its end-of-run record, with frames
        /// the logger dropped) as far as it goes; the verdict says `INCOMPLETE`.
        #[arg(long)]
        allow_incomplete: bool,
        /// In a log holding several runs (a whole-bus log of a session), check run N.
        #[arg(long, value_name = "N")]
        run: Option<usize>,
    },
    /// Is the twin this bench? Replays the commands of bench logs into the twin and compares
    /// what the boards answered with its prediction, signal by signal.
    Conform(conform::ConformArgs),
    /// Estimates twin-config parameters from bench logs (nonlinear least squares over the
    /// replayed runs) and writes the fitted configuration.
    Fit(conform::FitArgs),
    /// Run scenarios many times against the in-process twin, twin-config parameters drawn
    /// from distributions (`--vary PATH=DIST`): pass rate, failures per check, margins and
    /// what drives them; shard with `--partition`, combine shards with `--merge`.
    Sweep(sweep::SweepArgs),
    /// Validate scenario files without running them.
    Validate {
        /// Scenario files or folders.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
    },
    /// Print the JSON Schema (draft-07) of scenario files, for editors.
    Schema {
        /// The schema of step sequence files (what `use:` takes) instead.
        #[arg(long)]
        sequence: bool,
    },
}

/// Why a command could not do its job (as opposed to finding a failure).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A scenario file is invalid (already printed with its source, as miette renders it).
    #[error("{count} invalid scenario file(s); nothing was run")]
    Scenarios {
        /// How many files were invalid.
        count: usize,
    },
    /// One scenario file is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A log or recording could not be read.
    #[error(transparent)]
    Read(#[from] recorder::RecordError),
    /// An offline check could not run on its log.
    #[error(transparent)]
    Offline(#[from] crate::offline::OfflineError),
    /// A log that ends early, given without `--allow-incomplete` (to `compare-log`).
    #[error("{} is incomplete: {} ({frames} frames read); `--allow-incomplete` compares what is there", .path.display(), recorder::Shortfall::list(.shortfalls))]
    Incomplete {
        /// The log.
        path: PathBuf,
        /// Frames read.
        frames: u64,
        /// What it lacks.
        shortfalls: Vec<recorder::Shortfall>,
    },
    /// The twin configuration file (`--twin-config`) cannot be read or is invalid.
    #[error("{}", twin_config_message(.path, .source))]
    TwinConfig {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: twin::model::ConfigError,
    },
    /// A sweep that cannot start (a bad `--vary`, an unknown path, a plan too large).
    #[error(transparent)]
    Sweep(Box<crate::sweep::run::SweepError>),
    /// Sweep shards that cannot be merged (unreadable, of another sweep, incomplete).
    #[error(transparent)]
    Merge(Box<crate::sweep::MergeError>),
    /// A sweep's outputs could not be written.
    #[error(transparent)]
    Output(Box<crate::sweep::run::OutputError>),
    /// The live view could not start (`--live`).
    #[error(transparent)]
    Live(#[from] crate::live::LiveError),
    /// A fit that cannot run (a `--param` that cannot be fitted, logs with nothing to fit).
    #[error(transparent)]
    Fit(#[from] crate::conform::fit::FitError),
    /// The command line asks for something that cannot be done.
    #[error("{0}")]
    Usage(String),
    /// The target is unavailable (no interface, no `twin` binary, a silent target).
    #[error("{0}")]
    Target(String),
}

/// The `--twin-config` error, naming the file once (a read or parse error names it already).
fn twin_config_message(path: &Path, source: &twin::model::ConfigError) -> String {
    match source {
        twin::model::ConfigError::Invalid { .. } => {
            format!("--twin-config {}: {source}", path.display())
        }
        _ => format!("--twin-config: {source}"),
    }
}

// The sweep's errors are boxed: they carry paths and lists, and every command returns a
// `CliError`.
impl From<crate::sweep::run::SweepError> for CliError {
    fn from(e: crate::sweep::run::SweepError) -> Self {
        Self::Sweep(Box::new(e))
    }
}

impl From<crate::sweep::MergeError> for CliError {
    fn from(e: crate::sweep::MergeError) -> Self {
        Self::Merge(Box::new(e))
    }
}

impl From<crate::sweep::run::OutputError> for CliError {
    fn from(e: crate::sweep::run::OutputError) -> Self {
        Self::Output(Box::new(e))
    }
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Target(_) => exit::TARGET_UNAVAILABLE,
            Self::Output(_) => exit::OUTPUT_FAILED,
            Self::Scenarios { .. }
            | Self::Scenario(_)
            | Self::Read(_)
            | Self::Offline(_)
            | Self::Incomplete { .. }
            | Self::TwinConfig { .. }
            | Self::Sweep(_)
            | Self::Merge(_)
            | Self::Live(_)
            | Self::Fit(_)
            | Self::Usage(_) => exit::INVALID,
        }
    }

    /// Prints the error on stderr: scenario errors with their source snippet.
    fn print(self) {
        match self {
            Self::Scenario(e) => crate::warn!("{:?}", miette::Report::new(e)),
            e => crate::warn!("error: {e}"),
        }
    }
}

/// Parses the command line and runs it.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Conform(args) => conform::conform(&args),
        Command::Fit(args) => conform::fit(&args),
        Command::Validate { paths } => validate(&paths),
        Command::Check {
            log,
            scenario,
            allow_incomplete,
            run,
        } => {
            let options = crate::offline::CheckOptions {
                allow_incomplete,
                run,
            };
            check(&log, &scenario, &options)
        }
        Command::CompareLog(args) => crate::compare::main(&args),
        Command::DecodeLog(args) => crate::compare::decode_log(&args),
        Command::CompareTraces(args) => Ok(crate::traces::main(&args)),
        Command::Seal(args) => crate::compare::seal(&args),
        Command::Schema { sequence } => {
            let schema = if sequence {
                scenario::sequence_schema_json()
            } else {
                scenario::schema_json()
            };
            crate::say!("{schema}");
            Ok(exit::OK)
        }
    };
    ExitCode::from(result.unwrap_or_else(|e| {
        let code = e.exit_code();
        e.print();
        code
    }))
}

fn check(
    log: &Path,
    scenario_path: &Path,
    options: &crate::offline::CheckOptions,
) -> Result<u8, CliError> {
    use std::fmt::Write as _;
    let scenario = scenario::load(scenario_path)?;
    let report = crate::offline::check_log(log, &scenario, options)?;
    let (outcome, summary) = report.outcome(&scenario);
    let run = match report.run.checked_sub(1).and_then(|i| report.runs.get(i)) {
        Some(start) if report.runs.len() > 1 => {
            format!(" (run {} of {}, {start})", report.run, report.runs.len())
        }
        _ => String::new(),
    };
    let mut out = format!(
        "{} {}{run}: {} frames over {:.3} s against scenario `{}`: {summary}\n",
        report.label(outcome),
        log.display(),
        report.frames,
        report.span.as_secs_f64(),
        scenario.name
    );
    let mut lines = Vec::new();
    crate::report::checks(&report.checks, &mut lines);
    out.push_str(&String::from_utf8_lossy(&lines));
    if report.error_frames + report.foreign_frames > 0 {
        let _ = writeln!(
            out,
            "note: {} error frame(s) and {} CAN FD/XL frame(s) (foreign to this classic-CAN protocol) counted by bus health",
            report.error_frames, report.foreign_frames
        );
    }
    if !report.overrides_skipped.is_empty() {
        let steps: Vec<String> = report
            .overrides_skipped
            .iter()
            .map(|(i, k)| format!("{i} ({k})"))
            .collect();
        let _ = writeln!(
            out,
            "note: a log has no step timeline, so the check overrides of steps {} were not applied",
            steps.join(", ")
        );
    }
    // A closed pipe (`… | head -1`) is not an error of the check.
    let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), out.as_bytes());
    Ok(if outcome.ok() {
        exit::OK
    } else {
        exit::CHECK_FAILED
    })
}

/// Discovers and loads every scenario under `paths`; every invalid file is printed.
fn load_all(paths: &[PathBuf]) -> Result<Vec<Job>, CliError> {
    let mut jobs = Vec::new();
    let mut bad = 0;
    for path in scenario::discover(paths)? {
        match scenario::load_cases(&path) {
            Ok(cases) => jobs.extend(cases.into_iter().map(|scenario| Job {
                path: path.clone(),
                scenario,
            })),
            Err(e) => {
                bad += 1;
                crate::warn!("{:?}", miette::Report::new(e));
            }
        }
    }
    if bad > 0 {
        return Err(CliError::Scenarios { count: bad });
    }
    if jobs.is_empty() {
        return Err(CliError::Usage(format!(
            "no scenario files (*.yaml, *.yml) in {}",
            paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(crate::suite::unique(jobs)?)
}

fn validate(paths: &[PathBuf]) -> Result<u8, CliError> {
    let jobs = load_all(paths)?;
    for j in &jobs {
        crate::say!(
            "ok  {}  ({} steps)",
            j.path.display(),
            j.scenario.steps.len()
        );
    }
    crate::say!("{} scenario(s) valid", jobs.len());
    Ok(exit::OK)
}
