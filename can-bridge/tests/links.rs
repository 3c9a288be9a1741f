//! The links on loopback: a socketcand client against the server, two cannelloni
//! endpoints, and what each does with a peer that misbehaves or goes away. Nothing here is
//! timed: each wait is a bound (seconds) on something that takes milliseconds.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, UdpSocket};
use std::time::{Duration, Instant};

use can_bridge::{Link, LinkError};
use can_protocol::CanFrame;
use can_socket::{Payload, Received};

fn loopback() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

fn frame(id: u16, data: &[u8]) -> CanFrame {
    CanFrame::standard(id, data).unwrap()
}

/// Receives until `n` data frames came, or 5 s passed.
fn frames(link: &mut Link, n: usize) -> Vec<CanFrame> {
    let give_up = Instant::now() + Duration::from_secs(5);
    let mut got: Vec<Received> = Vec::new();
    let mut out = Vec::new();
    while out.len() < n && Instant::now() < give_up {
        let _ = link.recv_until(Instant::now() + Duration::from_millis(20), &mut got);
        out.extend(got.drain(..).filter_map(|r| match r.payload {
            Payload::Data(f) => Some(f),
            Payload::Error { .. } => None,
        }));
    }
    out
}

#[test]
fn a_client_and_the_server_exchange_frames_both_ways() {
    let (mut server, addr) = Link::socketcand_server(loopback(), "can0").unwrap();
    let mut client = Link::socketcand_client(addr, "can0", Duration::from_secs(5)).unwrap();
    // The server holds frames back for a moment after raw mode: send until one arrives.
    let status = frame(0x210, &[1, 2, 3, 4, 5, 6, 7, 8]);
    let give_up = Instant::now() + Duration::from_secs(5);
    let mut got = Vec::new();
    while got.is_empty() && Instant::now() < give_up {
        server.send(&status).unwrap();
        let mut rx = Vec::new();
        client
            .recv_until(Instant::now() + Duration::from_millis(10), &mut rx)
            .unwrap();
        got.extend(rx.into_iter().map(|r| r.payload));
    }
    assert_eq!(got.first(), Some(&Payload::Data(status)));
    let command = frame(0x110, &[0xAA, 0, 0x0A]);
    client.send(&command).unwrap();
    client.send(&frame(0x001, &[])).unwrap();
    assert_eq!(frames(&mut server, 2), vec![command, frame(0x001, &[])]);
    assert_eq!(server.stats().connections, 1);
    assert_eq!(server.problems(), None);
    assert_eq!(client.problems(), None);
}

#[test]
fn the_server_refuses_another_bus_and_the_client_says_so() {
    let (_server, addr) = Link::socketcand_server(loopback(), "can0").unwrap();
    match Link::socketcand_client(addr, "can1", Duration::from_secs(5)) {
        Err(e @ LinkError::Refused { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("refused to open can1"), "{msg}");
            assert!(msg.contains("could not open bus"), "{msg}");
        }
        other => panic!("expected Refused, got {other:?}"),
    }
}

#[test]
fn nobody_listening_is_a_connect_error_after_the_patience() {
    let port = TcpListener::bind(loopback()).unwrap().local_addr().unwrap();
    match Link::socketcand_client(port, "can0", Duration::from_millis(100)) {
        Err(e @ LinkError::Connect { .. }) => {
            assert!(e.to_string().contains("is socketcand"), "{e}");
        }
        other => panic!("expected Connect, got {other:?}"),
    }
}

