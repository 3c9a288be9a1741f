//! The `harness` command line. `main` only calls [`main`].

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clap::{Parser, Subcommand};

use crate::bus;
use crate::exit;
use crate::report;
use crate::scenario;
use crate::suite::{self, Job, Partition};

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
    Run(RunArgs),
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
    },
    /// Validate scenario files without running them.
    Validate {
        /// Scenario files or folders.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
    },
    /// Print the JSON Schema (draft-07) of scenario files, for editors.
    Schema,
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    /// Scenario files or folders (searched recursively for *.yaml).
    #[arg(default_value = "scenarios")]
    paths: Vec<PathBuf>,
    /// Seed for scenarios that do not set their own.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write a JUnit XML report here.
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Folder for recordings (one set per scenario).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Do not record.
    #[arg(long)]
    no_record: bool,
    /// Run only shard M of N (1-based), e.g. `--partition 2/3`.
    #[arg(long)]
    partition: Option<Partition>,
    /// Worker threads (default: all cores; always 1 with --bus).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run in real time on this SocketCAN interface (`vcan0`, `can0`) against whatever
    /// answers there, one scenario at a time. Scenarios that inject faults are skipped.
    #[arg(long, value_name = "IFACE")]
    bus: Option<String>,
    /// With --bus: start `twin serve` (the `twin` binary next to this one) for each
    /// scenario, with the scenario's seed, and stop it afterwards.
    #[arg(long, requires = "bus")]
    spawn_twin: bool,
    /// With --spawn-twin: the twin's configuration file (`twin serve --config FILE`).
    #[arg(long, requires = "spawn_twin", value_name = "FILE")]
    twin_config: Option<PathBuf>,
    /// With --bus on an interface that is not `vcan*`: do not ask before enabling drives.
    #[arg(long, requires = "bus")]
    yes: bool,
    /// With --bus: the target counts as silent (exit 3) after this long without a frame.
    #[arg(long, default_value_t = 200, value_name = "MS")]
    silence_ms: u64,
    /// With --bus: how long to wait for the target's first frame (default 2 s, 10 s with
    /// --spawn-twin).
    #[arg(long, value_name = "S")]
    first_frame_s: Option<f64>,
}

/// Parses the command line and runs it.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    ExitCode::from(match cli.command {
        Command::Run(args) => run(args),
        Command::Validate { paths } => validate(&paths),
        Command::Check { log, scenario } => check(&log, &scenario),
        Command::CompareLog(args) => crate::compare::main(&args),
        Command::DecodeLog(args) => crate::compare::decode_log(&args),
        Command::CompareTraces(args) => crate::traces::main(&args),
        Command::Seal(args) => crate::compare::seal(&args),
        Command::Schema => {
            println!("{}", scenario::schema_json());
            exit::OK
        }
    })
}

fn check(log: &std::path::Path, scenario_path: &std::path::Path) -> u8 {
    let scenario = match scenario::load(scenario_path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{:?}", miette::Report::new(e));
            return exit::INVALID;
        }
    };
    let report = match crate::offline::check_log(log, &scenario) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return exit::INVALID;
        }
    };
    let (outcome, summary) = report.outcome(&scenario);
    println!(
        "{} {}: {} frames over {:.3} s against scenario `{}`: {summary}",
        crate::report::label(outcome).trim_end(),
        log.display(),
        report.frames,
        report.span_ns as f64 * 1e-9,
        scenario.name
    );
    for c in report.checks.iter().filter(|c| c.enabled) {
        match &c.first {
            Some(v) => println!(
                "      ✗ {}: {} violation(s), first {v}",
                c.check, c.violations
            ),
            None => println!("      ✓ {}", c.check),
        }
    }
    if !report.overrides_skipped.is_empty() {
        let steps: Vec<String> = report
            .overrides_skipped
            .iter()
            .map(|(i, k)| format!("{i} ({k})"))
            .collect();
        println!(
            "note: a log has no step timeline, so the check overrides of steps {} were not applied",
            steps.join(", ")
        );
    }
    if outcome.ok() {
        exit::OK
    } else {
        exit::CHECK_FAILED
    }
}

fn load_all(paths: &[PathBuf]) -> Result<Vec<Job>, u8> {
    let files = match scenario::discover(paths) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{:?}", miette::Report::new(e));
            return Err(exit::INVALID);
        }
    };
    let mut jobs = Vec::new();
    let mut bad = 0;
    for path in files {
        match scenario::load(&path) {
            Ok(scenario) => jobs.push(Job { path, scenario }),
            Err(e) => {
                bad += 1;
                eprintln!("{:?}", miette::Report::new(e));
            }
        }
    }
    if bad > 0 {
        eprintln!("error: {bad} invalid scenario file(s); nothing was run");
        return Err(exit::INVALID);
    }
    Ok(jobs)
}

fn validate(paths: &[PathBuf]) -> u8 {
    match load_all(paths) {
        Ok(jobs) => {
            for j in &jobs {
                println!(
                    "ok  {}  ({} steps)",
                    j.path.display(),
                    j.scenario.steps.len()
                );
            }
            println!("{} scenario(s) valid", jobs.len());
            exit::OK
        }
        Err(code) => code,
    }
}

