//! `harness compare-log`: does the harness's own record of a run agree with an
//! independent recorder on the same bus (`candump -L`)?
//!
//! The bus log holds every frame of the bus in bus order; each harness log holds one
//! scenario's frames in the order the runner saw them: a tick's sends, then what arrived
//! while it waited. So the check is per direction: the harness's sent frames must be an
//! exact, contiguous run of the bus's harness-sent frames (IDs, data, order), and likewise
//! for the frames it received. How the two directions interleave is reported, not judged:
//! a frame that arrived just before a tick's send is recorded just after it.
//!
//! Memory: the bus log is streamed once, matched against every harness log at the same
//! time (Knuth–Morris–Pratt, one matcher per log and direction); what is kept is each
//! harness log's frames as 16-byte keys with their KMP table and positions (about 40
//! bytes a frame), and a window of the bus positions as long as the longest harness log —
//! it grows with the harness logs, not with the bus log. Error frames and CAN FD/XL
//! frames in either log are not compared (they are counted). A log that ends early
//! ([`recorder::Shortfall`]) is refused unless `--allow-incomplete`, and then every line
//! that depends on it says `INCOMPLETE`.

use std::collections::VecDeque;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use can_protocol::{CanFrame, catalog};
use embedded_can::Frame;
use recorder::{CandumpReader, LogFrame, Shortfall};

use crate::cli::CliError;
use crate::exit;

/// Arguments of `harness compare-log`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The whole bus, as `candump -L IFACE` wrote it.
    #[arg(long, value_name = "FILE")]
    pub bus_log: PathBuf,
    /// The harness's `<scenario>.candump.log` files (any order).
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// Compare logs that end early (cut mid-line, with `DROPCOUNT` lines) as far as they
    /// go; the result says `INCOMPLETE`.
    #[arg(long)]
    pub allow_incomplete: bool,
}

/// Whether the harness sends this ID (the DBC's sender).
fn harness_sent(f: &CanFrame) -> bool {
    u16::try_from(f.raw_id())
        .ok()
        .filter(|_| !f.is_extended())
        .and_then(catalog::message)
        .is_some_and(|m| m.sender == "Harness")
}

/// A classic frame as compared: ID, extended and remote flags, DLC, data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Key {
    id: u32,
    flags: u8,
    dlc: u8,
    data: [u8; 8],
}

fn key(f: &CanFrame) -> Key {
    Key {
        id: f.raw_id(),
        flags: u8::from(f.is_extended()) | u8::from(f.is_remote_frame()) << 1,
        dlc: f.dlc() as u8,
        data: *f.data8(),
    }
}

fn show(k: &Key) -> String {
    let data: String = k.data[..usize::from(k.dlc).min(8)]
        .iter()
        .map(|b| format!("{b:02X}"))
        .collect();
    format!("{:03X}#{data}", k.id)
}

/// Where a needle was found in the bus's frames of its direction, or the longest
/// partial match: `Err((needle index of the first mismatch, the bus frame there))`.
type Found = Result<Vec<u64>, (usize, Option<Key>)>;

/// One direction of one harness log, matched against the bus stream of that direction
/// (Knuth–Morris–Pratt): it must occur there contiguously.
#[derive(Debug)]
struct Needle {
    keys: Vec<Key>,
    /// Each frame's index in its log.
    positions: Vec<usize>,
    /// KMP failure function: the longest proper border of `keys[..=i]`.
    fail: Vec<usize>,
    /// Keys matched so far.
    q: usize,
    /// The longest match seen (its length), the bus frame after it, and whether that
    /// frame is still to come.
    best: (usize, Option<Key>, bool),
    /// The bus positions of the first full match.
    found: Option<Vec<u64>>,
}

impl Needle {
    fn new(keys: Vec<Key>, positions: Vec<usize>) -> Self {
        let mut fail = vec![0; keys.len()];
        let mut k = 0;
        for i in 1..keys.len() {
            while k > 0 && keys[i] != keys[k] {
                k = fail[k - 1];
            }
            if keys[i] == keys[k] {
                k += 1;
            }
            fail[i] = k;
        }
        let found = keys.is_empty().then(Vec::new);
        Self {
            keys,
            positions,
            fail,
            q: 0,
            best: (0, None, false),
            found,
        }
    }

