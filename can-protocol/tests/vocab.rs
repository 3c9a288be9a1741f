//! The generated vocabulary: value-table enums against an independent parse of
//! `effector.dbc` (can-dbc at test time), typed builders against `codec::build`, and the
//! build script's refusals of value tables it cannot name.

use std::collections::BTreeMap;

use can_dbc::Dbc;
use can_protocol::catalog::{self, MESSAGES, OutOfRange, SignalSpec};
use can_protocol::codec;
use can_protocol::messages::Messages;
use can_protocol::vocab::*;
use proptest::prelude::*;

#[path = "../build/tables.rs"]
#[allow(dead_code, reason = "only the build script uses all of it")]
mod tables;

const DBC_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/effector.dbc");

fn dbc_text() -> String {
    std::fs::read_to_string(DBC_PATH).unwrap()
}

fn dbc() -> Dbc {
    Dbc::try_from(dbc_text().as_str()).expect("effector.dbc parses")
}

/// Every `VAL_TABLE_` of the DBC: name → (raw, description) in raw order.
fn dbc_tables() -> BTreeMap<String, Vec<(i64, String)>> {
    dbc()
        .value_tables
        .iter()
        .map(|t| {
            let mut vs: Vec<(i64, String)> = t
                .descriptions
                .iter()
                .map(|d| (d.id, d.description.clone()))
                .collect();
            vs.sort();
            (t.name.clone(), vs)
        })
        .collect()
}

/// A field of a `Values` struct: drawn from `u` (a fraction of the signal's range for an
/// `f64`, outside `[0, 1]` is outside the range), and its physical value by the catalog.
trait Field: Copy {
    fn draw(s: &SignalSpec, u: f64) -> Self;
    fn physical(self, s: &SignalSpec) -> f64;
    /// A value `excess` steps past the DBC range (above if `excess > 0`), if the type can
    /// hold one.
    fn beyond(s: &SignalSpec, excess: f64) -> Option<Self>;
}

impl Field for f64 {
    fn draw(s: &SignalSpec, u: f64) -> f64 {
        assert!(
            s.table.is_none() && s.size_bits > 1,
            "{} is not an f64",
            s.name
        );
        s.min + (s.max - s.min) * u
    }
    fn physical(self, _: &SignalSpec) -> f64 {
        self
    }
    fn beyond(s: &SignalSpec, excess: f64) -> Option<f64> {
        Some(if excess > 0.0 {
            s.max + s.factor * excess
        } else {
            s.min + s.factor * excess
        })
    }
}

impl Field for bool {
    fn draw(s: &SignalSpec, u: f64) -> bool {
        assert!(
            s.table.is_none() && s.size_bits == 1,
            "{} is not a bool",
            s.name
        );
        u >= 0.5
    }
    fn physical(self, s: &SignalSpec) -> f64 {
        s.physical(if self { 1 } else { 0 })
    }
    fn beyond(_: &SignalSpec, _: f64) -> Option<bool> {
        None
    }
}

/// For each table enum: `impl Field` and its checks against the DBC.
macro_rules! tables {
    ($($t:ident),* $(,)?) => {
        $(impl Field for $t {
            fn draw(s: &SignalSpec, u: f64) -> $t {
                assert_eq!(s.table, Some($t::TABLE), "{}", s.name);
                let i = (u.clamp(0.0, 1.0) * $t::ALL.len() as f64) as usize;
                $t::ALL[i.min($t::ALL.len() - 1)]
            }
            fn physical(self, s: &SignalSpec) -> f64 {
                s.physical(i64::from(self.raw()))
            }
            fn beyond(_: &SignalSpec, _: f64) -> Option<$t> {
                None
            }
        })*

        /// Every table enum's name, with the check of it against the DBC.
        const TABLES: &[(&str, fn(&[(i64, String)]))] = &[$(($t::TABLE, check_table::<$t>)),*];
    };
}

tables!(
    FaultCode,
    BoardState,
    MasterState,
    DriveRequest,
    EStopSource,
    EStopActive
);

