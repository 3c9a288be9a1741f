//! A network link to a CAN bus, on a tokio runtime of its own, behind one synchronous API.
//!
//! [`Link`] is what the harness's transport and `twin serve` hold: [`Link::send`] queues a
//! frame (never blocks), [`Link::recv_until`] waits for frames until a deadline (like
//! `can_socket::CanBus::recv_until`: it returns at the deadline, not at the first frame).
//! Underneath, one thread runs a current-thread tokio runtime with the link's tasks; frames
//! cross between the two through bounded channels, so a stalled network costs queue
//! space, counted, never a blocked caller.
//!
//! Three kinds, one each of [`Link::socketcand_client`], [`Link::socketcand_server`],
//! [`Link::cannelloni`]. A client or cannelloni link that loses its peer reports
//! [`LinkError::Lost`] from then on (the harness's silence watch turns that into an
//! abort); a server outlives its clients.
//!
//! Every frame is stamped when it arrives here, on the link's monotonic clock since
//! [`Link::epoch`] (what the peer stamped it with is its own clock, and not used).

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use can_protocol::CanFrame;
use can_socket::{Payload, Received};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::tcp::{OwnedReadHalf, OwnedWriteHalf};
use tokio::net::{TcpListener, TcpStream, UdpSocket};
use tokio::sync::{broadcast, mpsc, oneshot};

use crate::cannelloni::{self, Entry};
use crate::socketcand::{self, Framer, Message, SocketcandError, Stamp};

/// Frames waiting for the caller of [`Link::recv_until`] (seconds of the twin's ~1 000
/// frames/s); past that they are dropped and counted.
const RX_QUEUE: usize = 8192;
/// Frames waiting to go out.
const TX_QUEUE: usize = 4096;
/// How long each reply of the socketcand handshake may take.
const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(2);
/// The socketcand server holds back frames this long after `< rawmode >`'s `< ok >`:
/// python-can reads that reply with one `recv(256)` and compares it whole, so a frame in
/// the same read would fail its handshake.
const RAW_GRACE: Duration = Duration::from_millis(20);

/// Why a link could not be opened or went away, with what to do.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The runtime or its thread could not be started.
    #[error("cannot start the network link's runtime: {0}")]
    Runtime(std::io::Error),
    /// Nobody answered at the address within the time given.
    #[error(
        "cannot connect to socketcand at {addr} within {waited_ms} ms: {source}; is socketcand (or `twin serve --socketcand-listen {addr}`) running there?"
    )]
    Connect {
        /// Where.
        addr: SocketAddr,
        /// How long it tried.
        waited_ms: u64,
        /// The last error.
        source: std::io::Error,
    },
    /// A local address could not be bound.
    #[error("cannot bind {addr}: {source}; is another process using it?")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The OS error.
        source: std::io::Error,
    },
    /// The server did not follow the socketcand handshake.
    #[error(
        "socketcand at {addr}: expected {expected} during the handshake, got {got}; is it a socketcand server?"
    )]
    Handshake {
        /// Where.
        addr: SocketAddr,
        /// What was due.
        expected: &'static str,
        /// What came (or why nothing did).
        got: String,
    },
    /// The server refused to open the bus.
    #[error(
        "socketcand at {addr} refused to open {bus}: `{reply}`; is {bus} among the buses it serves (its -i list)?"
    )]
    Refused {
        /// Where.
        addr: SocketAddr,
        /// The bus asked for.
        bus: String,
        /// What it said.
        reply: String,
    },
    /// The peer went away (closed, reset) after the link was up.
    #[error("the link to {peer} was lost: {why}")]
    Lost {
        /// The peer.
        peer: String,
        /// What happened.
        why: String,
    },
    /// A SocketCAN interface could not be opened ([`Link::socketcan`]); it says what to do.
    #[error(transparent)]
    Socket(#[from] can_socket::Error),
    /// More frames are waiting to go out than the queue holds: the network is not
    /// taking them.
    #[error("{TX_QUEUE} frames wait to go to {peer}: the network is not taking them")]
    TxFull {
        /// The peer.
        peer: String,
    },
}

