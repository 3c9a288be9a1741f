//! The JSON Schema (draft-07) of scenario files: the shape from the raw types (schemars),
//! then every rule of the validator that JSON Schema can state, from the same sources:
//! numeric [`bounds`], the name and description patterns ([`text`]), keys that exclude or
//! need each other, each fault's parameters, each check's signals, and which conditions a
//! signal can fail.
//!
//! What it cannot state (a relation between two numbers, a cross-reference between the
//! whole-run checks and the steps, limits of the file itself, uniqueness across files) is
//! listed with the test that compares the two (`tests/python/test_scenario_schema.py`).

use serde_json::{Map, Value, json};

use super::bounds::{self, Bound};
use super::cases;
use super::raw::{self, CheckName, FaultKind, Vocabulary};
use super::text;
use super::vocab::Signal;
use twin::injection::InjectionKind;

/// The JSON Schema (draft-07) of scenario files, pretty-printed with a trailing newline.
/// The committed copy is `scenarios/scenario.schema.json`.
pub fn schema_json() -> String {
    let mut s = serde_json::to_string_pretty(&schema().0).unwrap_or_default();
    s.push('\n');
    s
}

/// The JSON Schema (draft-07) of step sequence files (what `use:` takes), as
/// [`schema_json`]. The committed copy is `scenarios/sequence.schema.json`.
pub fn sequence_schema_json() -> String {
    let mut s = serde_json::to_string_pretty(&sequence_schema().0).unwrap_or_default();
    s.push('\n');
    s
}

/// The schema, and the places a rule was meant for but not found (a test keeps it empty).
pub(crate) fn schema() -> (Value, Vec<String>) {
    build::<raw::RawScenario>(Root::Scenario)
}

/// The sequence files' schema, as [`schema`].
pub(crate) fn sequence_schema() -> (Value, Vec<String>) {
    build::<raw::RawSequence>(Root::Sequence)
}

/// What the document is: the root-level rules differ.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Root {
    Scenario,
    Sequence,
}

fn build<T: schemars::JsonSchema>(kind: Root) -> (Value, Vec<String>) {
    let root = schemars::generate::SchemaSettings::draft07()
        .into_generator()
        .into_root_schema_for::<T>();
    let mut root = root.to_value();
    let mut missing = Vec::new();
    let mut at = |root: &mut Value, def: &str, prop: &str, f: &dyn Fn(&mut Value)| match property(
        root, def, prop,
    ) {
        Some(p) => f(p),
        // A sequence has no name, seed or timeout of its own.
        None if def.is_empty() && kind == Root::Sequence => {}
        None => missing.push(format!("{def}.{prop}")),
    };
    for (def, prop, bound) in numeric_bounds() {
        at(&mut root, def, prop, &|p| add(p, bound.schema()));
    }
    for (def, prop) in [
        ("RawFingerLimits", "theta1_deg"),
        ("RawFingerLimits", "theta2_deg"),
    ]
    .into_iter()
    .chain([("RawFingerLimits", "theta3_deg")])
    {
        at(&mut root, def, prop, &|p| {
            if let Some(items) = p.get_mut("items") {
                add(items, bounds::joint_limit().schema());
            }
        });
    }
    text_rules(&mut root, &mut at);
    at(&mut root, "", "seed", &|p| {
        add(p, obj(json!({ "maximum": u64::MAX })));
    });
    at(&mut root, "RawInject", "offset_deg", &|p| {
        add(p, obj(json!({ "not": { "const": 0 } })));
    });
    for def in ["RawExpectFault", "RawFaultMatch"] {
        at(&mut root, def, "code", &|p| {
            add(p, obj(json!({ "not": { "const": "None" } })));
        });
    }
    at(&mut root, "RawJointLimits", "middle", &|p| {
        add(
            p,
            obj(json!({ "properties": { "theta1_deg": { "type": "null" } } })),
        );
    });
    rules(&mut root, &mut missing);
    parameters(&mut root, &mut missing, kind);
    if kind == Root::Sequence {
        // A sequence holds steps only: the scenario's other definitions are not in it.
        missing.retain(|m| {
            let def = m.split('.').next().unwrap_or_default();
            def.is_empty() || definition(&mut root, def).is_some()
        });
    }
    (root, missing)
}

