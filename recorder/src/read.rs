//! Reading a recording's MCAP back, front to back, every record checked: [`McapReader`].
//!
//! What is verified, with the `mcap` crate's streaming reader
//! (`mcap::sans_io::LinearReader`) doing the framing and the section CRCs:
//! - the magic at both ends, every record's framing, and no bytes after the closing magic;
//! - the CRC of every chunk (prevalidated: a damaged chunk yields no messages), of the
//!   data section (in data end) and of the summary (in the footer), of each attachment;
//! - every record parses, lies in a section where it may (the header first; schemas,
//!   channels and messages in chunks; index records only in the summary), and the
//!   summary's statistics count the messages and chunks that were read;
//! - every message is on a channel defined before it (whose schema was defined before
//!   that); every `/can/raw` message decodes to a classic CAN frame (≤ 8 bytes, a valid
//!   ID, direction `tx` or `rx`) at a time no earlier than the frame before it; every
//!   `/verdicts` message parses;
//! - the recorder's own records: each metadata name once, nothing recorded after the
//!   end-of-run record ([`END_OF_RUN`]), and the frame counts of it and of
//!   `effector-hil.result` equal to the frames read before them.
//!
//! Damage of any of these kinds is a [`RecordError::McapCorrupt`] naming the byte offset
//! and the record (and the chunk and record in it). A file that merely ends early — cut
//! inside a record or before its summary, the way a killed process leaves it — is read up
//! to its last whole record and reported by [`McapReader::shortfalls`], as is a whole file
//! without the end-of-run record. Memory stays within about two records (the largest a
//! chunk), whatever the file's size.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame as _, Id, StandardId};
use mcap::McapError;
use mcap::read::ChannelAccumulator;
use mcap::records::{MessageHeader, Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::Deserialize;

use crate::{END_OF_RUN, RAW_TOPIC, RESULT_METADATA, RecordError, Shortfall, Verdict, proto};

/// A record longer than this (or than the file) is damage, not data.
pub const MAX_RECORD_BYTES: u64 = 64 << 20;
/// Opcode and length field of every record.
const FRAMING: u64 = 9;
const MAGIC_LEN: u64 = mcap::MAGIC.len() as u64;

/// A `/can/raw` message read back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct McapFrame {
    /// Log time, ns.
    pub t_ns: u64,
    /// Sent by the harness (else received).
    pub tx: bool,
    /// The frame.
    pub frame: CanFrame,
    /// Byte offset of its message record in the file.
    pub offset: u64,
}

/// What an MCAP recording yields, in file order.
#[derive(Debug, Clone, PartialEq)]
pub enum McapItem {
    /// A raw CAN frame (`/can/raw`).
    Frame(McapFrame),
    /// A step's or check's verdict (`/verdicts`).
    Verdict(Verdict),
    /// A metadata record.
    Metadata {
        /// Its name (`effector-hil`, …).
        name: String,
        /// Its entries.
        entries: BTreeMap<String, String>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Topic {
    Raw,
    Verdicts,
    Other,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    Data,
    Summary,
    Footer,
}

/// Where a record is, for error messages.
#[derive(Debug, Clone, Copy)]
struct Place {
    offset: u64,
    /// Ordinal of the top-level record (1-based) and its opcode.
    record: u64,
    opcode: Option<u8>,
    /// A chunk, or a record in one: the chunk's ordinal.
    chunk: Option<u64>,
    /// A record in a chunk: its ordinal in it and its opcode.
    inner: Option<(u64, u8)>,
}

fn kind(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => "unknown",
    }
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some((n, o)) = self.inner {
            write!(f, "record {n} ({}, opcode {o:#04x}) of ", kind(o))?;
        }
        match (self.chunk, self.opcode) {
            (Some(c), _) => write!(f, "chunk {c} (record {})", self.record),
            (None, Some(o)) => write!(f, "record {} ({}, opcode {o:#04x})", self.record, kind(o)),
            (None, None) => write!(f, "record {}", self.record),
        }
    }
}

