//! Tests on a real SocketCAN bus. They need `vcan0` (and root, for `ip link`): run them
//! under scripts/vcan-vm, one at a time (one vcan0 is one shared bus):
//!
//! ```text
//! CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUNNER=$PWD/scripts/vcan-vm \
//!   cargo test -p transport --features vcan-tests --test vcan -- --test-threads=1
//! ```

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use can_protocol::CanFrame;
use can_socket::{CanBus, Payload, Received};
use hil_time::{DurationNs, TimeNs};
use transport::link::LinkBus;
use transport::socketcan::SocketCanBus;
use transport::{Transport, TransportError};

const IFACE: &str = "vcan0";

fn ip(args: &[&str]) {
    let st = Command::new("ip").args(args).status().expect("run ip");
    assert!(st.success(), "ip {args:?} failed");
}

fn frame(id: u16, data: &[u8]) -> CanFrame {
    CanFrame::standard(id, data).expect("valid frame")
}

fn recv_for(bus: &mut CanBus, d: Duration) -> Vec<Received> {
    let mut out = Vec::new();
    bus.recv_until(Instant::now() + d, &mut out)
        .expect("receive");
    out
}

fn data_frames(rx: &[Received]) -> Vec<CanFrame> {
    rx.iter()
        .filter_map(|r| match r.payload {
            Payload::Data(f) => Some(f),
            Payload::Error { .. } => None,
        })
        .collect()
}

/// The ways the harness can drive a SocketCAN interface (`--socketcan-io`).
const WAYS: [&str; 2] = ["ppoll", "tokio"];

fn open_way(way: &str) -> Box<dyn Transport> {
    match way {
        "ppoll" => Box::new(SocketCanBus::open(IFACE).expect("open")),
        _ => Box::new(LinkBus::socketcan(IFACE).expect("open")),
    }
}

#[test]
fn frames_go_from_one_socket_to_another_in_order() {
    for way in WAYS {
        frames_arrive_in_order(way);
    }
}

fn frames_arrive_in_order(way: &str) {
    let mut a = SocketCanBus::open(IFACE).expect("open a");
    let mut b = open_way(way);
    let sent: Vec<CanFrame> = (0..50u8)
        .map(|i| frame(0x100 + u16::from(i), &[i, 1, 2]))
        .collect();
    for f in &sent {
        a.send(f).expect("send");
    }
    let mut rx = Vec::new();
    let until = b.now() + DurationNs::from_ms(200);
    b.advance(until, &mut rx).expect("advance");
    assert!(b.now() >= until, "advance returned early ({way})");
    assert_eq!(
        rx.iter().map(|t| t.frame).collect::<Vec<_>>(),
        sent,
        "{way}"
    );
    assert!(
        rx.windows(2).all(|w| w[0].at <= w[1].at),
        "timestamps go backwards"
    );
    assert!(
        rx.iter().all(|t| t.at <= b.now()),
        "timestamp in the future"
    );
    assert_eq!(b.stats().dropped_rx, 0);
    assert!(b.describe().starts_with(IFACE), "{}", b.describe());
    assert!(!b.is_bench(), "{way}: vcan carries no boards");
}

