//! A recording written with synthetic frames, poses and verdicts reads back the same,
//! from both files, whether it was finished, dropped in a panic, killed or truncated —
//! and a recording that was not finished says so.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use can_protocol::catalog::message_by_name;
use can_protocol::codec::build;
use can_protocol::{CanFrame, encode};
use embedded_can::{ExtendedId, Frame as _, StandardId};
use prost::Message as _;
use recorder::{
    BackgroundRecording, CandumpReader, FLUSH_PERIOD_NS, LogFrame, Pose, RecordError, Recording,
    RecordingMeta, RunEnd, Shortfall, Verdict, proto, read_mcap,
};

fn out_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("recorder")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn meta(name: &str) -> RecordingMeta {
    RecordingMeta {
        scenario_name: name.into(),
        scenario_path: format!("scenarios/{name}.yaml"),
        scenario_yaml: format!("name: {name}\nsteps:\n  - enable: {{}}\n"),
        seed: 7,
        target: "in-process twin".into(),
        harness_version: "0.1.0-test".into(),
        iface: "twin0".into(),
    }
}

/// The `/can/raw` frames of an MCAP, as (time, tx, frame), and what it lacks.
fn mcap_frames(path: &Path) -> (Vec<(u64, bool, CanFrame)>, Vec<Shortfall>) {
    let r = read_mcap(path).unwrap();
    let frames = r.frames.iter().map(|f| (f.t_ns, f.tx, f.frame)).collect();
    (frames, r.shortfalls)
}

/// A candump log's (time, iface, frame) lines.
type Lines = Vec<(u64, String, CanFrame)>;

/// A candump log's (time, iface, frame), and what it lacks.
fn candump_frames(path: &Path) -> Result<(Lines, Vec<Shortfall>), RecordError> {
    let mut reader = CandumpReader::open(path)?;
    let mut out = Vec::new();
    for line in &mut reader {
        let line = line?;
        let LogFrame::Can(f) = line.frame else {
            panic!("line {}: not a classic frame", line.line);
        };
        out.push((line.t_ns, line.iface.to_string(), f));
    }
    Ok((out, reader.shortfalls().to_vec()))
}

fn end() -> RunEnd {
    RunEnd {
        t_ns: 10_000_000_000,
        outcome: "PASS".into(),
        aborted: None,
    }
}

fn servo_status(stroke_mm: f64, counter: u8) -> CanFrame {
    let spec = message_by_name("ServoStatus").unwrap();
    let m = build(spec, |s| (s.name == "Stroke_mm").then_some(stroke_mm)).unwrap();
    encode(&m, counter).unwrap()
}

/// `n` frames 1 ms apart (µs-exact times, as candump keeps µs), of every kind: decodable,
/// unknown ID, extended, remote, short.
fn frames(n: u64) -> Vec<(u64, bool, CanFrame)> {
    (0..n)
        .map(|i| {
            let t_ns = 1_000 + i * 1_000_000;
            let frame = match i % 5 {
                0 | 1 => servo_status(i as f64 % 20.0, (i % 16) as u8),
                2 => CanFrame::standard(0x7AB, &[i as u8, 0xFF, 0x00]).unwrap(),
                3 => CanFrame::new(ExtendedId::new(0x18DA_F110 + i as u32).unwrap(), &[1; 8])
                    .unwrap(),
                _ => {
                    CanFrame::new_remote(StandardId::new(0x210).unwrap(), (i % 9) as usize).unwrap()
                }
            };
            (t_ns, i % 3 == 0, frame)
        })
        .collect()
}

fn pose(t_ns: u64) -> Pose {
    let a = t_ns as f64 * 1e-8;
    Pose {
        t_ns,
        theta_deg: [[0.0, 100.0 - a, -a], [a, 100.0, 0.0], [-a, 100.0, 0.0]],
        stroke_mm: a / 10.0,
        depth_mm: a,
        gear_deg: a,
        knuckles_mm: [[
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 81.0],
            [0.0, 0.0, 151.0],
            [0.0, 0.0, 211.0],
        ]; 3],
        grasp: None,
    }
}

