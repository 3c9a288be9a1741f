//! A logged run's commands replayed into a fresh twin in virtual time, and the traces
//! (signals and events) of what boards — real or predicted — answered.

use std::collections::HashMap;

use can_protocol::messages::Messages;
use can_protocol::vocab::{BoardState, ValueTable};
use hil_time::{DurationNs, TimeNs};
use transport::{Direction, TimedFrame};
use twin::{FIRMWARE_TICK, Twin};

use crate::observe::{FaultEvent, Observed};
use crate::scenario::model::ConformSignal;

/// A booted twin's warm-up is a whole number of these.
const WARMUP_STEP_MS: u64 = 100;

/// Replays the frames the harness sent (`frames`' [`Direction::Tx`] ones, in time order)
/// into a fresh twin built from `cfg`, until `end`: the frames the twin's boards send.
///
/// The twin steps in its firmware's 1 ms ticks, as the in-process bus steps it; a command
/// reaches it at the first tick boundary at or after its logged time (a live run sends on
/// the boundary itself, so its log replays exactly; a bench log's jitter is rounded up to
/// the next millisecond). Time is integer nanoseconds throughout. Boards that had booted
/// before the log starts (no `Boot` state in it: [`booted_before`]) are matched by a twin
/// that has: it runs its boot time before the log's first instant, silently.
pub fn replay<'a>(
    frames: impl IntoIterator<Item = &'a TimedFrame> + Clone,
    end: TimeNs,
    cfg: &twin::Config,
    seed: u64,
) -> Vec<TimedFrame> {
    let mut twin = Twin::new(cfg.clone(), seed);
    // Past the boot, in whole 100 ms (the longest cycle, the heartbeats'), so the cyclic
    // frames keep the phase they have from power-on.
    let warmup = if booted_before(frames.clone()) {
        DurationNs::from_ms((cfg.boards.boot_ms + 1).div_ceil(WARMUP_STEP_MS) * WARMUP_STEP_MS)
    } else {
        // Booting in the log: powered a little before its first frame (the boards started
        // before the harness's first frame, as a `twin serve` started with the run is).
        // The twin runs that long before the log's first instant, so it leaves `Boot` when
        // the boards did: commands sent while they booted are ignored alike.
        boot_lead(frames.clone(), cfg, seed)
    };
    while twin.now().0 < warmup.0 {
        twin.step(FIRMWARE_TICK);
    }
    let end = end + warmup;
    let mut commands = frames
        .into_iter()
        .filter(|f| f.dir == Direction::Tx)
        .peekable();
    let mut out = Vec::new();
    loop {
        while let Some(f) = commands.next_if(|f| f.at + warmup <= twin.now()) {
            twin.handle(&f.frame);
        }
        if twin.now() >= end {
            return out;
        }
        let dt = DurationNs(FIRMWARE_TICK.0.min(end.0 - twin.now().0));
        let at = TimeNs(twin.now().0 + dt.0 - warmup.0);
        let sent = twin.step(dt);
        out.extend(sent.iter().map(|&frame| TimedFrame {
            at,
            dir: Direction::Rx,
            frame,
        }));
    }
}

/// How long before a log's first frame boards that boot within it were powered: a fresh
/// twin's time to its first status out of `Boot`, less the log's (whole milliseconds; 0
/// when the log's boards leave `Boot` no sooner than a fresh twin does).
fn boot_lead<'a>(
    frames: impl IntoIterator<Item = &'a TimedFrame>,
    cfg: &twin::Config,
    seed: u64,
) -> DurationNs {
    let Some(logged) = frames
        .into_iter()
        .find(|f| {
            f.dir == Direction::Rx
                && frame_state(&f.frame).is_some_and(|s| s != BoardState::Boot as u8)
        })
        .map(|f| f.at)
    else {
        return DurationNs(0);
    };
    let mut twin = Twin::new(cfg.clone(), seed);
    while twin.now().0 <= logged.0 + cfg.boards.boot_ms.saturating_mul(1_000_000) + 1_000_000_000 {
        let booted = twin
            .step(FIRMWARE_TICK)
            .iter()
            .any(|frame| frame_state(frame).is_some_and(|s| s != BoardState::Boot as u8));
        if booted {
            let lead = twin.now().0.saturating_sub(logged.0);
            return DurationNs(lead / FIRMWARE_TICK.0 * FIRMWARE_TICK.0);
        }
    }
    DurationNs(0)
}

/// The `State` signal of a frame, if it has one.
fn frame_state(frame: &can_protocol::CanFrame) -> Option<u8> {
    let d = can_protocol::decode(frame).ok()?;
    let state = d.message.signals().find(|(s, _)| s.name == "State")?;
    Some(state.1 as u8)
}

