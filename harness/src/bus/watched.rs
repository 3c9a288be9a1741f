//! The watch on a real-time target: a silent target stops the run the way Ctrl-C does, and
//! the clock reads in whole ticks.

use std::sync::atomic::Ordering;
use std::time::Duration;

use hil_time::{DurationNs, TimeNs};
use transport::{BusStats, Direction, TimedFrame, Transport, TransportError};

use crate::runner::INTERRUPTED;

/// A real-time transport as the runner needs it.
///
/// - It watches the target: after `silence` without a received frame it stops the run the
///   way Ctrl-C does (the runner sends the E-stop, repeats it and finishes the recording),
///   and remembers why, so the suite reports "target silent" (exit 3).
/// - Its clock reads in whole 1 ms ticks, like the firmware's loop and like virtual time:
///   the runner schedules some frames on exact multiples of its periods (the enable step's
///   DriveControl every 20 ms), which a nanosecond clock would never hit. Frames keep
///   their kernel timestamps, clamped to the current tick.
pub struct Watched<T> {
    inner: T,
    silence: DurationNs,
    last_rx: TimeNs,
    silent_ms: Option<u64>,
}

impl<T: Transport> Watched<T> {
    /// Watches `inner`, which has just been heard from.
    pub fn new(inner: T, silence: Duration) -> Self {
        let last_rx = inner.now();
        Self {
            inner,
            silence: DurationNs(u64::try_from(silence.as_nanos()).unwrap_or(u64::MAX)),
            last_rx,
            silent_ms: None,
        }
    }

    /// How long the target had been silent when the watch stopped the run, if it did.
    pub fn silent_ms(&self) -> Option<u64> {
        self.silent_ms
    }
}

/// The clock's resolution.
const TICK_NS: u64 = 1_000_000;

impl<T: Transport> Transport for Watched<T> {
    fn now(&self) -> TimeNs {
        TimeNs(self.inner.now().0 / TICK_NS * TICK_NS)
    }

    fn send(&mut self, frame: &can_protocol::CanFrame) -> Result<(), TransportError> {
        self.inner.send(frame)
    }

    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        let seen = rx.len();
        self.inner.advance(until, rx)?;
        let now = self.now();
        for f in &mut rx[seen..] {
            f.at = f.at.min(now);
        }
        if let Some(last) = rx[seen..]
            .iter()
            .filter(|f| f.dir == Direction::Rx)
            .map(|f| f.at)
            .max()
        {
            self.last_rx = self.last_rx.max(last);
        }
        let quiet = now.since(self.last_rx);
        if self.silent_ms.is_none() && quiet > self.silence {
            self.silent_ms = Some(quiet.0 / 1_000_000);
            INTERRUPTED.store(true, Ordering::Relaxed);
        }
        Ok(())
    }

    fn is_bench(&self) -> bool {
        self.inner.is_bench()
    }

    fn stats(&self) -> BusStats {
        self.inner.stats()
    }

    fn describe(&self) -> String {
        self.inner.describe()
    }

    fn inject(&mut self, change: &twin::injection::FaultChange) -> Result<(), TransportError> {
        self.inner.inject(change)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use transport::inprocess::InProcessBus;

    #[test]
    fn the_watch_passes_injections_and_clears_on() {
        let twin = twin::Twin::new(twin::Config::default(), 1);
        let mut watched = Watched::new(
            InProcessBus::new(twin, DurationNs::from_ms(1)),
            Duration::from_millis(200),
        );
        watched.inject(&twin::Injection::ServoStall.into()).unwrap();
        assert!(watched.inner.twin().plant().faults().servo_stall);
        let clear = twin::injection::Clear::ServoStall;
        watched.inject(&clear.into()).unwrap();
        assert!(!watched.inner.twin().plant().faults().servo_stall);
    }
}
