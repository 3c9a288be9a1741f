//! The `harness` command line. `main` only calls [`main`].

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
    /// Run scenarios (files or folders) against the in-process twin.
    Run(RunArgs),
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
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
}

/// Parses the command line and runs it.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    ExitCode::from(match cli.command {
        Command::Run(args) => run(args),
        Command::Validate { paths } => validate(&paths),
        Command::Schema => {
            println!("{}", scenario::schema_json());
            exit::OK
        }
    })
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
                println!("ok  {}  ({} steps)", j.path.display(), j.scenario.steps.len());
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
        Some(p) => jobs.into_iter().enumerate().filter(|(i, _)| p.contains(*i)).map(|(_, j)| j).collect(),
        None => jobs,
    };
    if jobs.is_empty() {
        eprintln!("error: no scenarios found in {:?}", args.paths);
        return exit::INVALID;
    }
    let threads = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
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
    if let Some(path) = &args.junit {
        if let Err(e) = report::write_junit(path, &jobs, &results) {
            eprintln!("error: failed to write JUnit report {}: {e}", path.display());
        }
    }
    summary.exit_code()
}
