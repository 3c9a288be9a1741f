//! The `candump -L` log format, written and read here so this crate needs no Linux CAN.
//!
//! A line is `(SSSSSSSSSS.UUUUUU) IFACE ID#DATA`: seconds with microseconds since the
//! recording's epoch (0 for virtual time), the interface name, 3 hex digits for an
//! 11-bit ID or 8 for a 29-bit one, then the payload in upper-case hex, or `R` and an
//! optional length digit for a remote frame. The format carries no direction and only
//! microseconds: the MCAP keeps both.
//!
//! Reading ([`CandumpReader`]) is strict to can-utils' grammar (see [`parse`]) and
//! streams: one line in memory at a time, at most [`MAX_LINE_BYTES`]. Lines end with LF,
//! CRLF or a bare CR; empty lines are skipped. Besides classic frames it reads what
//! `candump -L` (with `-e`) writes on a real bus: error frames, CAN FD and CAN XL frames
//! ([`LogFrame`]), and `DROPCOUNT` lines. A last line without a line end (the file was
//! cut while written) and `DROPCOUNT` lines are not errors but
//! [`Shortfall`](crate::Shortfall)s: the log is known to be incomplete.

pub(crate) mod parse;

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use can_protocol::CanFrame;
use embedded_can::{Frame as _, Id};

use crate::RecordError;

/// Appends the log line for `frame` at `t_ns` (newline included) to `out`.
///
/// Formatted by hand: `core::fmt` was a tenth of the recorder's time (one line per
/// frame); the test `formats_like_write` holds it to the `write!` formatting.
pub fn format_line(out: &mut String, t_ns: u64, iface: &str, frame: &CanFrame) {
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

pub use parse::{CAN_ERR_FLAG, LogFrame};

/// The longest line read: can-utils' own buffer holds a 2048-byte CAN XL frame in hex
/// (`AFRSZ`, 6300) plus timestamp and interface; a longer line is an error.
pub const MAX_LINE_BYTES: usize = 8192;

/// One frame of a candump log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CandumpLine {
    /// Time since the log's epoch, ns.
    pub t_ns: u64,
    /// Its line number (1-based).
    pub line: u64,
    /// The interface it was logged on.
    pub iface: Arc<str>,
    /// The frame.
    pub frame: LogFrame,
}

/// A `candump -L` log, read line by line: an iterator of [`CandumpLine`]s in file order,
/// then [`CandumpReader::shortfalls`]. The first line that does not parse is an error
/// (and ends the iteration).
pub struct CandumpReader {
    path: PathBuf,
    input: BufReader<File>,
    line: Vec<u8>,
    /// Line ends consumed.
    line_no: u64,
    /// The last line ended with a CR: an LF right after it belongs to it.
    after_cr: bool,
    iface: Arc<str>,
    frames: u64,
    shortfalls: Vec<crate::Shortfall>,
    done: bool,
}

impl std::fmt::Debug for CandumpReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CandumpReader")
            .field("path", &self.path)
            .field("line", &self.line_no)
            .finish_non_exhaustive()
    }
}

/// The start of a line for an error message: at most 48 bytes, anything but printable
/// ASCII escaped.
fn excerpt(line: &[u8]) -> String {
    let mut out: String = line
        .iter()
        .take(48)
        .map(|&b| match b {
            b' '..=b'~' => char::from(b).to_string(),
            _ => format!("\\x{b:02x}"),
        })
        .collect();
    if line.len() > 48 {
        out.push('…');
    }
    out
}

impl CandumpReader {
    /// Opens a log.
    ///
    /// # Errors
    /// [`RecordError::Read`] if it cannot be opened.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        let file = crate::files::open_regular(path)?;
        Ok(Self {
            path: path.to_owned(),
            input: BufReader::with_capacity(64 * 1024, file),
            line: Vec::with_capacity(128),
            line_no: 0,
            after_cr: false,
            iface: Arc::from(""),
            frames: 0,
            shortfalls: Vec::new(),
            done: false,
        })
    }

    /// What the log is known to lack: a cut last line, frames candump lost. Final once
    /// the iterator has ended.
    pub fn shortfalls(&self) -> &[crate::Shortfall] {
        &self.shortfalls
    }

    /// Frames read so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    fn error(&self, line: u64, reason: String) -> RecordError {
        RecordError::Candump {
            path: self.path.clone(),
            line,
            reason,
        }
    }

    /// The next line into `self.line`, without its end: `Some(true)` when it ended with
    /// LF, CRLF or CR, `Some(false)` when the file ends first, `None` at the end.
    fn read_line(&mut self) -> Result<Option<bool>, RecordError> {
        self.line.clear();
        loop {
            let buf = match self.input.fill_buf() {
                Ok(buf) => buf,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(source) => {
                    return Err(RecordError::Read {
                        path: self.path.clone(),
                        source,
                    });
                }
            };
            if buf.is_empty() {
                return Ok((!self.line.is_empty()).then_some(false));
            }
            let skip = usize::from(std::mem::take(&mut self.after_cr) && buf[0] == b'\n');
            let rest = &buf[skip..];
            let end = rest.iter().position(|&b| b == b'\n' || b == b'\r');
            let take = end.unwrap_or(rest.len());
            if self.line.len() + take > MAX_LINE_BYTES {
                let room = MAX_LINE_BYTES - self.line.len();
                self.line.extend_from_slice(&rest[..room.min(48)]);
                let why = format!(
                    "the line is longer than {MAX_LINE_BYTES} bytes (no candump line is); it starts `{}`",
                    excerpt(&self.line)
                );
                return Err(self.error(self.line_no + 1, why));
            }
            self.line.extend_from_slice(&rest[..take]);
            match end {
                Some(i) => {
                    self.after_cr = rest[i] == b'\r';
                    self.input.consume(skip + i + 1);
                    self.line_no += 1;
                    return Ok(Some(true));
                }
                None => self.input.consume(skip + take),
            }
        }
    }

    fn step(&mut self) -> Result<Option<CandumpLine>, RecordError> {
        loop {
            match self.read_line()? {
                None => return Ok(None),
                Some(false) => {
                    self.shortfalls.push(crate::Shortfall::CutLine {
                        line: self.line_no + 1,
                        bytes: self.line.len() as u64,
                    });
                    return Ok(None);
                }
                Some(true) if self.line.is_empty() => continue,
                Some(true) => {}
            }
            let line = self.line_no;
            match parse::parse_line(&self.line) {
                Ok(parse::Parsed::Frame { t_ns, iface, frame }) => {
                    if *self.iface != *iface {
                        self.iface = Arc::from(iface);
                    }
                    self.frames += 1;
                    return Ok(Some(CandumpLine {
                        t_ns,
                        line,
                        iface: Arc::clone(&self.iface),
                        frame,
                    }));
                }
                Ok(parse::Parsed::Dropped(n)) => {
                    match self.shortfalls.iter_mut().find_map(|s| match s {
                        crate::Shortfall::Dropped { frames, .. } => Some(frames),
                        _ => None,
                    }) {
                        Some(frames) => *frames = frames.saturating_add(n),
                        None => self
                            .shortfalls
                            .push(crate::Shortfall::Dropped { line, frames: n }),
                    }
                }
                Err(why) => {
                    let reason = format!("{why}; the line: `{}`", excerpt(&self.line));
                    return Err(self.error(line, reason));
                }
            }
        }
    }
}

