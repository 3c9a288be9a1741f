//! The committed JSON Schema cannot drift from the raw types.

use std::path::Path;

#[test]
fn committed_schema_matches_the_raw_types() {
    for (file, generated) in [
        ("scenario.schema.json", harness::scenario::schema_json()),
        (
            "sequence.schema.json",
            harness::scenario::sequence_schema_json(),
        ),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios")
            .join(file);
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        if committed != generated && std::env::var_os("UPDATE_SCHEMA").is_some() {
            std::fs::write(&path, &generated).expect("write the schema");
            continue;
        }
        assert!(
            committed == generated,
            "scenarios/{file} is out of date with harness/src/scenario/raw.rs; \
             regenerate it with\n    UPDATE_SCHEMA=1 cargo test -p harness --test scenario_schema"
        );
    }
}

#[test]
fn schema_is_draft07_and_describes_every_step_kind() {
    let schema: serde_json::Value =
        serde_json::from_str(&harness::scenario::schema_json()).expect("valid JSON");
    assert_eq!(schema["$schema"], "http://json-schema.org/draft-07/schema#");
    assert_eq!(schema["additionalProperties"], false);
    let steps = schema["definitions"]["RawStep"]["oneOf"]
        .as_array()
        .expect("steps are a oneOf");
    for kind in harness::scenario::STEP_KINDS {
        assert!(
            steps.iter().any(|s| s["required"][0] == kind),
            "step kind {kind} missing from the schema"
        );
    }
    // A signal is one of the enum's names, or a parameter's `$name`.
    let signal = &schema["definitions"]["Signal"]["anyOf"];
    assert_eq!(signal[1]["$ref"], "#/definitions/ParameterRef");
    let signals = signal[0]["enum"].as_array().expect("signal enum");
    assert_eq!(signals.len(), harness::scenario::Signal::ALL.len());
    assert!(schema["properties"]["steps"]["description"].is_string());
}
