//! The `candump -L` log format, written and read here so this crate needs no Linux CAN.
//!
//! A line is `(SSSSSSSSSS.UUUUUU) IFACE ID#DATA`: seconds with microseconds since the
//! recording's epoch (0 for virtual time), the interface name, 3 hex digits for an
//! 11-bit ID or 8 for a 29-bit one, then the payload in upper-case hex, or `R` and an
//! optional length digit for a remote frame. The format carries no direction and only
//! microseconds: the MCAP keeps both.

use std::path::Path;

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame as _, Id, StandardId};

use crate::RecordError;

/// Appends the log line for `frame` at `t_ns` (newline included) to `out`.
///
/// Formatted by hand: `core::fmt` was a tenth of the recorder's time (one line per
/// frame); the test `formats_like_write` holds it to the `write!` formatting.
pub(crate) fn format_line(out: &mut String, t_ns: u64, iface: &str, frame: &CanFrame) {
    out.push('(');
    push_decimal(out, t_ns / 1_000_000_000, 10);
    out.push('.');
    push_decimal(out, (t_ns % 1_000_000_000) / 1_000, 6);
    out.push_str(") ");
    out.push_str(iface);
    out.push(' ');
    match frame.id() {
        Id::Standard(id) => push_hex(out, u32::from(id.as_raw()), 3),
        Id::Extended(id) => push_hex(out, id.as_raw(), 8),
    }
    out.push('#');
    if frame.is_remote_frame() {
        out.push('R');
        if frame.dlc() > 0 {
            push_decimal(out, frame.dlc() as u64, 1);
        }
    } else {
        for &byte in frame.data() {
            push_hex(out, u32::from(byte), 2);
        }
    }
    out.push('\n');
}

/// `value` in decimal, zero-padded to at least `width` (≤ 20) digits.
fn push_decimal(out: &mut String, mut value: u64, width: usize) {
    let mut digits = [b'0'; 20];
    let mut n = 0;
    while value > 0 || n == 0 {
        digits[19 - n] = b'0' + (value % 10) as u8;
        value /= 10;
        n += 1;
    }
    for &d in &digits[20 - n.max(width)..] {
        out.push(char::from(d));
    }
}

/// The low `digits` nibbles of `value` in upper-case hex.
fn push_hex(out: &mut String, value: u32, digits: u32) {
    const HEX: &[u8; 16] = b"0123456789ABCDEF";
    for k in (0..digits).rev() {
        out.push(char::from(HEX[((value >> (4 * k)) & 0xF) as usize]));
    }
}

/// Parses one non-empty log line into (t_ns, iface, frame).
fn parse_line(line: &str) -> Result<(u64, String, CanFrame), String> {
    let mut fields = line.split_ascii_whitespace();
    let (Some(stamp), Some(iface), Some(frame)) = (fields.next(), fields.next(), fields.next())
    else {
        return Err("expected `(seconds.micros) iface ID#DATA`".into());
    };
    let t_ns = parse_stamp(stamp)?;
    let (id, payload) = frame
        .split_once('#')
        .ok_or_else(|| format!("frame `{frame}` has no `#`"))?;
    if payload.starts_with('#') {
        return Err(format!(
            "`{frame}` is a CAN FD frame, which is not supported"
        ));
    }
    let raw_id =
        u32::from_str_radix(id, 16).map_err(|_| format!("`{id}` is not a hexadecimal CAN ID"))?;
    let id: Id = match id.len() {
        3 => StandardId::new(raw_id as u16)
            .ok_or_else(|| format!("standard ID {raw_id:#X} exceeds 0x7FF"))?
            .into(),
        8 => ExtendedId::new(raw_id)
            .ok_or_else(|| format!("extended ID {raw_id:#X} exceeds 0x1FFFFFFF"))?
            .into(),
        n => return Err(format!("CAN ID `{id}` has {n} digits, expected 3 or 8")),
    };
    let frame = if let Some(dlc) = payload.strip_prefix(['R', 'r']) {
        let dlc = match dlc {
            "" => 0,
            d => d
                .parse::<usize>()
                .map_err(|_| format!("remote frame length `{d}` is not a digit"))?,
        };
        CanFrame::new_remote(id, dlc)
            .ok_or_else(|| format!("remote frame length {dlc} exceeds 8"))?
    } else {
        if !payload.len().is_multiple_of(2) {
            return Err(format!(
                "payload `{payload}` has an odd number of hex digits"
            ));
        }
        let mut data = [0u8; 8];
        let n = payload.len() / 2;
        if n > 8 {
            return Err(format!("payload `{payload}` is longer than 8 bytes"));
        }
        for (i, byte) in data.iter_mut().take(n).enumerate() {
            let pair = &payload[2 * i..2 * i + 2];
            *byte = u8::from_str_radix(pair, 16)
                .map_err(|_| format!("payload byte `{pair}` is not hexadecimal"))?;
        }
        CanFrame::new(id, &data[..n]).ok_or("payload longer than 8 bytes")?
    };
    Ok((t_ns, iface.to_owned(), frame))
}

