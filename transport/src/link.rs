//! A [`can_bridge::Link`] as a transport, in real time: a SocketCAN interface on tokio
//! (the harness's default way to drive one), a socketcand server (TCP) or a cannelloni
//! peer (UDP) is the target. The link runs on a tokio runtime of its own; this side stays
//! synchronous, as the runner is.

use std::net::SocketAddr;
use std::time::Duration;

use can_bridge::Link;

use crate::TransportError;
use crate::realtime::{RealTimeBus, may_carry_boards};

/// A link as a [`crate::Transport`]: [`Link`] in a [`RealTimeBus`]. Frames are stamped
/// when they reached this process (SocketCAN's with the kernel's stamp); a lost link (the
/// server closed, the connection reset, a bus-off) is [`can_bridge::LinkError::Lost`]
/// from every call after it, which the harness's watch turns into an abort.
///
/// Boards may be on the other end of a network link (a link is point to point: with a
/// spawned twin attached the twin is all there is), and on a SocketCAN interface that is
/// not virtual.
pub type LinkBus = RealTimeBus<Link>;

impl LinkBus {
    /// Connects to the socketcand server at `addr` and opens `bus` in raw mode, retrying
    /// the connection for up to `patience` while nothing listens there yet.
    pub fn socketcand(
        addr: SocketAddr,
        bus: &str,
        patience: Duration,
    ) -> Result<Self, TransportError> {
        Ok(Self::new(
            Link::socketcand_client(addr, bus, patience)?,
            true,
        ))
    }

    /// A cannelloni endpoint on `local` whose peer is `remote`.
    pub fn cannelloni(local: SocketAddr, remote: SocketAddr) -> Result<Self, TransportError> {
        Ok(Self::new(Link::cannelloni(local, remote)?, true))
    }

    /// A SocketCAN interface on a tokio thread of its own ([`Link::socketcan`]): the
    /// harness's default (`--socketcan-io tokio`), measured against
    /// [`crate::socketcan::SocketCanBus`] in the vcan tier.
    pub fn socketcan(iface: &str) -> Result<Self, TransportError> {
        Ok(Self::new(Link::socketcan(iface)?, may_carry_boards(iface)))
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use super::*;
    use crate::{Direction, Transport};
    use can_protocol::CanFrame;

    /// Here the kernel has no CAN: the tokio path says what the ppoll path says.
    #[test]
    fn a_socketcan_link_without_the_interface_says_what_to_do() {
        if std::path::Path::new("/sys/class/net/vcan0").exists() {
            return;
        }
        match LinkBus::socketcan("vcan0") {
            Err(
                e @ TransportError::Link(can_bridge::LinkError::Socket(
                    can_socket::Error::NoCanSupport | can_socket::Error::NoInterface { .. },
                )),
            ) => {
                let msg = e.to_string();
                assert!(msg.contains("scripts/vcan-vm"), "{msg}");
            }
            other => panic!("expected no CAN or no interface, got {other:?}"),
        }
    }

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
