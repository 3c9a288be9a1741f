//! Protobuf messages for the high-rate MCAP channels (`/can/raw`, `/can/<Message>`,
//! `/joints`, `/grasp`, `/tf`), with their schemas as `FileDescriptorSet`s, as Foxglove and the MCAP
//! libraries expect (`message_encoding: protobuf`, `schema encoding: protobuf`, schema
//! name = the full message name).
//!
//! Binary messages keep the recorder beside a run that is ~1000× faster than real time:
//! a frame is a few dozen bytes copied, not a JSON text with formatted floats. The
//! `foxglove.*` messages use Foxglove's own field numbers, so the 3D panel recognises
//! them by name; the `effector.*` ones are this project's. The low-rate channels
//! (`/scene`, `/verdicts`, `/log`) stay JSON.

use can_protocol::catalog::MessageSpec;
use can_protocol::messages::Messages;
use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

/// `google.protobuf.Timestamp`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Timestamp {
    /// Whole seconds.
    #[prost(int64, tag = "1")]
    pub seconds: i64,
    /// Nanoseconds, 0..1e9.
    #[prost(int32, tag = "2")]
    pub nanos: i32,
}

impl Timestamp {
    /// From ns since the epoch of the recording.
    pub fn from_ns(t_ns: u64) -> Self {
        Self {
            seconds: (t_ns / 1_000_000_000) as i64,
            nanos: (t_ns % 1_000_000_000) as i32,
        }
    }
}

/// `effector.CanFrame` on `/can/raw`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct CanFrame {
    /// When the harness sent or received it.
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    /// 11- or 29-bit identifier.
    #[prost(uint32, tag = "2")]
    pub id: u32,
    /// 29-bit identifier.
    #[prost(bool, tag = "3")]
    pub extended: bool,
    /// Remote frame.
    #[prost(bool, tag = "4")]
    pub remote: bool,
    /// Data length code.
    #[prost(uint32, tag = "5")]
    pub dlc: u32,
    /// Payload.
    #[prost(bytes = "vec", tag = "6")]
    pub data: Vec<u8>,
    /// `tx` (sent by the harness) or `rx` (received by it).
    #[prost(string, tag = "7")]
    pub dir: String,
    /// DBC message name if it decoded, else empty.
    #[prost(string, tag = "8")]
    pub name: String,
    /// Why it did not decode, else empty.
    #[prost(string, tag = "9")]
    pub error: String,
}

/// One finger's joint angles in `effector.Joints`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct FingerJoints {
    /// θ1, deg.
    #[prost(double, tag = "1")]
    pub theta1_deg: f64,
    /// θ2, deg.
    #[prost(double, tag = "2")]
    pub theta2_deg: f64,
    /// θ3, deg.
    #[prost(double, tag = "3")]
    pub theta3_deg: f64,
}

/// `effector.Joints` on `/joints`: the pose as plain numbers for the Plot panel.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Joints {
    /// When.
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    /// Middle finger.
    #[prost(message, optional, tag = "2")]
    pub middle: Option<FingerJoints>,
    /// Left finger.
    #[prost(message, optional, tag = "3")]
    pub left: Option<FingerJoints>,
    /// Right finger.
    #[prost(message, optional, tag = "4")]
    pub right: Option<FingerJoints>,
    /// Servo stroke, mm.
    #[prost(double, tag = "5")]
    pub stroke_mm: f64,
    /// Stage depth, mm.
    #[prost(double, tag = "6")]
    pub depth_mm: f64,
    /// Gear angle γ, deg.
    #[prost(double, tag = "7")]
    pub gear_deg: f64,
}

/// `effector.Grasp` on `/grasp`: the viscera and the contact forces (the twin's ground
/// truth) for the Plot panel.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Grasp {
    /// When.
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    /// Total grip force on the viscera, N.
    #[prost(double, tag = "2")]
    pub grip_n: f64,
    /// Middle finger's normal force on the viscera, N.
    #[prost(double, tag = "3")]
    pub middle_n: f64,
    /// Left finger's, N.
    #[prost(double, tag = "4")]
    pub left_n: f64,
    /// Right finger's, N.
    #[prost(double, tag = "5")]
    pub right_n: f64,
    /// Carcass depth of the viscera's top, mm (negative: out).
    #[prost(double, tag = "6")]
    pub viscera_depth_mm: f64,
    /// Axial distance the hand moved against the held viscera, mm.
    #[prost(double, tag = "7")]
    pub slip_mm: f64,
    /// The viscera are held.
    #[prost(bool, tag = "8")]
    pub held: bool,
}

