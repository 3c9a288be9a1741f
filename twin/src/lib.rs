//! The digital twin of the three-finger tendon-driven gripper.
//!
//! # Layout
//! - [`model`]: the pure physics: kinematics, tendon, dynamics, geometry, analyses.
//! - [`boards`]: the controller boards' firmware: state machines, watchdogs, fault detection.
//! - [`Twin`]: model + boards behind one CAN interface (`handle(frame)`, `step(dt)` → frames).
//! - [`injection`]: the faults the twin can show ([`Injection`]) and end
//!   ([`injection::Clear`]), and the control-channel format that carries both to a running
//!   `twin serve`.
//! - `cli` (feature `cli`, on by default, used by the `twin` binary): the `twin` command:
//!   `model` (JSON views of the model) and `serve` (real time on a SocketCAN bus). Users of
//!   the library (the harness, the transports) build it without this feature, so without
//!   clap, SocketCAN or signal handling.
//!
//! Time is [`hil_time`]'s integer nanoseconds. The model, the boards and [`Twin`] never
//! read a clock or touch a socket: the twin is stepped by whoever owns time and the bus —
//! the harness's in-process bus in virtual time, or `twin serve`, which owns a SocketCAN
//! socket and the OS clock.

pub mod boards;
#[cfg(feature = "cli")]
pub mod cli;
mod emulator;
pub mod injection;
pub mod model;

pub use emulator::{Config, FIRMWARE_TICK, Finger, Twin};
pub use injection::{Injection, ScheduledFault};