/// `T`'s values are the DBC's `values`, in raw order, and its conversions invert.
fn check_table<T: ValueTable>(values: &[(i64, String)]) {
    let ours: Vec<(i64, String)> = T::ALL
        .iter()
        .map(|v| (i64::from(v.raw()), v.name().to_string()))
        .collect();
    assert_eq!(ours, values, "{}: values or their order", T::TABLE);
    let names: Vec<&str> = values.iter().map(|(_, n)| n.as_str()).collect();
    assert_eq!(T::NAMES, names, "{}: NAMES", T::TABLE);
    for &v in T::ALL {
        assert_eq!(T::from_raw(v.raw()), Some(v), "{}::{v:?}", T::TABLE);
        assert_eq!(T::from_name(v.name()), Some(v), "{}::{v:?}", T::TABLE);
        assert_eq!(v.to_string(), v.name());
    }
    for raw in 0..=u8::MAX {
        let named = values.iter().any(|(r, _)| *r == i64::from(raw));
        assert_eq!(T::from_raw(raw).is_some(), named, "{} raw {raw}", T::TABLE);
    }
    assert_eq!(T::from_name(""), None);
    assert_eq!(
        T::from_name(&values[0].1.to_lowercase()),
        None,
        "names are exact"
    );
}

#[test]
fn every_table_enum_is_its_val_table() {
    let tables = dbc_tables();
    let ours: Vec<&str> = TABLES.iter().map(|(n, _)| *n).collect();
    let theirs: Vec<&str> = tables.keys().map(String::as_str).collect();
    let mut sorted = ours.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, theirs, "one enum per VAL_TABLE_");
    for (name, check) in TABLES {
        check(&tables[*name]);
    }
}

#[test]
fn every_signal_with_value_descriptions_names_its_table() {
    let dbc = dbc();
    let tables = dbc_tables();
    for m in &dbc.messages {
        let spec = catalog::message(m.id.raw() as u16).unwrap();
        for s in &m.signals {
            let table = spec.signal(&s.name).unwrap().table;
            let Some(vs) = dbc.value_descriptions_for_signal(m.id, &s.name) else {
                assert_eq!(table, None, "{}.{} has no VAL_", m.name, s.name);
                continue;
            };
            let mut vs: Vec<(i64, String)> =
                vs.iter().map(|v| (v.id, v.description.clone())).collect();
            vs.sort();
            let named: Vec<&str> = tables
                .iter()
                .filter(|(_, t)| **t == vs)
                .map(|(n, _)| n.as_str())
                .collect();
            assert_eq!(named.len(), 1, "{}.{}: tables {named:?}", m.name, s.name);
            assert_eq!(table, Some(named[0]), "{}.{}", m.name, s.name);
        }
    }
}

