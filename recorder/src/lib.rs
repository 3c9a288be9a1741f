//! What a scenario run leaves behind: one [`Recording`] per run, written into an output
//! folder as it happens.
//!
//! # Files
//! - `<scenario>.mcap`: everything, for [Foxglove](https://foxglove.dev) and for offline
//!   re-checking ([`McapReader`], [`read_mcap`]). Open it in Foxglove: the 3D panel shows the
//!   fingers in the carcass, the viscera and the contact forces, the Plot panel takes `/joints.middle.theta2_deg` or
//!   `/can/ServoStatus.Stroke_mm`, the Log panel shows the verdicts.
//! - `<scenario>.candump.log`: the raw frames in `candump -L` format, for can-utils
//!   (`canplayer`, `log2asc`), python-can and [`CandumpReader`].
//! - `<scenario>.svg`: joint angles, gear angle, stroke and depth vs time (and the grip
//!   and contact forces, when the poses carry a grasp), failed checks marked; drawn by [`Recording::finish`] (or on drop).
//!
//! # MCAP channels
//! The high-rate ones are protobuf ([`proto`]: schemas as `FileDescriptorSet`s in the
//! file, so Foxglove and `mcap-protobuf-support` decode them with nothing else), the
//! low-rate ones JSON with JSON Schemas. The file is written by this crate's streaming
//! writer (`mcap_writer`: one buffer per chunk, indexed and summarized; the `mcap` crate
//! reads it). Chunks are uncompressed: compressing them (tried with the `mcap` crate's
//! writer) took longer than the run itself; `mcap compress` shrinks a file afterwards.
//!
//! | topic | encoding | schema | written by |
//! |---|---|---|---|
//! | `/can/raw` | protobuf | `effector.CanFrame` | [`Recording::frame`] |
//! | `/can/<Message>` (e.g. `/can/ServoStatus`) | protobuf | `effector.<Message>`: physical values by DBC signal name | [`Recording::frame`], frames that decode |
//! | `/joints` | protobuf | `effector.Joints` | [`Recording::pose`] |
//! | `/grasp` | protobuf | `effector.Grasp`: grip and per-finger contact forces, viscera depth, slip, held (twin only) | [`Recording::pose`] with a [`Pose::grasp`] |
//! | `/tf` | protobuf | `foxglove.FrameTransforms`: hand and knuckle frames | [`Recording::pose`], at most every [`TF_PERIOD_NS`] |
//! | `/scene` | JSON | `foxglove.SceneUpdate`: links locked to the knuckle frames, carcass, viscera (where they are, coloured untouched / touched / held), contact forces as arrows in the hand frame ([`carcass::arrow`]) | [`Recording::pose`], every [`SCENE_REPEAT_NS`]; with a grasp, the viscera and contacts with `/tf` |
//! | `/verdicts` | JSON | `effector.Verdict` | [`Recording::verdict`] |
//! | `/log` | JSON | `foxglove.Log` | [`Recording::verdict`] (INFO passed, ERROR failed) |
//!
//! Plus an attachment (the scenario YAML, named by its path, `application/yaml`), a
//! metadata record `effector-hil` ([`RUN_METADATA`]: scenario, seed, version, target, …)
//! written first, the end-of-run record `effector-hil.end` ([`END_OF_RUN`]: outcome,
//! time, frames) written by [`Recording::end_run`] once the run has given its final
//! verdicts, and a metadata record `effector-hil.result` ([`RESULT_METADATA`]: counts,
//! checks passed/failed) written by [`Recording::finish`]. Message log times are the
//! run's time in ns (virtual time for the in-process twin); candump times are the same
//! with an epoch of 0.
//!
//! # Reading back
//! [`McapReader`] and [`CandumpReader`] stream a recording (or a bench log) back in
//! bounded memory and check everything the formats allow: every MCAP CRC (chunks, data
//! section, summary, attachments), every record's framing, kind and place, every
//! `/can/raw` frame; every candump line against can-utils' grammar. Damage is a
//! [`RecordError`] saying where (byte offset and record, or line). A log that merely
//! ends early — an MCAP cut inside a record or without its summary, one without the
//! end-of-run record, a candump log whose last line has no line end or that says
//! `DROPCOUNT` — is read as far as it goes and its [`Shortfall`]s are listed: whoever
//! checks it must say it is incomplete.
//!
//! # Crash safety
//! A run that fails a check, panics or is interrupted must still leave its evidence:
//! - both files are flushed (MCAP chunk closed, everything written to the file) every
//!   [`FLUSH_PERIOD_NS`] of recorded time, and after a verdict before the next frame or
//!   pose is recorded (a burst of verdicts, as at the end of a run, is one flush, and
//!   which records share a chunk depends only on what was recorded), so a killed process
//!   leaves a candump log complete up to the last flush and an MCAP without summary that
//!   [`McapReader`] (and any linear MCAP reader) reads up to the last flush, as
//!   incomplete;
//! - [`Drop`] finishes the recording (summary, index, plot), so an unwinding panic or an
//!   early `return` leaves complete files. Ctrl-C kills without unwinding unless the
//!   harness catches SIGINT and drops the recording: it should.
#![deny(missing_docs)]

