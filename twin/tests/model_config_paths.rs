//! Every config value by a dotted path: `TwinConfig::paths`, `get_path`, `with_path`.

use serde_json::Value;
use twin::model::{CarcassPreset, ConfigError, ConfigValue, PathError, TwinConfig};

/// The scalars under `v`, counted without the code under test.
fn scalars(v: &Value) -> usize {
    match v {
        Value::Object(m) => m.values().map(scalars).sum(),
        Value::Array(a) => a.iter().map(scalars).sum(),
        _ => 1,
    }
}

#[test]
fn one_path_per_leaf_in_declaration_order() {
    let paths = TwinConfig::paths();
    let json = serde_json::to_value(TwinConfig::default()).unwrap();
    assert_eq!(paths.len(), scalars(&json));
    let mut unique = paths.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), paths.len(), "no path twice");
    // A few by hand: the first and last, an array's elements, a flag, the integer.
    assert_eq!(paths.first().map(String::as_str), Some("finger.l1_mm"));
    assert_eq!(paths.last().map(String::as_str), Some("sim.contact"));
    for p in [
        "finger.theta2_deg.max_deg",
        "joints.spring2_n_mm_per_rad",
        "carcass.viscera_semi_axes_mm.0",
        "carcass.viscera_semi_axes_mm.2",
        "carcass.viscera_present",
        "sim.max_substep_ns",
    ] {
        assert!(paths.iter().any(|q| q == p), "{p} in {paths:?}");
    }
    // Declaration order, not the alphabetical order of a JSON map.
    let at = |p: &str| paths.iter().position(|q| q == p).unwrap();
    assert!(at("finger.l3_mm") < at("finger.theta1_deg.min_deg"));
    assert!(at("finger.theta1_deg.min_deg") < at("finger.theta1_deg.max_deg"));
    assert!(at("tendon.a1_mm") < at("joints.spring_preload_deg"));
}

#[test]
fn every_path_round_trips() {
    // The default and a preset whose values are not short decimals (0.82 × 73 mm …).
    let broiler = TwinConfig {
        carcass: CarcassPreset::Broiler.carcass(0.9),
        ..TwinConfig::default()
    };
    for cfg in [TwinConfig::default(), broiler] {
        for p in TwinConfig::paths() {
            let v = cfg.get_path(&p).unwrap_or_else(|e| panic!("{p}: {e}"));
            let back = cfg.with_path(&p, v).unwrap_or_else(|e| panic!("{p}: {e}"));
            assert_eq!(back, cfg, "{p}");
        }
    }
}

#[test]
fn values_read_as_their_fields() {
    let cfg = TwinConfig::default();
    assert_eq!(
        cfg.get_path("servo.max_torque_n_mm").unwrap(),
        ConfigValue::Number(cfg.servo.max_torque_n_mm)
    );
    assert_eq!(
        cfg.get_path("carcass.viscera_semi_axes_mm.2").unwrap(),
        ConfigValue::Number(cfg.carcass.viscera_semi_axes_mm[2])
    );
    assert_eq!(
        cfg.get_path("sim.contact").unwrap(),
        ConfigValue::Bool(true)
    );
    assert_eq!(
        cfg.get_path("sim.max_substep_ns").unwrap(),
        ConfigValue::Number(cfg.sim.max_substep_ns as f64)
    );
    assert_eq!(ConfigValue::from(1.5).to_string(), "1.5");
    assert_eq!(ConfigValue::from(1500.0).to_string(), "1500");
    assert_eq!(ConfigValue::from(false).to_string(), "false");
}

