//! Serde types that mirror the scenario YAML exactly, one struct per mapping.
//!
//! Nothing here is checked beyond its shape: every mapping denies unknown keys, steps are an
//! externally tagged enum (`- grasp: { … }`) and values that later validation must point at are
//! wrapped in [`Sp`], which keeps their line and column. Validation (`super::validate`) turns
//! these into the validated [`super::Scenario`]. Doc comments on these types are the
//! descriptions in the JSON Schema that editors show, so they are written for the person typing
//! the YAML.
//!
//! The keys that the motion steps share (`within_s`, `no_wait`, `checks`) and those that
//! `expect` and `hold` share (the condition keys) are declared once, by the `motion_step!` and
//! `condition_step!` macros below: serde's `flatten` does not work with `deny_unknown_fields`.

use std::borrow::Cow;

use std::sync::OnceLock;

use can_protocol::vocab::{FaultCode, ValueTable};
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::{Deserialize, Deserializer};
use serde_saphyr::{Location, Spanned};
use twin::boards::BoardId;
use twin::injection::InjectionKind;
use twin::model::CarcassPreset;

/// A value with the place in the YAML it came from.
///
/// `serde_saphyr::Spanned` does not implement `JsonSchema`, so this wrapper delegates the schema
/// to `T` and keeps only the location the validator reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Sp<T> {
    /// The value as written.
    pub value: T,
    /// Where it was written (1-based line and column; `Location::UNKNOWN` if not known).
    pub loc: Location,
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Sp<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let spanned = Spanned::<T>::deserialize(deserializer)?;
        Ok(Self {
            value: spanned.value,
            loc: spanned.referenced,
        })
    }
}

impl<T: JsonSchema> JsonSchema for Sp<T> {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> Cow<'static, str> {
        T::schema_name()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        generator.subschema_for::<T>()
    }
}

/// A signal name as written; checked against the signal list by the validator, which can then
/// suggest the nearest name. The schema lists every name so editors can complete it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(transparent)]
pub struct SignalName(pub String);

impl JsonSchema for SignalName {
    fn schema_name() -> Cow<'static, str> {
        "Signal".into()
    }

    fn json_schema(_generator: &mut SchemaGenerator) -> Schema {
        let names: Vec<&str> = super::model::Signal::ALL.iter().map(|s| s.name()).collect();
        json_schema!({
            "description": "A signal: `middle|left|right.theta1_deg|theta2_deg|theta3_deg` (the \
                middle finger has no theta1), `stroke_mm`, `tension_n` (twin only), \
                `servo.*`, `gear.*`, `stage.*`, `clearance.*`.",
            "type": "string",
            "enum": names,
        })
    }
}

/// A vocabulary a scenario names its values from, defined once elsewhere: the DBC's value
/// tables (fault codes), the twin's boards and faults. [`Named`] reads and describes it.
pub trait Vocabulary: Copy + 'static {
    /// The schema's name for it.
    const SCHEMA_NAME: &'static str;
    /// The schema's description.
    const DESCRIPTION: &'static str;
    /// Every name, in order.
    fn names() -> &'static [&'static str];
    /// The value of a name (exact).
    fn from_name(name: &str) -> Option<Self>;
    /// A line on what a name means, for editors.
    fn describe(_name: &str) -> Option<&'static str> {
        None
    }
}

/// A value of a [`Vocabulary`] as written in a scenario: its name. An unknown name is
/// serde's "unknown variant" error, which the loader turns into a did-you-mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Named<T>(pub T);

/// Read as serde reads a unit-variant enum (`deserialize_enum`, the variant an identifier),
/// so that an unknown name is reported where it stands, like a derived enum's.
impl<'de, T: Vocabulary> Deserialize<'de> for Named<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::{DeserializeSeed, EnumAccess, Error, VariantAccess, Visitor};
        use std::marker::PhantomData;

        struct Ident<T>(PhantomData<T>);
        impl<'de, T: Vocabulary> DeserializeSeed<'de> for Ident<T> {
            type Value = Named<T>;
            fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Named<T>, D::Error> {
                d.deserialize_identifier(self)
            }
        }
        impl<T: Vocabulary> Visitor<'_> for Ident<T> {
            type Value = Named<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "one of {}", T::names().join(", "))
            }
            fn visit_str<E: Error>(self, name: &str) -> Result<Named<T>, E> {
                T::from_name(name)
                    .map(Named)
                    .ok_or_else(|| E::unknown_variant(name, T::names()))
            }
        }

        struct Unit<T>(PhantomData<T>);
        impl<'de, T: Vocabulary> Visitor<'de> for Unit<T> {
            type Value = Named<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "one of {}", T::names().join(", "))
            }
            fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Named<T>, A::Error> {
                let (value, variant) = data.variant_seed(Ident(PhantomData))?;
                variant.unit_variant()?;
                Ok(value)
            }
        }
        deserializer.deserialize_enum(T::SCHEMA_NAME, T::names(), Unit(PhantomData))
    }
}