/// Writes `frames` with a pose every 5 ms and a verdict per second.
fn record(rec: &mut Recording, frames: &[(u64, bool, CanFrame)]) {
    for (i, (t, tx, f)) in frames.iter().enumerate() {
        rec.frame(*t, *tx, f).unwrap();
        if i % 5 == 0 {
            rec.pose(&pose(*t)).unwrap();
        }
        // Bursts of verdicts, as at a step's end.
        if i % 1000 == 999 {
            for k in 0..3 {
                rec.verdict(&synthetic_verdict(*t, i, k)).unwrap();
            }
        }
    }
}

fn synthetic_verdict(t_ns: u64, i: usize, k: usize) -> Verdict {
    Verdict {
        t_ns,
        subject: recorder::Subject::Check(format!("check {i}.{k}")),
        passed: (i + k) % 2000 == 999,
        message: "synthetic".into(),
    }
}

/// [`record`] through a [`BackgroundRecording`].
fn record_in_background(rec: &mut BackgroundRecording, frames: &[(u64, bool, CanFrame)]) {
    for (i, (t, tx, f)) in frames.iter().enumerate() {
        rec.frame(*t, *tx, f);
        if i % 5 == 0 {
            rec.pose(&pose(*t));
        }
        if i % 1000 == 999 {
            for k in 0..3 {
                rec.verdict(synthetic_verdict(*t, i, k));
            }
        }
    }
}

/// `<dir>/<name>.*` are finished files holding `frames`: an MCAP with its summary, the
/// candump log and the plot.
fn assert_complete(dir: &Path, name: &str, frames: &[(u64, bool, CanFrame)]) {
    let mcap_path = dir.join(format!("{name}.mcap"));
    let bytes = std::fs::read(&mcap_path).unwrap();
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "drop wrote the summary"
    );
    // Whole, but the run never reached its end (no `end_run`).
    assert_eq!(
        mcap_frames(&mcap_path),
        (frames.to_vec(), vec![Shortfall::NoEndOfRun])
    );
    assert_candump(&dir.join(format!("{name}.candump.log")), frames);
    assert!(dir.join(format!("{name}.svg")).exists());
}

/// The log's stamps are run times after the fixed candump epoch.
const EPOCH_NS: u64 = recorder::CANDUMP_EPOCH_S * 1_000_000_000;

fn assert_candump(path: &Path, frames: &[(u64, bool, CanFrame)]) {
    let (back, short) = candump_frames(path).unwrap();
    assert!(short.is_empty(), "{short:?}");
    assert_eq!(back.len(), frames.len());
    for ((t, iface, f), (t0, _, f0)) in back.iter().zip(frames) {
        assert_eq!((*t - EPOCH_NS, iface.as_str(), f), (*t0, "twin0", f0));
    }
}

#[test]
fn candump_log_gives_back_the_frames_and_times() {
    let dir = out_dir("candump");
    let frames = frames(500);
    let mut rec = Recording::create(&dir, &meta("candump")).unwrap();
    record(&mut rec, &frames);
    let files = rec.finish().unwrap();
    assert_eq!(files.candump, dir.join("candump.candump.log"));
    assert_candump(&files.candump, &frames);
    let svg = std::fs::read_to_string(&files.plot).unwrap();
    assert!(svg.contains("angle (deg)") && svg.contains("stroke (mm)"));
    assert!(!svg.contains("force (N)"), "no grasp, no force panel");
}