/// `parameters:` and its references: the names and alternatives as [`cases`] reads them,
/// and a `$name` accepted wherever a number, a flag or a named value goes (each case is
/// checked again after expansion, by the validator and by an editor on the expanded text).
fn parameters(root: &mut Value, missing: &mut Vec<String>, kind: Root) {
    let reference = json!({
        "type": "string",
        "pattern": "^\\$[a-z][a-z0-9_]{0,31}$",
        "description": "A parameter's alternative: `$name` of one of the file's `parameters:`.",
    });
    let Some(defs) = root.get_mut("definitions").and_then(Value::as_object_mut) else {
        missing.push("definitions".to_owned());
        return;
    };
    for (name, def) in defs.iter_mut() {
        if name == "RawParamValue" {
            continue;
        }
        // A vocabulary (carcass presets, fault names, …): an `enum`, or a `oneOf` of consts.
        let consts = def
            .get("oneOf")
            .and_then(Value::as_array)
            .is_some_and(|v| v.iter().all(|c| c.get("const").is_some()));
        if def.get("enum").is_some() || consts {
            accept_reference(def);
        }
        for_each_property(def, &mut accept_scalar_reference);
    }
    defs.insert("ParameterRef".to_owned(), reference);
    if let Some(props) = root.get_mut("properties").and_then(Value::as_object_mut) {
        for (name, p) in props.iter_mut() {
            if name != "parameters" {
                accept_scalar_reference(p);
            }
        }
    }
    let value = json!({ "type": ["number", "boolean", "string"],
                        "pattern": cases::PARAM_VALUE_PATTERN });
    // A scenario's parameter lists its alternatives; a sequence's has one default.
    let values = match kind {
        Root::Scenario => json!({
            "minItems": 1,
            "maxItems": cases::MAX_VALUES,
            "uniqueItems": true,
            "items": value,
        }),
        Root::Sequence => value,
    };
    if kind == Root::Scenario {
        twin_rule(root, missing);
    }
    match property(root, "", "parameters") {
        Some(p) => add(
            p,
            obj(json!({
                "propertyNames": { "pattern": cases::PARAM_NAME_PATTERN },
                "additionalProperties": values,
            })),
        ),
        None => missing.push(".parameters".to_owned()),
    }
}

/// Applies a rule to property `prop` of definition `def` (`""`: the root), or notes it missing.
type RuleAt<'a> = dyn FnMut(&mut Value, &str, &str, &dyn Fn(&mut Value)) + 'a;

/// The text rules: the scenario's name and description, each step's name.
fn text_rules(root: &mut Value, at: &mut RuleAt<'_>) {
    at(root, "", "name", &|p| {
        add(p, obj(json!({ "pattern": text::NAME_PATTERN })));
    });
    at(root, "", "description", &|p| {
        let rule = json!({
            "pattern": text::description_pattern(),
            "maxLength": text::DESCRIPTION_MAX_CHARS,
        });
        add(p, obj(rule));
    });
    for def in STEP_DEFS {
        at(root, def, "name", &|p| {
            let rule = json!({
                "pattern": text::step_name_pattern(),
                "maxLength": text::NAME_MAX_CHARS,
            });
            add(p, obj(rule));
        });
    }
}

/// `twin:`: dotted paths of the twin's parameters (not its carcass) to numbers or flags.
fn twin_rule(root: &mut Value, missing: &mut Vec<String>) {
    match property(root, "", "twin") {
        Some(p) => add(
            p,
            obj(json!({
                "propertyNames": {
                    "pattern": "^(?!carcass(\\.|$))[a-z][a-z0-9_]*(\\.[a-z0-9_]+)*$"
                },
                "additionalProperties": { "anyOf": [
                    { "type": ["number", "boolean"] },
                    { "$ref": "#/definitions/ParameterRef" },
                ] },
            })),
        ),
        None => missing.push(".twin".to_owned()),
    }
}

/// Calls `f` on every property schema of `def`, and on the items of array properties.
fn for_each_property(def: &mut Value, f: &mut dyn FnMut(&mut Value)) {
    let Some(props) = def.get_mut("properties").and_then(Value::as_object_mut) else {
        return;
    };
    for p in props.values_mut() {
        if let Some(items) = p.get_mut("items") {
            match items {
                Value::Array(list) => list.iter_mut().for_each(&mut *f),
                one => f(one),
            }
        }
        f(p);
    }
}

/// A number, integer or flag schema `s` also takes a `$name` reference.
fn accept_scalar_reference(s: &mut Value) {
    let scalar = |t: &Value| matches!(t.as_str(), Some("number" | "integer" | "boolean"));
    let is_scalar = match s.get("type") {
        Some(Value::Array(ts)) => ts.iter().any(scalar),
        Some(t) => scalar(t),
        None => false,
    };
    if is_scalar {
        accept_reference(s);
    }
}