/// `(SSSS.UUUUUU)` → nanoseconds.
fn parse_stamp(stamp: &str) -> Result<u64, String> {
    let bad = || format!("timestamp `{stamp}` is not `(seconds.micros)`");
    let inner = stamp
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(bad)?;
    let (secs, frac) = inner.split_once('.').ok_or_else(bad)?;
    if frac.is_empty() || frac.len() > 9 || !frac.bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad());
    }
    let secs: u64 = secs.parse().map_err(|_| bad())?;
    let frac_ns: u64 = frac.parse::<u64>().map_err(|_| bad())? * 10u64.pow(9 - frac.len() as u32);
    secs.checked_mul(1_000_000_000)
        .and_then(|ns| ns.checked_add(frac_ns))
        .ok_or_else(bad)
}

/// Reads a `candump -L` log back: (time in ns since the log's epoch, interface, frame) per
/// line, in file order. Blank lines are skipped. Times have the log's microsecond
/// resolution. For offline re-checking of a run.
///
/// # Errors
/// [`RecordError::Read`] if the file cannot be read, [`RecordError::Candump`] naming the
/// file and line for the first line that does not parse.
pub fn read_candump(path: &Path) -> Result<Vec<(u64, String, CanFrame)>, RecordError> {
    let text = std::fs::read_to_string(path).map_err(|source| RecordError::Read {
        path: path.to_owned(),
        source,
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            parse_line(line).map_err(|reason| RecordError::Candump {
                path: path.to_owned(),
                line: i + 1,
                reason,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(t_ns: u64, frame: &CanFrame) -> String {
        let mut s = String::new();
        format_line(&mut s, t_ns, "vcan0", frame);
        s
    }

    #[test]
    fn formats_like_candump() {
        let f = CanFrame::standard(0x110, &[0x4C, 0x1D, 0xDC, 0x05, 0x64, 0, 0, 0xF2]).unwrap();
        assert_eq!(
            line(1_234_567_000, &f),
            "(0000000001.234567) vcan0 110#4C1DDC05640000F2\n"
        );
        let ext = CanFrame::new(ExtendedId::new(0x1234_5678).unwrap(), &[1, 2]).unwrap();
        assert_eq!(line(0, &ext), "(0000000000.000000) vcan0 12345678#0102\n");
        let rtr = CanFrame::new_remote(StandardId::new(0x7FF).unwrap(), 3).unwrap();
        assert_eq!(line(5_000, &rtr), "(0000000000.000005) vcan0 7FF#R3\n");
        let empty = CanFrame::standard(0x001, &[]).unwrap();
        assert_eq!(line(0, &empty), "(0000000000.000000) vcan0 001#\n");
    }

    proptest::proptest! {
        /// The hand-written formatting is candump's `write!` formatting.
        #[test]
        fn formats_like_write(
            t_ns in proptest::prelude::any::<u64>(),
            raw_id in 0u32..0x2000_0000,
            extended: bool,
            data in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..=8),
            remote: bool,
        ) {
            use std::fmt::Write as _;
            let (id, mut expected): (Id, String) = if extended {
                (ExtendedId::new(raw_id).unwrap().into(), String::new())
            } else {
                (StandardId::new((raw_id & 0x7FF) as u16).unwrap().into(), String::new())
            };
            let f = if remote {
                CanFrame::new_remote(id, data.len()).unwrap()
            } else {
                CanFrame::new(id, &data).unwrap()
            };
            let _ = write!(expected, "({:010}.{:06}) vcan0 ", t_ns / 1_000_000_000, t_ns % 1_000_000_000 / 1000);
            let _ = match id {
                Id::Standard(id) => write!(expected, "{:03X}#", id.as_raw()),
                Id::Extended(id) => write!(expected, "{:08X}#", id.as_raw()),
            };
            if remote {
                expected.push('R');
                if !data.is_empty() {
                    let _ = write!(expected, "{}", data.len());
                }
            } else {
                for b in &data {
                    let _ = write!(expected, "{b:02X}");
                }
            }
            expected.push('\n');
            proptest::prop_assert_eq!(line(t_ns, &f), expected);
        }
    }

    #[test]
    fn parses_what_it_formats() {
        for f in [
            CanFrame::standard(0x110, &[0x4C, 0x1D, 0xDC]).unwrap(),
            CanFrame::new(ExtendedId::new(0x1FFF_FFFF).unwrap(), &[0xFF; 8]).unwrap(),
            CanFrame::new_remote(StandardId::new(0x10).unwrap(), 0).unwrap(),
            CanFrame::new_remote(ExtendedId::new(0x10).unwrap(), 8).unwrap(),
            CanFrame::standard(0x001, &[]).unwrap(),
        ] {
            let (t, iface, back) = parse_line(line(42_000_000_123_000, &f).trim_end()).unwrap();
            assert_eq!((t, iface.as_str(), back), (42_000_000_123_000, "vcan0", f));
        }
    }

    #[test]
    fn rejects_garbage_with_a_reason() {
        for (bad, why) in [
            ("(1.0) vcan0", "expected"),
            ("1.0 vcan0 110#00", "timestamp"),
            ("(1.0) vcan0 110", "no `#`"),
            ("(1.0) vcan0 1100#00", "digits"),
            ("(1.0) vcan0 800#00", "exceeds 0x7FF"),
            ("(1.0) vcan0 110#0", "odd"),
            ("(1.0) vcan0 110#000000000000000000", "longer"),
            ("(1.0) vcan0 110##100", "CAN FD"),
            ("(1.0) vcan0 110#ZZ", "hexadecimal"),
        ] {
            let err = parse_line(bad).unwrap_err();
            assert!(err.contains(why), "{bad}: {err}");
        }
    }
}
