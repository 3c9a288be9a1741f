//! One transport for every real-time bus: a [`can_socket::RealBus`] (a SocketCAN socket
//! read on the caller's thread, or a [`can_bridge::Link`] on a tokio runtime of its own)
//! with the harness's receive buffer and a spawned twin's control channel.

use std::time::Duration;

use can_protocol::CanFrame;
use can_socket::{RealBus, Received};
use hil_time::TimeNs;
use twin::injection::FaultChange;

use crate::control::ControlSink;
use crate::{BusStats, Direction, TimedFrame, Transport, TransportError};

/// A real bus as a [`Transport`], in real time.
///
/// Time is the OS's monotonic clock since the bus was opened; [`Transport::advance`] waits
/// (in the kernel, or on a link's queue) until the deadline while frames arrive, each with
/// its arrival time (the kernel's stamp on SocketCAN, its arrival in this process on a
/// network link). Error frames are counted, not passed on (the runner decodes data frames
/// only); frames dropped underneath are counted in [`BusStats::dropped_rx`]. A failure is
/// the bus's error ([`TransportError::Socket`], [`TransportError::Link`]; a lost link is
/// [`TransportError::is_link_lost`], which the harness's watch turns into an abort).
///
/// Fault injections (and clears) go to the control channel set with
/// [`RealTimeBus::with_control`] (a spawned twin's stdin); without one they fail with
/// [`TransportError::NoTwin`]. Whether boards may be on the bus ([`Transport::is_bench`]):
/// as its opener said, and never once a spawned twin is attached (then the twin is
/// what answers).
#[derive(Debug)]
pub struct RealTimeBus<B> {
    bus: B,
    rx: Vec<Received>,
    control: ControlSink,
    boards: bool,
}

impl<B: RealBus> RealTimeBus<B> {
    /// `bus`, on which boards may be (`boards`) or not (a virtual interface).
    pub(crate) fn new(bus: B, boards: bool) -> Self {
        Self {
            bus,
            rx: Vec::with_capacity(256),
            control: ControlSink::default(),
            boards,
        }
    }

    /// Sends fault injections and clears to `control`: the stdin of the `twin serve
    /// --control-stdin` process on this bus (one JSON line per change, flushed); the
    /// target is then that twin, not a bench.
    #[must_use]
    pub fn with_control(mut self, control: ControlSink) -> Self {
        self.control = control;
        self
    }

    /// The bus underneath (filters, counters).
    pub fn inner(&mut self) -> &mut B {
        &mut self.bus
    }
}

impl<B: RealBus> Transport for RealTimeBus<B>
where
    TransportError: From<B::Error>,
{
    fn now(&self) -> TimeNs {
        since_open(self.bus.epoch().elapsed())
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        Ok(self.bus.send(frame)?)
    }

    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        let deadline = self.bus.epoch() + Duration::from_nanos(until.0);
        let result = self.bus.recv_until(deadline, &mut self.rx);
        take_received(&mut self.rx, rx);
        Ok(result?)
    }

    fn is_bench(&self) -> bool {
        self.boards && !self.control.is_connected()
    }

    fn stats(&self) -> BusStats {
        let c = self.bus.counters();
        BusStats {
            error_frames: c.error_frames,
            dropped_rx: c.dropped_rx,
        }
    }

    fn describe(&self) -> String {
        self.bus.name()
    }

    fn link_problems(&self) -> Option<String> {
        self.bus.problems()
    }

    fn inject(&mut self, change: &FaultChange) -> Result<(), TransportError> {
        let target = self.bus.name();
        self.control.inject(change, &target)
    }
}

/// A time on a real bus's clock (since its open) as [`TimeNs`].
fn since_open(d: std::time::Duration) -> TimeNs {
    TimeNs(u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// Moves what a real bus received into `out` as [`TimedFrame`]s: data frames with their
/// arrival times; error frames stay behind in the bus's counters (the runner decodes data
/// frames only).
fn take_received(rx: &mut Vec<Received>, out: &mut Vec<TimedFrame>) {
    out.extend(rx.drain(..).filter_map(|r| match r.payload {
        can_socket::Payload::Data(frame) => Some(TimedFrame {
            at: since_open(r.at),
            dir: Direction::Rx,
            frame,
        }),
        can_socket::Payload::Error { .. } => None,
    }));
}

/// Whether boards can be on a SocketCAN interface of this name (not on the virtual `vcan*`,
/// `vxcan*`): the transports' [`Transport::is_bench`] and the harness's prompt ask this.
pub fn may_carry_boards(iface: &str) -> bool {
    !(iface.starts_with("vcan") || iface.starts_with("vxcan"))
}
