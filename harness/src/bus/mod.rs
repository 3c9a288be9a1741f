//! Scenarios on a real bus (`run --bus ADDRESS`): one at a time, in real time, against
//! whatever answers there — `twin serve` (started per scenario with `--spawn-twin`) or real
//! boards. The path takes any [`Transport`]: [`BusAddress`] parses `--bus` and opens it.

mod address;
mod spawned;
mod watched;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hil_time::DurationNs;
use transport::socketcan::PinnedThread;
use transport::{Transport, TransportError};

pub use self::address::{BusAddress, SocketCanIo};
pub use self::spawned::TwinProcess;
pub use self::watched::Watched;
use crate::runner::{self, INTERRUPTED, NullSink, RunError, ScenarioReport, Sink};
use crate::scenario::model::{Fault, StepKind};
use crate::suite::Job;

/// Set by the Ctrl-C handler (besides [`INTERRUPTED`]), so that a stop the harness raised
/// itself for a silent target is not taken for the user's.
pub static USER_INTERRUPTED: AtomicBool = AtomicBool::new(false);

impl BusAddress {
    /// Holds the run's thread (the one that sends) on one CPU for the scenario, where the
    /// bus needs it: vcan keeps a sender's frames in order only within one CPU's backlog
    /// ([`PinnedThread`]); pinned after the recorder's writer thread is started, so that
    /// the writer stays free to run on the other CPUs. Best effort: a thread that cannot
    /// be pinned runs unpinned, with a warning. A network link keeps its own order.
    fn pin_sender(&self) -> Option<PinnedThread> {
        match self {
            Self::SocketCan { .. } => PinnedThread::here()
                .map_err(|e| crate::warn!("warning: {e}; frames on vcan may arrive out of order"))
                .ok(),
            Self::Socketcand { .. } | Self::Cannelloni { .. } => None,
        }
    }
}

/// How a real-bus run is set up.
#[derive(Debug, Clone)]
pub struct BusOptions {
    /// Where the target is.
    pub bus: BusAddress,
    /// Start `twin serve` (found next to this binary) for each scenario, stop it after.
    pub spawn_twin: Option<PathBuf>,
    /// The spawned twin's configuration file.
    pub twin_config: Option<PathBuf>,
    /// The target counts as silent after this long without a frame.
    pub silence: Duration,
    /// How long to wait for the target's first frame before a scenario starts.
    pub first_frame: Duration,
    /// A twin in lockstep beside the target (`--shadow`).
    pub shadow: Option<ShadowOptions>,
    /// How a SocketCAN interface is driven (`--socketcan-io`); network links ignore it.
    pub socketcan_io: SocketCanIo,
}

/// A shadow run's settings (`--shadow`, `--shadow-abort`, `--twin-config`).
#[derive(Debug, Clone)]
pub struct ShadowOptions {
    /// The shadow twin's configuration, before each scenario's carcass and `twin:`.
    pub base: twin::Config,
    /// Abort the scenario with the E-stop at the first divergence.
    pub abort: bool,
}

/// Why a scenario is not run on a real bus, if it is not. With a spawned twin
/// (`--spawn-twin`) every scenario runs: its injections go to the twin's control channel.
/// Without one (real boards, or a twin started by someone else) scenarios that inject a
/// twin fault are skipped. A `clear_fault` needs no rule of its own: validation puts an
/// `inject` of its fault before it, which decides.
pub fn skip_reason(job: &Job, twin_spawned: bool) -> Option<String> {
    if twin_spawned {
        return None;
    }
    if let Some((path, _)) = job.scenario.twin.first() {
        return Some(format!(
            "skipped: sets the twin's `{path}` (`twin:`): run with --spawn-twin or in-process"
        ));
    }
    job.scenario.steps.iter().find_map(|s| match s.kind {
        // The harness stops its own heartbeat: that works on any bus.
        StepKind::Inject {
            fault: Fault::HeartbeatStop,
        } => None,
        StepKind::Inject { .. } => Some(format!(
            "skipped: needs a twin (fault injection, `inject` at line {}): run with --spawn-twin or in-process",
            s.line
        )),
        _ => None,
    })
}

/// The `twin` binary next to the running `harness` binary.
pub fn twin_next_to_me() -> Result<PathBuf, String> {
    let exe =
        std::env::current_exe().map_err(|e| format!("cannot find the harness binary: {e}"))?;
    let twin = exe.with_file_name("twin");
    if twin.is_file() {
        Ok(twin)
    } else {
        Err(format!(
            "--spawn-twin: no `twin` binary at {} (build it: cargo build -p twin, same profile)",
            twin.display()
        ))
    }
}

/// Waits up to `limit` for any frame from the target.
fn wait_for_target(bus: &mut dyn Transport, limit: Duration) -> Result<(), TransportError> {
    let give_up = bus.now() + DurationNs(u64::try_from(limit.as_nanos()).unwrap_or(u64::MAX));
    let mut rx = Vec::new();
    while bus.now() < give_up {
        let step = (bus.now() + DurationNs::from_ms(10)).min(give_up);
        bus.advance(step, &mut rx)?;
        if !rx.is_empty() {
            return Ok(());
        }
    }
    Err(TransportError::TargetSilent {
        iface: bus.describe(),
        silent_ms: u64::try_from(limit.as_millis()).unwrap_or(u64::MAX),
    })
}

