//! A SocketCAN interface read on the caller's own thread, which sleeps in `ppoll` until
//! the deadline while frames arrive (`--socketcan-io ppoll`; the harness's default drives
//! SocketCAN on tokio, [`crate::link::LinkBus::socketcan`]).

use can_socket::CanBus;

/// Keeps a sending thread on one CPU so that `vcan` delivers its frames in order.
pub use can_socket::PinnedThread;

use crate::TransportError;
use crate::realtime::{RealTimeBus, may_carry_boards};

/// A SocketCAN interface (`vcan0`, `can0`) as a [`crate::Transport`]: [`CanBus`] in a
/// [`RealTimeBus`]. A 1 ms tick costs no busy loop; frames carry the kernel's arrival time.
pub type SocketCanBus = RealTimeBus<CanBus>;

impl SocketCanBus {
    /// Opens `iface`. Fails with what to do when it is missing, down, or the kernel has no CAN.
    pub fn open(iface: &str) -> Result<Self, TransportError> {
        Ok(Self::new(CanBus::open(iface)?, may_carry_boards(iface)))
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
