//! The virtual boards behave as the firmware should, seen only through CAN frames.

use can_protocol::catalog;
use can_protocol::e2e::{self, Sequencer};
use can_protocol::messages::Messages;
use can_protocol::vocab::{
    DriveControlValues, DriveRequest, GearCommandValues, MasterHeartbeatValues, MasterState,
    ServoCommandValues, StageCommandValues,
};
use can_protocol::{CanFrame, decode, encode};
use hil_time::DurationNs;
use twin::boards::BoardId;
use twin::injection::{Clear, FaultChange, SensorJoint};
use twin::model::PlantFaults;
use twin::{Config, Injection, Twin};

/// A minimal bus master for tests: heartbeat every 20 ms, commands every 10 ms.
struct Master {
    seq: Vec<Sequencer>,
    heartbeat: bool,
    stroke_mm: f64,
    gear_deg: f64,
    depth_mm: f64,
    rx: Vec<Messages>,
}

impl Master {
    fn new() -> Self {
        Self {
            seq: vec![Sequencer::default(); catalog::MESSAGES.len()],
            heartbeat: true,
            stroke_mm: 0.0,
            gear_deg: 0.0,
            depth_mm: 0.0,
            rx: Vec::new(),
        }
    }

    /// A frame by message and signal names, for the odd frames a test sends once.
    fn named(&mut self, name: &str, values: &[(&str, f64)]) -> CanFrame {
        let spec = catalog::message_by_name(name).unwrap();
        self.frame(can_protocol::codec::build(spec, |s| {
            values.iter().find(|(k, _)| *k == s.name).map(|(_, v)| *v)
        }))
    }

    /// Seals a message (built from its typed values) with its next counter.
    fn frame(&mut self, m: Result<Messages, catalog::OutOfRange>) -> CanFrame {
        let m = m.unwrap();
        let c = self.seq[m.index()].next_counter();
        encode(&m, c).unwrap()
    }

    /// Runs `ms` milliseconds of bus traffic.
    fn run(&mut self, twin: &mut Twin, ms: u64) {
        for _ in 0..ms {
            let t = twin.now().0 / 1_000_000;
            if self.heartbeat && t.is_multiple_of(20) {
                let state = MasterState::Running;
                let uptime_ms = t as f64;
                let f = self.frame(MasterHeartbeatValues { state, uptime_ms }.build());
                twin.handle(&f);
            }
            if t.is_multiple_of(10) {
                let commands = [
                    ServoCommandValues {
                        target_stroke_mm: self.stroke_mm,
                        speed_limit_mm_s: 20.0,
                        current_limit_a: 2.5,
                    }
                    .build(),
                    GearCommandValues {
                        target_angle_deg: self.gear_deg,
                        speed_limit_deg_s: 90.0,
                        current_limit_a: 2.0,
                    }
                    .build(),
                    StageCommandValues {
                        target_depth_mm: self.depth_mm,
                        speed_limit_mm_s: 120.0,
                    }
                    .build(),
                ];
                for c in commands {
                    let f = self.frame(c);
                    twin.handle(&f);
                }
            }
            let out: Vec<CanFrame> = twin.step(DurationNs::from_ms(1)).to_vec();
            for f in out {
                self.rx.push(
                    decode(&f)
                        .expect("the twin only sends valid frames")
                        .message,
                );
            }
        }
    }

    fn last(&self, name: &str) -> &Messages {
        self.rx
            .iter()
            .rev()
            .find(|m| m.name() == name)
            .unwrap_or_else(|| panic!("no {name} received"))
    }

    fn faults(&self, name: &str) -> Vec<(u8, bool)> {
        self.rx
            .iter()
            .filter_map(|m| match m {
                Messages::ServoFault(f) if name == "ServoFault" => {
                    Some((f.code_raw_val(), f.active()))
                }
                Messages::GearFault(f) if name == "GearFault" => {
                    Some((f.code_raw_val(), f.active()))
                }
                _ => None,
            })
            .collect()
    }

    fn enable(&mut self, twin: &mut Twin) {
        self.drive_control(twin, DriveRequest::Enable);
    }

    fn reset(&mut self, twin: &mut Twin) {
        self.drive_control(twin, DriveRequest::FaultReset);
    }

