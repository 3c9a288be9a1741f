//! What a log read back is known to lack: [`Shortfall`].
//!
//! A reader that stops early must say so: a check of part of a run must never read as a
//! check of all of it. The readers ([`McapReader`](crate::McapReader),
//! [`CandumpReader`](crate::CandumpReader)) read everything that is there, every record
//! checked, and list what is missing; the caller decides whether the part is worth
//! checking (`harness check --allow-incomplete`).

use std::fmt;

/// One reason a log is incomplete. Its `Display` says how much was there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Shortfall {
    /// The MCAP file ends inside a record (or between records, before its data end,
    /// summary and footer): everything before `offset` was read and checked, the
    /// `into` bytes from there on were skipped.
    McapCut {
        /// Where the record the file ends in starts (the end of the last whole record).
        offset: u64,
        /// What that record is (`chunk`, `metadata`, …; `None` when not even its opcode
        /// is there).
        kind: Option<&'static str>,
        /// For a chunk, its ordinal (1-based) in the file.
        chunk: Option<u64>,
        /// Bytes of it in the file: what was skipped.
        into: u64,
        /// Its length as declared (opcode and length field included), when known.
        declared: Option<u64>,
    },
    /// The MCAP file is whole, but the recorder's end-of-run record
    /// ([`END_OF_RUN`](crate::END_OF_RUN)) is not in it: the run never reached its end
    /// (it panicked or the process died before its final verdicts were recorded).
    NoEndOfRun,
    /// The candump log's last line has no line end: the file was cut while it was being
    /// written, and the line (which may look like a shorter frame) was not read.
    CutLine {
        /// Its line number.
        line: u64,
        /// Its length.
        bytes: u64,
    },
    /// `candump` wrote `DROPCOUNT` lines: the socket it read from lost frames, so the
    /// log does not show everything the bus carried.
    Dropped {
        /// The first such line.
        line: u64,
        /// Frames lost, summed over all of them.
        frames: u64,
    },
}

/// `n` bytes in words: `523 B`, `40.2 kB`, `1.75 MB`.
pub fn human_bytes(n: u64) -> String {
    match n {
        0..1_000 => format!("{n} B"),
        1_000..1_000_000 => format!("{:.1} kB", n as f64 / 1e3),
        _ => format!("{:.2} MB", n as f64 / 1e6),
    }
}

/// What a reader of a log that ends early says about it: `2345 frames up to 1.234 s; the
/// file ends 40.2 kB into chunk 12 …` (`until_ns`: the last frame's time since the first).
pub fn incomplete_summary(frames: u64, until_ns: u64, shortfalls: &[Shortfall]) -> String {
    format!(
        "{frames} frames up to {:.3} s; {}",
        until_ns as f64 * 1e-9,
        Shortfall::list(shortfalls)
    )
}

impl Shortfall {
    /// Several, in words, `; `-separated.
    pub fn list(shortfalls: &[Self]) -> String {
        let why: Vec<String> = shortfalls.iter().map(ToString::to_string).collect();
        why.join("; ")
    }
}

impl fmt::Display for Shortfall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::McapCut {
                into: 0,
                kind: Some("magic"),
                ..
            } => f.write_str("the file is empty"),
            Self::McapCut {
                into,
                kind: Some(magic @ ("magic" | "closing magic")),
                ..
            } => write!(f, "the file ends {} into its {magic}", human_bytes(*into)),
            Self::McapCut {
                offset,
                into: 0,
                kind: None,
                ..
            } => write!(
                f,
                "the file ends after its last whole record (byte {offset}), without data end, summary or footer"
            ),
            Self::McapCut {
                offset,
                kind,
                chunk,
                into,
                declared,
            } => {
                let what = match (kind, chunk) {
                    (_, Some(n)) => format!("chunk {n}"),
                    (Some(k), None) => format!("a {k} record"),
                    (None, None) => "a record".to_owned(),
                };
                let long = declared.map_or(String::new(), |d| format!(", {} long", human_bytes(d)));
                write!(
                    f,
                    "the file ends {} into {what} (at byte {offset}{long}; skipped)",
                    human_bytes(*into),
                )
            }
            Self::NoEndOfRun => {
                f.write_str("no end-of-run record (the run did not reach its final verdicts)")
            }
            Self::CutLine { line, bytes } => write!(
                f,
                "the file ends in the middle of line {line} ({} without a line end, skipped)",
                human_bytes(*bytes)
            ),
            Self::Dropped { line, frames } => write!(
                f,
                "candump lost {frames} frame(s) (DROPCOUNT from line {line})"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn says_how_much_was_there() {
        let cut = Shortfall::McapCut {
            offset: 1_234_567,
            kind: Some("chunk"),
            chunk: Some(12),
            into: 40_200,
            declared: Some(262_300),
        };
        assert_eq!(
            cut.to_string(),
            "the file ends 40.2 kB into chunk 12 (at byte 1234567, 262.3 kB long; skipped)"
        );
        assert_eq!(human_bytes(999), "999 B");
        assert_eq!(human_bytes(1_750_000), "1.75 MB");
    }
}