#[test]
fn setting_a_path_changes_that_field_only() {
    let cfg = TwinConfig::default();
    let stiffer = cfg
        .with_path("joints.spring2_n_mm_per_rad", 25.0.into())
        .unwrap();
    let mut expected = cfg.clone();
    expected.joints.spring2_n_mm_per_rad = 25.0;
    assert_eq!(stiffer, expected);

    let mut expected = cfg.clone();
    expected.carcass.viscera_semi_axes_mm[2] = 80.0;
    assert_eq!(
        cfg.with_path("carcass.viscera_semi_axes_mm.2", 80.0.into())
            .unwrap(),
        expected
    );
    let mut expected = cfg.clone();
    expected.sim.contact = false;
    assert_eq!(
        cfg.with_path("sim.contact", false.into()).unwrap(),
        expected
    );
    let mut expected = cfg.clone();
    expected.sim.max_substep_ns = 100_000;
    assert_eq!(
        cfg.with_path("sim.max_substep_ns", 100_000.0.into())
            .unwrap(),
        expected
    );
}

#[test]
fn a_typo_gets_a_suggestion() {
    let e = TwinConfig::default()
        .with_path("joints.sprng2_n_mm_per_rad", 25.0.into())
        .unwrap_err();
    match &e {
        PathError::UnknownKey {
            key,
            section,
            suggestion,
            ..
        } => {
            assert_eq!(key, "sprng2_n_mm_per_rad");
            assert_eq!(section, "joints");
            assert_eq!(suggestion.as_deref(), Some("spring2_n_mm_per_rad"));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        e.to_string(),
        "unknown key `sprng2_n_mm_per_rad` in config path `joints.sprng2_n_mm_per_rad`: \
         did you mean `spring2_n_mm_per_rad`?"
    );
    // A name without its unit is taken for the one it begins.
    let e = TwinConfig::default()
        .get_path("servo.max_torque")
        .unwrap_err();
    assert!(
        e.to_string().contains("did you mean `max_torque_n_mm`?"),
        "{e}"
    );
    // Nothing close: the keys of that section, in declaration order.
    let e = TwinConfig::default().get_path("sim.colour").unwrap_err();
    assert_eq!(
        e.to_string(),
        "unknown key `colour` in config path `sim.colour`: the keys of `sim` are \
         max_substep_ns, contact"
    );
    let e = TwinConfig::default().get_path("wheels.count").unwrap_err();
    assert!(
        e.to_string()
            .contains("the top-level keys are finger, mount, tendon, joints,"),
        "{e}"
    );
}

#[test]
fn a_section_is_not_a_value() {
    let cfg = TwinConfig::default();
    let e = cfg.with_path("joints", 1.0.into()).unwrap_err();
    assert!(matches!(e, PathError::Section { .. }), "{e:?}");
    assert!(
        e.to_string().starts_with(
            "config path `joints` names a section, not a value: add one of its keys \
             (spring_preload_deg, spring2_n_mm_per_rad,"
        ),
        "{e}"
    );
    let e = cfg.get_path("carcass.viscera_semi_axes_mm").unwrap_err();
    assert!(
        e.to_string().contains("add one of its keys (0, 1, 2)"),
        "{e}"
    );
    let e = cfg.get_path("finger.theta1_deg").unwrap_err();
    assert!(e.to_string().contains("(min_deg, max_deg)"), "{e}");
}

#[test]
fn paths_past_a_value_or_an_array_are_refused() {
    let cfg = TwinConfig::default();
    let e = cfg.get_path("sim.contact.on").unwrap_err();
    assert_eq!(
        e.to_string(),
        "config path `sim.contact.on` goes on past the value `sim.contact`: end it there"
    );
    for bad in ["3", "x", "-1"] {
        let e = cfg
            .get_path(&format!("carcass.viscera_semi_axes_mm.{bad}"))
            .unwrap_err();
        assert!(matches!(e, PathError::Index { len: 3, .. }), "{e:?}");
        assert!(
            e.to_string().ends_with(&format!(
                "`{bad}` is not an index of `carcass.viscera_semi_axes_mm`, which has 3 \
                 values: use 0 to 2"
            )),
            "{e}"
        );
    }
}

#[test]
fn a_value_of_the_wrong_kind_is_refused() {
    let cfg = TwinConfig::default();
    let e = cfg
        .with_path("joints.spring2_n_mm_per_rad", true.into())
        .unwrap_err();
    assert!(matches!(e, PathError::Type { .. }), "{e:?}");
    assert_eq!(
        e.to_string(),
        "config path `joints.spring2_n_mm_per_rad` takes a number, not true"
    );
    let e = cfg.with_path("sim.contact", 1.0.into()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "config path `sim.contact` takes true or false, not 1"
    );
    for bad in [1.5, -1.0, 1e20] {
        let e = cfg.with_path("sim.max_substep_ns", bad.into()).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("config path `sim.max_substep_ns` takes a whole number ≥ 0, not {bad}")
        );
    }
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = cfg
            .with_path("servo.max_torque_n_mm", bad.into())
            .unwrap_err();
        assert!(matches!(e, PathError::NotFinite { .. }), "{e:?}");
        assert!(e.to_string().contains("takes a finite number"), "{e}");
    }
}

