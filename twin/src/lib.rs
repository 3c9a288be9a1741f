//! The digital twin of the three-finger tendon-driven gripper.
//!
//! # Layout
//! - [`model`]: the pure physics: kinematics, tendon, dynamics, geometry, analyses.
//! - [`time`]: integer-nanosecond virtual time.
//! - [`boards`]: the controller boards' firmware: state machines, watchdogs, fault detection.
//! - [`Twin`]: model + boards behind one CAN interface (`handle(frame)`, `step(dt)` → frames).
//! - [`cli`]: the `twin` command: `model` (JSON views of the model) and `serve` (real time).
//!
//! The model, the boards and [`Twin`] never read a clock or touch a socket: the twin is
//! stepped by whoever owns time and the bus — the harness's in-process bus in virtual
//! time, or [`cli`]'s `twin serve`, which owns a SocketCAN socket and the OS clock.

pub mod boards;
pub mod cli;
mod emulator;
pub mod model;
pub mod time;

pub use emulator::{Config, Finger, Injection, ScheduledFault, Twin};
