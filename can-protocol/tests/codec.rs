//! Property tests of the codec over every message of the DBC.

use can_protocol::catalog::{MESSAGES, MessageSpec};
use can_protocol::codec::{self, DecodeError};
use can_protocol::e2e::{self, Freshness, Sequence};
use can_protocol::messages::{Messages, ServoCommand};
use can_protocol::{CanFrame, decode, encode};
use embedded_can::{ExtendedId, Frame, StandardId};
use proptest::prelude::*;

/// A message index and one value in [0, 1] per signal, scaled into each signal's range.
fn message_and_fractions() -> impl Strategy<Value = (usize, Vec<f64>)> {
    (0..MESSAGES.len()).prop_flat_map(|i| {
        (
            Just(i),
            prop::collection::vec(0.0..=1.0f64, MESSAGES[i].signals.len()),
        )
    })
}

fn values_for(spec: &MessageSpec, fractions: &[f64]) -> Vec<f64> {
    spec.signals
        .iter()
        .zip(fractions)
        .map(|(s, f)| s.min + (s.max - s.min) * f)
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn decode_of_encode_is_identity_within_resolution((i, fractions) in message_and_fractions(), counter in 0u8..16) {
        let spec = &MESSAGES[i];
        let values = values_for(spec, &fractions);
        let message = codec::build(spec, |s| {
            let j = spec.signals.iter().position(|x| x.name == s.name).unwrap();
            (s.name != "Counter" && s.name != "Crc").then_some(values[j])
        }).unwrap();
        let frame: CanFrame = encode(&message, counter).unwrap();
        prop_assert_eq!(frame.raw_id(), u32::from(spec.id));
        let decoded = decode(&frame).unwrap();
        prop_assert_eq!(decoded.counter, counter);
        prop_assert_eq!(decoded.message.name(), spec.name);
        for ((s, got), want) in decoded.message.signals().zip(&values) {
            if s.name == "Counter" || s.name == "Crc" { continue; }
            prop_assert!((got - want).abs() <= s.factor / 2.0 + 1e-9, "{}.{}: {} vs {}", spec.name, s.name, got, want);
        }
    }

    #[test]
    fn any_frame_decodes_to_a_message_or_a_typed_error(id in 0u32..0x2000_0000, extended: bool, data in prop::collection::vec(any::<u8>(), 0..=8)) {
        let frame = if extended {
            CanFrame::new(ExtendedId::new(id).unwrap(), &data).unwrap()
        } else {
            CanFrame::new(StandardId::new((id & 0x7FF) as u16).unwrap(), &data).unwrap()
        };
        let _ = decode(&frame);
    }

    #[test]
    fn every_sealed_8_byte_payload_under_a_dbc_id_decodes(i in 0..MESSAGES.len(), mut data: [u8; 8], counter in 0u8..16) {
        let id = MESSAGES[i].id;
        e2e::seal(id, &mut data, counter);
        let frame = CanFrame::standard(id, &data).unwrap();
        let decoded = decode(&frame).unwrap();
        prop_assert_eq!(decoded.message.raw(), &data);
    }

    #[test]
    fn a_corrupted_byte_is_rejected(i in 0..MESSAGES.len(), mut data: [u8; 8], byte in 0usize..8, flip in 1u8..=255) {
        let id = MESSAGES[i].id;
        e2e::seal(id, &mut data, 3);
        data[byte] ^= flip;
        let frame = CanFrame::standard(id, &data).unwrap();
        let crc_rejected = matches!(decode(&frame), Err(DecodeError::Crc { .. }));
        prop_assert!(crc_rejected);
    }
}

#[test]
fn typed_constructor_getters_and_catalog_agree() {
    let m = ServoCommand::new(7.5, 15.0, 2.0, 0, 0).unwrap();
    let frame: CanFrame = encode(&Messages::ServoCommand(m), 9).unwrap();
    let Messages::ServoCommand(back) = decode(&frame).unwrap().message else {
        panic!("wrong message")
    };
    assert!((back.target_stroke_mm() - 7.5).abs() <= 0.001);
    assert!((back.speed_limit_mm_s() - 15.0).abs() <= 0.01);
    let generic = Messages::ServoCommand(back);
    assert!(
        (generic.signal("TargetStroke_mm").unwrap() - f64::from(back.target_stroke_mm())).abs()
            < 1e-6
    );
    assert_eq!(generic.signal("Counter"), Some(9.0));
}

#[test]
fn out_of_range_values_are_refused() {
    assert!(
        ServoCommand::new(25.0, 15.0, 2.0, 0, 0).is_err(),
        "25 mm is past the 20 mm DBC range"
    );
    let spec = can_protocol::catalog::message_by_name("GearCommand").unwrap();
    let err = codec::build(spec, |s| (s.name == "TargetAngle_deg").then_some(120.0)).unwrap_err();
    assert_eq!(err.signal, "TargetAngle_deg");
}

#[test]
fn malformed_frames_get_the_right_error() {
    let spec = &MESSAGES[0];
    let mut data = [0u8; 8];
    e2e::seal(spec.id, &mut data, 0);
    assert_eq!(
        decode(&CanFrame::standard(spec.id, &data[..7]).unwrap()).err(),
        Some(DecodeError::Length {
            id: spec.id,
            dlc: 7
        })
    );
    assert_eq!(
        decode(&CanFrame::standard(0x7FF, &data).unwrap()).err(),
        Some(DecodeError::UnknownId(0x7FF))
    );
    let remote = CanFrame::new_remote(StandardId::new(spec.id).unwrap(), 8).unwrap();
    assert_eq!(
        decode(&remote).err(),
        Some(DecodeError::RemoteFrame(spec.id))
    );
    let ext = CanFrame::new(ExtendedId::new(0x1234_5678).unwrap(), &data).unwrap();
    assert_eq!(
        decode(&ext).err(),
        Some(DecodeError::ExtendedId(0x1234_5678))
    );
}

#[test]
fn a_replayed_frame_is_stale() {
    let m = ServoCommand::new(1.0, 1.0, 1.0, 0, 0).unwrap();
    let mut fresh = Freshness::default();
    let f1: CanFrame = encode(&Messages::ServoCommand(m), 4).unwrap();
    let f2: CanFrame = encode(&Messages::ServoCommand(m), 5).unwrap();
    assert_eq!(fresh.observe(decode(&f1).unwrap().counter), Sequence::First);
    assert_eq!(
        fresh.observe(decode(&f2).unwrap().counter),
        Sequence::Fresh { lost: 0 }
    );
    assert_eq!(
        fresh.observe(decode(&f2).unwrap().counter),
        Sequence::Repeated,
        "replaying the last frame"
    );
    assert!(!Sequence::Repeated.is_fresh());
}
