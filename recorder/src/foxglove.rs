//! The MCAP channels' messages: JSON (with JSON Schemas) for the low-rate `/scene`,
//! `/verdicts` and `/log`; the [`proto`] messages for `/tf` and `/joints`.
//!
//! Foxglove recognises its well-known schemas by name (`foxglove.FrameTransforms`,
//! `foxglove.SceneUpdate`, `foxglove.Log`) whatever the encoding, so these channels show
//! in the 3D and Log panels without setup. The JSON schemas below describe only the
//! fields this crate writes; Foxglove's units are metres and radians, so millimetres are
//! converted here, at the edge.

use serde::Serialize;
use serde_json::{Value, json};

use crate::{Pose, carcass, proto};

/// Names of the fingers, in the order of [`Pose`] arrays.
pub const FINGERS: [&str; 3] = ["middle", "left", "right"];
/// Names of the knuckle frames of a finger, in the order of [`Pose::knuckles_mm`].
pub const KNUCKLES: [&str; 4] = ["base", "joint2", "joint3", "tip"];
/// The fixed frame: vent plane at z = 0, the cavity at z > 0.
pub const CARCASS_FRAME: &str = "carcass";
/// The hand frame, in which [`Pose::knuckles_mm`] are given.
pub const HAND_FRAME: &str = "hand";

const MM: f64 = 1e-3;

fn time() -> Value {
    json!({"type": "object", "title": "time", "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}
fn xyz(title: &str) -> Value {
    json!({"title": title, "type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
}
fn quaternion() -> Value {
    json!({"title": "foxglove.Quaternion", "type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"},
        "z": {"type": "number"}, "w": {"type": "number"}}})
}
fn pose() -> Value {
    json!({"title": "foxglove.Pose", "type": "object", "properties": {
        "position": xyz("foxglove.Vector3"), "orientation": quaternion()}})
}
fn color() -> Value {
    json!({"title": "foxglove.Color", "type": "object", "properties": {
        "r": {"type": "number"}, "g": {"type": "number"},
        "b": {"type": "number"}, "a": {"type": "number"}}})
}
fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}
fn object(title: &str, description: &str, properties: Value) -> Value {
    json!({"title": title, "description": description, "type": "object",
           "properties": properties})
}

/// `foxglove.SceneUpdate` with the primitives used here: lines, spheres, cylinders, arrows.
pub fn scene_update_schema() -> Value {
    let line = object(
        "foxglove.LinePrimitive",
        "A primitive representing a series of points connected by lines",
        json!({
            "type": {"title": "foxglove.LineType", "oneOf": [
                {"title": "LINE_STRIP", "const": 0},
                {"title": "LINE_LOOP", "const": 1},
                {"title": "LINE_LIST", "const": 2}]},
            "pose": pose(),
            "thickness": {"type": "number"},
            "scale_invariant": {"type": "boolean"},
            "points": array(xyz("foxglove.Point3")),
            "color": color(),
        }),
    );
    let sphere = object(
        "foxglove.SpherePrimitive",
        "A primitive representing a sphere or ellipsoid",
        json!({"pose": pose(), "size": xyz("foxglove.Vector3"), "color": color()}),
    );
    let cylinder = object(
        "foxglove.CylinderPrimitive",
        "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        json!({"pose": pose(), "size": xyz("foxglove.Vector3"),
               "bottom_scale": {"type": "number"}, "top_scale": {"type": "number"},
               "color": color()}),
    );
    let arrow = object(
        "foxglove.ArrowPrimitive",
        "A primitive representing an arrow",
        json!({
            "pose": pose(),
            "shaft_length": {"type": "number"},
            "shaft_diameter": {"type": "number"},
            "head_length": {"type": "number"},
            "head_diameter": {"type": "number"},
            "color": color(),
        }),
    );
    let entity = object(
        "foxglove.SceneEntity",
        "A visual element in a 3D scene",
        json!({
            "timestamp": time(),
            "frame_id": {"type": "string"},
            "id": {"type": "string"},
            "lifetime": {"type": "object", "title": "duration", "properties": {
                "sec": {"type": "integer"},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}},
            "frame_locked": {"type": "boolean"},
            "lines": array(line),
            "spheres": array(sphere),
            "cylinders": array(cylinder),
            "arrows": array(arrow),
        }),
    );
    object(
        "foxglove.SceneUpdate",
        "An update to the entities displayed in a 3D scene",
        json!({"deletions": array(json!({"type": "object"})), "entities": array(entity)}),
    )
}