/// `foxglove.Vector3`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Vector3 {
    /// x.
    #[prost(double, tag = "1")]
    pub x: f64,
    /// y.
    #[prost(double, tag = "2")]
    pub y: f64,
    /// z.
    #[prost(double, tag = "3")]
    pub z: f64,
}

/// `foxglove.Quaternion`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Quaternion {
    /// x.
    #[prost(double, tag = "1")]
    pub x: f64,
    /// y.
    #[prost(double, tag = "2")]
    pub y: f64,
    /// z.
    #[prost(double, tag = "3")]
    pub z: f64,
    /// w.
    #[prost(double, tag = "4")]
    pub w: f64,
}

/// `foxglove.FrameTransform`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FrameTransform {
    /// When.
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    /// Parent frame.
    #[prost(string, tag = "2")]
    pub parent_frame_id: String,
    /// Child frame.
    #[prost(string, tag = "3")]
    pub child_frame_id: String,
    /// Child origin in the parent frame, m.
    #[prost(message, optional, tag = "4")]
    pub translation: Option<Vector3>,
    /// Child orientation in the parent frame.
    #[prost(message, optional, tag = "5")]
    pub rotation: Option<Quaternion>,
}

/// `foxglove.FrameTransforms` on `/tf`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FrameTransforms {
    /// The transforms.
    #[prost(message, repeated, tag = "1")]
    pub transforms: Vec<FrameTransform>,
}

fn put_bytes(buf: &mut Vec<u8>, tag: u32, bytes: &[u8]) {
    if !bytes.is_empty() {
        prost::encoding::encode_key(tag, prost::encoding::WireType::LengthDelimited, buf);
        prost::encoding::encode_varint(bytes.len() as u64, buf);
        buf.extend_from_slice(bytes);
    }
}

fn put_varint(buf: &mut Vec<u8>, tag: u32, v: u64) {
    if v != 0 {
        prost::encoding::encode_key(tag, prost::encoding::WireType::Varint, buf);
        prost::encoding::encode_varint(v, buf);
    }
}

/// Appends a [`CanFrame`] encoded from borrowed parts to `buf`, without the
/// allocations of building one: the same bytes as `CanFrame { … }.encode(buf)` (tested).
pub fn encode_can_frame(
    buf: &mut Vec<u8>,
    t_ns: u64,
    frame: &can_protocol::CanFrame,
    dir: &str,
    name: &str,
    error: &str,
) {
    use embedded_can::Frame as _;
    prost::encoding::message::encode(1, &Timestamp::from_ns(t_ns), buf);
    put_varint(buf, 2, u64::from(frame.raw_id()));
    put_varint(buf, 3, u64::from(frame.is_extended()));
    put_varint(buf, 4, u64::from(frame.is_remote_frame()));
    put_varint(buf, 5, frame.dlc() as u64);
    put_bytes(buf, 6, frame.data());
    put_bytes(buf, 7, dir.as_bytes());
    put_bytes(buf, 8, name.as_bytes());
    put_bytes(buf, 9, error.as_bytes());
}

/// Field number of the first signal in an `effector.<Message>`; 1 is the timestamp, 2 the
/// direction.
const FIRST_SIGNAL_TAG: u32 = 3;

/// Encodes the physical signal values of a decoded frame as `effector.<Message>` (see
/// [`decoded_schema`]) to `buf`. Every signal is written, zeros too.
pub fn encode_decoded(buf: &mut Vec<u8>, t_ns: u64, dir: &str, message: &Messages) {
    prost::encoding::message::encode(1, &Timestamp::from_ns(t_ns), buf);
    put_bytes(buf, 2, dir.as_bytes());
    for (tag, (_, value)) in (FIRST_SIGNAL_TAG..).zip(message.signals()) {
        prost::encoding::double::encode(tag, &value, buf);
    }
}

fn field(name: &str, number: u32, kind: Type, type_name: Option<&str>) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number as i32),
        label: Some(Label::Optional as i32),
        r#type: Some(kind as i32),
        type_name: type_name.map(Into::into),
        ..Default::default()
    }
}

fn repeated(mut f: FieldDescriptorProto) -> FieldDescriptorProto {
    f.label = Some(Label::Repeated as i32);
    f
}

fn message(name: &str, fields: Vec<FieldDescriptorProto>) -> DescriptorProto {
    DescriptorProto {
        name: Some(name.into()),
        field: fields,
        ..Default::default()
    }
}

