//! The one error type of this crate.

use std::path::PathBuf;

/// Why a recording could not be written or read back. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The output folder or a file in it could not be created.
    #[error("failed to create {path}: {source}")]
    Create {
        /// The folder or file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A write to an output file failed (disk full, removed, …).
    #[error("failed to write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A write to the MCAP file failed.
    #[error("failed to write MCAP file {path}: {source}")]
    McapWrite {
        /// The MCAP file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A log is not a regular file (a directory, a FIFO, a device), or cannot be opened.
    #[error("{0}")]
    File(#[from] crate::files::FileError),
    /// A file could not be read.
    #[error("failed to read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An MCAP file is damaged, or not an MCAP file: where (byte offset, and which record,
    /// chunk and record in it) and what is wrong.
    #[error("corrupt MCAP file {path} at byte {offset} ({place}): {reason}")]
    McapCorrupt {
        /// The MCAP file.
        path: PathBuf,
        /// Byte offset of the damaged record (or field) in the file.
        offset: u64,
        /// Which record: `record 37 (chunk 12), its record 45 (message)`.
        place: String,
        /// What is wrong.
        reason: String,
    },
    /// A candump log line does not parse (the reason quotes at most a short excerpt).
    #[error("failed to parse candump log {path} line {line}: {reason}")]
    Candump {
        /// The log file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong with the line.
        reason: String,
    },
    /// The SVG plot could not be drawn.
    #[error("failed to draw plot {path}: {reason}")]
    Plot {
        /// The SVG file.
        path: PathBuf,
        /// The drawing backend's error.
        reason: String,
    },
    /// The writer thread of a [`BackgroundRecording`](crate::BackgroundRecording) could
    /// not start or panicked.
    #[error("the recording writer for {path} failed: {reason}")]
    Thread {
        /// The MCAP file it was writing.
        path: PathBuf,
        /// What happened.
        reason: String,
    },
}