/// What a link counted since it was opened. Nothing a peer sent is dropped uncounted.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Data and remote frames received.
    pub rx_frames: u64,
    /// Frames sent (written to the network).
    pub tx_frames: u64,
    /// Error frames received.
    pub error_frames: u64,
    /// Frames received but dropped: the caller's queue was full.
    pub dropped_rx: u64,
    /// Frames not sent: a client lagged behind the server's queue, or the link was down.
    pub dropped_tx: u64,
    /// Messages or packets that were not understood (each a codec error).
    pub bad_input: u64,
    /// CAN FD frames received (foreign to this classic-CAN protocol; counted, dropped).
    pub fd_frames: u64,
    /// Clients that connected (socketcand server), or 1 for a client link.
    pub connections: u64,
    /// The first bad input, as its error says it.
    pub first_bad: Option<String>,
}

#[derive(Default)]
struct Shared {
    rx_frames: AtomicU64,
    tx_frames: AtomicU64,
    error_frames: AtomicU64,
    dropped_rx: AtomicU64,
    dropped_tx: AtomicU64,
    bad_input: AtomicU64,
    fd_frames: AtomicU64,
    connections: AtomicU64,
    first_bad: Mutex<Option<String>>,
    lost: Mutex<Option<String>>,
}

impl Shared {
    fn bad(&self, what: impl std::fmt::Display) {
        self.bad_input.fetch_add(1, Ordering::Relaxed);
        if let Ok(mut first) = self.first_bad.lock() {
            first.get_or_insert_with(|| what.to_string());
        }
    }

    fn lose(&self, why: impl std::fmt::Display) {
        if let Ok(mut lost) = self.lost.lock() {
            lost.get_or_insert_with(|| why.to_string());
        }
    }

    fn count(counter: &AtomicU64, n: u64) {
        counter.fetch_add(n, Ordering::Relaxed);
    }
}

/// The caller's end of the receive queue, stamping each frame on arrival.
#[derive(Clone)]
struct Inbox {
    tx: SyncSender<Received>,
    epoch: Instant,
    shared: Arc<Shared>,
}

impl Inbox {
    fn deliver(&self, payload: Payload) {
        self.deliver_at(self.epoch.elapsed(), payload);
    }

    /// A frame that arrived `at` after [`Link::epoch`] (a SocketCAN frame's kernel stamp).
    fn deliver_at(&self, at: Duration, payload: Payload) {
        let counter = match payload {
            Payload::Data(_) => &self.shared.rx_frames,
            Payload::Error { .. } => &self.shared.error_frames,
        };
        Shared::count(counter, 1);
        if let Err(TrySendError::Full(_)) = self.tx.try_send(Received { at, payload }) {
            Shared::count(&self.shared.dropped_rx, 1);
        }
    }
}

/// Where [`Link::send`] puts frames: one peer's queue, or every client of a server.
enum Outbox {
    Queue(mpsc::Sender<CanFrame>),
    Fanout(broadcast::Sender<CanFrame>),
}

/// The runtime's thread: told to stop and joined on drop.
struct Driver {
    stop: Option<oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Drop for Driver {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn runtime() -> Result<tokio::runtime::Runtime, LinkError> {
    tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()
        .map_err(LinkError::Runtime)
}

/// Runs `task` on `rt` in a thread of its own until it ends or the driver is dropped.
fn drive<F>(name: &str, rt: tokio::runtime::Runtime, task: F) -> Result<Driver, LinkError>
where
    F: std::future::Future<Output = ()> + Send + 'static,
{
    let (stop, stopped) = oneshot::channel::<()>();
    let thread = std::thread::Builder::new()
        .name(name.into())
        .spawn(move || {
            rt.block_on(async move {
                tokio::select! {
                    () = task => {}
                    _ = stopped => {}
                }
            });
        })
        .map_err(LinkError::Runtime)?;
    Ok(Driver {
        stop: Some(stop),
        thread: Some(thread),
    })
}

/// A CAN bus over the network (see the module's documentation).
pub struct Link {
    peer: String,
    epoch: Instant,
    rx: Receiver<Received>,
    tx: Outbox,
    shared: Arc<Shared>,
    _driver: Driver,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link").field("peer", &self.peer).finish()
    }
}

impl Link {
    fn parts(peer: String) -> (Inbox, Receiver<Received>, Arc<Shared>, String) {
        let (tx, rx) = std::sync::mpsc::sync_channel(RX_QUEUE);
        let shared = Arc::new(Shared::default());
        let inbox = Inbox {
            tx,
            epoch: Instant::now(),
            shared: Arc::clone(&shared),
        };
        (inbox, rx, shared, peer)
    }