/// One message built by its `Values` struct, with the same physical values by name.
struct Case {
    checked: Result<Messages, OutOfRange>,
    saturating: Messages,
    by_name: Vec<(&'static str, f64)>,
    /// For each `f64` field set past its range: the signal, and what `build` refused.
    refusals: Vec<(&'static str, Option<&'static str>)>,
}

fn sig(spec: &'static catalog::MessageSpec, name: &str) -> &'static SignalSpec {
    spec.signal(name)
        .unwrap_or_else(|| panic!("{}.{name} is not in the DBC", spec.name))
}

/// `case(message, draw, excess)`: the message's `Values` with each field drawn from
/// `draw(signal)`, and each `f64` field in turn set `excess` steps past its range.
/// Messages with the same fields share them: `"A": AValues, "B": BValues => { … }`.
macro_rules! messages {
    ($($($msg:literal: $ty:ident),+ => $fields:tt)*) => {
        messages!(@each $($($msg: $ty $fields)+)*);
    };
    (@each $($msg:literal: $ty:ident { $($field:ident: $signal:literal),* $(,)? })*) => {
        /// The messages `case` covers.
        const COVERED: &[&str] = &[$($msg),*];

        fn case(name: &str, draw: &mut dyn FnMut(&SignalSpec) -> f64, excess: f64) -> Case {
            match name {
                $($msg => {
                    let spec = catalog::message_by_name($msg).unwrap();
                    assert_eq!(<$ty as MessageValues>::spec().name, $msg);
                    let v = $ty {
                        $($field: Field::draw(sig(spec, $signal), draw(sig(spec, $signal))),)*
                    };
                    let mut refusals = Vec::new();
                    $(if let Some(bad) = Field::beyond(sig(spec, $signal), excess) {
                        let w = $ty { $field: bad, ..v };
                        refusals.push(($signal, w.build().err().map(|e| e.signal)));
                    })*
                    Case {
                        checked: v.build(),
                        saturating: v.build_saturating(),
                        by_name: vec![$(($signal, v.$field.physical(sig(spec, $signal)))),*],
                        refusals,
                    }
                })*
                _ => panic!("no case for {name}: add it to messages! in tests/vocab.rs"),
            }
        }
    };
}

messages! {
    "EStop": EStopValues => { active: "Active", source: "Source" }
    "DriveControl": DriveControlValues => {
        request: "Request",
        servo: "Servo",
        gear: "Gear",
        stage: "Stage",
    }
    "ServoFault": ServoFaultValues,
    "GearFault": GearFaultValues,
    "StageFault": StageFaultValues,
    "SensorFault": SensorFaultValues => { code: "Code", active: "Active" }
    "MasterHeartbeat": MasterHeartbeatValues => { state: "State", uptime_ms: "Uptime_ms" }
    "ServoCommand": ServoCommandValues => {
        target_stroke_mm: "TargetStroke_mm",
        speed_limit_mm_s: "SpeedLimit_mm_s",
        current_limit_a: "CurrentLimit_A",
    }
    "GearCommand": GearCommandValues => {
        target_angle_deg: "TargetAngle_deg",
        speed_limit_deg_s: "SpeedLimit_deg_s",
        current_limit_a: "CurrentLimit_A",
    }
    "StageCommand": StageCommandValues => {
        target_depth_mm: "TargetDepth_mm",
        speed_limit_mm_s: "SpeedLimit_mm_s",
    }
    "ServoStatus": ServoStatusValues => {
        stroke_mm: "Stroke_mm",
        speed_mm_s: "Speed_mm_s",
        current_a: "Current_A",
        fault_stall: "FaultStall",
        fault_overcurrent: "FaultOvercurrent",
        fault_watchdog: "FaultWatchdog",
        fault_command: "FaultCommand",
        fault_tendon: "FaultTendon",
        fault_e_stop: "FaultEStop",
        state: "State",
    }
    "GearStatus": GearStatusValues => {
        angle_deg: "Angle_deg",
        speed_deg_s: "Speed_deg_s",
        current_a: "Current_A",
        fault_stall: "FaultStall",
        fault_overcurrent: "FaultOvercurrent",
        fault_watchdog: "FaultWatchdog",
        fault_command: "FaultCommand",
        fault_limit: "FaultLimit",
        fault_e_stop: "FaultEStop",
        state: "State",
    }
    "StageStatus": StageStatusValues => {
        depth_mm: "Depth_mm",
        speed_mm_s: "Speed_mm_s",
        current_a: "Current_A",
        fault_stall: "FaultStall",
        fault_overcurrent: "FaultOvercurrent",
        fault_watchdog: "FaultWatchdog",
        fault_command: "FaultCommand",
        fault_limit: "FaultLimit",
        fault_e_stop: "FaultEStop",
        state: "State",
    }
    "JointAnglesMiddle": JointAnglesMiddleValues => {
        theta2_deg: "Theta2_deg",
        theta3_deg: "Theta3_deg",
    }
    "JointAnglesLeft": JointAnglesLeftValues,
    "JointAnglesRight": JointAnglesRightValues => {
        theta1_deg: "Theta1_deg",
        theta2_deg: "Theta2_deg",
        theta3_deg: "Theta3_deg",
    }
    "FingerContact": FingerContactValues => {
        middle_n: "Middle_N",
        left_n: "Left_N",
        right_n: "Right_N",
    }
    "ServoHeartbeat": ServoHeartbeatValues,
    "GearHeartbeat": GearHeartbeatValues,
    "StageHeartbeat": StageHeartbeatValues,
    "SensorHeartbeat": SensorHeartbeatValues => { state: "State", uptime_ms: "Uptime_ms" }
}

#[test]
fn every_message_has_a_case() {
    let names: Vec<&str> = MESSAGES.iter().map(|m| m.name).collect();
    assert_eq!(COVERED, names.as_slice(), "in DBC order");
}

/// `codec::build` of the values by signal name, each mapped by `f` first.
fn by_name(
    i: usize,
    case: &Case,
    f: impl Fn(&SignalSpec, f64) -> f64,
) -> Result<Messages, OutOfRange> {
    codec::build(&MESSAGES[i], |s| {
        case.by_name
            .iter()
            .find(|(n, _)| *n == s.name)
            .map(|&(_, v)| f(s, v))
    })
}

/// One draw per signal, in order.
fn drawing(us: &[f64]) -> impl FnMut(&SignalSpec) -> f64 + '_ {
    let mut k = 0;
    move |_| {
        k += 1;
        us[k - 1]
    }
}

/// Fractions of the range: most inside, some far out, and the floats that are no number.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -0.5..1.5f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn typed_builders_give_codec_build_bytes_and_refuse_what_it_refuses(
        i in 0..MESSAGES.len(),
        us in prop::collection::vec(0.0..=1.0f64, 16),
        excess in prop_oneof![
            1.0..1e6f64,
            -1e6..-1.0f64,
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
        ],
    ) {
        let case = case(MESSAGES[i].name, &mut drawing(&us), excess);
        let want = by_name(i, &case, |_, v| v).unwrap();
        let got = case.checked.unwrap();
        prop_assert_eq!(got.name(), MESSAGES[i].name);
        prop_assert_eq!(got.raw(), want.raw(), "{} {:?}", MESSAGES[i].name, case.by_name);
        prop_assert_eq!(case.saturating.raw(), want.raw(), "in range, saturating changes nothing");
        for (signal, refused) in case.refusals {
            prop_assert_eq!(
                refused,
                Some(signal),
                "{}.{} set {} steps past its range",
                MESSAGES[i].name,
                signal,
                excess
            );
        }
    }

    #[test]
    fn saturating_builders_give_codec_build_of_the_clamped_values(
        i in 0..MESSAGES.len(),
        us in prop::collection::vec(wild(), 16),
    ) {
        let case = case(MESSAGES[i].name, &mut drawing(&us), 1.0);
        let clamp = |s: &SignalSpec, v: f64| {
            if v.is_nan() { 0.0f64.clamp(s.min, s.max) } else { v.clamp(s.min, s.max) }
        };
        let clamped = by_name(i, &case, clamp).unwrap();
        prop_assert_eq!(case.saturating.raw(), clamped.raw(), "{:?}", case.by_name);
        match (&case.checked, by_name(i, &case, |_, v| v)) {
            (Ok(got), Ok(want)) => prop_assert_eq!(got.raw(), want.raw()),
            (Err(got), Err(want)) => prop_assert_eq!(got.signal, want.signal),
            (got, want) => prop_assert!(false, "build {:?}, codec::build {:?}", got, want),
        }
    }
}