impl<T: Vocabulary> JsonSchema for Named<T> {
    fn schema_name() -> Cow<'static, str> {
        T::SCHEMA_NAME.into()
    }

    fn json_schema(_generator: &mut SchemaGenerator) -> Schema {
        let names = T::names();
        if names.iter().any(|n| T::describe(n).is_some()) {
            let one_of: Vec<serde_json::Value> = names
                .iter()
                .map(|n| {
                    serde_json::json!({
                        "type": "string",
                        "const": n,
                        "description": T::describe(n).unwrap_or_default(),
                    })
                })
                .collect();
            json_schema!({ "description": T::DESCRIPTION, "oneOf": one_of })
        } else {
            json_schema!({ "description": T::DESCRIPTION, "type": "string", "enum": names })
        }
    }
}

impl Vocabulary for FaultCode {
    const SCHEMA_NAME: &'static str = "FaultCode";
    const DESCRIPTION: &'static str =
        "Fault codes, as in the CAN protocol's value table (`FaultCode` in effector.dbc).";

    fn names() -> &'static [&'static str] {
        <FaultCode as ValueTable>::NAMES
    }

    fn from_name(name: &str) -> Option<Self> {
        <FaultCode as ValueTable>::from_name(name)
    }
}

impl Vocabulary for BoardId {
    const SCHEMA_NAME: &'static str = "Board";
    const DESCRIPTION: &'static str = "Controller boards on the bus.";

    fn names() -> &'static [&'static str] {
        &BoardId::NAMES
    }

    fn from_name(name: &str) -> Option<Self> {
        BoardId::ALL.into_iter().find(|b| b.name() == name)
    }

    fn describe(name: &str) -> Option<&'static str> {
        Some(match Self::from_name(name)? {
            BoardId::Servo => "Tendon servo board.",
            BoardId::Gear => "Rotation motor (gear) board.",
            BoardId::Stage => "Insertion stage board.",
            BoardId::Sensor => "Joint angle sensor board.",
        })
    }
}

/// A scenario: metadata, the carcass, whole-run checks, the steps in order and, for a negative
/// scenario, the failure it must produce.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "effector-hil scenario")]
pub struct RawScenario {
    /// Short name, used in reports (kebab-case, e.g. `full-cycle`).
    pub name: Sp<String>,
    /// Named lists of alternatives: the file runs once per combination (a case named
    /// `name[key=value,…]`), with each `$key` value replaced by that case's alternative.
    #[schemars(with = "Option<std::collections::BTreeMap<String, Vec<RawParamValue>>>")]
    pub parameters: Option<serde::de::IgnoredAny>,
    /// What the scenario proves, in a sentence or two.
    pub description: Sp<String>,
    /// The carcass the twin models: a preset's name (`cherry-valley-duck`), or a mapping
    /// `{ preset: …, viscera_scale: 1.0, empty: false }`.
    pub carcass: Sp<RawCarcass>,
    /// The twin's parameters for this scenario, by dotted path
    /// (`joints.spring2_n_mm_per_rad: 120`, `sim.contact: false`); over `--twin-config`'s.
    /// The carcass is set by `carcass:`, not here.
    pub twin: Option<Sp<std::collections::BTreeMap<String, Sp<RawParamValue>>>>,
    /// Twin RNG seed; when absent the seed given on the command line is used.
    pub seed: Option<u64>,
    /// Whole-run deadline in seconds (default 30, at most 86 400).
    pub timeout_s: Option<Sp<f64>>,
    /// Whole-run checks. Each has defaults; override parameters or set `enabled: false`.
    #[serde(default)]
    pub checks: RawChecks,
    /// The steps, played in order.
    #[schemars(length(min = 1))]
    pub steps: Sp<Vec<Sp<RawStep>>>,
    /// For a negative scenario: the failure it must produce. The run then counts as an expected
    /// failure, and as an error if it passes or fails for another reason.
    pub expected_failure: Option<Sp<RawExpectedFailure>>,
    /// How closely the twin must follow the boards for `harness conform` and a shadow run
    /// (`harness run --shadow`); every key has a default.
    pub conformance: Option<Sp<RawConformance>>,
}

