//! Whole frames: sealing messages into frames and checking frames into messages.

use embedded_can::{Frame, Id, StandardId};

use crate::catalog::{MessageSpec, OutOfRange, SignalSpec};
use crate::e2e::{self, CrcMismatch};
use crate::messages::{CanError, Messages};

/// Why a frame could not be decoded. Every input gives either a message or one of these.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeError {
    /// A 29-bit identifier: the protocol only uses 11-bit IDs.
    ExtendedId(u32),
    /// A remote (RTR) frame: the protocol never requests data.
    RemoteFrame(u16),
    /// An 11-bit ID the DBC does not define.
    UnknownId(u16),
    /// A payload that is not 8 bytes long.
    Length {
        /// The frame's ID.
        id: u16,
        /// Its data length.
        dlc: u8,
    },
    /// The CRC does not match: corrupted, or sent under the wrong ID.
    Crc {
        /// The frame's ID.
        id: u16,
        /// CRC computed and carried.
        mismatch: CrcMismatch,
    },
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::ExtendedId(id) => write!(f, "extended id {id:#010x} is not part of the protocol"),
            Self::RemoteFrame(id) => write!(f, "remote frame for id {id:#05x}"),
            Self::UnknownId(id) => write!(f, "id {id:#05x} is not in effector.dbc"),
            Self::Length { id, dlc } => write!(f, "id {id:#05x} carries {dlc} bytes, expected 8"),
            Self::Crc { id, mismatch } => write!(
                f,
                "crc mismatch on id {id:#05x}: computed {:#04x}, frame carries {:#04x}",
                mismatch.expected, mismatch.actual
            ),
        }
    }
}

impl core::error::Error for DecodeError {}

/// A message could not be put into a frame of the requested type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncodeError {
    /// The message's ID.
    pub id: u16,
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "frame type refused an 8-byte frame with id {:#05x}",
            self.id
        )
    }
}

impl core::error::Error for EncodeError {}

/// A checked, decoded frame.
#[derive(Debug, Clone)]
pub struct Decoded {
    /// The typed message.
    pub message: Messages,
    /// Its rolling counter, for freshness tracking ([`e2e::Freshness`]).
    pub counter: u8,
}

/// Seals `message` with `counter` and its CRC into a frame of any `embedded-can` type.
pub fn encode<F: Frame>(message: &Messages, counter: u8) -> Result<F, EncodeError> {
    let id = message.id();
    let mut data = *message.raw();
    e2e::seal(id, &mut data, counter);
    let sid = StandardId::new(id).ok_or(EncodeError { id })?;
    F::new(sid, &data).ok_or(EncodeError { id })
}

/// Checks and decodes any `embedded-can` frame: ID, length, CRC, then the signals.
pub fn decode(frame: &impl Frame) -> Result<Decoded, DecodeError> {
    let id = match frame.id() {
        Id::Standard(s) => s.as_raw(),
        Id::Extended(e) => return Err(DecodeError::ExtendedId(e.as_raw())),
    };
    if frame.is_remote_frame() {
        return Err(DecodeError::RemoteFrame(id));
    }
    if crate::catalog::message(id).is_none() {
        return Err(DecodeError::UnknownId(id));
    }
    let data: &[u8; 8] = frame.data().try_into().map_err(|_| DecodeError::Length {
        id,
        dlc: frame.dlc() as u8,
    })?;
    e2e::check_crc(id, data).map_err(|mismatch| DecodeError::Crc { id, mismatch })?;
    let message = Messages::from_can_message(frame.id(), data).map_err(|e| match e {
        CanError::InvalidPayloadSize => DecodeError::Length { id, dlc: 8 },
        _ => DecodeError::UnknownId(id),
    })?;
    Ok(Decoded {
        message,
        counter: e2e::counter(data),
    })
}

impl Messages {
    /// Every signal with its physical value, in DBC order.
    pub fn signals(&self) -> impl Iterator<Item = (&'static SignalSpec, f64)> + '_ {
        let spec = self.spec();
        spec.signals
            .iter()
            .enumerate()
            .filter_map(move |(i, s)| self.raw_signal(i).map(|raw| (s, s.physical(raw))))
    }

    /// The physical value of the signal called `name`.
    pub fn signal(&self, name: &str) -> Option<f64> {
        self.signals().find(|(s, _)| s.name == name).map(|(_, v)| v)
    }
}

/// Builds a message from physical values by signal name, e.g. from a scenario file or a
/// foreign tool. Signals `values` returns `None` for are zero; counter and CRC are
/// filled in later by [`encode`].
pub fn build(
    spec: &MessageSpec,
    mut values: impl FnMut(&SignalSpec) -> Option<f64>,
) -> Result<Messages, OutOfRange> {
    build_indexed(spec, |_, s| values(s))
}

/// [`build`] with each signal's index in `spec.signals` too: the one place physical
/// values become raw ones, for [`build`] and the typed builders of [`crate::vocab`].
pub(crate) fn build_indexed(
    spec: &MessageSpec,
    mut values: impl FnMut(usize, &SignalSpec) -> Option<f64>,
) -> Result<Messages, OutOfRange> {
    let sid = StandardId::new(spec.id).ok_or(OutOfRange {
        signal: spec.name,
        value: f64::from(spec.id),
    })?;
    let mut message =
        Messages::from_can_message(Id::Standard(sid), &[0; 8]).map_err(|_| OutOfRange {
            signal: spec.name,
            value: f64::from(spec.id),
        })?;
    for (i, s) in spec.signals.iter().enumerate() {
        if let Some(v) = values(i, s) {
            let raw = s.raw_from_physical(v)?;
            message.set_raw_signal(i, raw);
        }
    }
    Ok(message)
}
