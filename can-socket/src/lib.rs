//! A SocketCAN socket for real buses, shared by the harness's transport and `twin serve`
//! (it knows neither): every blocking call is bounded, every frame is timestamped, and
//! every loss is counted.
//!
//! # Why not just `socketcan::CanSocket`
//! The kernel drops frames when a socket's receive queue is full and says so only in a
//! `SO_RXQ_OVFL` control message, which `socketcan` does not read. This crate receives with
//! `recvmsg` (through `nix`'s safe wrapper) to get that counter and the kernel's
//! `SO_TIMESTAMPNS` arrival time together with each frame; opening, filters and options
//! still go through `socketcan`.
//!
//! # Errors
//! [`Error`] says what to do: a missing interface, a kernel without CAN (use
//! `scripts/vcan-vm`), an interface that is down, bus-off.

use std::io::{self, IoSliceMut};
use std::os::fd::{AsFd, AsRawFd};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame, Id, StandardId};
use nix::errno::Errno;
use nix::poll::{PollFd, PollFlags, ppoll};
use nix::sys::socket::{ControlMessageOwned, MsgFlags, recvmsg};
use nix::sys::time::TimeSpec;
use socketcan::{CanFilter, Socket, SocketOptions};

const CAN_EFF_FLAG: u32 = 0x8000_0000;
const CAN_RTR_FLAG: u32 = 0x4000_0000;
const CAN_ERR_FLAG: u32 = 0x2000_0000;
const CAN_EFF_MASK: u32 = 0x1FFF_FFFF;
const CAN_SFF_MASK: u32 = 0x7FF;
/// Error class bit of a bus-off error frame (`linux/can/error.h`).
pub const CAN_ERR_BUSOFF: u32 = 0x40;
/// `struct can_frame` is 16 bytes: id, len, 3 bytes padding/len8_dlc, 8 data bytes.
const FRAME_LEN: usize = 16;
/// Frames taken from the kernel per [`CanBus::recv_until`] pass before the clock is
/// looked at again, so a flooded bus cannot hold a caller past its deadline for long.
const MAX_BATCH: usize = 1024;
/// A 4 MiB receive buffer holds ~20 000 frames: seconds of a saturated 500 kbit/s bus.
const RCVBUF_BYTES: usize = 4 << 20;
/// How long [`CanBus::send`] waits for room in a full transmit queue before giving up.
pub const SEND_TIMEOUT: Duration = Duration::from_millis(50);

/// What went wrong, with what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The interface does not exist (errno 19).
    #[error("interface {iface} not found: {}", no_interface_hint(iface))]
    NoInterface {
        /// Interface name.
        iface: String,
    },
    /// The kernel has no SocketCAN at all (errno 97, address family not supported).
    #[error("{}", NO_CAN_HINT)]
    NoCanSupport,
    /// The interface exists but is down (ENETDOWN, or not `UP` in sysfs).
    #[error("interface {iface} is down: bring it up with `ip link set up {iface}`")]
    InterfaceDown {
        /// Interface name.
        iface: String,
    },
    /// A bus-off error frame arrived: the controller stopped taking part in the bus.
    #[error("bus-off on {iface}: check termination, bitrate (500 kbit/s) and wiring")]
    BusOff {
        /// Interface name.
        iface: String,
    },
    /// Any other OS failure.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The OS error.
        source: io::Error,
    },
}

/// The message for a kernel without CAN.
pub const NO_CAN_HINT: &str = "this kernel has no SocketCAN (socket(AF_CAN): address family not supported, errno 97): \
     run under scripts/vcan-vm, which boots a kernel with vcan0 and runs the command there (docs/vcan.md)";

/// What to do about a missing interface.
pub fn no_interface_hint(iface: &str) -> String {
    if iface.starts_with("vcan") {
        format!(
            "create it: sudo ip link add dev {iface} type vcan && sudo ip link set up {iface}, or run under scripts/vcan-vm"
        )
    } else {
        format!(
            "is the adapter plugged in and its driver loaded? (`ip -details link show {iface}`); for a virtual bus use vcan0 or scripts/vcan-vm"
        )
    }
}