mod background;
pub mod candump;
pub mod carcass;
mod error;
pub mod files;
mod foxglove;
mod mcap_writer;
mod plot;
pub use plot::{ResidualPlot, draw_residual};
pub mod proto;
pub mod read;
mod shortfall;

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use can_protocol::CanFrame;
use serde::Serialize;

use mcap_writer::McapWriter;

pub use background::BackgroundRecording;
pub use candump::{CandumpLine, CandumpReader, LogFrame};
pub use error::RecordError;
pub use foxglove::{CARCASS_FRAME, FINGERS, HAND_FRAME, KNUCKLES};
pub use read::{McapFrame, McapItem, McapReader, McapRecording, read_mcap, scan_mcap};
pub use shortfall::{Shortfall, human_bytes, incomplete_summary};

/// Topic of the raw CAN frames.
pub const RAW_TOPIC: &str = "/can/raw";
/// The wall-clock time a candump log's run time 0 is written at: 2026-01-01 00:00:00 UTC,
/// in seconds since the Unix epoch. Fixed, so that recordings stay byte-identical per
/// seed, and a real date, so that can-utils (`log2asc`, `canplayer`) and python-can read
/// the stamps as the times of day they expect (stamps near 0 make `log2asc` write a date
/// header before every frame). Readers subtract the first stamp; the MCAP keeps run time.
pub const CANDUMP_EPOCH_S: u64 = 1_767_225_600;
/// Name of the metadata record written first: what ran (`scenario`, `seed`, …).
pub const RUN_METADATA: &str = "effector-hil";
/// Name of the end-of-run record ([`Recording::end_run`]): written once the run has
/// given its final verdicts, whether it ended normally or by an abort. A recording
/// without it is incomplete, however whole its MCAP structure.
pub const END_OF_RUN: &str = "effector-hil.end";
/// Name of the metadata record [`Recording::finish`] writes (counts of frames, poses and
/// verdicts), whatever the run did.
pub const RESULT_METADATA: &str = "effector-hil.result";
/// The MCAP is flushed at least this often, in recorded time: what a SIGKILL can lose.
pub const FLUSH_PERIOD_NS: u64 = 1_000_000_000;
/// `/tf` is written at most this often (50 Hz): smooth in the 3D panel, and it keeps a
/// 1 kHz pose stream from tripling the file. `/joints` gets every pose.
pub const TF_PERIOD_NS: u64 = 20_000_000;
/// `/scene` (finger links fixed in their `/tf` frames, the carcass and the viscera) is
/// repeated this often, so that it is there wherever Foxglove's playback starts; it does
/// not move, but for the viscera and contact arrows of a grasp, updated with `/tf`.
pub const SCENE_REPEAT_NS: u64 = 1_000_000_000;
/// Chunks are closed at this uncompressed size (or at a flush, whichever comes first).
const CHUNK_SIZE: usize = 256 * 1024;

/// What the run was: written into the MCAP metadata and attachment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingMeta {
    /// Scenario name: also the stem of the output files (characters other than ASCII
    /// letters, digits, `-`, `_`, `.` replaced by `_`).
    pub scenario_name: String,
    /// Path of the scenario file, as given: the attachment's name.
    pub scenario_path: String,
    /// The scenario file's text, attached verbatim.
    pub scenario_yaml: String,
    /// The seed that replays the run.
    pub seed: u64,
    /// What was tested: `"in-process twin"` or the CAN interface, e.g. `"vcan0"`.
    pub target: String,
    /// Version of the harness that ran it.
    pub harness_version: String,
    /// Interface name for the candump lines, e.g. `"vcan0"` or `"twin0"`.
    pub iface: String,
}

/// The hand's state at one instant, from the caller's kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Time, ns.
    pub t_ns: u64,
    /// Joint angles, deg: [middle, left, right] × [θ1, θ2, θ3].
    pub theta_deg: [[f64; 3]; 3],
    /// Servo (tendon) stroke, mm.
    pub stroke_mm: f64,
    /// Insertion stage depth, mm.
    pub depth_mm: f64,
    /// Gear angle γ of the side fingers, deg.
    pub gear_deg: f64,
    /// Per finger ([`FINGERS`]): base, joint 2, joint 3 and tip origins ([`KNUCKLES`]) in
    /// the hand frame, mm.
    pub knuckles_mm: [[[f64; 3]; 4]; 3],
    /// The grasp, where it is known (the in-process twin's ground truth); `None` on real
    /// boards, and then nothing grasp-related is drawn, plotted or written on `/grasp`.
    pub grasp: Option<GraspPose>,
}

