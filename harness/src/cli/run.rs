//! `harness run`: the suite in-process (all cores, virtual time) or on a real bus (one
//! scenario at a time, real time), then the terminal report, JUnit and the exit code.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;

use super::{CliError, load_all};
use crate::bus::{self, BusAddress};
use crate::exit;
use crate::report;
use crate::runner::{RunError, ScenarioReport};
use crate::suite::{self, Job, Partition};

#[derive(Debug, clap::Args)]
pub(super) struct RunArgs {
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
    /// Also serve the recording's channels live over the Foxglove WebSocket protocol on
    /// ADDR (default 127.0.0.1:8765; 0.0.0.0:PORT to be seen from other machines): in
    /// Foxglove, "Open connection" → "Foxglove WebSocket" → ws://ADDR.
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = crate::live::DEFAULT_ADDR, conflicts_with = "no_record")]
    live: Option<String>,
    /// Run only the scenario of this name (repeat for more): one case of a file with
    /// `parameters:`, as the replay line names it (`'grasp-speeds[speed_mm_s=15]'`).
    #[arg(long, value_name = "NAME")]
    only: Vec<String>,
    /// Run only shard M of N (1-based), e.g. `--partition 2/3`.
    #[arg(long)]
    partition: Option<Partition>,
    /// Worker threads, 1 to 256 (default: all cores; always 1 with --bus).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
    jobs: Option<u16>,
    /// Run in real time on this bus against whatever answers there, one scenario at a
    /// time: a SocketCAN interface (`vcan0`, `can0`), `socketcand://HOST[:PORT]/BUS` or
    /// `cannelloni://HOST[:PORT][?local=ADDR:PORT]` (port 0 with --spawn-twin: a free
    /// loopback port). Scenarios that inject faults are skipped without --spawn-twin.
    #[arg(long, value_name = "ADDRESS")]
    bus: Option<BusAddress>,
    /// With --bus: start `twin serve` (the `twin` binary next to this one) for each
    /// scenario, with the scenario's seed, and stop it afterwards.
    #[arg(long, requires = "bus")]
    spawn_twin: bool,
    /// The twin's configuration file, as `twin serve --config FILE` reads it (YAML or JSON:
    /// `model:`, `boards:`, `faults:`; missing keys keep their defaults): the in-process twin
    /// is built from it, a `--spawn-twin` twin is started with it. Each scenario's `carcass:`
    /// replaces the file's `model.carcass` section. Not with --bus alone: real boards take
    /// no twin configuration.
    #[arg(long, value_name = "FILE")]
    twin_config: Option<PathBuf>,
    /// With --bus: run a twin in lockstep beside the target, fed every command the harness
    /// sends; its predictions are recorded (`/twin/<Message>`) beside the measurements and
    /// a divergence beyond the scenario's `conformance:` bands fails the scenario. The
    /// twin is built from --twin-config (e.g. a fitted one) and each scenario's carcass.
    #[arg(long, requires = "bus")]
    shadow: bool,
    /// With --shadow: abort the scenario with the emergency stop at the first divergence,
    /// as a failed safety check does.
    #[arg(long, requires = "shadow")]
    shadow_abort: bool,
    /// With --bus where real boards may be (an interface not named `vcan*`, a network link
    /// without --spawn-twin): do not ask before enabling drives.
    #[arg(long, requires = "bus")]
    yes: bool,
    /// With --bus: the target counts as silent (exit 3) after this long without a frame,
    /// 20 ms (two status periods) to 60 000 ms.
    #[arg(long, default_value_t = 200, value_name = "MS",
          value_parser = clap::value_parser!(u64).range(20..=60_000))]
    silence_ms: u64,
    /// With --bus: how long to wait for the target's first frame, more than 0 and at most
    /// 600 s (default 2 s, 10 s with --spawn-twin).
    #[arg(long, value_name = "S", value_parser = seconds_up_to_600)]
    first_frame_s: Option<f64>,
    /// With --bus on a SocketCAN interface: how it is driven. `tokio` (the default): a
    /// tokio runtime in a thread of its own owns the socket, as for the network links, and
    /// the run waits on its queue. `ppoll`: the run's own thread reads the socket and
    /// sleeps in ppoll. Each run prints its tick lateness; the vcan tier measures both
    /// (README, "SocketCAN on tokio").
    #[arg(long, requires = "bus", value_enum, value_name = "HOW")]
    socketcan_io: Option<bus::SocketCanIo>,
}

