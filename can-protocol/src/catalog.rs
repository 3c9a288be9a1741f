//! A static description of every message and signal, generated from `effector.dbc`.
//!
//! The typed structs in [`crate::messages`] are what controller code uses; this catalog
//! is for code that handles signals by name: recorders, bus-health checks, docs.

/// One message of the DBC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MessageSpec {
    /// 11-bit CAN ID.
    pub id: u16,
    /// Name in the DBC.
    pub name: &'static str,
    /// Transmitting node.
    pub sender: &'static str,
    /// Payload length in bytes.
    pub dlc: u8,
    /// `GenMsgCycleTime`; 0 for event messages.
    pub cycle_time_ms: u32,
    /// DBC comment.
    pub comment: &'static str,
    /// Its signals, in DBC order.
    pub signals: &'static [SignalSpec],
}

/// One signal of a message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalSpec {
    /// Name in the DBC (unit suffix included, e.g. `TargetStroke_mm`).
    pub name: &'static str,
    /// Start bit (Intel byte order, LSB first).
    pub start_bit: u8,
    /// Width in bits.
    pub size_bits: u8,
    /// Two's-complement signed.
    pub signed: bool,
    /// physical = raw · factor + offset.
    pub factor: f64,
    /// physical = raw · factor + offset.
    pub offset: f64,
    /// Smallest valid physical value.
    pub min: f64,
    /// Largest valid physical value.
    pub max: f64,
    /// Unit of the physical value.
    pub unit: &'static str,
    /// DBC comment.
    pub comment: &'static str,
    /// Value table: raw value and its name.
    pub values: &'static [(i64, &'static str)],
    /// The named value table (`VAL_TABLE_`) `values` is, e.g. `Some("FaultCode")`: the
    /// [`crate::vocab`] enum of that name ([`crate::vocab::ValueTable::TABLE`]).
    pub table: Option<&'static str>,
}

include!(concat!(env!("OUT_DIR"), "/catalog.rs"));

/// The message with this ID.
pub fn message(id: u16) -> Option<&'static MessageSpec> {
    MESSAGES.iter().find(|m| m.id == id)
}

/// The message with this name.
pub fn message_by_name(name: &str) -> Option<&'static MessageSpec> {
    MESSAGES.iter().find(|m| m.name == name)
}

impl MessageSpec {
    /// The signal with this name.
    pub fn signal(&self, name: &str) -> Option<&'static SignalSpec> {
        self.signals.iter().find(|s| s.name == name)
    }

    /// Whether the DBC gives this message a cycle time.
    pub fn is_cyclic(&self) -> bool {
        self.cycle_time_ms > 0
    }

    /// Bits on the wire for this frame with worst-case bit stuffing (Davis et al., 2007:
    /// 47 overhead bits, 8 per byte, and one stuff bit per 4 of the 34 + 8n stuffable bits).
    pub fn worst_case_bits(&self) -> u32 {
        let n = u32::from(self.dlc);
        47 + 8 * n + (34 + 8 * n - 1) / 4
    }
}

/// A physical value outside a signal's DBC range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfRange {
    /// The signal.
    pub signal: &'static str,
    /// The value asked for.
    pub value: f64,
}

impl core::fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} = {} is outside its DBC range",
            self.signal, self.value
        )
    }
}

impl core::error::Error for OutOfRange {}

impl SignalSpec {
    /// The physical value of a raw value (`raw · factor + offset`).
    pub fn physical(&self, raw: i64) -> f64 {
        raw as f64 * self.factor + self.offset
    }

    /// The raw value nearest to a physical value, if that lies inside the DBC range.
    pub fn raw_from_physical(&self, value: f64) -> Result<i64, OutOfRange> {
        // Half a step of slack so that a value printed from this signal reads back.
        let slack = self.factor.abs() / 2.0;
        if !(value >= self.min - slack && value <= self.max + slack) {
            return Err(OutOfRange {
                signal: self.name,
                value,
            });
        }
        let raw = libm_round((value - self.offset) / self.factor);
        let (lo, hi) = self.raw_bounds();
        Ok((raw as i64).clamp(lo, hi))
    }

    /// `value` clamped into the DBC range `[min, max]`, as an ADC saturates; NaN becomes
    /// the value nearest 0 in the range (as Rust's saturating `as` casts make NaN 0).
    pub fn saturate(&self, value: f64) -> f64 {
        let value = if value.is_nan() { 0.0 } else { value };
        value.clamp(self.min, self.max)
    }

    /// Smallest and largest raw value the bit field holds.
    pub fn raw_bounds(&self) -> (i64, i64) {
        let size = u32::from(self.size_bits);
        if self.signed {
            (-(1i64 << (size - 1)), (1i64 << (size - 1)) - 1)
        } else {
            (0, ((1u64 << size) - 1) as i64)
        }
    }

    /// The value-table name of a raw value, if the DBC names it.
    pub fn value_name(&self, raw: i64) -> Option<&'static str> {
        self.values.iter().find(|(v, _)| *v == raw).map(|(_, n)| *n)
    }
}

/// Round half away from zero without `std` (the raw values fit in 32 bits).
fn libm_round(x: f64) -> f64 {
    let t = x as i64 as f64;
    let frac = x - t;
    if frac >= 0.5 {
        t + 1.0
    } else if frac <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// Fraction of the bus taken by the cyclic traffic of the DBC at [`BITRATE_BIT_S`], with
/// worst-case bit stuffing.
pub fn cyclic_bus_load() -> f64 {
    let bits_per_s: f64 = MESSAGES
        .iter()
        .filter(|m| m.is_cyclic())
        .map(|m| f64::from(m.worst_case_bits()) * 1000.0 / f64::from(m.cycle_time_ms))
        .sum();
    bits_per_s / f64::from(BITRATE_BIT_S)
}