/// `foxglove.Log`, for the verdicts in the Log panel.
pub fn log_schema() -> Value {
    object(
        "foxglove.Log",
        "A log message",
        json!({
            "timestamp": time(),
            "level": {"title": "foxglove.LogLevel", "oneOf": [
                {"title": "UNKNOWN", "const": 0}, {"title": "DEBUG", "const": 1},
                {"title": "INFO", "const": 2}, {"title": "WARNING", "const": 3},
                {"title": "ERROR", "const": 4}, {"title": "FATAL", "const": 5}]},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0},
        }),
    )
}

/// `effector.Verdict` on `/verdicts`.
pub fn verdict_schema() -> Value {
    object(
        "effector.Verdict",
        "The outcome of one check of the scenario",
        json!({"timestamp": time(), "check": {"type": "string"},
               "passed": {"type": "boolean"}, "message": {"type": "string"}}),
    )
}

/// A Foxglove `time`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    pub fn from_ns(t_ns: u64) -> Self {
        Self {
            sec: t_ns / 1_000_000_000,
            nsec: (t_ns % 1_000_000_000) as u32,
        }
    }
}

/// `/joints`: the pose as plain numbers for the Plot panel.
pub fn joints(p: &Pose) -> proto::Joints {
    let finger = |[theta1_deg, theta2_deg, theta3_deg]: [f64; 3]| {
        Some(proto::FingerJoints {
            theta1_deg,
            theta2_deg,
            theta3_deg,
        })
    };
    proto::Joints {
        timestamp: Some(proto::Timestamp::from_ns(p.t_ns)),
        middle: finger(p.theta_deg[0]),
        left: finger(p.theta_deg[1]),
        right: finger(p.theta_deg[2]),
        stroke_mm: p.stroke_mm,
        depth_mm: p.depth_mm,
        gear_deg: p.gear_deg,
    }
}

/// `/grasp`: the grasp as plain numbers for the Plot panel.
pub fn grasp(p: &Pose, g: &crate::GraspPose) -> proto::Grasp {
    proto::Grasp {
        timestamp: Some(proto::Timestamp::from_ns(p.t_ns)),
        grip_n: g.grip_n,
        middle_n: g.contact_n[0],
        left_n: g.contact_n[1],
        right_n: g.contact_n[2],
        viscera_depth_mm: g.viscera_depth_mm,
        slip_mm: g.slip_mm,
        held: g.held,
    }
}

#[derive(Serialize)]
pub struct Verdict<'a> {
    pub timestamp: Time,
    pub check: &'a str,
    pub passed: bool,
    pub message: &'a str,
}

#[derive(Serialize)]
pub struct Log<'a> {
    pub timestamp: Time,
    pub level: u8,
    pub message: String,
    pub name: &'a str,
    pub file: &'a str,
    pub line: u32,
}

#[derive(Serialize, Clone, Copy)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

impl Xyz {
    fn mm(p: [f64; 3]) -> Self {
        Self {
            x: p[0] * MM,
            y: p[1] * MM,
            z: p[2] * MM,
        }
    }
}

#[derive(Serialize, Clone)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

const IDENTITY: Quat = Quat {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};

/// The rotation taking the unit axis `a` onto the direction `d` (any length; identity
/// for a zero vector).
fn onto(a: [f64; 3], d: [f64; 3]) -> Quat {
    let n = norm(d);
    if n == 0.0 {
        return IDENTITY;
    }
    let d = d.map(|c| c / n);
    // Half-way quaternion between a and d: (w, v) = (1 + a·d, a × d), normalised.
    let w = 1.0 + a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
    if w < 1e-12 {
        // d = −a: half a turn about an axis perpendicular to a (x, or y when a is x).
        let (x, y) = if a[0].abs() < 0.5 {
            (1.0, 0.0)
        } else {
            (0.0, 1.0)
        };
        return Quat {
            x,
            y,
            z: 0.0,
            w: 0.0,
        };
    }
    let v = [
        a[1] * d[2] - a[2] * d[1],
        a[2] * d[0] - a[0] * d[2],
        a[0] * d[1] - a[1] * d[0],
    ];
    let m = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + w * w).sqrt();
    Quat {
        x: v[0] / m,
        y: v[1] / m,
        z: v[2] / m,
        w: w / m,
    }
}