/// The records of the chunk being read.
enum ChunkRecords {
    /// Uncompressed: the chunk record's body, the records' range in it, and where the
    /// body starts in the file (so every record has its byte offset).
    Raw {
        body: Vec<u8>,
        pos: usize,
        end: usize,
        base: u64,
    },
    /// Compressed: decompressed and parsed by the `mcap` crate (CRC checked), in order.
    Parsed(VecDeque<Record<'static>>),
}

struct OpenChunk {
    /// The chunk record's place.
    place: Place,
    /// Records read from it.
    read: u64,
    records: ChunkRecords,
}

/// An MCAP recording, read front to back: an iterator of [`McapItem`]s (see the
/// [module docs](self) for what is checked), then [`McapReader::shortfalls`].
pub struct McapReader {
    path: PathBuf,
    file: BufReader<File>,
    len: u64,
    /// The file ends with MCAP's closing magic: it claims to be whole, so a record running
    /// past its end is damage, not a cut.
    whole: bool,
    linear: LinearReader,
    /// The last top-level record's body (reused).
    buf: Vec<u8>,
    /// Offset of the next top-level record, and how many were read.
    next: u64,
    records: u64,
    chunks: u64,
    chunk: Option<OpenChunk>,
    section: Section,
    channels: ChannelAccumulator<'static>,
    topics: HashMap<u16, Topic>,
    metadata_names: Vec<String>,
    messages: u64,
    frames: u64,
    last_frame_ns: Option<u64>,
    ended: bool,
    shortfalls: Vec<Shortfall>,
    done: bool,
}

impl std::fmt::Debug for McapReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapReader")
            .field("path", &self.path)
            .field("next", &self.next)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl McapReader {
    /// Opens `path`.
    ///
    /// # Errors
    /// [`RecordError::Read`] if it cannot be read; [`RecordError::McapCorrupt`] if it does
    /// not start as an MCAP file does.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        let io = |source| RecordError::Read {
            path: path.to_owned(),
            source,
        };
        let mut file = crate::files::open_regular(path)?;
        let len = file.metadata().map_err(io)?.len();
        let mut start = [0u8; 8];
        let n = read_up_to(&mut file, &mut start).map_err(io)?;
        if !mcap::MAGIC.starts_with(&start[..n]) {
            return Err(RecordError::McapCorrupt {
                path: path.to_owned(),
                offset: 0,
                place: "the start magic".into(),
                reason: "no MCAP magic: not an MCAP file".into(),
            });
        }
        let mut end = [0u8; 8];
        let whole = len >= 2 * MAGIC_LEN
            && file.seek(SeekFrom::End(-8)).is_ok()
            && read_up_to(&mut file, &mut end).is_ok_and(|n| n == 8)
            && end == mcap::MAGIC;
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        // A whole file's records fit in it; a cut file's last one may not.
        let limit = if whole { len } else { MAX_RECORD_BYTES }.min(MAX_RECORD_BYTES);
        let options = LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true)
            .with_record_length_limit(usize::try_from(limit).unwrap_or(usize::MAX));
        Ok(Self {
            path: path.to_owned(),
            file: BufReader::with_capacity(256 * 1024, file),
            len,
            whole,
            linear: LinearReader::new_with_options(options),
            buf: Vec::new(),
            next: MAGIC_LEN,
            records: 0,
            chunks: 0,
            chunk: None,
            section: Section::Data,
            channels: ChannelAccumulator::default(),
            topics: HashMap::new(),
            metadata_names: Vec::new(),
            messages: 0,
            frames: 0,
            last_frame_ns: None,
            ended: false,
            shortfalls: Vec::new(),
            done: false,
        })
    }

    /// What the file is known to lack (empty: it is whole and the run reached its end).
    /// Final once the iterator has ended.
    pub fn shortfalls(&self) -> &[Shortfall] {
        &self.shortfalls
    }

    /// `/can/raw` frames read so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The log time of the last frame read.
    pub fn last_frame_ns(&self) -> Option<u64> {
        self.last_frame_ns
    }

    fn corrupt(&self, place: Place, reason: impl Into<String>) -> RecordError {
        RecordError::McapCorrupt {
            path: self.path.clone(),
            offset: place.offset,
            place: place.to_string(),
            reason: reason.into(),
        }
    }

    /// The place of the next top-level record.
    fn next_place(&self, opcode: Option<u8>) -> Place {
        Place {
            offset: self.next,
            record: self.records + 1,
            opcode,
            chunk: (opcode == Some(op::CHUNK) && self.section == Section::Data)
                .then_some(self.chunks + 1),
            inner: None,
        }
    }

    fn step(&mut self) -> Result<Option<McapItem>, RecordError> {
        loop {
            if let Some(mut chunk) = self.chunk.take() {
                match self.next_in_chunk(&mut chunk)? {
                    Some(Some(item)) => {
                        self.chunk = Some(chunk);
                        return Ok(Some(item));
                    }
                    Some(None) => self.chunk = Some(chunk),
                    None => {}
                }
                continue;
            }
            let Some(opcode) = self.next_record()? else {
                self.finish();
                return Ok(None);
            };
            let place = Place {
                offset: self.next - FRAMING - self.buf.len() as u64,
                record: self.records,
                opcode: Some(opcode),
                chunk: (opcode == op::CHUNK).then_some(self.chunks + 1),
                inner: None,
            };
            let body = std::mem::take(&mut self.buf);
            let item = self.top_level(place, opcode, &body);
            self.buf = body;
            if let Some(item) = item? {
                return Ok(Some(item));
            }
        }
    }

    /// The next top-level record into `self.buf`: its opcode, or `None` at the end of the
    /// file (whole, or cut: then the shortfall is noted).
    fn next_record(&mut self) -> Result<Option<u8>, RecordError> {
        loop {
            let event = match self.linear.next_event() {
                None => return Ok(None),
                Some(Ok(LinearReadEvent::ReadRequest(need))) => {
                    let into = self.linear.insert(need);
                    let got =
                        read_up_to(&mut self.file, into).map_err(|source| RecordError::Read {
                            path: self.path.clone(),
                            source,
                        })?;
                    self.linear.notify_read(got);
                    continue;
                }
                Some(Ok(LinearReadEvent::Record { opcode, data })) => {
                    self.buf.clear();
                    self.buf.extend_from_slice(data);
                    Ok(opcode)
                }
                Some(Err(e)) => Err(e),
            };
            return match event {
                Ok(opcode) => {
                    self.records += 1;
                    self.next += FRAMING + self.buf.len() as u64;
                    Ok(Some(opcode))
                }
                Err(McapError::UnexpectedEof) if !self.whole => {
                    self.cut();
                    Ok(None)
                }
                Err(e) => Err(self.framing_error(&e)),
            };
        }
    }

    /// Opcode and declared length of the record at `at`, as far as the file has them.
    fn header_at(&mut self, at: u64) -> (Option<u8>, Option<u64>) {
        let mut head = [0u8; FRAMING as usize];
        let n = self
            .file
            .seek(SeekFrom::Start(at))
            .and_then(|_| read_up_to(&mut self.file, &mut head))
            .unwrap_or(0);
        let opcode = (n >= 1).then_some(head[0]);
        let declared = <[u8; 8]>::try_from(&head[1..])
            .ok()
            .filter(|_| n == head.len())
            .map(|b| u64::from_le_bytes(b).saturating_add(FRAMING));
        (opcode, declared)
    }

    /// The file ends early: what was skipped.
    fn cut(&mut self) {
        if self.records == 0 && self.len < MAGIC_LEN {
            self.shortfalls.push(Shortfall::McapCut {
                offset: 0,
                kind: Some("magic"),
                chunk: None,
                into: self.len,
                declared: Some(MAGIC_LEN),
            });
            return;
        }
        let offset = self.next;
        let into = self.len.saturating_sub(offset);
        let (opcode, declared) = self.header_at(offset);
        let kind = match self.section {
            Section::Footer => Some("closing magic"),
            _ => opcode.map(kind),
        };
        self.shortfalls.push(Shortfall::McapCut {
            offset,
            kind: kind.filter(|_| into > 0),
            chunk: (opcode == Some(op::CHUNK) && self.section == Section::Data)
                .then_some(self.chunks + 1),
            into,
            declared: declared.filter(|_| self.section != Section::Footer),
        });
    }

    fn framing_error(&mut self, e: &McapError) -> RecordError {
        let (opcode, declared) = self.header_at(self.next);
        let place = self.next_place(opcode);
        let reason = match e {
            McapError::UnexpectedEof => format!(
                "it declares {} bytes, but the file (which ends with MCAP's closing magic, so it claims to be whole) has {} from there: a length is wrong",
                declared.unwrap_or(0),
                self.len.saturating_sub(self.next)
            ),
            McapError::RecordTooLarge { len, .. } if self.whole => format!(
                "impossible length: it declares {len} bytes, more than the whole file's {}",
                self.len
            ),
            McapError::RecordTooLarge { len, .. } => format!(
                "impossible length: it declares {len} bytes, more than any record's limit of {MAX_RECORD_BYTES}"
            ),
            e => e.to_string(),
        };
        self.corrupt(place, reason)
    }

    /// A top-level record.
    fn top_level(
        &mut self,
        place: Place,
        opcode: u8,
        body: &[u8],
    ) -> Result<Option<McapItem>, RecordError> {
        if (place.record == 1) != (opcode == op::HEADER) {
            return Err(self.corrupt(place, "the header must be the first record, and only it"));
        }
        let allowed: &[u8] = match self.section {
            Section::Data => &[
                op::HEADER,
                op::SCHEMA,
                op::CHANNEL,
                op::MESSAGE,
                op::CHUNK,
                op::MESSAGE_INDEX,
                op::ATTACHMENT,
                op::METADATA,
                op::DATA_END,
            ],
            Section::Summary => &[
                op::SCHEMA,
                op::CHANNEL,
                op::STATISTICS,
                op::CHUNK_INDEX,
                op::ATTACHMENT_INDEX,
                op::METADATA_INDEX,
                op::SUMMARY_OFFSET,
                op::FOOTER,
            ],
            Section::Footer => &[],
        };
        if !allowed.contains(&opcode) {
            let section = match self.section {
                Section::Data => "the data section",
                Section::Summary => "the summary",
                Section::Footer => "the end of the file",
            };
            return Err(self.corrupt(place, format!("a {} record in {section}", kind(opcode))));
        }
        let record = parse(opcode, body).map_err(|e| self.corrupt(place, e))?;
        match record {
            Record::Chunk { header, data } => {
                self.chunks += 1;
                let records = self.chunk_records(place, header, &data)?;
                let records = match records {
                    Some(parsed) => ChunkRecords::Parsed(parsed),
                    None => {
                        // Uncompressed: walked in place. The records follow the header's
                        // times, sizes, CRC, empty compression name and size (40 bytes).
                        let start = 40;
                        let end = start + data.len();
                        ChunkRecords::Raw {
                            body: body.to_vec(),
                            pos: start,
                            end,
                            base: place.offset + FRAMING,
                        }
                    }
                };
                self.chunk = Some(OpenChunk {
                    place,
                    read: 0,
                    records,
                });
                Ok(None)
            }
            record => self.on_record(place, record),
        }
    }

    /// A chunk's records: `None` for an uncompressed chunk (its CRC checked here, walked
    /// in place), else all of them, decompressed and checked by the `mcap` crate.
    fn chunk_records(
        &self,
        place: Place,
        header: mcap::records::ChunkHeader,
        data: &[u8],
    ) -> Result<Option<VecDeque<Record<'static>>>, RecordError> {
        if header.compression.is_empty() {
            if header.uncompressed_size != data.len() as u64 {
                return Err(self.corrupt(
                    place,
                    format!(
                        "uncompressed chunk of {} bytes declares {} uncompressed",
                        data.len(),
                        header.uncompressed_size
                    ),
                ));
            }
            let crc = crc32fast::hash(data);
            if header.uncompressed_crc != 0 && crc != header.uncompressed_crc {
                return Err(self.corrupt(
                    place,
                    format!(
                        "chunk CRC mismatch: it says {:08X}, its records hash to {crc:08X}",
                        header.uncompressed_crc
                    ),
                ));
            }
            return Ok(None);
        }
        if header.uncompressed_size > MAX_RECORD_BYTES {
            return Err(self.corrupt(place, "impossible uncompressed chunk size"));
        }
        let reader = mcap::read::ChunkReader::new(header, data)
            .map_err(|e| self.corrupt(place, e.to_string()))?;
        let mut out = VecDeque::new();
        for (n, r) in reader.enumerate() {
            out.push_back(r.map(Record::into_owned).map_err(|e| {
                self.corrupt(
                    place,
                    format!("compressed chunk, its record {}: {e}", n + 1),
                )
            })?);
        }
        Ok(Some(out))
    }

    /// The next record of `chunk`: `Some(item or nothing)`, or `None` when it is done.
    fn next_in_chunk(
        &mut self,
        chunk: &mut OpenChunk,
    ) -> Result<Option<Option<McapItem>>, RecordError> {
        let n = chunk.read + 1;
        let mut place = chunk.place;
        let record = match &mut chunk.records {
            ChunkRecords::Parsed(records) => {
                let Some(r) = records.pop_front() else {
                    return Ok(None);
                };
                place.inner = Some((n, r.opcode()));
                r
            }
            ChunkRecords::Raw {
                body,
                pos,
                end,
                base,
            } => {
                if *pos == *end {
                    return Ok(None);
                }
                place.offset = *base + *pos as u64;
                let (opcode, range) = match frame_in(&body[*pos..*end]) {
                    Ok(x) => x,
                    Err(e) => {
                        place.inner = Some((n, body[*pos]));
                        return Err(self.corrupt(place, e));
                    }
                };
                place.inner = Some((n, opcode));
                let record_body = &body[*pos + range.start..*pos + range.end];
                *pos += range.end;
                parse(opcode, record_body)
                    .map_err(|e| self.corrupt(place, e))?
                    .into_owned()
            }
        };
        chunk.read = n;
        if !matches!(
            record,
            Record::Schema { .. } | Record::Channel(_) | Record::Message { .. }
        ) {
            let what = kind(record.opcode());
            return Err(self.corrupt(place, format!("a {what} record inside a chunk")));
        }
        self.on_record(place, record).map(Some)
    }

    /// A record other than a chunk, in a place where it may be.
    fn on_record(
        &mut self,
        place: Place,
        record: Record<'_>,
    ) -> Result<Option<McapItem>, RecordError> {
        let bad = |this: &Self, e: McapError| this.corrupt(place, e.to_string());
        match record {
            Record::Schema { header, data } => {
                let added = self.channels.add_schema_from_slice(header, &data);
                added.map_err(|e| bad(self, e))?;
            }
            Record::Channel(channel) => {
                let (id, topic) = (channel.id, topic_of(&channel.topic));
                let added = self.channels.add_channel(channel);
                added.map_err(|e| bad(self, e))?;
                self.topics.insert(id, topic);
            }
            Record::Message { header, data } => return self.on_message(place, &header, &data),
            Record::Metadata(m) => return self.on_metadata(place, m).map(Some),
            Record::DataEnd(_) => self.section = Section::Summary,
            Record::Footer(_) => self.section = Section::Footer,
            Record::Statistics(s)
                if (s.message_count, u64::from(s.chunk_count)) != (self.messages, self.chunks) =>
            {
                return Err(self.corrupt(
                    place,
                    format!(
                        "the statistics count {} messages in {} chunks, the data section holds {} in {}",
                        s.message_count, s.chunk_count, self.messages, self.chunks
                    ),
                ));
            }
            _ => {}
        }
        Ok(None)
    }

    fn on_message(
        &mut self,
        place: Place,
        header: &MessageHeader,
        data: &[u8],
    ) -> Result<Option<McapItem>, RecordError> {
        let Some(&topic) = self.topics.get(&header.channel_id) else {
            return Err(self.corrupt(
                place,
                format!(
                    "a message on channel {}, which no channel record before it defines",
                    header.channel_id
                ),
            ));
        };
        self.messages += 1;
        if topic == Topic::Other {
            return Ok(None);
        }
        if self.ended {
            return Err(self.corrupt(place, "a message recorded after the end-of-run record"));
        }
        let t_ns = header.log_time;
        if topic == Topic::Verdicts {
            let v: VerdictIn = serde_json::from_slice(data).map_err(|e| {
                self.corrupt(place, format!("a /verdicts message does not parse: {e}"))
            })?;
            return Ok(Some(McapItem::Verdict(Verdict {
                t_ns,
                subject: crate::Subject::parse(&v.check),
                passed: v.passed,
                message: v.message,
            })));
        }
        let m = <proto::CanFrame as prost::Message>::decode(data).map_err(|e| {
            self.corrupt(place, format!("a {RAW_TOPIC} message does not decode: {e}"))
        })?;
        let (tx, frame) =
            to_frame(m).map_err(|e| self.corrupt(place, format!("a {RAW_TOPIC} message: {e}")))?;
        if let Some(last) = self.last_frame_ns.filter(|&last| t_ns < last) {
            return Err(self.corrupt(
                place,
                format!("time goes back: a {RAW_TOPIC} frame at {t_ns} ns after one at {last} ns"),
            ));
        }
        self.frames += 1;
        self.last_frame_ns = Some(t_ns);
        Ok(Some(McapItem::Frame(McapFrame {
            t_ns,
            tx,
            frame,
            offset: place.offset,
        })))
    }

    fn on_metadata(
        &mut self,
        place: Place,
        m: mcap::records::Metadata,
    ) -> Result<McapItem, RecordError> {
        if self.metadata_names.contains(&m.name) {
            return Err(self.corrupt(place, format!("a second `{}` metadata record", m.name)));
        }
        self.metadata_names.push(m.name.clone());
        if m.name == END_OF_RUN {
            self.ended = true;
        }
        // Both records count the frames before them (the end-of-run record, where given).
        let counts = m.name == RESULT_METADATA
            || (m.name == END_OF_RUN && m.metadata.contains_key("frames"));
        if counts {
            let counted = m.metadata.get("frames").and_then(|n| n.parse::<u64>().ok());
            if counted != Some(self.frames) {
                return Err(self.corrupt(
                    place,
                    format!(
                        "`{}` counts {} frames, the file holds {}",
                        m.name,
                        m.metadata.get("frames").map_or("no", String::as_str),
                        self.frames
                    ),
                ));
            }
        }
        Ok(McapItem::Metadata {
            name: m.name,
            entries: m.metadata,
        })
    }

    /// The end of a whole file, or of the readable part of a cut one.
    fn finish(&mut self) {
        self.done = true;
        if !self.ended {
            self.shortfalls.push(Shortfall::NoEndOfRun);
        }
    }
}

