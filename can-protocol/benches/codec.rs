//! Encode and decode cost per frame. Run: `cargo bench -p can-protocol --bench codec`.

use std::hint::black_box;
use std::time::Instant;

use can_protocol::catalog::MESSAGES;
use can_protocol::messages::{Messages, ServoStatus, ServoStatusState};
use can_protocol::{CanFrame, codec, decode, encode};

fn per_op_ns(n: u32, mut f: impl FnMut(u32)) -> f64 {
    for i in 0..n / 10 {
        f(i);
    }
    let start = Instant::now();
    for i in 0..n {
        f(i);
    }
    start.elapsed().as_nanos() as f64 / f64::from(n)
}

fn main() {
    const N: u32 = 2_000_000;
    let status = ServoStatus::new(
        4.2,
        -1.5,
        0.8,
        false,
        false,
        false,
        false,
        false,
        false,
        0,
        ServoStatusState::Enabled,
        0,
    )
    .unwrap();
    let message = Messages::ServoStatus(status);
    let frame: CanFrame = encode(&message, 0).unwrap();

    let enc = per_op_ns(N, |i| {
        let f: CanFrame = encode(black_box(&message), (i & 15) as u8).unwrap();
        black_box(f);
    });
    let dec = per_op_ns(N, |_| {
        black_box(decode(black_box(&frame)).unwrap());
    });
    let all: Vec<CanFrame> = MESSAGES
        .iter()
        .map(|m| encode(&codec::build(m, |_| None).unwrap(), 0).unwrap())
        .collect();
    let mixed = per_op_ns(N, |i| {
        let f = &all[i as usize % all.len()];
        let d = decode(black_box(f)).unwrap();
        black_box(d.message.signals().map(|(_, v)| v).sum::<f64>());
    });
    println!("encode ServoStatus (typed -> sealed frame):         {enc:8.1} ns/frame");
    println!(
        "decode ServoStatus (frame -> checked typed message): {dec:8.1} ns/frame  ({:.1} M frames/s)",
        1e3 / dec
    );
    println!(
        "decode + all physical signals, all {} messages:      {mixed:8.1} ns/frame  ({:.1} M frames/s)",
        all.len(),
        1e3 / mixed
    );
}