/// Schema `s` as one branch of an `anyOf` whose other branch is a `$name` reference (its
/// description kept outside).
fn accept_reference(s: &mut Value) {
    let Value::Object(m) = s else { return };
    let description = m.remove("description");
    let inner = Value::Object(std::mem::take(m));
    m.insert(
        "anyOf".to_owned(),
        json!([inner, { "$ref": "#/definitions/ParameterRef" }]),
    );
    if let Some(d) = description {
        m.insert("description".to_owned(), d);
    }
}

/// The rules on whole mappings: exclusive and dependent keys, faults, signals.
fn rules(root: &mut Value, missing: &mut Vec<String>) {
    let mut all_of = |def: &str, rules: Vec<Value>| match definition(root, def) {
        Some(d) => add(d, obj(json!({ "allOf": rules }))),
        None => missing.push(def.to_owned()),
    };
    for def in ["RawInsert", "RawRotate", "RawRelease", "RawRetract"] {
        all_of(def, vec![deadline()]);
    }
    let no_wait =
        json!({ "required": ["no_wait"], "properties": { "no_wait": { "const": true } } });
    all_of(
        "RawGrasp",
        vec![
            deadline(),
            json!({ "oneOf": [given("stroke_mm"), given("until")] }),
            json!({ "not": { "allOf": [given("until"), no_wait] } }),
        ],
    );
    let none = json!({
        "required": ["servo", "gear", "stage"],
        "properties": {
            "servo": { "const": false }, "gear": { "const": false }, "stage": { "const": false }
        }
    });
    all_of("RawEnable", vec![json!({ "not": none })]);
    for def in ["RawExpect", "RawHold"] {
        let one_of = ["value", "below", "above", "between"].map(given);
        let mut rules = vec![
            json!({ "oneOf": one_of }),
            json!({ "if": given("tolerance"), "then": given("value") }),
            json!({ "if": given("value"), "then": given("tolerance") }),
        ];
        rules.extend(signal_rules(true));
        all_of(def, rules);
    }
    let mut until = vec![json!({ "oneOf": [given("below"), given("above")] })];
    until.extend(signal_rules(false));
    all_of("RawUntil", until);
    all_of("RawInject", fault_rules());
    all_of("RawClearFault", clear_rules());
    all_of("RawExpectedFailure", expected_failure_rules());
}

/// The definitions of the step kinds (and `repeat`), which each have a `name`.
const STEP_DEFS: [&str; 14] = [
    "RawEnable",
    "RawInsert",
    "RawRotate",
    "RawGrasp",
    "RawRelease",
    "RawRetract",
    "RawExpect",
    "RawHold",
    "RawWait",
    "RawEstop",
    "RawInject",
    "RawExpectFault",
    "RawClearFault",
    "RawRepeat",
];

/// Every number key with its bound, as `(definition, property, bound)`; `""` is the root.
fn numeric_bounds() -> Vec<(&'static str, &'static str, Bound)> {
    let d = bounds::duration;
    let mut v = vec![
        ("", "timeout_s", bounds::timeout()),
        ("RawEnable", "within_s", d()),
        ("RawExpect", "within_s", d()),
        ("RawHold", "for_s", d()),
        ("RawWait", "for_s", d()),
        ("RawExpectFault", "within_s", d()),
        ("RawInsert", "depth_mm", bounds::insert_depth()),
        ("RawInsert", "speed_mm_s", bounds::stage_speed()),
        ("RawRetract", "depth_mm", bounds::retract_depth()),
        ("RawRetract", "speed_mm_s", bounds::stage_speed()),
        ("RawRotate", "theta1_deg", bounds::rotate_theta1()),
        ("RawRotate", "speed_deg_s", bounds::rotate_speed()),
        ("RawGrasp", "stroke_mm", bounds::grasp_stroke()),
        ("RawGrasp", "speed_mm_s", bounds::servo_speed()),
        ("RawRelease", "speed_mm_s", bounds::servo_speed()),
        ("RawRelease", "to_stroke_mm", bounds::release_stroke()),
        ("RawRepeat", "times", bounds::repeat_times()),
        ("RawJointLimits", "tolerance_deg", bounds::joint_tolerance()),
        ("RawStrokeCheck", "min_mm", bounds::stroke_limit()),
        ("RawStrokeCheck", "max_mm", bounds::stroke_limit()),
        ("RawStrokeCheck", "max_rate_mm_s", bounds::stroke_rate()),
        (
            "RawInterference",
            "min_finger_clearance_mm",
            bounds::finger_clearance(),
        ),
        (
            "RawInterference",
            "min_carcass_clearance_mm",
            bounds::carcass_clearance(),
        ),
        ("RawCycleTime", "tolerance_pct", bounds::cycle_tolerance()),
        ("RawBusHealth", "max_load_pct", bounds::bus_load()),
        ("RawGrip", "min_hold_n", bounds::grip_min_hold()),
        ("RawGrip", "max_squeeze_n", bounds::grip_max_squeeze()),
        ("RawGrip", "max_slip_mm", bounds::grip_max_slip()),
        ("RawConformance", "max_lag_ms", bounds::conform_time()),
        (
            "RawConformance",
            "max_event_offset_ms",
            bounds::conform_time(),
        ),
        ("RawBand", "rms", bounds::conform_band()),
        ("RawBand", "p95", bounds::conform_band()),
        ("RawBand", "max", bounds::conform_band()),
        ("RawCarcassMap", "viscera_scale", bounds::viscera_scale()),
        ("RawInject", "extra_mm", bounds::slack()),
        ("RawInject", "std_deg", bounds::noise()),
        ("RawInject", "offset_deg", bounds::offset()),
    ];
    for def in [
        "RawInsert",
        "RawRotate",
        "RawGrasp",
        "RawRelease",
        "RawRetract",
    ] {
        v.push((def, "within_s", d()));
    }
    for key in [
        "max_error_frames",
        "max_unknown_ids",
        "max_counter_gaps",
        "max_crc_failures",
    ] {
        v.push(("RawBusHealth", key, bounds::bus_count()));
    }
    v
}