    /// `request` to all three drives.
    fn drive_control(&mut self, twin: &mut Twin, request: DriveRequest) {
        let all = DriveControlValues {
            request,
            servo: true,
            gear: true,
            stage: true,
        };
        let f = self.frame(all.build());
        twin.handle(&f);
    }
}

fn state(m: &Messages) -> f64 {
    m.signal("State").unwrap()
}

const ENABLED: f64 = 2.0;
const FAULT: f64 = 3.0;
const ESTOP: f64 = 4.0;

fn booted_enabled() -> (Twin, Master) {
    let mut twin = Twin::new(Config::default(), 7);
    let mut m = Master::new();
    m.run(&mut twin, 100);
    m.enable(&mut twin);
    m.run(&mut twin, 20);
    assert_eq!(state(m.last("ServoStatus")), ENABLED);
    (twin, m)
}

#[test]
fn boards_boot_then_report_disabled_at_the_dbc_cycle_times() {
    let mut twin = Twin::new(Config::default(), 1);
    let mut m = Master::new();
    m.run(&mut twin, 1000);
    for spec in catalog::MESSAGES
        .iter()
        .filter(|s| s.is_cyclic() && s.sender != "Harness")
    {
        let n = m.rx.iter().filter(|x| x.id() == spec.id).count() as u32;
        assert_eq!(n, 1000 / spec.cycle_time_ms, "{} count over 1 s", spec.name);
    }
    assert_eq!(state(m.last("ServoStatus")), 1.0, "disabled after boot");
    assert_eq!(state(m.last("ServoHeartbeat")), 1.0);
}

#[test]
fn an_enabled_servo_follows_the_stroke_command_and_the_fingers_bend() {
    let (mut twin, mut m) = booted_enabled();
    let rest = m.last("JointAnglesMiddle").signal("Theta2_deg").unwrap();
    m.stroke_mm = 5.0;
    m.run(&mut twin, 1500);
    let stroke = m.last("ServoStatus").signal("Stroke_mm").unwrap();
    assert!((stroke - 5.0).abs() < 0.05, "stroke {stroke}");
    let theta2 = m.last("JointAnglesMiddle").signal("Theta2_deg").unwrap();
    assert!(
        theta2 < rest - 2.0,
        "θ2 went from {rest} to {theta2}: the finger did not bend inward"
    );
}

/// Booted, enabled, and the tendon reeled to 6 mm (the fingers bent, settled).
fn bent_by_6_mm() -> (Twin, Master) {
    let (mut twin, mut m) = booted_enabled();
    m.stroke_mm = 6.0;
    m.run(&mut twin, 1500);
    (twin, m)
}

#[test]
fn heartbeat_loss_trips_the_watchdog_and_the_springs_return_the_fingers() {
    let (mut twin, mut m) = bent_by_6_mm();
    let rest_theta2 = twin.config().model.rest_theta23_deg()[0];
    m.heartbeat = false;
    let before = m.rx.len();
    m.run(&mut twin, 150);
    // 100 ms timeout (BoardsConfig), checked on the firmware's 1 ms tick.
    assert_eq!(state(m.last("ServoStatus")), FAULT);
    assert!(
        m.faults("ServoFault").contains(&(3, true)),
        "Watchdog fault event"
    );
    assert!(m.rx[before..].iter().any(|x| x.name() == "ServoFault"));
    m.run(&mut twin, 2000);
    let theta2 = m.last("JointAnglesMiddle").signal("Theta2_deg").unwrap();
    assert!(
        (theta2 - rest_theta2).abs() < 0.5,
        "θ2 {theta2} back to rest {rest_theta2}"
    );
}

