//! A streaming MCAP writer for the recorder: records serialized straight into one buffer
//! per chunk, indexed and summarized as the [MCAP spec](https://mcap.dev/spec) says.
//!
//! Why not `mcap::Writer` (which this crate still uses to read): it serializes every
//! record field as its own write through three counting/CRC layers, and at two records
//! per CAN frame that was a quarter of the recorder's time, which ran longer than the
//! scenario itself (README, "Speed"). Here a message is appended to a `Vec`, the chunk's
//! CRC is taken once over it when the chunk closes, and the file sees one write per
//! chunk. The `mcap` crate's reader and Python's `mcap` package (CRCs validated) read
//! what this writes, in the tests.
//!
//! What it writes: magic, header; attachments and metadata as top-level records;
//! schemas and channels where they are added (top level, or inside the open chunk);
//! uncompressed chunks of schema, channel and message records, each followed by a
//! message index per channel; then data end (with the data section's CRC), the summary
//! (schemas, channels, statistics, chunk, attachment and metadata indexes, and a summary
//! offset per group), the footer (with the summary's CRC) and the closing magic.

use std::collections::BTreeMap;
use std::io::{self, Write};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// Little-endian serialization of MCAP's field types onto a byte buffer.
trait Put {
    fn u16(&mut self, v: u16);
    fn u32(&mut self, v: u32);
    fn u64(&mut self, v: u64);
    /// A `String` or `Bytes` field: u32 length, then the bytes.
    fn str(&mut self, s: &[u8]);
    /// A `Map<string, string>`: u32 byte length, then key/value strings.
    fn map(&mut self, entries: &BTreeMap<String, String>);
    /// A record: opcode, u64 length, then what `body` writes.
    fn record(&mut self, op: u8, body: impl FnOnce(&mut Self));
}

impl Put for Vec<u8> {
    fn u16(&mut self, v: u16) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn str(&mut self, s: &[u8]) {
        self.u32(len_u32(s.len()));
        self.extend_from_slice(s);
    }
    fn map(&mut self, entries: &BTreeMap<String, String>) {
        let at = self.len();
        self.u32(0);
        for (k, v) in entries {
            self.str(k.as_bytes());
            self.str(v.as_bytes());
        }
        patch_u32(self, at);
    }
    fn record(&mut self, op: u8, body: impl FnOnce(&mut Self)) {
        self.push(op);
        let at = self.len();
        self.u64(0);
        body(self);
        let len = (self.len() - at - 8) as u64;
        self[at..at + 8].copy_from_slice(&len.to_le_bytes());
    }
}

fn len_u32(n: usize) -> u32 {
    u32::try_from(n).expect("MCAP strings and maps are shorter than 4 GiB here")
}

/// Writes the byte length of what follows the u32 at `at` into it.
fn patch_u32(buf: &mut [u8], at: usize) {
    let len = len_u32(buf.len() - at - 4);
    buf[at..at + 4].copy_from_slice(&len.to_le_bytes());
}

/// The open chunk.
#[derive(Default)]
struct Chunk {
    /// Its records, uncompressed.
    records: Vec<u8>,
    /// (first, last) message log time.
    bounds: Option<(u64, u64)>,
    /// Per channel, (log time, offset in `records`) of its messages in this chunk; the
    /// vectors are kept (emptied) from chunk to chunk.
    index: BTreeMap<u16, Vec<(u64, u64)>>,
}

/// A time span that grows to include `t`.
fn widen(bounds: &mut Option<(u64, u64)>, t: u64) {
    *bounds = Some(match *bounds {
        None => (t, t),
        Some((lo, hi)) => (lo.min(t), hi.max(t)),
    });
}