    /// The next bus frame of this direction; `window`: the bus positions of the latest
    /// frames of this direction, this one last.
    fn step(&mut self, k: Key, window: &VecDeque<u64>) {
        if self.found.is_some() {
            return;
        }
        if std::mem::take(&mut self.best.2) {
            self.best.1 = Some(k);
        }
        while self.q > 0 && self.keys[self.q] != k {
            self.q = self.fail[self.q - 1];
        }
        if self.keys[self.q] == k {
            self.q += 1;
        }
        if self.q == self.keys.len() {
            let from = window.len() - self.q;
            self.found = Some(window.range(from..).copied().collect());
        } else if self.q > self.best.0 {
            self.best = (self.q, None, true);
        }
    }

    fn result(&self) -> Found {
        match &self.found {
            Some(at) => Ok(at.clone()),
            None => Err((self.best.0, self.best.1)),
        }
    }
}

/// A harness log: its name, frames, what it lacks, and its two needles.
struct HarnessLog {
    name: String,
    frames: usize,
    other: u64,
    shortfalls: Vec<Shortfall>,
    /// Sent, received.
    needles: [Needle; 2],
}

/// Reads a candump log's classic frames as keys, for `each`; the count of the other
/// frames (error, CAN FD/XL) and what the log lacks.
fn read_keys(
    path: &Path,
    mut each: impl FnMut(Key, bool),
) -> Result<(u64, Vec<Shortfall>), CliError> {
    let mut reader = CandumpReader::open(path)?;
    let mut other = 0;
    for line in &mut reader {
        match line?.frame {
            LogFrame::Can(f) => each(key(&f), harness_sent(&f)),
            _ => other += 1,
        }
    }
    Ok((other, reader.shortfalls().to_vec()))
}

fn harness_log(path: &Path) -> Result<HarnessLog, CliError> {
    let mut sides: [(Vec<Key>, Vec<usize>); 2] = Default::default();
    let mut n = 0;
    let (other, shortfalls) = read_keys(path, |k, tx| {
        let side = &mut sides[usize::from(!tx)];
        side.0.push(k);
        side.1.push(n);
        n += 1;
    })?;
    let [(tx_keys, tx_at), (rx_keys, rx_at)] = sides;
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    Ok(HarnessLog {
        name,
        frames: n,
        other,
        shortfalls,
        needles: [Needle::new(tx_keys, tx_at), Needle::new(rx_keys, rx_at)],
    })
}

fn refuse_incomplete(path: &Path, frames: u64, shortfalls: &[Shortfall]) -> CliError {
    CliError::Incomplete {
        path: path.to_owned(),
        frames,
        shortfalls: shortfalls.to_vec(),
    }
}

/// Streams the bus log through every log's matchers: (frames sent by the harness's IDs,
/// others, frames not compared, what the bus log lacks).
fn stream_bus(
    path: &Path,
    logs: &mut [HarnessLog],
) -> Result<([u64; 2], u64, Vec<Shortfall>), CliError> {
    let longest = |side: usize| logs.iter().map(|l| l.needles[side].keys.len()).max();
    let caps = [longest(0).unwrap_or(0), longest(1).unwrap_or(0)];
    let mut windows = [VecDeque::new(), VecDeque::new()];
    let mut counts = [0u64; 2];
    let mut position = 0u64;
    let (other, shortfalls) = read_keys(path, |k, tx| {
        let side = usize::from(!tx);
        counts[side] += 1;
        let window = &mut windows[side];
        window.push_back(position);
        if window.len() > caps[side] {
            window.pop_front();
        }
        position += 1;
        for log in logs.iter_mut() {
            log.needles[side].step(k, window);
        }
    })?;
    Ok((counts, other, shortfalls))
}

/// What the comparison of one harness log found: problems, or the count of direction
/// changes recorded one tick late.
fn judge(log: &HarnessLog) -> Result<usize, Vec<String>> {
    let mut problems = Vec::new();
    let mut global = vec![0u64; log.frames];
    for (dir, needle) in ["sent", "received"].iter().zip(&log.needles) {
        match needle.result() {
            Ok(at) => {
                for (i, p) in needle.positions.iter().zip(at) {
                    if let Some(slot) = global.get_mut(*i) {
                        *slot = p;
                    }
                }
            }
            Err((0, _)) => problems.push(format!(
                "{dir}: none of its {} frames is on the bus, first {}",
                needle.keys.len(),
                needle.keys.first().map_or_else(String::new, show)
            )),
            Err((n, bus)) => problems.push(format!(
                "{dir} frame {n} of {} differs: harness {} vs bus {}",
                needle.keys.len(),
                needle.keys.get(n).map_or_else(String::new, show),
                bus.map_or("(end of bus log)".into(), |h| show(&h))
            )),
        }
    }
    if problems.is_empty() {
        Ok(global.windows(2).filter(|w| w[1] < w[0]).count())
    } else {
        Err(problems)
    }
}