/// The rotation taking +z onto `d`: a knuckle frame's z axis along its link.
fn z_onto(d: [f64; 3]) -> Quat {
    onto([0.0, 0.0, 1.0], d)
}

/// The rotation taking +x onto `d`: a Foxglove arrow's direction.
fn x_onto(d: [f64; 3]) -> Quat {
    onto([1.0, 0.0, 0.0], d)
}

fn norm(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Length of link `k` (knuckle `k` to knuckle `k + 1`) of finger `f`, mm.
fn link_mm(p: &Pose, f: usize, k: usize) -> f64 {
    norm(sub(p.knuckles_mm[f][k + 1], p.knuckles_mm[f][k]))
}

/// `/tf`: the hand in the carcass frame at the stage depth, and one frame per knuckle in
/// the hand frame: at the knuckle, its z axis along the link to the next knuckle (the tip
/// frame keeps the distal link's direction). The fingers' shapes on `/scene` are fixed
/// in these frames, so the motion is all here.
pub fn frame_transforms(p: &Pose) -> proto::FrameTransforms {
    let timestamp = Some(proto::Timestamp::from_ns(p.t_ns));
    let vector = |p: [f64; 3]| {
        Some(proto::Vector3 {
            x: p[0] * MM,
            y: p[1] * MM,
            z: p[2] * MM,
        })
    };
    let mut transforms = Vec::with_capacity(1 + 12);
    transforms.push(proto::FrameTransform {
        timestamp,
        parent_frame_id: CARCASS_FRAME.into(),
        child_frame_id: HAND_FRAME.into(),
        translation: vector([0.0, 0.0, carcass::hand_z_mm(p.depth_mm)]),
        rotation: Some(IDENTITY.into()),
    });
    for (f, finger) in p.knuckles_mm.iter().enumerate() {
        for (k, &pos) in finger.iter().enumerate() {
            let link = k.min(2);
            transforms.push(proto::FrameTransform {
                timestamp,
                parent_frame_id: HAND_FRAME.into(),
                child_frame_id: FRAME_IDS[f][k].into(),
                translation: vector(pos),
                rotation: Some(z_onto(sub(finger[link + 1], finger[link])).into()),
            });
        }
    }
    proto::FrameTransforms { transforms }
}

impl From<Quat> for proto::Quaternion {
    fn from(q: Quat) -> Self {
        Self {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        }
    }
}

#[derive(Serialize, Clone)]
struct Rgba {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

/// Finger colours, shared with the plot: middle blue, left green, right red.
pub const FINGER_RGB: [(u8, u8, u8); 3] = [(31, 119, 180), (44, 160, 44), (214, 39, 40)];

fn rgba((r, g, b): (u8, u8, u8), a: f64) -> Rgba {
    Rgba {
        r: f64::from(r) / 255.0,
        g: f64::from(g) / 255.0,
        b: f64::from(b) / 255.0,
        a,
    }
}

#[derive(Serialize, Clone)]
struct FoxPose {
    position: Xyz,
    orientation: Quat,
}

fn at_mm(p: [f64; 3]) -> FoxPose {
    FoxPose {
        position: Xyz::mm(p),
        orientation: IDENTITY,
    }
}

#[derive(Serialize)]
struct Line {
    #[serde(rename = "type")]
    kind: u8,
    pose: FoxPose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Xyz>,
    color: Rgba,
}

#[derive(Serialize, Clone)]
struct Solid {
    pose: FoxPose,
    size: Xyz,
    color: Rgba,
}

#[derive(Serialize)]
struct Cylinder {
    pose: FoxPose,
    size: Xyz,
    bottom_scale: f64,
    top_scale: f64,
    color: Rgba,
}

#[derive(Serialize)]
struct Arrow {
    pose: FoxPose,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: Rgba,
}

#[derive(Serialize)]
struct Duration {
    sec: i64,
    nsec: u32,
}

#[derive(Serialize)]
struct Entity {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Duration,
    frame_locked: bool,
    lines: Vec<Line>,
    spheres: Vec<Solid>,
    cylinders: Vec<Cylinder>,
    arrows: Vec<Arrow>,
}

#[derive(Serialize)]
struct SceneUpdate {
    deletions: [(); 0],
    entities: Vec<Entity>,
}

const LINE_LIST: u8 = 2;
const LINE_LOOP: u8 = 1;
const FOREVER: Duration = Duration { sec: 0, nsec: 0 };

/// `/scene`: each finger link as a line along its knuckle frame's z axis with a sphere on
/// the knuckle (and one on the tip), locked to the `/tf` frames so that it needs no
/// update while the fingers move; the vent and the cavity; and the viscera and contacts
/// of [`grasp_entities`]. Link lengths are taken from `p`.
pub fn scene_update(p: &Pose) -> impl Serialize {
    let timestamp = Time::from_ns(p.t_ns);
    let d = carcass::JOINT_DRAW_DIAMETER_MM;
    let joint = Solid {
        pose: at_mm([0.0; 3]),
        size: Xyz::mm([d, d, d]),
        color: rgba((60, 60, 60), 1.0),
    };
    let mut entities = Vec::with_capacity(14);
    for (f, ids) in FRAME_IDS.iter().enumerate() {
        for (k, &id) in ids.iter().enumerate() {
            let lines = if k < 3 {
                vec![Line {
                    kind: LINE_LIST,
                    pose: at_mm([0.0; 3]),
                    thickness: carcass::FINGER_DRAW_WIDTH_MM * MM,
                    scale_invariant: false,
                    points: vec![Xyz::mm([0.0; 3]), Xyz::mm([0.0, 0.0, link_mm(p, f, k)])],
                    color: rgba(FINGER_RGB[f], 1.0),
                }]
            } else {
                Vec::new()
            };
            entities.push(Entity {
                timestamp,
                frame_id: id,
                id,
                lifetime: FOREVER,
                frame_locked: true,
                lines,
                spheres: vec![joint.clone()],
                cylinders: Vec::new(),
                arrows: Vec::new(),
            });
        }
    }
    entities.push(carcass_entity(timestamp));
    entities.extend(grasp_entities(p));
    SceneUpdate {
        deletions: [],
        entities,
    }
}

/// `/scene` between two full updates when the grasp is known: only what moves by itself,
/// the viscera and the contact arrows ([`grasp_entities`]), replacing the ones before by
/// their ids.
pub fn grasp_update(p: &Pose) -> impl Serialize {
    SceneUpdate {
        deletions: [],
        entities: grasp_entities(p),
    }
}

/// The knuckle frames, `finger/knuckle` ([`FINGERS`] × [`KNUCKLES`]): `/tf` child frames and
/// the `/scene` entities locked to them.
const FRAME_IDS: [[&str; 4]; 3] = [
    [
        "middle/base",
        "middle/joint2",
        "middle/joint3",
        "middle/tip",
    ],
    ["left/base", "left/joint2", "left/joint3", "left/tip"],
    ["right/base", "right/joint2", "right/joint3", "right/tip"],
];

fn carcass_entity(timestamp: Time) -> Entity {
    use carcass::*;
    let r = VENT_WIDTH_MM / 2.0;
    let vent = Line {
        kind: LINE_LOOP,
        pose: at_mm([0.0; 3]),
        thickness: 2.0 * MM,
        scale_invariant: false,
        points: (0..48)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::TAU / 48.0;
                Xyz::mm([r * a.cos(), r * a.sin(), 0.0])
            })
            .collect(),
        color: rgba((230, 120, 0), 1.0),
    };
    let cavity_len = VENT_TO_VISCERA_TOP_MM + 2.0 * VISCERA_SEMI_AXES_MM[2];
    let cavity = Cylinder {
        pose: at_mm([0.0, 0.0, cavity_len / 2.0]),
        size: Xyz::mm([CAVITY_WIDTH_MM, CAVITY_WIDTH_MM, cavity_len]),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: rgba((240, 200, 170), 0.15),
    };
    Entity {
        timestamp,
        frame_id: CARCASS_FRAME,
        id: "carcass",
        lifetime: FOREVER,
        frame_locked: false,
        lines: vec![vent],
        spheres: Vec::new(),
        cylinders: vec![cavity],
        arrows: Vec::new(),
    }
}