impl Iterator for McapReader {
    type Item = Result<McapItem, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = self.step();
        if item.is_err() {
            self.done = true;
        }
        item.transpose()
    }
}

fn topic_of(topic: &str) -> Topic {
    match topic {
        RAW_TOPIC => Topic::Raw,
        "/verdicts" => Topic::Verdicts,
        _ => Topic::Other,
    }
}

/// Reads into `buf` until it is full or the file ends: how much was read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// The framing of the record at the start of `bytes` (inside a chunk): its opcode and
/// its body's range.
fn frame_in(bytes: &[u8]) -> Result<(u8, std::ops::Range<usize>), String> {
    let (Some(&opcode), Some(len)) = (
        bytes.first(),
        bytes.get(1..9).and_then(|b| <[u8; 8]>::try_from(b).ok()),
    ) else {
        return Err(format!(
            "the chunk ends {} bytes into a record's opcode and length",
            bytes.len()
        ));
    };
    let len = u64::from_le_bytes(len);
    let room = bytes.len() - 9;
    match usize::try_from(len) {
        Ok(len) if len <= room => Ok((opcode, 9..9 + len)),
        _ => Err(format!(
            "impossible length: the record declares {len} bytes, the chunk has {room} left"
        )),
    }
}

/// `mcap::parse_record`, guarded against the one layout it would panic on (an
/// attachment too short for its CRC).
fn parse(opcode: u8, body: &[u8]) -> Result<Record<'_>, String> {
    if opcode == op::ATTACHMENT && !attachment_fits(body) {
        return Err("the attachment's fields do not fit its length".into());
    }
    match mcap::parse_record(opcode, body) {
        Ok(Record::Unknown { opcode, .. }) => Err(format!("unknown opcode {opcode:#04x}")),
        Ok(r) => Ok(r),
        Err(e) => Err(format!("the record does not parse: {e}")),
    }
}

