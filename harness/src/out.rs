//! Writing to the terminal when it may be gone.
//!
//! `println!` panics when stdout is closed (`harness validate scenarios | head -1` closes
//! it after one line), and so does `eprintln!` on a closed stderr. The harness must never
//! panic for that: a run still has to send its stops, finish its recordings and write its
//! JUnit. [`say!`](crate::say) and [`warn!`](crate::warn) write a line and ignore a write
//! error; [`stdout_closed`] tells a long listing it may stop.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Whether a write to stdout has failed (the reader went away).
pub fn stdout_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
}

/// Writes one line to stdout; a failure is remembered ([`stdout_closed`]), never a panic.
pub fn stdout_line(args: std::fmt::Arguments) {
    let mut out = std::io::stdout().lock();
    if writeln!(out, "{args}").and_then(|()| out.flush()).is_err() {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
    }
}

/// Writes one line to stderr; a failure is ignored (there is nowhere left to say it).
pub fn stderr_line(args: std::fmt::Arguments) {
    let _ = writeln!(std::io::stderr().lock(), "{args}");
}

/// `println!` that survives a closed stdout.
#[macro_export]
macro_rules! say {
    () => {
        $crate::out::stdout_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::out::stdout_line(format_args!($($arg)*))
    };
}

/// `eprint!` that survives a closed stderr (a prompt: no newline, flushed).
#[macro_export]
macro_rules! warn_partial {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut err = std::io::stderr().lock();
        let _ = write!(err, $($arg)*).and_then(|()| err.flush());
    }};
}

/// `eprintln!` that survives a closed stderr.
#[macro_export]
macro_rules! warn {
    ($($arg:tt)*) => {
        $crate::out::stderr_line(format_args!($($arg)*))
    };
}
