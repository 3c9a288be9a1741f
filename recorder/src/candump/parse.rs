//! One line of a `candump -L` log, parsed strictly to can-utils' grammar: `candump.c`
//! writes it, `lib.c` (`parse_canframe`, `snprintf_canframe`) defines the frame syntax.
//!
//! ```text
//! line    = stamp " "+ iface " "+ frame " "*          (nothing else after the frame)
//! stamp   = "(" 1*20DIGIT "." (6DIGIT | 9DIGIT) ")"   (µs, or ns with candump -N)
//! iface   = 1*15 non-space characters                 (IFNAMSIZ)
//! frame   = ID3 "#" classic | ID8 "#" classic         standard (≤ 0x7FF) / extended ID
//!         | ID8 "#" bytes(0..8)                        error frame: CAN_ERR_FLAG set in ID8
//!         | (ID3 | ID8) "##" HEX bytes(0..64)          CAN FD: flags nibble, an FD length
//!         | 5HEX "#" 2HEX ":" 2HEX ":" 8HEX "#" bytes(1..2048)   CAN XL
//! classic = ("R" | "r") [DIGIT(0..8)] ["_" HEX(9..F), after R8] | bytes(0..8) ["_" HEX(9..F), after 8 bytes]
//! bytes   = hex pairs, optionally separated by single dots ("11.22.33")
//! ```
//!
//! `candump` also writes `DROPCOUNT: dropped N CAN frame(s) on 'IF' socket (total drops M)`
//! lines when its socket lost frames: they are read as such. Hex digits may be either
//! case; anything else — another number of digits, a `+` sign, a missing field, a
//! trailing one, a non-ASCII byte — is an error that says what was expected.

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame as _, Id, StandardId};

/// `CAN_ERR_FLAG`: an 8-digit ID with this bit is an error frame.
pub const CAN_ERR_FLAG: u32 = 0x2000_0000;
const CAN_ERR_MASK: u32 = 0x1FFF_FFFF;
/// The data lengths a CAN FD frame can have.
const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

/// A frame of a candump log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogFrame {
    /// A classic CAN data or remote frame (a raw DLC `_9`…`_F` after 8 bytes is read as
    /// the 8-byte frame it is).
    Can(CanFrame),
    /// A CAN FD frame (`ID##<flags><data>`).
    Fd {
        /// 11- or 29-bit ID.
        id: u32,
        /// 29-bit ID.
        extended: bool,
        /// `canfd_frame.flags` (BRS, ESI).
        flags: u8,
        /// Data length.
        len: u8,
    },
    /// A CAN XL frame (`PPPPP#FF:SS:AAAAAAAA#data`).
    Xl {
        /// Priority (11 bits).
        prio: u16,
        /// Virtual CAN network ID.
        vcid: u8,
        /// Data length.
        len: u16,
    },
    /// An error frame (`candump -e`): an 8-digit ID with [`CAN_ERR_FLAG`] set.
    Error {
        /// Its error class bits (`ID & CAN_ERR_MASK`: `CAN_ERR_BUSOFF`, …).
        class: u32,
        /// The error details (`data[1]` controller, `data[2..4]` protocol, …).
        data: [u8; 8],
        /// Data length given.
        len: u8,
    },
}

/// A parsed line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Parsed<'a> {
    /// A frame at `t_ns` on `iface`.
    Frame {
        t_ns: u64,
        iface: &'a str,
        frame: LogFrame,
    },
    /// A `DROPCOUNT` line: frames the logger lost.
    Dropped(u64),
}

/// `s` quoted for a message: at most 32 characters of it.
pub(crate) fn short(s: &str) -> String {
    match s.char_indices().nth(32) {
        Some((cut, _)) => format!("`{}…`", &s[..cut]),
        None => format!("`{s}`"),
    }
}