    /// Connects to the socketcand server at `addr` (retrying for up to `patience` while
    /// nobody listens yet), opens `bus` and switches to raw mode.
    pub fn socketcand_client(
        addr: SocketAddr,
        bus: &str,
        patience: Duration,
    ) -> Result<Self, LinkError> {
        let rt = runtime()?;
        let stream = rt.block_on(client::connect(addr, bus, patience))?;
        Self::point_to_point(
            format!("socketcand {addr} {bus}"),
            (rt, "socketcand-client"),
            |inbox, frames, shared| client::run(stream, inbox, frames, shared),
        )
    }

    /// A link to one peer: `task` on `rt` in a thread named `thread`, fed from a queue.
    fn point_to_point<F>(
        peer: String,
        (rt, thread): (tokio::runtime::Runtime, &str),
        task: impl FnOnce(Inbox, mpsc::Receiver<CanFrame>, Arc<Shared>) -> F,
    ) -> Result<Self, LinkError>
    where
        F: std::future::Future<Output = ()> + Send + 'static,
    {
        let (inbox, rx, shared, peer) = Self::parts(peer);
        Shared::count(&shared.connections, 1);
        let (tx, frames) = mpsc::channel(TX_QUEUE);
        let epoch = inbox.epoch;
        let driver = drive(thread, rt, task(inbox, frames, Arc::clone(&shared)))?;
        Ok(Self {
            peer,
            epoch,
            rx,
            tx: Outbox::Queue(tx),
            shared,
            _driver: driver,
        })
    }

    /// Serves the bus `bus` to socketcand clients on `listen` (any number of them; each
    /// in raw mode gets every frame [`Link::send`] puts on the bus, and whatever any of
    /// them sends arrives here). Returns once the port is bound, with the address bound
    /// (port 0 picks a free one). A client that opens another bus is refused (`< error
    /// could not open bus >`) and closed, as socketcand does; frames go to a client only
    /// from 20 ms after its `< rawmode >` was answered (python-can reads that reply whole).
    pub fn socketcand_server(
        listen: SocketAddr,
        bus: &str,
    ) -> Result<(Self, SocketAddr), LinkError> {
        let rt = runtime()?;
        let listener =
            rt.block_on(TcpListener::bind(listen))
                .map_err(|source| LinkError::Bind {
                    addr: listen,
                    source,
                })?;
        let local = listener.local_addr().map_err(|source| LinkError::Bind {
            addr: listen,
            source,
        })?;
        let (inbox, rx, shared, peer) = Self::parts(format!("socketcand clients on {local}"));
        let (tx, _) = broadcast::channel(TX_QUEUE);
        let epoch = inbox.epoch;
        let task = server::run(
            listener,
            bus.to_string(),
            inbox,
            tx.clone(),
            Arc::clone(&shared),
        );
        let driver = drive("socketcand-server", rt, task)?;
        let link = Self {
            peer,
            epoch,
            rx,
            tx: Outbox::Fanout(tx),
            shared,
            _driver: driver,
        };
        Ok((link, local))
    }

    /// A cannelloni endpoint: UDP on `local`, frames to and from `peer` only (packets from
    /// anyone else are bad input). Both ends of a cannelloni tunnel are this.
    pub fn cannelloni(local: SocketAddr, peer: SocketAddr) -> Result<Self, LinkError> {
        let rt = runtime()?;
        let socket = rt
            .block_on(UdpSocket::bind(local))
            .map_err(|source| LinkError::Bind {
                addr: local,
                source,
            })?;
        Self::point_to_point(
            format!("cannelloni {peer}"),
            (rt, "cannelloni"),
            |inbox, frames, shared| udp::run(socket, peer, inbox, frames, shared),
        )
    }

    /// A SocketCAN interface on a tokio runtime in a thread of its own, as the network
    /// links are: the socket on the runtime's reactor (an `AsyncFd`, as `socketcan`'s tokio
    /// support does it), its frames taken with `can_socket`'s `recvmsg` (kernel stamps,
    /// drop counts) and queued for [`Link::recv_until`]; [`Link::send`]'s frames written
    /// from that thread, which is held on one CPU so that vcan keeps their order. A bus-off,
    /// the interface going down or a failed write is [`LinkError::Lost`] from then on;
    /// frames sent after it are still tried (the E-stop).
    ///
    /// The harness's SocketCAN path; the vcan tier measures its tick lateness against
    /// `ppoll` on the run's own thread each time (README, "SocketCAN on tokio").
    pub fn socketcan(iface: &str) -> Result<Self, LinkError> {
        let rt = runtime()?;
        let bus = can_socket::CanBus::open(iface)?;
        Self::point_to_point(
            iface.to_string(),
            (rt, "socketcan"),
            |inbox, frames, shared| socketcan::run(bus, inbox, frames, shared),
        )
    }