/// The viscera and the contact forces at one instant ([`Pose::grasp`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspPose {
    /// Carcass depth of the viscera's top below the vent plane, mm (negative: out).
    pub viscera_depth_mm: f64,
    /// The viscera are held (two fingers or more press on them).
    pub held: bool,
    /// Total grip force on the viscera, N.
    pub grip_n: f64,
    /// Per finger ([`FINGERS`]): normal force on the viscera, N.
    pub contact_n: [f64; 3],
    /// Axial distance the hand moved against the held viscera, mm.
    pub slip_mm: f64,
    /// Per finger and knuckle link (base, middle, distal): the contact's point and force.
    pub contacts: [[Contact; 3]; 3],
}

/// One knuckle's contact: drawn as an arrow from the point along the force.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Contact {
    /// Contact point in the hand frame ([`HAND_FRAME`]), mm.
    pub point_mm: [f64; 3],
    /// Force on the knuckle (viscera and carcass wall), hand frame, N; zero: no contact.
    pub force_n: [f64; 3],
}

/// What a verdict is about: one step of the scenario, or one whole-run check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Subject {
    /// Step `index` (0-based, as in `steps[3]`) of kind `kind` (`grasp`).
    Step {
        /// Index in the scenario's steps.
        index: usize,
        /// The step's key in the scenario file.
        kind: String,
    },
    /// A whole-run check, by its name in scenario files (`joint_limits`).
    Check(String),
}

impl Subject {
    /// Reads back what [`Subject`]'s `Display` wrote: `step 3 grasp` or a check name.
    pub fn parse(text: &str) -> Self {
        let mut words = text.split(' ');
        if let (Some("step"), Some(index), Some(kind), None) =
            (words.next(), words.next(), words.next(), words.next())
            && let Ok(index) = index.parse()
        {
            return Self::Step {
                index,
                kind: kind.to_string(),
            };
        }
        Self::Check(text.to_string())
    }

    /// The step index, for a step's verdict.
    pub fn step_index(&self) -> Option<usize> {
        match self {
            Self::Step { index, .. } => Some(*index),
            Self::Check(_) => None,
        }
    }
}

/// How a subject is named in the MCAP (`/verdicts` `check`, `/log` `name`).
impl std::fmt::Display for Subject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Step { index, kind } => write!(f, "step {index} {kind}"),
            Self::Check(name) => f.write_str(name),
        }
    }
}

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Verdict {
    /// When it was decided, ns.
    pub t_ns: u64,
    /// What it is about.
    pub subject: Subject,
    /// Whether it passed.
    pub passed: bool,
    /// What the check saw.
    pub message: String,
}

/// How a run ended: the end-of-run record ([`END_OF_RUN`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunEnd {
    /// When, ns (the time of the final verdicts).
    pub t_ns: u64,
    /// The run's outcome (`PASS`, `FAIL`, `XFAIL`, …).
    pub outcome: String,
    /// Why the run was aborted, if it was.
    pub aborted: Option<String>,
}

/// The files of a finished recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingFiles {
    /// `<dir>/<scenario>.mcap`.
    pub mcap: PathBuf,
    /// `<dir>/<scenario>.candump.log`.
    pub candump: PathBuf,
    /// `<dir>/<scenario>.svg`.
    pub plot: PathBuf,
}

/// Channel IDs of the fixed topics.
struct Channels {
    raw: u16,
    joints: u16,
    grasp: u16,
    tf: u16,
    scene: u16,
    verdicts: u16,
    log: u16,
    /// `/can/<Message>` by CAN ID, added on first sight.
    decoded: HashMap<u16, u16>,
    /// `/twin/<Message>` by CAN ID (predictions), added on first sight.
    predicted: HashMap<u16, u16>,
}

struct Inner {
    files: RecordingFiles,
    iface: String,
    mcap: McapWriter<BufWriter<File>>,
    candump: BufWriter<File>,
    channels: Channels,
    /// The live copy, when there is one.
    tap: Option<Tapped>,
    sequence: u32,
    last_can_ns: u64,
    next_flush_ns: u64,
    next_tf_ns: u64,
    next_shapes_ns: u64,
    /// `None` when a [`BackgroundRecording`] draws the plot on its own side.
    plot: Option<plot::Plot>,
    /// A verdict was recorded and the chunk holding it is still open.
    verdict_unflushed: bool,
    frames: u64,
    poses: u64,
    passed: u64,
    failed: u64,
    line: String,
}

/// A [`Tap`] with the topics of the recording's channel IDs.
struct Tapped {
    tap: Box<dyn Tap>,
    topics: HashMap<u16, String>,
    scratch: Vec<u8>,
}

/// One scenario run being recorded. See the [crate docs](crate) for the files and
/// channels. Dropping it finishes it (errors ignored): call [`Recording::finish`] to see
/// them.
pub struct Recording {
    inner: Option<Inner>,
}

