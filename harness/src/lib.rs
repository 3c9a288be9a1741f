//! The hardware-in-the-loop harness: plays YAML scenarios against the digital twin (or real
//! boards) over CAN, checks what the bus shows, records and reports like a test runner.
//!
//! # Layout
//! - [`scenario`]: scenario files — raw serde types, the validated model, loading, discovery
//!   and the JSON Schema for editors.
//! - [`runner`]: one scenario against one [`transport::Transport`]: master protocol, steps, abort.
//! - [`observe`], [`checks`], [`kin`]: measured state, the whole-run checks, kinematics bridge.
//! - [`suite`], [`report`], [`cli`], [`exit`]: many scenarios, terminal and JUnit output, CLI.
//! - [`bus`], [`compare`]: scenarios on a real SocketCAN bus, and checking its candump log.
//! - [`files`]: reading only regular files, with a size cap.
#![deny(missing_docs)]

pub mod bus;
pub mod checks;
pub mod cli;
pub mod compare;
pub mod conform;
pub mod exit;
pub mod frame_path;
pub mod kin;
pub mod live;
pub mod observe;
pub mod offline;
pub mod out;
pub mod record;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod suite;
pub mod sweep;
pub mod traces;
