//! The fuzz targets: what each one feeds arbitrary bytes to, and what must hold for every
//! input (no panic, no hang; where the input round-trips, the round trip agrees). The
//! AFL++ binaries in `src/bin/` call these; `tests/replay.rs` runs every file of
//! `corpus/<target>/` through them in CI, so an input that once broke something stays a
//! regression test. How to fuzz: `fuzz/README.md`.

use std::path::PathBuf;
use std::sync::OnceLock;

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame, Id, StandardId};
use harness::offline::{CheckOptions, check_log};
use harness::scenario::Scenario;

/// A scenario file: loaded and validated, an error rendered as the CLI renders it.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = harness::scenario::load_str("fuzz.yaml", text) {
        let _ = format!("{:?}", miette::Report::new(e));
    }
}

/// A CAN frame: the first 4 bytes its ID (bit 31 extended, bit 30 remote), then up to 8
/// data bytes. Decoding never panics; a frame that decodes re-encodes to the same bytes.
pub fn codec(data: &[u8]) {
    let Some((head, payload)) = data.split_first_chunk::<4>() else {
        return;
    };
    let raw = u32::from_le_bytes(*head);
    let id: Id = if raw & (1 << 31) != 0 {
        match ExtendedId::new(raw & 0x1FFF_FFFF) {
            Some(id) => id.into(),
            None => return,
        }
    } else {
        match StandardId::new((raw & 0x7FF) as u16) {
            Some(id) => id.into(),
            None => return,
        }
    };
    let payload = &payload[..payload.len().min(8)];
    let frame = if raw & (1 << 30) != 0 {
        CanFrame::new_remote(id, payload.len())
    } else {
        CanFrame::new(id, payload)
    };
    let Some(frame) = frame else { return };
    if let Ok(d) = can_protocol::decode(&frame) {
        let again: CanFrame = can_protocol::encode(&d.message, d.counter).expect("re-encodes");
        assert_eq!(
            again.data(),
            frame.data(),
            "decode → encode changed the payload"
        );
        let _ = d.message.signals().count();
    }
}

/// A socketcand byte stream, as a peer sends it: cut into messages (split at every
/// 7th byte too, as TCP may deliver it), each parsed; a message that parses is written
/// back and parses to the same. Never a panic; the framer never holds more than one
/// message's worth.
pub fn socketcand(data: &[u8]) {
    use can_bridge::socketcand::{Framer, MAX_MESSAGE_LEN, parse};
    let mut whole = Vec::new();
    for chunk in [data.len().max(1), 7] {
        let mut framer = Framer::new();
        let mut got = Vec::new();
        for part in data.chunks(chunk) {
            framer.push(part);
            while let Some(m) = framer.next_message() {
                let Ok(text) = m else {
                    got.push(None);
                    continue;
                };
                assert!(text.len() <= MAX_MESSAGE_LEN, "a message past the cap");
                if let Ok(msg) = parse(text) {
                    let mut out = Vec::new();
                    msg.write(&mut out);
                    let again = std::str::from_utf8(&out).expect("ASCII");
                    assert_eq!(parse(again), Ok(msg), "write → parse changed {text:?}");
                }
                got.push(Some(text.to_string()));
            }
        }
        let _ = framer.finish();
        let oks: Vec<_> = got.into_iter().flatten().collect();
        if whole.is_empty() {
            whole = oks;
        } else {
            assert_eq!(oks, whole, "the messages depend on how the stream was cut");
        }
    }
}

/// A cannelloni UDP packet: decoded; a packet that decodes to classic frames only
/// re-encodes to the same bytes. Never a panic.
pub fn cannelloni(data: &[u8]) {
    use can_bridge::cannelloni::{Entry, decode, encode};
    let mut entries = Vec::new();
    let Ok(header) = decode(data, &mut entries) else {
        assert!(entries.is_empty(), "a bad packet left frames");
        return;
    };
    assert_eq!(entries.len(), usize::from(header.count));
    let frames: Vec<CanFrame> = entries
        .iter()
        .filter_map(|e| match e {
            Entry::Data(f) => Some(*f),
            _ => None,
        })
        .collect();
    if frames.len() == entries.len() && frames.len() <= 100 {
        let mut out = Vec::new();
        encode(header.seq, &frames, &mut out);
        assert_eq!(out, data, "decode → encode changed the packet");
    }
}

/// A candump log, checked offline against `scenarios/release.yaml` as `harness check` does
/// (strict grammar, error and FD frames, several runs, incomplete logs): never a panic.
pub fn candump(data: &[u8]) {
    offline_check(data, "fuzz.candump.log");
}

/// An MCAP file, checked offline against `scenarios/release.yaml` as `harness check` does
/// (CRCs, record framing, the end-of-run record): never a panic.
pub fn mcap(data: &[u8]) {
    offline_check(data, "fuzz.mcap");
}

/// The readers take files: `data` is written to a file of this process (in a RAM-backed
/// folder where there is one) and checked twice, as a whole and as incomplete.
fn offline_check(data: &[u8], name: &str) {
    let path = scratch().join(name);
    if std::fs::write(&path, data).is_err() {
        return;
    }
    for allow_incomplete in [false, true] {
        let options = CheckOptions {
            allow_incomplete,
            run: None,
        };
        if let Ok(report) = check_log(&path, release(), &options) {
            let _ = report.outcome(release());
        }
    }
}

fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = ["/dev/shm", "/tmp"]
            .into_iter()
            .map(PathBuf::from)
            .find(|d| d.is_dir())
            .unwrap_or_else(std::env::temp_dir);
        let dir = base.join(format!("effector-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        dir
    })
}

fn release() -> &'static Scenario {
    static SCENARIO: OnceLock<Scenario> = OnceLock::new();
    SCENARIO.get_or_init(|| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/release.yaml");
        harness::scenario::load(&path).expect("the shipped release scenario loads")
    })
}