impl Error {
    fn io(context: impl Into<String>, source: impl Into<io::Error>) -> Self {
        Self::Io {
            context: context.into(),
            source: source.into(),
        }
    }

    fn from_os(iface: &str, context: &str, e: io::Error) -> Self {
        match e.raw_os_error() {
            Some(code) if code == Errno::ENODEV as i32 => Self::NoInterface {
                iface: iface.to_string(),
            },
            Some(code) if code == Errno::EAFNOSUPPORT as i32 => Self::NoCanSupport,
            Some(code) if code == Errno::ENETDOWN as i32 => Self::InterfaceDown {
                iface: iface.to_string(),
            },
            _ => Self::io(format!("{context} on {iface}"), e),
        }
    }
}

/// What arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Payload {
    /// A data or remote frame.
    Data(CanFrame),
    /// An error frame: its error class bits (`CAN_ERR_*`) and its 8 data bytes.
    Error {
        /// Error class (`can_id` without the error flag).
        class: u32,
        /// Details, as `linux/can/error.h` lays them out.
        data: [u8; 8],
    },
}

/// A frame with its arrival time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Received {
    /// Arrival time since [`CanBus::epoch`] (the kernel's receive time, kept monotonic).
    pub at: Duration,
    /// The frame.
    pub payload: Payload,
}

/// Counters since open. Nothing is lost without one of them counting it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Data and remote frames received.
    pub rx_frames: u64,
    /// Frames sent.
    pub tx_frames: u64,
    /// Error frames received (bus-off included).
    pub error_frames: u64,
    /// Bus-off error frames received.
    pub bus_off: u64,
    /// Frames the kernel dropped for this socket (its receive queue was full).
    pub dropped_rx: u64,
}

/// One raw CAN socket bound to one interface, non-blocking underneath.
#[derive(Debug)]
pub struct CanBus {
    iface: String,
    sock: socketcan::CanSocket,
    epoch: Instant,
    epoch_wall_ns: i128,
    last_at: Duration,
    kernel_drops: u32,
    counters: Counters,
}