/// An MCAP file being written to `out`. Call [`McapWriter::finish`]: without it the file
/// has no summary (still readable linearly up to the last [`McapWriter::flush`]).
pub(crate) struct McapWriter<W: Write> {
    out: W,
    /// A write to `out` failed: nothing more is written, so the file stays what it was up
    /// to the last complete record written (readable linearly, as after a crash), rather
    /// than going on at offsets that no longer match it.
    broken: bool,
    /// Bytes written to `out` so far: the offset of the next record.
    offset: u64,
    /// CRC-32 of every byte written so far: the data section's, at data end.
    data_crc: crc32fast::Hasher,
    chunk: Chunk,
    /// A chunk is closed before a message once its records exceed this.
    chunk_size: usize,
    /// Scratch for top-level records.
    scratch: Vec<u8>,
    next_schema_id: u16,
    next_channel_id: u16,
    // The summary's groups, serialized as they grow, and their record counts (schemas and
    // channels are counted by their next IDs).
    schemas: Vec<u8>,
    channels: Vec<u8>,
    chunk_indexes: Vec<u8>,
    chunk_count: u32,
    attachment_indexes: Vec<u8>,
    attachment_count: u32,
    metadata_indexes: Vec<u8>,
    metadata_count: u32,
    message_bounds: Option<(u64, u64)>,
    channel_message_counts: BTreeMap<u16, u64>,
}

impl<W: Write> McapWriter<W> {
    /// Writes the magic and the header record.
    pub(crate) fn new(out: W, profile: &str, library: &str, chunk_size: usize) -> io::Result<Self> {
        let mut w = Self {
            out,
            broken: false,
            offset: 0,
            data_crc: crc32fast::Hasher::new(),
            chunk: Chunk::default(),
            chunk_size,
            scratch: Vec::with_capacity(4096),
            next_schema_id: 1,
            next_channel_id: 1,
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk_indexes: Vec::new(),
            chunk_count: 0,
            attachment_indexes: Vec::new(),
            attachment_count: 0,
            metadata_indexes: Vec::new(),
            metadata_count: 0,
            message_bounds: None,
            channel_message_counts: BTreeMap::new(),
        };
        w.write_out(MAGIC)?;
        w.scratch.clear();
        w.scratch.record(op::HEADER, |b| {
            b.str(profile.as_bytes());
            b.str(library.as_bytes());
        });
        w.write_scratch()?;
        Ok(w)
    }

    /// An error if an earlier write failed.
    fn intact(&self) -> io::Result<()> {
        if self.broken {
            return Err(io::Error::other(
                "an earlier write to this file failed; nothing after it was written",
            ));
        }
        Ok(())
    }

    fn write_out(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.intact()?;
        if let Err(e) = self.out.write_all(bytes) {
            self.broken = true;
            return Err(e);
        }
        self.data_crc.update(bytes);
        self.offset += bytes.len() as u64;
        Ok(())
    }

    fn write_scratch(&mut self) -> io::Result<()> {
        let scratch = std::mem::take(&mut self.scratch);
        let r = self.write_out(&scratch);
        self.scratch = scratch;
        r
    }

    /// Where a schema or channel record goes: into the open chunk, or at the top level if
    /// there is none (so a reader meets it before the messages that use it, either way).
    fn put_definition(&mut self, record: impl Fn(&mut Vec<u8>)) -> io::Result<()> {
        if self.chunk.records.is_empty() {
            self.scratch.clear();
            record(&mut self.scratch);
            self.write_scratch()
        } else {
            record(&mut self.chunk.records);
            Ok(())
        }
    }

    /// Adds a schema: its ID (from 1).
    pub(crate) fn add_schema(
        &mut self,
        name: &str,
        encoding: &str,
        data: &[u8],
    ) -> io::Result<u16> {
        let id = self.next_schema_id;
        self.next_schema_id += 1;
        let record = |b: &mut Vec<u8>| {
            b.record(op::SCHEMA, |b| {
                b.u16(id);
                b.str(name.as_bytes());
                b.str(encoding.as_bytes());
                b.str(data);
            });
        };
        record(&mut self.schemas);
        self.put_definition(record)?;
        Ok(id)
    }

