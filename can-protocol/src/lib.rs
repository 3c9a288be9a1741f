#![no_std]
//! The CAN protocol of the effector's controller boards.
//!
//! `effector.dbc` (next to this crate's `Cargo.toml`) is the single source of truth: the
//! build script generates [`messages`] (one typed struct per message, by `dbc-codegen`),
//! [`catalog`] (a static description of every message and signal) and [`vocab`] (typed
//! value tables and builders) from it, so the code cannot drift from the DBC. Everything
//! here is `#![no_std]`, allocation-free and I/O-free, so controller firmware can share it
//! with the twin and the harness.
//!
//! # Layout
//! - [`messages`]: generated typed messages and the [`messages::Messages`] dispatcher.
//! - [`vocab`]: the DBC's named value tables as enums ([`vocab::FaultCode`],
//!   [`vocab::BoardState`], …, all [`vocab::ValueTable`]) and one struct of physical values
//!   per message ([`vocab::ServoStatusValues`], …) that builds it, range-checked or
//!   saturating: a renamed signal or value is a compile error, not a run-time one.
//! - [`catalog`]: message/signal specs by ID and name, generic signal decoding, bus load.
//! - [`e2e`]: end-to-end protection: rolling counter and CRC-8, freshness tracking.
//! - [`codec`]: whole frames: [`codec::encode`] seals a message into any
//!   [`embedded_can::Frame`]; [`codec::decode`] checks and decodes one.
//! - [`CanFrame`]: a small `Copy` frame type for hosts and tests.
//!
//! # Protocol
//! Classic CAN 2.0A (11-bit IDs), 500 kbit/s, 8-byte payloads, Intel byte order. Every
//! frame carries a 4-bit rolling counter in byte 6 (bits 48..51) and a CRC-8 SAE J1850 in
//! byte 7 computed over the two big-endian ID bytes and data bytes 0..6, so a stale,
//! repeated, corrupted or mis-addressed frame is detected by the receiver.
//!
#![doc = include_str!(concat!(env!("OUT_DIR"), "/message_table.md"))]

pub mod catalog;
pub mod codec;
pub mod e2e;
mod frame;
pub mod vocab;

pub use codec::{DecodeError, EncodeError, decode, encode};
pub use frame::CanFrame;

/// Typed messages generated from `effector.dbc` by `dbc-codegen`.
///
/// Signal names carry their unit (`target_stroke_mm`, `speed_limit_deg_s`); setters
/// reject values outside the DBC range. Counter and CRC are plain signals here:
/// [`codec::encode`] fills them in.
#[allow(
    missing_docs,
    unused_imports,
    clippy::all,
    reason = "generated code: its docs come from the DBC comments"
)]
pub mod messages {
    include!(concat!(env!("OUT_DIR"), "/messages.rs"));
}

mod dispatch {
    use crate::messages::Messages;
    include!(concat!(env!("OUT_DIR"), "/dispatch.rs"));
}