/// ` (INCOMPLETE: …)` for a log that ends early, else nothing.
fn incomplete_note(frames: u64, shortfalls: &[Shortfall]) -> String {
    if shortfalls.is_empty() {
        return String::new();
    }
    format!(
        " (INCOMPLETE: {frames} frames read; {})",
        Shortfall::list(shortfalls)
    )
}

/// Compares and prints one line per log; the exit code.
pub fn main(args: &CompareArgs) -> Result<u8, CliError> {
    let mut logs = Vec::new();
    for path in &args.logs {
        let log = harness_log(path)?;
        if !log.shortfalls.is_empty() && !args.allow_incomplete {
            return Err(refuse_incomplete(path, log.frames as u64, &log.shortfalls));
        }
        logs.push(log);
    }
    let (counts, other, bus_short) = stream_bus(&args.bus_log, &mut logs)?;
    let bus_frames = counts[0] + counts[1];
    if !bus_short.is_empty() && !args.allow_incomplete {
        return Err(refuse_incomplete(&args.bus_log, bus_frames, &bus_short));
    }
    let bus_note = incomplete_note(bus_frames, &bus_short);
    crate::say!(
        "bus log {}{bus_note}: {bus_frames} frames ({} from the harness's IDs, {} others{})",
        args.bus_log.display(),
        counts[0],
        counts[1],
        if other > 0 {
            format!("; {other} error or CAN FD/XL frames not compared")
        } else {
            String::new()
        }
    );
    let mut bad = 0;
    for log in &logs {
        let note = incomplete_note(log.frames as u64, &log.shortfalls);
        let name = &log.name;
        match judge(log) {
            Ok(reordered) => crate::say!(
                "ok{note}{}  {name}: {} sent + {} received frames identical (IDs, data, order) to the bus log{}; {reordered} direction change(s) recorded one tick late",
                if bus_note.is_empty() {
                    ""
                } else {
                    " (INCOMPLETE bus log)"
                },
                log.needles[0].keys.len(),
                log.needles[1].keys.len(),
                if log.other > 0 {
                    format!(" ({} other frames not compared)", log.other)
                } else {
                    String::new()
                }
            ),
            Err(problems) => {
                bad += 1;
                crate::say!("MISMATCH  {name}{note}: {}", problems.join("; "));
            }
        }
    }
    crate::say!(
        "{} of {} harness log(s) match the bus log",
        logs.len() - bad,
        logs.len()
    );
    Ok(if bad > 0 {
        exit::CHECK_FAILED
    } else {
        exit::OK
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k(id: u32, b: u8) -> Key {
        Key {
            id,
            flags: 0,
            dlc: 1,
            data: [b, 0, 0, 0, 0, 0, 0, 0],
        }
    }

    /// Where `needle` occurs in `hay` (its positions), or the longest partial match.
    fn find_run(hay: &[Key], needle: &[Key]) -> Found {
        let mut n = Needle::new(needle.to_vec(), (0..needle.len()).collect());
        let mut window = VecDeque::new();
        for (i, h) in hay.iter().enumerate() {
            window.push_back(i as u64 + 100);
            n.step(*h, &window);
        }
        n.result()
    }

    #[test]
    fn finds_contiguous_runs_and_reports_the_first_difference() {
        let hay = [k(1, 0), k(2, 0), k(3, 0), k(4, 0)];
        assert_eq!(find_run(&hay, &[k(2, 0), k(3, 0)]), Ok(vec![101, 102]));
        assert_eq!(find_run(&hay, &[]), Ok(vec![]));
        assert_eq!(find_run(&hay, &[k(2, 0), k(3, 9)]), Err((1, Some(k(3, 0)))));
        assert_eq!(find_run(&hay, &[k(9, 0)]), Err((0, None)));
        assert_eq!(find_run(&hay, &[k(3, 0), k(4, 0), k(5, 0)]), Err((2, None)));
    }

    #[test]
    fn matches_like_a_naive_search() {
        // Needles with repeated prefixes, where a naive restart and KMP differ if KMP is
        // wrong: every needle of length ≤ 4 over a two-letter alphabet, in a fixed hay.
        let hay: Vec<Key> = [1, 1, 2, 1, 1, 1, 2, 2, 1, 2, 1, 1, 2]
            .iter()
            .map(|&b| k(b, 0))
            .collect();
        for len in 1..=4u32 {
            for bits in 0..(1u32 << len) {
                let needle: Vec<Key> = (0..len).map(|i| k(1 + (bits >> i & 1), 0)).collect();
                let naive = (0..hay.len()).find(|&s| hay[s..].starts_with(&needle));
                let kmp = find_run(&hay, &needle);
                match naive {
                    Some(s) => assert_eq!(
                        kmp,
                        Ok((s as u64 + 100..s as u64 + 100 + u64::from(len)).collect()),
                        "{bits:b}"
                    ),
                    None => assert!(kmp.is_err(), "{bits:b}"),
                }
            }
        }
    }
}

/// Arguments of `harness decode-log`.
#[derive(Debug, clap::Args)]
pub struct DecodeArgs {
    /// A `candump -L` log.
    pub log: PathBuf,
    /// Only frames with these IDs (hex, e.g. `210`).
    #[arg(long = "id", value_parser = parse_hex)]
    pub ids: Vec<u32>,
}

/// Arguments of `harness seal`.
#[derive(Debug, clap::Args)]
pub struct SealArgs {
    /// CAN ID, hex.
    #[arg(value_parser = parse_hex)]
    pub id: u32,
    /// 8 data bytes, hex (counter and CRC bytes are overwritten).
    pub data: String,
    /// Rolling counter, 0 to 15.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=15))]
    pub counter: u8,
}

/// A CAN ID in hex, at most 29 bits.
fn parse_hex(s: &str) -> Result<u32, String> {
    let id =
        u32::from_str_radix(s.trim_start_matches("0x"), 16).map_err(|e| format!("{s}: {e}"))?;
    if id <= 0x1FFF_FFFF {
        Ok(id)
    } else {
        Err(format!("{s}: more than 29 bits, not a CAN ID"))
    }
}

/// Prints each frame of a candump log decoded: `t_s ID Name Signal=value …`, or why not;
/// streamed, line by line. A log that ends early is listed as far as it goes, with a
/// note on stderr saying what is missing; a line that does not parse ends the listing
/// with an error (exit code 2).
pub fn decode_log(args: &DecodeArgs) -> Result<u8, CliError> {
    let mut reader = CandumpReader::open(&args.log)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for line in &mut reader {
        let line = line?;
        let (id, text) = match line.frame {
            LogFrame::Can(f) => (f.raw_id(), describe(&f)),
            LogFrame::Fd { id, len, .. } => {
                (id, format!("CAN FD frame, {len} bytes (not classic CAN)"))
            }
            LogFrame::Xl { prio, len, .. } => (
                u32::from(prio),
                format!("CAN XL frame, {len} bytes (not classic CAN)"),
            ),
            LogFrame::Error { class, .. } => (
                class | recorder::candump::CAN_ERR_FLAG,
                format!("error frame, class {class:#010X}"),
            ),
        };
        if !args.ids.is_empty() && !args.ids.contains(&id) {
            continue;
        }
        // A closed pipe (`… | head`) ends the listing quietly instead of panicking.
        if writeln!(out, "{:.6} {id:03X} {text}", line.t_ns as f64 * 1e-9).is_err() {
            return Ok(exit::OK);
        }
    }
    let _ = out.flush();
    if !reader.shortfalls().is_empty() {
        crate::warn!(
            "INCOMPLETE: {} ({} frames listed)",
            Shortfall::list(reader.shortfalls()),
            reader.frames()
        );
    }
    Ok(exit::OK)
}

/// A classic frame decoded: `Name Signal=value …`, or why it is rejected.
fn describe(f: &CanFrame) -> String {
    match can_protocol::decode(f) {
        Ok(d) => {
            let sigs: Vec<String> = d
                .message
                .signals()
                .map(|(s, v)| format!("{}={v}", s.name))
                .collect();
            format!(
                "{} {}",
                catalog::message(d.message.id()).map_or("?", |m| m.name),
                sigs.join(" ")
            )
        }
        Err(e) => format!("REJECTED {e}"),
    }
}

/// Prints `ID#DATA` for `cansend` with a valid counter and CRC over arbitrary data: for
/// sending commands that are well-formed on the wire but out of range.
pub fn seal(args: &SealArgs) -> Result<u8, CliError> {
    let bytes: Vec<u8> = (0..args.data.len() / 2)
        .filter_map(|i| u8::from_str_radix(args.data.get(2 * i..2 * i + 2)?, 16).ok())
        .collect();
    let (Ok(id), Ok(mut data)) = (
        u16::try_from(args.id),
        <[u8; 8]>::try_from(bytes.as_slice()),
    ) else {
        return Err(CliError::Usage(
            "need an 11-bit ID and 8 data bytes (16 hex digits)".into(),
        ));
    };
    can_protocol::e2e::seal(id, &mut data, args.counter);
    let hex: String = data.iter().map(|b| format!("{b:02X}")).collect();
    crate::say!("{id:03X}#{hex}");
    Ok(exit::OK)
}
