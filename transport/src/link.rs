//! A [`can_bridge::Link`] as a transport, in real time: a SocketCAN interface (the
//! harness's default way to drive one), a socketcand server (TCP) or a cannelloni peer (UDP)
//! is the target. The link runs on a tokio runtime of its own; this side stays
//! synchronous, as the runner is.

use std::net::SocketAddr;
use std::time::Duration;

use can_bridge::Link;
use can_protocol::CanFrame;
use hil_time::TimeNs;
use twin::injection::FaultChange;

use crate::control::ControlSink;
use crate::{BusStats, TimedFrame, Transport, TransportError, since_open, take_received};

/// A link to a CAN bus (SocketCAN on tokio, socketcand, cannelloni) as a [`Transport`].
///
/// Time is the OS's monotonic clock since open; [`Transport::advance`] waits on the link's
/// queue until the deadline while frames arrive, each stamped when it reached this
/// process. Error frames are counted, not passed on (as on SocketCAN). A lost link (the
/// server closed, the connection reset) is [`can_bridge::LinkError::Lost`] from every
/// call after it, which the harness's watch turns into an abort; a silent one is the
/// watch's business, as on any bus.
///
/// Whether boards may be on the other end ([`Transport::is_bench`]): yes, unless a spawned
/// twin's control channel is attached ([`LinkBus::with_control`]) — a link is point to
/// point, so then the twin is all there is — or the link is a virtual SocketCAN interface.
#[derive(Debug)]
pub struct LinkBus {
    link: Link,
    rx: Vec<can_socket::Received>,
    control: ControlSink,
    /// A virtual SocketCAN interface: no boards can be on it.
    virtual_bus: bool,
}

impl LinkBus {
    /// Connects to the socketcand server at `addr` and opens `bus` in raw mode, retrying
    /// the connection for up to `patience` while nothing listens there yet.
    pub fn socketcand(
        addr: SocketAddr,
        bus: &str,
        patience: Duration,
    ) -> Result<Self, TransportError> {
        Ok(Self::on(Link::socketcand_client(addr, bus, patience)?))
    }

    /// A cannelloni endpoint on `local` whose peer is `remote`.
    pub fn cannelloni(local: SocketAddr, remote: SocketAddr) -> Result<Self, TransportError> {
        Ok(Self::on(Link::cannelloni(local, remote)?))
    }

    /// A SocketCAN interface on a tokio thread of its own ([`Link::socketcan`]): measured
    /// against [`crate::socketcan::SocketCanBus`] in the vcan tier, not the default. Boards
    /// may be there unless it is a `vcan*`/`vxcan*` interface or a twin is attached.
    pub fn socketcan(iface: &str) -> Result<Self, TransportError> {
        let mut bus = Self::on(Link::socketcan(iface)?);
        bus.virtual_bus = iface.starts_with("vcan") || iface.starts_with("vxcan");
        Ok(bus)
    }

    fn on(link: Link) -> Self {
        Self {
            link,
            rx: Vec::with_capacity(256),
            control: ControlSink::default(),
            virtual_bus: false,
        }
    }

    /// Sends fault injections and clears to `control` (a spawned `twin serve
    /// --control-stdin`'s stdin); the target is then that twin, not a bench.
    #[must_use]
    pub fn with_control(mut self, control: ControlSink) -> Self {
        self.control = control;
        self
    }

    /// The link underneath (its counters).
    pub fn link(&self) -> &Link {
        &self.link
    }
}

impl Transport for LinkBus {
    fn now(&self) -> TimeNs {
        since_open(self.link.elapsed())
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        Ok(self.link.send(frame)?)
    }

    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        let deadline = self.link.epoch() + Duration::from_nanos(until.0);
        let result = self.link.recv_until(deadline, &mut self.rx);
        take_received(&mut self.rx, rx);
        Ok(result?)
    }

    fn is_bench(&self) -> bool {
        !(self.control.is_connected() || self.virtual_bus)
    }

    fn stats(&self) -> BusStats {
        let s = self.link.stats();
        BusStats {
            error_frames: s.error_frames,
            dropped_rx: s.dropped_rx,
        }
    }

    fn describe(&self) -> String {
        self.link.peer().to_string()
    }

    fn link_problems(&self) -> Option<String> {
        self.link.problems()
    }

    fn inject(&mut self, change: &FaultChange) -> Result<(), TransportError> {
        let target = self.link.peer().to_string();
        self.control.inject(change, &target)
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use super::*;
    use crate::Direction;

    #[test]
    fn frames_from_a_socketcand_server_arrive_with_times_on_this_clock() {
        let (mut server, addr) =
            Link::socketcand_server("127.0.0.1:0".parse().unwrap(), "can0").unwrap();
        let mut bus = LinkBus::socketcand(addr, "can0", Duration::from_secs(5)).unwrap();
        assert!(bus.is_bench(), "no twin attached: boards may be there");
        let status = CanFrame::standard(0x210, &[0; 8]).unwrap();
        let mut rx = Vec::new();
        let give_up = Instant::now() + Duration::from_secs(5);
        while rx.is_empty() && Instant::now() < give_up {
            server.send(&status).unwrap();
            let until = bus.now() + hil_time::DurationNs::from_ms(10);
            bus.advance(until, &mut rx).unwrap();
            assert!(bus.now() >= until);
        }
        let got = rx.first().expect("a frame within 5 s");
        assert_eq!((got.frame, got.dir), (status, Direction::Rx));
        assert!(got.at <= bus.now());
        assert!(
            bus.describe().contains(&addr.to_string()),
            "{}",
            bus.describe()
        );
        match bus.inject(&twin::Injection::TendonBreak.into()) {
            Err(TransportError::NoTwin { .. }) => {}
            other => panic!("expected NoTwin, got {other:?}"),
        }
    }
}
