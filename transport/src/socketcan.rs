//! A real SocketCAN interface in real time: whatever is on the bus is the target.

use std::time::Duration;

use can_protocol::CanFrame;
use can_socket::{CanBus, Counters, Received};

/// Keeps a sending thread on one CPU so that `vcan` delivers its frames in order.
pub use can_socket::PinnedThread;
use hil_time::TimeNs;
use twin::injection::FaultChange;

use crate::control::ControlSink;
use crate::{BusStats, TimedFrame, Transport, TransportError, since_open, take_received};

/// A SocketCAN interface (`vcan0`, `can0`) as a [`Transport`].
///
/// Time is the OS's monotonic clock since open; [`Transport::advance`] sleeps in the kernel
/// (`ppoll`) until the deadline while frames arrive, so a 1 ms tick costs no busy loop.
/// Frames carry the kernel's arrival time. Error frames are counted (not passed on: the
/// runner decodes data frames only); frames the kernel drops are counted in
/// [`BusStats::dropped_rx`]. Fault injections (and clears) go to the control channel set with
/// [`SocketCanBus::with_control`] (a spawned twin's stdin); without one they fail with
/// [`TransportError::NoTwin`].
#[derive(Debug)]
pub struct SocketCanBus {
    bus: CanBus,
    rx: Vec<Received>,
    control: ControlSink,
}

impl SocketCanBus {
    /// Opens `iface`. Fails with what to do when it is missing, down, or the kernel has no CAN.
    pub fn open(iface: &str) -> Result<Self, TransportError> {
        let bus = CanBus::open(iface)?;
        Ok(Self {
            bus,
            rx: Vec::with_capacity(256),
            control: ControlSink::default(),
        })
    }

    /// Sends fault injections and clears to `control`: the stdin of the `twin serve
    /// --control-stdin` process on this bus (one JSON line per change, flushed).
    #[must_use]
    pub fn with_control(mut self, control: ControlSink) -> Self {
        self.control = control;
        self
    }

    /// The socket underneath (filters, counters).
    pub fn bus(&mut self) -> &mut CanBus {
        &mut self.bus
    }

    /// Every counter of the socket.
    pub fn counters(&self) -> Counters {
        self.bus.counters()
    }
}

impl Transport for SocketCanBus {
    fn now(&self) -> TimeNs {
        since_open(self.bus.elapsed())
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
        let iface = self.bus.iface();
        !(iface.starts_with("vcan") || iface.starts_with("vxcan"))
    }

    fn stats(&self) -> BusStats {
        let c = self.bus.counters();
        BusStats {
            error_frames: c.error_frames,
            dropped_rx: c.dropped_rx,
        }
    }

    fn describe(&self) -> String {
        self.bus.iface().to_string()
    }

    fn inject(&mut self, change: &FaultChange) -> Result<(), TransportError> {
        self.control.inject(change, self.bus.iface())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs on every machine: here (no CAN in the kernel) the error names scripts/vcan-vm;
    /// on a box with CAN but no vcan0, it says how to create it. Never a panic.
    #[test]
    fn opening_vcan0_without_it_gives_the_documented_error() {
        if std::path::Path::new("/sys/class/net/vcan0").exists() {
            return;
        }
        match SocketCanBus::open("vcan0") {
            Err(
                e @ TransportError::Socket(
                    can_socket::Error::NoCanSupport | can_socket::Error::NoInterface { .. },
                ),
            ) => {
                let msg = e.to_string();
                assert!(msg.contains("scripts/vcan-vm"), "{msg}");
            }
            other => panic!("expected no CAN or no interface, got {other:?}"),
        }
    }
}
