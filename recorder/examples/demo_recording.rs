//! Writes a synthetic recording (real protocol frames, a made-up grasp motion, two
//! verdicts) into the folder given as the first argument; the optional second argument
//! is the simulated duration in seconds (default 3). Prints the files and the cost.
//!
//! `cargo run -p recorder --example demo_recording -- /tmp/rec 60`

use std::path::PathBuf;
use std::time::Instant;

use can_protocol::catalog::message_by_name;
use can_protocol::codec::build;
use can_protocol::{CanFrame, encode};
use embedded_can::{ExtendedId, Frame as _, StandardId};
use recorder::{Pose, Recording, RecordingMeta, Verdict};

const SCENARIO: &str = "\
name: demo
description: synthetic grasp for the recorder's cross-checks
steps:
  - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }
  - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
";

fn frame(name: &str, counter: u8, values: &[(&str, f64)]) -> CanFrame {
    let spec = message_by_name(name).expect("message is in the DBC");
    let message = build(spec, |s| {
        values.iter().find(|(n, _)| *n == s.name).map(|&(_, v)| v)
    })
    .expect("values are in range");
    encode(&message, counter).expect("standard frame")
}

/// A joint-angle frame: θ1 (side fingers only; the middle finger has none), θ2, θ3.
fn joints(name: &str, counter: u8, theta_deg: [f64; 3]) -> CanFrame {
    let skip = usize::from(name == "JointAnglesMiddle");
    let values: Vec<(&str, f64)> = ["Theta1_deg", "Theta2_deg", "Theta3_deg"]
        .into_iter()
        .zip(theta_deg)
        .skip(skip)
        .collect();
    frame(name, counter, &values)
}

