//! The CLI on a pipe that closes early (`harness decode-log LOG | head`): it stops quietly.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

#[test]
fn decode_log_into_a_closed_pipe_exits_cleanly() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-pipes");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("long.candump.log");
    // 20 000 lines: far more than a pipe buffers, so the writer meets the closed pipe.
    let text: String = (0..20_000u64)
        .map(|i| {
            format!(
                "({:010}.{:06}) vcan0 7AB#0102030405060708\n",
                i / 1000,
                (i % 1000) * 1000
            )
        })
        .collect();
    std::fs::write(&log, text).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_harness"))
        .arg("decode-log")
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("7AB"), "{first}");
    // The reader is gone: the pipe is closed.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}