/// Parses one line (without its line end).
pub(crate) fn parse_line(line: &[u8]) -> Result<Parsed<'_>, String> {
    if let Some(col) = line.iter().position(|b| !(b' '..=b'~').contains(b)) {
        return Err(format!(
            "byte {:#04x} at column {} is not printable ASCII",
            line[col],
            col + 1
        ));
    }
    // Printable ASCII is UTF-8.
    let text = std::str::from_utf8(line).map_err(|e| e.to_string())?;
    if text.starts_with("DROPCOUNT:") {
        return dropcount(text).map(Parsed::Dropped);
    }
    let mut fields = text.split(' ').filter(|f| !f.is_empty());
    let expected = "expected `(seconds.micros) iface ID#DATA`";
    if !text.starts_with('(') {
        return Err(format!("{expected}: a line starts with `(`"));
    }
    let (Some(stamp), Some(iface), Some(frame)) = (fields.next(), fields.next(), fields.next())
    else {
        return Err(format!("{expected}: a field is missing"));
    };
    if let Some(extra) = fields.next() {
        return Err(format!("trailing field {} after the frame", short(extra)));
    }
    let t_ns = parse_stamp(stamp)?;
    if iface.len() > 15 || iface.contains(['#', '(', ')']) {
        return Err(format!(
            "{} is not an interface name (at most 15 characters, no `#`)",
            short(iface)
        ));
    }
    let frame = parse_frame(frame).map_err(|e| format!("frame {}: {e}", short(frame)))?;
    Ok(Parsed::Frame { t_ns, iface, frame })
}

/// `DROPCOUNT: dropped N CAN frame(s) on 'IF' socket (total drops M)` → N.
fn dropcount(text: &str) -> Result<u64, String> {
    let parsed = || -> Option<u64> {
        let rest = text.strip_prefix("DROPCOUNT: dropped ")?;
        let (n, rest) = rest.split_once(' ')?;
        let rest = rest
            .strip_prefix("CAN frames on '")
            .or_else(|| rest.strip_prefix("CAN frame on '"))?;
        let (_, total) = rest.split_once("' socket (total drops ")?;
        let total = total.strip_suffix(')')?;
        (digits(n) && digits(total)).then_some(())?;
        n.parse().ok()
    };
    parsed().ok_or_else(|| {
        "a DROPCOUNT line not as candump writes it (`DROPCOUNT: dropped N CAN frame(s) on 'IF' socket (total drops M)`)".into()
    })
}

fn digits(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

/// `(SSSS.UUUUUU)` or `(SSSS.NNNNNNNNN)` → nanoseconds.
fn parse_stamp(stamp: &str) -> Result<u64, String> {
    let bad = |why: &str| format!("timestamp {}: {why}", short(stamp));
    let inner = stamp
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| bad("not `(seconds.micros)`"))?;
    let (secs, frac) = inner
        .split_once('.')
        .ok_or_else(|| bad("not `(seconds.micros)`"))?;
    if !digits(secs) || secs.len() > 20 || !digits(frac) {
        return Err(bad("not `(seconds.micros)` in decimal digits"));
    }
    let scale = match frac.len() {
        6 => 1_000,
        9 => 1,
        n => {
            return Err(bad(&format!(
                "{n} fractional digits, candump writes 6 (µs) or 9 (ns)"
            )));
        }
    };
    let secs: u64 = secs.parse().map_err(|_| bad("seconds out of range"))?;
    let frac: u64 = frac.parse().map_err(|_| bad("not decimal"))?;
    secs.checked_mul(1_000_000_000)
        .and_then(|ns| ns.checked_add(frac * scale))
        .ok_or_else(|| bad("seconds out of range"))
}

fn nibble(b: u8) -> Option<u8> {
    match b {
        b'0'..=b'9' => Some(b - b'0'),
        b'a'..=b'f' => Some(b - b'a' + 10),
        b'A'..=b'F' => Some(b - b'A' + 10),
        _ => None,
    }
}

/// A hex number of exactly `s.len()` digits (no sign, no prefix).
fn hex(s: &str) -> Option<u32> {
    s.bytes().try_fold(0u32, |v, b| {
        Some(v.checked_mul(16)? | u32::from(nibble(b)?))
    })
}