#[test]
fn mcap_gives_back_the_frames_and_says_what_ran() {
    let dir = out_dir("mcap");
    let frames = frames(2500);
    let mut rec = Recording::create(&dir, &meta("mcap")).unwrap();
    record(&mut rec, &frames);
    rec.end_run(&end()).unwrap();
    let files = rec.finish().unwrap();
    assert_eq!(mcap_frames(&files.mcap), (frames.clone(), vec![]));

    let bytes = std::fs::read(&files.mcap).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let schema_of: BTreeMap<&str, &str> = summary
        .channels
        .values()
        .map(|c| (c.topic.as_str(), c.schema.as_ref().unwrap().name.as_str()))
        .collect();
    for (topic, schema) in [
        ("/tf", "foxglove.FrameTransforms"),
        ("/scene", "foxglove.SceneUpdate"),
        ("/log", "foxglove.Log"),
        ("/can/raw", "effector.CanFrame"),
        ("/can/ServoStatus", "effector.ServoStatus"),
        ("/joints", "effector.Joints"),
        ("/verdicts", "effector.Verdict"),
    ] {
        assert_eq!(
            schema_of.get(topic),
            Some(&schema),
            "{topic}: {schema_of:?}"
        );
    }
    for c in summary.channels.values() {
        let binary = c.topic.starts_with("/can/")
            || ["/tf", "/joints", "/grasp"].contains(&c.topic.as_str());
        let (encoding, schema_encoding) = if binary {
            ("protobuf", "protobuf")
        } else {
            ("json", "jsonschema")
        };
        assert_eq!(c.message_encoding, encoding, "{}", c.topic);
        assert_eq!(
            c.schema.as_ref().unwrap().encoding,
            schema_encoding,
            "{}",
            c.topic
        );
    }

    assert_eq!(summary.attachment_indexes.len(), 1);
    let att = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(att.name, "scenarios/mcap.yaml");
    assert_eq!(att.media_type, "application/yaml");
    assert_eq!(&*att.data, meta("mcap").scenario_yaml.as_bytes());

    let metadata: BTreeMap<String, BTreeMap<String, String>> = summary
        .metadata_indexes
        .iter()
        .map(|i| {
            let m = mcap::read::metadata(&bytes, i).unwrap();
            (m.name, m.metadata)
        })
        .collect();
    let run = &metadata["effector-hil"];
    assert_eq!(run["seed"], "7");
    assert_eq!(run["version"], "0.1.0-test");
    assert_eq!(run["target"], "in-process twin");
    assert_eq!(run["scenario"], "mcap");
    let end = &metadata["effector-hil.end"];
    assert_eq!(
        (end["outcome"].as_str(), end["frames"].as_str()),
        ("PASS", "2500")
    );
    let result = &metadata["effector-hil.result"];
    assert_eq!(result["frames"], "2500");
    // Two bursts of three (after frames 999 and 1999): only `check 999.0` passes.
    assert_eq!(
        (
            result["checks_passed"].as_str(),
            result["checks_failed"].as_str()
        ),
        ("1", "5")
    );

    let mut seen = BTreeMap::<String, usize>::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.as_str();
        let (t_ns, data) = (m.log_time, &m.data[..]);
        let stamp = |t: Option<proto::Timestamp>| {
            let t = t.unwrap();
            t.seconds as u64 * 1_000_000_000 + t.nanos as u64
        };
        match topic {
            "/tf" => {
                let v = proto::FrameTransforms::decode(data).unwrap();
                assert_eq!(v.transforms.len(), 13);
                assert_eq!(stamp(v.transforms[0].timestamp), t_ns);
            }
            "/joints" => {
                let v = proto::Joints::decode(data).unwrap();
                assert_eq!(stamp(v.timestamp), t_ns);
                assert_eq!(v.middle.unwrap().theta2_deg, pose(t_ns).theta_deg[0][1]);
            }
            "/can/raw" => {
                let v = proto::CanFrame::decode(data).unwrap();
                assert_eq!(stamp(v.timestamp), t_ns);
            }
            // The per-message channels: checked field by field in the crate's unit tests
            // and against their descriptors by the Python cross-check.
            t if t.starts_with("/can/") => {}
            _ => {
                let v: serde_json::Value = serde_json::from_slice(data).unwrap();
                let stamped = v
                    .get("timestamp")
                    .or_else(|| v.pointer("/entities/0/timestamp"));
                assert!(
                    stamped.is_some_and(|t| t["sec"].is_u64() && t["nsec"].is_u64()),
                    "{topic}"
                );
                if topic == "/scene" {
                    assert!(v["entities"][0]["lines"][0]["points"].is_array());
                    // Without a grasp: the viscera at rest, no contacts, no arrows.
                    let ids = entity_ids(&v);
                    assert!(ids.contains(&"viscera") && !ids.contains(&"contacts"));
                    let z = entity(&v, "viscera")["spheres"][0]["pose"]["position"]["z"].clone();
                    assert_eq!(z.as_f64(), Some((180.0 + 90.0) * 1e-3));
                    assert!(v["entities"].as_array().unwrap().iter().all(no_arrows));
                }
            }
        }
        *seen.entry(m.channel.topic.clone()).or_default() += 1;
    }
    assert_eq!(seen["/can/raw"], 2500);
    assert_eq!(seen["/can/ServoStatus"], 1000);
    assert_eq!(seen["/joints"], 500);
    assert_eq!(seen["/verdicts"], 6);
    assert!(!seen.contains_key("/grasp"), "{seen:?}");
    // The full scene once a second, nothing in between.
    assert_eq!(seen["/scene"], 3);
    // 2.5 s of poses at 200 Hz, 3D topics at 50 Hz.
    assert!((120..=130).contains(&seen["/tf"]), "{seen:?}");
}

