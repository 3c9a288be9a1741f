//! Garbage in, never a panic (the fuzz targets' properties, run by proptest on every
//! `cargo test`): arbitrary bytes through the socketcand framer and parser, arbitrary
//! packets through the cannelloni decoder, and what each writes reads back the same.

use can_bridge::cannelloni;
use can_bridge::socketcand::{self, Framer, MAX_MESSAGE_LEN, Message, Stamp};
use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame, StandardId};
use proptest::prelude::*;

fn any_frame() -> impl Strategy<Value = CanFrame> {
    (
        any::<bool>(),
        any::<u32>(),
        any::<bool>(),
        proptest::collection::vec(any::<u8>(), 0..=8),
    )
        .prop_map(|(ext, id, remote, data)| {
            let id: embedded_can::Id = if ext {
                ExtendedId::new(id & 0x1FFF_FFFF).unwrap().into()
            } else {
                StandardId::new((id & 0x7FF) as u16).unwrap().into()
            };
            if remote {
                CanFrame::new_remote(id, data.len()).unwrap()
            } else {
                CanFrame::new(id, &data).unwrap()
            }
        })
}

proptest! {
    #[test]
    fn socketcand_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600), cut in 1usize..64) {
        let mut framer = Framer::new();
        for part in bytes.chunks(cut) {
            framer.push(part);
            while let Some(m) = framer.next_message() {
                if let Ok(text) = m {
                    prop_assert!(text.len() <= MAX_MESSAGE_LEN);
                    let _ = socketcand::parse(text);
                }
            }
        }
        let _ = framer.finish();
    }

    #[test]
    fn socketcand_like_text_never_panics(
        text in "(< ?(frame|send|sendrtr|rtr|open|error|hi|ok|echo|rawmode)( {1,2}[0-9A-Fa-f.]{0,10}){0,10} ?>|[ <>a-z0-9.\r\n]){0,12}",
        cut in 1usize..16,
    ) {
        let mut framer = Framer::new();
        for part in text.as_bytes().chunks(cut) {
            framer.push(part);
            while let Some(m) = framer.next_message() {
                if let Ok(msg) = m.and_then(socketcand::parse) {
                    let mut out = Vec::new();
                    msg.write(&mut out);
                    let again = String::from_utf8(out).unwrap();
                    prop_assert_eq!(socketcand::parse(&again), Ok(msg), "{}", again);
                }
            }
        }
        let _ = framer.finish();
    }

    #[test]
    fn socketcand_messages_read_back(frame in any_frame(), secs in 0u64..10_000_000_000, usecs in 0u32..1_000_000) {
        let at = Stamp { secs, usecs };
        for m in [Message::Send(frame), Message::Frame { frame, at }] {
            let mut out = Vec::new();
            m.write(&mut out);
            prop_assert_eq!(socketcand::parse(std::str::from_utf8(&out).unwrap()), Ok(m));
        }
    }

    #[test]
    fn cannelloni_packets_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let mut out = Vec::new();
        if cannelloni::decode(&bytes, &mut out).is_err() {
            prop_assert!(out.is_empty());
        }
    }

    #[test]
    fn cannelloni_frames_read_back(seq in any::<u8>(), frames in proptest::collection::vec(any_frame(), 0..120)) {
        let mut packet = Vec::new();
        let n = cannelloni::encode(seq, &frames, &mut packet);
        prop_assert_eq!(n, frames.len().min(cannelloni::MAX_FRAMES_PER_PACKET));
        let mut out = Vec::new();
        let header = cannelloni::decode(&packet, &mut out).unwrap();
        prop_assert_eq!(header.seq, seq);
        let back: Vec<CanFrame> = out.into_iter().map(|e| match e {
            cannelloni::Entry::Data(f) => f,
            other => panic!("{other:?}"),
        }).collect();
        prop_assert_eq!(&back[..], &frames[..n]);
    }
}