impl CanBus {
    /// Opens `iface`, receiving every data frame and every error frame.
    pub fn open(iface: &str) -> Result<Self, Error> {
        let sock =
            socketcan::CanSocket::open(iface).map_err(|e| Error::from_os(iface, "open", e))?;
        if !is_up(iface) {
            return Err(Error::InterfaceDown {
                iface: iface.to_string(),
            });
        }
        let opt = |r: io::Result<()>, what: &str| r.map_err(|e| Error::from_os(iface, what, e));
        opt(sock.set_error_filter_accept_all(), "enable error frames")?;
        opt(sock.set_recv_timestamp(true), "enable SO_TIMESTAMPNS")?;
        opt(
            sock.set_socket_option_int(nix::libc::SOL_SOCKET, nix::libc::SO_RXQ_OVFL, 1),
            "enable SO_RXQ_OVFL",
        )?;
        // A bigger queue makes drops rarer; they are counted either way, so a refusal is fine.
        // SO_RCVBUFFORCE passes net.core.rmem_max when privileged (CAP_NET_ADMIN).
        let force = sock.set_socket_option_int(
            nix::libc::SOL_SOCKET,
            nix::libc::SO_RCVBUFFORCE,
            RCVBUF_BYTES as i32,
        );
        if force.is_err() {
            let _ = sock.as_raw_socket().set_recv_buffer_size(RCVBUF_BYTES);
        }
        opt(sock.set_nonblocking(true), "set non-blocking")?;
        let epoch = Instant::now();
        let epoch_wall_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i128);
        Ok(Self {
            iface: iface.to_string(),
            sock,
            epoch,
            epoch_wall_ns,
            last_at: Duration::ZERO,
            kernel_drops: 0,
            counters: Counters::default(),
        })
    }

    /// The interface name.
    pub fn iface(&self) -> &str {
        &self.iface
    }

    /// When the socket was opened: the zero of every [`Received::at`].
    pub fn epoch(&self) -> Instant {
        self.epoch
    }

    /// Monotonic time since open.
    pub fn elapsed(&self) -> Duration {
        self.epoch.elapsed()
    }

    /// Counters since open.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Receive only frames matching one of `(id, mask)` (`received & mask == id & mask`).
    /// Error frames still arrive.
    pub fn set_filters(&self, filters: &[(u32, u32)]) -> Result<(), Error> {
        let f: Vec<CanFilter> = filters
            .iter()
            .map(|&(id, mask)| CanFilter::new(id, mask))
            .collect();
        self.sock
            .set_filters(&f)
            .map_err(|e| Error::from_os(&self.iface, "set filters", e))
    }

    /// Sends one frame. Waits at most [`SEND_TIMEOUT`] for room in a full transmit queue.
    pub fn send(&mut self, frame: &CanFrame) -> Result<(), Error> {
        let buf = encode_raw(frame);
        let give_up = Instant::now() + SEND_TIMEOUT;
        loop {
            match self.sock.as_raw_socket().send(&buf) {
                Ok(n) if n == FRAME_LEN => {
                    self.counters.tx_frames += 1;
                    return Ok(());
                }
                Ok(n) => {
                    return Err(Error::io(
                        format!("send on {}", self.iface),
                        io::Error::other(format!("short write of {n} bytes")),
                    ));
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e)
                    if e.kind() == io::ErrorKind::WouldBlock
                        || e.raw_os_error() == Some(Errno::ENOBUFS as i32) =>
                {
                    let now = Instant::now();
                    if now >= give_up {
                        return Err(Error::io(
                            format!(
                                "send on {}: transmit queue full for {} ms (no other node acknowledging, bus-off, or a flooded bus)",
                                self.iface,
                                SEND_TIMEOUT.as_millis()
                            ),
                            e,
                        ));
                    }
                    // ENOBUFS does not wake POLLOUT: wait a little instead of polling for it.
                    let mut fds = [PollFd::new(
                        self.sock.as_raw_socket().as_fd(),
                        PollFlags::POLLOUT,
                    )];
                    let _ = ppoll(
                        &mut fds,
                        Some(TimeSpec::from_duration(
                            Duration::from_micros(200).min(give_up - now),
                        )),
                        None,
                    );
                }
                Err(e) => return Err(Error::from_os(&self.iface, "send", e)),
            }
        }
    }

    /// Receives until `deadline`, appending every frame (data and error frames). Returns
    /// at `deadline` (never later than one batch of frames past it), or early with
    /// [`Error::BusOff`] after appending what came before it.
    pub fn recv_until(&mut self, deadline: Instant, out: &mut Vec<Received>) -> Result<(), Error> {
        loop {
            if self.drain(out)? {
                return Err(Error::BusOff {
                    iface: self.iface.clone(),
                });
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(());
            }
            let mut fds = [PollFd::new(
                self.sock.as_raw_socket().as_fd(),
                PollFlags::POLLIN,
            )];
            match ppoll(
                &mut fds,
                Some(TimeSpec::from_duration(deadline - now)),
                None,
            ) {
                Ok(_) | Err(Errno::EINTR) => {}
                Err(e) => return Err(Error::io(format!("wait for frames on {}", self.iface), e)),
            }
        }
    }

    /// Takes what the kernel holds, up to [`MAX_BATCH`] frames. Returns whether a bus-off
    /// error frame was among them.
    fn drain(&mut self, out: &mut Vec<Received>) -> Result<bool, Error> {
        let fd = self.sock.as_raw_fd();
        let mut bus_off = false;
        for _ in 0..MAX_BATCH {
            let mut buf = [0u8; FRAME_LEN];
            let mut cmsg = nix::cmsg_space!(TimeSpec, u32);
            let (bytes, stamp, drops) = {
                let mut iov = [IoSliceMut::new(&mut buf)];
                let msg = match recvmsg::<()>(fd, &mut iov, Some(&mut cmsg), MsgFlags::MSG_DONTWAIT)
                {
                    Ok(m) => m,
                    Err(Errno::EAGAIN) => break,
                    Err(Errno::EINTR) => continue,
                    Err(e) => return Err(Error::from_os(&self.iface, "receive", e.into())),
                };
                let (mut stamp, mut drops) = (None, None);
                if let Ok(cmsgs) = msg.cmsgs() {
                    for c in cmsgs {
                        match c {
                            ControlMessageOwned::ScmTimestampns(t) => stamp = Some(t),
                            ControlMessageOwned::RxqOvfl(n) => drops = Some(n),
                            _ => {}
                        }
                    }
                }
                (msg.bytes, stamp, drops)
            };
            if let Some(total) = drops {
                // The kernel's counter is cumulative (and 32-bit): count what is new.
                self.counters.dropped_rx += u64::from(total.wrapping_sub(self.kernel_drops));
                self.kernel_drops = total;
            }
            if bytes < FRAME_LEN {
                continue;
            }
            let at = self.stamp(stamp);
            let Some(payload) = decode_raw(&buf) else {
                continue;
            };
            match payload {
                Payload::Error { class, .. } => {
                    self.counters.error_frames += 1;
                    if class & CAN_ERR_BUSOFF != 0 {
                        self.counters.bus_off += 1;
                        bus_off = true;
                    }
                }
                Payload::Data(_) => self.counters.rx_frames += 1,
            }
            out.push(Received { at, payload });
        }
        Ok(bus_off)
    }

    /// The kernel's (wall clock) arrival time on the monotonic clock since open, clamped
    /// so that times never go backwards and never lie in the future.
    fn stamp(&mut self, stamp: Option<TimeSpec>) -> Duration {
        let now = self.epoch.elapsed();
        let at = stamp.map_or(now, |t| {
            let wall_ns = i128::from(t.tv_sec()) * 1_000_000_000 + i128::from(t.tv_nsec());
            let since = (wall_ns - self.epoch_wall_ns).clamp(0, u64::MAX as i128);
            Duration::from_nanos(since as u64)
        });
        let at = at.clamp(self.last_at, now.max(self.last_at));
        self.last_at = at;
        at
    }
}

