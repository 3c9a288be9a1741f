//! cannelloni's UDP packets, format version 2 (`mguentner/cannelloni`, `doc/udp_format.md`,
//! `parser.cpp`). Everything is big-endian.
//!
//! ```text
//! header  version u8 (2) · op code u8 (0 DATA, 1 ACK, 2 NACK) · seq no u8 · count u16
//! frame   can_id u32 (bit 31 EFF, 30 RTR, 29 ERR) · len u8 (bit 7: CAN FD, then a flags
//!         byte) · data: len bytes (len & 0x7F for FD), none for a remote frame
//! ```
//!
//! [`decode`] takes one packet whole or not at all: a packet of the wrong version or op
//! code, one that ends inside a frame, a length past 8 (64 for CAN FD), an identifier with
//! bits set past 11 (29) bits, or bytes after the last frame, is a [`CannelloniError`]
//! and gives no frames. [`encode`] writes what cannelloni's `buildPacket` writes.

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// The format version this reads and writes.
pub const VERSION: u8 = 2;
/// Op code of a data packet (the only one cannelloni sends over UDP).
pub const OP_DATA: u8 = 0;
/// Header bytes: version, op code, sequence number, count.
pub const HEADER_LEN: usize = 5;
/// Frames [`encode`] puts in one packet at most: 100 × 13 bytes + the header fits a
/// 1500-byte Ethernet MTU (cannelloni's default buffer is 1472 bytes).
pub const MAX_FRAMES_PER_PACKET: usize = 100;

const EFF: u32 = 0x8000_0000;
const RTR: u32 = 0x4000_0000;
const ERR: u32 = 0x2000_0000;
const EFF_MASK: u32 = 0x1FFF_FFFF;
const SFF_MASK: u32 = 0x7FF;
const FD_FLAG: u8 = 0x80;

/// A packet's header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Sequence number (wraps at 256).
    pub seq: u8,
    /// Frames the packet says it holds.
    pub count: u16,
}

/// One frame of a packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// A classic data or remote frame.
    Data(CanFrame),
    /// An error frame: its class bits (`can_id` without the flags).
    Error {
        /// `CAN_ERR_*` class bits.
        class: u32,
    },
    /// A CAN FD frame: foreign to this classic-CAN protocol, kept only to be counted.
    Fd {
        /// Its identifier (without flags).
        id: u32,
        /// Its payload length.
        len: u8,
    },
}

/// Why a packet was not taken.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CannelloniError {
    /// Shorter than the header.
    #[error("a {len}-byte packet, shorter than the 5-byte header")]
    Short {
        /// Its length.
        len: usize,
    },
    /// Another format version.
    #[error(
        "format version {got}, this side speaks version {VERSION}: run a cannelloni of the same version on both ends"
    )]
    Version {
        /// The version it says.
        got: u8,
    },
    /// Not a data packet.
    #[error("op code {got}, not DATA ({OP_DATA})")]
    OpCode {
        /// The op code it says.
        got: u8,
    },
    /// It ends inside frame `index`.
    #[error("the packet ends inside frame {index} of {count} ({len} bytes)")]
    Truncated {
        /// Which frame (from 0).
        index: u16,
        /// How many the header says.
        count: u16,
        /// The packet's length.
        len: usize,
    },
    /// A frame's length is impossible (past 8, or past 64 or not an FD length).
    #[error("frame {index}: length {len} is not a CAN{} length", if *fd { " FD" } else { "" })]
    BadLength {
        /// Which frame.
        index: u16,
        /// The length (without the FD bit).
        len: u8,
        /// Whether it is marked CAN FD.
        fd: bool,
    },
    /// An identifier with bits past its format's width.
    #[error("frame {index}: identifier {id:#010x} has bits outside its 11- or 29-bit ID")]
    BadId {
        /// Which frame.
        index: u16,
        /// The raw `can_id`.
        id: u32,
    },
    /// Bytes after the last frame the header counts.
    #[error("{extra} byte(s) after the {count} frame(s) the header counts")]
    Trailing {
        /// How many.
        extra: usize,
        /// Frames counted.
        count: u16,
    },
}

fn fd_len_ok(len: u8) -> bool {
    matches!(len, 0..=8 | 12 | 16 | 20 | 24 | 32 | 48 | 64)
}