/// Hex bytes, optionally separated by single dots, up to a `_` or the end: how many
/// (at most `max`; the first `out.len()` stored) and what follows.
fn hex_bytes<'a>(s: &'a str, max: usize, out: &mut [u8]) -> Result<(usize, &'a str), String> {
    let b = s.as_bytes();
    let (mut i, mut n) = (0, 0);
    while i < b.len() && b[i] != b'_' {
        if n > 0 && b[i] == b'.' {
            i += 1;
        }
        let (hi, lo) = (b.get(i).copied(), b.get(i + 1).copied());
        let (Some(hi), Some(lo)) = (hi.and_then(nibble), lo.and_then(nibble)) else {
            return Err(match (hi, lo) {
                (None, _) => "a `.` with no byte after it".into(),
                (Some(h), _) if nibble(h).is_none() => {
                    format!("`{}` is not a hex digit", char::from(h))
                }
                (_, Some(l)) if nibble(l).is_none() && l != b'_' => {
                    format!("`{}` is not a hex digit", char::from(l))
                }
                _ => "an odd number of hex digits".into(),
            });
        };
        if n == max {
            return Err(format!("more than {max} data bytes"));
        }
        if let Some(slot) = out.get_mut(n) {
            *slot = hi << 4 | lo;
        }
        n += 1;
        i += 2;
    }
    Ok((n, &s[i..]))
}

/// `_9`…`_F` (a raw DLC, only after 8 bytes) or nothing.
fn raw_dlc(rest: &str, len: usize) -> Result<(), String> {
    match rest.strip_prefix('_') {
        None if rest.is_empty() => Ok(()),
        Some(d) if len == 8 && d.len() == 1 && hex(d).is_some_and(|v| v >= 9) => Ok(()),
        _ => Err(format!(
            "unexpected {} (a raw DLC `_9`…`_F` may only follow 8 bytes)",
            short(rest)
        )),
    }
}

fn parse_frame(s: &str) -> Result<LogFrame, String> {
    let (id, rest) = s.split_once('#').ok_or("no `#` between ID and data")?;
    if !id.bytes().all(|b| nibble(b).is_some()) {
        return Err(format!("ID {} is not hexadecimal", short(id)));
    }
    let raw = match id.len() {
        3 | 5 | 8 => hex(id).unwrap_or(u32::MAX),
        n => {
            return Err(format!(
                "the ID has {n} digits: 3 (standard), 8 (extended or error frame) or 5 (CAN XL)"
            ));
        }
    };
    match id.len() {
        3 => {
            let id = u16::try_from(raw).ok().and_then(StandardId::new);
            let id = id.ok_or_else(|| format!("standard ID {raw:#X} exceeds 0x7FF"))?;
            classic_or_fd(id.into(), rest)
        }
        8 if raw & CAN_ERR_FLAG != 0 && raw <= CAN_ERR_FLAG | CAN_ERR_MASK => {
            error_frame(raw, rest)
        }
        8 => {
            let id = ExtendedId::new(raw).ok_or_else(|| {
                format!("extended ID {raw:#X} exceeds 0x1FFFFFFF (and is no error frame)")
            })?;
            classic_or_fd(id.into(), rest)
        }
        _ => xl_frame(raw, rest),
    }
}

fn classic_or_fd(id: Id, rest: &str) -> Result<LogFrame, String> {
    if let Some(fd) = rest.strip_prefix('#') {
        let flags = fd
            .bytes()
            .next()
            .and_then(nibble)
            .ok_or("CAN FD flags (one hex digit) missing")?;
        let (len, after) = hex_bytes(&fd[1..], 64, &mut [])?;
        if !after.is_empty() {
            return Err(format!("unexpected {} in CAN FD data", short(after)));
        }
        if !FD_LENGTHS.contains(&len) {
            return Err(format!("{len} data bytes: not a CAN FD length"));
        }
        let (id, extended) = match id {
            Id::Standard(s) => (u32::from(s.as_raw()), false),
            Id::Extended(e) => (e.as_raw(), true),
        };
        return Ok(LogFrame::Fd {
            id,
            extended,
            flags,
            len: len as u8,
        });
    }
    if let Some(r) = rest.strip_prefix(['R', 'r']) {
        let (dlc, after) = match r.bytes().next() {
            Some(d @ b'0'..=b'8') => (usize::from(d - b'0'), &r[1..]),
            _ => (0, r),
        };
        raw_dlc(after, dlc)?;
        let frame = CanFrame::new_remote(id, dlc).ok_or("remote frame length over 8")?;
        return Ok(LogFrame::Can(frame));
    }
    let mut data = [0u8; 8];
    let (len, after) = hex_bytes(rest, 8, &mut data)?;
    raw_dlc(after, len)?;
    let frame = CanFrame::new(id, &data[..len]).ok_or("more than 8 data bytes")?;
    Ok(LogFrame::Can(frame))
}