/// A CAN bus in real time as the harness's transport and `twin serve` use it: a clock since
/// open, one frame out at a time, every frame in until a deadline, counters. [`CanBus`] is
/// one; `can-bridge`'s links (SocketCAN on tokio, socketcand, cannelloni) are the others.
pub trait RealBus {
    /// Why a call failed (each says what to do).
    type Error: std::error::Error + Send + Sync + 'static;
    /// Arrival times count from here.
    fn epoch(&self) -> Instant;
    /// Puts one frame on the bus.
    fn send(&mut self, frame: &CanFrame) -> Result<(), Self::Error>;
    /// Receives until `deadline`, appending every frame (data and error frames) with its
    /// arrival time since [`RealBus::epoch`].
    fn recv_until(&mut self, deadline: Instant, out: &mut Vec<Received>)
    -> Result<(), Self::Error>;
    /// Its counters since open.
    fn counters(&self) -> Counters;
    /// What it is, for reports (`vcan0`, `socketcand 127.0.0.1:29536 can0`).
    fn name(&self) -> String;
    /// What went wrong underneath that the counters do not say (bad input), if anything.
    fn problems(&self) -> Option<String> {
        None
    }
}

impl RealBus for CanBus {
    type Error = Error;
    fn epoch(&self) -> Instant {
        self.epoch
    }
    fn send(&mut self, frame: &CanFrame) -> Result<(), Error> {
        CanBus::send(self, frame)
    }
    fn recv_until(&mut self, deadline: Instant, out: &mut Vec<Received>) -> Result<(), Error> {
        CanBus::recv_until(self, deadline, out)
    }
    fn counters(&self) -> Counters {
        self.counters
    }
    fn name(&self) -> String {
        self.iface.clone()
    }
}