/// The conformance thresholds: residual bands per signal, the largest time lag, the largest
/// offset of a state change or fault event.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawConformance {
    /// Largest time lag of a signal behind or ahead of the twin's (cross-correlation), ms
    /// (default 20).
    pub max_lag_ms: Option<Sp<f64>>,
    /// Largest offset of a board's state change or fault event from the twin's, ms
    /// (default 50).
    pub max_event_offset_ms: Option<Sp<f64>>,
    /// Bands of single signals by `Message.Signal`, as on the MCAP's `/can/<Message>`
    /// (`ServoStatus.Stroke_mm: { rms: 0.2 }`); the others keep their unit's default.
    pub signals: Option<Sp<std::collections::BTreeMap<String, Sp<RawBand>>>>,
}

/// How far a measured signal may stray from the twin's prediction, in the signal's unit.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawBand {
    /// Largest residual RMS.
    pub rms: Option<Sp<f64>>,
    /// Largest 95th percentile of the residual's magnitude.
    pub p95: Option<Sp<f64>>,
    /// Largest residual magnitude.
    pub max: Option<Sp<f64>>,
}

/// One alternative of a parameter: a plain number, flag or name.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum RawParamValue {
    /// A number.
    Number(f64),
    /// A flag.
    Flag(bool),
    /// A name (a carcass preset, a signal, …).
    Name(String),
}

impl std::fmt::Display for RawParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Number(x) => write!(f, "{x}"),
            Self::Flag(b) => write!(f, "{b}"),
            Self::Name(s) => f.write_str(s),
        }
    }
}

impl Vocabulary for CarcassPreset {
    const SCHEMA_NAME: &'static str = "CarcassPreset";
    const DESCRIPTION: &'static str = "Carcass presets, as the twin models them (geometry of \
        vent, cavity and viscera).";

    fn names() -> &'static [&'static str] {
        static NAMES: OnceLock<Vec<&'static str>> = OnceLock::new();
        NAMES.get_or_init(|| CarcassPreset::ALL.map(CarcassPreset::name).to_vec())
    }

    fn from_name(name: &str) -> Option<Self> {
        CarcassPreset::ALL.into_iter().find(|p| p.name() == name)
    }

    fn describe(name: &str) -> Option<&'static str> {
        Some(match Self::from_name(name)? {
            CarcassPreset::CherryValleyDuck => {
                "Cherry Valley duck: 35 mm vent, 73 mm cavity, 180 mm from vent to the top of \
                 the viscera (the paper's bird)."
            }
            CarcassPreset::Broiler => "A small broiler: the duck's cavity and viscera × 0.82.",
            CarcassPreset::LargeDuck => "A large duck: the duck's cavity and viscera × 1.12.",
        })
    }
}

/// The carcass: a preset's name, or a mapping with the preset and how this bird differs.
#[derive(Debug, Clone, PartialEq)]
pub enum RawCarcass {
    /// `carcass: cherry-valley-duck`.
    Preset(Named<CarcassPreset>),
    /// `carcass: { preset: cherry-valley-duck, viscera_scale: 1.0, empty: false }`.
    Map(RawCarcassMap),
}

/// A carcass preset with its variations.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawCarcassMap {
    /// The bird.
    pub preset: Named<CarcassPreset>,
    /// Size of the viscera against the preset's, 0.5 to 1 (default 1; the preset's viscera
    /// already fill its cavity's width).
    pub viscera_scale: Option<Sp<f64>>,
    /// `true`: the cavity holds no viscera (an already eviscerated bird; default false).
    pub empty: Option<bool>,
}

/// A name reads as a preset, a mapping as [`RawCarcassMap`] (its errors, unknown keys
/// among them, stay serde's own, with their place).
impl<'de> Deserialize<'de> for RawCarcass {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::{Error, MapAccess, Visitor, value::MapAccessDeserializer};

        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawCarcass;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(
                    f,
                    "a carcass preset ({}) or a mapping with `preset`",
                    CarcassPreset::names().join(", ")
                )
            }
            fn visit_str<E: Error>(self, name: &str) -> Result<RawCarcass, E> {
                CarcassPreset::from_name(name)
                    .map(|p| RawCarcass::Preset(Named(p)))
                    .ok_or_else(|| E::unknown_variant(name, CarcassPreset::names()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawCarcass, A::Error> {
                RawCarcassMap::deserialize(MapAccessDeserializer::new(map)).map(RawCarcass::Map)
            }
        }
        deserializer.deserialize_any(V)
    }
}

impl JsonSchema for RawCarcass {
    fn schema_name() -> Cow<'static, str> {
        "RawCarcass".into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let preset = generator.subschema_for::<Named<CarcassPreset>>();
        let map = generator.subschema_for::<RawCarcassMap>();
        json_schema!({
            "description": "The carcass: a preset's name, or a mapping with the preset, the \
                viscera's scale and whether the cavity is empty.",
            "anyOf": [preset, map],
        })
    }
}