/// The 1 ms tick on an idle bus and under a peer's traffic (a status frame every 100 µs),
/// each way of [`WAYS`], in turns so that both see the same host: each tick's
/// lateness (how long after its deadline `advance` came back) is printed as p50, p99 and
/// worst. The figures are the vcan tier's transport-level measurement of the two (README,
/// "SocketCAN: ppoll, not tokio"); the test itself asserts only that neither busy-loops.
#[test]
fn advance_keeps_1ms_ticks_without_busy_looping() {
    // Short turns, many of them: a stall of the emulated host lands on one way's turn, and
    // every way gets as many turns.
    const TICKS: u64 = 200;
    let mut late: Vec<Vec<u64>> = vec![Vec::new(); WAYS.len()];
    for traffic in [false, true] {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let peer = traffic.then(|| {
            let stop = std::sync::Arc::clone(&stop);
            std::thread::spawn(move || {
                let mut tx = CanBus::open(IFACE).expect("open peer");
                let status = frame(0x210, &[0; 8]);
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    let _ = tx.send(&status);
                    std::thread::sleep(Duration::from_micros(100));
                }
            })
        });
        for round in 0..5 {
            for (i, way) in WAYS.into_iter().enumerate() {
                let mut bus = open_way(way);
                let mut rx = Vec::new();
                let t0 = bus.now();
                let cpu0 = cpu_time();
                for k in 1..=TICKS {
                    let due = t0 + DurationNs::from_ms(k);
                    bus.advance(due, &mut rx).expect("advance");
                    late[i].push(bus.now().since(due).0 / 1_000);
                    rx.clear();
                }
                let wall = bus.now().since(t0).as_secs_f64();
                let cpu = cpu_time() - cpu0;
                assert!(wall >= 0.2, "ticks shorter than 1 ms ({way})");
                // Generous: the VM is emulated, but a busy loop would burn ~all of the wall
                // time (this thread's CPU only: the peer's is not counted; taking its
                // frames is, hence more room with traffic).
                let share = if traffic { 0.8 } else { 0.6 };
                assert!(
                    cpu < wall * share,
                    "advance seems to busy-loop ({way}, round {round}): {cpu} s CPU in {wall} s"
                );
            }
        }
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(p) = peer {
            p.join().expect("peer");
        }
    }
    for (way, late) in WAYS.iter().zip(&mut late) {
        late.sort_unstable();
        let q = |p: f64| late[((late.len() - 1) as f64 * p).round() as usize] as f64 / 1e3;
        eprintln!(
            "{} ticks [{way}]: late p50 {:.3} ms, p99 {:.3} ms, worst {:.3} ms",
            late.len(),
            q(0.5),
            q(0.99),
            q(1.0)
        );
    }
}

/// The calling thread's CPU time (user + system), s.
fn cpu_time() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks: f64 = fields.get(11..13).map_or(0.0, |f| {
        f.iter().filter_map(|x| x.parse::<f64>().ok()).sum()
    });
    ticks / 100.0
}

#[test]
fn filters_pass_only_matching_ids() {
    let mut tx = CanBus::open(IFACE).expect("open tx");
    let mut rx = CanBus::open(IFACE).expect("open rx");
    rx.set_filters(&[(0x200, 0x7F0)]).expect("filters");
    for id in [0x100u16, 0x200, 0x205, 0x210, 0x20F] {
        tx.send(&frame(id, &[1])).expect("send");
    }
    let got: Vec<u32> = data_frames(&recv_for(&mut rx, Duration::from_millis(100)))
        .iter()
        .map(CanFrame::raw_id)
        .collect();
    assert_eq!(got, vec![0x200, 0x205, 0x20F]);
}

#[test]
fn missing_interface_says_how_to_create_it() {
    match SocketCanBus::open("vcan7") {
        Err(e @ TransportError::Socket(can_socket::Error::NoInterface { .. })) => {
            let msg = e.to_string();
            assert!(msg.contains("ip link add dev vcan7 type vcan"), "{msg}");
        }
        other => panic!("expected NoInterface, got {other:?}"),
    }
}

#[test]
fn a_down_interface_is_reported_as_down_and_recovers() {
    ip(&["link", "add", "dev", "vcan5", "type", "vcan"]);
    let r = SocketCanBus::open("vcan5");
    assert!(
        matches!(r, Err(TransportError::Socket(can_socket::Error::InterfaceDown { ref iface })) if iface == "vcan5"),
        "{r:?}"
    );
    ip(&["link", "set", "up", "vcan5"]);
    let mut bus = SocketCanBus::open("vcan5").expect("open once up");
    bus.send(&frame(0x123, &[1])).expect("send while up");
    ip(&["link", "set", "down", "vcan5"]);
    let r = bus.send(&frame(0x123, &[2]));
    ip(&["link", "delete", "vcan5"]);
    assert!(
        matches!(
            r,
            Err(TransportError::Socket(
                can_socket::Error::InterfaceDown { .. }
            ))
        ),
        "{r:?}"
    );
}

