//! `twin serve --bus IFACE`: the virtual boards as their own process on a real bus, in
//! real time. The twin itself stays clock-free: this loop owns the clock and the socket.
//!
//! # Buses
//! One of: `--bus IFACE` (SocketCAN); `--socketcand-listen ADDR` (a socketcand server on
//! TCP: any socketcand client — the harness, python-can's `socketcand` interface — opens
//! `--socketcand-bus`, default `can0`, in raw mode; each client gets every frame the boards
//! send, and every client's frames reach the boards); `--cannelloni-listen ADDR
//! --cannelloni-peer ADDR` (a cannelloni endpoint on UDP). The loop is the same for all:
//! [`ServeBus`] is what it needs of a bus.
//!
//! # Control channel
//! With `--control-stdin`, stdin carries fault injections and their ends, one JSON
//! [`FaultChange`] per line (the format of [`crate::injection`]). A thread reads them and hands
//! them to the loop through a channel, which applies each in the tick it arrived in. A
//! malformed line is reported on stderr (with its line number) and ignored; EOF only means
//! no more injections. This is how `harness run --bus … --spawn-twin` runs `inject` and
//! `clear_fault` steps.

use crate::model::ConfigValue;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use can_bridge::Link;
use can_protocol::CanFrame;
use can_socket::{CanBus, Counters, Payload, RealBus, Received};
use clap::Args;

use super::CliError;
use crate::Twin;
use crate::boards::BoardId;
use crate::injection::{FaultChange, control_line, read_control};
use crate::model::CarcassPreset;
use crate::model::config::CarcassConfig;
use hil_time::DurationNs;

/// `eprintln!` that survives a closed stderr (the serve loop must not die for it).
macro_rules! warn {
    ($($arg:tt)*) => {{
        let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("{}\n", format_args!($($arg)*)));
    }};
}

/// Seconds in (0, 604 800]: NaN, infinities, zero and negatives are refused.
fn run_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 604_800.0 => Ok(v),
        Ok(v) if v.is_finite() => Err(format!("{v:.3e} s is outside (0, 604800] s")),
        _ => Err(format!("`{s}` is not a finite number of seconds")),
    }
}

/// The firmware's loop period.
const TICK: Duration = Duration::from_millis(1);

/// Arguments of `twin serve`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("on").required(true).args(["bus", "socketcand_listen", "cannelloni_listen"])))]
pub struct ServeArgs {
    /// CAN interface to serve on (`vcan0`, `can0`).
    #[arg(long, value_name = "IFACE")]
    pub bus: Option<String>,
    /// Serve as a socketcand server on this TCP address (`127.0.0.1:29536`; port 0 picks
    /// a free one, printed on the startup line).
    #[arg(long, value_name = "ADDR")]
    pub socketcand_listen: Option<std::net::SocketAddr>,
    /// With --socketcand-listen: the bus name clients open (`< open can0 >`).
    #[arg(
        long,
        value_name = "BUS",
        default_value = "can0",
        requires = "socketcand_listen"
    )]
    pub socketcand_bus: String,
    /// Serve as a cannelloni endpoint on this UDP address (with --cannelloni-peer).
    #[arg(long, value_name = "ADDR", requires = "cannelloni_peer")]
    pub cannelloni_listen: Option<std::net::SocketAddr>,
    /// With --cannelloni-listen: the peer's UDP address (frames go there; packets from
    /// anyone else are counted as bad input).
    #[arg(long, value_name = "ADDR", requires = "cannelloni_listen")]
    pub cannelloni_peer: Option<std::net::SocketAddr>,
    /// Seed of the twin (sensor noise, injected faults).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Twin configuration (YAML: `model`, `boards`, `faults`); defaults otherwise.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Stop after this many seconds, more than 0 and at most a week (default: until
    /// SIGINT/SIGTERM).
    #[arg(long, value_name = "S", value_parser = run_seconds)]
    pub for_s: Option<f64>,
    /// Read fault injections from stdin, one JSON per line (`"tendon_break"`,
    /// `{"tendon_slack":{"extra_mm":1.5}}`, and their ends: `{"clear":"servo_stall"}`),
    /// each applied in the tick it arrives in.
    #[arg(long)]
    pub control_stdin: bool,
    /// Carcass preset (`cherry-valley-duck`, `broiler`, `large-duck`), over the config's
    /// carcass; `--spawn-twin` passes the scenario's.
    #[arg(long, value_name = "PRESET", value_parser = carcass_preset)]
    pub carcass: Option<CarcassPreset>,
    /// The viscera's size against the preset's, 0.5 to 1 (with `--carcass`; the preset's
    /// viscera already fill its cavity's width).
    #[arg(long, value_name = "X", value_parser = viscera_scale, requires = "carcass")]
    pub viscera_scale: Option<f64>,
    /// An empty cavity: no viscera (with `--carcass`).
    #[arg(long, requires = "carcass")]
    pub empty_cavity: bool,
    /// Set one of the model's parameters by its dotted path, after `--config` and
    /// `--carcass` (`--set joints.spring2_n_mm_per_rad=120`, `--set sim.contact=false`);
    /// repeat for more.
    #[arg(long, value_name = "PATH=VALUE", value_parser = path_value)]
    pub set: Vec<(String, ConfigValue)>,
}

