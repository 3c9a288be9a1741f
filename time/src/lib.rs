//! Time on a run's clock: integer nanoseconds, never accumulated floats.
//!
//! The ground floor of the workspace: the twin, the transports, the recorder and the
//! harness all count time in these two types. Nothing here reads a clock. Whoever owns
//! time says what it is: the in-process bus in deterministic virtual time, `twin serve`
//! and the SocketCAN transport from the OS's monotonic clock.
//!
//! Conversions from the outside world are checked: [`DurationNs::try_from_secs_f64`]
//! refuses NaN, infinities, negative and overflowing seconds, and
//! `DurationNs::try_from(std::time::Duration)` refuses spans beyond `u64` nanoseconds
//! (584 years). `#![no_std]`, so controller firmware could share it.
#![no_std]

use core::fmt;
use core::ops::{Add, AddAssign, Sub};
use core::time::Duration;

/// A point in time, in nanoseconds since the start of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TimeNs(pub u64);

/// A span of time in nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DurationNs(pub u64);

/// Seconds or a [`Duration`] that no [`DurationNs`] can hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeError {
    /// NaN or ±infinity.
    NotFinite(f64),
    /// Below zero: time spans are never negative.
    Negative(f64),
    /// More than `u64::MAX` nanoseconds (about 584 years).
    TooLong,
}

impl fmt::Display for TimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite(s) => write!(f, "{s} is not a finite number of seconds"),
            Self::Negative(s) => write!(f, "{s} s is negative; a time span is never negative"),
            Self::TooLong => write!(f, "longer than {} s", u64::MAX / 1_000_000_000),
        }
    }
}

impl core::error::Error for TimeError {}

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

    /// From seconds, rounded to the nearest nanosecond, negative and NaN as zero and
    /// beyond `u64` saturated (for values already validated; outside input goes through
    /// [`DurationNs::try_from_secs_f64`]).
    pub fn from_secs_f64(s: f64) -> Self {
        Self(round_ns((s * 1e9).max(0.0)))
    }

    /// From seconds, rounded to the nearest nanosecond; NaN, ±inf, negative and
    /// overflowing values are errors.
    pub fn try_from_secs_f64(s: f64) -> Result<Self, TimeError> {
        if !s.is_finite() {
            return Err(TimeError::NotFinite(s));
        }
        if s < 0.0 {
            return Err(TimeError::Negative(s));
        }
        let ns = s * 1e9;
        // u64::MAX as f64 rounds up to 2^64, which does not fit: compare with `>=`.
        if ns >= u64::MAX as f64 {
            return Err(TimeError::TooLong);
        }
        Ok(Self(round_ns(ns)))
    }

    /// In seconds, for physics.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// In whole milliseconds (truncated).
    pub const fn as_ms(self) -> u64 {
        self.0 / 1_000_000
    }

    /// The sum, or `None` on overflow.
    pub const fn checked_add(self, other: Self) -> Option<Self> {
        match self.0.checked_add(other.0) {
            Some(ns) => Some(Self(ns)),
            None => None,
        }
    }
}

/// `ns` (≥ 0, or NaN) rounded half away from zero, as `f64::round` would (not in `core`);
/// NaN becomes 0 and values past `u64` saturate, as `as` casts do.
fn round_ns(ns: f64) -> u64 {
    let whole = ns as u64;
    // Exact below 2^53 ns (104 days); above that every f64 is already whole.
    if ns - whole as f64 >= 0.5 {
        whole.saturating_add(1)
    } else {
        whole
    }
}

impl TryFrom<Duration> for DurationNs {
    type Error = TimeError;
    fn try_from(d: Duration) -> Result<Self, TimeError> {
        u64::try_from(d.as_nanos())
            .map(Self)
            .map_err(|_| TimeError::TooLong)
    }
}

impl From<DurationNs> for Duration {
    fn from(d: DurationNs) -> Duration {
        Duration::from_nanos(d.0)
    }
}

