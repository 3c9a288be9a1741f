//! The protocol's vocabulary, generated from `effector.dbc`: what code that sends or reads
//! the bus names, checked by the compiler instead of at run time.
//!
//! - One enum per named value table (`VAL_TABLE_`) of the DBC: [`FaultCode`],
//!   [`BoardState`], [`MasterState`], [`DriveRequest`], [`EStopSource`], [`EStopActive`],
//!   each a [`ValueTable`]. Every signal with value descriptions uses exactly one of them
//!   (the build fails otherwise); [`crate::catalog::SignalSpec::table`] says which.
//! - One struct of physical values per message, `<Message>Values` ([`ServoStatusValues`],
//!   [`GearCommandValues`], …): a field per signal but the counter and the CRC, named as
//!   the signal in snake case with its unit (`stroke_mm`, `speed_limit_deg_s`), typed as
//!   its table's enum, `bool` for a 1-bit signal without a table, `f64` otherwise. A
//!   renamed signal renames the field, so code using the old name no longer compiles.
//!   Each builds its message range-checked ([`MessageValues::build`]) or saturating
//!   ([`MessageValues::build_saturating`]), through the same code as [`crate::codec::build`],
//!   so the frames are the same bytes.
//!
//! ```
//! use can_protocol::messages::Messages;
//! use can_protocol::vocab::{BoardState, FaultCode, ServoFaultValues, ServoStatusValues, ValueTable};
//! use can_protocol::{CanFrame, decode, encode};
//!
//! let status = ServoStatusValues {
//!     stroke_mm: 4.2,
//!     speed_mm_s: -1.5,
//!     current_a: 0.8,
//!     fault_stall: false,
//!     fault_overcurrent: false,
//!     fault_watchdog: false,
//!     fault_command: false,
//!     fault_tendon: true,
//!     fault_e_stop: false,
//!     state: BoardState::Fault,
//! };
//! let frame: CanFrame = encode(&status.build()?, 3)?;
//! assert_eq!(decode(&frame)?.message.signal("State"), Some(3.0));
//!
//! let fault = ServoFaultValues { code: FaultCode::TendonBreak, active: true }.build()?;
//! let frame: CanFrame = encode(&fault, 0)?;
//! let Messages::ServoFault(received) = decode(&frame)?.message else { unreachable!() };
//! let code = FaultCode::from_raw(received.code_raw_val());
//! assert_eq!(code, Some(FaultCode::TendonBreak));
//! assert_eq!(code.map(FaultCode::name), Some("TendonBreak"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::catalog::{MESSAGES, MessageSpec, OutOfRange};
use crate::codec;
use crate::messages::Messages;

/// A named value table of the DBC as a Rust enum (`#[repr(u8)]`, discriminant = raw value).
///
/// Raw values are `u8`: the build script refuses a table value outside `0..=255` and a
/// table signal wider than 8 bits, and `u8` is what the typed messages' `*_raw_val`
/// getters of such signals return, so `FaultCode::from_raw(fault.code_raw_val())` needs no
/// cast.
pub trait ValueTable:
    Copy + Eq + Ord + core::hash::Hash + core::fmt::Debug + core::fmt::Display + 'static
{
    /// The table's name in the DBC (`VAL_TABLE_ FaultCode …`): `"FaultCode"`.
    const TABLE: &'static str;
    /// Every named value, in raw order.
    const ALL: &'static [Self];
    /// Their names, in the same order (for "expected one of …" messages).
    const NAMES: &'static [&'static str];

    /// The raw value on the bus.
    fn raw(self) -> u8;

    /// The value with this raw value, if the DBC names it.
    fn from_raw(raw: u8) -> Option<Self>;

    /// The DBC's name of the value, e.g. `"CommandInvalid"`.
    fn name(self) -> &'static str;

    /// The value with this DBC name (exact, case-sensitive).
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|v| v.name() == name)
    }
}

/// The physical values of one message (all its signals but the counter and the CRC): the
/// generated `<Message>Values` structs. Their inherent `build` and `build_saturating` call
/// the methods here, so callers need not import this trait; generic code can use it.
pub trait MessageValues {
    /// The message's index in [`crate::catalog::MESSAGES`].
    const INDEX: usize;

    /// The physical value of signal `signal` (an index into the spec's signals); `None`
    /// for the counter, the CRC and past the end, which stay 0.
    fn physical(&self, signal: usize) -> Option<f64>;

    /// The message's entry in [`crate::catalog::MESSAGES`].
    fn spec() -> &'static MessageSpec {
        &MESSAGES[Self::INDEX]
    }

    /// The message with these values, each checked against its DBC range (half a step of
    /// slack) and rounded half away from zero, exactly as [`codec::build`] does; counter
    /// and CRC are 0 until [`crate::encode`] seals it. A NaN is out of range.
    fn build(&self) -> Result<Messages, OutOfRange> {
        codec::build_indexed(Self::spec(), |i, _| self.physical(i))
    }

    /// The message with these values, each first clamped into its DBC range
    /// ([`crate::catalog::SignalSpec::saturate`]: a NaN becomes the value nearest 0 in the
    /// range), then as [`MessageValues::build`]: what `codec::build` gives for the clamped
    /// values. It never panics: every clamped value lies inside its range, so it builds.
    fn build_saturating(&self) -> Messages {
        codec::build_indexed(Self::spec(), |i, s| self.physical(i).map(|v| s.saturate(v)))
            .expect("a value inside its DBC range always builds")
    }
}

include!(concat!(env!("OUT_DIR"), "/vocab.rs"));
