//! `twin serve --control-stdin`: the control-line format and its reader (no CAN needed).

use std::sync::mpsc;

use clap::Parser;
use twin::boards::BoardId;
use twin::cli::{Cli, Command};
use twin::injection::{Clear, FaultChange, InjectionKind, SensorJoint};
use twin::injection::{control_line, parse_control_line, read_control};
use twin::{Finger, Injection};

#[test]
fn good_lines_parse_to_injections() {
    assert_eq!(
        parse_control_line(1, "\"tendon_break\"\n"),
        Ok(Some(Injection::TendonBreak.into()))
    );
    assert_eq!(
        parse_control_line(2, r#"  {"tendon_slack": {"extra_mm": 1.5}}  "#),
        Ok(Some(Injection::TendonSlack { extra_mm: 1.5 }.into()))
    );
    assert_eq!(
        parse_control_line(3, r#"{"board_silent":{"board":"gear"}}"#),
        Ok(Some(
            Injection::BoardSilent {
                board: BoardId::Gear
            }
            .into()
        ))
    );
    assert_eq!(parse_control_line(4, "   \n"), Ok(None), "blank line");
}

/// One injection of every kind, in `InjectionKind::ALL` order.
fn every_kind() -> [Injection; 8] {
    [
        Injection::ServoStall,
        Injection::TendonSlack { extra_mm: 0.75 },
        Injection::TendonBreak,
        Injection::GearStall,
        Injection::StageStall,
        Injection::SensorNoise { std_deg: 0.2 },
        Injection::SensorOffset {
            finger: Finger::Left,
            joint: 2,
            offset_deg: -3.5,
        },
        Injection::BoardSilent {
            board: BoardId::Stage,
        },
    ]
}

#[test]
fn kinds_are_named_and_parameterised_as_serde_writes_them() {
    let all = every_kind();
    let kinds: Vec<InjectionKind> = all.iter().map(Injection::kind).collect();
    assert_eq!(kinds, InjectionKind::ALL, "one of each, in order");
    for i in &all {
        let json: serde_json::Value =
            serde_json::from_str(&control_line(&i.clone().into())).unwrap();
        let (tag, mut params): (String, Vec<String>) = match json {
            serde_json::Value::String(tag) => (tag, Vec::new()),
            serde_json::Value::Object(m) => {
                let (tag, fields) = m.into_iter().next().unwrap();
                (tag, fields.as_object().unwrap().keys().cloned().collect())
            }
            other => panic!("{other}"),
        };
        assert_eq!(tag, i.kind().name());
        // `finger` rides with `joint`: scenario files name both in one signal.
        params.retain(|p| p != "finger");
        let mut expected = i.kind().parameters().to_vec();
        params.sort_unstable();
        expected.sort_unstable();
        assert_eq!(params, expected, "{tag}");
    }
}

#[test]
fn every_injection_survives_the_control_channel() {
    let all = every_kind();
    for (i, injection) in all.iter().enumerate() {
        let change = FaultChange::Start(injection.clone());
        let line = control_line(&change);
        assert!(!line.contains('\n'), "one line: {line}");
        assert_eq!(parse_control_line(i + 1, &line), Ok(Some(change)), "{line}");
    }
    // The representation is part of the protocol between harness and twin: keep it stable.
    assert_eq!(
        control_line(&Injection::TendonBreak.into()),
        r#""tendon_break""#
    );
    assert_eq!(
        control_line(&Injection::TendonSlack { extra_mm: 1.5 }.into()),
        r#"{"tendon_slack":{"extra_mm":1.5}}"#
    );
}

/// One clear of every kind that has one, in `InjectionKind::ALL` order.
fn every_clear() -> [Clear; 8] {
    [
        Clear::ServoStall,
        Clear::TendonSlack,
        Clear::GearStall,
        Clear::StageStall,
        Clear::SensorNoise,
        Clear::SensorOffset { joint: None },
        Clear::SensorOffset {
            joint: Some(SensorJoint {
                finger: Finger::Right,
                joint: 3,
            }),
        },
        Clear::BoardSilent {
            board: BoardId::Sensor,
        },
    ]
}

#[test]
fn every_clear_survives_the_control_channel_and_names_its_injection() {
    for (i, clear) in every_clear().into_iter().enumerate() {
        let change = FaultChange::Clear(clear.clone());
        let line = control_line(&change);
        assert!(!line.contains('\n'), "one line: {line}");
        assert!(line.starts_with(r#"{"clear":"#), "{line}");
        assert!(line.contains(clear.kind().name()), "{line}");
        assert_eq!(parse_control_line(i + 1, &line), Ok(Some(change)), "{line}");
    }
    // Part of the protocol between harness and twin, like the injections' lines.
    let line = |c: Clear| control_line(&c.into());
    assert_eq!(line(Clear::ServoStall), r#"{"clear":"servo_stall"}"#);
    assert_eq!(
        line(Clear::SensorOffset { joint: None }),
        r#"{"clear":{"sensor_offset":{}}}"#
    );
    assert_eq!(
        line(Clear::SensorOffset {
            joint: Some(SensorJoint {
                finger: Finger::Left,
                joint: 2
            })
        }),
        r#"{"clear":{"sensor_offset":{"joint":{"finger":"left","joint":2}}}}"#
    );
    assert_eq!(
        line(Clear::BoardSilent {
            board: BoardId::Gear
        }),
        r#"{"clear":{"board_silent":{"board":"gear"}}}"#
    );
}

#[test]
fn a_broken_tendon_has_no_clear_line() {
    let e = parse_control_line(5, r#"{"clear":"tendon_break"}"#).unwrap_err();
    assert_eq!(e.line, 5);
    assert!(e.message.contains("unknown variant `tendon_break`"), "{e}");
    assert!(e.message.contains("`tendon_slack`"), "{e}");
    // A clear says what it clears, and nothing else.
    let e = parse_control_line(6, r#"{"clear":{"board_silent":{}}}"#).unwrap_err();
    assert!(e.message.contains("missing field `board`"), "{e}");
    assert!(parse_control_line(7, r#"{"clear":"servo_stall","at_ms":3}"#).is_err());
}

#[test]
fn a_malformed_line_names_its_line_and_what_is_expected() {
    let e = parse_control_line(7, r#"{"tendon_slack": {"extra_mm": }"#).unwrap_err();
    assert_eq!(e.line, 7);
    let msg = e.to_string();
    assert!(msg.starts_with("control line 7: "), "{msg}");
    assert!(
        msg.contains("each line must be one fault injection as JSON, e.g."),
        "{msg}"
    );
    assert!(msg.contains("(column "), "{msg}");
    assert!(
        !msg.contains("at line 1"),
        "serde's own line count confuses: {msg}"
    );

    let e = parse_control_line(2, "tendon_break").unwrap_err();
    assert_eq!(e.line, 2, "bare word, not JSON");
}

#[test]
fn an_unknown_fault_lists_the_known_ones() {
    let e = parse_control_line(3, r#""tendon_snap""#).unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.line, 3);
    assert!(msg.contains("unknown variant `tendon_snap`"), "{msg}");
    assert!(msg.contains("`tendon_break`"), "{msg}");
    // The harness's own fault is not the twin's.
    assert!(parse_control_line(1, r#""heartbeat_stop""#).is_err());
    // Fields are checked too.
    let e = parse_control_line(4, r#"{"tendon_slack":{"extra_cm":1}}"#).unwrap_err();
    assert!(e.message.contains("extra_cm"), "{e}");
}

#[test]
fn the_reader_skips_bad_lines_and_ends_at_eof() {
    // Line 5 is not UTF-8; the last line has no newline (EOF ends it).
    let mut bytes = b"\"servo_stall\"\n{oops\n\n\"gear_stall\"\n".to_vec();
    bytes.extend_from_slice(b"\xff\xfe\n{\"sensor_noise\":{\"std_deg\":0.5}}");
    let (tx, rx) = mpsc::channel();
    let mut errors = Vec::new();
    let lines = read_control(&bytes[..], &tx, &mut errors);
    drop(tx);
    assert_eq!(lines, 6);
    assert_eq!(
        rx.iter().collect::<Vec<_>>(),
        [
            Injection::ServoStall.into(),
            Injection::GearStall.into(),
            Injection::SensorNoise { std_deg: 0.5 }.into()
        ]
    );
    let errors = String::from_utf8(errors).unwrap();
    let lines: Vec<&str> = errors.lines().collect();
    assert_eq!(lines.len(), 2, "{errors}");
    assert!(
        lines[0].starts_with("twin serve: control line 2: ")
            && lines[0].ends_with("(line ignored)"),
        "{errors}"
    );
    assert!(
        lines[1].starts_with("twin serve: control line 5: not UTF-8"),
        "{errors}"
    );
}

#[test]
fn the_reader_stops_when_the_loop_is_gone() {
    let (tx, rx) = mpsc::channel::<FaultChange>();
    drop(rx);
    let mut errors = Vec::new();
    let lines = read_control(
        "\"servo_stall\"\n\"gear_stall\"\n".as_bytes(),
        &tx,
        &mut errors,
    );
    assert_eq!(lines, 1);
    assert!(errors.is_empty());
}

#[test]
fn serve_takes_the_control_stdin_flag() {
    let parse = |args: &[&str]| match Cli::try_parse_from(args).unwrap().command {
        Command::Serve(a) => a.control_stdin,
        Command::Model(_) | Command::Fit(_) => unreachable!(),
    };
    assert!(parse(&[
        "twin",
        "serve",
        "--bus",
        "vcan0",
        "--control-stdin"
    ]));
    assert!(!parse(&["twin", "serve", "--bus", "vcan0"]));
}
