//! Reading the raw CAN channel back out of an MCAP file, complete or cut short.

use std::path::Path;

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame as _, Id, StandardId};
use serde::Deserialize;

use crate::{RAW_TOPIC, RecordError, proto};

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
        CanFrame::new_remote(id, m.dlc as usize)
    } else {
        CanFrame::new(id, &m.data)
    }
    .ok_or("more than 8 data bytes")?;
    let tx = match m.dir.as_str() {
        "tx" => true,
        "rx" => false,
        other => return Err(format!("direction `{other}` is neither tx nor rx")),
    };
    Ok((tx, frame))
}

/// Every message on `topic`, parsed by `parse`: (log time in ns, message), in file order.
/// A file cut short is read as far as its last complete chunk.
fn read_topic<T, E: std::fmt::Display>(
    path: &Path,
    topic: &str,
    parse: impl Fn(&[u8]) -> Result<T, E>,
) -> Result<Vec<(u64, T)>, RecordError> {
    let bytes = std::fs::read(path).map_err(|source| RecordError::Read {
        path: path.to_owned(),
        source,
    })?;
    let bad = |reason: String| RecordError::McapRead {
        path: path.to_owned(),
        reason,
    };
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(bad("no MCAP magic at the start of the file".into()));
    }
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| bad(e.to_string()))?;
    let mut out = Vec::new();
    // An error here means the file ends early: everything before it is good.
    for message in stream.map_while(Result::ok) {
        if message.channel.topic != topic {
            continue;
        }
        let n = out.len();
        let m = parse(&message.data).map_err(|e| bad(format!("{topic} message {n}: {e}")))?;
        out.push((message.log_time, m));
    }
    Ok(out)
}

/// Reads the `/can/raw` channel of a recording back: (log time in ns, sent by the
/// harness, frame), in file order. For offline re-checking of a run.
///
/// A file cut short (the process was killed before [`Recording::finish`](crate::Recording)
/// or [`Drop`] could write the summary) is read as far as its last complete chunk:
/// the error that ends a truncated file is not reported.
///
/// # Errors
/// [`RecordError::Read`] if the file cannot be read; [`RecordError::McapRead`] if it is
/// not an MCAP file, or a `/can/raw` message is not a frame written by this crate.
pub fn read_mcap_frames(path: &Path) -> Result<Vec<(u64, bool, CanFrame)>, RecordError> {
    let raw = read_topic(path, RAW_TOPIC, |b: &[u8]| {
        <proto::CanFrame as prost::Message>::decode(b)
    })?;
    raw.into_iter()
        .enumerate()
        .map(|(n, (t, m))| {
            let (tx, frame) = to_frame(m).map_err(|e| RecordError::McapRead {
                path: path.to_owned(),
                reason: format!("{RAW_TOPIC} message {n}: {e}"),
            })?;
            Ok((t, tx, frame))
        })
        .collect()
}

#[derive(Deserialize)]
struct VerdictIn {
    check: String,
    passed: bool,
    message: String,
}

/// Reads the `/verdicts` channel back (the runner's step and check verdicts, with the
/// times they were given): a recording's step timeline, for offline re-checking.
///
/// # Errors
/// As [`read_mcap_frames`].
pub fn read_mcap_verdicts(path: &Path) -> Result<Vec<crate::Verdict>, RecordError> {
    let raw = read_topic(path, "/verdicts", |b: &[u8]| {
        serde_json::from_slice::<VerdictIn>(b)
    })?;
    Ok(raw
        .into_iter()
        .map(|(t_ns, v)| crate::Verdict {
            t_ns,
            subject: crate::Subject::parse(&v.check),
            passed: v.passed,
            message: v.message,
        })
        .collect())
}
