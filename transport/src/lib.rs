//! How the harness reaches a target: one small trait, [`Transport`], and its
//! implementations. The runner and the checks only ever see the trait.
//!
//! # Layout
//! - [`inprocess::InProcessBus`]: the twin in the same process, in deterministic virtual
//!   time, far faster than real time.
//! - [`link::LinkBus`]: a [`can_bridge::Link`] on a tokio runtime of its own, in real
//!   time: a SocketCAN interface (`vcan0`, `can0`; the harness's default way to drive
//!   one), a socketcand server or a cannelloni peer.
//! - [`socketcan::SocketCanBus`]: a SocketCAN interface read on the caller's own thread,
//!   sleeping in `ppoll` (`--socketcan-io ppoll`, the baseline the vcan tier measures the
//!   tokio path against).
//!
//! Either way, whatever is on the bus is the target (`twin serve` or real boards); fault
//! injections and their ends go to a spawned twin's control channel
//! ([`control::ControlSink`]).
//!
//! Time is the target's: virtual for the in-process bus, the OS clock for real buses.
//! What only the in-process twin knows (its physics, the ground truth) is not part of the
//! trait: [`inprocess::InProcessBus::twin`] gives it to whoever holds that bus.
//!
//! # A new transport
//! One module here: a type that implements [`Transport`] (send, advance time while frames
//! arrive, stats, describe, inject or [`TransportError::NoTwin`]). The harness's real-time
//! path takes any `Transport`; only the parsing of its `--bus` address is added there.

pub mod control;
pub mod inprocess;
pub mod link;
pub mod realtime;
pub mod socketcan;

use can_protocol::CanFrame;
use hil_time::TimeNs;
use twin::injection::FaultChange;

/// A frame with the time it was seen on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimedFrame {
    /// When it was seen.
    pub at: TimeNs,
    /// Which way: sent by the harness or received from the target.
    pub dir: Direction,
    /// The frame.
    pub frame: CanFrame,
}

/// Which way a frame went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Sent by the harness.
    Tx,
    /// Received from the bus.
    Rx,
}

/// Why a transport failed. Each means the target or the bus, not the device under test.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The SocketCAN socket failed: no interface, no CAN in the kernel, down, bus-off, or
    /// another OS error (each says what to do).
    #[error(transparent)]
    Socket(#[from] can_socket::Error),
    /// A network link (socketcand, cannelloni) could not be opened or was lost; each says
    /// what to do.
    #[error(transparent)]
    Link(#[from] can_bridge::LinkError),
    /// The network link went away mid-run; the run was stopped as for a silent target.
    #[error(
        "{why}; the run was stopped and {unsent} frame(s) sent after that (the E-stops among them) may not have arrived: check the network, the server and the boards' state before the next run"
    )]
    LinkLost {
        /// What the link said.
        why: String,
        /// Frames the runner sent after the loss (tried, best effort).
        unsent: u64,
    },
    /// The target stopped answering (or never did).
    #[error(
        "target silent on {iface}: no frame for {silent_ms} ms; is it powered, connected and at 500 kbit/s?"
    )]
    TargetSilent {
        /// Interface name.
        iface: String,
        /// How long nothing came.
        silent_ms: u64,
    },
    /// A fault injection for a target with no twin to tell (real boards, or a bus without
    /// a spawned twin's control channel).
    #[error(
        "fault injection on {target} needs a twin: real boards cannot be told to fail; run with --spawn-twin or in-process"
    )]
    NoTwin {
        /// The target (as [`Transport::describe`] names it).
        target: String,
    },
    /// The control channel to a spawned twin failed, or the twin could not be started.
    #[error("{context}: {source}")]
    Control {
        /// What was being done.
        context: String,
        /// The OS error.
        source: std::io::Error,
    },
}

impl TransportError {
    /// Whether a network link went away under a running transport (not a failure to open
    /// one): the run is then stopped as for a silent target.
    pub fn is_link_lost(&self) -> bool {
        matches!(self, Self::Link(can_bridge::LinkError::Lost { .. }))
    }
}

/// Bus statistics a transport keeps for the bus-health checks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BusStats {
    /// Error frames seen.
    pub error_frames: u64,
    /// Frames the receive path had to drop (queue full). Never silently: reported.
    pub dropped_rx: u64,
}

/// The one transport trait: send frames, and let time pass while frames arrive.
pub trait Transport {
    /// The target's clock.
    fn now(&self) -> TimeNs;

    /// Puts one frame on the bus, at [`Transport::now`].
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError>;

    /// Lets time pass until `until`, appending every frame received meanwhile.
    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError>;

    /// Whether physical boards may be on the other end (a SocketCAN interface that is not
    /// `vcan*`/`vxcan*`): the bench safety envelope and confirmation apply.
    fn is_bench(&self) -> bool {
        false
    }

    /// Error and drop counters so far.
    fn stats(&self) -> BusStats;

    /// What went wrong on a network link underneath, in one line (bad input counted, the
    /// first quoted; frames dropped), if anything did. Buses without one have none.
    fn link_problems(&self) -> Option<String> {
        None
    }

    /// A short name for reports (`in-process twin`, `vcan0`).
    fn describe(&self) -> String;

    /// Starts or ends a fault in the twin behind this transport, now
    /// ([`twin::injection::FaultChange`]: an injection, or the [`twin::injection::Clear`]
    /// of one): the in-process twin directly, a spawned `twin serve` through its control
    /// channel. A target without a twin gives [`TransportError::NoTwin`].
    fn inject(&mut self, change: &FaultChange) -> Result<(), TransportError>;
}

/// A boxed transport is a transport (the real-time path opens one by its `--bus` address).
impl<T: Transport + ?Sized> Transport for Box<T> {
    fn now(&self) -> TimeNs {
        (**self).now()
    }
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        (**self).send(frame)
    }
    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        (**self).advance(until, rx)
    }
    fn is_bench(&self) -> bool {
        (**self).is_bench()
    }
    fn stats(&self) -> BusStats {
        (**self).stats()
    }
    fn describe(&self) -> String {
        (**self).describe()
    }
    fn link_problems(&self) -> Option<String> {
        (**self).link_problems()
    }
    fn inject(&mut self, change: &FaultChange) -> Result<(), TransportError> {
        (**self).inject(change)
    }
}