impl std::fmt::Debug for Recording {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Recording");
        if let Some(inner) = &self.inner {
            d.field("files", &inner.files)
                .field("frames", &inner.frames);
        }
        d.finish_non_exhaustive()
    }
}

/// The scenario name made safe as a file name: anything but ASCII letters, digits, `-`,
/// `_` and `.` becomes `_`, so a name can never point outside the output folder. The
/// recording of `name` is `<dir>/<file_stem(name)>.mcap` (and `.candump.log`, `.svg`).
pub fn file_stem(name: &str) -> String {
    let stem: String = name
        .chars()
        .map(|c| match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '-' | '_' | '.' => c,
            _ => '_',
        })
        .collect();
    match stem.trim_start_matches('.') {
        "" => "recording".into(),
        _ => stem,
    }
}

/// The plot of a recording of `meta` (drawn to `files.plot`).
fn plot_for(files: &RecordingFiles, meta: &RecordingMeta) -> plot::Plot {
    let title = format!(
        "{} — seed {}, {}",
        meta.scenario_name, meta.seed, meta.target
    );
    plot::Plot::new(files.plot.clone(), title)
}

fn json_bytes(value: &serde_json::Value) -> Vec<u8> {
    serde_json::to_vec(value).expect("a serde_json::Value always serializes")
}

/// Appends `msg` as JSON.
fn put_json(buf: &mut Vec<u8>, msg: &impl Serialize) {
    serde_json::to_writer(buf, msg).expect("message types always serialize");
}

/// Appends `msg` as protobuf.
fn put_proto(buf: &mut Vec<u8>, msg: &impl prost::Message) {
    msg.encode(buf).expect("a Vec grows as needed");
}

/// (schema encoding, message encoding) of a channel.
type Encoding = (&'static str, &'static str);
const JSON: Encoding = ("jsonschema", "json");
const PROTOBUF: Encoding = ("protobuf", "protobuf");

/// A channel as a recording writes it: what the MCAP file and the live view advertise.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    /// Topic (`/joints`, `/can/ServoStatus`, …).
    pub topic: String,
    /// Schema name (`effector.Joints`, `foxglove.FrameTransforms`, …).
    pub schema_name: String,
    /// `protobuf` (a `FileDescriptorSet`) or `jsonschema`.
    pub schema_encoding: &'static str,
    /// `protobuf` or `json`.
    pub message_encoding: &'static str,
    /// The schema itself.
    pub schema: Vec<u8>,
}

impl ChannelSpec {
    fn new(
        topic: &str,
        schema_name: &str,
        (schema_encoding, message_encoding): Encoding,
        schema: Vec<u8>,
    ) -> Self {
        Self {
            topic: topic.to_owned(),
            schema_name: schema_name.to_owned(),
            schema_encoding,
            message_encoding,
            schema,
        }
    }

    /// `/can/<Message>` for a DBC message: its signals decoded; or `/twin/<Message>`, the
    /// twin's prediction of them (conformance and shadow runs). One schema for both.
    fn signals(spec: &can_protocol::catalog::MessageSpec, predicted: bool) -> Self {
        let prefix = if predicted { "/twin" } else { "/can" };
        Self::new(
            &format!("{prefix}/{}", spec.name),
            &format!("effector.{}", spec.name),
            PROTOBUF,
            proto::decoded_schema(spec),
        )
    }
}

/// The fixed channels of every recording, in the order of [`Channels`]' fields.
fn fixed_channels() -> [ChannelSpec; 7] {
    [
        ChannelSpec::new(
            RAW_TOPIC,
            "effector.CanFrame",
            PROTOBUF,
            proto::can_frame_schema(),
        ),
        ChannelSpec::new(
            "/joints",
            "effector.Joints",
            PROTOBUF,
            proto::joints_schema(),
        ),
        ChannelSpec::new("/grasp", "effector.Grasp", PROTOBUF, proto::grasp_schema()),
        ChannelSpec::new(
            "/tf",
            "foxglove.FrameTransforms",
            PROTOBUF,
            proto::frame_transforms_schema(),
        ),
        ChannelSpec::new(
            "/scene",
            "foxglove.SceneUpdate",
            JSON,
            json_bytes(&foxglove::scene_update_schema()),
        ),
        ChannelSpec::new(
            "/verdicts",
            "effector.Verdict",
            JSON,
            json_bytes(&foxglove::verdict_schema()),
        ),
        ChannelSpec::new(
            "/log",
            "foxglove.Log",
            JSON,
            json_bytes(&foxglove::log_schema()),
        ),
    ]
}

