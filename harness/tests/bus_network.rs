//! A run over socketcand whose server goes away mid-scenario: the harness stops the run as
//! for a silent target — exit 3 naming the lost link, the E-stop sent while the half-closed
//! connection still takes it, the recording finished and complete. The server is a few
//! lines here, so the test needs neither a twin binary nor CAN in the kernel.

use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Speaks the handshake, sends a heartbeat-like frame every 10 ms for 300 ms, closes its
/// side, and returns everything the client sent until it closed.
fn flaky_server(listener: TcpListener) -> String {
    let (mut s, _) = listener.accept().unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    s.write_all(b"< hi >").unwrap();
    let n = s.read(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"< open can0 >");
    s.write_all(b"< ok >").unwrap();
    let n = s.read(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"< rawmode >");
    s.write_all(b"< ok >").unwrap();
    s.set_read_timeout(Some(Duration::from_millis(10))).unwrap();
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(300) {
        s.write_all(b"< frame 701 1.000000 0100000000000000 >")
            .unwrap();
        if let Ok(n) = s.read(&mut buf) {
            got.extend_from_slice(&buf[..n]);
        }
    }
    s.shutdown(Shutdown::Write).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    while let Ok(n) = s.read(&mut buf) {
        if n == 0 {
            break;
        }
        got.extend_from_slice(&buf[..n]);
    }
    String::from_utf8(got).unwrap()
}

#[test]
fn a_lost_socketcand_link_aborts_with_exit_3_the_estop_and_a_complete_recording() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let server = std::thread::spawn(move || flaky_server(listener));
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bus-network-lost");
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(env!("CARGO_BIN_EXE_harness"))
        .current_dir(root)
        .args(["run", "scenarios/full-cycle.yaml", "--yes", "--bus"])
        .arg(format!("socketcand://{addr}/can0"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = format!(
        "{}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(run.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("was lost: the server closed the connection"),
        "{stderr}"
    );
    let sent = server.join().unwrap();
    // EStop (0x001) went out after the server closed its side.
    assert!(sent.contains("< send 001 "), "{sent}");

    // The recording has its end-of-run record: `harness check` reads it as complete
    // (a verdict, exit 0 or 1; an incomplete one would be exit 2).
    let check = Command::new(env!("CARGO_BIN_EXE_harness"))
        .current_dir(root)
        .arg("check")
        .arg(out.join("full-cycle.mcap"))
        .args(["--scenario", "scenarios/full-cycle.yaml"])
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&check.stdout);
    assert!(
        matches!(check.status.code(), Some(0 | 1)),
        "{report}{}",
        String::from_utf8_lossy(&check.stderr)
    );
    assert!(!report.contains("INCOMPLETE"), "{report}");
    // The candump log reads back (its interface is the socketcand bus, `can0`) and holds
    // the E-stops.
    let decoded = Command::new(env!("CARGO_BIN_EXE_harness"))
        .arg("decode-log")
        .arg(out.join("full-cycle.candump.log"))
        .args(["--id", "001"])
        .output()
        .unwrap();
    let estops = String::from_utf8_lossy(&decoded.stdout);
    assert!(
        decoded.status.success(),
        "{}",
        String::from_utf8_lossy(&decoded.stderr)
    );
    assert!(estops.contains("Active=1"), "{estops}");
}