type Results = Vec<Result<ScenarioReport, RunError>>;

/// A number of seconds in (0, 600]: NaN, infinities, zero and negatives are refused.
fn seconds_up_to_600(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 && v <= 600.0 {
        Ok(v)
    } else {
        Err(format!("{s} s is outside (0, 600] s"))
    }
}

pub(super) fn run(args: RunArgs) -> Result<u8, CliError> {
    let base = twin_config(&args)?;
    let mut jobs = load_all(&args.paths)?;
    if !args.only.is_empty() {
        let names: Vec<String> = jobs.iter().map(|j| j.scenario.name.clone()).collect();
        if let Some(missing) = args.only.iter().find(|n| !names.contains(n)) {
            return Err(CliError::Usage(format!(
                "--only {missing}: no scenario of that name here; the names are: {}",
                names.join(", ")
            )));
        }
        jobs.retain(|j| args.only.contains(&j.scenario.name));
    }
    let found = jobs.len();
    if let Some(p) = args.partition {
        jobs = jobs
            .into_iter()
            .enumerate()
            .filter(|(i, _)| p.contains(*i))
            .map(|(_, j)| j)
            .collect();
        if jobs.is_empty() {
            // More shards than scenarios: this machine has nothing to do, which is fine.
            crate::say!(
                "shard {}/{} has no scenario ({found} in all): nothing to run",
                p.index,
                p.of
            );
            return Ok(exit::OK);
        }
    }
    // Ctrl-C (and SIGTERM): the running scenarios send the E-stop, finish their recordings
    // and report; the exit code is then 130.
    if let Err(e) = ctrlc::set_handler(|| {
        bus::USER_INTERRUPTED.store(true, Ordering::Relaxed);
        crate::runner::INTERRUPTED.store(true, Ordering::Relaxed);
    }) {
        crate::warn!("warning: no Ctrl-C handler ({e}): an interrupt will not send the E-stop");
    }
    if let Some(addr) = &args.live {
        let server = crate::live::serve(addr)?;
        crate::say!(
            "live view on {} (Foxglove: Open connection → Foxglove WebSocket)",
            server.url()
        );
        if args.bus.is_none() {
            crate::say!(
                "note: in-process runs go far faster than real time; to watch at the bench's pace \
                 run with --bus (and --spawn-twin)"
            );
        }
    }
    match args.bus.clone() {
        Some(address) => run_bus(&args, address, jobs, &base),
        None => Ok(run_in_process(&args, &jobs, &base)),
    }
}

/// The twin's configuration: `--twin-config`'s file, read and validated here also for a
/// spawned twin (which reads it again), so a bad file stops the run before its first
/// scenario; else the defaults.
fn twin_config(args: &RunArgs) -> Result<twin::Config, CliError> {
    let Some(path) = &args.twin_config else {
        return Ok(twin::Config::default());
    };
    if args.bus.is_some() && !args.spawn_twin && !args.shadow {
        return Err(CliError::Usage(
            "--twin-config configures a twin: with --bus it needs --spawn-twin or --shadow \
             (real boards take no twin configuration)"
                .into(),
        ));
    }
    twin::Config::from_file(path).map_err(|source| CliError::TwinConfig {
        path: path.clone(),
        source,
    })
}

fn run_in_process(args: &RunArgs, jobs: &[Job], base: &twin::Config) -> u8 {
    let threads = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    );
    let out_dir = (!args.no_record).then_some(args.out.as_path());
    let progress = report::Progress::new(jobs.len() as u64, std::io::stderr().is_terminal());
    let start = std::time::Instant::now();
    let results = suite::run_all(
        jobs,
        threads,
        |job| suite::run_in_process(job, suite::seed_of(job, args.seed), out_dir, base),
        |job, r| progress.finished(job, r),
    );
    progress.clear();
    let wall_s = start.elapsed().as_secs_f64();
    let summary = report::print(
        jobs,
        &results,
        wall_s,
        args.twin_config.as_deref(),
        &mut std::io::stdout(),
    );
    let cases: Vec<_> = jobs
        .iter()
        .zip(&results)
        .map(|(j, r)| (j, report::Case::Ran(r)))
        .collect();
    finish(args, &cases, summary)
}