    /// What the link goes to, for reports (`socketcand 127.0.0.1:29536 can0`).
    pub fn peer(&self) -> &str {
        &self.peer
    }

    /// The link's clock starts here: frames are stamped with the time since.
    pub fn epoch(&self) -> Instant {
        self.epoch
    }

    /// Time since [`Link::epoch`].
    pub fn elapsed(&self) -> Duration {
        self.epoch.elapsed()
    }

    fn lost(&self) -> Option<LinkError> {
        let why = self.shared.lost.lock().ok()?.clone()?;
        Some(LinkError::Lost {
            peer: self.peer.clone(),
            why,
        })
    }

    /// Queues `frame` for the bus. Never blocks: a full queue is [`LinkError::TxFull`],
    /// a lost peer [`LinkError::Lost`] (the frame is still queued: a peer that closed only
    /// its side of the connection still reads it, and [`LinkStats::tx_frames`] counts what
    /// was written). A server without clients takes it (a bus with nobody listening).
    pub fn send(&mut self, frame: &CanFrame) -> Result<(), LinkError> {
        if let Some(lost) = self.lost() {
            // Best effort still: a peer that closed only its side still reads.
            if let Outbox::Queue(q) = &self.tx {
                let _ = q.try_send(*frame);
            }
            return Err(lost);
        }
        match &self.tx {
            Outbox::Queue(q) => q.try_send(*frame).map_err(|e| {
                Shared::count(&self.shared.dropped_tx, 1);
                match e {
                    mpsc::error::TrySendError::Full(_) => LinkError::TxFull {
                        peer: self.peer.clone(),
                    },
                    mpsc::error::TrySendError::Closed(_) => {
                        self.lost().unwrap_or(LinkError::Lost {
                            peer: self.peer.clone(),
                            why: "its task ended".into(),
                        })
                    }
                }
            }),
            Outbox::Fanout(b) => {
                let _ = b.send(*frame);
                Ok(())
            }
        }
    }

    /// Receives until `deadline`, appending every frame (data and error frames) with its
    /// arrival time. Returns at `deadline`; on a lost link it still waits until then (so
    /// time passes as on a bus) and then returns [`LinkError::Lost`].
    pub fn recv_until(
        &mut self,
        deadline: Instant,
        out: &mut Vec<Received>,
    ) -> Result<(), LinkError> {
        loop {
            let now = Instant::now();
            let wait = deadline.saturating_duration_since(now);
            match self.rx.recv_timeout(wait) {
                Ok(r) => {
                    out.push(r);
                    out.extend(self.rx.try_iter());
                    if Instant::now() >= deadline {
                        break;
                    }
                }
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => {
                    std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
                    break;
                }
            }
        }
        match self.lost() {
            Some(lost) => Err(lost),
            None => Ok(()),
        }
    }

    /// Everything counted so far.
    pub fn stats(&self) -> LinkStats {
        let s = &self.shared;
        let n = |c: &AtomicU64| c.load(Ordering::Relaxed);
        LinkStats {
            rx_frames: n(&s.rx_frames),
            tx_frames: n(&s.tx_frames),
            error_frames: n(&s.error_frames),
            dropped_rx: n(&s.dropped_rx),
            dropped_tx: n(&s.dropped_tx),
            bad_input: n(&s.bad_input),
            fd_frames: n(&s.fd_frames),
            connections: n(&s.connections),
            first_bad: s.first_bad.lock().ok().and_then(|f| f.clone()),
        }
    }