/// Every channel a recording can write: the fixed ones, and a `/can/<Message>` and a
/// `/twin/<Message>` for each DBC message (a recording adds those as it first meets each
/// message). One source for the MCAP file and the live view.
pub fn channel_specs() -> Vec<ChannelSpec> {
    let mut all = fixed_channels().to_vec();
    for predicted in [false, true] {
        let signals = can_protocol::catalog::MESSAGES.iter();
        all.extend(signals.map(|m| ChannelSpec::signals(m, predicted)));
    }
    all
}

/// A live copy of a recording: each message as it is written to the MCAP file, by topic
/// (the topics of [`channel_specs`]), with its log time in ns. Best effort: it must not
/// block the recording.
pub trait Tap: Send {
    /// One message.
    fn message(&mut self, topic: &str, t_ns: u64, data: &[u8]);
}

/// Adds a schema and its channel: the channel's ID.
fn add_channel<W: std::io::Write>(
    mcap: &mut McapWriter<W>,
    spec: &ChannelSpec,
) -> std::io::Result<u16> {
    let schema_id = mcap.add_schema(&spec.schema_name, spec.schema_encoding, &spec.schema)?;
    mcap.add_channel(schema_id, &spec.topic, spec.message_encoding)
}

/// The output files of a [`Recording`], known to be writable.
struct Opened {
    files: RecordingFiles,
}

impl Opened {
    /// Writes what a recording starts with: the MCAP header, the scenario attachment, the
    /// `effector-hil` metadata and the fixed channels, flushed.
    fn start(
        self,
        meta: &RecordingMeta,
        tap: Option<Box<dyn Tap>>,
    ) -> Result<Recording, RecordError> {
        let Opened { files } = self;
        let create = |path: &Path| {
            // A new file, not the old one truncated: ext4 writes a file that was truncated
            // and written again back to disk when it is closed (`auto_da_alloc`).
            let _ = std::fs::remove_file(path);
            File::create(path).map_err(|source| RecordError::Create {
                path: path.to_owned(),
                source,
            })
        };
        let candump = BufWriter::with_capacity(64 * 1024, create(&files.candump)?);
        let mcap_file = BufWriter::with_capacity(256 * 1024, create(&files.mcap)?);
        let mcap_err = |source| RecordError::McapWrite {
            path: files.mcap.clone(),
            source,
        };
        let mut mcap = McapWriter::new(
            mcap_file,
            "",
            concat!("effector-hil recorder ", env!("CARGO_PKG_VERSION")),
            CHUNK_SIZE,
        )
        .map_err(mcap_err)?;

        mcap.attach(
            &meta.scenario_path,
            "application/yaml",
            meta.scenario_yaml.as_bytes(),
        )
        .map_err(mcap_err)?;
        let metadata = BTreeMap::from([
            ("scenario".to_owned(), meta.scenario_name.clone()),
            ("scenario_path".to_owned(), meta.scenario_path.clone()),
            ("seed".to_owned(), meta.seed.to_string()),
            ("version".to_owned(), meta.harness_version.clone()),
            ("target".to_owned(), meta.target.clone()),
            ("iface".to_owned(), meta.iface.clone()),
        ]);
        mcap.metadata(RUN_METADATA, &metadata).map_err(mcap_err)?;

        let mut topics = HashMap::new();
        let mut ids = [0u16; 7];
        for (id, spec) in ids.iter_mut().zip(fixed_channels()) {
            *id = add_channel(&mut mcap, &spec).map_err(mcap_err)?;
            topics.insert(*id, spec.topic);
        }
        let [raw, joints, grasp, tf, scene, verdicts, log] = ids;
        let channels = Channels {
            raw,
            joints,
            grasp,
            tf,
            scene,
            verdicts,
            log,
            decoded: HashMap::new(),
            predicted: HashMap::new(),
        };
        mcap.flush().map_err(mcap_err)?;

        Ok(Recording {
            inner: Some(Inner {
                files,
                iface: meta.iface.clone(),
                mcap,
                candump,
                channels,
                tap: tap.map(|tap| Tapped {
                    tap,
                    topics,
                    scratch: Vec::new(),
                }),
                sequence: 0,
                last_can_ns: 0,
                next_flush_ns: FLUSH_PERIOD_NS,
                next_tf_ns: 0,
                next_shapes_ns: 0,
                plot: None,
                verdict_unflushed: false,
                frames: 0,
                poses: 0,
                passed: 0,
                failed: 0,
                line: String::with_capacity(64),
            }),
        })
    }
}

impl Recording {
    /// Creates `dir` if needed and starts `<dir>/<scenario_name>.mcap` and
    /// `<dir>/<scenario_name>.candump.log` (replacing earlier ones); the plot is drawn
    /// at the end. The scenario attachment and the `effector-hil` metadata are written
    /// first, so that even a cut-short file says what ran.
    ///
    /// # Errors
    /// [`RecordError::Create`] if the folder or a file cannot be created,
    /// [`RecordError::McapWrite`] if the MCAP header cannot be written.
    pub fn create(dir: &Path, meta: &RecordingMeta) -> Result<Self, RecordError> {
        let mut rec = Self::open(dir, meta)?.start(meta, None)?;
        rec.inner().plot = Some(plot_for(rec.files(), meta));
        Ok(rec)
    }