/// The viscera's colour: untouched, touched but not held, held.
const VISCERA_RGB: (u8, u8, u8) = (150, 40, 60);
const TOUCHED_RGB: (u8, u8, u8) = (240, 170, 0);
const HELD_RGB: (u8, u8, u8) = (40, 170, 70);

/// The viscera (entity `viscera`, carcass frame): where the grasp puts them, coloured by
/// grip state — at rest and neutral without a grasp; and with one, the contact forces
/// (entity `contacts`, hand frame, locked to `/tf` as the links are): one arrow per
/// knuckle in contact ([`carcass::arrow`]), in its finger's colour.
fn grasp_entities(p: &Pose) -> Vec<Entity> {
    let timestamp = Time::from_ns(p.t_ns);
    let g = p.grasp.as_ref();
    let depth = g.map_or(carcass::VENT_TO_VISCERA_TOP_MM, |g| g.viscera_depth_mm);
    let rgb = match g {
        Some(g) if g.held => HELD_RGB,
        Some(g) if g.grip_n > 0.0 => TOUCHED_RGB,
        _ => VISCERA_RGB,
    };
    let [ax, ay, az] = carcass::VISCERA_SEMI_AXES_MM;
    let viscera = Entity {
        timestamp,
        frame_id: CARCASS_FRAME,
        id: "viscera",
        lifetime: FOREVER,
        frame_locked: false,
        lines: Vec::new(),
        // A depth that is not a number is not drawn (JSON has no NaN).
        spheres: depth
            .is_finite()
            .then(|| Solid {
                pose: at_mm(carcass::viscera_center_mm(depth)),
                size: Xyz::mm([2.0 * ax, 2.0 * ay, 2.0 * az]),
                color: rgba(rgb, 0.45),
            })
            .into_iter()
            .collect(),
        cylinders: Vec::new(),
        arrows: Vec::new(),
    };
    let Some(g) = g else {
        return vec![viscera];
    };
    let mut arrows = Vec::new();
    for (f, knuckles) in g.contacts.iter().enumerate() {
        for c in knuckles {
            let Some(a) = carcass::arrow(c.force_n) else {
                continue;
            };
            arrows.push(Arrow {
                pose: FoxPose {
                    position: Xyz::mm(c.point_mm),
                    orientation: x_onto(c.force_n),
                },
                shaft_length: a.shaft_mm * MM,
                shaft_diameter: carcass::ARROW_SHAFT_DIAMETER_MM * MM,
                head_length: a.head_mm * MM,
                head_diameter: carcass::ARROW_HEAD_DIAMETER_MM * MM,
                color: rgba(FINGER_RGB[f], 1.0),
            });
        }
    }
    let contacts = Entity {
        timestamp,
        frame_id: HAND_FRAME,
        id: "contacts",
        lifetime: FOREVER,
        frame_locked: true,
        lines: Vec::new(),
        spheres: Vec::new(),
        cylinders: Vec::new(),
        arrows,
    };
    vec![viscera, contacts]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotates `v` by the unit quaternion `q` (v' = q v q*), computed independently.
    fn rotate(q: &Quat, v: [f64; 3]) -> [f64; 3] {
        let (w, u) = (q.w, [q.x, q.y, q.z]);
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let t = cross(u, v).map(|c| 2.0 * c);
        let ut = cross(u, t);
        [0, 1, 2].map(|i| v[i] + w * t[i] + ut[i])
    }

    #[test]
    fn link_frames_point_z_along_the_link() {
        for d in [
            [0.0, 0.0, 5.0],
            [0.0, 0.0, -2.0],
            [3.0, 0.0, 0.0],
            [1.0, -2.0, 0.5],
            [-0.2, 0.1, -7.0],
        ] {
            let q = z_onto(d);
            let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
            assert!((norm - 1.0).abs() < 1e-12, "{d:?}");
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let z = rotate(&q, [0.0, 0.0, 1.0]);
            for i in 0..3 {
                assert!((z[i] - d[i] / n).abs() < 1e-12, "{d:?} → {z:?}");
            }
        }
    }

    #[test]
    fn frame_ids_name_finger_and_knuckle() {
        for (f, ids) in FRAME_IDS.iter().enumerate() {
            for (k, id) in ids.iter().enumerate() {
                assert_eq!(*id, format!("{}/{}", FINGERS[f], KNUCKLES[k]));
            }
        }
    }
}
