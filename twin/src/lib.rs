//! The digital twin of the three-finger tendon-driven gripper.
//!
//! # Layout
//! - [`model`]: the pure physics: kinematics, tendon, dynamics, geometry, analyses.
//! - [`time`]: integer-nanosecond virtual time.
//! - [`boards`]: the controller boards' firmware: state machines, watchdogs, fault detection.
//! - [`Twin`]: model + boards behind one CAN interface (`handle(frame)`, `step(dt)` → frames).
//!
//! Nothing here reads a clock or touches a socket: the twin is stepped by whoever owns
//! time and the bus.

pub mod boards;
pub mod cli;
mod emulator;
pub mod model;
pub mod time;

pub use emulator::{Config, Finger, Injection, ScheduledFault, Twin};
