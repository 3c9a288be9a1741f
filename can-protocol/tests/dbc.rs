//! The generated catalog agrees with an independent parse of `effector.dbc` (can-dbc at
//! test time), and the README's message table is the one rendered from the DBC.

use can_dbc::{AttributeValue, Dbc, NumericValue, ValueType};
use can_protocol::catalog::{self, MESSAGES};

fn dbc() -> Dbc {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/effector.dbc")).unwrap();
    Dbc::try_from(text.as_str()).expect("effector.dbc parses")
}

fn num(v: &NumericValue) -> f64 {
    match v {
        NumericValue::Uint(u) => *u as f64,
        NumericValue::Int(i) => *i as f64,
        NumericValue::Double(d) => *d,
    }
}

#[test]
fn catalog_matches_the_dbc_signal_for_signal() {
    let dbc = dbc();
    assert_eq!(dbc.messages.len(), MESSAGES.len());
    for m in &dbc.messages {
        let spec =
            catalog::message(m.id.raw() as u16).unwrap_or_else(|| panic!("{} missing", m.name));
        assert_eq!(spec.name, m.name);
        assert_eq!(Some(spec.sender), m.transmitter.as_deref());
        assert_eq!(u64::from(spec.dlc), m.size);
        let cycle = match dbc.resolved_message_attribute(m.id, "GenMsgCycleTime") {
            Some(AttributeValue::Uint(u)) => *u as u32,
            Some(AttributeValue::Int(i)) => *i as u32,
            other => panic!("{}: GenMsgCycleTime {other:?}", m.name),
        };
        assert_eq!(spec.cycle_time_ms, cycle, "{}", m.name);
        assert_eq!(spec.signals.len(), m.signals.len());
        for (s, d) in spec.signals.iter().zip(&m.signals) {
            assert_eq!(s.name, d.name);
            assert_eq!(u64::from(s.start_bit), d.start_bit, "{}.{}", m.name, d.name);
            assert_eq!(u64::from(s.size_bits), d.size);
            assert_eq!(s.signed, matches!(d.value_type, ValueType::Signed));
            assert_eq!((s.factor, s.offset), (d.factor, d.offset));
            assert_eq!((s.min, s.max), (num(&d.min), num(&d.max)));
            assert_eq!(s.unit, d.unit);
        }
    }
}

#[test]
fn every_frame_carries_counter_and_crc_in_the_same_place() {
    for m in MESSAGES {
        let counter = m
            .signal("Counter")
            .unwrap_or_else(|| panic!("{} has no Counter", m.name));
        let crc = m
            .signal("Crc")
            .unwrap_or_else(|| panic!("{} has no Crc", m.name));
        assert_eq!(
            (counter.start_bit, counter.size_bits),
            (48, 4),
            "{}",
            m.name
        );
        assert_eq!((crc.start_bit, crc.size_bits), (56, 8), "{}", m.name);
        assert_eq!(m.dlc, 8);
    }
}

#[test]
fn signals_do_not_overlap_and_fit_in_8_bytes() {
    for m in MESSAGES {
        let mut used = 0u64;
        for s in m.signals {
            assert!(
                u32::from(s.start_bit) + u32::from(s.size_bits) <= 64,
                "{}.{}",
                m.name,
                s.name
            );
            let mask = if s.size_bits == 64 {
                u64::MAX
            } else {
                ((1u64 << s.size_bits) - 1) << s.start_bit
            };
            assert_eq!(
                used & mask,
                0,
                "{}.{} overlaps another signal",
                m.name,
                s.name
            );
            used |= mask;
            let (lo, hi) = s.raw_bounds();
            assert!(
                s.physical(lo) <= s.min + 1e-9 && s.physical(hi) >= s.max - 1e-9,
                "{}.{}: range [{}, {}] does not fit the bit field",
                m.name,
                s.name,
                s.min,
                s.max
            );
        }
    }
}

#[test]
fn ids_are_unique_and_the_estop_has_the_highest_priority() {
    let mut ids: Vec<u16> = MESSAGES.iter().map(|m| m.id).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), MESSAGES.len());
    assert_eq!(ids[0], catalog::message_by_name("EStop").unwrap().id);
    assert!(ids.iter().all(|&id| id <= 0x7FF));
}

#[test]
fn bus_load_at_500_kbit_s_matches_a_hand_count() {
    assert_eq!(catalog::BITRATE_BIT_S, 500_000);
    // Hand count: 10 messages at 10 ms (3 commands, 3 status, 3 joint-angle frames, the
    // contact forces), the master heartbeat at 20 ms, 4 board heartbeats at 100 ms; 135 bits
    // each worst case (47 + 64 + 24 stuff bits).
    let frames_per_s = 10.0 * 100.0 + 50.0 + 4.0 * 10.0;
    let expected = frames_per_s * 135.0 / 500_000.0;
    assert!(
        (catalog::cyclic_bus_load() - expected).abs() < 1e-12,
        "{}",
        catalog::cyclic_bus_load()
    );
}

const TABLE: &str = include_str!(concat!(env!("OUT_DIR"), "/message_table.md"));

#[test]
fn readme_message_table_is_rendered_from_the_dbc() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let (begin, end) = (
        "<!-- message-table:begin -->\n",
        "<!-- message-table:end -->",
    );
    let start = readme
        .find(begin)
        .expect("README.md has the message-table markers")
        + begin.len();
    let stop = readme[start..]
        .find(end)
        .expect("README.md has the end marker")
        + start;
    if readme[start..stop] != *TABLE {
        if std::env::var_os("UPDATE_README").is_some() {
            let updated = format!("{}{}{}", &readme[..start], TABLE, &readme[stop..]);
            std::fs::write(path, updated).unwrap();
            return;
        }
        panic!(
            "the message table in README.md differs from effector.dbc; regenerate it with\n  \
             UPDATE_README=1 cargo test -p can-protocol --test dbc readme"
        );
    }
}