/// Check parameters. At the top level they apply to the whole run; under a step they override
/// the whole-run values for the duration of that step.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawChecks {
    /// Joint angles stay inside their limits (default: Table 1 of the paper).
    pub joint_limits: Option<Sp<RawJointLimits>>,
    /// Tendon stroke stays inside its bounds and under a rate limit.
    pub stroke: Option<Sp<RawStrokeCheck>>,
    /// Fingers keep a clearance from each other and from the carcass.
    pub interference: Option<Sp<RawInterference>>,
    /// Every cyclic CAN message arrives at its DBC `GenMsgCycleTime`, within a tolerance.
    pub cycle_time: Option<Sp<RawCycleTime>>,
    /// Bus error frames, unknown ids, counter gaps, CRC failures and load.
    pub bus_health: Option<Sp<RawBusHealth>>,
    /// Board faults: any fault not listed here nor expected by a step fails the run.
    pub faults: Option<Sp<RawFaults>>,
    /// The grip on the viscera: never crushing, and, once held, neither dropped nor slipping
    /// until a `release` (twin ground truth: not evaluated on real boards).
    pub grip: Option<Sp<RawGrip>>,
}

/// A check's parameters: `enabled` (every check can be switched off), then its own keys,
/// in the order written (serde lists them in "expected one of" hints, the schema shows them).
macro_rules! check_params {
    ($(#[$meta:meta])* pub struct $name:ident { $($(#[$fmeta:meta])* pub $field:ident: $ty:ty,)* }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// Set `false` to disable this check.
            pub enabled: Option<bool>,
            $($(#[$fmeta])* pub $field: $ty,)*
        }
    };
}

check_params! {
    /// Joint limit check. Ranges are `[lo, hi]` in degrees, per finger and joint.
    pub struct RawJointLimits {
        /// Slack allowed beyond a limit before it counts as violated, degrees (default 0.5).
        pub tolerance_deg: Option<Sp<f64>>,
        /// The middle finger (fixed; it has no theta1).
        pub middle: Option<Sp<RawFingerLimits>>,
        /// The left side finger.
        pub left: Option<Sp<RawFingerLimits>>,
        /// The right side finger.
        pub right: Option<Sp<RawFingerLimits>>,
    }
}

/// Joint ranges of one finger, `[lo, hi]` in degrees (D-H angles).
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawFingerLimits {
    /// Rotation about the base axis (default `[-90, 90]`).
    pub theta1_deg: Option<Sp<[f64; 2]>>,
    /// Middle knuckle (default `[86, 100]`).
    pub theta2_deg: Option<Sp<[f64; 2]>>,
    /// Distal knuckle (default `[-37, 0]`).
    pub theta3_deg: Option<Sp<[f64; 2]>>,
}

check_params! {
    /// Tendon stroke check (0 = rest posture, positive = reeled in).
    pub struct RawStrokeCheck {
        /// Lowest allowed stroke, mm (default -0.5).
        pub min_mm: Option<Sp<f64>>,
        /// Highest allowed stroke, mm (default 9.5; full bend is about 9.4).
        pub max_mm: Option<Sp<f64>>,
        /// Highest allowed stroke rate, mm/s (default 40).
        pub max_rate_mm_s: Option<Sp<f64>>,
    }
}

check_params! {
    /// Interference check: minimum distances, mm.
    pub struct RawInterference {
        /// Smallest allowed distance between knuckles of different fingers (default 0.5;
        /// fingertip contact at the grasp pose is intended and not counted).
        pub min_finger_clearance_mm: Option<Sp<f64>>,
        /// Smallest allowed distance between a finger and the carcass (vent rim, cavity wall), mm
        /// (default 0). Negative allows that much overlap with soft tissue, e.g. while the vent
        /// cut stretches around grasped viscera on the way out.
        pub min_carcass_clearance_mm: Option<Sp<f64>>,
    }
}

check_params! {
    /// Cycle time check of cyclic CAN messages.
    pub struct RawCycleTime {
        /// Allowed deviation from the DBC cycle time, percent (default 50).
        pub tolerance_pct: Option<Sp<f64>>,
    }
}

check_params! {
    /// Bus health check: counts over the run (or the step).
    pub struct RawBusHealth {
        /// Error frames allowed (default 0).
        pub max_error_frames: Option<Sp<u32>>,
        /// Frames with ids not in the DBC allowed (default 0).
        pub max_unknown_ids: Option<Sp<u32>>,
        /// Gaps in rolling message counters allowed (default 0).
        pub max_counter_gaps: Option<Sp<u32>>,
        /// Frames failing their CRC allowed (default 0).
        pub max_crc_failures: Option<Sp<u32>>,
        /// Highest bus load, percent (default 50).
        pub max_load_pct: Option<Sp<f64>>,
    }
}

check_params! {
    /// Grip check, on the twin's ground truth: the grip never exceeds `max_squeeze_n`; from
    /// the first sample where the viscera are held with at least `min_hold_n` until a
    /// `release` step starts, the grip stays at `min_hold_n` or more and the slip at
    /// `max_slip_mm` or less.
    pub struct RawGrip {
        /// Smallest grip on held viscera, N (default 1): below it they count as dropped.
        pub min_hold_n: Option<Sp<f64>>,
        /// Largest grip, N (default 15): above it the viscera are crushed.
        pub max_squeeze_n: Option<Sp<f64>>,
        /// Largest slip of held viscera in the fingers, mm (default 10).
        pub max_slip_mm: Option<Sp<f64>>,
    }
}

check_params! {
    /// Board fault check.
    pub struct RawFaults {
        /// Faults that may appear without failing the run.
        pub allowed: Option<Vec<RawFaultMatch>>,
    }
}

/// A board fault: a code, optionally on one board only.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawFaultMatch {
    /// The board; any board when absent.
    pub board: Option<Named<BoardId>>,
    /// The fault code (not `None`).
    pub code: Sp<Named<FaultCode>>,
}

/// One step. Write it as a one-key mapping: `- grasp: { stroke_mm: 7.5, within_s: 2 }`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RawStep {
    /// Enable drives: `{}` enables all; list a drive as `false` to leave it off.
    Enable(RawEnable),
    /// Drive the stage in to a depth, fingers side by side.
    Insert(RawInsert),
    /// Turn the side fingers (opposite directions through the spur gears) to theta1.
    Rotate(RawRotate),
    /// Reel the tendon in to a stroke, or until a condition holds.
    Grasp(RawGrasp),
    /// Let the tendon out to the rest stroke; the springs restore the rest posture.
    Release(RawRelease),
    /// Draw the stage back out (to depth 0 unless given).
    Retract(RawRetract),
    /// Within a deadline, a signal must reach a value (or a band).
    Expect(RawExpect),
    /// For a duration, a signal must stay inside a band.
    Hold(RawHold),
    /// Do nothing for a while (checks keep running).
    Wait(RawWait),
    /// Emergency stop of every board.
    Estop(RawEstop),
    /// Inject a fault into the twin (twin targets only).
    Inject(RawInject),
    /// Within a deadline, a board must report a fault.
    ExpectFault(RawExpectFault),
    /// End a fault an earlier `inject` started (twin targets only; `heartbeat_stop`: the
    /// harness's heartbeat resumes).
    ClearFault(RawClearFault),
    /// Play `steps` `times` times in a row (a soak loop); reports number each iteration.
    Repeat(RawRepeat),
    /// Play the steps of a sequence file here: `use: sequences/insertion-posture.yaml`, or
    /// `use: { file: …, with: { depth_mm: 230 } }` to set its parameters.
    Use(RawUse),
}