/// Whether an attachment's fields (times, name, media type, data, CRC) fill its body.
fn attachment_fits(body: &[u8]) -> bool {
    let u32_at = |at: usize| -> Option<usize> {
        let b = body.get(at..at.checked_add(4)?)?;
        usize::try_from(u32::from_le_bytes(b.try_into().ok()?)).ok()
    };
    let fits = || -> Option<bool> {
        let name_end = 16usize.checked_add(4)?.checked_add(u32_at(16)?)?;
        let media_end = name_end.checked_add(4)?.checked_add(u32_at(name_end)?)?;
        let len = body.get(media_end..media_end.checked_add(8)?)?;
        let data = usize::try_from(u64::from_le_bytes(len.try_into().ok()?)).ok()?;
        Some(
            media_end
                .checked_add(8)?
                .checked_add(data)?
                .checked_add(4)?
                == body.len(),
        )
    };
    fits().unwrap_or(false)
}

fn to_frame(m: proto::CanFrame) -> Result<(bool, CanFrame), String> {
    let id: Id = if m.extended {
        ExtendedId::new(m.id)
            .ok_or("extended ID out of range")?
            .into()
    } else {
        let id = u16::try_from(m.id).map_err(|_| "standard ID out of range")?;
        StandardId::new(id)
            .ok_or("standard ID out of range")?
            .into()
    };
    let frame = if m.remote {
        if !m.data.is_empty() {
            return Err("a remote frame with data".into());
        }
        CanFrame::new_remote(id, usize::try_from(m.dlc).unwrap_or(usize::MAX))
            .ok_or("remote frame length over 8")?
    } else {
        CanFrame::new(id, &m.data)
            .ok_or_else(|| format!("{} data bytes, more than 8", m.data.len()))?
    };
    if frame.dlc() as u64 != u64::from(m.dlc) {
        return Err(format!("DLC {} but {} data bytes", m.dlc, frame.dlc()));
    }
    let tx = match m.dir.as_str() {
        "tx" => true,
        "rx" => false,
        other => return Err(format!("direction `{other}` is neither tx nor rx")),
    };
    Ok((tx, frame))
}

