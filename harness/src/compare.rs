//! `harness compare-log`: does the harness's own record of a run agree with an
//! independent recorder on the same bus (`candump -L`)?
//!
//! The bus log holds every frame of the bus in bus order; each harness log holds one
//! scenario's frames in the order the runner saw them: a tick's sends, then what arrived
//! while it waited. So the check is per direction: the harness's sent frames must be an
//! exact, contiguous run of the bus's harness-sent frames (IDs, data, order), and likewise
//! for the frames it received. How the two directions interleave is reported, not judged:
//! a frame that arrived just before a tick's send is recorded just after it.

use std::io::Write as _;
use std::path::PathBuf;

use can_protocol::{CanFrame, catalog};
use embedded_can::Frame;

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
}

/// Whether the harness sends this ID (the DBC's sender).
fn harness_sent(f: &CanFrame) -> bool {
    u16::try_from(f.raw_id())
        .ok()
        .and_then(catalog::message)
        .is_some_and(|m| m.sender == "Harness")
}

type Key = (u32, bool, bool, usize, [u8; 8]);

fn key(f: &CanFrame) -> Key {
    (
        f.raw_id(),
        f.is_extended(),
        f.is_remote_frame(),
        f.dlc(),
        *f.data8(),
    )
}

/// One direction of a log: frames with their position in the whole log.
fn split(frames: &[CanFrame], tx: bool) -> Vec<(usize, Key)> {
    frames
        .iter()
        .enumerate()
        .filter(|(_, f)| harness_sent(f) == tx)
        .map(|(i, f)| (i, key(f)))
        .collect()
}

/// Where `needle` occurs contiguously in `hay`; else the longest partial match as
/// `Err((needle index of the first mismatch, start in hay))`.
fn find_run(
    hay: &[(usize, Key)],
    needle: &[(usize, Key)],
) -> Result<usize, (usize, Option<usize>)> {
    if needle.is_empty() {
        return Ok(0);
    }
    let mut best: (usize, Option<usize>) = (0, None);
    for start in 0..hay.len() {
        let n = hay[start..]
            .iter()
            .zip(needle)
            .take_while(|(a, b)| a.1 == b.1)
            .count();
        if n == needle.len() {
            return Ok(start);
        }
        if n > best.0 || best.1.is_none() && n > 0 {
            best = (n, Some(start));
        }
    }
    Err(best)
}

fn show(k: &Key) -> String {
    let data: String = k.4[..k.3.min(8)]
        .iter()
        .map(|b| format!("{b:02X}"))
        .collect();
    format!("{:03X}#{data}", k.0)
}

/// Compares and prints one line per log; the exit code.
pub fn main(args: &CompareArgs) -> Result<u8, CliError> {
    let bus: Vec<CanFrame> = recorder::read_candump(&args.bus_log)?
        .into_iter()
        .map(|(_, _, f)| f)
        .collect();
    let (bus_tx, bus_rx) = (split(&bus, true), split(&bus, false));
    println!(
        "bus log {}: {} frames ({} from the harness's IDs, {} others)",
        args.bus_log.display(),
        bus.len(),
        bus_tx.len(),
        bus_rx.len()
    );
    let mut bad = 0;
    for path in &args.logs {
        let mine: Vec<CanFrame> = recorder::read_candump(path)?
            .into_iter()
            .map(|(_, _, f)| f)
            .collect();
        let (tx, rx) = (split(&mine, true), split(&mine, false));
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let mut problems = Vec::new();
        let mut global = vec![0usize; mine.len()];
        for (dir, hay, needle) in [("sent", &bus_tx, &tx), ("received", &bus_rx, &rx)] {
            match find_run(hay, needle) {
                Ok(start) => {
                    for (k, (i, _)) in needle.iter().enumerate() {
                        global[*i] = hay[start + k].0;
                    }
                }
                Err((n, Some(start))) => problems.push(format!(
                    "{dir} frame {n} of {} differs: harness {} vs bus {}",
                    needle.len(),
                    show(&needle[n].1),
                    hay.get(start + n)
                        .map_or("(end of bus log)".into(), |h| show(&h.1))
                )),
                Err((_, None)) => problems.push(format!(
                    "{dir}: none of its {} frames is on the bus, first {}",
                    needle.len(),
                    show(&needle[0].1)
                )),
            }
        }
        if problems.is_empty() {
            let reordered = global.windows(2).filter(|w| w[1] < w[0]).count();
            println!(
                "ok        {name}: {} sent + {} received frames identical (IDs, data, order) to the bus log; {reordered} direction change(s) recorded one tick late",
                tx.len(),
                rx.len()
            );
        } else {
            bad += 1;
            println!("MISMATCH  {name}: {}", problems.join("; "));
        }
    }
    println!(
        "{} of {} harness log(s) match the bus log",
        args.logs.len() - bad,
        args.logs.len()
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

    fn k(id: u32, b: u8) -> (usize, Key) {
        (0, (id, false, false, 1, [b, 0, 0, 0, 0, 0, 0, 0]))
    }

    #[test]
    fn finds_contiguous_runs_and_reports_the_first_difference() {
        let hay = [k(1, 0), k(2, 0), k(3, 0), k(4, 0)];
        assert_eq!(find_run(&hay, &[k(2, 0), k(3, 0)]), Ok(1));
        assert_eq!(find_run(&hay, &[]), Ok(0));
        assert_eq!(find_run(&hay, &[k(2, 0), k(3, 9)]), Err((1, Some(1))));
        assert_eq!(find_run(&hay, &[k(9, 0)]), Err((0, None)));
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
    /// Rolling counter.
    #[arg(long, default_value_t = 0)]
    pub counter: u8,
}

fn parse_hex(s: &str) -> Result<u32, String> {
    u32::from_str_radix(s.trim_start_matches("0x"), 16).map_err(|e| format!("{s}: {e}"))
}

/// Prints each frame of a candump log decoded: `t_s ID Name Signal=value …`, or why not.
pub fn decode_log(args: &DecodeArgs) -> Result<u8, CliError> {
    let frames = recorder::read_candump(&args.log)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (t, _, f) in frames
        .iter()
        .filter(|(_, _, f)| args.ids.is_empty() || args.ids.contains(&f.raw_id()))
    {
        let text = match can_protocol::decode(f) {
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
        };
        // A closed pipe (`… | head`) ends the listing quietly instead of panicking.
        if writeln!(out, "{:.6} {:03X} {text}", *t as f64 * 1e-9, f.raw_id()).is_err() {
            return Ok(exit::OK);
        }
    }
    let _ = out.flush();
    Ok(exit::OK)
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
    println!("{id:03X}#{hex}");
    Ok(exit::OK)
}
