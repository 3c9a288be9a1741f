//! Scenarios on a real bus (`run --bus IFACE`): one at a time, in real time, against
//! whatever answers on the interface — `twin serve` (started per scenario with
//! `--spawn-twin`) or real boards.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use transport::socketcan::{PinnedThread, SocketCanBus};
use transport::{BusStats, Direction, TimedFrame, Transport, TransportError};
use twin::time::{DurationNs, TimeNs};

use crate::runner::{self, INTERRUPTED, NullSink, RunError, ScenarioReport};
use crate::scenario::model::{Fault, StepKind};
use crate::suite::Job;

/// Set by the Ctrl-C handler (besides [`INTERRUPTED`]), so that a stop the harness raised
/// itself for a silent target is not taken for the user's.
pub static USER_INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// How a real-bus run is set up.
#[derive(Debug, Clone)]
pub struct BusOptions {
    /// Interface name.
    pub iface: String,
    /// Start `twin serve` (found next to this binary) for each scenario, stop it after.
    pub spawn_twin: Option<PathBuf>,
    /// The spawned twin's configuration file.
    pub twin_config: Option<PathBuf>,
    /// The target counts as silent after this long without a frame.
    pub silence: Duration,
    /// How long to wait for the target's first frame before a scenario starts.
    pub first_frame: Duration,
}