    /// What went wrong on the link, in one line, if anything did (bad input, drops).
    pub fn problems(&self) -> Option<String> {
        let s = self.stats();
        let mut parts = Vec::new();
        if s.bad_input > 0 {
            let first = s.first_bad.as_deref().unwrap_or("?");
            parts.push(format!(
                "{} bad message(s) or packet(s), the first: {first}",
                s.bad_input
            ));
        }
        if s.fd_frames > 0 {
            parts.push(format!("{} CAN FD frame(s) dropped", s.fd_frames));
        }
        if s.dropped_rx > 0 {
            parts.push(format!(
                "{} received frame(s) dropped (queue full)",
                s.dropped_rx
            ));
        }
        if s.dropped_tx > 0 {
            parts.push(format!("{} frame(s) not sent", s.dropped_tx));
        }
        (!parts.is_empty()).then(|| format!("{}: {}", self.peer, parts.join("; ")))
    }
}

impl can_socket::RealBus for Link {
    type Error = LinkError;
    fn epoch(&self) -> Instant {
        self.epoch
    }
    fn send(&mut self, frame: &CanFrame) -> Result<(), LinkError> {
        Link::send(self, frame)
    }
    fn recv_until(&mut self, deadline: Instant, out: &mut Vec<Received>) -> Result<(), LinkError> {
        Link::recv_until(self, deadline, out)
    }
    /// A link's counters as a socket's (a link cannot tell a bus-off from other loss).
    fn counters(&self) -> can_socket::Counters {
        let s = self.stats();
        can_socket::Counters {
            rx_frames: s.rx_frames,
            tx_frames: s.tx_frames,
            error_frames: s.error_frames,
            bus_off: 0,
            dropped_rx: s.dropped_rx,
        }
    }
    fn name(&self) -> String {
        self.peer.clone()
    }
    fn problems(&self) -> Option<String> {
        Link::problems(self)
    }
}

/// The wall clock as socketcand stamps frames (`SO_TIMESTAMP`'s `timeval`).
fn wall_stamp() -> Stamp {
    let d = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap_or_default();
    Stamp {
        secs: d.as_secs(),
        usecs: d.subsec_micros(),
    }
}

/// Reads socketcand messages from `read` and hands each to `on` until the peer closes
/// (`Ok`) or the connection fails (`Err`); bad input is counted on `shared` and, when it is
/// an unknown command, handed to `unknown` (a server answers it).
async fn read_messages(
    mut read: OwnedReadHalf,
    shared: &Shared,
    mut on: impl FnMut(Message<'_>),
    mut unknown: impl FnMut(),
) -> Result<(), std::io::Error> {
    let mut framer = Framer::new();
    let mut buf = vec![0u8; 8192];
    loop {
        let n = read.read(&mut buf).await?;
        if n == 0 {
            if let Some(e) = framer.finish() {
                shared.bad(e);
            }
            return Ok(());
        }
        framer.push(&buf[..n]);
        while let Some(m) = framer.next_message() {
            match m.and_then(socketcand::parse) {
                Ok(msg) => on(msg),
                Err(e @ SocketcandError::Unknown { .. }) => {
                    shared.bad(e);
                    unknown();
                }
                Err(e) => shared.bad(e),
            }
        }
    }
}

mod client {
    use super::*;

    /// Connects, retrying while nothing listens, for up to `patience`.
    async fn dial(addr: SocketAddr, patience: Duration) -> Result<TcpStream, LinkError> {
        let start = Instant::now();
        loop {
            match TcpStream::connect(addr).await {
                Ok(s) => {
                    let _ = s.set_nodelay(true);
                    return Ok(s);
                }
                Err(source) if start.elapsed() >= patience => {
                    return Err(LinkError::Connect {
                        addr,
                        waited_ms: u64::try_from(start.elapsed().as_millis()).unwrap_or(u64::MAX),
                        source,
                    });
                }
                Err(_) => tokio::time::sleep(Duration::from_millis(20)).await,
            }
        }
    }

    /// The next message of the handshake, as text (the server sends nothing else then).
    async fn expect(
        stream: &mut TcpStream,
        framer: &mut Framer,
        addr: SocketAddr,
        expected: &'static str,
    ) -> Result<String, LinkError> {
        let handshake = |got: String| LinkError::Handshake {
            addr,
            expected,
            got,
        };
        let mut buf = [0u8; 512];
        let deadline = tokio::time::Instant::now() + HANDSHAKE_TIMEOUT;
        loop {
            if let Some(m) = framer.next_message() {
                return m.map(str::to_string).map_err(|e| handshake(e.to_string()));
            }
            let read = tokio::time::timeout_at(deadline, stream.read(&mut buf)).await;
            match read {
                Err(_) => {
                    return Err(handshake(format!(
                        "nothing for {} ms",
                        HANDSHAKE_TIMEOUT.as_millis()
                    )));
                }
                Ok(Ok(0)) => return Err(handshake("the connection closed".into())),
                Ok(Ok(n)) => framer.push(&buf[..n]),
                Ok(Err(e)) => return Err(handshake(e.to_string())),
            }
        }
    }

    /// `< hi >`, `< open BUS >` → `< ok >`, `< rawmode >` → `< ok >`.
    pub(super) async fn connect(
        addr: SocketAddr,
        bus: &str,
        patience: Duration,
    ) -> Result<TcpStream, LinkError> {
        let mut stream = dial(addr, patience).await?;
        let mut framer = Framer::new();
        let io = |e: std::io::Error| LinkError::Handshake {
            addr,
            expected: "to send its commands",
            got: e.to_string(),
        };
        let hi = expect(&mut stream, &mut framer, addr, "`< hi >`").await?;
        if socketcand::parse(&hi) != Ok(Message::Hi) {
            return Err(LinkError::Handshake {
                addr,
                expected: "`< hi >`",
                got: hi,
            });
        }
        let mut out = Vec::new();
        Message::Open { bus }.write(&mut out);
        stream.write_all(&out).await.map_err(io)?;
        let reply = expect(&mut stream, &mut framer, addr, "`< ok >` to `< open >`").await?;
        match socketcand::parse(&reply) {
            Ok(Message::Ok) => {}
            Ok(Message::Error { .. }) => {
                return Err(LinkError::Refused {
                    addr,
                    bus: bus.into(),
                    reply,
                });
            }
            _ => {
                return Err(LinkError::Handshake {
                    addr,
                    expected: "`< ok >`",
                    got: reply,
                });
            }
        }
        stream.write_all(b"< rawmode >").await.map_err(io)?;
        let reply = expect(&mut stream, &mut framer, addr, "`< ok >` to `< rawmode >`").await?;
        if socketcand::parse(&reply) != Ok(Message::Ok) {
            return Err(LinkError::Handshake {
                addr,
                expected: "`< ok >` to `< rawmode >`",
                got: reply,
            });
        }
        Ok(stream)
    }

    /// Raw mode until the server goes: its frames in, ours out.
    pub(super) async fn run(
        stream: TcpStream,
        inbox: Inbox,
        frames: mpsc::Receiver<CanFrame>,
        shared: Arc<Shared>,
    ) {
        let (read, write) = stream.into_split();
        let reader = async {
            let r = read_messages(
                read,
                &shared,
                |m| match m {
                    Message::Frame { frame, .. } => inbox.deliver(Payload::Data(frame)),
                    Message::ErrorFrame { class, .. } => inbox.deliver(Payload::Error {
                        class,
                        data: [0; 8],
                    }),
                    Message::Echo | Message::Ok => {}
                    Message::Error { text } => {
                        shared.bad(format!("the server said `< error {text} >`"))
                    }
                    other => shared.bad(format!("unexpected from a server in raw mode: {other:?}")),
                },
                || {},
            )
            .await;
            match r {
                Ok(()) => shared.lose("the server closed the connection"),
                Err(e) => shared.lose(e),
            }
        };
        // The writer outlives a server that only closed its side: what is sent after (the
        // harness's E-stop) still goes out while the connection takes it.
        let writer = write_frames(write, frames, &shared, socketcand::write_send);
        tokio::join!(reader, writer);
    }
}

/// Writes each queued frame (and whatever else is queued by then, in one write) until the
/// queue closes or the connection fails.
async fn write_frames(
    mut write: OwnedWriteHalf,
    mut frames: mpsc::Receiver<CanFrame>,
    shared: &Shared,
    format: fn(&CanFrame, &mut Vec<u8>),
) {
    let mut out = Vec::with_capacity(4096);
    while let Some(frame) = frames.recv().await {
        out.clear();
        format(&frame, &mut out);
        let mut n = 1;
        while let Ok(f) = frames.try_recv() {
            format(&f, &mut out);
            n += 1;
        }
        if let Err(e) = write.write_all(&out).await {
            Shared::count(&shared.dropped_tx, n);
            shared.lose(e);
            return;
        }
        Shared::count(&shared.tx_frames, n);
    }
}

mod server {
    use super::*;

    /// Accepts clients for ever, each served on a task of its own.
    pub(super) async fn run(
        listener: TcpListener,
        bus: String,
        inbox: Inbox,
        frames: broadcast::Sender<CanFrame>,
        shared: Arc<Shared>,
    ) {
        let bus: Arc<str> = bus.into();
        loop {
            let Ok((stream, _)) = listener.accept().await else {
                tokio::time::sleep(Duration::from_millis(10)).await;
                continue;
            };
            let _ = stream.set_nodelay(true);
            Shared::count(&shared.connections, 1);
            tokio::spawn(serve_client(
                stream,
                Arc::clone(&bus),
                inbox.clone(),
                frames.subscribe(),
                Arc::clone(&shared),
            ));
        }
    }

    /// What the reader tells the writer of one client.
    enum Say {
        /// A reply.
        Text(&'static [u8]),
        /// Raw mode on (frames flow after [`RAW_GRACE`]) or off.
        Raw(bool),
        /// The client must go (after the reply before this).
        Close,
    }

    /// One client: `< hi >`, then its commands as socketcand's states take them.
    async fn serve_client(
        stream: TcpStream,
        bus: Arc<str>,
        inbox: Inbox,
        frames: broadcast::Receiver<CanFrame>,
        shared: Arc<Shared>,
    ) {
        let (read, write) = stream.into_split();
        let (say, said) = mpsc::unbounded_channel::<Say>();
        let _ = say.send(Say::Text(b"< hi >"));
        let mut opened = false;
        let refuse = || {
            let _ = say.send(Say::Text(b"< error unknown command >"));
        };
        let reader = read_messages(
            read,
            &shared,
            |m| {
                let reply = match (m, opened) {
                    (Message::Open { bus: asked }, false) if asked == &*bus => {
                        opened = true;
                        vec![Say::Text(b"< ok >")]
                    }
                    (Message::Open { .. }, false) => {
                        vec![Say::Text(b"< error could not open bus >"), Say::Close]
                    }
                    (Message::RawMode, true) => vec![Say::Text(b"< ok >"), Say::Raw(true)],
                    (Message::BcmMode, true) => vec![Say::Raw(false), Say::Text(b"< ok >")],
                    (Message::Echo, true) => vec![Say::Text(b"< echo >")],
                    (Message::Send(frame), true) => {
                        inbox.deliver(Payload::Data(frame));
                        vec![]
                    }
                    (other, _) => {
                        shared.bad(format!(
                            "a client sent {other:?} where socketcand does not take it"
                        ));
                        vec![Say::Text(b"< error unknown command >")]
                    }
                };
                for r in reply {
                    let _ = say.send(r);
                }
            },
            refuse,
        );
        let writer = client_writer(write, said, frames, &shared);
        tokio::select! {
            _ = reader => {}
            () = writer => {}
        }
    }

    /// Replies in order, and the bus's frames while the client is in raw mode.
    async fn client_writer(
        mut write: OwnedWriteHalf,
        mut said: mpsc::UnboundedReceiver<Say>,
        mut frames: broadcast::Receiver<CanFrame>,
        shared: &Shared,
    ) {
        let mut raw_from: Option<tokio::time::Instant> = None;
        let mut out = Vec::with_capacity(4096);
        loop {
            out.clear();
            let mut n = 0;
            tokio::select! {
                s = said.recv() => match s {
                    Some(Say::Text(t)) => out.extend_from_slice(t),
                    Some(Say::Raw(on)) => {
                        raw_from = on.then(|| tokio::time::Instant::now() + RAW_GRACE);
                    }
                    Some(Say::Close) | None => return,
                },
                f = frames.recv() => match f {
                    Ok(frame) => {
                        let at = wall_stamp();
                        let mut take = |frame: CanFrame, out: &mut Vec<u8>| {
                            if raw_from.is_some_and(|t| tokio::time::Instant::now() >= t) {
                                socketcand::write_frame(&frame, at, out);
                                n += 1;
                            }
                        };
                        take(frame, &mut out);
                        while let Ok(f) = frames.try_recv() {
                            take(f, &mut out);
                        }
                    }
                    Err(broadcast::error::RecvError::Lagged(k)) => Shared::count(&shared.dropped_tx, k),
                    Err(broadcast::error::RecvError::Closed) => return,
                },
            }
            if !out.is_empty() && write.write_all(&out).await.is_err() {
                return;
            }
            Shared::count(&shared.tx_frames, n);
        }
    }
}

mod udp {
    use super::*;

    /// Packets from `peer` in, frames to `peer` out (one packet per burst), until dropped.
    pub(super) async fn run(
        socket: UdpSocket,
        peer: SocketAddr,
        inbox: Inbox,
        mut frames: mpsc::Receiver<CanFrame>,
        shared: Arc<Shared>,
    ) {
        let mut buf = vec![0u8; 65_536];
        let mut entries = Vec::with_capacity(64);
        let mut burst: Vec<CanFrame> = Vec::with_capacity(64);
        let mut packet = Vec::with_capacity(1500);
        let mut seq: u8 = 0;
        loop {
            tokio::select! {
                r = socket.recv_from(&mut buf) => match r {
                    Ok((n, from)) if from == peer => {
                        entries.clear();
                        match cannelloni::decode(&buf[..n], &mut entries) {
                            Ok(_) => entries.drain(..).for_each(|e| take(e, &inbox, &shared)),
                            Err(e) => shared.bad(format!("packet from {from}: {e}")),
                        }
                    }
                    Ok((n, from)) => shared.bad(format!("a {n}-byte packet from {from}, not the peer {peer}")),
                    // ICMP port unreachable from an earlier send, on some systems: the peer
                    // is not up yet; the silence watch decides when that is too long.
                    Err(_) => tokio::time::sleep(Duration::from_millis(1)).await,
                },
                f = frames.recv() => {
                    let Some(f) = f else { return };
                    burst.clear();
                    burst.push(f);
                    while let Ok(f) = frames.try_recv() {
                        burst.push(f);
                    }
                    let mut sent = 0;
                    while sent < burst.len() {
                        packet.clear();
                        let n = cannelloni::encode(seq, &burst[sent..], &mut packet);
                        seq = seq.wrapping_add(1);
                        match socket.send_to(&packet, peer).await {
                            Ok(_) => Shared::count(&shared.tx_frames, n as u64),
                            Err(_) => Shared::count(&shared.dropped_tx, n as u64),
                        }
                        sent += n;
                    }
                }
            }
        }
    }

    fn take(e: Entry, inbox: &Inbox, shared: &Shared) {
        match e {
            Entry::Data(frame) => inbox.deliver(Payload::Data(frame)),
            Entry::Error { class } => inbox.deliver(Payload::Error {
                class,
                data: [0; 8],
            }),
            Entry::Fd { .. } => Shared::count(&shared.fd_frames, 1),
        }
    }
}

mod socketcan {
    use std::os::fd::AsFd;

    use tokio::io::Interest;
    use tokio::io::unix::AsyncFd;

    use super::*;

    /// The socket's frames in, the queue's frames out, until the link is dropped. A
    /// failed receive (bus-off, the interface down) loses the link but not the writer:
    /// what the runner sends after it (the E-stop) is still tried, each frame for at most
    /// `can_socket::SEND_TIMEOUT`, as the run's own thread would.
    pub(super) async fn run(
        mut bus: can_socket::CanBus,
        inbox: Inbox,
        mut frames: mpsc::Receiver<CanFrame>,
        shared: Arc<Shared>,
    ) {
        // Held on one CPU: vcan delivers a sender's frames in order only within one CPU's
        // backlog (can_socket::PinnedThread). Best effort, as on the run's own thread.
        let _pinned = can_socket::PinnedThread::here().ok();
        let ready = match bus.as_fd().try_clone_to_owned().and_then(|fd| {
            // tokio deprecated the safe constructor for descriptors it does not own; this
            // `OwnedFd` is a duplicate the registration owns, open as long as it is.
            #[allow(deprecated)]
            AsyncFd::with_interest(fd, Interest::READABLE)
        }) {
            Ok(r) => r,
            Err(e) => {
                shared.lose(format!("cannot register {} with tokio: {e}", bus.iface()));
                return;
            }
        };
        // Kernel stamps are on the bus's clock; the link's starts a little later.
        let offset = inbox.epoch.saturating_duration_since(bus.epoch());
        let mut got = Vec::with_capacity(256);
        let mut kernel_drops = 0;
        let mut reading = true;
        loop {
            tokio::select! {
                r = ready.readable(), if reading => {
                    if let Ok(mut guard) = r {
                        guard.clear_ready();
                    }
                    // Readiness is cleared first, so a frame after this wakes the next
                    // wait; taken until the kernel holds none (a deadline already past
                    // takes one batch).
                    loop {
                        let result = bus.recv_until(Instant::now(), &mut got);
                        let n = got.len();
                        for r in got.drain(..) {
                            inbox.deliver_at(r.at.saturating_sub(offset), r.payload);
                        }
                        let drops = bus.counters().dropped_rx;
                        Shared::count(&shared.dropped_rx, drops - kernel_drops);
                        kernel_drops = drops;
                        if let Err(e) = result {
                            shared.lose(e);
                            reading = false;
                            break;
                        }
                        if n == 0 {
                            break;
                        }
                    }
                }
                f = frames.recv() => {
                    let Some(f) = f else { return };
                    match bus.send(&f) {
                        Ok(()) => Shared::count(&shared.tx_frames, 1),
                        Err(e) => {
                            Shared::count(&shared.dropped_tx, 1);
                            shared.lose(e);
                        }
                    }
                }
            }
        }
    }
}
