//! The network links' speed. Run: `cargo bench -p transport --bench network`.
//!
//! Prints, over loopback (127.0.0.1):
//! - frames per second through socketcand both ways (server → client in bursts the
//!   server's queue holds, client → server as fast as the client's queue takes them) and
//!   through a cannelloni tunnel;
//! - the round trip harness → twin → harness at p50 and p99: the harness's side is the
//!   [`LinkBus`] transport, the twin's a server loop that answers each frame with one of
//!   its own, (a) at once, the links alone, and (b) at the end of the 1 ms tick the frame
//!   arrived in, as `twin serve` does — what a command's effect waits for on the bus.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use can_bridge::Link;
use can_protocol::CanFrame;
use can_socket::Payload;
use hil_time::DurationNs;
use transport::Transport;
use transport::link::LinkBus;

fn loopback() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

fn frame(i: u32) -> CanFrame {
    CanFrame::standard(0x210, &i.to_le_bytes()).unwrap()
}

/// Receives `n` data frames on `link` (or gives up after 10 s); how many came.
fn take(link: &mut Link, n: usize) -> usize {
    let give_up = Instant::now() + Duration::from_secs(10);
    let mut got = 0;
    let mut rx = Vec::with_capacity(4096);
    while got < n && Instant::now() < give_up {
        let _ = link.recv_until(Instant::now() + Duration::from_micros(100), &mut rx);
        got += rx
            .drain(..)
            .filter(|r| matches!(r.payload, Payload::Data(_)))
            .count();
    }
    got
}

/// Sends `n` frames from `from` to `to` in bursts of `burst`, each received whole before
/// the next: frames per second.
fn throughput(from: &mut Link, to: &mut Link, n: usize, burst: usize) -> f64 {
    let start = Instant::now();
    let mut got = 0;
    for b in 0..n / burst {
        for i in 0..burst {
            while from.send(&frame((b * burst + i) as u32)).is_err() {
                std::thread::yield_now();
            }
        }
        got += take(to, burst);
    }
    assert_eq!(got, n / burst * burst, "frames lost on loopback");
    got as f64 / start.elapsed().as_secs_f64()
}

/// The twin's side: answers each frame with itself, at once or at the end of its tick.
fn peer(mut link: Link, tick: Option<Duration>, stop: Arc<AtomicBool>) {
    let start = Instant::now();
    let mut rx = Vec::new();
    let mut ticks = 0u32;
    while !stop.load(Ordering::Relaxed) {
        let deadline = match tick {
            Some(t) => {
                ticks += 1;
                start + t * ticks
            }
            None => Instant::now() + Duration::from_micros(20),
        };
        let _ = link.recv_until(deadline, &mut rx);
        for r in rx.drain(..) {
            if let Payload::Data(f) = r.payload {
                let _ = link.send(&f);
            }
        }
    }
}

/// `n` round trips from `bus` through `peer`: (p50, p99) in µs, from the send to the
/// answer's arrival stamp.
fn round_trips(bus: &mut LinkBus, n: usize) -> (f64, f64) {
    let mut rtt_us = Vec::with_capacity(n);
    let mut rx = Vec::new();
    for i in 0..n as u32 {
        let sent = bus.now();
        bus.send(&frame(i)).expect("send");
        let give_up = sent + DurationNs::from_ms(1000);
        let at = loop {
            rx.clear();
            let until = bus.now() + DurationNs(50_000);
            bus.advance(until, &mut rx).expect("advance");
            if let Some(f) = rx.iter().find(|f| f.frame == frame(i)) {
                break f.at;
            }
            assert!(bus.now() < give_up, "no answer to frame {i}");
        };
        rtt_us.push(at.since(sent).0 as f64 / 1e3);
    }
    rtt_us.sort_by(f64::total_cmp);
    (rtt_us[n / 2], rtt_us[n * 99 / 100])
}

fn latency(tick: Option<Duration>, label: &str) {
    const N: usize = 2000;
    let (server, addr) = Link::socketcand_server(loopback(), "can0").unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let twin = std::thread::spawn(move || peer(server, tick, flag));
    let mut bus = LinkBus::socketcand(addr, "can0", Duration::from_secs(5)).unwrap();
    std::thread::sleep(Duration::from_millis(50)); // past the raw-mode grace
    let (p50, p99) = round_trips(&mut bus, N);
    println!(
        "socketcand round trip harness → twin → harness, {label}: p50 {p50:.0} µs, p99 {p99:.0} µs ({N} frames)"
    );
    stop.store(true, Ordering::Relaxed);
    twin.join().unwrap();
}

fn main() {
    const N: usize = 200_000;
    let (mut server, addr) = Link::socketcand_server(loopback(), "can0").unwrap();
    let mut client = Link::socketcand_client(addr, "can0", Duration::from_secs(5)).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    let down = throughput(&mut server, &mut client, N, 2000);
    let up = throughput(&mut client, &mut server, N, 2000);
    println!(
        "socketcand on loopback: server → client {:.0} k frames/s, client → server {:.0} k frames/s ({N} frames each)",
        down / 1e3,
        up / 1e3
    );
    drop((server, client));

    let a = std::net::UdpSocket::bind(loopback()).unwrap();
    let b = std::net::UdpSocket::bind(loopback()).unwrap();
    let (a_addr, b_addr) = (a.local_addr().unwrap(), b.local_addr().unwrap());
    drop((a, b));
    let mut a = Link::cannelloni(a_addr, b_addr).unwrap();
    let mut b = Link::cannelloni(b_addr, a_addr).unwrap();
    let udp = throughput(&mut a, &mut b, N, 1000);
    println!(
        "cannelloni on loopback: {:.0} k frames/s ({N} frames, bursts of 1000)",
        udp / 1e3
    );

    latency(None, "answered at once (the links alone)");
    latency(
        Some(Duration::from_millis(1)),
        "answered at the end of a 1 ms tick (as twin serve)",
    );
}