fn file(
    name: &str,
    package: &str,
    dependency: &[&str],
    message_type: Vec<DescriptorProto>,
) -> FileDescriptorProto {
    FileDescriptorProto {
        name: Some(name.into()),
        package: Some(package.into()),
        dependency: dependency.iter().map(|d| (*d).into()).collect(),
        message_type,
        syntax: Some("proto3".into()),
        ..Default::default()
    }
}

const TIMESTAMP_FILE: &str = "google/protobuf/timestamp.proto";
const TIMESTAMP: &str = ".google.protobuf.Timestamp";

fn timestamp_file() -> FileDescriptorProto {
    file(
        TIMESTAMP_FILE,
        "google.protobuf",
        &[],
        vec![message(
            "Timestamp",
            vec![
                field("seconds", 1, Type::Int64, None),
                field("nanos", 2, Type::Int32, None),
            ],
        )],
    )
}

/// The schema bytes of one `.proto` file's messages (which may use timestamps): the
/// file and `google/protobuf/timestamp.proto`, as a `FileDescriptorSet`.
fn schema(name: &str, package: &str, message_type: Vec<DescriptorProto>) -> Vec<u8> {
    let files = vec![
        timestamp_file(),
        file(name, package, &[TIMESTAMP_FILE], message_type),
    ];
    FileDescriptorSet { file: files }.encode_to_vec()
}

/// Schema of `effector.CanFrame`.
pub fn can_frame_schema() -> Vec<u8> {
    let m = message(
        "CanFrame",
        vec![
            field("timestamp", 1, Type::Message, Some(TIMESTAMP)),
            field("id", 2, Type::Uint32, None),
            field("extended", 3, Type::Bool, None),
            field("remote", 4, Type::Bool, None),
            field("dlc", 5, Type::Uint32, None),
            field("data", 6, Type::Bytes, None),
            field("dir", 7, Type::String, None),
            field("name", 8, Type::String, None),
            field("error", 9, Type::String, None),
        ],
    );
    schema("effector/CanFrame.proto", "effector", vec![m])
}

/// Schema of `effector.Joints`.
pub fn joints_schema() -> Vec<u8> {
    let finger = message(
        "FingerJoints",
        vec![
            field("theta1_deg", 1, Type::Double, None),
            field("theta2_deg", 2, Type::Double, None),
            field("theta3_deg", 3, Type::Double, None),
        ],
    );
    let joints = message(
        "Joints",
        vec![
            field("timestamp", 1, Type::Message, Some(TIMESTAMP)),
            field("middle", 2, Type::Message, Some(".effector.FingerJoints")),
            field("left", 3, Type::Message, Some(".effector.FingerJoints")),
            field("right", 4, Type::Message, Some(".effector.FingerJoints")),
            field("stroke_mm", 5, Type::Double, None),
            field("depth_mm", 6, Type::Double, None),
            field("gear_deg", 7, Type::Double, None),
        ],
    );
    schema("effector/Joints.proto", "effector", vec![finger, joints])
}

/// Schema of `effector.Grasp`.
pub fn grasp_schema() -> Vec<u8> {
    let grasp = message(
        "Grasp",
        vec![
            field("timestamp", 1, Type::Message, Some(TIMESTAMP)),
            field("grip_n", 2, Type::Double, None),
            field("middle_n", 3, Type::Double, None),
            field("left_n", 4, Type::Double, None),
            field("right_n", 5, Type::Double, None),
            field("viscera_depth_mm", 6, Type::Double, None),
            field("slip_mm", 7, Type::Double, None),
            field("held", 8, Type::Bool, None),
        ],
    );
    schema("effector/Grasp.proto", "effector", vec![grasp])
}

/// Schema of `foxglove.FrameTransforms` (Foxglove's field numbers).
pub fn frame_transforms_schema() -> Vec<u8> {
    let xyz = |name: &str, w: bool| {
        let mut f = vec![
            field("x", 1, Type::Double, None),
            field("y", 2, Type::Double, None),
            field("z", 3, Type::Double, None),
        ];
        if w {
            f.push(field("w", 4, Type::Double, None));
        }
        message(name, f)
    };
    let transform = message(
        "FrameTransform",
        vec![
            field("timestamp", 1, Type::Message, Some(TIMESTAMP)),
            field("parent_frame_id", 2, Type::String, None),
            field("child_frame_id", 3, Type::String, None),
            field("translation", 4, Type::Message, Some(".foxglove.Vector3")),
            field("rotation", 5, Type::Message, Some(".foxglove.Quaternion")),
        ],
    );
    let transforms = message(
        "FrameTransforms",
        vec![repeated(field(
            "transforms",
            1,
            Type::Message,
            Some(".foxglove.FrameTransform"),
        ))],
    );
    schema(
        "foxglove/FrameTransforms.proto",
        "foxglove",
        vec![
            xyz("Vector3", false),
            xyz("Quaternion", true),
            transform,
            transforms,
        ],
    )
}