/// Smooth 0 → 1 between `t0` and `t1` seconds.
fn ramp(t: f64, t0: f64, t1: f64) -> f64 {
    let x = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// A made-up planar finger: base link along +z, then two links bent by θ2 and θ3.
fn knuckles(azimuth_deg: f64, theta: [f64; 3]) -> [[f64; 3]; 4] {
    let az = (azimuth_deg + theta[0]).to_radians();
    let (ux, uy) = (az.cos(), az.sin());
    let base = [20.0 * ux, 20.0 * uy, 0.0];
    let mut points = [base; 4];
    let mut tilt = 0.0_f64;
    for (i, (len, bend)) in [(81.0, 0.0), (70.0, theta[1] - 90.0), (60.0, theta[2])]
        .into_iter()
        .enumerate()
    {
        tilt += f64::to_radians(bend);
        let p = points[i];
        points[i + 1] = [
            p[0] + len * tilt.sin() * ux,
            p[1] + len * tilt.sin() * uy,
            p[2] + len * tilt.cos(),
        ];
    }
    points
}

fn pose(t_ns: u64) -> Pose {
    let t = t_ns as f64 * 1e-9;
    let depth_mm = 180.0 * ramp(t, 0.2, 1.2);
    let gear_deg = 60.0 * ramp(t, 1.2, 1.8);
    let grip = ramp(t, 1.8, 2.6);
    let stroke_mm = 7.5 * grip;
    let theta2 = 100.0 - 25.0 * grip;
    let theta3 = -35.0 * grip;
    let theta_deg = [
        [0.0, theta2, theta3],
        [gear_deg, theta2, theta3],
        [-gear_deg, theta2, theta3],
    ];
    Pose {
        t_ns,
        theta_deg,
        stroke_mm,
        depth_mm,
        gear_deg,
        knuckles_mm: [
            knuckles(0.0, theta_deg[0]),
            knuckles(180.0 - 60.0, theta_deg[1]),
            knuckles(180.0 + 60.0, theta_deg[2]),
        ],
        grasp: None,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().ok_or("usage: demo_recording <dir> [seconds]")?);
    let seconds: f64 = args.next().map_or(Ok(3.0), |s| s.parse())?;
    let meta = RecordingMeta {
        scenario_name: "demo".into(),
        scenario_path: "scenarios/demo.yaml".into(),
        scenario_yaml: SCENARIO.into(),
        seed: 42,
        target: "in-process twin".into(),
        harness_version: env!("CARGO_PKG_VERSION").into(),
        iface: "twin0".into(),
    };
    let start = Instant::now();
    let mut rec = Recording::create(&dir, &meta)?;
    let end_ms = (seconds * 1000.0) as u64;
    let (mut frames, mut poses) = (0u64, 0u64);
    let mut frame_time = std::time::Duration::ZERO;
    for ms in 0..=end_ms {
        let t_ns = ms * 1_000_000;
        let p = pose(t_ns);
        rec.pose(&p)?;
        poses += 1;
        if ms % 10 != 0 {
            continue;
        }
        let c = (ms / 10 % 16) as u8;
        let [m, l, r] = p.theta_deg;
        let mut batch = vec![
            (
                true,
                frame(
                    "ServoCommand",
                    c,
                    &[("TargetStroke_mm", p.stroke_mm), ("SpeedLimit_mm_s", 15.0)],
                ),
            ),
            (
                true,
                frame("GearCommand", c, &[("TargetAngle_deg", p.gear_deg)]),
            ),
            (
                true,
                frame("StageCommand", c, &[("TargetDepth_mm", p.depth_mm)]),
            ),
            (
                false,
                frame(
                    "ServoStatus",
                    c,
                    &[("Stroke_mm", p.stroke_mm), ("Current_A", 0.4)],
                ),
            ),
            (false, frame("GearStatus", c, &[("Angle_deg", p.gear_deg)])),
            (false, frame("StageStatus", c, &[("Depth_mm", p.depth_mm)])),
            (false, joints("JointAnglesMiddle", c, m)),
            (false, joints("JointAnglesLeft", c, l)),
            (false, joints("JointAnglesRight", c, r)),
        ];
        if ms % 100 == 0 {
            batch.push((
                true,
                frame("MasterHeartbeat", c, &[("Uptime_ms", ms as f64)]),
            ));
        }
        if ms == 500 {
            // Traffic the protocol rejects must be recorded too.
            batch.push((false, CanFrame::standard(0x7AB, &[1, 2, 3]).ok_or("frame")?));
            let ext = ExtendedId::new(0x18DA_F110).ok_or("id")?;
            batch.push((false, CanFrame::new(ext, &[0xDE, 0xAD]).ok_or("frame")?));
            let rtr = StandardId::new(0x210).ok_or("id")?;
            batch.push((false, CanFrame::new_remote(rtr, 8).ok_or("frame")?));
        }
        for (i, (tx, f)) in batch.iter().enumerate() {
            let t0 = Instant::now();
            rec.frame(t_ns + i as u64 * 20_000, *tx, f)?;
            frame_time += t0.elapsed();
            frames += 1;
        }
        let verdicts = [
            (1500, "depth reached", true, "depth 180.0 mm within 3 s"),
            (
                2500,
                "stroke rate",
                false,
                "stroke rate 16.2 mm/s exceeds 15 mm/s (synthetic)",
            ),
        ];
        for (at_ms, check, passed, message) in verdicts.into_iter().filter(|v| v.0 == ms) {
            rec.verdict(&Verdict {
                t_ns,
                subject: recorder::Subject::Check(check.into()),
                passed,
                message: message.into(),
            })?;
            debug_assert_eq!(at_ms, ms);
        }
    }
    rec.end_run(&recorder::RunEnd {
        t_ns: seconds as u64 * 1_000_000_000,
        outcome: "FAIL".into(),
        aborted: None,
    })?;
    let files = rec.finish()?;
    let wall = start.elapsed();
    let size = |p: &PathBuf| std::fs::metadata(p).map_or(0, |m| m.len());
    eprintln!(
        "{frames} frames, {poses} poses, {seconds} s simulated, {:.1} ms wall; \
         frame(): {:.2} µs each; mcap {} B ({:.2} MB/min), candump {} B ({:.2} MB/min)",
        wall.as_secs_f64() * 1e3,
        frame_time.as_secs_f64() * 1e6 / frames.max(1) as f64,
        size(&files.mcap),
        size(&files.mcap) as f64 / 1e6 * 60.0 / seconds,
        size(&files.candump),
        size(&files.candump) as f64 / 1e6 * 60.0 / seconds,
    );
    println!("{}", files.mcap.display());
    println!("{}", files.candump.display());
    println!("{}", files.plot.display());
    Ok(())
}