    /// Adds a channel on `topic` with schema `schema_id`: its ID (from 1).
    pub(crate) fn add_channel(
        &mut self,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
    ) -> io::Result<u16> {
        let id = self.next_channel_id;
        self.next_channel_id += 1;
        let record = |b: &mut Vec<u8>| {
            b.record(op::CHANNEL, |b| {
                b.u16(id);
                b.u16(schema_id);
                b.str(topic.as_bytes());
                b.str(message_encoding.as_bytes());
                b.map(&BTreeMap::new());
            });
        };
        record(&mut self.channels);
        self.put_definition(record)?;
        Ok(id)
    }

    /// Appends a message on `channel_id` whose data `encode` appends to the buffer it is
    /// given (and nothing else). Closes the open chunk first if it is full.
    pub(crate) fn message(
        &mut self,
        channel_id: u16,
        sequence: u32,
        log_time: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> io::Result<()> {
        self.intact()?;
        if self.chunk.records.len() > self.chunk_size {
            self.finish_chunk()?;
        }
        let offset = self.chunk.records.len() as u64;
        self.chunk.records.record(op::MESSAGE, |b| {
            b.u16(channel_id);
            b.u32(sequence);
            b.u64(log_time);
            b.u64(log_time);
            encode(b);
        });
        self.chunk
            .index
            .entry(channel_id)
            .or_default()
            .push((log_time, offset));
        widen(&mut self.chunk.bounds, log_time);
        widen(&mut self.message_bounds, log_time);
        *self.channel_message_counts.entry(channel_id).or_insert(0) += 1;
        Ok(())
    }

    /// Writes an attachment (top level: the open chunk is closed first).
    pub(crate) fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> io::Result<()> {
        self.finish_chunk()?;
        let start = self.offset;
        self.scratch.clear();
        self.scratch.record(op::ATTACHMENT, |b| {
            let fields = b.len();
            b.u64(0); // log time
            b.u64(0); // create time
            b.str(name.as_bytes());
            b.str(media_type.as_bytes());
            b.u64(data.len() as u64);
            b.extend_from_slice(data);
            let crc = crc32fast::hash(&b[fields..]);
            b.u32(crc);
        });
        let length = self.scratch.len() as u64;
        self.write_scratch()?;
        self.attachment_indexes.record(op::ATTACHMENT_INDEX, |b| {
            b.u64(start);
            b.u64(length);
            b.u64(0);
            b.u64(0);
            b.u64(data.len() as u64);
            b.str(name.as_bytes());
            b.str(media_type.as_bytes());
        });
        self.attachment_count += 1;
        Ok(())
    }

    /// Writes a metadata record (top level: the open chunk is closed first).
    pub(crate) fn metadata(
        &mut self,
        name: &str,
        entries: &BTreeMap<String, String>,
    ) -> io::Result<()> {
        self.finish_chunk()?;
        let start = self.offset;
        self.scratch.clear();
        self.scratch.record(op::METADATA, |b| {
            b.str(name.as_bytes());
            b.map(entries);
        });
        let length = self.scratch.len() as u64;
        self.write_scratch()?;
        self.metadata_indexes.record(op::METADATA_INDEX, |b| {
            b.u64(start);
            b.u64(length);
            b.str(name.as_bytes());
        });
        self.metadata_count += 1;
        Ok(())
    }

    /// Closes the open chunk (if it holds anything): the chunk record, then a message
    /// index per channel in it.
    fn finish_chunk(&mut self) -> io::Result<()> {
        if self.chunk.records.is_empty() {
            return Ok(());
        }
        let records = std::mem::take(&mut self.chunk.records);
        let (start_ns, end_ns) = self.chunk.bounds.take().unwrap_or((0, 0));
        let size = records.len() as u64;
        let chunk_start = self.offset;
        self.scratch.clear();
        self.scratch.push(op::CHUNK);
        // Length: times, sizes, CRC, the empty compression string, the records.
        self.scratch.u64(8 + 8 + 8 + 4 + 4 + 8 + size);
        self.scratch.u64(start_ns);
        self.scratch.u64(end_ns);
        self.scratch.u64(size);
        self.scratch.u32(crc32fast::hash(&records));
        self.scratch.str(b"");
        self.scratch.u64(size);
        let written = self.write_scratch().and_then(|()| self.write_out(&records));
        self.chunk.records = records;
        self.chunk.records.clear();
        if written.is_err() {
            self.chunk.index.values_mut().for_each(Vec::clear);
        }
        written?;
        let chunk_length = self.offset - chunk_start;

        let index_start = self.offset;
        let mut offsets = Vec::new();
        self.scratch.clear();
        for (&channel, entries) in &mut self.chunk.index {
            if entries.is_empty() {
                continue;
            }
            offsets.push((channel, index_start + self.scratch.len() as u64));
            self.scratch.record(op::MESSAGE_INDEX, |b| {
                b.u16(channel);
                b.u32(len_u32(entries.len() * 16));
                for &(t, at) in entries.iter() {
                    b.u64(t);
                    b.u64(at);
                }
            });
            entries.clear();
        }
        let index_length = self.scratch.len() as u64;
        self.write_scratch()?;

        self.chunk_indexes.record(op::CHUNK_INDEX, |b| {
            b.u64(start_ns);
            b.u64(end_ns);
            b.u64(chunk_start);
            b.u64(chunk_length);
            b.u32(len_u32(offsets.len() * 10));
            for (channel, at) in offsets {
                b.u16(channel);
                b.u64(at);
            }
            b.u64(index_length);
            b.str(b"");
            b.u64(size);
            b.u64(size);
        });
        self.chunk_count += 1;
        Ok(())
    }

    /// Closes the open chunk and flushes `out`: everything so far reaches the file.
    pub(crate) fn flush(&mut self) -> io::Result<()> {
        self.intact()?;
        self.finish_chunk()?;
        self.out.flush()
    }

    /// Closes the open chunk, writes data end, the summary, the footer and the closing
    /// magic, and flushes `out`.
    pub(crate) fn finish(mut self) -> io::Result<W> {
        self.intact()?;
        self.finish_chunk()?;
        self.scratch.clear();
        let data_crc = self.data_crc.clone().finalize();
        self.scratch.record(op::DATA_END, |b| b.u32(data_crc));
        self.write_scratch()?;

        let summary_start = self.offset;
        let mut statistics = Vec::new();
        let (start_ns, end_ns) = self.message_bounds.unwrap_or((0, 0));
        statistics.record(op::STATISTICS, |b| {
            b.u64(self.channel_message_counts.values().sum());
            // IDs are handed out from 1, in order.
            b.u16(self.next_schema_id - 1);
            b.u32(u32::from(self.next_channel_id - 1));
            b.u32(self.attachment_count);
            b.u32(self.metadata_count);
            b.u32(self.chunk_count);
            b.u64(start_ns);
            b.u64(end_ns);
            b.u32(len_u32(self.channel_message_counts.len() * 10));
            for (&channel, &n) in &self.channel_message_counts {
                b.u16(channel);
                b.u64(n);
            }
        });
        let mut summary = Vec::new();
        let mut offsets = Vec::new();
        for (group_op, group) in [
            (op::SCHEMA, &self.schemas),
            (op::CHANNEL, &self.channels),
            (op::STATISTICS, &statistics),
            (op::CHUNK_INDEX, &self.chunk_indexes),
            (op::ATTACHMENT_INDEX, &self.attachment_indexes),
            (op::METADATA_INDEX, &self.metadata_indexes),
        ] {
            if group.is_empty() {
                continue;
            }
            let group_start = summary_start + summary.len() as u64;
            summary.extend_from_slice(group);
            offsets.record(op::SUMMARY_OFFSET, |b| {
                b.push(group_op);
                b.u64(group_start);
                b.u64(group.len() as u64);
            });
        }
        let summary_offset_start = summary_start + summary.len() as u64;
        summary.extend_from_slice(&offsets);
        summary.push(op::FOOTER);
        summary.u64(8 + 8 + 4);
        summary.u64(summary_start);
        summary.u64(summary_offset_start);
        let summary_crc = crc32fast::hash(&summary);
        summary.u32(summary_crc);
        summary.extend_from_slice(MAGIC);
        self.write_out(&summary)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file with everything this writer writes, in small chunks, read back by the
    /// `mcap` crate's readers.
    fn sample(chunk_size: usize) -> Vec<u8> {
        let mut w = McapWriter::new(Vec::new(), "", "test", chunk_size).unwrap();
        w.attach("scenario.yaml", "application/yaml", b"name: demo\n")
            .unwrap();
        w.metadata(
            "effector-hil",
            &BTreeMap::from([("seed".to_owned(), "7".to_owned())]),
        )
        .unwrap();
        let s = w.add_schema("effector.A", "jsonschema", b"{}").unwrap();
        let a = w.add_channel(s, "/a", "json").unwrap();
        for i in 0..100u64 {
            w.message(a, i as u32, i * 1000, |b| {
                b.extend_from_slice(format!("{{\"i\":{i}}}").as_bytes())
            })
            .unwrap();
            if i == 40 {
                // A channel added mid-chunk, as the decoded /can/<Message> channels are.
                let s2 = w
                    .add_schema("effector.B", "jsonschema", b"{\"type\":\"object\"}")
                    .unwrap();
                let b = w.add_channel(s2, "/b", "json").unwrap();
                w.message(b, 1000, 40_500, |b| b.extend_from_slice(b"{}"))
                    .unwrap();
                w.flush().unwrap();
            }
        }
        w.metadata("effector-hil.result", &BTreeMap::new()).unwrap();
        w.finish().unwrap()
    }

    #[test]
    fn the_mcap_crate_reads_messages_summary_attachments_and_metadata() {
        let bytes = sample(300);
        let messages: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(messages.len(), 101);
        assert_eq!(messages[41].channel.topic, "/b");
        assert_eq!(
            messages[41].channel.schema.as_ref().unwrap().name,
            "effector.B"
        );
        assert_eq!(&messages[42].data[..], b"{\"i\":41}");
        assert_eq!((messages[99].log_time, messages[99].sequence), (98_000, 98));

        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!(
            (stats.message_count, stats.schema_count, stats.channel_count),
            (101, 2, 2)
        );
        assert_eq!((stats.attachment_count, stats.metadata_count), (1, 2));
        assert_eq!(
            (stats.message_start_time, stats.message_end_time),
            (0, 99_000)
        );
        assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
        assert!(summary.chunk_indexes.len() > 3, "300-byte chunks");
        // Reading through the chunk and message indexes (what a seeking reader does)
        // gives the messages back in order.
        let mut indexed = Vec::new();
        for ci in &summary.chunk_indexes {
            let idx = summary.read_message_indexes(&bytes, ci).unwrap();
            let mut entries: Vec<_> = idx.values().flatten().collect();
            entries.sort_by_key(|e| e.offset);
            for e in entries {
                indexed.push(summary.seek_message(&bytes, ci, e).unwrap().log_time);
            }
        }
        let linear: Vec<u64> = messages.iter().map(|m| m.log_time).collect();
        assert_eq!(indexed, linear);

        let att = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
        assert_eq!(
            (att.name.as_str(), &att.data[..]),
            ("scenario.yaml", &b"name: demo\n"[..])
        );
        let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
        assert_eq!(meta.metadata["seed"], "7");
    }

    #[test]
    fn a_corrupt_chunk_fails_its_crc() {
        let bytes = sample(1 << 20);
        // The last message's payload digit, inside the one big chunk.
        let at = bytes.windows(8).position(|w| w == b"{\"i\":99}").unwrap() + 6;
        let mut bad = bytes.clone();
        bad[at] = b'8';
        let read = |bytes: &[u8]| -> Result<Vec<_>, _> {
            mcap::MessageStream::new_with_options(
                bytes,
                mcap::read::Options::ValidateChunkCrcs.into(),
            )
            .unwrap()
            .map(|m| m.map(|m| m.log_time))
            .collect()
        };
        assert_eq!(read(&bytes).unwrap().len(), 101);
        assert!(
            read(&bad).is_err(),
            "the chunk CRC must catch the flipped byte"
        );
    }

    /// The data section's CRC (in data end) and the summary's (in the footer), computed
    /// here from the spec's definitions.
    #[test]
    fn data_end_and_footer_carry_the_crcs_of_their_sections() {
        let bytes = sample(300);
        let footer = mcap::read::footer(&bytes).unwrap();
        let summary_start = footer.summary_start as usize;
        // Data end (opcode, length 4, CRC) is the last record before the summary.
        let data_end = &bytes[summary_start - 13..summary_start];
        assert_eq!(
            (data_end[0], &data_end[1..9]),
            (op::DATA_END, &4u64.to_le_bytes()[..])
        );
        let crc = u32::from_le_bytes(data_end[9..].try_into().unwrap());
        assert_eq!(crc, crc32fast::hash(&bytes[..summary_start - 13]));
        // The footer's CRC covers the summary through the footer field before it.
        let end = bytes.len() - MAGIC.len() - 4;
        assert_eq!(
            footer.summary_crc,
            crc32fast::hash(&bytes[summary_start..end])
        );
        assert!(bytes.ends_with(MAGIC));
    }

    /// A sink that takes `room` bytes, then fails every write.
    struct Full {
        bytes: Vec<u8>,
        room: usize,
    }
    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.bytes.len() >= self.room {
                return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
            }
            let n = buf.len().min(self.room - self.bytes.len());
            self.bytes.extend_from_slice(&buf[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn after_a_failed_write_nothing_more_is_written() {
        let full = Full {
            bytes: Vec::new(),
            room: 2000,
        };
        let mut w = McapWriter::new(full, "", "test", 200).unwrap();
        let s = w.add_schema("s", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(s, "/a", "json").unwrap();
        let errors: Vec<io::ErrorKind> = (0..200u32)
            .filter_map(|i| {
                w.message(c, i, u64::from(i), |b| b.extend_from_slice(&[b'x'; 20]))
                    .err()
                    .map(|e| e.kind())
            })
            .collect();
        // The disk filled once; every later chunk was refused without writing.
        assert_eq!(errors.first(), Some(&io::ErrorKind::StorageFull));
        assert!(
            errors[1..].iter().all(|&k| k == io::ErrorKind::Other),
            "{errors:?}"
        );
        let bytes = w.out.bytes.clone();
        assert!(w.flush().is_err() && w.finish().is_err());
        // What reached the sink is a file cut short: read up to its last whole chunk.
        let read: Vec<u32> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map_while(Result::ok)
            .map(|m| m.sequence)
            .collect();
        assert!(read.len() > 10, "{}", read.len());
        assert_eq!(read, (0..read.len() as u32).collect::<Vec<_>>());
    }

    #[test]
    fn a_file_cut_after_a_flush_reads_up_to_it() {
        let mut w = McapWriter::new(Vec::new(), "", "test", 1 << 20).unwrap();
        let s = w.add_schema("s", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(s, "/a", "json").unwrap();
        for i in 0..10 {
            w.message(c, i, u64::from(i), |b| b.push(b'0' + i as u8))
                .unwrap();
        }
        w.flush().unwrap();
        w.message(c, 10, 10, |b| b.push(b'x')).unwrap();
        // Not finished: what is in `out` is what a killed process leaves.
        let bytes = w.out.clone();
        let read: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map_while(Result::ok)
            .map(|m| m.data[0])
            .collect();
        assert_eq!(read, b"0123456789");
    }
}
