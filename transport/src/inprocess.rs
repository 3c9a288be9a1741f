//! The twin in the same process, in deterministic virtual time.

use can_protocol::CanFrame;
use twin::Twin;
use twin::time::{DurationNs, TimeNs};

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

    fn is_virtual(&self) -> bool {
        true
    }

    fn stats(&self) -> BusStats {
        BusStats::default()
    }

    fn describe(&self) -> String {
        "in-process twin".to_string()
    }

    fn twin(&mut self) -> Option<&mut Twin> {
        Some(&mut self.twin)
    }
}