    /// Creates the folder and checks the files can be written (creating any that are
    /// missing): the part of [`Recording::create`] that a wrong path or a missing
    /// permission fails.
    fn open(dir: &Path, meta: &RecordingMeta) -> Result<Opened, RecordError> {
        std::fs::create_dir_all(dir).map_err(|source| RecordError::Create {
            path: dir.to_owned(),
            source,
        })?;
        let stem = file_stem(&meta.scenario_name);
        let files = RecordingFiles {
            mcap: dir.join(format!("{stem}.mcap")),
            candump: dir.join(format!("{stem}.candump.log")),
            plot: dir.join(format!("{stem}.svg")),
        };
        // Only checked here (the files can be written): replacing them, which frees an
        // earlier recording's pages, is left to [`Opened::start`] (on the writer's
        // thread, for a background recording).
        for path in [&files.candump, &files.mcap] {
            File::options()
                .append(true)
                .create(true)
                .open(path)
                .map_err(|source| RecordError::Create {
                    path: path.clone(),
                    source,
                })?;
        }
        Ok(Opened { files })
    }

    /// The files being written.
    pub fn files(&self) -> &RecordingFiles {
        &self
            .inner
            .as_ref()
            .expect("a Recording is only emptied by finish(self) or drop")
            .files
    }

    fn inner(&mut self) -> &mut Inner {
        self.inner
            .as_mut()
            .expect("a Recording is only emptied by finish(self) or drop")
    }

    /// Records a CAN frame at `t_ns`, sent by the harness (`tx`) or received by it: on
    /// `/can/raw`, on `/can/<Message>` with its physical signal values if it decodes, and
    /// as a candump line.
    ///
    /// CAN times are kept monotonic: a frame stamped before the previous one (two
    /// sources with slightly different clocks) is recorded at the previous frame's time.
    ///
    /// # Errors
    /// [`RecordError::Write`] or [`RecordError::McapWrite`] naming the file.
    pub fn frame(&mut self, t_ns: u64, tx: bool, frame: &CanFrame) -> Result<(), RecordError> {
        let inner = self.inner();
        inner.flush_verdicts()?;
        let t_ns = t_ns.max(inner.last_can_ns);
        inner.last_can_ns = t_ns;
        inner.frames += 1;

        inner.line.clear();
        let stamp_ns = t_ns.saturating_add(CANDUMP_EPOCH_S * 1_000_000_000);
        candump::format_line(&mut inner.line, stamp_ns, &inner.iface, frame);
        inner
            .candump
            .write_all(inner.line.as_bytes())
            .map_err(|source| RecordError::Write {
                path: inner.files.candump.clone(),
                source,
            })?;

        let decoded = can_protocol::decode(frame);
        let dir = if tx { "tx" } else { "rx" };
        let (name, error) = match &decoded {
            Ok(d) => (d.message.spec().name, String::new()),
            Err(e) => ("", e.to_string()),
        };
        inner.write(inner.channels.raw, t_ns, |b| {
            proto::encode_can_frame(b, t_ns, frame, dir, name, &error);
        })?;
        if let Ok(d) = &decoded {
            let channel = inner.decoded_channel(d.message.spec())?;
            inner.write(channel, t_ns, |b| {
                proto::encode_decoded(b, t_ns, dir, &d.message);
            })?;
        }
        inner.maybe_flush(t_ns)
    }

    /// Records what the twin predicted for a frame the boards sent (`harness conform`, a
    /// shadow run): its physical signal values on `/twin/<Message>`, beside the measured
    /// ones on `/can/<Message>`; neither on `/can/raw` nor in the candump log, which hold
    /// the bus as it was.
    ///
    /// # Errors
    /// [`RecordError::McapWrite`] naming the file.
    pub fn predicted(&mut self, t_ns: u64, frame: &CanFrame) -> Result<(), RecordError> {
        let inner = self.inner();
        inner.flush_verdicts()?;
        if let Ok(d) = can_protocol::decode(frame) {
            let channel = inner.predicted_channel(d.message.spec())?;
            inner.write(channel, t_ns, |b| {
                proto::encode_decoded(b, t_ns, "rx", &d.message);
            })?;
        }
        inner.maybe_flush(t_ns)
    }