/// Reads one packet, appending its frames to `out`; on an error nothing is appended.
pub fn decode(packet: &[u8], out: &mut Vec<Entry>) -> Result<Header, CannelloniError> {
    let Some((head, mut rest)) = packet.split_first_chunk::<HEADER_LEN>() else {
        return Err(CannelloniError::Short { len: packet.len() });
    };
    if head[0] != VERSION {
        return Err(CannelloniError::Version { got: head[0] });
    }
    if head[1] != OP_DATA {
        return Err(CannelloniError::OpCode { got: head[1] });
    }
    let header = Header {
        seq: head[2],
        count: u16::from_be_bytes([head[3], head[4]]),
    };
    let start = out.len();
    for index in 0..header.count {
        match frame(rest, index) {
            Ok((entry, tail)) => {
                out.push(entry);
                rest = tail;
            }
            Err(e) => {
                out.truncate(start);
                return Err(match e {
                    FrameError::Short => CannelloniError::Truncated {
                        index,
                        count: header.count,
                        len: packet.len(),
                    },
                    FrameError::Bad(e) => e,
                });
            }
        }
    }
    if !rest.is_empty() {
        out.truncate(start);
        return Err(CannelloniError::Trailing {
            extra: rest.len(),
            count: header.count,
        });
    }
    Ok(header)
}

enum FrameError {
    Short,
    Bad(CannelloniError),
}

/// One frame from the front of `bytes`, and what follows it.
fn frame(bytes: &[u8], index: u16) -> Result<(Entry, &[u8]), FrameError> {
    let (head, rest) = bytes.split_first_chunk::<5>().ok_or(FrameError::Short)?;
    let can_id = u32::from_be_bytes([head[0], head[1], head[2], head[3]]);
    let fd = head[4] & FD_FLAG != 0;
    let len = head[4] & !FD_FLAG;
    let rest = if fd {
        rest.split_first().ok_or(FrameError::Short)?.1
    } else {
        rest
    };
    let bad_len = || FrameError::Bad(CannelloniError::BadLength { index, len, fd });
    if (fd && !fd_len_ok(len)) || (!fd && len > 8) {
        return Err(bad_len());
    }
    let remote = can_id & RTR != 0;
    let data_len = if remote { 0 } else { usize::from(len) };
    if rest.len() < data_len {
        return Err(FrameError::Short);
    }
    let (data, rest) = rest.split_at(data_len);
    let raw = can_id & EFF_MASK;
    let bad_id = FrameError::Bad(CannelloniError::BadId { index, id: can_id });
    let entry = if can_id & ERR != 0 {
        Entry::Error { class: raw }
    } else if fd {
        Entry::Fd { id: raw, len }
    } else {
        let id: Id = if can_id & EFF != 0 {
            ExtendedId::new(raw).ok_or(bad_id)?.into()
        } else if raw & !SFF_MASK == 0 {
            StandardId::new(raw as u16).ok_or(bad_id)?.into()
        } else {
            return Err(bad_id);
        };
        let frame = if remote {
            CanFrame::new_remote(id, usize::from(len))
        } else {
            CanFrame::new(id, data)
        };
        Entry::Data(frame.ok_or_else(bad_len)?)
    };
    Ok((entry, rest))
}

