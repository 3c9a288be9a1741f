//! Reading the files the harness is handed (scenarios, logs, configurations): only regular
//! files, never more than a stated number of bytes.
//!
//! A path on a command line can name anything: a FIFO (reading blocks until a writer comes),
//! `/dev/zero` or `/dev/urandom` (endless), a directory or a socket. [`read_regular`] looks at
//! the file's metadata first, opens it with `O_NONBLOCK` (so that even a file swapped for a
//! FIFO between the look and the open cannot block the open), checks the opened file again,
//! and reads at most `cap + 1` bytes, so memory stays bounded whatever the file is.
//!
//! The caps in use: [`SCENARIO_MAX_BYTES`] for scenario files. Logs are streamed, so they
//! have no cap: [`open_regular`] only refuses what is not a regular file. It lives in the
//! recorder, the lowest crate that reads logs; the harness reads its scenarios through it.

use std::fmt;
use std::fs::{File, Metadata};
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use nix::fcntl::OFlag;

/// Largest scenario file read, bytes (1 MiB): the shipped scenarios are 1–2 kB, a long bench
/// scenario of a thousand steps about 60 kB.
pub const SCENARIO_MAX_BYTES: u64 = 1 << 20;

/// What a path names, when it is not a regular file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A directory.
    Directory,
    /// A named pipe.
    Fifo,
    /// A character device (`/dev/zero`, a terminal).
    CharDevice,
    /// A block device.
    BlockDevice,
    /// A Unix socket.
    Socket,
    /// Anything else.
    Other,
}

impl FileKind {
    fn of(meta: &Metadata) -> Option<Self> {
        let t = meta.file_type();
        Some(if t.is_file() {
            return None;
        } else if t.is_dir() {
            Self::Directory
        } else if t.is_fifo() {
            Self::Fifo
        } else if t.is_char_device() {
            Self::CharDevice
        } else if t.is_block_device() {
            Self::BlockDevice
        } else if t.is_socket() {
            Self::Socket
        } else {
            Self::Other
        })
    }

    /// The kind in words, with an article: "a directory".
    pub const fn describe(self) -> &'static str {
        match self {
            Self::Directory => "a directory",
            Self::Fifo => "a named pipe (FIFO)",
            Self::CharDevice => "a character device",
            Self::BlockDevice => "a block device",
            Self::Socket => "a socket",
            Self::Other => "not a regular file",
        }
    }
}

/// Why a file was not read.
#[derive(Debug)]
pub enum FileError {
    /// It could not be looked at, opened or read.
    Io {
        /// The path as given.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// It is not a regular file.
    NotRegular {
        /// The path as given.
        path: PathBuf,
        /// What it is.
        kind: FileKind,
    },
    /// It holds more than the cap.
    TooLarge {
        /// The path as given.
        path: PathBuf,
        /// Its size in bytes as far as known: the metadata's, or `cap + 1` when reading
        /// found more than the cap.
        size: u64,
        /// The cap, bytes.
        limit: u64,
    },
}

impl FileError {
    /// The path as given.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. } | Self::NotRegular { path, .. } | Self::TooLarge { path, .. } => {
                path
            }
        }
    }

    /// What is wrong, without the path: "is a named pipe (FIFO), not a regular file".
    pub fn reason(&self) -> String {
        match self {
            Self::Io { source, .. } => format!("cannot be read: {source}"),
            Self::NotRegular { kind, .. } => {
                format!("is {}, not a regular file", kind.describe())
            }
            Self::TooLarge { size, limit, .. } => {
                format!("is too large: {size} bytes, limit {limit} bytes")
            }
        }
    }
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.path().display(), self.reason())
    }
}

impl std::error::Error for FileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Opens `path` for reading if it is a regular file (symbolic links followed), without
/// blocking on what is not. For readers that stream (logs), with their own bound.
pub fn open_regular(path: &Path) -> Result<File, FileError> {
    let io = |source| FileError::Io {
        path: path.to_owned(),
        source,
    };
    let not_regular = |meta: &Metadata| {
        FileKind::of(meta).map(|kind| FileError::NotRegular {
            path: path.to_owned(),
            kind,
        })
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if let Some(e) = not_regular(&meta) {
        return Err(e);
    }
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags((OFlag::O_NONBLOCK | OFlag::O_NOCTTY).bits())
        .open(path)
        .map_err(io)?;
    // The path may name something else by now: what counts is what was opened.
    let meta = file.metadata().map_err(io)?;
    match not_regular(&meta) {
        Some(e) => Err(e),
        None => Ok(file),
    }
}

/// The bytes of the regular file at `path`, at most `cap` of them.
pub fn read_regular(path: &Path, cap: u64) -> Result<Vec<u8>, FileError> {
    let file = open_regular(path)?;
    let too_large = |size| FileError::TooLarge {
        path: path.to_owned(),
        size,
        limit: cap,
    };
    let size = file
        .metadata()
        .map_err(|source| FileError::Io {
            path: path.to_owned(),
            source,
        })?
        .len();
    if size > cap {
        return Err(too_large(size));
    }
    // The metadata can be stale or zero (`/proc`): read at most one byte past the cap.
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(cap.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|source| FileError::Io {
            path: path.to_owned(),
            source,
        })?;
    if bytes.len() as u64 > cap {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("harness-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir.join(name)
    }

    #[test]
    fn a_regular_file_is_read_up_to_its_cap() {
        let p = temp("small.txt");
        std::fs::write(&p, b"0123456789").expect("write");
        assert_eq!(read_regular(&p, 10).expect("fits"), b"0123456789");
        let e = read_regular(&p, 9).expect_err("too large");
        assert!(
            matches!(
                e,
                FileError::TooLarge {
                    size: 10,
                    limit: 9,
                    ..
                }
            ),
            "{e}"
        );
        assert!(
            e.to_string()
                .ends_with("is too large: 10 bytes, limit 9 bytes")
        );
    }

    #[test]
    fn directories_and_devices_are_refused_at_once() {
        let e = read_regular(&std::env::temp_dir(), 10).expect_err("a directory");
        assert!(matches!(
            e,
            FileError::NotRegular {
                kind: FileKind::Directory,
                ..
            }
        ));
        let e = read_regular(Path::new("/dev/zero"), 10).expect_err("a device");
        assert!(matches!(
            e,
            FileError::NotRegular {
                kind: FileKind::CharDevice,
                ..
            }
        ));
        assert!(e.to_string().contains("character device"), "{e}");
    }

    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let p = temp("fifo.yaml");
        let _ = std::fs::remove_file(&p);
        nix::unistd::mkfifo(&p, nix::sys::stat::Mode::S_IRWXU).expect("mkfifo");
        let e = read_regular(&p, 10).expect_err("a fifo");
        assert!(matches!(
            e,
            FileError::NotRegular {
                kind: FileKind::Fifo,
                ..
            }
        ));
        let _ = std::fs::remove_file(&p);
    }

    #[test]
    fn a_missing_file_is_an_io_error() {
        let e = read_regular(Path::new("no/such/file"), 10).expect_err("missing");
        assert!(matches!(e, FileError::Io { .. }));
        assert!(
            e.to_string().starts_with("no/such/file cannot be read"),
            "{e}"
        );
    }
}