#[test]
fn estop_latches_and_needs_release_and_reset() {
    let (mut twin, mut m) = booted_enabled();
    let f = m.named("EStop", &[("Active", 1.0), ("Source", 0.0)]);
    twin.handle(&f);
    m.run(&mut twin, 20);
    for name in ["ServoStatus", "GearStatus", "StageStatus"] {
        assert_eq!(state(m.last(name)), ESTOP, "{name}");
    }
    assert!(m.faults("ServoFault").contains(&(6, true)));
    // Enable is refused while latched; so is a reset until the stop is released.
    for request in [DriveRequest::Enable, DriveRequest::FaultReset] {
        m.drive_control(&mut twin, request);
        m.run(&mut twin, 20);
        assert_eq!(
            state(m.last("ServoStatus")),
            ESTOP,
            "{request:?} while latched"
        );
    }
    let release = m.named("EStop", &[("Active", 0.0), ("Source", 0.0)]);
    twin.handle(&release);
    m.reset(&mut twin);
    m.enable(&mut twin);
    m.run(&mut twin, 20);
    assert_eq!(state(m.last("ServoStatus")), ENABLED);
}

#[test]
fn corrupted_out_of_range_and_stale_commands_are_not_acted_on() {
    let (mut twin, mut m) = booted_enabled();
    let before = twin.rejected_frames();
    // A corrupted command asking for 8 mm.
    let mut bad = m.named(
        "ServoCommand",
        &[
            ("TargetStroke_mm", 8.0),
            ("SpeedLimit_mm_s", 50.0),
            ("CurrentLimit_A", 2.5),
        ],
    );
    let mut data = *bad.data8();
    data[0] ^= 0xFF;
    bad = CanFrame::standard(0x110, &data).unwrap();
    twin.handle(&bad);
    // A well-sealed command whose raw stroke (30 mm) lies outside the DBC range [0, 20].
    let mut raw = [0u8; 8];
    raw[..2].copy_from_slice(&30_000u16.to_le_bytes());
    raw[2..4].copy_from_slice(&5000u16.to_le_bytes());
    raw[4] = 100;
    e2e::seal(0x110, &mut raw, 9);
    twin.handle(&CanFrame::standard(0x110, &raw).unwrap());
    assert_eq!(twin.rejected_frames(), before + 2);
    m.run(&mut twin, 300);
    let stroke = m.last("ServoStatus").signal("Stroke_mm").unwrap();
    assert!(
        stroke.abs() < 0.1,
        "no command was acted on: stroke {stroke}"
    );
    assert_eq!(m.last("ServoStatus").signal("FaultCommand"), Some(1.0));
    assert_eq!(
        state(m.last("ServoStatus")),
        ENABLED,
        "a bad frame flags, it does not stop the drive"
    );
}

#[test]
fn a_tendon_break_is_reported_and_the_fingers_return() {
    let (mut twin, mut m) = bent_by_6_mm();
    twin.inject(&Injection::TendonBreak);
    m.stroke_mm = 15.0;
    m.run(&mut twin, 2000);
    assert!(
        m.faults("ServoFault")
            .iter()
            .any(|&(c, a)| a && (c == 8 || c == 7)),
        "tendon fault raised: {:?}",
        m.faults("ServoFault")
    );
    let rest = twin.config().model.rest_theta23_deg()[0];
    let theta2 = m.last("JointAnglesMiddle").signal("Theta2_deg").unwrap();
    assert!((theta2 - rest).abs() < 0.5, "θ2 {theta2} rest {rest}");
}

#[test]
fn a_silent_board_sends_nothing() {
    let (mut twin, mut m) = booted_enabled();
    twin.inject(&Injection::BoardSilent {
        board: twin::boards::BoardId::Gear,
    });
    let before = m.rx.len();
    m.run(&mut twin, 200);
    assert!(
        !m.rx[before..]
            .iter()
            .any(|x| x.spec().sender == "GearBoard")
    );
    assert!(
        m.rx[before..]
            .iter()
            .any(|x| x.spec().sender == "ServoBoard")
    );
}

