//! `harness run --live`: a WebSocket client speaking the Foxglove protocol (`foxglove.sdk.v1`,
//! inline schemas; as the Foxglove
//! app does) sees the recording's channels advertised with their schemas, subscribes, and
//! decodes what a run sends: the same verdicts, in the same order, as the MCAP file holds.

use std::net::TcpStream;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use base64::Engine as _;
use prost::Message as _;
use serde_json::{Value, json};
use tungstenite::client::IntoClientRequest as _;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

type Ws = WebSocket<MaybeTlsStream<TcpStream>>;

fn connect(port: u16) -> Ws {
    let mut req = format!("ws://127.0.0.1:{port}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (ws, resp) = tungstenite::connect(req).expect("the live view accepts a client");
    assert_eq!(resp.headers()["Sec-WebSocket-Protocol"], "foxglove.sdk.v1");
    if let MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
    }
    ws
}

/// Text messages until the advertised channels include every topic in `want`.
fn advertised(ws: &mut Ws, want: &[&str]) -> Vec<Value> {
    let mut channels: Vec<Value> = vec![];
    let until = Instant::now() + Duration::from_secs(10);
    while want
        .iter()
        .any(|t| !channels.iter().any(|c| c["topic"] == *t))
    {
        assert!(
            Instant::now() < until,
            "not advertised: {want:?} in {channels:?}"
        );
        if let Ok(Message::Text(t)) = ws.read() {
            let v: Value = serde_json::from_str(&t).unwrap();
            if v["op"] == "advertise" {
                channels.extend(v["channels"].as_array().unwrap().iter().cloned());
            }
        }
    }
    channels
}

fn channel<'a>(channels: &'a [Value], topic: &str) -> &'a Value {
    channels.iter().find(|c| c["topic"] == topic).unwrap()
}

#[test]
fn a_client_sees_the_channels_and_decodes_a_run() {
    let server = harness::live::serve("127.0.0.1:0").expect("the live view starts");
    let mut ws = connect(server.port());
    let channels = advertised(
        &mut ws,
        &["/joints", "/tf", "/verdicts", "/can/ServoStatus"],
    );

    // The schemas are the recording's: protobuf descriptors (base64) and JSON Schemas.
    let specs = recorder::channel_specs();
    for spec in &specs {
        let c = channel(&channels, &spec.topic);
        assert_eq!(c["schemaName"], spec.schema_name.as_str());
        assert_eq!(c["encoding"], spec.message_encoding);
        let schema = c["schema"].as_str().unwrap();
        let bytes = if spec.schema_encoding == "protobuf" {
            base64::engine::general_purpose::STANDARD
                .decode(schema)
                .unwrap()
        } else {
            schema.as_bytes().to_vec()
        };
        assert_eq!(bytes, spec.schema, "{}", spec.topic);
    }
    let fds = base64::engine::general_purpose::STANDARD
        .decode(channel(&channels, "/joints")["schema"].as_str().unwrap())
        .unwrap();
    let fds = prost_types::FileDescriptorSet::decode(fds.as_slice()).unwrap();
    assert!(
        fds.file
            .iter()
            .any(|f| f.package() == "effector"
                && f.message_type.iter().any(|m| m.name() == "Joints"))
    );

    let subscribe: Vec<Value> = ["/tf", "/verdicts"]
        .iter()
        .enumerate()
        .map(|(i, t)| json!({"id": i, "channelId": channel(&channels, t)["id"]}))
        .collect();
    ws.send(Message::text(
        json!({"op": "subscribe", "subscriptions": subscribe}).to_string(),
    ))
    .unwrap();
    // The server takes the subscription on its own thread: give it a moment.
    std::thread::sleep(Duration::from_millis(300));

    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/full-cycle.yaml");
    let job = harness::suite::Job {
        scenario: harness::scenario::load(&path).unwrap(),
        path,
    };
    let out = std::env::temp_dir().join(format!("live-view-{}", std::process::id()));
    let report = harness::suite::run_in_process(&job, 1, Some(&out), &twin::Config::default())
        .expect("the run completes");

    // Binary messages: opcode 1, subscription id (u32 LE), log time (u64 LE), payload.
    let mut verdicts = vec![];
    let mut transforms = 0;
    let mut last_tf_ns = 0;
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        let Ok(Message::Binary(b)) = ws.read() else {
            if !verdicts.is_empty() && transforms > 0 {
                break;
            }
            continue;
        };
        assert_eq!(b[0], 1, "message data opcode");
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
        let t_ns = u64::from_le_bytes(b[5..13].try_into().unwrap());
        let payload = &b[13..];
        if sub == 0 {
            let tf = recorder::proto::FrameTransforms::decode(payload).expect("/tf decodes");
            assert!(tf.transforms.len() >= 4, "{tf:?}");
            assert!(t_ns >= last_tf_ns, "log times go forward");
            last_tf_ns = t_ns;
            transforms += 1;
        } else {
            let v: Value = serde_json::from_slice(payload).expect("/verdicts is JSON");
            verdicts.push((
                v["check"].as_str().unwrap().to_owned(),
                v["passed"].as_bool().unwrap(),
            ));
        }
    }
    assert!(transforms > 0, "no /tf message arrived");

    let mcap = recorder::read_mcap(&out.join("full-cycle.mcap")).unwrap();
    let recorded: Vec<_> = mcap
        .verdicts
        .iter()
        .map(|v| (v.subject.to_string(), v.passed))
        .collect();
    assert_eq!(verdicts, recorded, "live verdicts = the recording's");
    assert!(recorded.len() >= report.steps.len());
    let _ = std::fs::remove_dir_all(&out);
}
