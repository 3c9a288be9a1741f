//! The watch on a real-time target: a silent target or a lost link stops the run the way
//! Ctrl-C does, and the clock reads in whole ticks.

use std::sync::atomic::Ordering;
use std::time::Duration;

use hil_time::{DurationNs, TimeNs};
use transport::{BusStats, Direction, TimedFrame, Transport, TransportError};

use crate::runner::{INTERRUPTED, TickLateness};

/// A real-time transport as the runner needs it.
///
/// - It watches the target: after `silence` without a received frame it stops the run the
///   way Ctrl-C does (the runner sends the E-stop, repeats it and finishes the recording),
///   and remembers why, so the suite reports "target silent" (exit 3).
/// - A network link that is lost ([`TransportError::is_link_lost`]) stops the run the same
///   way, at once: from then on time still passes (the wind-down runs, the recording is
///   finished and complete), frames that cannot go out are counted, and the suite reports
///   the lost link (exit 3). The E-stop goes out where the link still takes it.
/// - Its clock reads in whole 1 ms ticks, like the firmware's loop and like virtual time:
///   the runner schedules some frames on exact multiples of its periods (the enable step's
///   DriveControl every 20 ms), which a nanosecond clock would never hit. Frames keep
///   their kernel timestamps, clamped to the current tick.
///
/// It also times the run's ticks ([`Watched::ticks`]): how long after its deadline each
/// [`Transport::advance`] came back, on the transport's own clock.
pub struct Watched<T> {
    inner: T,
    silence: DurationNs,
    last_rx: TimeNs,
    silent_ms: Option<u64>,
    lost: Option<String>,
    unsent: u64,
    ticks: TickLateness,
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
            lost: None,
            unsent: 0,
            ticks: TickLateness::new(),
        }
    }

    /// How late the ticks came back so far.
    pub fn ticks(&self) -> &TickLateness {
        &self.ticks
    }

    /// How long the target had been silent when the watch stopped the run, if it did.
    pub fn silent_ms(&self) -> Option<u64> {
        self.silent_ms
    }

    /// Why the watch stopped the run, if it did: the link was lost, or the target on
    /// `bus` went silent.
    pub fn gone(&self, bus: impl std::fmt::Display) -> Option<TransportError> {
        if let Some(why) = &self.lost {
            return Some(TransportError::LinkLost {
                why: why.clone(),
                unsent: self.unsent,
            });
        }
        self.silent_ms
            .map(|silent_ms| TransportError::TargetSilent {
                iface: bus.to_string(),
                silent_ms,
            })
    }

    /// A lost link stops the run (once); any other error is the caller's.
    fn on_error(&mut self, e: TransportError) -> Result<(), TransportError> {
        if !e.is_link_lost() {
            return Err(e);
        }
        if self.lost.is_none() {
            self.lost = Some(e.to_string());
            INTERRUPTED.store(true, Ordering::Relaxed);
        }
        Ok(())
    }
}

/// The clock's resolution.
const TICK_NS: u64 = 1_000_000;

impl<T: Transport> Transport for Watched<T> {
    fn now(&self) -> TimeNs {
        TimeNs(self.inner.now().0 / TICK_NS * TICK_NS)
    }

    fn send(&mut self, frame: &can_protocol::CanFrame) -> Result<(), TransportError> {
        self.inner.send(frame).or_else(|e| {
            self.unsent += 1;
            self.on_error(e)
        })
    }

    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        let seen = rx.len();
        if let Err(e) = self.inner.advance(until, rx) {
            self.on_error(e)?;
        }
        self.ticks.record(self.inner.now().since(until));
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

    fn link_problems(&self) -> Option<String> {
        self.inner.link_problems()
    }

    fn inject(&mut self, change: &twin::injection::FaultChange) -> Result<(), TransportError> {
        self.inner.inject(change)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use transport::inprocess::InProcessBus;

    /// A bus whose n-th advance comes back n µs after its deadline.
    struct LateBus {
        now: TimeNs,
        n: u64,
    }

    impl Transport for LateBus {
        fn now(&self) -> TimeNs {
            self.now
        }
        fn send(&mut self, _: &can_protocol::CanFrame) -> Result<(), TransportError> {
            Ok(())
        }
        fn advance(
            &mut self,
            until: TimeNs,
            _: &mut Vec<TimedFrame>,
        ) -> Result<(), TransportError> {
            self.n += 1;
            self.now = until + DurationNs(self.n * 1_000);
            Ok(())
        }
        fn stats(&self) -> BusStats {
            BusStats::default()
        }
        fn describe(&self) -> String {
            "late".into()
        }
        fn inject(&mut self, _: &twin::injection::FaultChange) -> Result<(), TransportError> {
            Err(TransportError::NoTwin {
                target: "late".into(),
            })
        }
    }

    #[test]
    fn each_tick_is_timed_against_its_deadline() {
        let mut watched = Watched::new(
            LateBus {
                now: TimeNs(0),
                n: 0,
            },
            Duration::from_secs(3600),
        );
        assert_eq!(watched.ticks().summary(), None);
        let mut rx = Vec::new();
        for _ in 0..1000 {
            // As the runner does: the next whole tick after the (whole-tick) clock.
            let until = watched.now() + DurationNs::from_ms(1);
            watched.advance(until, &mut rx).unwrap();
        }
        // Lateness 1, 2, …, 1000 µs: by nearest rank, p50 is the 500th, p99 the 990th.
        let s = watched.ticks().summary().unwrap();
        assert_eq!(
            (s.ticks, s.p50_ms, s.p99_ms, s.worst_ms),
            (1000, 0.5, 0.99, 1.0)
        );
        let mut pooled = watched.ticks().clone();
        pooled.add(watched.ticks());
        let p = pooled.summary().unwrap();
        assert_eq!((p.ticks, p.p50_ms, p.worst_ms), (2000, 0.5, 1.0));
        assert_eq!(
            s.to_string(),
            "1000 of 1 ms, late p50 0.500 ms, p99 0.990 ms, worst 1.000 ms"
        );
    }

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
