//! A ~200 MB candump log is checked in bounded memory: `harness check` streams it through
//! the frame path. Writes the log (one long run of an idle bus: the cyclic traffic of the
//! `release` recording's first 100 ms, repeated with fresh counters and a rising master
//! uptime), runs `harness check` on it and reports the child's peak RSS (`VmHWM`, polled
//! from `/proc`). Slow in a debug build, so opt-in:
//!
//! ```sh
//! cargo test --release -p harness --test large_log -- --ignored --nocapture
//! ```
//!
//! `LARGE_LOG_MB` sets the size (default 200); `LARGE_LOG_KEEP=1` keeps the log.

use std::io::{BufWriter, Write as _};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use can_protocol::messages::Messages;
use can_protocol::{CanFrame, catalog, codec, decode, encode};
use embedded_can::Frame as _;
use recorder::LogFrame;

const BLOCK_NS: u64 = 100_000_000;

fn scenario(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

/// One 100 ms block of traffic: (offset in the block, frame), from a real recording.
fn pattern(dir: &Path) -> Vec<(u64, CanFrame)> {
    let path = scenario("release.yaml");
    let job = harness::suite::Job {
        scenario: harness::scenario::load(&path).unwrap(),
        path,
    };
    harness::suite::run_in_process(&job, 1, Some(dir), &twin::Config::default()).unwrap();
    recorder::CandumpReader::open(&dir.join("release.candump.log"))
        .unwrap()
        .map(Result::unwrap)
        .filter(|l| (BLOCK_NS..2 * BLOCK_NS).contains(&l.t_ns))
        .filter_map(|l| match l.frame {
            LogFrame::Can(f) => Some((l.t_ns - BLOCK_NS, f)),
            _ => None,
        })
        .collect()
}

/// Writes `blocks` blocks of `pattern`, re-encoded with fresh counters.
fn write_log(path: &Path, pattern: &[(u64, CanFrame)], blocks: u64) -> u64 {
    let mut out = BufWriter::with_capacity(1 << 20, std::fs::File::create(path).unwrap());
    let mut counters = [0u8; 0x800];
    let heartbeat = catalog::message_by_name("MasterHeartbeat").unwrap();
    let mut lines = 0;
    for k in 0..blocks {
        for (off, f) in pattern {
            let t = k * BLOCK_NS + off;
            let message = match decode(f).unwrap().message {
                Messages::MasterHeartbeat(_) => codec::build(heartbeat, |s| match s.name {
                    "Uptime_ms" => Some((t / 1_000_000) as f64),
                    "State" => Some(2.0),
                    _ => None,
                })
                .unwrap(),
                m => m,
            };
            let id = f.raw_id() as usize;
            counters[id] = (counters[id] + 1) % 16;
            let frame: CanFrame = encode(&message, counters[id]).unwrap();
            let data: String = frame.data().iter().map(|b| format!("{b:02X}")).collect();
            writeln!(
                out,
                "({:010}.{:06}) twin0 {:03X}#{data}",
                t / 1_000_000_000,
                t % 1_000_000_000 / 1000,
                id
            )
            .unwrap();
            lines += 1;
        }
    }
    out.flush().unwrap();
    lines
}

/// `VmHWM` of a running process, kB.
fn peak_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
#[ignore = "writes a 200 MB log; run with --ignored (in release)"]
fn a_200_mb_candump_log_is_checked_in_bounded_memory() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("large-log");
    let _ = std::fs::remove_dir_all(&dir);
    let pattern = pattern(&dir);
    let mb: u64 = std::env::var("LARGE_LOG_MB")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    let block_bytes = pattern.len() as u64 * 47;
    let path = dir.join("large.candump.log");
    let lines = write_log(&path, &pattern, mb * 1_000_000 / block_bytes);
    let size = std::fs::metadata(&path).unwrap().len();

    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["check".as_ref(), path.as_os_str(), "--scenario".as_ref()])
        .arg(scenario("release.yaml"))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut peak = 0;
    while child.try_wait().unwrap().is_none() {
        peak = peak_kb(child.id()).unwrap_or(peak).max(peak);
        std::thread::sleep(Duration::from_millis(5));
    }
    let out = child.wait_with_output().unwrap();
    let wall = started.elapsed();
    let verdict = String::from_utf8_lossy(&out.stdout);
    println!(
        "{:.1} MB, {lines} lines: checked in {:.1} s ({:.0} MB/s), peak RSS {:.1} MB\n{}",
        size as f64 / 1e6,
        wall.as_secs_f64(),
        size as f64 / 1e6 / wall.as_secs_f64(),
        peak as f64 / 1024.0,
        verdict.lines().next().unwrap_or("")
    );
    assert!(
        verdict.contains(&format!("{lines} frames")),
        "every frame checked: {verdict}"
    );
    assert!(peak > 0 && peak < 100 * 1024, "peak RSS {peak} kB");
    if std::env::var_os("LARGE_LOG_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