impl Iterator for CandumpReader {
    type Item = Result<CandumpLine, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = self.step().transpose();
        if !matches!(item, Some(Ok(_))) {
            self.done = true;
        }
        item
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_can::{ExtendedId, StandardId};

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
            let text = line(42_000_000_123_000, &f);
            let back = parse::parse_line(text.trim_end().as_bytes()).unwrap();
            assert_eq!(
                back,
                parse::Parsed::Frame {
                    t_ns: 42_000_000_123_000,
                    iface: "vcan0",
                    frame: LogFrame::Can(f)
                }
            );
        }
    }

    /// A log file with `text`, read back: its frames (line, frame) or the error, and the
    /// shortfalls.
    /// (line, frame) of a log read back, or its error.
    type Read = Result<Vec<(u64, LogFrame)>, String>;

    fn read(name: &str, text: &[u8]) -> (Read, Vec<String>) {
        let dir = std::env::temp_dir().join(format!("recorder-candump-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let mut reader = CandumpReader::open(&path).unwrap();
        let frames: Result<Vec<_>, _> = (&mut reader)
            .map(|l| l.map(|l| (l.line, l.frame)))
            .collect();
        let short = reader
            .shortfalls()
            .iter()
            .map(ToString::to_string)
            .collect();
        (frames.map_err(|e| e.to_string()), short)
    }

    #[test]
    fn lines_end_with_lf_crlf_or_cr() {
        let l = "(0000000001.000000) can0 110#01";
        for (name, end) in [("lf", "\n"), ("crlf", "\r\n"), ("cr", "\r")] {
            let text = format!("{l}{end}{l}{end}{end}{l}{end}");
            let (frames, short) = read(name, text.as_bytes());
            let lines: Vec<u64> = frames.unwrap().iter().map(|f| f.0).collect();
            assert_eq!(lines, [1, 2, 4], "{name}");
            assert!(short.is_empty(), "{name}: {short:?}");
        }
        // LF CR is two line ends, CR LF one.
        let (frames, _) = read("lfcr", format!("{l}\n\r{l}\r\n{l}\n").as_bytes());
        let lines: Vec<u64> = frames.unwrap().iter().map(|f| f.0).collect();
        assert_eq!(lines, [1, 3, 4]);
    }

    #[test]
    fn a_cut_last_line_is_a_shortfall_not_a_frame() {
        let (frames, short) = read(
            "cut",
            b"(0000000001.000000) can0 110#01\n(0000000001.001000) can0 110#4C1D",
        );
        assert_eq!(frames.unwrap().len(), 1);
        assert_eq!(
            short,
            ["the file ends in the middle of line 2 (33 B without a line end, skipped)"]
        );
    }

    #[test]
    fn dropcount_lines_are_counted() {
        let text = b"(0000000001.000000) can0 110#01\n\
DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)\n\
DROPCOUNT: dropped 1 CAN frame on 'can0' socket (total drops 4)\n";
        let (frames, short) = read("drop", text);
        assert_eq!(frames.unwrap().len(), 1);
        assert_eq!(short, ["candump lost 4 frame(s) (DROPCOUNT from line 2)"]);
    }

    #[test]
    fn a_huge_line_is_an_error_with_a_short_excerpt() {
        let mut text = b"(0000000001.000000) can0 110#01\n(1.000000) can0 110#".to_vec();
        text.extend(std::iter::repeat_n(b'A', 5_000_000));
        let (frames, _) = read("huge", &text);
        let err = frames.unwrap_err();
        assert!(
            err.contains("line 2") && err.contains("longer than 8192"),
            "{err}"
        );
        assert!(err.len() < 300, "{}", err.len());
        // Binary garbage: escaped, short.
        let (frames, _) = read("binary", &[0x89, b'M', b'C', 0, 0xFF, b'\n']);
        let err = frames.unwrap_err();
        assert!(
            err.contains("line 1") && err.contains("0x89") && err.contains("\\x89"),
            "{err}"
        );
    }
}