fn error_frame(raw: u32, rest: &str) -> Result<LogFrame, String> {
    if rest.starts_with(['R', 'r', '#']) {
        return Err("an error frame is never a remote or CAN FD frame".into());
    }
    let mut data = [0u8; 8];
    let (len, after) = hex_bytes(rest, 8, &mut data)?;
    if !after.is_empty() {
        return Err(format!(
            "unexpected {} after error frame data",
            short(after)
        ));
    }
    Ok(LogFrame::Error {
        class: raw & CAN_ERR_MASK,
        data,
        len: len as u8,
    })
}

/// `PPPPP#FF:SS:AAAAAAAA#data`: VCID and priority, then flags, SDT, AF and 1..2048 bytes.
fn xl_frame(raw: u32, rest: &str) -> Result<LogFrame, String> {
    let header = rest.get(..14).filter(|h| {
        let b = h.as_bytes();
        b[2] == b':'
            && b[5] == b':'
            && [&h[..2], &h[3..5], &h[6..14]]
                .iter()
                .all(|f| hex(f).is_some())
    });
    let (Some(_), Some(data)) = (header, rest.get(14..).and_then(|r| r.strip_prefix('#'))) else {
        return Err("a 5-digit ID is a CAN XL frame: `PPPPP#FF:SS:AAAAAAAA#data`".into());
    };
    let (len, after) = hex_bytes(data, 2048, &mut [])?;
    if len == 0 || !after.is_empty() {
        return Err("CAN XL data must be 1 to 2048 bytes".into());
    }
    let prio = u16::try_from(raw & 0xFFF)
        .ok()
        .filter(|&p| p <= 0x7FF)
        .ok_or("the CAN XL priority exceeds 0x7FF")?;
    Ok(LogFrame::Xl {
        prio,
        vcid: (raw >> 12) as u8,
        len: len as u16,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(line: &str) -> Result<LogFrame, String> {
        match parse_line(line.as_bytes())? {
            Parsed::Frame { frame, .. } => Ok(frame),
            Parsed::Dropped(n) => Err(format!("dropped {n}")),
        }
    }

    fn can(id: u16, data: &[u8]) -> LogFrame {
        LogFrame::Can(CanFrame::standard(id, data).unwrap())
    }

    #[test]
    fn reads_every_kind_of_frame_candump_writes() {
        let rtr = |dlc| {
            LogFrame::Can(CanFrame::new_remote(StandardId::new(0x123).unwrap(), dlc).unwrap())
        };
        for (line, expected) in [
            ("(0000000001.000000) can0 123#", can(0x123, &[])),
            (
                "(1.000000) can0 123#1122334455667788",
                can(0x123, &[0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88]),
            ),
            (
                "(1.000000) can0 123#11.22.33",
                can(0x123, &[0x11, 0x22, 0x33]),
            ),
            ("(1.000000) can0 123#aabb", can(0x123, &[0xAA, 0xBB])),
            (
                "(1.000000) can0 123#1122334455667788_E",
                can(0x123, &[0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88]),
            ),
            ("(1.000000) can0 123#R", rtr(0)),
            ("(1.000000) can0 123#r", rtr(0)),
            ("(1.000000) can0 123#R7", rtr(7)),
            ("(1.000000) can0 123#R8_9", rtr(8)),
            ("(1.000000000)   vcan10 123#01", can(0x123, &[1])),
            ("(1.000000) can0 123#01  ", can(0x123, &[1])),
            (
                "(1.000000) can0 123##1112233",
                LogFrame::Fd {
                    id: 0x123,
                    extended: false,
                    flags: 1,
                    len: 3,
                },
            ),
            (
                "(1.000000) can0 12345678##3",
                LogFrame::Fd {
                    id: 0x1234_5678,
                    extended: true,
                    flags: 3,
                    len: 0,
                },
            ),
            (
                "(1.000000) can0 20000004#0004000000000000",
                LogFrame::Error {
                    class: 4,
                    data: [0, 4, 0, 0, 0, 0, 0, 0],
                    len: 8,
                },
            ),
            (
                "(1.000000) can0 45123#81:00:12345678#11223344.556677",
                LogFrame::Xl {
                    prio: 0x123,
                    vcid: 0x45,
                    len: 7,
                },
            ),
        ] {
            assert_eq!(frame(line), Ok(expected), "{line}");
        }
        let ext = frame("(1.000000) can0 1FFFFFFF#00").unwrap();
        assert!(matches!(ext, LogFrame::Can(f) if f.is_extended() && f.raw_id() == 0x1FFF_FFFF));
        assert_eq!(
            parse_line(b"DROPCOUNT: dropped 12 CAN frames on 'can0' socket (total drops 40)"),
            Ok(Parsed::Dropped(12))
        );
        let Ok(Parsed::Frame { t_ns, .. }) = parse_line(b"(1700000000.123456789) can0 123#") else {
            panic!("ns stamp");
        };
        assert_eq!(t_ns, 1_700_000_000_123_456_789);
    }

    #[test]
    fn rejects_every_grammar_violation_with_a_reason() {
        for (bad, why) in [
            ("", "starts with `(`"),
            ("(1.000000) vcan0", "missing"),
            ("1.000000 vcan0 110#00", "starts with `(`"),
            (" (1.000000) vcan0 110#00", "starts with `(`"),
            ("(1.000000) vcan0 110#00 R", "trailing field `R`"),
            ("(1.0) vcan0 110#00", "1 fractional digits"),
            ("(1.1234567) vcan0 110#00", "7 fractional digits"),
            ("(1,000000) vcan0 110#00", "timestamp"),
            ("(+1.000000) vcan0 110#00", "decimal digits"),
            ("(99999999999999999999.000000) vcan0 110#00", "out of range"),
            ("(1.000000) vcan0 110", "no `#`"),
            ("(1.000000) 110#00 vcan0", "no `#`"),
            ("(1.000000) vcan0 1100#00", "4 digits"),
            ("(1.000000) vcan0 +10#00", "not hexadecimal"),
            ("(1.000000) vcan0 800#00", "exceeds 0x7FF"),
            ("(1.000000) vcan0 40000000#00", "exceeds 0x1FFFFFFF"),
            ("(1.000000) vcan0 110#0", "odd"),
            ("(1.000000) vcan0 110#000000000000000000", "more than 8"),
            ("(1.000000) vcan0 110#ZZ", "not a hex digit"),
            ("(1.000000) vcan0 110#+F", "not a hex digit"),
            ("(1.000000) vcan0 110#.11", "not a hex digit"),
            ("(1.000000) vcan0 110#11.", "no byte after it"),
            ("(1.000000) vcan0 110#11..22", "not a hex digit"),
            ("(1.000000) vcan0 110#11_9", "raw DLC"),
            ("(1.000000) vcan0 110#1122334455667788_8", "raw DLC"),
            ("(1.000000) vcan0 110#R9", "unexpected `9`"),
            ("(1.000000) vcan0 110#R2_9", "raw DLC"),
            ("(1.000000) vcan0 110#R00", "unexpected `0`"),
            ("(1.000000) vcan0 110##", "flags"),
            (
                "(1.000000) vcan0 110##0112233445566778899",
                "not a CAN FD length",
            ),
            ("(1.000000) vcan0 110##0R", "not a hex digit"),
            ("(1.000000) vcan0 20000004#R", "never a remote"),
            ("(1.000000) vcan0 20000004##0", "never a remote or CAN FD"),
            ("(1.000000) vcan0 45123#8100:12345678#11", "CAN XL"),
            ("(1.000000) vcan0 45F23#81:00:12345678#11", "priority"),
            ("(1.000000) vcan0 45123#81:00:12345678#", "1 to 2048"),
            ("(1.000000) averyveryverylongname 110#00", "interface name"),
            ("(1.000000) vcan0\t110#00", "not printable ASCII"),
            ("(1.000000) vcän0 110#00", "not printable ASCII"),
            ("DROPCOUNT: dropped many frames", "DROPCOUNT"),
        ] {
            let err = frame(bad).unwrap_err();
            assert!(err.contains(why), "{bad:?}: {err}");
        }
    }
}