/// `PATH=VALUE`: a dotted path and a number or `true`/`false`.
fn path_value(s: &str) -> Result<(String, ConfigValue), String> {
    let (path, value) = s.split_once('=').ok_or_else(|| {
        format!("`{s}`: expected PATH=VALUE, e.g. joints.spring2_n_mm_per_rad=120")
    })?;
    let value = match value.trim() {
        "true" => ConfigValue::Bool(true),
        "false" => ConfigValue::Bool(false),
        v => ConfigValue::Number(
            v.parse::<f64>()
                .map_err(|_| format!("`{v}` is not a number or true/false"))?,
        ),
    };
    Ok((path.trim().to_owned(), value))
}

/// A carcass preset by its name.
fn carcass_preset(s: &str) -> Result<CarcassPreset, String> {
    CarcassPreset::ALL
        .into_iter()
        .find(|p| p.name() == s)
        .ok_or_else(|| {
            let names: Vec<&str> = CarcassPreset::ALL.map(CarcassPreset::name).to_vec();
            format!(
                "`{s}` is not a carcass preset; presets are {}",
                names.join(", ")
            )
        })
}

/// A viscera scale in [0.5, 1].
fn viscera_scale(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (0.5..=1.0).contains(&v) => Ok(v),
        Ok(v) if v.is_finite() => Err(format!("{v} is outside [0.5, 1]")),
        _ => Err(format!("`{s}` is not a number")),
    }
}

/// Starts the thread that reads the control channel from stdin (fd 0, duplicated: the
/// command line's stdin lock stays where it is). Its receiver goes to [`serve`].
fn spawn_stdin_control() -> Result<Receiver<FaultChange>, CliError> {
    use std::os::fd::AsFd;
    let fd = std::io::stdin()
        .as_fd()
        .try_clone_to_owned()
        .map_err(|e| CliError::Usage(format!("--control-stdin: cannot use stdin: {e}")))?;
    let input = std::io::BufReader::new(std::fs::File::from(fd));
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("control-stdin".into())
        .spawn(move || read_control(input, &tx, &mut std::io::stderr()))
        .map_err(|e| CliError::Usage(format!("--control-stdin: cannot start the reader: {e}")))?;
    Ok(rx)
}

/// What [`serve`] needs of a bus: frames with their arrival times until a deadline, and
/// one frame out at a time. SocketCAN ([`CanBus`]) and the network links ([`Link`]) are
/// such buses.
pub trait ServeBus {
    /// Arrival times count from here.
    fn epoch(&self) -> Instant;
    /// Receives until `deadline`, appending every frame.
    fn recv_until(&mut self, deadline: Instant, out: &mut Vec<Received>) -> Result<(), String>;
    /// Puts one frame on the bus.
    fn send(&mut self, frame: &CanFrame) -> Result<(), String>;
    /// Its counters.
    fn counters(&self) -> Counters;
    /// What went wrong underneath that the counters do not say (bad input), if anything.
    fn problems(&self) -> Option<String>;
}

