//! The faults the twin can be told to show and to stop showing, and the control-channel
//! format that carries them to a running `twin serve --control-stdin`: one JSON
//! [`FaultChange`] per line. A start is the [`Injection`] itself (serde's snake_case
//! tagging: `"tendon_break"`, `{"tendon_slack":{"extra_mm":1.5}}`,
//! `{"board_silent":{"board":"gear"}}`); an end is its [`Clear`] under `clear`
//! (`{"clear":"servo_stall"}`, `{"clear":{"board_silent":{"board":"gear"}}}`). The harness
//! writes these lines ([`control_line`]); the twin reads them ([`read_control`]). Pure: a
//! reader and a channel, no socket, no clock.
//!
//! # What can be cleared
//! Every fault but [`Injection::TendonBreak`]: a stalled drive is released, slack taken
//! up, noise and offsets set back to 0, a silent board speaks again. A broken tendon has
//! no [`Clear`]: a repair re-threads and re-tensions the wire with the hand stopped (a new
//! run), whereas "clearing" it mid-run would make a tendon of whatever length the roller
//! has reeled since taut at once — a jerk no bench shows. Clearing ends the cause only:
//! what a board latched (a `Stall` fault, its `Fault` state) stays until the harness's
//! `FaultReset` ([`crate::boards`]).

use std::io::{BufRead, Write};
use std::sync::mpsc::Sender;

use serde::{Deserialize, Serialize};

use crate::Finger;
use crate::boards::BoardId;

/// A fault the twin can be told to show (from a scenario or the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Injection {
    /// The servo's roller jams.
    ServoStall,
    /// The tendon gets this much longer (stretch, a slipped anchor).
    TendonSlack {
        /// Extra tendon length.
        extra_mm: f64,
    },
    /// The tendon snaps: no tension at any stroke.
    TendonBreak,
    /// The gear train jams.
    GearStall,
    /// The stage axis jams.
    StageStall,
    /// Gaussian noise on every joint-angle reading.
    SensorNoise {
        /// Standard deviation.
        std_deg: f64,
    },
    /// A constant offset on one joint-angle reading.
    SensorOffset {
        /// `middle`, `left` or `right`.
        finger: Finger,
        /// 1, 2 or 3 (θ1, θ2, θ3).
        joint: u8,
        /// Offset added to the reading.
        offset_deg: f64,
    },
    /// A board stops sending and stops acting on the bus (power or firmware loss).
    BoardSilent {
        /// Which board.
        board: BoardId,
    },
}

/// The kinds of [`Injection`], without their parameters: how scenario files and the
/// control channel name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InjectionKind {
    /// [`Injection::ServoStall`].
    ServoStall,
    /// [`Injection::TendonSlack`].
    TendonSlack,
    /// [`Injection::TendonBreak`].
    TendonBreak,
    /// [`Injection::GearStall`].
    GearStall,
    /// [`Injection::StageStall`].
    StageStall,
    /// [`Injection::SensorNoise`].
    SensorNoise,
    /// [`Injection::SensorOffset`].
    SensorOffset,
    /// [`Injection::BoardSilent`].
    BoardSilent,
}

impl InjectionKind {
    /// Every kind, in declaration order.
    pub const ALL: [InjectionKind; 8] = [
        Self::ServoStall,
        Self::TendonSlack,
        Self::TendonBreak,
        Self::GearStall,
        Self::StageStall,
        Self::SensorNoise,
        Self::SensorOffset,
        Self::BoardSilent,
    ];

    /// Its name, as serde tags the injection (`tendon_slack`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::ServoStall => "servo_stall",
            Self::TendonSlack => "tendon_slack",
            Self::TendonBreak => "tendon_break",
            Self::GearStall => "gear_stall",
            Self::StageStall => "stage_stall",
            Self::SensorNoise => "sensor_noise",
            Self::SensorOffset => "sensor_offset",
            Self::BoardSilent => "board_silent",
        }
    }

    /// The parameters it takes, by their field names.
    pub const fn parameters(self) -> &'static [&'static str] {
        match self {
            Self::TendonSlack => &["extra_mm"],
            Self::SensorNoise => &["std_deg"],
            Self::SensorOffset => &["joint", "offset_deg"],
            Self::BoardSilent => &["board"],
            Self::ServoStall | Self::TendonBreak | Self::GearStall | Self::StageStall => &[],
        }
    }

    /// What it does, in a line (for editors' completion).
    pub const fn describe(self) -> &'static str {
        match self {
            Self::ServoStall => "The tendon servo stalls.",
            Self::TendonSlack => "The tendon gains slack; needs `extra_mm`.",
            Self::TendonBreak => "The tendon breaks.",
            Self::GearStall => "The rotation motor stalls.",
            Self::StageStall => "The insertion stage stalls.",
            Self::SensorNoise => "Joint sensors get Gaussian noise; needs `std_deg`.",
            Self::SensorOffset => {
                "One joint sensor gets an offset; needs `joint` and `offset_deg`."
            }
            Self::BoardSilent => "A board stops sending; needs `board`.",
        }
    }
}

impl Injection {
    /// Its kind.
    pub const fn kind(&self) -> InjectionKind {
        match self {
            Self::ServoStall => InjectionKind::ServoStall,
            Self::TendonSlack { .. } => InjectionKind::TendonSlack,
            Self::TendonBreak => InjectionKind::TendonBreak,
            Self::GearStall => InjectionKind::GearStall,
            Self::StageStall => InjectionKind::StageStall,
            Self::SensorNoise { .. } => InjectionKind::SensorNoise,
            Self::SensorOffset { .. } => InjectionKind::SensorOffset,
            Self::BoardSilent { .. } => InjectionKind::BoardSilent,
        }
    }
}