fn run(args: RunArgs) -> u8 {
    let jobs = match load_all(&args.paths) {
        Ok(j) => j,
        Err(code) => return code,
    };
    let jobs: Vec<Job> = match args.partition {
        Some(p) => jobs
            .into_iter()
            .enumerate()
            .filter(|(i, _)| p.contains(*i))
            .map(|(_, j)| j)
            .collect(),
        None => jobs,
    };
    if jobs.is_empty() {
        eprintln!("error: no scenarios found in {:?}", args.paths);
        return exit::INVALID;
    }
    // Ctrl-C (and SIGTERM): the running scenarios send the E-stop, finish their recordings
    // and report; the exit code is then 130.
    if let Err(e) = ctrlc::set_handler(|| {
        bus::USER_INTERRUPTED.store(true, Ordering::Relaxed);
        crate::runner::INTERRUPTED.store(true, Ordering::Relaxed);
    }) {
        eprintln!("warning: no Ctrl-C handler ({e}): an interrupt will not send the E-stop");
    }
    if let Some(iface) = args.bus.clone() {
        return run_bus(&args, &iface, jobs);
    }
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let out_dir = (!args.no_record).then_some(args.out.as_path());
    let progress = report::Progress::new(jobs.len() as u64, std::io::stderr().is_terminal());
    let start = std::time::Instant::now();
    let results = suite::run_all(
        &jobs,
        threads,
        |job| suite::run_in_process(job, suite::seed_of(job, args.seed), out_dir),
        |job, r| progress.finished(job, r),
    );
    progress.clear();
    let wall_s = start.elapsed().as_secs_f64();
    let summary = report::print(&jobs, &results, wall_s, &mut std::io::stdout());
    finish(&args, &jobs, &results, summary)
}

fn run_bus(args: &RunArgs, iface: &str, jobs: Vec<Job>) -> u8 {
    if let Err(why) = bus::confirm_bench(iface, args.yes) {
        eprintln!("error: {why}");
        return exit::INVALID;
    }
    let spawn_twin = match args.spawn_twin.then(bus::twin_next_to_me).transpose() {
        Ok(p) => p,
        Err(why) => {
            eprintln!("error: {why}");
            return exit::TARGET_UNAVAILABLE;
        }
    };
    let opts = bus::BusOptions {
        iface: iface.to_string(),
        first_frame: Duration::from_secs_f64(
            args.first_frame_s
                .unwrap_or(if spawn_twin.is_some() { 10.0 } else { 2.0 })
                .max(0.0),
        ),
        spawn_twin,
        twin_config: args.twin_config.clone(),
        silence: Duration::from_millis(args.silence_ms),
    };
    let spawned = opts.spawn_twin.is_some();
    let (skipped, jobs): (Vec<Job>, Vec<Job>) = jobs
        .into_iter()
        .partition(|j| bus::skip_reason(j, spawned).is_some());
    for j in &skipped {
        println!(
            "SKIP  {:<28} {}",
            j.scenario.name,
            bus::skip_reason(j, spawned).unwrap_or_default()
        );
    }
    let out_dir = (!args.no_record).then_some(args.out.as_path());
    let progress = report::Progress::new(jobs.len() as u64, std::io::stderr().is_terminal());
    let start = std::time::Instant::now();
    let mut results = Vec::with_capacity(jobs.len());
    for job in &jobs {
        if bus::USER_INTERRUPTED.load(Ordering::Relaxed) {
            break;
        }
        let r = bus::run_on_bus(job, suite::seed_of(job, args.seed), out_dir, &opts);
        progress.finished(job, &r);
        let gone = r
            .as_ref()
            .err()
            .filter(|e| bus::target_gone(e))
            .map(ToString::to_string);
        results.push(r);
        if let Some(e) = gone {
            let left = jobs.len() - results.len();
            if left > 0 {
                eprintln!("error: {e}; the remaining {left} scenario(s) were not run");
            }
            break;
        }
    }
    progress.clear();
    let ran = &jobs[..results.len()];
    let summary = report::print(
        ran,
        &results,
        start.elapsed().as_secs_f64(),
        &mut std::io::stdout(),
    );
    if !skipped.is_empty() {
        println!(
            "{} skipped on {iface} (fault injection needs a twin: run them with --spawn-twin or without --bus)",
            skipped.len()
        );
    }
    finish(args, ran, &results, summary)
}

/// Writes the JUnit report (if asked for) and picks the exit code.
fn finish(
    args: &RunArgs,
    jobs: &[Job],
    results: &[Result<crate::runner::ScenarioReport, crate::runner::RunError>],
    summary: report::Summary,
) -> u8 {
    if let Some(path) = &args.junit
        && let Err(e) = report::write_junit(path, jobs, results)
    {
        eprintln!(
            "error: failed to write JUnit report {}: {e}",
            path.display()
        );
    }
    if bus::USER_INTERRUPTED.load(Ordering::Relaxed) {
        exit::INTERRUPTED
    } else {
        summary.exit_code()
    }
}