#[test]
fn error_frames_are_received_counted_and_bus_off_ends_the_wait() {
    // vcan has no controller to raise error frames, but it carries them like any frame
    // (a raw socket may send the CAN_ERR_FLAG identifier), so the receive path is real.
    let mut rx = CanBus::open(IFACE).expect("open rx");
    let py = "import socket,struct\ns=socket.socket(socket.AF_CAN,socket.SOCK_RAW,socket.CAN_RAW)\ns.bind(('vcan0',))\n\
              s.send(struct.pack('=IB3x8s',0x20000004,8,bytes(8)))\ns.send(struct.pack('=IB3x8s',0x20000040,8,bytes(8)))\n";
    let st = Command::new(python())
        .args(["-c", py])
        .status()
        .expect("python3");
    assert!(st.success());
    let mut out = Vec::new();
    let r = rx.recv_until(Instant::now() + Duration::from_millis(500), &mut out);
    assert!(matches!(r, Err(can_socket::Error::BusOff { .. })), "{r:?}");
    assert_eq!(out.len(), 2, "{out:?}");
    assert_eq!(rx.counters().error_frames, 2);
    assert_eq!(rx.counters().bus_off, 1);
    let t = TransportError::from(r.unwrap_err());
    assert!(t.to_string().contains("bus-off"), "{t}");
}

/// On the tokio path a bus-off loses the link (the harness's watch then stops the run and
/// exits 3), but what is sent after it still goes out: the E-stop reaches the bus.
#[test]
fn a_bus_off_loses_the_tokio_link_and_the_estop_still_goes_out() {
    let mut peer = CanBus::open(IFACE).expect("open peer");
    peer.set_filters(&[(0x001, 0x7FF)]).expect("filters");
    let mut link = LinkBus::socketcan(IFACE).expect("open link");
    let py = "import socket,struct\ns=socket.socket(socket.AF_CAN,socket.SOCK_RAW,socket.CAN_RAW)\ns.bind(('vcan0',))\n\
              s.send(struct.pack('=IB3x8s',0x20000040,8,bytes(8)))\n";
    let st = Command::new(python())
        .args(["-c", py])
        .status()
        .expect("python3");
    assert!(st.success());
    let mut rx = Vec::new();
    let give_up = link.now() + DurationNs::from_ms(2000);
    let lost = loop {
        let until = link.now() + DurationNs::from_ms(10);
        match link.advance(until, &mut rx) {
            Err(e) => break e,
            Ok(()) => assert!(link.now() < give_up, "no loss reported within 2 s"),
        }
    };
    assert!(lost.is_link_lost(), "{lost:?}");
    assert!(lost.to_string().contains("bus-off"), "{lost}");
    assert_eq!(link.stats().error_frames, 1);
    let estop = frame(0x001, &[1, 0, 0, 0, 0, 0, 0, 0]);
    let sent = link.send(&estop);
    assert!(matches!(&sent, Err(e) if e.is_link_lost()), "{sent:?}");
    // The peer saw the bus-off too: its receive says so and is called again.
    let mut seen = Vec::new();
    let until = Instant::now() + Duration::from_millis(300);
    while Instant::now() < until {
        let _ = peer.recv_until(until, &mut seen);
    }
    assert_eq!(data_frames(&seen), vec![estop], "the E-stop after the loss");
}