impl TimeNs {
    /// The start of a run.
    pub const ZERO: Self = Self(0);

    /// The point `d` after the start of the run.
    pub const fn at(d: DurationNs) -> Self {
        Self(d.0)
    }

    /// Time since the start of the run.
    pub const fn since_start(self) -> DurationNs {
        DurationNs(self.0)
    }

    /// Time since the start of the run, in seconds, for display and plots.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// Time elapsed since `earlier` (zero if `earlier` is later).
    pub fn since(self, earlier: Self) -> DurationNs {
        DurationNs(self.0.saturating_sub(earlier.0))
    }

    /// The point `d` later, or `None` past the end of the clock.
    pub const fn checked_add(self, d: DurationNs) -> Option<Self> {
        match self.0.checked_add(d.0) {
            Some(ns) => Some(Self(ns)),
            None => None,
        }
    }

    /// The point `d` later, saturating at the end of the clock.
    pub const fn saturating_add(self, d: DurationNs) -> Self {
        Self(self.0.saturating_add(d.0))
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

impl core::iter::Sum for DurationNs {
    fn sum<I: Iterator<Item = DurationNs>>(iter: I) -> DurationNs {
        iter.fold(DurationNs::ZERO, |a, b| a + b)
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
    extern crate std;
    use std::string::ToString;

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

    #[test]
    fn seconds_from_outside_are_checked() {
        assert_eq!(
            DurationNs::try_from_secs_f64(1.5),
            Ok(DurationNs(1_500_000_000))
        );
        assert_eq!(DurationNs::try_from_secs_f64(0.0), Ok(DurationNs::ZERO));
        assert!(matches!(
            DurationNs::try_from_secs_f64(f64::NAN),
            Err(TimeError::NotFinite(_))
        ));
        assert!(matches!(
            DurationNs::try_from_secs_f64(f64::INFINITY),
            Err(TimeError::NotFinite(_))
        ));
        assert_eq!(
            DurationNs::try_from_secs_f64(-0.001),
            Err(TimeError::Negative(-0.001))
        );
        // 2^64 ns is 18 446 744 073.7 s: just past the end.
        assert_eq!(
            DurationNs::try_from_secs_f64(18_446_744_074.0),
            Err(TimeError::TooLong)
        );
        assert!(DurationNs::try_from_secs_f64(18_446_744_073.0).is_ok());
    }

    #[test]
    fn rounding_is_half_away_from_zero_as_before() {
        for s in [
            0.0,
            0.35,
            1.5,
            2.0000000005,
            0.0000000015,
            3600.0,
            1e-10,
            0.49e-9,
        ] {
            let expected = (s * 1e9_f64).round() as u64;
            assert_eq!(DurationNs::from_secs_f64(s).0, expected, "{s}");
            assert_eq!(DurationNs::try_from_secs_f64(s).unwrap().0, expected, "{s}");
        }
        assert_eq!(DurationNs::from_secs_f64(-1.0), DurationNs::ZERO);
        assert_eq!(DurationNs::from_secs_f64(f64::NAN), DurationNs::ZERO);
    }

    #[test]
    fn std_durations_convert_both_ways() {
        let d = Duration::from_micros(1_234_567);
        let ns = DurationNs::try_from(d).unwrap();
        assert_eq!(ns, DurationNs(1_234_567_000));
        assert_eq!(Duration::from(ns), d);
        assert_eq!(
            DurationNs::try_from(Duration::from_secs(u64::MAX)),
            Err(TimeError::TooLong)
        );
    }

    #[test]
    fn additions_that_would_wrap_are_caught() {
        assert_eq!(TimeNs(u64::MAX).checked_add(DurationNs(1)), None);
        assert_eq!(
            TimeNs(u64::MAX - 1).saturating_add(DurationNs(5)),
            TimeNs(u64::MAX)
        );
        assert_eq!(DurationNs(u64::MAX).checked_add(DurationNs(1)), None);
        assert_eq!(TimeNs(5).since(TimeNs(9)), DurationNs::ZERO);
    }
}
