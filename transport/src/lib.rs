//! How the harness reaches a target: one small trait, [`Transport`], and its
//! implementations. The runner and the checks only ever see the trait.
//!
//! # Layout
//! - [`inprocess::InProcessBus`]: the twin in the same process, in deterministic virtual
//!   time, far faster than real time.
//! - [`socketcan::SocketCanBus`]: a real SocketCAN interface (`vcan0`, `can0`) in real time,
//!   with whatever is on it (the `twin serve` process or real boards); fault injections go
//!   to a spawned twin's control channel ([`control::ControlSink`]).
//!
//! Time is the target's: virtual for the in-process bus, the OS clock for real buses.

pub mod control;
pub mod inprocess;
pub mod socketcan;

use can_protocol::CanFrame;
use twin::time::TimeNs;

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
    /// The interface does not exist.
    #[error("interface {iface} not found: {hint}")]
    NoInterface {
        /// Interface name.
        iface: String,
        /// What to do.
        hint: String,
    },
    /// The interface exists but is down.
    #[error("interface {iface} is down: bring it up with `ip link set up {iface}`")]
    InterfaceDown {
        /// Interface name.
        iface: String,
    },
    /// The controller went bus-off.
    #[error("bus-off on {iface}: check termination, bitrate (500 kbit/s) and wiring")]
    BusOff {
        /// Interface name.
        iface: String,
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
    /// Any other I/O failure.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The OS error.
        source: std::io::Error,
    },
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

    /// Whether time is virtual (the in-process twin) rather than real.
    fn is_virtual(&self) -> bool;

    /// Whether physical boards may be on the other end (a SocketCAN interface that is not
    /// `vcan*`/`vxcan*`): the bench safety envelope and confirmation apply.
    fn is_bench(&self) -> bool {
        false
    }

    /// Error and drop counters so far.
    fn stats(&self) -> BusStats;

    /// A short name for reports (`in-process twin`, `vcan0`).
    fn describe(&self) -> String;

    /// Starts `injection` in the twin behind this transport, now: the in-process twin
    /// directly, a spawned `twin serve` through its control channel. A target without a
    /// twin gives [`TransportError::NoTwin`].
    fn inject(&mut self, injection: &twin::Injection) -> Result<(), TransportError>;

    /// The in-process twin, when there is one (for ground-truth checks).
    fn twin(&mut self) -> Option<&mut twin::Twin> {
        None
    }
}