/// Appends one data packet with sequence number `seq` holding the first
/// [`MAX_FRAMES_PER_PACKET`] of `frames`; returns how many it took.
pub fn encode(seq: u8, frames: &[CanFrame], out: &mut Vec<u8>) -> usize {
    let frames = &frames[..frames.len().min(MAX_FRAMES_PER_PACKET)];
    out.extend_from_slice(&[VERSION, OP_DATA, seq]);
    out.extend_from_slice(&(frames.len() as u16).to_be_bytes());
    for f in frames {
        let mut id = f.raw_id();
        if f.is_extended() {
            id |= EFF;
        }
        if f.is_remote_frame() {
            id |= RTR;
        }
        out.extend_from_slice(&id.to_be_bytes());
        out.push(f.dlc() as u8);
        out.extend_from_slice(f.data());
    }
    frames.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn std_frame(id: u16, data: &[u8]) -> CanFrame {
        CanFrame::standard(id, data).unwrap()
    }

    fn decoded(packet: &[u8]) -> Result<(Header, Vec<Entry>), CannelloniError> {
        let mut out = vec![];
        decode(packet, &mut out).map(|h| (h, out))
    }

    /// Laid out by hand from `doc/udp_format.md`: version 2, DATA, seq 7, count 2;
    /// 0x123 with 2 bytes; extended 0x1AAAAAAA (EFF = bit 31) with none.
    const TWO_FRAMES: [u8; 21] = [
        0x02, 0x00, 0x07, 0x00, 0x02, // header
        0x00, 0x00, 0x01, 0x23, 0x02, 0xDE, 0xAD, // 0x123 #DEAD
        0x9A, 0xAA, 0xAA, 0xAA, 0x00, // 0x1AAAAAAA | EFF, len 0
        // (padding that the test cuts off)
        0, 0, 0, 0,
    ];

    #[test]
    fn a_packet_laid_out_by_the_format_document_decodes() {
        let (h, frames) = decoded(&TWO_FRAMES[..17]).unwrap();
        assert_eq!(h, Header { seq: 7, count: 2 });
        let ext = CanFrame::new(ExtendedId::new(0x1AAA_AAAA).unwrap(), &[]).unwrap();
        assert_eq!(
            frames,
            vec![
                Entry::Data(std_frame(0x123, &[0xDE, 0xAD])),
                Entry::Data(ext)
            ]
        );
        let mut out = Vec::new();
        assert_eq!(
            encode(7, &[std_frame(0x123, &[0xDE, 0xAD]), ext], &mut out),
            2
        );
        assert_eq!(out, TWO_FRAMES[..17]);
    }

    /// `parser.cpp`: a remote frame has a DLC and no data section; an FD frame (`len |
    /// 0x80`) a flags byte before its data; an error frame (bit 29) its data.
    #[test]
    fn remote_fd_and_error_frames() {
        let packet = [
            2,
            0,
            0,
            0,
            3, // header, 3 frames
            0x40,
            0,
            0x01,
            0x10,
            4, // 0x110 RTR, DLC 4, no data
            0,
            0,
            0x02,
            0x10,
            0x80 | 12,
            0x01,
            1,
            2,
            3,
            4,
            5,
            6,
            7,
            8,
            9,
            10,
            11,
            12, // FD
            0x20,
            0,
            0,
            0x04,
            8,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0, // error frame, class 4
        ];
        let (h, frames) = decoded(&packet).unwrap();
        assert_eq!(h.count, 3);
        let rtr = CanFrame::new_remote(StandardId::new(0x110).unwrap(), 4).unwrap();
        assert_eq!(
            frames,
            vec![
                Entry::Data(rtr),
                Entry::Fd { id: 0x210, len: 12 },
                Entry::Error { class: 4 }
            ]
        );
        let mut out = Vec::new();
        encode(0, &[rtr], &mut out);
        assert_eq!(out, [2, 0, 0, 0, 1, 0x40, 0, 0x01, 0x10, 4]);
    }

    #[test]
    fn bad_packets_are_errors_and_give_no_frames() {
        let good = &TWO_FRAMES[..17];
        let mut out = vec![Entry::Error { class: 0 }];
        assert_eq!(
            decode(&good[..3], &mut out),
            Err(CannelloniError::Short { len: 3 })
        );
        let mut v1 = good.to_vec();
        v1[0] = 1;
        assert_eq!(
            decode(&v1, &mut out),
            Err(CannelloniError::Version { got: 1 })
        );
        let mut ack = good.to_vec();
        ack[1] = 1;
        assert_eq!(
            decode(&ack, &mut out),
            Err(CannelloniError::OpCode { got: 1 })
        );
        // Cut anywhere inside the frames: truncated, and frame 0's entry is not kept.
        for cut in HEADER_LEN + 1..good.len() {
            let e = decode(&good[..cut], &mut out).unwrap_err();
            assert!(
                matches!(e, CannelloniError::Truncated { count: 2, .. }),
                "{cut}: {e}"
            );
        }
        assert_eq!(
            decode(&TWO_FRAMES, &mut out),
            Err(CannelloniError::Trailing { extra: 4, count: 2 })
        );
        let nine = [2, 0, 0, 0, 1, 0, 0, 0, 1, 9, 0, 0, 0, 0, 0, 0, 0, 0, 0];
        assert_eq!(
            decode(&nine, &mut out),
            Err(CannelloniError::BadLength {
                index: 0,
                len: 9,
                fd: false
            })
        );
        let fd13 = [2, 0, 0, 0, 1, 0, 0, 0, 1, 0x80 | 13, 0];
        assert_eq!(
            decode(&fd13, &mut out),
            Err(CannelloniError::BadLength {
                index: 0,
                len: 13,
                fd: true
            })
        );
        let wide = [2, 0, 0, 0, 1, 0, 0, 0x08, 0x00, 0];
        assert_eq!(
            decode(&wide, &mut out),
            Err(CannelloniError::BadId {
                index: 0,
                id: 0x800
            })
        );
        assert_eq!(out, vec![Entry::Error { class: 0 }], "nothing appended");
        // An empty packet is a packet (cannelloni ignores it).
        assert_eq!(
            decode(&[2, 0, 9, 0, 0], &mut out),
            Ok(Header { seq: 9, count: 0 })
        );
    }

    #[test]
    fn encode_takes_at_most_a_packets_worth() {
        let frames = vec![std_frame(0x100, &[0; 8]); MAX_FRAMES_PER_PACKET + 5];
        let mut out = Vec::new();
        assert_eq!(encode(1, &frames, &mut out), MAX_FRAMES_PER_PACKET);
        assert_eq!(out.len(), HEADER_LEN + MAX_FRAMES_PER_PACKET * 13);
        assert!(out.len() <= 1472);
        let (h, got) = decoded(&out).unwrap();
        assert_eq!(usize::from(h.count), MAX_FRAMES_PER_PACKET);
        assert!(got.iter().all(|e| *e == Entry::Data(frames[0])));
    }
}