/// The end of an injected fault: what [`crate::Twin::clear`] restores to nominal. Each
/// names the [`Injection`] it ends, with what picks one of several (a board, a joint);
/// [`Injection::TendonBreak`] has none (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Clear {
    /// The servo's roller turns again.
    ServoStall,
    /// The tendon's extra length is taken up (0 mm on every finger).
    TendonSlack,
    /// The gear train turns again.
    GearStall,
    /// The stage axis moves again.
    StageStall,
    /// Joint-angle readings are exact again.
    SensorNoise,
    /// A joint-angle reading's offset back to 0, or every offset.
    SensorOffset {
        /// The joint; `None`: every joint.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        joint: Option<SensorJoint>,
    },
    /// A silent board sends and listens again.
    BoardSilent {
        /// Which board.
        board: BoardId,
    },
}

/// One joint-angle sensor: a finger's joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorJoint {
    /// `middle`, `left` or `right`.
    pub finger: Finger,
    /// 1, 2 or 3 (θ1, θ2, θ3).
    pub joint: u8,
}

impl Clear {
    /// The kind of injection it ends.
    pub const fn kind(&self) -> InjectionKind {
        match self {
            Self::ServoStall => InjectionKind::ServoStall,
            Self::TendonSlack => InjectionKind::TendonSlack,
            Self::GearStall => InjectionKind::GearStall,
            Self::StageStall => InjectionKind::StageStall,
            Self::SensorNoise => InjectionKind::SensorNoise,
            Self::SensorOffset { .. } => InjectionKind::SensorOffset,
            Self::BoardSilent { .. } => InjectionKind::BoardSilent,
        }
    }
}

/// A change to the faults the twin shows, as the control channel and
/// [`crate::Twin::apply`] take it: one starts, or one ends.
#[derive(Debug, Clone, PartialEq)]
pub enum FaultChange {
    /// The fault starts now.
    Start(Injection),
    /// The fault ends now.
    Clear(Clear),
}

impl From<Injection> for FaultChange {
    fn from(injection: Injection) -> Self {
        Self::Start(injection)
    }
}

impl From<Clear> for FaultChange {
    fn from(clear: Clear) -> Self {
        Self::Clear(clear)
    }
}

/// How a clear is written on the control channel: under its one key, `clear`.
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum ClearLine {
    Clear(Clear),
}

/// A fault that starts at a given time of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduledFault {
    /// When it starts, from power-on.
    pub at_ms: u64,
    /// What happens.
    pub fault: Injection,
}

/// What a control line must hold, for error messages.
pub const CONTROL_LINE_FORMAT: &str = "one fault injection as JSON, e.g. \"tendon_break\", {\"tendon_slack\":{\"extra_mm\":1.5}} or {\"board_silent\":{\"board\":\"gear\"}}, or its end under `clear`, e.g. {\"clear\":\"servo_stall\"}";

/// A control line that is not a fault change.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("control line {line}: {message}; each line must be {CONTROL_LINE_FORMAT}")]
pub struct ControlLineError {
    /// 1-based line number on the control channel.
    pub line: usize,
    /// What is wrong with it.
    pub message: String,
}

/// The control-channel form of `change`: one line of JSON (without the newline).
pub fn control_line(change: &FaultChange) -> String {
    // Enums of plain fields always serialise; a non-finite number becomes `null`, which
    // the twin then rejects with a clear message.
    match change {
        FaultChange::Start(injection) => serde_json::to_string(injection),
        FaultChange::Clear(clear) => serde_json::to_string(&ClearLine::Clear(clear.clone())),
    }
    .unwrap_or_default()
}

/// Parses line number `line` of the control channel: `Ok(None)` for a blank line. A
/// mapping with the key `clear` is a [`Clear`], anything else an [`Injection`].
pub fn parse_control_line(
    line: usize,
    text: &str,
) -> Result<Option<FaultChange>, ControlLineError> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    let error = |e: serde_json::Error| {
        // serde_json counts lines and columns within this one line: keep the column only.
        let full = e.to_string();
        let message = match full.rfind(" at line ") {
            Some(i) if e.line() > 0 => format!("{} (column {})", &full[..i], e.column()),
            _ => full,
        };
        ControlLineError { line, message }
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(error)?;
    let change = if value.get("clear").is_some() {
        serde_json::from_value(value).map(|ClearLine::Clear(c)| FaultChange::Clear(c))
    } else {
        serde_json::from_value(value).map(FaultChange::Start)
    };
    change.map(Some).map_err(error)
}

/// Reads control lines from `input` until EOF (or until `tx`'s receiver is gone), sending
/// each change to `tx`; a malformed line is reported on `errors` and skipped. Returns the
/// number of lines read.
pub fn read_control(
    mut input: impl BufRead,
    tx: &Sender<FaultChange>,
    errors: &mut dyn Write,
) -> usize {
    let mut buf = Vec::with_capacity(128);
    let mut line = 0;
    loop {
        buf.clear();
        match input.read_until(b'\n', &mut buf) {
            Ok(0) => return line,
            Ok(_) => {}
            Err(e) => {
                let _ = writeln!(
                    errors,
                    "twin serve: cannot read the control channel after line {line}: {e}; no more injections"
                );
                return line;
            }
        }
        line += 1;
        let parsed = std::str::from_utf8(&buf)
            .map_err(|e| ControlLineError {
                line,
                message: format!("not UTF-8 ({e})"),
            })
            .and_then(|text| parse_control_line(line, text));
        match parsed {
            Ok(Some(change)) => {
                if tx.send(change).is_err() {
                    return line;
                }
            }
            Ok(None) => {}
            Err(e) => {
                let _ = writeln!(errors, "twin serve: {e} (line ignored)");
            }
        }
    }
}