#[derive(Deserialize)]
struct VerdictIn {
    check: String,
    passed: bool,
    message: String,
}

/// A recording read whole (or as far as it goes), see [`read_mcap`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct McapRecording {
    /// The `/can/raw` frames, in file order (empty from [`scan_mcap`]).
    pub frames: Vec<McapFrame>,
    /// How many there are.
    pub frame_count: u64,
    /// The first and last frame's log time.
    pub frame_span_ns: Option<(u64, u64)>,
    /// The `/verdicts`, in file order.
    pub verdicts: Vec<Verdict>,
    /// The metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// What the file is known to lack (empty: whole, and the run reached its end).
    pub shortfalls: Vec<Shortfall>,
}

impl McapRecording {
    /// The scenario the recording says it ran (its `effector-hil` metadata).
    pub fn scenario_name(&self) -> Option<&str> {
        self.metadata
            .get(crate::RUN_METADATA)
            .and_then(|m| m.get("scenario"))
            .map(String::as_str)
    }
}

fn collect(path: &Path, keep_frames: bool) -> Result<McapRecording, RecordError> {
    let mut reader = McapReader::open(path)?;
    let mut out = McapRecording::default();
    for item in &mut reader {
        match item? {
            McapItem::Frame(f) => {
                let first = out.frame_span_ns.map_or(f.t_ns, |s| s.0);
                out.frame_span_ns = Some((first, f.t_ns));
                if keep_frames {
                    out.frames.push(f);
                }
            }
            McapItem::Verdict(v) => out.verdicts.push(v),
            McapItem::Metadata { name, entries } => {
                out.metadata.insert(name, entries);
            }
        }
    }
    out.frame_count = reader.frames();
    out.shortfalls = reader.shortfalls().to_vec();
    Ok(out)
}

