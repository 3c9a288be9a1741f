//! The twin in the same process, in deterministic virtual time.

use can_protocol::CanFrame;
use hil_time::{DurationNs, TimeNs};
use twin::Twin;
use twin::injection::FaultChange;

use crate::{BusStats, Direction, TimedFrame, Transport, TransportError};

/// An in-process CAN bus with the twin as its only other node.
///
/// Frames sent by the harness reach the twin at the current virtual time; the twin is
/// stepped in fixed ticks and its frames are stamped with the tick's end time. Nothing
/// here reads a clock: runs are reproducible bit for bit.
#[derive(Debug)]
pub struct InProcessBus {
    twin: Twin,
    tick: DurationNs,
}

impl InProcessBus {
    /// The twin on the other end: its physics is the ground truth no sensor on a bench
    /// shows (true joint angles, tendon tension), for checks that want it. This is the
    /// in-process target's own interface, not part of [`Transport`]: a real bus has none.
    pub fn twin(&self) -> &Twin {
        &self.twin
    }

    /// A bus around `twin`, stepped every `tick` (1 ms matches the firmware's loop).
    pub fn new(twin: Twin, tick: DurationNs) -> Self {
        Self {
            twin,
            tick: DurationNs(tick.0.max(1)),
        }
    }
}

impl Transport for InProcessBus {
    fn now(&self) -> TimeNs {
        self.twin.now()
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        self.twin.handle(frame);
        Ok(())
    }

    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        while self.twin.now() < until {
            let dt = DurationNs(self.tick.0.min(until.0 - self.twin.now().0));
            let at = self.twin.now() + dt;
            let frames = self.twin.step(dt);
            rx.extend(frames.iter().map(|&frame| TimedFrame {
                at,
                dir: Direction::Rx,
                frame,
            }));
        }
        Ok(())
    }

    fn stats(&self) -> BusStats {
        BusStats::default()
    }

    fn describe(&self) -> String {
        "in-process twin".to_string()
    }

    fn inject(&mut self, change: &FaultChange) -> Result<(), TransportError> {
        self.twin.apply(change);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inject_reaches_the_twin() {
        let mut bus = InProcessBus::new(
            Twin::new(twin::Config::default(), 1),
            DurationNs::from_ms(1),
        );
        assert_eq!(bus.twin.plant().faults().tendon_broken, [false; 3]);
        bus.inject(&twin::Injection::TendonBreak.into()).unwrap();
        assert_eq!(bus.twin.plant().faults().tendon_broken, [true; 3]);

        // And the boards act on it: a silent servo board sends nothing more.
        let servo_ids = [0x210, 0x701];
        let mut rx = Vec::new();
        bus.advance(TimeNs(DurationNs::from_ms(200).0), &mut rx)
            .unwrap();
        assert!(rx.iter().any(|f| servo_ids.contains(&f.frame.raw_id())));
        bus.inject(
            &twin::Injection::BoardSilent {
                board: twin::boards::BoardId::Servo,
            }
            .into(),
        )
        .unwrap();
        rx.clear();
        bus.advance(TimeNs(DurationNs::from_ms(400).0), &mut rx)
            .unwrap();
        assert!(!rx.is_empty());
        assert!(!rx.iter().any(|f| servo_ids.contains(&f.frame.raw_id())));
    }
}