#[test]
fn same_seed_same_frames_and_noise_depends_on_the_seed() {
    let run = |seed: u64| {
        let mut twin = Twin::new(Config::default(), seed);
        twin.inject(&Injection::SensorNoise { std_deg: 0.2 });
        let mut m = Master::new();
        m.run(&mut twin, 100);
        m.enable(&mut twin);
        m.stroke_mm = 4.0;
        let mut frames = Vec::new();
        for _ in 0..500 {
            let t = twin.now().0 / 1_000_000;
            if t.is_multiple_of(20) {
                let f = m.named("MasterHeartbeat", &[("State", 2.0)]);
                twin.handle(&f);
            }
            if t.is_multiple_of(10) {
                let f = m.named(
                    "ServoCommand",
                    &[
                        ("TargetStroke_mm", 4.0),
                        ("SpeedLimit_mm_s", 20.0),
                        ("CurrentLimit_A", 2.5),
                    ],
                );
                twin.handle(&f);
            }
            frames.extend_from_slice(twin.step(DurationNs::from_ms(1)));
        }
        frames
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

/// A drive's position as its status frame reports it.
fn position(m: &Master, board: BoardId) -> f64 {
    let (status, signal) = match board {
        BoardId::Servo => ("ServoStatus", "Stroke_mm"),
        BoardId::Gear => ("GearStatus", "Angle_deg"),
        _ => ("StageStatus", "Depth_mm"),
    };
    m.last(status).signal(signal).unwrap()
}

fn status(m: &Master, board: BoardId) -> &Messages {
    m.last(match board {
        BoardId::Servo => "ServoStatus",
        BoardId::Gear => "GearStatus",
        _ => "StageStatus",
    })
}

#[test]
fn a_cleared_stall_stays_latched_until_reset_then_the_drive_moves_again() {
    for (board, inject, clear, target) in [
        (
            BoardId::Servo,
            Injection::ServoStall,
            Clear::ServoStall,
            6.0,
        ),
        (BoardId::Gear, Injection::GearStall, Clear::GearStall, 30.0),
        (
            BoardId::Stage,
            Injection::StageStall,
            Clear::StageStall,
            50.0,
        ),
    ] {
        let (mut twin, mut m) = booted_enabled();
        twin.inject(&inject);
        let set = |m: &mut Master, v: f64| match board {
            BoardId::Servo => m.stroke_mm = v,
            BoardId::Gear => m.gear_deg = v,
            _ => m.depth_mm = v,
        };
        set(&mut m, target);
        m.run(&mut twin, 600);
        let stuck = position(&m, board);
        assert!(stuck.abs() < 0.05, "{board:?} jammed at rest: {stuck}");
        assert_eq!(state(status(&m, board)), FAULT, "{board:?} stall detected");
        assert_eq!(status(&m, board).signal("FaultStall"), Some(1.0));

        // The jam is gone, but the firmware latched the stall: the drive stays off.
        twin.clear(&clear);
        assert_eq!(*twin.plant().faults(), PlantFaults::default(), "{board:?}");
        m.run(&mut twin, 300);
        assert_eq!(state(status(&m, board)), FAULT, "{board:?} latched");
        assert_eq!(status(&m, board).signal("FaultStall"), Some(1.0));

        // The harness's ordinary reset path: FaultReset, Enable, and it follows again.
        m.reset(&mut twin);
        m.run(&mut twin, 20);
        m.enable(&mut twin);
        m.run(&mut twin, 1500);
        let at = position(&m, board);
        assert!(
            (at - target).abs() < 0.5,
            "{board:?} at {at}, target {target}"
        );
        assert_eq!(state(status(&m, board)), ENABLED, "{board:?}");
        assert_eq!(status(&m, board).signal("FaultStall"), Some(0.0));
    }
}

/// Every reading of the joint-angle frames since `from` equals the twin's true angles
/// (to the DBC's 0.01° step), which no offset and no noise allow.
fn readings_are_exact(twin: &Twin, m: &Master, from: usize) -> bool {
    let truth = |f: usize, j: usize| twin.plant().state().fingers[f].theta_deg[j];
    let close = |v: Option<f64>, t: f64| v.is_some_and(|v| (v - t).abs() <= 0.006);
    let frames: Vec<&Messages> = m.rx[from..]
        .iter()
        .filter(|x| x.name().starts_with("JointAngles"))
        .collect();
    !frames.is_empty()
        && frames.iter().all(|x| {
            let f = match x.name() {
                "JointAnglesMiddle" => 0,
                "JointAnglesLeft" => 1,
                _ => 2,
            };
            (if f == 0 { 1 } else { 0 }..3).all(|j| {
                let name = ["Theta1_deg", "Theta2_deg", "Theta3_deg"][j];
                close(x.signal(name), truth(f, j))
            })
        })
}

/// Frames each sender sent since `from`.
fn senders(m: &Master, from: usize) -> Vec<(&'static str, usize)> {
    let mut n: Vec<(&'static str, usize)> = Vec::new();
    for x in &m.rx[from..] {
        let s = x.spec().sender;
        match n.iter_mut().find(|(k, _)| *k == s) {
            Some((_, c)) => *c += 1,
            None => n.push((s, 1)),
        }
    }
    n.sort_unstable();
    n
}

#[test]
fn every_clear_restores_what_its_injection_changed() {
    let left_2 = SensorJoint {
        finger: twin::Finger::Left,
        joint: 2,
    };
    let offset = |finger, joint| Injection::SensorOffset {
        finger,
        joint,
        offset_deg: 4.0,
    };
    let cases: Vec<(Vec<Injection>, Clear)> = vec![
        (vec![Injection::ServoStall], Clear::ServoStall),
        (
            vec![Injection::TendonSlack { extra_mm: 1.5 }],
            Clear::TendonSlack,
        ),
        (vec![Injection::GearStall], Clear::GearStall),
        (vec![Injection::StageStall], Clear::StageStall),
        (
            vec![Injection::SensorNoise { std_deg: 0.5 }],
            Clear::SensorNoise,
        ),
        (
            vec![offset(twin::Finger::Left, 2)],
            Clear::SensorOffset {
                joint: Some(left_2),
            },
        ),
        (
            vec![
                offset(twin::Finger::Middle, 3),
                offset(twin::Finger::Right, 1),
            ],
            Clear::SensorOffset { joint: None },
        ),
        (
            vec![Injection::BoardSilent {
                board: BoardId::Gear,
            }],
            Clear::BoardSilent {
                board: BoardId::Gear,
            },
        ),
        (
            vec![Injection::BoardSilent {
                board: BoardId::Sensor,
            }],
            Clear::BoardSilent {
                board: BoardId::Sensor,
            },
        ),
    ];
    for (injections, clear) in cases {
        let (mut nominal, mut mn) = (Twin::new(Config::default(), 7), Master::new());
        let (mut faulted, mut mf) = (Twin::new(Config::default(), 7), Master::new());
        mn.run(&mut nominal, 200);
        mf.run(&mut faulted, 100);
        for i in &injections {
            assert_eq!(i.kind(), clear.kind());
            faulted.apply(&FaultChange::Start(i.clone()));
        }
        let from = mf.rx.len();
        mf.run(&mut faulted, 100);
        // The fault shows: in the plant, in the readings, or in who is sending.
        let all_send = senders(&mf, from).len() == senders(&mn, 0).len();
        let shows = *faulted.plant().faults() != PlantFaults::default()
            || !readings_are_exact(&faulted, &mf, from)
            || !all_send;
        assert!(shows, "{injections:?} shows");
        faulted.clear(&clear);
        // From then on the faulted twin looks like one never faulted.
        let (from_n, from_f) = (mn.rx.len(), mf.rx.len());
        mn.run(&mut nominal, 500);
        mf.run(&mut faulted, 500);
        assert_eq!(
            faulted.plant().faults(),
            nominal.plant().faults(),
            "{clear:?}"
        );
        assert!(readings_are_exact(&faulted, &mf, from_f), "{clear:?}");
        assert_eq!(senders(&mf, from_f), senders(&mn, from_n), "{clear:?}");
        for b in [BoardId::Servo, BoardId::Gear, BoardId::Stage] {
            assert_eq!(faulted.drive_state(b), nominal.drive_state(b), "{clear:?}");
        }
    }
}

#[test]
fn a_drive_that_speaks_again_finds_its_commands_stale() {
    let (mut twin, mut m) = booted_enabled();
    let gear = Clear::BoardSilent {
        board: BoardId::Gear,
    };
    twin.inject(&Injection::BoardSilent {
        board: BoardId::Gear,
    });
    m.run(&mut twin, 200);
    twin.clear(&gear);
    m.run(&mut twin, 30);
    // It went silent enabled and heard no command since: its watchdog trips at once.
    assert_eq!(state(m.last("GearStatus")), FAULT);
    assert!(m.faults("GearFault").contains(&(3, true)), "Watchdog");
    assert_eq!(
        state(m.last("ServoStatus")),
        ENABLED,
        "the others never noticed"
    );
}