    /// Records the hand's pose: `/joints` (and `/grasp`, with a grasp) every time, `/tf`
    /// at most every [`TF_PERIOD_NS`], `/scene` every [`SCENE_REPEAT_NS`] (its viscera and
    /// contacts with `/tf`, with a grasp); the pose is also kept (decimated) for the plot.
    ///
    /// # Errors
    /// [`RecordError::McapWrite`] naming the file.
    pub fn pose(&mut self, pose: &Pose) -> Result<(), RecordError> {
        let inner = self.inner();
        inner.flush_verdicts()?;
        inner.poses += 1;
        if let Some(plot) = &mut inner.plot {
            plot.pose(pose);
        }
        inner.write(inner.channels.joints, pose.t_ns, |b| {
            put_proto(b, &foxglove::joints(pose));
        })?;
        if let Some(g) = &pose.grasp {
            inner.write(inner.channels.grasp, pose.t_ns, |b| {
                put_proto(b, &foxglove::grasp(pose, g));
            })?;
        }
        let tf_due = pose.t_ns >= inner.next_tf_ns;
        if tf_due {
            inner.next_tf_ns = pose.t_ns.saturating_add(TF_PERIOD_NS);
            inner.write(inner.channels.tf, pose.t_ns, |b| {
                put_proto(b, &foxglove::frame_transforms(pose));
            })?;
        }
        // The shapes are locked to the /tf frames: repeated only so that they are there
        // wherever playback starts. The viscera and the contact forces move by themselves:
        // with a grasp, they are updated with /tf.
        if pose.t_ns >= inner.next_shapes_ns {
            inner.next_shapes_ns = pose.t_ns.saturating_add(SCENE_REPEAT_NS);
            inner.write(inner.channels.scene, pose.t_ns, |b| {
                put_json(b, &foxglove::scene_update(pose));
            })?;
        } else if tf_due && pose.grasp.is_some() {
            inner.write(inner.channels.scene, pose.t_ns, |b| {
                put_json(b, &foxglove::grasp_update(pose));
            })?;
        }
        inner.maybe_flush(pose.t_ns)
    }

    /// Records a check's verdict on `/verdicts` and `/log`. Both files are flushed before
    /// the next frame or pose is recorded (or at the end): a verdict is what the run is
    /// for, so it must survive what comes after it, and a burst of them is one flush.
    ///
    /// # Errors
    /// [`RecordError::McapWrite`] naming the file.
    pub fn verdict(&mut self, v: &Verdict) -> Result<(), RecordError> {
        let inner = self.inner();
        if v.passed {
            inner.passed += 1;
        } else {
            inner.failed += 1;
        }
        if let Some(plot) = &mut inner.plot {
            plot.verdict(v);
        }
        let timestamp = foxglove::Time::from_ns(v.t_ns);
        let subject = v.subject.to_string();
        let verdict = foxglove::Verdict {
            timestamp,
            check: &subject,
            passed: v.passed,
            message: &v.message,
        };
        inner.write(inner.channels.verdicts, v.t_ns, |b| put_json(b, &verdict))?;
        let log = foxglove::Log {
            timestamp,
            level: if v.passed { 2 } else { 4 },
            message: format!(
                "{} {}: {}",
                if v.passed { "PASS" } else { "FAIL" },
                subject,
                v.message
            ),
            name: &subject,
            file: "",
            line: 0,
        };
        inner.write(inner.channels.log, v.t_ns, |b| put_json(b, &log))?;
        inner.verdict_unflushed = true;
        Ok(())
    }

    /// Records the end of the run ([`END_OF_RUN`]): call it once the run has given its
    /// final verdicts, normal end or abort, and record nothing after it. Both files are
    /// flushed. A recording finished without it (a panic, a run that failed to reach its
    /// end) reads back as incomplete.
    ///
    /// # Errors
    /// [`RecordError::McapWrite`] or [`RecordError::Write`] naming the file.
    pub fn end_run(&mut self, end: &RunEnd) -> Result<(), RecordError> {
        let inner = self.inner();
        let entries = BTreeMap::from([
            ("t_ns".to_owned(), end.t_ns.to_string()),
            ("outcome".to_owned(), end.outcome.clone()),
            (
                "aborted".to_owned(),
                end.aborted.clone().unwrap_or_default(),
            ),
            ("frames".to_owned(), inner.frames.to_string()),
        ]);
        let written = inner.mcap.metadata(END_OF_RUN, &entries);
        written.map_err(inner.mcap_err())?;
        inner.flush()
    }

    /// Closes the current MCAP chunk and writes everything out, so that a reader (or a
    /// crash) sees all records so far. [`Recording::frame`] and friends do this
    /// periodically; call it before something risky.
    ///
    /// # Errors
    /// [`RecordError::McapWrite`] or [`RecordError::Write`] naming the file.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.inner().flush()
    }

    /// Finishes the recording: the `effector-hil.result` metadata, the MCAP summary and
    /// index, the candump log flushed, the SVG plot drawn.
    ///
    /// # Errors
    /// The first error met; the other files are still finished.
    pub fn finish(mut self) -> Result<RecordingFiles, RecordError> {
        let inner = self
            .inner
            .take()
            .expect("a Recording is only emptied by finish(self) or drop");
        inner.finish()
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        if let Some(inner) = self.inner.take() {
            let _ = inner.finish();
        }
    }
}