/// `use` step: a sequence file (relative to the file that uses it), with its parameters.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum RawUse {
    /// Just the file: its parameters keep their defaults.
    File(Sp<String>),
    /// The file, its parameters and a name.
    Map(RawUseMap),
}

/// `use: { file, with, name }`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawUseMap {
    /// The sequence file, relative to the file that uses it.
    pub file: Sp<String>,
    /// Values for the sequence's parameters (the others keep their defaults).
    pub with: Option<RawWith>,
    /// A name for the sequence's steps in reports.
    pub name: Option<Sp<String>>,
}

/// A `use` step's `with` values, by parameter name.
pub type RawWith = Sp<std::collections::BTreeMap<String, Sp<RawParamValue>>>;

impl RawUse {
    /// The file, the `with` values and the name.
    pub(crate) fn parts(&self) -> (&Sp<String>, Option<&RawWith>, Option<&Sp<String>>) {
        match self {
            RawUse::File(f) => (f, None, None),
            RawUse::Map(m) => (&m.file, m.with.as_ref(), m.name.as_ref()),
        }
    }
}

/// A sequence file: steps that scenarios `use`, with parameters and their defaults.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "effector-hil step sequence")]
pub struct RawSequence {
    /// What the sequence does.
    pub description: Option<Sp<String>>,
    /// Each parameter with its default value; a scenario's `use: { with: … }` sets others.
    #[schemars(with = "Option<std::collections::BTreeMap<String, RawParamValue>>")]
    pub parameters: Option<serde::de::IgnoredAny>,
    /// The steps.
    #[schemars(length(min = 1))]
    pub steps: Sp<Vec<Sp<RawStep>>>,
}