/// Any real bus ([`CanBus`], a [`Link`]) serves, its errors as text. A network link: a
/// socketcand server outlives its clients, a cannelloni endpoint its peer's silences, so
/// neither is ever lost here.
impl<B: RealBus> ServeBus for B {
    fn epoch(&self) -> Instant {
        RealBus::epoch(self)
    }
    fn recv_until(&mut self, deadline: Instant, out: &mut Vec<Received>) -> Result<(), String> {
        RealBus::recv_until(self, deadline, out).map_err(|e| e.to_string())
    }
    fn send(&mut self, frame: &CanFrame) -> Result<(), String> {
        RealBus::send(self, frame).map_err(|e| e.to_string())
    }
    fn counters(&self) -> Counters {
        RealBus::counters(self)
    }
    fn problems(&self) -> Option<String> {
        RealBus::problems(self)
    }
}

/// What a serve run did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServeStats {
    /// 1 ms ticks stepped.
    pub ticks: u64,
    /// Ticks that started more than one tick late (the loop caught up by stepping on).
    pub late_ticks: u64,
    /// Worst lateness of a tick.
    pub max_late: Duration,
    /// Fault changes applied from the control channel (injections and clears).
    pub injections: u64,
    /// The bus's counters at the end.
    pub counters: can_socket::Counters,
}

/// Serves `twin` on `bus` until `stop` is set (or `limit` has passed): every 1 ms, on
/// absolute deadlines from the start (so no drift accumulates), frames received meanwhile
/// go to [`Twin::handle`], fault changes that came on `control` meanwhile to [`Twin::apply`]
/// (never waiting for one), and what [`Twin::step`] returns goes on the bus.
pub fn serve(
    bus: &mut dyn ServeBus,
    twin: &mut Twin,
    stop: &AtomicBool,
    limit: Option<Duration>,
    control: Option<&Receiver<FaultChange>>,
) -> Result<ServeStats, String> {
    let start = Instant::now();
    let mut stats = ServeStats::default();
    let mut rx: Vec<Received> = Vec::with_capacity(256);
    let dt = DurationNs(u64::try_from(TICK.as_nanos()).unwrap_or(1_000_000));
    while !stop.load(Ordering::Relaxed) {
        let due = start + TICK * u32::try_from(stats.ticks + 1).unwrap_or(u32::MAX);
        if limit.is_some_and(|l| due.duration_since(start) > l) {
            break;
        }
        bus.recv_until(due, &mut rx)?;
        let late = Instant::now().saturating_duration_since(due);
        if late > TICK {
            stats.late_ticks += 1;
        }
        stats.max_late = stats.max_late.max(late);
        // A frame is handled in the tick it arrived in, by its arrival time: after a
        // stall (a late tick) the catch-up ticks then see the commands spread as they came,
        // not all at the first one — else the command watchdog would trip on a late loop.
        let tick_end = due.saturating_duration_since(bus.epoch());
        let arrived = rx.iter().take_while(|r| r.at <= tick_end).count();
        for r in rx.drain(..arrived) {
            if let Payload::Data(frame) = r.payload {
                twin.handle(&frame);
            }
        }
        apply_control(twin, control, &mut stats);
        for frame in twin.step(dt) {
            bus.send(frame)?;
        }
        stats.ticks += 1;
    }
    stats.counters = bus.counters();
    Ok(stats)
}

/// The fault changes that came on `control` since the last tick, applied now. A
/// disconnected channel (EOF on stdin) just means no more injections.
fn apply_control(twin: &mut Twin, control: Option<&Receiver<FaultChange>>, stats: &mut ServeStats) {
    for change in control.into_iter().flat_map(Receiver::try_iter) {
        twin.apply(&change);
        stats.injections += 1;
        let done = match change {
            FaultChange::Start(_) => "injected",
            FaultChange::Clear(_) => "cleared",
        };
        warn!(
            "twin serve: {done} {} at {:.3} s",
            control_line(&change),
            twin.now().0 as f64 * 1e-9
        );
    }
}

/// Opens the bus the arguments name; with it, what the startup line calls it.
fn open_bus(args: &ServeArgs) -> Result<(Box<dyn ServeBus>, String), CliError> {
    let bus_err = |e: can_bridge::LinkError| CliError::Bus(e.to_string());
    if let Some(listen) = args.socketcand_listen {
        let (link, local) =
            Link::socketcand_server(listen, &args.socketcand_bus).map_err(bus_err)?;
        let name = format!("socketcand://{local}/{}", args.socketcand_bus);
        return Ok((Box::new(link), name));
    }
    if let (Some(listen), Some(peer)) = (args.cannelloni_listen, args.cannelloni_peer) {
        let link = Link::cannelloni(listen, peer).map_err(bus_err)?;
        return Ok((
            Box::new(link),
            format!("cannelloni {listen} with peer {peer}"),
        ));
    }
    let iface = args.bus.clone().unwrap_or_default();
    let bus = CanBus::open(&iface).map_err(|e| CliError::Bus(e.to_string()))?;
    Ok((Box::new(bus), iface))
}