/// Why a scenario is not run on a real bus, if it is not. With a spawned twin
/// (`--spawn-twin`) every scenario runs: its injections go to the twin's control channel.
/// Without one (real boards, or a twin started by someone else) scenarios that inject a
/// twin fault are skipped.
pub fn skip_reason(job: &Job, twin_spawned: bool) -> Option<String> {
    if twin_spawned {
        return None;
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

/// A `twin serve` child process, stopped (SIGTERM, then SIGKILL) when dropped.
pub struct TwinProcess {
    child: Child,
}

impl TwinProcess {
    /// Starts `twin serve --bus IFACE --seed SEED --control-stdin`, in its own process group
    /// so that a Ctrl-C on the terminal reaches only the harness (which then sends the
    /// E-stop the twin must still be there to see). Its output goes to the harness's stderr;
    /// its stdin is a pipe for fault injections ([`TwinProcess::take_control`]).
    pub fn spawn(
        twin: &Path,
        iface: &str,
        seed: u64,
        config: Option<&Path>,
    ) -> Result<Self, String> {
        use std::os::fd::AsFd;
        use std::os::unix::process::CommandExt;
        let stdout = std::io::stderr()
            .as_fd()
            .try_clone_to_owned()
            .map_or_else(|_| Stdio::null(), Stdio::from);
        let mut cmd = Command::new(twin);
        cmd.args([
            "serve",
            "--bus",
            iface,
            "--seed",
            &seed.to_string(),
            "--control-stdin",
        ]);
        if let Some(config) = config {
            cmd.arg("--config").arg(config);
        }
        let child = cmd
            .stdin(Stdio::piped())
            .stdout(stdout)
            .process_group(0)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", twin.display()))?;
        Ok(Self { child })
    }

    /// The twin's control channel (its stdin), for [`SocketCanBus::with_control`]; once.
    pub fn take_control(&mut self) -> Option<std::process::ChildStdin> {
        self.child.stdin.take()
    }

    /// Whether it has exited already.
    pub fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// SIGTERM, up to 3 s for its summary, then SIGKILL.
    pub fn stop(&mut self) {
        if self.exited().is_some() {
            return;
        }
        if let Ok(pid) = i32::try_from(self.child.id()) {
            let _ = nix::sys::signal::kill(
                nix::unistd::Pid::from_raw(pid),
                nix::sys::signal::Signal::SIGTERM,
            );
        }
        let give_up = Instant::now() + Duration::from_secs(3);
        while Instant::now() < give_up {
            if self.exited().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for TwinProcess {
    fn drop(&mut self) {
        self.stop();
    }
}

/// A real-time transport as the runner needs it.
///
/// - It watches the target: after `silence` without a received frame it stops the run the
///   way Ctrl-C does (the runner sends the E-stop, repeats it and finishes the recording),
///   and remembers why, so the suite reports "target silent" (exit 3).
/// - Its clock reads in whole 1 ms ticks, like the firmware's loop and like virtual time:
///   the runner schedules some frames on exact multiples of its periods (the enable step's
///   DriveControl every 20 ms), which a nanosecond clock would never hit. Frames keep
///   their kernel timestamps, clamped to the current tick.
pub struct Watched<T> {
    inner: T,
    silence: DurationNs,
    last_rx: TimeNs,
    silent_ms: Option<u64>,
}

impl<T: Transport> Watched<T> {
    /// Watches `inner`, which has just been heard from.
    pub fn new(inner: T, silence: Duration) -> Self {
        let last_rx = inner.now();
        Self {
            inner,
            silence: DurationNs(u64::try_from(silence.as_nanos()).unwrap_or(u64::MAX)),
            last_rx,
            silent_ms: None,
        }
    }

    /// How long the target had been silent when the watch stopped the run, if it did.
    pub fn silent_ms(&self) -> Option<u64> {
        self.silent_ms
    }
}

/// The clock's resolution.
const TICK_NS: u64 = 1_000_000;

impl<T: Transport> Transport for Watched<T> {
    fn now(&self) -> TimeNs {
        TimeNs(self.inner.now().0 / TICK_NS * TICK_NS)
    }

    fn send(&mut self, frame: &can_protocol::CanFrame) -> Result<(), TransportError> {
        self.inner.send(frame)
    }

    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        let seen = rx.len();
        self.inner.advance(until, rx)?;
        let now = self.now();
        for f in &mut rx[seen..] {
            f.at = f.at.min(now);
        }
        if let Some(last) = rx[seen..]
            .iter()
            .filter(|f| f.dir == Direction::Rx)
            .map(|f| f.at)
            .max()
        {
            self.last_rx = self.last_rx.max(last);
        }
        let quiet = now.since(self.last_rx);
        if self.silent_ms.is_none() && quiet > self.silence {
            self.silent_ms = Some(quiet.0 / 1_000_000);
            INTERRUPTED.store(true, Ordering::Relaxed);
        }
        Ok(())
    }

    fn is_virtual(&self) -> bool {
        self.inner.is_virtual()
    }

    fn is_bench(&self) -> bool {
        self.inner.is_bench()
    }

    fn stats(&self) -> BusStats {
        self.inner.stats()
    }

    fn describe(&self) -> String {
        self.inner.describe()
    }

    fn inject(&mut self, injection: &twin::Injection) -> Result<(), TransportError> {
        self.inner.inject(injection)
    }
}

/// Holds the run's thread (the one that sends) on one CPU for the scenario, so that vcan
/// keeps its frames in order ([`PinnedThread`]); pinned after the recorder's writer thread
/// is started, so that the writer stays free to run on the other CPUs. Best effort: a
/// thread that cannot be pinned runs unpinned, with a warning.
fn pin_sender() -> Option<PinnedThread> {
    PinnedThread::here()
        .map_err(|e| eprintln!("warning: {e}; frames on vcan may arrive out of order"))
        .ok()
}

/// Waits up to `limit` for any frame from the target.
fn wait_for_target(bus: &mut SocketCanBus, limit: Duration) -> Result<(), TransportError> {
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
    let mut twin = match &opts.spawn_twin {
        Some(path) => Some(
            TwinProcess::spawn(path, &opts.iface, seed, opts.twin_config.as_deref()).map_err(
                |e| {
                    RunError::Transport(TransportError::Io {
                        context: e,
                        source: std::io::Error::other("spawn"),
                    })
                },
            )?,
        ),
        None => None,
    };
    let mut bus = SocketCanBus::open(&opts.iface)?;
    if let Some(control) = twin.as_mut().and_then(TwinProcess::take_control) {
        bus = bus.with_control(Box::new(control));
    }
    wait_for_target(&mut bus, opts.first_frame)?;
    let mut watched = Watched::new(bus, opts.silence);
    let result = match out_dir {
        Some(dir) => {
            let mut rec =
                crate::record::Recorder::create(dir, job, seed, &watched.describe(), &opts.iface)
                    .map_err(RunError::Record)?;
            let pinned = pin_sender();
            let report = runner::run(&job.scenario, seed, &mut watched, &mut rec);
            drop(pinned);
            // Finish the recording whatever the run did: it is most needed after a failure.
            let files = rec.finish();
            report.and_then(|mut r| match files {
                Ok(f) => {
                    r.recording = Some(f.mcap.display().to_string());
                    Ok(r)
                }
                Err(e) => Err(RunError::Record(e)),
            })
        }
        None => {
            let _pinned = pin_sender();
            runner::run(&job.scenario, seed, &mut watched, &mut NullSink)
        }
    };
    if let Some(t) = twin.as_mut() {
        t.stop();
    }
    match watched.silent_ms() {
        Some(silent_ms) => {
            if !USER_INTERRUPTED.load(Ordering::Relaxed) {
                INTERRUPTED.store(false, Ordering::Relaxed);
            }
            Err(RunError::Transport(TransportError::TargetSilent {
                iface: opts.iface.clone(),
                silent_ms,
            }))
        }
        None => result,
    }
}

/// Whether an error means the bus or target is gone (so the rest of the suite is not run).
pub fn target_gone(e: &RunError) -> bool {
    matches!(e, RunError::Transport(_))
}

/// Asks on the terminal before drives are enabled on a bus that may carry real boards.
/// `Ok(())` to go ahead; `Err(message)` to refuse (exit code 2).
pub fn confirm_bench(iface: &str, yes: bool) -> Result<(), String> {
    use std::io::{BufRead, IsTerminal, Write};
    if yes || iface.starts_with("vcan") {
        return Ok(());
    }
    if !std::io::stdin().is_terminal() {
        return Err(format!(
            "{iface} may carry real boards: the scenarios enable the drives. Refusing without a terminal to confirm on; pass --yes once the E-stop is wired and within reach (docs/vcan.md)"
        ));
    }
    eprint!(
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
    use transport::inprocess::InProcessBus;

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

    #[test]
    fn the_watch_passes_injections_on() {
        let twin = twin::Twin::new(twin::Config::default(), 1);
        let mut watched = Watched::new(
            InProcessBus::new(twin, DurationNs::from_ms(1)),
            Duration::from_millis(200),
        );
        watched.inject(&twin::Injection::TendonBreak).unwrap();
        let truth = watched.inner.twin().unwrap().plant().faults().tendon_broken;
        assert_eq!(truth, [true; 3]);
    }
}