/// `repeat` step: `{ times: 5, steps: [ … ] }`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRepeat {
    /// How many times, 1 or more.
    pub times: Sp<u32>,
    /// A name for the loop, shown in reports with the iteration (`cycle 3/5`).
    pub name: Option<Sp<String>>,
    /// Check overrides for every step inside (each step's own overrides apply on top).
    pub checks: Option<RawChecks>,
    /// The steps of one iteration.
    #[schemars(length(min = 1))]
    pub steps: Sp<Vec<Sp<RawStep>>>,
}

/// Declares a motion step (`insert`, `rotate`, `grasp`, `release`, `retract`): the struct as
/// written, with the derives every step has, followed by the keys every motion step ends with,
/// `within_s`, `no_wait` and `checks`. Doc comments stay on the fields: they are the schema's
/// descriptions, and the fields keep their order, which is the order of the keys that serde
/// lists in "expected one of".
macro_rules! motion_step {
    (
        $(#[$attr:meta])*
        pub struct $name:ident {
            $($(#[$field_attr:meta])* pub $field:ident: $ty:ty,)*
        }
    ) => {
        $(#[$attr])*
        #[derive(Debug, Clone, Deserialize, JsonSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $($(#[$field_attr])* pub $field: $ty,)*
            /// Deadline for the motion to finish, seconds. Required unless `no_wait: true`.
            pub within_s: Option<Sp<f64>>,
            /// Start the motion and go straight on to the next step (to act while it is still
            /// moving, e.g. an `estop` mid-grasp); `within_s` must then be left out.
            pub no_wait: Option<Sp<bool>>,
            /// A name for this step, shown in reports and named by `expected_failure.step`.
            pub name: Option<Sp<String>>,
            /// Check overrides for this step.
            pub checks: Option<RawChecks>,
        }
    };
}

/// Declares a condition step (`expect`, `hold`): the struct as written, with the derives every
/// step has, followed by the condition keys `value`, `tolerance`, `below`, `above`, `between`
/// and then `checks`, and a `condition_keys()` that borrows them as [`ConditionKeys`]. What
/// `below`, `above` and `between` mean depends on the step ("passes once" or "must stay"), so
/// their doc comments, which are the schema's descriptions, are given in `conditions { … }`.
macro_rules! condition_step {
    (
        $(#[$attr:meta])*
        pub struct $name:ident {
            $($(#[$field_attr:meta])* pub $field:ident: $ty:ty,)*
        }
        conditions {
            $(#[$below_attr:meta])* below,
            $(#[$above_attr:meta])* above,
            $(#[$between_attr:meta])* between,
        }
    ) => {
        $(#[$attr])*
        #[derive(Debug, Clone, Deserialize, JsonSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $($(#[$field_attr])* pub $field: $ty,)*
            /// Target value; needs `tolerance`.
            pub value: Option<Sp<f64>>,
            /// Allowed distance from `value` (> 0).
            pub tolerance: Option<Sp<f64>>,
            $(#[$below_attr])*
            pub below: Option<Sp<f64>>,
            $(#[$above_attr])*
            pub above: Option<Sp<f64>>,
            $(#[$between_attr])*
            pub between: Option<Sp<[f64; 2]>>,
            /// A name for this step, shown in reports and named by `expected_failure.step`.
            pub name: Option<Sp<String>>,
            /// Check overrides for this step.
            pub checks: Option<RawChecks>,
        }

        impl $name {
            /// The condition keys, for the validator.
            pub(crate) fn condition_keys(&self) -> ConditionKeys<'_> {
                ConditionKeys {
                    value: self.value.as_ref(),
                    tolerance: self.tolerance.as_ref(),
                    below: self.below.as_ref(),
                    above: self.above.as_ref(),
                    between: self.between.as_ref(),
                }
            }
        }
    };
}

/// `enable` step.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawEnable {
    /// Enable the tendon servo (default true).
    pub servo: Option<bool>,
    /// Enable the rotation motor (default true).
    pub gear: Option<bool>,
    /// Enable the insertion stage (default true).
    pub stage: Option<bool>,
    /// Seconds for the boards to report enabled (default 1).
    pub within_s: Option<Sp<f64>>,
    /// A name for this step, shown in reports and named by `expected_failure.step`.
    pub name: Option<Sp<String>>,
    /// Check overrides for this step.
    pub checks: Option<RawChecks>,
}

motion_step! {
    /// `insert` step.
    pub struct RawInsert {
        /// Target depth past the vent, mm (the viscera top is at 180).
        pub depth_mm: Sp<f64>,
        /// Stage speed, mm/s (default 120).
        pub speed_mm_s: Option<Sp<f64>>,
    }
}

motion_step! {
    /// `rotate` step.
    pub struct RawRotate {
        /// Target theta1 of the side fingers, degrees (left turns to +theta1, right to -theta1).
        pub theta1_deg: Sp<f64>,
        /// Rotation speed, degrees/s (default 90).
        pub speed_deg_s: Option<Sp<f64>>,
    }
}

motion_step! {
    /// `grasp` step: give exactly one of `stroke_mm` and `until`.
    pub struct RawGrasp {
        /// Target tendon stroke, mm (0 = rest, about 9.4 = full bend).
        pub stroke_mm: Option<Sp<f64>>,
        /// Reel in until this condition holds.
        pub until: Option<Sp<RawUntil>>,
        /// Reel speed, mm/s (default 15).
        pub speed_mm_s: Option<Sp<f64>>,
    }
}

/// A threshold on a signal: give exactly one of `below` and `above`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawUntil {
    /// The signal watched.
    pub signal: Sp<SignalName>,
    /// Holds once the signal is at or below this value.
    pub below: Option<Sp<f64>>,
    /// Holds once the signal is at or above this value.
    pub above: Option<Sp<f64>>,
}

impl RawUntil {
    /// The condition keys, for the validator: only `below` and `above` exist here.
    pub(crate) fn condition_keys(&self) -> ConditionKeys<'_> {
        ConditionKeys {
            below: self.below.as_ref(),
            above: self.above.as_ref(),
            ..ConditionKeys::default()
        }
    }
}

/// The condition keys of an `expect` or `hold` step or a grasp's `until`, borrowed: the
/// validator takes them as one, and wants exactly one of `value` (with `tolerance`), `below`,
/// `above` and `between`.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ConditionKeys<'a> {
    /// `value`.
    pub value: Option<&'a Sp<f64>>,
    /// `tolerance`.
    pub tolerance: Option<&'a Sp<f64>>,
    /// `below`.
    pub below: Option<&'a Sp<f64>>,
    /// `above`.
    pub above: Option<&'a Sp<f64>>,
    /// `between`.
    pub between: Option<&'a Sp<[f64; 2]>>,
}

motion_step! {
    /// `release` step.
    pub struct RawRelease {
        /// Stroke to let the tendon out to, mm (default 0: all the way, the rest posture);
        /// a partial release stops there, below the stroke it starts from.
        pub to_stroke_mm: Option<Sp<f64>>,
        /// Unreel speed, mm/s (default 20).
        pub speed_mm_s: Option<Sp<f64>>,
    }
}

motion_step! {
    /// `retract` step.
    pub struct RawRetract {
        /// Depth to retract to, mm (default 0, clear of the carcass).
        pub depth_mm: Option<Sp<f64>>,
        /// Stage speed, mm/s (default 120).
        pub speed_mm_s: Option<Sp<f64>>,
    }
}

condition_step! {
    /// `expect` step: give exactly one of `value` (with `tolerance`), `below`, `above`, `between`.
    pub struct RawExpect {
        /// The signal watched.
        pub signal: Sp<SignalName>,
        /// Deadline, seconds.
        pub within_s: Sp<f64>,
    }
    conditions {
        /// Passes once the signal is at or below this.
        below,
        /// Passes once the signal is at or above this.
        above,
        /// Passes once the signal is inside `[lo, hi]`.
        between,
    }
}

condition_step! {
    /// `hold` step: give exactly one of `value` (with `tolerance`), `below`, `above`, `between`.
    pub struct RawHold {
        /// How long the condition must hold, seconds.
        pub for_s: Sp<f64>,
        /// The signal watched.
        pub signal: Sp<SignalName>,
    }
    conditions {
        /// The signal must stay at or below this.
        below,
        /// The signal must stay at or above this.
        above,
        /// The signal must stay inside `[lo, hi]`.
        between,
    }
}

/// `wait` step.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawWait {
    /// How long, seconds.
    pub for_s: Sp<f64>,
    /// A name for this step, shown in reports and named by `expected_failure.step`.
    pub name: Option<Sp<String>>,
    /// Check overrides for this step.
    pub checks: Option<RawChecks>,
}

/// `estop` step.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawEstop {
    /// A name for this step, shown in reports and named by `expected_failure.step`.
    pub name: Option<Sp<String>>,
    /// Check overrides for this step.
    pub checks: Option<RawChecks>,
}

/// A fault as scenario files name it: one of the twin's injections
/// ([`twin::injection::InjectionKind`]), or the harness's own `heartbeat_stop`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// A fault the twin shows.
    Twin(InjectionKind),
    /// The harness stops its own heartbeat.
    HeartbeatStop,
}

impl FaultKind {
    /// Its name in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Twin(k) => k.name(),
            Self::HeartbeatStop => "heartbeat_stop",
        }
    }

    /// The parameters it takes.
    pub const fn parameters(self) -> &'static [&'static str] {
        match self {
            Self::Twin(k) => k.parameters(),
            Self::HeartbeatStop => &[],
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Self::Twin(k) => k.describe(),
            Self::HeartbeatStop => "The harness stops its own heartbeat.",
        }
    }

    fn all() -> impl Iterator<Item = Self> {
        InjectionKind::ALL
            .into_iter()
            .map(Self::Twin)
            .chain([Self::HeartbeatStop])
    }
}

impl Vocabulary for FaultKind {
    const SCHEMA_NAME: &'static str = "FaultKind";
    const DESCRIPTION: &'static str = "Faults the twin can inject.";

    fn names() -> &'static [&'static str] {
        static NAMES: OnceLock<Vec<&'static str>> = OnceLock::new();
        NAMES.get_or_init(|| Self::all().map(Self::name).collect())
    }

    fn from_name(name: &str) -> Option<Self> {
        Self::all().find(|k| k.name() == name)
    }

    fn describe(name: &str) -> Option<&'static str> {
        Self::from_name(name).map(Self::describe)
    }
}