#[test]
fn nan_is_refused_by_build_and_saturates_to_zero() {
    let status = ServoStatusValues {
        stroke_mm: f64::NAN,
        speed_mm_s: f64::INFINITY,
        current_a: f64::NAN,
        fault_stall: false,
        fault_overcurrent: false,
        fault_watchdog: false,
        fault_command: false,
        fault_tendon: false,
        fault_e_stop: false,
        state: BoardState::Enabled,
    };
    assert_eq!(status.build().unwrap_err().signal, "Stroke_mm");
    let m = status.build_saturating();
    assert_eq!(m.signal("Stroke_mm"), Some(0.0));
    assert_eq!(m.signal("Speed_mm_s"), Some(300.0));
    assert_eq!(m.signal("Current_A"), Some(0.0));
    assert_eq!(m.signal("State"), Some(2.0));

    // In a range without 0, NaN becomes the end nearest 0.
    let s = SignalSpec {
        min: 5.0,
        max: 10.0,
        ..*sig(&MESSAGES[0], "Source")
    };
    assert_eq!(s.saturate(f64::NAN), 5.0);
    assert_eq!(
        SignalSpec {
            min: -10.0,
            max: -5.0,
            ..s
        }
        .saturate(f64::NAN),
        -5.0
    );
}

#[test]
fn a_fault_code_goes_out_and_comes_back_by_name() {
    let m = GearFaultValues {
        code: FaultCode::from_name("CommandStale").unwrap(),
        active: true,
    }
    .build()
    .unwrap();
    let Messages::GearFault(f) = m else {
        panic!("{m:?}")
    };
    assert_eq!(
        FaultCode::from_raw(f.code_raw_val()),
        Some(FaultCode::CommandStale)
    );
    assert_eq!(FaultCode::CommandStale.raw(), 5);
    assert_eq!(FaultCode::CommandStale as u8, 5);
    assert!(f.active());
}

