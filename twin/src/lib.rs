//! The digital twin of the three-finger tendon-driven gripper.
//!
//! # Layout
//! - [`model`]: the pure physics: kinematics, tendon, dynamics, geometry, analyses.
//! - [`time`]: integer-nanosecond virtual time.
//!
//! Nothing here reads a clock or touches a socket: the twin is stepped by whoever owns
//! time and the bus.

pub mod model;
pub mod time;