/// `inject` step (twin targets only).
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawInject {
    /// The fault.
    pub fault: Sp<Named<FaultKind>>,
    /// `tendon_slack`: extra tendon length, mm.
    pub extra_mm: Option<Sp<f64>>,
    /// `sensor_noise`: standard deviation, degrees.
    pub std_deg: Option<Sp<f64>>,
    /// `sensor_offset`: the joint, as a joint signal such as `left.theta2_deg`.
    pub joint: Option<Sp<SignalName>>,
    /// `sensor_offset`: the offset, degrees.
    pub offset_deg: Option<Sp<f64>>,
    /// `board_silent`: the board that goes silent.
    pub board: Option<Sp<Named<BoardId>>>,
    /// A name for this step, shown in reports and named by `expected_failure.step`.
    pub name: Option<Sp<String>>,
    /// Check overrides for this step.
    pub checks: Option<RawChecks>,
}

/// `clear_fault` step (twin targets only): ends a fault an earlier step injected. What a
/// board latched meanwhile (a `Stall` fault) stays until an `enable`, the harness's reset.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawClearFault {
    /// The fault to end (any but `tendon_break`: a broken tendon is not repaired mid-run).
    pub fault: Sp<Named<FaultKind>>,
    /// `sensor_offset`: the joint whose offset ends, as a joint signal such as
    /// `left.theta2_deg`; without it every offset ends.
    pub joint: Option<Sp<SignalName>>,
    /// `board_silent`: the board that speaks again.
    pub board: Option<Sp<Named<BoardId>>>,
    /// A name for this step, shown in reports and named by `expected_failure.step`.
    pub name: Option<Sp<String>>,
    /// Check overrides for this step.
    pub checks: Option<RawChecks>,
}