static STOP: AtomicBool = AtomicBool::new(false);

/// The twin's configuration from the arguments: `--config`'s file (or the defaults), the
/// `--carcass` over it, then each `--set`, the whole validated.
fn serve_config(args: &ServeArgs) -> Result<crate::Config, CliError> {
    // The whole twin's file (the model is validated below, after --carcass and --set).
    let cfg = match &args.config {
        Some(path) => crate::model::config::parse_config_file::<crate::Config>(path)?,
        None => crate::Config::default(),
    };
    let mut cfg = cfg;
    if let Some(preset) = args.carcass {
        cfg.model.carcass = CarcassConfig {
            viscera_present: !args.empty_cavity,
            ..preset.carcass(args.viscera_scale.unwrap_or(1.0))
        };
    }
    for (path, value) in &args.set {
        cfg.model = cfg
            .model
            .with_path(path, *value)
            .map_err(|e| CliError::Usage(format!("--set {path}={value}: {e}")))?;
    }
    cfg.model
        .validate()
        .map_err(|e| CliError::Usage(format!("the twin's configuration: {e}")))?;
    Ok(cfg)
}

/// Runs `twin serve`: one startup line, the loop, one summary line.
pub fn run(args: ServeArgs, out: &mut dyn std::io::Write) -> Result<(), CliError> {
    let cfg = serve_config(&args)?;
    let (mut bus, bus_name) = open_bus(&args)?;
    // SIGINT and SIGTERM end the loop between ticks; a second signal is handled the same way.
    ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed))
        .map_err(|e| CliError::Usage(format!("cannot install the signal handler: {e}")))?;
    let control = args.control_stdin.then(spawn_stdin_control).transpose()?;
    // The loop that sends stays on one CPU, so that vcan keeps its frames in order
    // (can_socket::PinnedThread); the control reader above is free to run elsewhere.
    // (A network link keeps its own order: its thread is left free.)
    let _pinned = args.bus.is_some().then(|| {
        can_socket::PinnedThread::here()
            .map_err(|e| warn!("twin serve: warning: {e}; frames on vcan may arrive out of order"))
            .ok()
    });
    let mut twin = Twin::new(cfg, args.seed);
    writeln!(
        out,
        "twin serve: on {} (seed {}, 1 ms tick, real time{}); SIGINT/SIGTERM to stop",
        bus_name,
        args.seed,
        if control.is_some() {
            ", fault injections from stdin"
        } else {
            ""
        }
    )?;
    out.flush()?;
    let t0 = Instant::now();
    let result = serve(
        &mut *bus,
        &mut twin,
        &STOP,
        args.for_s.map(Duration::from_secs_f64),
        control.as_ref(),
    );
    let states: Vec<String> = [BoardId::Servo, BoardId::Gear, BoardId::Stage]
        .iter()
        .map(|&b| {
            format!(
                "{}={}",
                format!("{b:?}").to_lowercase(),
                twin.drive_state(b)
                    .map_or("?".into(), |s| format!("{s:?}").to_lowercase())
            )
        })
        .collect();
    let stats = result.map_err(CliError::Bus)?;
    if let Some(problems) = bus.problems() {
        writeln!(out, "twin serve: {problems}")?;
    }
    let c = stats.counters;
    writeln!(
        out,
        "twin serve: stopped after {:.2} s: {} ticks ({} late, worst {:.2} ms), rx {} frames ({} rejected), tx {}, error frames {}, dropped {}, {} injected; boards {}",
        t0.elapsed().as_secs_f64(),
        stats.ticks,
        stats.late_ticks,
        stats.max_late.as_secs_f64() * 1e3,
        c.rx_frames,
        twin.rejected_frames(),
        c.tx_frames,
        c.error_frames,
        c.dropped_rx,
        stats.injections,
        states.join(" ")
    )?;
    Ok(())
}