fn bus_options(args: &RunArgs, address: BusAddress) -> Result<bus::BusOptions, CliError> {
    let spawn_twin = args
        .spawn_twin
        .then(bus::twin_next_to_me)
        .transpose()
        .map_err(CliError::Target)?;
    if args.socketcan_io.is_some() && !matches!(address, BusAddress::SocketCan { .. }) {
        return Err(CliError::Usage(format!(
            "--socketcan-io is for a SocketCAN interface (vcan0, can0), not {address}: leave it out (a network link is always driven by tokio)"
        )));
    }
    let default_first_frame_s = if spawn_twin.is_some() { 10.0 } else { 2.0 };
    Ok(bus::BusOptions {
        bus: address,
        first_frame: Duration::from_secs_f64(args.first_frame_s.unwrap_or(default_first_frame_s)),
        spawn_twin,
        twin_config: args.spawn_twin.then(|| args.twin_config.clone()).flatten(),
        silence: Duration::from_millis(args.silence_ms),
        shadow: None,
        socketcan_io: args.socketcan_io.unwrap_or_default(),
    })
}

fn run_bus(
    args: &RunArgs,
    address: BusAddress,
    jobs: Vec<Job>,
    base: &twin::Config,
) -> Result<u8, CliError> {
    bus::confirm_bench(&address, args.spawn_twin, args.yes).map_err(CliError::Usage)?;
    let mut opts = bus_options(args, address)?;
    opts.shadow = args.shadow.then(|| bus::ShadowOptions {
        base: base.clone(),
        abort: args.shadow_abort,
    });
    let spawned = opts.spawn_twin.is_some();
    let (skipped, jobs): (Vec<Job>, Vec<Job>) = jobs
        .into_iter()
        .partition(|j| bus::skip_reason(j, spawned).is_some());
    for j in &skipped {
        crate::say!(
            "SKIP  {:<28} {}",
            j.scenario.name,
            bus::skip_reason(j, spawned).unwrap_or_default()
        );
    }
    let start = std::time::Instant::now();
    let results = run_one_by_one(args, &opts, &jobs);
    let ran = &jobs[..results.len()];
    let summary = report::print(
        ran,
        &results,
        start.elapsed().as_secs_f64(),
        args.twin_config.as_deref(),
        &mut std::io::stdout(),
    );
    if !skipped.is_empty() {
        crate::say!(
            "{} skipped on {} (fault injection needs a twin: run them with --spawn-twin or without --bus)",
            skipped.len(),
            opts.bus
        );
    }
    let not_run = "not run: the target was gone or the run was interrupted before its turn";
    let cases: Vec<_> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| match results.get(i) {
            Some(r) => (j, report::Case::Ran(r)),
            None => (j, report::Case::Skipped(not_run.into())),
        })
        .chain(skipped.iter().map(|j| {
            let why = bus::skip_reason(j, spawned).unwrap_or_default();
            (j, report::Case::Skipped(why))
        }))
        .collect();
    Ok(finish(args, &cases, summary))
}

/// The scenarios in order, until the user interrupts or the target is gone.
fn run_one_by_one(args: &RunArgs, opts: &bus::BusOptions, jobs: &[Job]) -> Results {
    let out_dir = (!args.no_record).then_some(args.out.as_path());
    let progress = report::Progress::new(jobs.len() as u64, std::io::stderr().is_terminal());
    let mut results = Vec::with_capacity(jobs.len());
    for job in jobs {
        if bus::USER_INTERRUPTED.load(Ordering::Relaxed) {
            break;
        }
        let r = bus::run_on_bus(job, suite::seed_of(job, args.seed), out_dir, opts);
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
                crate::warn!("error: {e}; the remaining {left} scenario(s) were not run");
            }
            break;
        }
    }
    progress.clear();
    results
}

/// Writes the JUnit report (if asked for) and picks the exit code.
fn finish(args: &RunArgs, cases: &[(&Job, report::Case<'_>)], summary: report::Summary) -> u8 {
    let junit_failed = args.junit.as_ref().is_some_and(|path| {
        let failed = report::write_junit(path, cases, args.twin_config.as_deref());
        if let Err(e) = &failed {
            crate::warn!(
                "error: failed to write JUnit report {}: {e}",
                path.display()
            );
        }
        failed.is_err()
    });
    if bus::USER_INTERRUPTED.load(Ordering::Relaxed) {
        exit::INTERRUPTED
    } else if junit_failed && summary.errors == 0 {
        exit::OUTPUT_FAILED
    } else {
        summary.exit_code()
    }
}