/// The build script's verdict on the DBC after `edit`.
fn named_tables(edit: impl FnOnce(String) -> String) -> Result<Vec<tables::Table>, String> {
    let text = edit(dbc_text());
    tables::named_tables(&Dbc::try_from(text.as_str()).expect("edited DBC parses"))
}

fn without_line(text: &str, start: &str) -> String {
    assert!(text.lines().any(|l| l.starts_with(start)), "{start}");
    text.lines()
        .filter(|l| !l.starts_with(start))
        .map(|l| format!("{l}\n"))
        .collect()
}

#[test]
fn the_dbc_names_every_value_table_once() {
    let tables = named_tables(|t| t).unwrap();
    let users = |name: &str| tables.iter().find(|t| t.name == name).unwrap().users.len();
    assert_eq!((users("FaultCode"), users("BoardState")), (4, 7));
    // Order does not matter: the same values listed backwards are the same table.
    let reversed = named_tables(|t| {
        t.replace(
            r#"VAL_ 16 Request 0 "None" 1 "Enable" 2 "Disable" 3 "FaultReset" ;"#,
            r#"VAL_ 16 Request 3 "FaultReset" 2 "Disable" 1 "Enable" 0 "None" ;"#,
        )
    });
    assert!(
        reversed
            .unwrap()
            .iter()
            .any(|t| t.is_used_by("DriveControl", "Request"))
    );
}

#[test]
fn a_signal_without_its_named_table_fails_the_build_saying_what_to_add() {
    let err = named_tables(|t| without_line(&t, "VAL_TABLE_ BoardState ")).unwrap_err();
    assert!(err.contains("ServoStatus.State"), "{err}");
    assert!(
        err.contains(
            r#"VAL_TABLE_ ServoStatusState 0 "Boot" 1 "Disabled" 2 "Enabled" 3 "Fault" 4 "EStop" ;"#
        ),
        "{err}"
    );
    let renamed = named_tables(|t| {
        t.replacen(
            r#"VAL_ 544 State 0 "Boot""#,
            r#"VAL_ 544 State 0 "Booting""#,
            1,
        )
    });
    assert!(
        renamed
            .unwrap_err()
            .contains("GearStatus.State has value descriptions")
    );
}

#[test]
fn a_signal_matching_two_tables_fails_the_build() {
    let err = named_tables(|t| {
        t.replace(
            "VAL_TABLE_ EStopActive ",
            "VAL_TABLE_ Latch 0 \"Released\" 1 \"Stop\" ;\nVAL_TABLE_ EStopActive ",
        )
    })
    .unwrap_err();
    assert!(err.contains("EStop.Active"), "{err}");
    assert!(err.contains("Latch and EStopActive"), "{err}");
}

#[test]
fn tables_the_enums_cannot_hold_fail_the_build() {
    let cases = [
        (
            r#"VAL_TABLE_ EStopActive 0 "Released" 1 "Stop" ;"#,
            r#"VAL_TABLE_ EStopActive 0 "Released" 256 "Stop" ;"#,
            "does not fit in u8",
        ),
        (
            r#"VAL_TABLE_ EStopActive 0 "Released" 1 "Stop" ;"#,
            r#"VAL_TABLE_ EStopActive 0 "Released" 1 "stop now" ;"#,
            "UpperCamelCase",
        ),
        (
            r#"VAL_TABLE_ EStopActive 0 "Released" 1 "Stop" ;"#,
            r#"VAL_TABLE_ EStopActive 0 "Released" 0 "Stop" ;"#,
            "appears twice",
        ),
        (
            r#"VAL_ 16 Request 0 "None" "#,
            r#"VAL_ 272 CurrentLimit_A 0 "None" 1 "Enable" 2 "Disable" 3 "FaultReset" ;
VAL_ 16 Request 0 "None" "#,
            "factor 1 and offset 0",
        ),
    ];
    for (from, to, why) in cases {
        let err = named_tables(|t| t.replace(from, to)).unwrap_err();
        assert!(err.contains(why), "{to}: {err}");
    }
    let outside =
        named_tables(|t| t.replace(r#"3 "FaultReset" ;"#, r#"3 "FaultReset" 200 "Reboot" ;"#))
            .unwrap_err();
    assert!(
        outside.contains("DriveControl.Request: value 200 (Reboot)"),
        "{outside}"
    );
}