#[test]
fn a_recording_dropped_by_a_panic_is_complete() {
    let dir = out_dir("panic");
    let frames = frames(1500);
    let result = std::panic::catch_unwind(|| {
        let mut rec = Recording::create(&dir, &meta("panic")).unwrap();
        record(&mut rec, &frames);
        panic!("a check blew up mid-run");
    });
    assert!(result.is_err());
    assert_complete(&dir, "panic", &frames);
}

#[test]
fn a_killed_recording_keeps_the_log_and_the_mcap_up_to_the_last_flush() {
    let dir = out_dir("killed");
    let frames = frames(3500);
    let mut rec = Recording::create(&dir, &meta("killed")).unwrap();
    record(&mut rec, &frames);
    // Neither finish nor Drop runs, as under SIGKILL.
    std::mem::forget(rec);
    let (logged, _) = candump_frames(&dir.join("killed.candump.log")).unwrap();
    assert!(logged.len() < frames.len(), "buffered since the last flush");
    assert_candump(&dir.join("killed.candump.log"), &frames[..logged.len()]);
    let last = frames.last().unwrap().0;
    assert!(last - (logged.last().unwrap().0 - EPOCH_NS) <= FLUSH_PERIOD_NS);
    let (back, short) = mcap_frames(&dir.join("killed.mcap"));
    assert_eq!(back[..], frames[..back.len()]);
    // Cut after a flush: between records, and without the end of the run.
    assert!(
        matches!(
            short[..],
            [Shortfall::McapCut { into: 0, .. }, Shortfall::NoEndOfRun]
        ),
        "{short:?}"
    );
    let last = frames.last().unwrap().0;
    let flushed_until = back.last().unwrap().0;
    assert!(
        last - flushed_until <= FLUSH_PERIOD_NS,
        "{flushed_until} vs {last}"
    );
}

/// A burst of verdicts reaches the MCAP once the next frame is recorded: a process killed
/// right after that frame leaves them in the file.
#[test]
fn verdicts_are_flushed_before_the_next_frame() {
    let dir = out_dir("killed-after-verdicts");
    let frames = frames(300);
    let mut rec = Recording::create(&dir, &meta("verdicts")).unwrap();
    for (t, tx, f) in &frames[..200] {
        rec.frame(*t, *tx, f).unwrap();
    }
    let t = frames[199].0;
    for k in 0..3 {
        rec.verdict(&synthetic_verdict(t, 199, k)).unwrap();
    }
    let path = dir.join("verdicts.mcap");
    assert!(
        read_mcap(&path).unwrap().verdicts.is_empty(),
        "not flushed yet"
    );
    let (t, tx, f) = &frames[200];
    rec.frame(*t, *tx, f).unwrap();
    std::mem::forget(rec);
    let back: Vec<String> = read_mcap(&path)
        .unwrap()
        .verdicts
        .into_iter()
        .map(|v| v.subject.to_string())
        .collect();
    assert_eq!(back, ["check 199.0", "check 199.1", "check 199.2"]);
    assert_eq!(mcap_frames(&path).0[..], frames[..200]);
}