/// `key` is given, and not `null`.
fn given(key: &str) -> Value {
    json!({ "required": [key], "properties": { key: { "not": { "type": "null" } } } })
}

/// A motion's deadline: `within_s` unless `no_wait: true`, and not with it.
fn deadline() -> Value {
    json!({
        "if": { "required": ["no_wait"], "properties": { "no_wait": { "const": true } } },
        "then": { "not": given("within_s") },
        "else": given("within_s"),
    })
}

/// Per group of signals that read over the same range: where each condition key must lie so
/// that it is inside the range and can fail (`with_value`: the keys of `expect` and `hold`).
fn signal_rules(with_value: bool) -> Vec<Value> {
    let mut groups: Vec<(Bound, Vec<&'static str>)> = Vec::new();
    for s in Signal::ALL {
        let b = bounds::signal_range(s);
        match groups
            .iter_mut()
            .find(|(g, _)| (g.lo, g.hi) == (b.lo, b.hi))
        {
            Some((_, names)) => names.push(s.name()),
            None => groups.push((b, vec![s.name()])),
        }
    }
    groups
        .into_iter()
        .map(|(b, names)| {
            let (lo, hi) = (bounds::number(b.lo), bounds::number(b.hi));
            let mut props = json!({
                "below": { "minimum": lo, "exclusiveMaximum": hi },
                "above": { "exclusiveMinimum": lo, "maximum": hi },
            });
            if with_value {
                let item = obj(json!({ "minimum": lo, "maximum": hi }));
                props["value"] = Value::Object(item.clone());
                props["tolerance"] =
                    json!({ "exclusiveMinimum": 0, "maximum": bounds::number(b.hi - b.lo) });
                props["between"] = json!({
                    "items": [item, item],
                    "not": { "items": [{ "maximum": lo }, { "minimum": hi }] },
                });
            }
            json!({
                "if": { "required": ["signal"], "properties": { "signal": { "enum": names } } },
                "then": { "properties": props },
            })
        })
        .collect()
}

/// Each fault takes its parameters, all of them, and no others.
fn fault_rules() -> Vec<Value> {
    const PARAMETERS: [&str; 5] = ["extra_mm", "std_deg", "joint", "offset_deg", "board"];
    let joints: Vec<&str> = Signal::ALL
        .iter()
        .filter(|s| matches!(s, Signal::Theta { .. }))
        .map(|s| s.name())
        .collect();
    FaultKind::names()
        .iter()
        .filter_map(|name| FaultKind::from_name(name))
        .map(|kind| {
            let wanted = kind.parameters();
            let mut then: Vec<Value> = wanted.iter().map(|p| given(p)).collect();
            let mut others = Map::new();
            for p in PARAMETERS.iter().filter(|p| !wanted.contains(p)) {
                others.insert((*p).to_owned(), json!({ "type": "null" }));
            }
            then.push(json!({ "properties": others }));
            if wanted.contains(&"joint") {
                then.push(json!({ "properties": { "joint": { "enum": joints } } }));
            }
            json!({
                "if": { "required": ["fault"], "properties": { "fault": { "const": kind.name() } } },
                "then": { "allOf": then },
            })
        })
        .collect()
}

/// A clear names a fault other than `tendon_break`, with `board` for `board_silent`,
/// `joint` (or nothing) for `sensor_offset` and no parameter otherwise. That an earlier
/// step injects it is a rule between steps, which JSON Schema cannot state.
fn clear_rules() -> Vec<Value> {
    let joints: Vec<&str> = Signal::ALL
        .iter()
        .filter(|s| matches!(s, Signal::Theta { .. }))
        .map(|s| s.name())
        .collect();
    let broken = FaultKind::Twin(InjectionKind::TendonBreak).name();
    let mut rules = vec![json!({ "properties": { "fault": { "not": { "const": broken } } } })];
    let kinds = FaultKind::names()
        .iter()
        .filter_map(|n| FaultKind::from_name(n));
    rules.extend(kinds.map(|kind| {
        let (then, joint) = match kind {
            FaultKind::Twin(InjectionKind::BoardSilent) => {
                (given("board"), json!({ "type": "null" }))
            }
            FaultKind::Twin(InjectionKind::SensorOffset) => (
                json!({ "properties": { "board": { "type": "null" } } }),
                json!({ "anyOf": [{ "type": "null" }, { "enum": joints }] }),
            ),
            _ => (
                json!({ "properties": { "board": { "type": "null" } } }),
                json!({ "type": "null" }),
            ),
        };
        json!({
            "if": { "required": ["fault"], "properties": { "fault": { "const": kind.name() } } },
            "then": { "allOf": [then, { "properties": { "joint": joint } }] },
        })
    }));
    rules
}

/// An expected failure names `check` or `checks` (not both); its signal needs `check`, and
/// is one that check can report.
fn expected_failure_rules() -> Vec<Value> {
    let mut rules = vec![
        json!({ "oneOf": [given("check"), given("checks")] }),
        json!({ "if": given("signal"), "then": given("check") }),
        json!({ "properties": { "checks": { "anyOf": [
            { "type": "null" },
            { "minItems": 1, "uniqueItems": true },
        ] } } }),
    ];
    let per_check = [
        CheckName::JointLimits,
        CheckName::Stroke,
        CheckName::Interference,
        CheckName::CycleTime,
        CheckName::BusHealth,
        CheckName::Faults,
        CheckName::Grip,
        CheckName::Step,
    ]
    .into_iter()
    .map(|check| {
        let names: Vec<&str> = check.reported_signals().map(Signal::name).collect();
        let signal = if names.is_empty() {
            json!({ "type": "null" })
        } else {
            json!({ "anyOf": [{ "type": "null" }, { "enum": names }] })
        };
        json!({
            "if": { "required": ["check"], "properties": { "check": { "const": check.name() } } },
            "then": { "properties": { "signal": signal } },
        })
    });
    rules.extend(per_check);
    rules
}

fn obj(v: Value) -> Map<String, Value> {
    match v {
        Value::Object(m) => m,
        _ => Map::new(),
    }
}

/// The definition `def` (`""`: the root).
fn definition<'a>(root: &'a mut Value, def: &str) -> Option<&'a mut Value> {
    if def.is_empty() {
        Some(root)
    } else {
        root.get_mut("definitions")?.get_mut(def)
    }
}

/// The schema of property `prop` of definition `def`.
fn property<'a>(root: &'a mut Value, def: &str, prop: &str) -> Option<&'a mut Value> {
    definition(root, def)?.get_mut("properties")?.get_mut(prop)
}

/// Adds `rules` to schema `s`; a `$ref` (whose siblings draft-07 ignores) is wrapped first.
fn add(s: &mut Value, rules: Map<String, Value>) {
    let Value::Object(m) = s else { return };
    if let Some(r) = m.remove("$ref") {
        m.insert("allOf".to_owned(), json!([{ "$ref": r }]));
    }
    for (k, v) in rules {
        match (m.get_mut(&k), v) {
            (Some(Value::Array(have)), Value::Array(more)) => have.extend(more),
            (_, v) => {
                m.insert(k, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_rule_finds_its_place() {
        let (_, missing) = super::schema();
        assert!(missing.is_empty(), "not in the schema: {missing:?}");
        let (_, missing) = super::sequence_schema();
        assert!(
            missing.is_empty(),
            "not in the sequence schema: {missing:?}"
        );
    }
}