/// `expect_fault` step.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawExpectFault {
    /// The board that must report the fault.
    pub board: Named<BoardId>,
    /// The fault code it must report (not `None`).
    pub code: Sp<Named<FaultCode>>,
    /// Deadline, seconds.
    pub within_s: Sp<f64>,
    /// A name for this step, shown in reports and named by `expected_failure.step`.
    pub name: Option<Sp<String>>,
    /// Check overrides for this step.
    pub checks: Option<RawChecks>,
}

/// The failure a negative scenario must produce.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawExpectedFailure {
    /// The check that must fail (or give `checks`).
    pub check: Option<Sp<CheckName>>,
    /// The checks that must all fail (or give `check`).
    pub checks: Option<Sp<Vec<Sp<CheckName>>>>,
    /// The signal the violation must name (optional; with one check only).
    pub signal: Option<Sp<SignalName>>,
    /// The name of the step during which each named check must fail first (optional): a
    /// step's `name:`, in any iteration of a `repeat`.
    pub step: Option<Sp<String>>,
}

/// Names of the checks a failure can come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CheckName {
    /// Joint limit check.
    JointLimits,
    /// Stroke check.
    Stroke,
    /// Interference check.
    Interference,
    /// Cycle time check.
    CycleTime,
    /// Bus health check.
    BusHealth,
    /// Board fault check.
    Faults,
    /// Grip check (crushed, dropped or slipping viscera).
    Grip,
    /// An `expect`, `hold` or `expect_fault` step, or a motion step's `within_s` deadline.
    Step,
}