/// The socket's descriptor (for a reactor to wait on; frames are still taken with
/// [`CanBus::recv_until`]).
impl AsFd for CanBus {
    fn as_fd(&self) -> std::os::fd::BorrowedFd<'_> {
        self.sock.as_fd()
    }
}

/// Whether sysfs says the interface is `UP` (true when sysfs cannot tell).
fn is_up(iface: &str) -> bool {
    std::fs::read_to_string(format!("/sys/class/net/{iface}/flags"))
        .ok()
        .and_then(|s| u32::from_str_radix(s.trim().trim_start_matches("0x"), 16).ok())
        .is_none_or(|flags| flags & 1 != 0)
}

/// A frame as the kernel's `struct can_frame`.
pub fn encode_raw(frame: &CanFrame) -> [u8; FRAME_LEN] {
    let mut id = frame.raw_id();
    if frame.is_extended() {
        id |= CAN_EFF_FLAG;
    }
    if frame.is_remote_frame() {
        id |= CAN_RTR_FLAG;
    }
    let mut buf = [0u8; FRAME_LEN];
    buf[..4].copy_from_slice(&id.to_ne_bytes());
    buf[4] = frame.dlc() as u8;
    let data = frame.data();
    buf[8..8 + data.len()].copy_from_slice(data);
    buf
}

/// The kernel's `struct can_frame` as a frame (`None` for an impossible identifier).
pub fn decode_raw(buf: &[u8; FRAME_LEN]) -> Option<Payload> {
    let id = u32::from_ne_bytes([buf[0], buf[1], buf[2], buf[3]]);
    let len = usize::from(buf[4].min(8));
    let mut data = [0u8; 8];
    data.copy_from_slice(&buf[8..16]);
    if id & CAN_ERR_FLAG != 0 {
        return Some(Payload::Error {
            class: id & CAN_EFF_MASK,
            data,
        });
    }
    let ident: Id = if id & CAN_EFF_FLAG != 0 {
        ExtendedId::new(id & CAN_EFF_MASK)?.into()
    } else {
        StandardId::new((id & CAN_SFF_MASK) as u16)?.into()
    };
    let frame = if id & CAN_RTR_FLAG != 0 {
        CanFrame::new_remote(ident, len)?
    } else {
        CanFrame::new(ident, &data[..len])?
    };
    Some(Payload::Data(frame))
}

#[cfg(test)]
mod tests {

    #[test]
    fn a_pinned_thread_has_one_cpu_until_dropped() {
        use nix::sched::{CpuSet, sched_getaffinity};
        use nix::unistd::Pid;
        let count = |set: &CpuSet| {
            (0..CpuSet::count())
                .filter(|&c| set.is_set(c).unwrap())
                .count()
        };
        std::thread::spawn(move || {
            let before = sched_getaffinity(Pid::from_raw(0)).unwrap();
            let pinned = PinnedThread::here().unwrap();
            let now = sched_getaffinity(Pid::from_raw(0)).unwrap();
            assert_eq!(count(&now), 1);
            assert!(now.is_set(pinned.cpu()).unwrap());
            drop(pinned);
            let after = sched_getaffinity(Pid::from_raw(0)).unwrap();
            assert_eq!(count(&after), count(&before));
        })
        .join()
        .unwrap();
    }

    use super::*;