fn python() -> String {
    // The real interpreter, not a pyenv shim (a shim run costs seconds under emulation).
    let out = Command::new("python3")
        .args(["-c", "import sys; print(sys.executable)"])
        .output()
        .expect("python3");
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
fn a_flooded_receiver_accounts_for_every_frame() {
    const N: u32 = 100_000;
    let mut tx = CanBus::open(IFACE).expect("open tx");
    let mut rx = CanBus::open(IFACE).expect("open rx");
    rx.set_filters(&[(0x321, 0x7FF), (0x322, 0x7FF)])
        .expect("filters");
    // Not read while flooding: its queue overflows and the kernel must say by how much.
    let t0 = Instant::now();
    for i in 0..N {
        tx.send(&frame(0x321, &i.to_le_bytes())).expect("send");
    }
    let send_s = t0.elapsed().as_secs_f64();
    let mut out = Vec::new();
    let mut seen = 0u64;
    let count = |out: &mut Vec<Received>, seen: &mut u64| {
        let mut sentinel = false;
        for f in data_frames(out) {
            if f.raw_id() == 0x322 {
                sentinel = true
            } else {
                *seen += 1
            }
        }
        let n = out.len();
        out.clear();
        (n, sentinel)
    };
    // Empty the queue first, then send a last frame: the kernel reports the drop counter
    // with each frame it delivers, so the count is complete once the last one is read.
    loop {
        rx.recv_until(Instant::now() + Duration::from_millis(20), &mut out)
            .expect("receive");
        if count(&mut out, &mut seen).0 == 0 {
            break;
        }
    }
    tx.send(&frame(0x322, &[0xFF])).expect("sentinel");
    let give_up = Instant::now() + Duration::from_secs(5);
    let mut sentinel = false;
    while !sentinel && Instant::now() < give_up {
        rx.recv_until(Instant::now() + Duration::from_millis(20), &mut out)
            .expect("receive");
        sentinel = count(&mut out, &mut seen).1;
    }
    assert!(sentinel, "sentinel frame never arrived");
    let dropped = rx.counters().dropped_rx;
    eprintln!(
        "flood: {N} frames sent in {send_s:.2} s; received {seen}, dropped (kernel) {dropped}"
    );
    assert_eq!(
        seen + dropped,
        u64::from(N),
        "silent loss: received {seen} + dropped {dropped} != sent {N}"
    );
    assert_eq!(tx.counters().tx_frames, u64::from(N) + 1);
}

fn twin_bin() -> PathBuf {
    // target/<profile>/deps/vcan-<hash> → target/<profile>/twin
    let exe = std::env::current_exe().expect("test exe");
    let dir = exe.parent().and_then(|d| d.parent()).expect("target dir");
    let twin = dir.join("twin");
    assert!(
        twin.is_file(),
        "build the twin binary first (cargo build -p twin): {} missing",
        twin.display()
    );
    twin
}

#[test]
fn twin_serve_answers_heartbeats_and_stops_on_sigterm() {
    let twin = twin_bin();
    let child = Command::new(&twin)
        .args(["serve", "--bus", IFACE, "--seed", "3"])
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn twin serve");
    let mut bus = SocketCanBus::open(IFACE).expect("open");
    let hb = catalog_message("MasterHeartbeat", &[("State", 2.0), ("Uptime_ms", 0.0)]);
    let mut rx = Vec::new();
    let t0 = bus.now();
    let mut counter = 0u8;
    while bus.now().since(t0) < DurationNs::from_ms(1500) {
        let f: CanFrame = can_protocol::encode(&hb, counter).expect("encode");
        counter = (counter + 1) % 16;
        bus.send(&f).expect("send heartbeat");
        let next = bus.now() + DurationNs::from_ms(20);
        bus.advance(next, &mut rx).expect("advance");
    }
    let ids: std::collections::BTreeSet<u32> = rx.iter().map(|t| t.frame.raw_id()).collect();
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let out = child.wait_with_output().expect("twin exits");
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert!(out.status.success(), "twin serve exit {:?}", out.status);
    assert!(
        text.contains("twin serve: on vcan0") && text.contains("stopped after"),
        "{text}"
    );
    assert!(rx.len() > 50, "only {} frames from the twin", rx.len());
    assert!(
        ids.len() >= 3,
        "status frames of several boards expected, got IDs {ids:x?}"
    );
    assert!(rx.windows(2).all(|w| w[0].at <= w[1].at));
    let _: TimeNs = bus.now();
}

fn catalog_message(name: &str, values: &[(&str, f64)]) -> can_protocol::messages::Messages {
    let spec = can_protocol::catalog::message_by_name(name).expect("message in the DBC");
    can_protocol::codec::build(spec, |s| {
        values.iter().find(|(k, _)| *k == s.name).map(|(_, v)| *v)
    })
    .expect("build")
}
