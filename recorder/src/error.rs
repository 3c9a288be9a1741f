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
    /// A file could not be read.
    #[error("failed to read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file is not an MCAP file at all (bad magic), or a message in it is malformed.
    #[error("failed to read MCAP file {path}: {reason}")]
    McapRead {
        /// The MCAP file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A candump log line does not parse.
    #[error("failed to parse candump log {path} line {line}: {reason}")]
    Candump {
        /// The log file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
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
