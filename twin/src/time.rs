//! Virtual time: integer nanoseconds, never accumulated floats.
//!
//! The twin never reads a clock. Whoever steps it owns time: the in-process bus in
//! deterministic virtual time, `twin serve` from the OS clock.

use core::fmt;
use core::ops::{Add, AddAssign, Sub};

/// A point in time, in nanoseconds since the start of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TimeNs(pub u64);

/// A span of time in nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DurationNs(pub u64);

impl DurationNs {
    /// Zero length.
    pub const ZERO: Self = Self(0);

    /// From whole milliseconds.
    pub const fn from_ms(ms: u64) -> Self {
        Self(ms * 1_000_000)
    }

    /// From whole microseconds.
    pub const fn from_us(us: u64) -> Self {
        Self(us * 1_000)
    }

    /// From seconds, rounded to the nearest nanosecond (for configuration input only).
    pub fn from_secs_f64(s: f64) -> Self {
        Self((s * 1e9).round().max(0.0) as u64)
    }

    /// In seconds, for physics.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// In whole milliseconds (truncated).
    pub const fn as_ms(self) -> u64 {
        self.0 / 1_000_000
    }
}

impl TimeNs {
    /// The start of a run.
    pub const ZERO: Self = Self(0);

    /// Time since the start of the run, in seconds, for display and plots.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// Time elapsed since `earlier` (zero if `earlier` is later).
    pub fn since(self, earlier: Self) -> DurationNs {
        DurationNs(self.0.saturating_sub(earlier.0))
    }
}

impl Add<DurationNs> for TimeNs {
    type Output = TimeNs;
    fn add(self, d: DurationNs) -> TimeNs {
        TimeNs(self.0 + d.0)
    }
}

impl AddAssign<DurationNs> for TimeNs {
    fn add_assign(&mut self, d: DurationNs) {
        self.0 += d.0;
    }
}

impl Sub for TimeNs {
    type Output = DurationNs;
    fn sub(self, other: TimeNs) -> DurationNs {
        self.since(other)
    }
}

impl Add for DurationNs {
    type Output = DurationNs;
    fn add(self, o: DurationNs) -> DurationNs {
        DurationNs(self.0 + o.0)
    }
}

fn fmt_ns(ns: u64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    match ns {
        n if n >= 1_000_000_000 => write!(f, "{:.3} s", n as f64 * 1e-9),
        n if n >= 1_000_000 => write!(f, "{:.3} ms", n as f64 * 1e-6),
        n if n >= 1_000 => write!(f, "{:.3} µs", n as f64 * 1e-3),
        n => write!(f, "{n} ns"),
    }
}

impl fmt::Display for TimeNs {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt_ns(self.0, f)
    }
}

impl fmt::Display for DurationNs {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt_ns(self.0, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_picks_the_unit() {
        assert_eq!(DurationNs(1_500_000_000).to_string(), "1.500 s");
        assert_eq!(DurationNs::from_ms(20).to_string(), "20.000 ms");
        assert_eq!(DurationNs(750).to_string(), "750 ns");
    }

    #[test]
    fn a_million_1ms_steps_are_exactly_1000_s() {
        let mut t = TimeNs::ZERO;
        for _ in 0..1_000_000 {
            t += DurationNs::from_ms(1);
        }
        assert_eq!(t, TimeNs(1_000_000_000_000));
    }
}