/// Schema of `effector.<Message>` for one DBC message: the timestamp, the direction and
/// one `double` per DBC signal (its physical value), named as in the DBC.
pub fn decoded_schema(spec: &MessageSpec) -> Vec<u8> {
    let mut fields = vec![
        field("timestamp", 1, Type::Message, Some(TIMESTAMP)),
        field("dir", 2, Type::String, None),
    ];
    for (tag, s) in (FIRST_SIGNAL_TAG..).zip(spec.signals) {
        fields.push(field(s.name, tag, Type::Double, None));
    }
    schema(
        &format!("effector/{}.proto", spec.name),
        "effector",
        vec![message(spec.name, fields)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use can_protocol::catalog::message_by_name;
    use can_protocol::codec::build;

    #[test]
    fn borrowed_can_frames_encode_as_the_struct_does() {
        use embedded_can::{ExtendedId, Frame as _, StandardId};
        let frames = [
            can_protocol::CanFrame::standard(0x210, &[1, 2, 3, 0, 5, 6, 7, 8]).unwrap(),
            can_protocol::CanFrame::standard(0x000, &[]).unwrap(),
            can_protocol::CanFrame::new(ExtendedId::new(0x18DA_F110).unwrap(), &[9; 3]).unwrap(),
            can_protocol::CanFrame::new_remote(StandardId::new(0x7FF).unwrap(), 4).unwrap(),
        ];
        for (i, f) in frames.iter().enumerate() {
            let (dir, name, error) = if i % 2 == 0 {
                ("tx", "ServoStatus", "")
            } else {
                ("rx", "", "unknown ID")
            };
            let t_ns = 1_000_000_007 * i as u64;
            let mut ours = Vec::new();
            encode_can_frame(&mut ours, t_ns, f, dir, name, error);
            let built = CanFrame {
                timestamp: Some(Timestamp::from_ns(t_ns)),
                id: f.raw_id(),
                extended: f.is_extended(),
                remote: f.is_remote_frame(),
                dlc: f.dlc() as u32,
                data: f.data().to_vec(),
                dir: dir.into(),
                name: name.into(),
                error: error.into(),
            };
            assert_eq!(ours, built.encode_to_vec(), "frame {i}");
            assert_eq!(CanFrame::decode(ours.as_slice()).unwrap(), built);
        }
    }

    /// The decoded encoding read back field by field with prost's decoder, by the tags
    /// the schema gives each signal.
    #[test]
    fn decoded_frames_carry_every_signal_under_its_schema_tag() {
        let spec = message_by_name("ServoStatus").unwrap();
        let m = build(spec, |s| (s.name == "Stroke_mm").then_some(7.5)).unwrap();
        let mut buf = Vec::new();
        encode_decoded(&mut buf, 1_500_000_123, "rx", &m);
        let schema = FileDescriptorSet::decode(decoded_schema(spec).as_slice()).unwrap();
        let msg = &schema.file[1].message_type[0];
        assert_eq!(msg.name(), "ServoStatus");
        let stroke_tag = msg
            .field
            .iter()
            .find(|f| f.name() == "Stroke_mm")
            .unwrap()
            .number();
        let mut rest = buf.as_slice();
        let mut stroke = None;
        let mut n = 0;
        while !rest.is_empty() {
            let (tag, wire) = prost::encoding::decode_key(&mut rest).unwrap();
            let ctx = prost::encoding::DecodeContext::default();
            if tag as i32 == stroke_tag {
                let mut v = 0.0;
                prost::encoding::double::merge(wire, &mut v, &mut rest, ctx).unwrap();
                stroke = Some(v);
            } else {
                prost::encoding::skip_field(wire, tag, &mut rest, ctx).unwrap();
            }
            n += 1;
        }
        assert!((stroke.unwrap() - 7.5).abs() < 1e-9, "{stroke:?}");
        assert_eq!(n, 2 + spec.signals.len());
    }
}