    #[test]
    fn raw_frames_round_trip() {
        let frames = [
            CanFrame::standard(0x123, &[1, 2, 3]).unwrap(),
            CanFrame::standard(0x7FF, &[]).unwrap(),
            CanFrame::new(ExtendedId::new(0x1ABC_DEF0).unwrap(), &[9; 8]).unwrap(),
            CanFrame::new_remote(StandardId::new(0x10).unwrap(), 4).unwrap(),
        ];
        for f in frames {
            assert_eq!(decode_raw(&encode_raw(&f)), Some(Payload::Data(f)));
        }
    }

    #[test]
    fn error_frames_decode_with_their_class() {
        let mut buf = [0u8; FRAME_LEN];
        buf[..4].copy_from_slice(&(CAN_ERR_FLAG | CAN_ERR_BUSOFF).to_ne_bytes());
        buf[4] = 8;
        assert!(
            matches!(decode_raw(&buf), Some(Payload::Error { class, .. }) if class == CAN_ERR_BUSOFF)
        );
    }

    /// Runs everywhere: on a kernel without CAN (this project's CI container) opening
    /// gives the documented error naming scripts/vcan-vm; with CAN but no such interface,
    /// the "create it" hint. Never a panic.
    #[test]
    fn opening_a_missing_interface_says_what_to_do() {
        match CanBus::open("vcan-nope9") {
            Err(e @ Error::NoCanSupport) => {
                assert!(e.to_string().contains("scripts/vcan-vm"), "{e}")
            }
            Err(e @ Error::NoInterface { .. }) => assert!(
                e.to_string()
                    .contains("ip link add dev vcan-nope9 type vcan"),
                "{e}"
            ),
            other => panic!("expected NoCanSupport or NoInterface, got {other:?}"),
        }
    }

    #[test]
    fn hints_differ_for_virtual_and_real_interfaces() {
        assert!(no_interface_hint("vcan0").contains("scripts/vcan-vm"));
        assert!(no_interface_hint("can0").contains("adapter"));
    }
}

/// The calling thread held on the CPU it runs on, until dropped (then its earlier CPU set
/// is restored).
///
/// Why a sender wants this: on `vcan` (and any interface that loops frames back through
/// the kernel's receive path) a sent frame is queued on the receive backlog of the CPU
/// the sender was on. A thread that moves to another CPU between two sends can have its
/// second frame delivered first — seen in this project's vcan tier as a status frame
/// overtaking its predecessor by 3 ms, which the harness rightly reports as a counter
/// gap. A thread that stays on one CPU keeps its frames in order. Real CAN controllers
/// serialise frames themselves; pinning does no harm there.
#[derive(Debug)]
pub struct PinnedThread {
    cpu: usize,
    before: nix::sched::CpuSet,
}

impl PinnedThread {
    /// Pins the calling thread to its current CPU.
    ///
    /// # Errors
    /// [`Error::Io`] if the CPU or the affinity cannot be read or set (e.g. a restricted
    /// cpuset): callers may go on unpinned.
    pub fn here() -> Result<Self, Error> {
        use nix::sched::{CpuSet, sched_getaffinity, sched_getcpu, sched_setaffinity};
        use nix::unistd::Pid;
        let io = |what: &str, e: nix::Error| Error::Io {
            context: format!("pinning the sending thread to one CPU: {what}"),
            source: io::Error::from(e),
        };
        let this = Pid::from_raw(0);
        let before = sched_getaffinity(this).map_err(|e| io("reading its CPU set", e))?;
        let cpu = sched_getcpu().map_err(|e| io("reading its CPU", e))?;
        let mut one = CpuSet::new();
        one.set(cpu).map_err(|e| io("building the CPU set", e))?;
        sched_setaffinity(this, &one).map_err(|e| io("setting its CPU set", e))?;
        Ok(Self { cpu, before })
    }

    /// The CPU the thread is held on.
    pub fn cpu(&self) -> usize {
        self.cpu
    }
}

impl Drop for PinnedThread {
    fn drop(&mut self) {
        let _ = nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &self.before);
    }
}