#[test]
fn a_truncated_mcap_is_read_as_far_as_it_goes() {
    let dir = out_dir("truncated");
    let frames = frames(3000);
    let mut rec = Recording::create(&dir, &meta("truncated")).unwrap();
    record(&mut rec, &frames);
    let files = rec.finish().unwrap();
    let bytes = std::fs::read(&files.mcap).unwrap();
    let cut_path = dir.join("cut.mcap");
    let mut longest = 0;
    for k in 1..100 {
        let cut = bytes.len() * k / 100 + k % 7;
        std::fs::write(&cut_path, &bytes[..cut.min(bytes.len())]).unwrap();
        let (back, short) = mcap_frames(&cut_path);
        assert_eq!(back[..], frames[..back.len()], "cut at {cut}");
        if cut < bytes.len() {
            assert!(
                matches!(short.first(), Some(Shortfall::McapCut { .. })),
                "cut at {cut}: {short:?}"
            );
        }
        assert!(
            back.len() >= longest,
            "a longer prefix never reads fewer frames"
        );
        longest = back.len();
    }
    assert!(longest > 2000, "{longest}");
    std::fs::write(&cut_path, &bytes[..4]).unwrap();
    let short = read_mcap(&cut_path).unwrap().shortfalls;
    assert!(
        matches!(
            short[0],
            Shortfall::McapCut {
                offset: 0,
                into: 4,
                ..
            }
        ),
        "{short:?}"
    );
    std::fs::write(&cut_path, b"not an MCAP file").unwrap();
    assert!(matches!(
        read_mcap(&cut_path),
        Err(RecordError::McapCorrupt { offset: 0, .. })
    ));
}

#[test]
fn times_stay_monotonic_and_errors_name_the_file() {
    let dir = out_dir("monotonic");
    let f = servo_status(1.0, 0);
    let mut rec = Recording::create(&dir, &meta("monotonic")).unwrap();
    rec.frame(5_000_000, true, &f).unwrap();
    rec.frame(3_000_000, false, &f).unwrap();
    let files = rec.finish().unwrap();
    let times: Vec<u64> = candump_frames(&files.candump)
        .unwrap()
        .0
        .iter()
        .map(|x| x.0 - EPOCH_NS)
        .collect();
    assert_eq!(times, [5_000_000, 5_000_000]);

    let bad = dir.join("bad.log");
    std::fs::write(
        &bad,
        "(0000000000.000001) vcan0 110#00\n\n(1.0) vcan0 110#XYZ\n",
    )
    .unwrap();
    let err = candump_frames(&bad).unwrap_err().to_string();
    assert!(err.contains("bad.log line 3"), "{err}");
    let err = candump_frames(&dir.join("missing.log"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("missing.log") && err.contains("No such file"),
        "{err}"
    );
}

#[test]
fn a_recording_can_move_to_another_thread() {
    fn assert_send<T: Send>() {}
    assert_send::<Recording>();
    assert_send::<BackgroundRecording>();
}

#[test]
fn a_background_recording_writes_the_same_files() {
    let frames = frames(2500);
    let direct = out_dir("direct");
    let mut rec = Recording::create(&direct, &meta("same")).unwrap();
    record(&mut rec, &frames);
    rec.end_run(&end()).unwrap();
    let a = rec.finish().unwrap();
    let background = out_dir("background");
    let mut rec = BackgroundRecording::create(&background, &meta("same")).unwrap();
    record_in_background(&mut rec, &frames);
    rec.end_run(end());
    let b = rec.finish().unwrap();
    assert!(read_mcap(&b.mcap).unwrap().shortfalls.is_empty());
    for (x, y) in [
        (&a.mcap, &b.mcap),
        (&a.candump, &b.candump),
        (&a.plot, &b.plot),
    ] {
        assert!(
            std::fs::read(x).unwrap() == std::fs::read(y).unwrap(),
            "{} and {} differ",
            x.display(),
            y.display()
        );
    }
}

#[test]
fn a_background_recording_dropped_by_a_panic_is_complete() {
    let dir = out_dir("background-panic");
    let frames = frames(1500);
    let result = std::panic::catch_unwind(|| {
        let mut rec = BackgroundRecording::create(&dir, &meta("panic")).unwrap();
        record_in_background(&mut rec, &frames);
        panic!("a check blew up mid-run");
    });
    assert!(result.is_err());
    assert_complete(&dir, "panic", &frames);
}

/// The ids of a `/scene` message's entities.
fn entity_ids(scene: &serde_json::Value) -> Vec<&str> {
    scene["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect()
}

/// The entity `id` of a `/scene` message.
fn entity<'a>(scene: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    let entities = scene["entities"].as_array().unwrap();
    entities.iter().find(|e| e["id"] == id).unwrap()
}

fn no_arrows(entity: &serde_json::Value) -> bool {
    entity["arrows"].as_array().is_some_and(Vec::is_empty)
}

/// Where the test's viscera are at `t_ns`: pulled out 10 mm per 100 ms from 180 mm.
fn viscera_depth_mm(t_ns: u64) -> f64 {
    180.0 - t_ns as f64 * 1e-7
}

/// The one contact of [`grasp_pose`]: the middle finger's middle knuckle, 5 N.
const POINT_MM: [f64; 3] = [10.0, -4.0, 150.0];
const FORCE_N: [f64; 3] = [3.0, 0.0, 4.0];

/// [`pose`] with a grasp: the viscera moving, one contact, held from 0.5 s.
fn grasp_pose(t_ns: u64) -> Pose {
    let mut contacts = [[recorder::Contact::default(); 3]; 3];
    contacts[0][1] = recorder::Contact {
        point_mm: POINT_MM,
        force_n: FORCE_N,
    };
    Pose {
        grasp: Some(recorder::GraspPose {
            viscera_depth_mm: viscera_depth_mm(t_ns),
            held: t_ns >= 500_000_000,
            grip_n: 5.0,
            contact_n: [5.0, 0.0, 0.0],
            slip_mm: 0.25,
            contacts,
        }),
        ..pose(t_ns)
    }
}

/// `v` rotated by the unit quaternion `q` ({x, y, z, w}): q v q*.
fn rotate(q: &serde_json::Value, v: [f64; 3]) -> [f64; 3] {
    let c = |k: &str| q[k].as_f64().unwrap();
    let (w, u) = (c("w"), [c("x"), c("y"), c("z")]);
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v).map(|x| 2.0 * x);
    let ut = cross(u, t);
    [0, 1, 2].map(|i| v[i] + w * t[i] + ut[i])
}