impl Inner {
    fn mcap_err(&self) -> impl Fn(std::io::Error) -> RecordError + '_ {
        |source| RecordError::McapWrite {
            path: self.files.mcap.clone(),
            source,
        }
    }

    /// Writes a message on `channel_id` whose data `encode` appends.
    fn write(
        &mut self,
        channel_id: u16,
        t_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), RecordError> {
        let sequence = self.sequence;
        self.sequence = self.sequence.wrapping_add(1);
        let result = match &mut self.tap {
            None => self.mcap.message(channel_id, sequence, t_ns, encode),
            Some(t) => {
                t.scratch.clear();
                encode(&mut t.scratch);
                if let Some(topic) = t.topics.get(&channel_id) {
                    t.tap.message(topic, t_ns, &t.scratch);
                }
                let data = &t.scratch;
                self.mcap
                    .message(channel_id, sequence, t_ns, |b| b.extend_from_slice(data))
            }
        };
        result.map_err(self.mcap_err())
    }

    fn decoded_channel(
        &mut self,
        spec: &'static can_protocol::catalog::MessageSpec,
    ) -> Result<u16, RecordError> {
        self.signal_channel(spec, false)
    }

    fn predicted_channel(
        &mut self,
        spec: &'static can_protocol::catalog::MessageSpec,
    ) -> Result<u16, RecordError> {
        self.signal_channel(spec, true)
    }

    /// `/can/<Message>`, or `/twin/<Message>` for predictions: one schema per message
    /// for both, added on first sight.
    fn signal_channel(
        &mut self,
        spec: &'static can_protocol::catalog::MessageSpec,
        predicted: bool,
    ) -> Result<u16, RecordError> {
        let known = if predicted {
            &self.channels.predicted
        } else {
            &self.channels.decoded
        };
        if let Some(&id) = known.get(&spec.id) {
            return Ok(id);
        }
        let channel = ChannelSpec::signals(spec, predicted);
        let added = add_channel(&mut self.mcap, &channel);
        let id = added.map_err(self.mcap_err())?;
        let known = if predicted {
            &mut self.channels.predicted
        } else {
            &mut self.channels.decoded
        };
        known.insert(spec.id, id);
        if let Some(t) = &mut self.tap {
            t.topics.insert(id, channel.topic);
        }
        Ok(id)
    }

    /// Flushes if a verdict was recorded since the last flush: called before the next
    /// frame or pose, so that a burst of verdicts costs one flush.
    fn flush_verdicts(&mut self) -> Result<(), RecordError> {
        if self.verdict_unflushed {
            self.flush()?;
        }
        Ok(())
    }

    fn maybe_flush(&mut self, t_ns: u64) -> Result<(), RecordError> {
        if t_ns >= self.next_flush_ns {
            self.next_flush_ns = t_ns.saturating_add(FLUSH_PERIOD_NS);
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), RecordError> {
        self.verdict_unflushed = false;
        let result = self.mcap.flush();
        result.map_err(self.mcap_err())?;
        self.candump.flush().map_err(|source| RecordError::Write {
            path: self.files.candump.clone(),
            source,
        })
    }

    fn finish(self) -> Result<RecordingFiles, RecordError> {
        let metadata = BTreeMap::from([
            ("frames".to_owned(), self.frames.to_string()),
            ("poses".to_owned(), self.poses.to_string()),
            ("checks_passed".to_owned(), self.passed.to_string()),
            ("checks_failed".to_owned(), self.failed.to_string()),
        ]);
        let Self {
            files,
            mut mcap,
            mut candump,
            plot,
            ..
        } = self;
        let mcap_err = |source| RecordError::McapWrite {
            path: files.mcap.clone(),
            source,
        };
        let mut first = mcap
            .metadata(RESULT_METADATA, &metadata)
            .map_err(mcap_err)
            .err();
        // The summary goes on even after a failed write: the file's end is what makes it
        // quick to open.
        if let Err(e) = mcap.finish().map_err(mcap_err) {
            first.get_or_insert(e);
        }
        if let Err(source) = candump.flush() {
            first.get_or_insert(RecordError::Write {
                path: files.candump.clone(),
                source,
            });
        }
        if let Some(Err(e)) = plot.map(|p| p.draw()) {
            first.get_or_insert(e);
        }
        match first {
            Some(e) => Err(e),
            None => Ok(files),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::file_stem;

    #[test]
    fn scenario_names_stay_inside_the_output_folder() {
        assert_eq!(file_stem("grasp"), "grasp");
        assert_eq!(file_stem("full-cycle_2.v1"), "full-cycle_2.v1");
        assert_eq!(file_stem("../../etc/passwd"), ".._.._etc_passwd");
        assert_eq!(file_stem(".."), "recording");
        assert_eq!(file_stem("tip contact (3 mm)"), "tip_contact__3_mm_");
    }
}