/// Whether the boards of a log had booted before it starts: the first drive status in it
/// reports a state other than `Boot` (a bench whose boards were powered before the run;
/// a twin started with the run reports `Boot` first).
pub fn booted_before<'a>(frames: impl IntoIterator<Item = &'a TimedFrame>) -> bool {
    frames
        .into_iter()
        .filter(|f| f.dir == Direction::Rx)
        .find_map(|f| frame_state(&f.frame))
        .is_some_and(|state| state != BoardState::Boot as u8)
}

/// Something a board reported that happens at an instant: a change of its state, or a
/// fault raised or cleared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A drive's `State` in its status message changed to this raw value (the message
    /// named). A change from `Boot` is the board powering on, not an event of the run.
    State {
        /// The status message.
        message: &'static str,
        /// The new raw state.
        state: u8,
    },
    /// A fault event.
    Fault(FaultEvent),
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::State { message, state } => {
                let name = BoardState::from_raw(*state).map_or("unknown", BoardState::name);
                write!(f, "{message} State → {name}")
            }
            Self::Fault(e) => write!(
                f,
                "{:?} fault {:?} {}",
                e.board,
                e.code,
                if e.active { "raised" } else { "cleared" }
            ),
        }
    }
}

/// An event and when it was seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Event {
    /// When.
    pub at: TimeNs,
    /// What.
    pub kind: EventKind,
}

/// What boards answered over a run: each compared signal's samples, and the events.
#[derive(Debug, Clone, Default)]
pub struct Traces {
    /// Per signal of [`ConformSignal::all`] (same order): (time, value) in time order.
    pub signals: Vec<Vec<(TimeNs, f64)>>,
    /// State changes and fault events, in time order.
    pub events: Vec<Event>,
}

/// Folds received frames into [`Traces`], frame by frame (a shadow run feeds it live).
#[derive(Debug)]
pub struct Tracer {
    /// For each compared message's CAN ID: per signal (DBC order), its trace's index.
    slots: HashMap<u16, Vec<Option<usize>>>,
    states: HashMap<u16, u8>,
    scratch: Observed,
    /// What was folded in so far.
    pub traces: Traces,
}

impl Tracer {
    /// A tracer of `signals` (normally [`ConformSignal::all`]).
    pub fn new(signals: &[ConformSignal]) -> Self {
        let mut slots: HashMap<u16, Vec<Option<usize>>> = HashMap::new();
        for (i, s) in signals.iter().enumerate() {
            let slot = slots
                .entry(s.message.id)
                .or_insert_with(|| vec![None; s.message.signals.len()]);
            if let Some(k) = s
                .message
                .signals
                .iter()
                .position(|x| x.name == s.signal.name)
            {
                slot[k] = Some(i);
            }
        }
        Self {
            slots,
            states: HashMap::new(),
            scratch: Observed::default(),
            traces: Traces {
                signals: vec![Vec::new(); signals.len()],
                events: Vec::new(),
            },
        }
    }

    /// One frame; frames the harness sent and frames that do not decode are left out.
    pub fn frame(&mut self, tf: &TimedFrame) {
        if tf.dir != Direction::Rx {
            return;
        }
        let Ok(decoded) = can_protocol::decode(&tf.frame) else {
            return;
        };
        let message = &decoded.message;
        let id = message.spec().id;
        if let Some(slot) = self.slots.get(&id) {
            let mut state = None;
            for (k, (spec, value)) in message.signals().enumerate() {
                if let Some(Some(i)) = slot.get(k) {
                    self.traces.signals[*i].push((tf.at, value));
                }
                if spec.name == "State" {
                    state = Some(value);
                }
            }
            if let Some(value) = state {
                self.state(tf.at, message, id, value);
            }
        }
        if let Some(ev) = self.scratch.update(message) {
            self.traces.events.push(Event {
                at: tf.at,
                kind: EventKind::Fault(ev),
            });
        }
    }

    fn state(&mut self, at: TimeNs, message: &Messages, id: u16, value: f64) {
        let state = value as u8;
        let before = self.states.insert(id, state);
        let boot = BoardState::Boot as u8;
        if before.is_some_and(|b| b != state && b != boot) {
            self.traces.events.push(Event {
                at,
                kind: EventKind::State {
                    message: message.spec().name,
                    state,
                },
            });
        }
    }
}

/// The traces of `frames`.
pub fn traces<'a>(frames: impl IntoIterator<Item = &'a TimedFrame>) -> Traces {
    let mut tracer = Tracer::new(&ConformSignal::all());
    for f in frames {
        tracer.frame(f);
    }
    tracer.traces
}