fn xyz(v: &serde_json::Value) -> [f64; 3] {
    ["x", "y", "z"].map(|k| v[k].as_f64().unwrap())
}

#[test]
fn a_grasp_is_drawn_where_it_is_and_recorded_on_its_channel() {
    let dir = out_dir("grasp");
    let mut rec = Recording::create(&dir, &meta("grasp")).unwrap();
    // 1.5 s of poses every 10 ms.
    let times: Vec<u64> = (0..150).map(|i| i * 10_000_000).collect();
    for &t in &times {
        rec.pose(&grasp_pose(t)).unwrap();
    }
    rec.end_run(&end()).unwrap();
    let files = rec.finish().unwrap();

    let bytes = std::fs::read(&files.mcap).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let schema = summary
        .channels
        .values()
        .find(|c| c.topic == "/scene")
        .unwrap()
        .schema
        .clone()
        .unwrap();
    let schema: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
    let arrow = &schema["properties"]["entities"]["items"]["properties"]["arrows"]["items"];
    assert_eq!(arrow["title"], "foxglove.ArrowPrimitive");
    for field in [
        "pose",
        "shaft_length",
        "shaft_diameter",
        "head_length",
        "head_diameter",
        "color",
    ] {
        assert!(arrow["properties"][field].is_object(), "{field}");
    }

    let mut grasps = Vec::new();
    let mut scenes = Vec::new();
    let mut tf = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/grasp" => {
                assert_eq!(m.channel.schema.as_ref().unwrap().name, "effector.Grasp");
                grasps.push((m.log_time, proto::Grasp::decode(&m.data[..]).unwrap()));
            }
            "/scene" => {
                let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                scenes.push((m.log_time, v));
            }
            "/tf" => tf += 1,
            _ => {}
        }
    }

    // Every pose on /grasp, as given.
    assert_eq!(grasps.len(), times.len());
    for ((t, g), &t0) in grasps.iter().zip(&times) {
        assert_eq!(*t, t0);
        let stamp = g.timestamp.unwrap();
        assert_eq!(
            stamp.seconds as u64 * 1_000_000_000 + stamp.nanos as u64,
            t0
        );
        assert_eq!(
            (g.grip_n, g.middle_n, g.left_n, g.right_n),
            (5.0, 5.0, 0.0, 0.0)
        );
        assert_eq!(g.viscera_depth_mm, viscera_depth_mm(t0));
        assert_eq!((g.slip_mm, g.held), (0.25, t0 >= 500_000_000));
    }

    // The viscera and the contacts move with /tf (50 Hz), the rest once a second.
    assert_eq!(scenes.len(), tf);
    assert!((70..=80).contains(&tf), "{tf}");
    let full: Vec<u64> = scenes
        .iter()
        .filter(|(_, v)| entity_ids(v).contains(&"carcass"))
        .map(|(t, _)| *t)
        .collect();
    assert_eq!(full, [0, 1_000_000_000]);
    for (t, v) in &scenes {
        let ids = entity_ids(v);
        assert!(
            ids.contains(&"viscera") && ids.contains(&"contacts"),
            "{ids:?}"
        );
        if !full.contains(t) {
            assert_eq!(ids, ["viscera", "contacts"]);
        }

        // The ellipsoid's centre: the top's depth plus the z semi-axis, in the carcass frame.
        let viscera = entity(v, "viscera");
        assert_eq!(viscera["frame_id"], "carcass");
        let sphere = &viscera["spheres"][0];
        let [x, y, z] = xyz(&sphere["pose"]["position"]);
        let expected_z = (viscera_depth_mm(*t) + 90.0) * 1e-3;
        assert_eq!((x, y), (0.0, 0.0));
        assert!((z - expected_z).abs() < 1e-12, "{t}: {z} vs {expected_z}");
        assert_eq!(xyz(&sphere["size"]), [0.073, 0.073, 0.180]);
        // Held from 0.5 s: green; touched before: amber.
        let (r, g) = (
            sphere["color"]["r"].as_f64().unwrap(),
            sphere["color"]["g"].as_f64().unwrap(),
        );
        if *t >= 500_000_000 {
            assert!(g > r, "{t}: held is green");
        } else {
            assert!(r > g && g > 0.5, "{t}: touched is amber");
        }

        // One arrow, in the hand frame, from the contact point along the force, 5 mm/N.
        let contacts = entity(v, "contacts");
        assert_eq!(contacts["frame_id"], "hand");
        assert_eq!(contacts["frame_locked"], true);
        let arrows = contacts["arrows"].as_array().unwrap();
        assert_eq!(arrows.len(), 1, "the knuckles without force have no arrow");
        let a = &arrows[0];
        let tail = xyz(&a["pose"]["position"]);
        for i in 0..3 {
            assert!((tail[i] - POINT_MM[i] * 1e-3).abs() < 1e-12, "{tail:?}");
        }
        let length = a["shaft_length"].as_f64().unwrap() + a["head_length"].as_f64().unwrap();
        let newtons = FORCE_N.iter().map(|f| f * f).sum::<f64>().sqrt();
        assert!((length - 5.0 * newtons * 1e-3).abs() < 1e-12, "{length}");
        let dir = rotate(&a["pose"]["orientation"], [1.0, 0.0, 0.0]);
        for i in 0..3 {
            assert!((dir[i] - FORCE_N[i] / newtons).abs() < 1e-12, "{dir:?}");
        }
        assert!(a["shaft_diameter"].as_f64().unwrap() > 0.0);
        assert!(a["head_diameter"].as_f64().unwrap() > a["shaft_diameter"].as_f64().unwrap());
        // Only the contacts entity has arrows.
        let entities = v["entities"].as_array().unwrap();
        assert!(
            entities
                .iter()
                .filter(|e| e["id"] != "contacts")
                .all(no_arrows)
        );
    }

    let svg = std::fs::read_to_string(&files.plot).unwrap();
    assert!(
        svg.contains("force (N)") && svg.contains("grip (N)"),
        "force panel"
    );
    assert!(svg.contains("angle (deg)") && svg.contains("stroke (mm)"));
}