/// Reads a recording's MCAP whole, every record checked ([`McapReader`]): frames,
/// verdicts, metadata, and what it lacks. For a file of any size, iterate a
/// [`McapReader`] instead (or [`scan_mcap`] first).
///
/// # Errors
/// [`RecordError::Read`] if it cannot be read, [`RecordError::McapCorrupt`] if it is
/// damaged. A file that ends early is not an error: see [`McapRecording::shortfalls`].
pub fn read_mcap(path: &Path) -> Result<McapRecording, RecordError> {
    collect(path, true)
}

/// As [`read_mcap`], but the frames are only counted: bounded memory for a file of any
/// size (a first pass, before the frames are streamed with a [`McapReader`]).
///
/// # Errors
/// As [`read_mcap`].
pub fn scan_mcap(path: &Path) -> Result<McapRecording, RecordError> {
    collect(path, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A recording written by the `mcap` crate's writer with zstd chunks, as
    /// `mcap compress` leaves one: `n` frames on `/can/raw` and the recorder's records.
    fn compressed(n: u64) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(4096))
            .create(&mut out)
            .unwrap();
        let schema = w
            .add_schema("effector.CanFrame", "protobuf", &proto::can_frame_schema())
            .unwrap();
        let raw = w
            .add_channel(schema, RAW_TOPIC, "protobuf", &BTreeMap::new())
            .unwrap();
        for i in 0..n {
            let frame = CanFrame::standard(0x210, &[i as u8; 8]).unwrap();
            let mut data = Vec::new();
            proto::encode_can_frame(&mut data, i * 1_000_000, &frame, "rx", "", "");
            let header = MessageHeader {
                channel_id: raw,
                sequence: i as u32,
                log_time: i * 1_000_000,
                publish_time: i * 1_000_000,
            };
            w.write_to_known_channel(&header, &data).unwrap();
        }
        for (name, frames) in [(END_OF_RUN, n), (RESULT_METADATA, n)] {
            let metadata = BTreeMap::from([("frames".to_owned(), frames.to_string())]);
            w.write_metadata(&mcap::records::Metadata {
                name: name.into(),
                metadata,
            })
            .unwrap();
        }
        w.finish().unwrap();
        drop(w);
        out.into_inner()
    }

    fn read(name: &str, bytes: &[u8]) -> Result<McapRecording, RecordError> {
        let path =
            std::env::temp_dir().join(format!("recorder-read-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let r = read_mcap(&path);
        let _ = std::fs::remove_file(&path);
        r
    }

    #[test]
    fn compressed_chunks_are_read_and_checked() {
        let bytes = compressed(2000);
        let r = read("zstd.mcap", &bytes).unwrap();
        assert_eq!((r.frame_count, r.shortfalls.len()), (2000, 0));
        assert_eq!(r.frames[1999].frame.data(), &[0xCF; 8]);
        // A byte of the third chunk's compressed data flipped: zstd's own check or the
        // chunk CRC catches it, and no frame of that chunk is used.
        let mut chunks = Vec::new();
        let mut at = 8;
        while bytes[at] != op::DATA_END {
            if bytes[at] == op::CHUNK {
                chunks.push(at);
            }
            at += 9 + u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        }
        assert!(chunks.len() > 3, "{}", chunks.len());
        let mut bad = bytes.clone();
        bad[chunks[2] + 9 + 60] ^= 0x01;
        let err = read("zstd-bad.mcap", &bad).unwrap_err().to_string();
        assert!(err.contains("chunk 3 (record"), "{err}");
    }
}
