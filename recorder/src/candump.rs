//! The `candump -L` log format, written and read here so this crate needs no Linux CAN.
//!
//! A line is `(SSSSSSSSSS.UUUUUU) IFACE ID#DATA`: seconds with microseconds since the
//! recording's epoch (0 for virtual time), the interface name, 3 hex digits for an
//! 11-bit ID or 8 for a 29-bit one, then the payload in upper-case hex, or `R` and an
//! optional length digit for a remote frame. The format carries no direction and only
//! microseconds: the MCAP keeps both.

use std::fmt::Write as _;
use std::path::Path;

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame as _, Id, StandardId};

use crate::RecordError;

/// Appends the log line for `frame` at `t_ns` (newline included) to `out`.
pub(crate) fn format_line(out: &mut String, t_ns: u64, iface: &str, frame: &CanFrame) {
    let secs = t_ns / 1_000_000_000;
    let micros = (t_ns % 1_000_000_000) / 1_000;
    // Writing into a String cannot fail.
    let _ = write!(out, "({secs:010}.{micros:06}) {iface} ");
    let _ = match frame.id() {
        Id::Standard(id) => write!(out, "{:03X}#", id.as_raw()),
        Id::Extended(id) => write!(out, "{:08X}#", id.as_raw()),
    };
    if frame.is_remote_frame() {
        out.push('R');
        if frame.dlc() > 0 {
            let _ = write!(out, "{}", frame.dlc());
        }
    } else {
        const HEX: &[u8; 16] = b"0123456789ABCDEF";
        for &byte in frame.data() {
            out.push(char::from(HEX[usize::from(byte >> 4)]));
            out.push(char::from(HEX[usize::from(byte & 0xF)]));
        }
    }
    out.push('\n');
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