/// Runs one scenario on the bus: (starts the twin,) waits for the target, runs, records.
pub fn run_on_bus(
    job: &Job,
    seed: u64,
    out_dir: Option<&Path>,
    opts: &BusOptions,
) -> Result<ScenarioReport, RunError> {
    let address = match opts.spawn_twin {
        Some(_) => opts.bus.for_spawned_twin()?,
        None => opts.bus.clone(),
    };
    let mut twin = match &opts.spawn_twin {
        Some(path) => Some(TwinProcess::spawn(
            path,
            &address,
            seed,
            opts.twin_config.as_deref(),
            &job.scenario,
        )?),
        None => None,
    };
    let control = twin.as_mut().and_then(TwinProcess::take_control);
    let mut bus = address.open(control, opts.first_frame, opts.socketcan_io)?;
    wait_for_target(&mut *bus, opts.first_frame)?;
    let mut watched = Watched::new(bus, opts.silence);
    let result = run_watched(job, seed, out_dir, &mut watched, (opts, &address)).map(|mut r| {
        r.ticks = Some(watched.ticks().clone());
        r
    });
    if let Some(problems) = watched.link_problems() {
        crate::warn!("warning: {}: {problems}", job.scenario.name);
    }
    if let Some(t) = twin.as_mut() {
        t.stop();
    }
    match watched.gone(&address) {
        Some(gone) => {
            if !USER_INTERRUPTED.load(Ordering::Relaxed) {
                INTERRUPTED.store(false, Ordering::Relaxed);
            }
            Err(RunError::Transport(gone))
        }
        None => result,
    }
}

/// The run itself, recorded unless `out_dir` is `None`; the recording is finished
/// whatever the run did (it is most needed after a failure).
fn run_watched(
    job: &Job,
    seed: u64,
    out_dir: Option<&Path>,
    watched: &mut Watched<Box<dyn Transport>>,
    (opts, bus): (&BusOptions, &BusAddress),
) -> Result<ScenarioReport, RunError> {
    let shadow = opts.shadow.as_ref();
    let Some(dir) = out_dir else {
        let _pinned = bus.pin_sender();
        return run_maybe_shadowed(job, seed, watched, shadow, &mut NullSink);
    };
    let mut rec =
        crate::record::Recorder::create(dir, job, seed, &watched.describe(), &bus.log_iface())?;
    let pinned = bus.pin_sender();
    let report = run_maybe_shadowed(job, seed, watched, shadow, &mut rec as &mut dyn Sink);
    drop(pinned);
    let files = rec.finish(report.as_ref().ok());
    let mut report = report?;
    report.recording = Some(files?.mcap.display().to_string());
    Ok(report)
}

/// The run, with a shadow twin beside it when asked for (its verdict folded into the
/// run's: [`crate::conform::shadow::fold_into`]).
///
/// # Errors
/// The run's, or the scenario's `twin:` values that do not fit the shadow's configuration.
pub fn run_maybe_shadowed<T: Transport + ?Sized>(
    job: &Job,
    seed: u64,
    target: &mut T,
    shadow: Option<&ShadowOptions>,
    sink: &mut dyn Sink,
) -> Result<ScenarioReport, RunError> {
    use crate::conform::{self, shadow::Shadow};
    let Some(opts) = shadow else {
        return runner::run(&job.scenario, seed, target, sink);
    };
    let cfg = conform::twin_for(&job.scenario, &opts.base).map_err(RunError::TwinConfig)?;
    let thresholds = job.scenario.conformance.clone();
    let mut twin = Shadow::new(cfg, seed, thresholds, opts.abort);
    let mut report = runner::run_shadowed(&job.scenario, seed, target, &mut twin, sink)?;
    let judged = twin.finish(report.sim);
    conform::shadow::fold_into(&mut report, &judged);
    Ok(report)
}

/// Whether an error means the bus or target is gone (so the rest of the suite is not run).
pub fn target_gone(e: &RunError) -> bool {
    matches!(e, RunError::Transport(_))
}

/// Asks on the terminal before drives are enabled on a bus that may carry real boards.
/// `Ok(())` to go ahead; `Err(message)` to refuse (exit code 2).
pub fn confirm_bench(bus: &BusAddress, twin_spawned: bool, yes: bool) -> Result<(), String> {
    use std::io::{BufRead, IsTerminal, Write};
    if yes || !bus.may_carry_boards(twin_spawned) {
        return Ok(());
    }
    let iface = bus.to_string();
    if !std::io::stdin().is_terminal() {
        return Err(format!(
            "{iface} may carry real boards: the scenarios enable the drives. Refusing without a terminal to confirm on; pass --yes once the E-stop is wired and within reach (docs/vcan.md)"
        ));
    }
    crate::warn_partial!(
        "About to ENABLE THE DRIVES of the boards on {iface}. Is the E-stop wired and within reach, and the gripper clear? Type `yes` to go on: "
    );
    let _ = std::io::stderr().flush();
    let mut line = String::new();
    let _ = std::io::stdin().lock().read_line(&mut line);
    if line.trim() == "yes" {
        Ok(())
    } else {
        Err("not confirmed: nothing was sent".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(rel: &str) -> Job {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios")
            .join(rel);
        Job {
            scenario: crate::scenario::load(&path).unwrap(),
            path,
        }
    }

    #[test]
    fn injection_scenarios_are_skipped_only_without_a_spawned_twin() {
        let tendon = job("negative/tendon-break.yaml");
        let why = skip_reason(&tendon, false).expect("skipped on real boards");
        assert!(why.contains("`inject` at line 20"), "{why}");
        assert!(why.contains("--spawn-twin"), "{why}");
        assert_eq!(skip_reason(&tendon, true), None);
        // The harness's own fault (its heartbeat) runs on any bus.
        let heartbeat = job("negative/heartbeat-loss.yaml");
        assert_eq!(skip_reason(&heartbeat, false), None);
        assert_eq!(skip_reason(&job("full-cycle.yaml"), false), None);
    }
}