/// A server by hand: the handshake, then garbage, a bad frame, an over-long message, and
/// the connection closed in the middle of a message.
#[test]
fn a_misbehaving_server_is_counted_and_its_going_is_a_lost_link() {
    let listener = TcpListener::bind(loopback()).unwrap();
    let addr = listener.local_addr().unwrap();
    let peer = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut buf = [0u8; 256];
        s.write_all(b"< hi >").unwrap();
        let _ = s.read(&mut buf).unwrap(); // < open can0 >
        s.write_all(b"< ok >").unwrap();
        let _ = s.read(&mut buf).unwrap(); // < rawmode >
        s.write_all(b"< ok >").unwrap();
        std::thread::sleep(Duration::from_millis(50));
        let long = format!("< frame {} >", "A".repeat(300));
        s.write_all(b"garbage< frame 123 1.000000 ZZ >< frame 210 1.000000 0102 >")
            .unwrap();
        s.write_all(long.as_bytes()).unwrap();
        s.write_all(b"< frame 211 1.0").unwrap();
    });
    let mut client = Link::socketcand_client(addr, "can0", Duration::from_secs(5)).unwrap();
    assert_eq!(frames(&mut client, 1), vec![frame(0x210, &[1, 2])]);
    peer.join().unwrap();
    let give_up = Instant::now() + Duration::from_secs(5);
    let lost = loop {
        let mut rx = Vec::new();
        match client.recv_until(Instant::now() + Duration::from_millis(10), &mut rx) {
            Err(e) => break e,
            Ok(()) if Instant::now() > give_up => panic!("the link never noticed"),
            Ok(()) => {}
        }
    };
    assert!(matches!(lost, LinkError::Lost { .. }), "{lost}");
    assert!(lost.to_string().contains("closed the connection"), "{lost}");
    assert!(matches!(
        client.send(&frame(1, &[])),
        Err(LinkError::Lost { .. })
    ));
    let stats = client.stats();
    assert_eq!(stats.bad_input, 4, "{stats:?}");
    let first = stats.first_bad.unwrap();
    assert!(first.contains("outside `< … >`"), "{first}");
    let problems = client.problems().unwrap();
    assert!(problems.contains("4 bad message(s)"), "{problems}");
}

#[test]
fn two_cannelloni_endpoints_tunnel_frames_and_count_bad_packets() {
    let a_sock = UdpSocket::bind(loopback()).unwrap();
    let b_sock = UdpSocket::bind(loopback()).unwrap();
    let (a_addr, b_addr) = (a_sock.local_addr().unwrap(), b_sock.local_addr().unwrap());
    drop((a_sock, b_sock));
    let mut a = Link::cannelloni(a_addr, b_addr).unwrap();
    let mut b = Link::cannelloni(b_addr, a_addr).unwrap();
    let sent: Vec<CanFrame> = (0..10u8)
        .map(|i| frame(0x300 + u16::from(i), &[i; 6]))
        .collect();
    for f in &sent {
        a.send(f).unwrap();
    }
    assert_eq!(frames(&mut b, 10), sent);
    b.send(&sent[0]).unwrap();
    assert_eq!(frames(&mut a, 1), vec![sent[0]]);

    // A stranger, a wrong version and a short packet: counted at b, nothing delivered.
    let stranger = UdpSocket::bind(loopback()).unwrap();
    stranger.send_to(&[2, 0, 0, 0, 0], b_addr).unwrap();
    let give_up = Instant::now() + Duration::from_secs(5);
    while b.stats().bad_input < 1 && Instant::now() < give_up {
        let _ = b.recv_until(Instant::now() + Duration::from_millis(10), &mut Vec::new());
    }
    let stats = b.stats();
    assert_eq!(stats.bad_input, 1, "{stats:?}");
    assert!(stats.first_bad.unwrap().contains("not the peer"));
    assert_eq!(stats.rx_frames, 10);
}

/// A client by hand against the server: the replies socketcand gives (`state_nobus.c`,
/// `state_raw.c`), and its bad input counted.
#[test]
fn the_server_answers_as_socketcand_and_counts_a_clients_bad_input() {
    let (mut server, addr) = Link::socketcand_server(loopback(), "can0").unwrap();
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let reply = |s: &mut std::net::TcpStream, send: &[u8]| {
        s.write_all(send).unwrap();
        let mut buf = [0u8; 256];
        let n = s.read(&mut buf).unwrap();
        String::from_utf8_lossy(&buf[..n]).into_owned()
    };
    assert_eq!(reply(&mut s, b""), "< hi >");
    assert_eq!(reply(&mut s, b"< rawmode >"), "< error unknown command >");
    assert_eq!(reply(&mut s, b"< open can0 >"), "< ok >");
    assert_eq!(reply(&mut s, b"< echo >"), "< echo >");
    assert_eq!(
        reply(&mut s, b"< subscribe 0 0 123 >"),
        "< error unknown command >"
    );
    assert_eq!(
        reply(&mut s, b"< send 123 9 >< send 110 2 1 a >< echo >"),
        "< echo >"
    );
    assert_eq!(frames(&mut server, 1), vec![frame(0x110, &[1, 0x0A])]);
    let stats = server.stats();
    assert_eq!(stats.bad_input, 3, "{stats:?}");
    assert!(stats.first_bad.unwrap().contains("RawMode"));
}