#[test]
fn a_value_outside_the_configs_bounds_gets_the_validations_message() {
    let cfg = TwinConfig::default();
    let e = cfg
        .with_path("joints.stop_restitution", 2.0.into())
        .unwrap_err();
    let PathError::Invalid { source, .. } = &e else {
        panic!("{e:?}")
    };
    let mut direct = cfg.clone();
    direct.joints.stop_restitution = 2.0;
    let reason = direct.validate().unwrap_err().to_string();
    assert_eq!(source.to_string(), reason);
    assert_eq!(
        e.to_string(),
        format!("cannot set `joints.stop_restitution` to 2: {reason}")
    );
    assert!(reason.contains("must be within 0…1, got 2"), "{reason}");
    // The validation's field names are paths too.
    let e = cfg
        .with_path("carcass.viscera_semi_axes_mm.1", 0.0.into())
        .unwrap_err();
    match e {
        PathError::Invalid {
            source: ConfigError::Invalid { field, .. },
            ..
        } => {
            assert_eq!(field, "carcass.viscera_semi_axes_mm.1");
            assert!(cfg.get_path(field).is_ok());
        }
        other => panic!("{other:?}"),
    }
    // 0 ns sub-steps: a whole number, but not one the model can step with.
    let e = cfg.with_path("sim.max_substep_ns", 0.0.into()).unwrap_err();
    assert!(e.to_string().contains("must be at least 1 ns"), "{e}");
}

/// Every number of the configuration is bounded: set to −1, each is refused by the
/// validation (naming its own path), except the few that are signed by nature, listed here
/// with why. A field added without a bound fails this test.
#[test]
fn every_number_has_a_bound() {
    // Angles and positions, signed by nature.
    let signed = [
        "finger.theta1_deg.min_deg",
        "finger.theta1_deg.max_deg",
        "finger.theta2_deg.min_deg",
        "finger.theta3_deg.min_deg",
        "finger.theta3_deg.max_deg",
        "mount.middle_azimuth_deg",
        "joints.spring_preload_deg",
        "servo.reel_min_mm",
        "carcass.vent_z_at_zero_depth_mm",
    ];
    let cfg = TwinConfig::default();
    let mut checked = 0;
    for path in TwinConfig::paths() {
        let Ok(twin::model::ConfigValue::Number(_)) = cfg.get_path(&path) else {
            continue;
        };
        let r = cfg.with_path(&path, (-1.0).into());
        if signed.contains(&path.as_str()) {
            assert!(r.is_ok(), "{path} = −1 should be a valid value: {r:?}");
            continue;
        }
        let e = r.expect_err(&path);
        let named = match &e {
            PathError::Invalid {
                source: ConfigError::Invalid { field, .. },
                ..
            } => path.starts_with(field),
            // An integer field (`sim.max_substep_ns`) refuses −1 as not a count.
            other => other.to_string().contains(&path),
        };
        assert!(named, "{path} = −1: {e}");
        checked += 1;
    }
    assert!(checked > 60, "only {checked} numbers checked");
}
