//! Exit codes, in one place, so CI can tell a broken rig from a broken board.

/// Every scenario passed (or failed exactly as it was expected to).
pub const OK: u8 = 0;
/// A check or step failed: the device under test misbehaved.
pub const CHECK_FAILED: u8 = 1;
/// A scenario file (or the command line) is invalid: nothing was run for it.
pub const INVALID: u8 = 2;
/// The target is unavailable: no interface, bus-off, a board that does not answer.
pub const TARGET_UNAVAILABLE: u8 = 3;
/// What the run leaves behind could not be written (a recording, the JUnit report): the
/// verdicts may be right, but what CI reads is missing or incomplete.
pub const OUTPUT_FAILED: u8 = 4;
/// The harness was interrupted (Ctrl-C); the boards were told to stop.
pub const INTERRUPTED: u8 = 130;
