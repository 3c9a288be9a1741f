//! Knuckle capsules and clearances, for simulated and for measured angles.
//!
//! Each finger is three capsules around its D-H segments: base (frame 0 → joint 2),
//! middle (joint 2 → joint 3), distal (joint 3 → tip), radii from
//! [`KnuckleConfig`](super::config::KnuckleConfig). Capsule–capsule clearance is the exact
//! segment–segment distance minus both radii (no iterative solver on the hot path).
//!
//! # Intended tip contact vs interference
//! Closing the hand is meant to bring the three tips together. A distal–distal contact
//! whose closest points both lie within `tip_zone_mm` of the two tips is *tip contact*:
//! it is reported in [`Clearances::tip_gap_mm`] and becomes interference only once the
//! penetration exceeds `tip_penetration_max_mm` (the tips would have to pass through each
//! other). Every other overlap between knuckles of different fingers is interference.
//!
//! # Carcass
//! Carcass frame: z along the insertion axis, the vent plane at z = 0, the cavity at
//! z > 0. A hand-frame point is at carcass z = z_hand + depth − `vent_z_at_zero_depth_mm`.
//! The vent is a round opening of the configured width on the axis; the cavity a
//! cylinder of the configured width. For the vent, the clearance is taken where each
//! segment axis crosses the vent plane (the capsule's rounded end is not counted); for
//! the cavity, the farthest point of the segment's inserted part (radial distance is
//! convex along a segment, so an end of the clipped part is the farthest).

use super::config::TwinConfig;
use super::kinematics::HandKinematics;
use nalgebra::Vector3;
use serde::Serialize;

/// Closest points of segments `p1–q1` and `p2–q2`: (distance, s, t) with the points at
/// `p1 + s·(q1−p1)` and `p2 + t·(q2−p2)`, s, t ∈ [0, 1]. Exact up to round-off;
/// degenerate (zero-length) segments are handled.
pub fn segment_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> (f64, f64, f64) {
    let a = |v: &Vector3<f64>| [v.x, v.y, v.z];
    segment_distance_array(&a(p1), &a(q1), &a(p2), &a(q2))
}

#[inline(always)]
pub(crate) fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub(crate) fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub(crate) fn lerp(a: &[f64; 3], b: &[f64; 3], t: f64) -> [f64; 3] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// Midpoint and half length of a segment.
fn mid_half(a: &[f64; 3], b: &[f64; 3]) -> ([f64; 3], f64) {
    let d = sub(b, a);
    (
        [a[0] + 0.5 * d[0], a[1] + 0.5 * d[1], a[2] + 0.5 * d[2]],
        0.5 * dot(&d, &d).sqrt(),
    )
}

/// [`segment_distance`] on plain arrays (Ericson, *Real-Time Collision Detection* §5.1.9):
/// the hot path of [`HandGeometry::clearances`].
pub fn segment_distance_array(
    p1: &[f64; 3],
    q1: &[f64; 3],
    p2: &[f64; 3],
    q2: &[f64; 3],
) -> (f64, f64, f64) {
    const EPS: f64 = 1e-18;
    let d1 = sub(q1, p1);
    let d2 = sub(q2, p2);
    let r = sub(p1, p2);
    let a = dot(&d1, &d1);
    let e = dot(&d2, &d2);
    let f = dot(&d2, &r);
    let (s, t);
    if a <= EPS && e <= EPS {
        s = 0.0;
        t = 0.0;
    } else if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = dot(&d1, &r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = dot(&d1, &d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let g = sub(&lerp(p1, q1, s), &lerp(p2, q2, t));
    (dot(&g, &g).sqrt(), s, t)
}

/// A capsule: a segment with a radius, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// One end of the axis.
    pub a: Vector3<f64>,
    /// The other end.
    pub b: Vector3<f64>,
    /// Radius.
    pub radius_mm: f64,
}

impl Capsule {
    /// Surface-to-surface clearance (negative = overlap depth).
    pub fn clearance_mm(&self, other: &Capsule) -> f64 {
        segment_distance(&self.a, &self.b, &other.a, &other.b).0 - self.radius_mm - other.radius_mm
    }
}

/// Knuckle names, in chain order.
pub const KNUCKLES: [&str; 3] = ["base", "middle", "distal"];

/// What the hand clears, at one pose and depth. All in mm; negative = overlap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clearances {
    /// Smallest clearance between knuckles of different fingers, intended tip contact
    /// excluded.
    pub finger_finger_mm: f64,
    /// The finger indices of that pair.
    pub finger_pair: [usize; 2],
    /// The knuckle indices (0 base, 1 middle, 2 distal) of that pair.
    pub knuckle_pair: [usize; 2],
    /// Smallest tip-to-tip clearance (distance of the tip points minus two distal radii).
    pub tip_gap_mm: f64,
    /// Deepest tip-contact penetration found among distal pairs classified as tip contact
    /// (0 when none overlap).
    pub tip_penetration_mm: f64,
    /// Clearance to the vent rim where the hand crosses the vent plane; `None` when no
    /// part of the hand is in the vent plane.
    pub vent_mm: Option<f64>,
    /// Clearance to the cavity wall of the inserted part; `None` before insertion.
    pub cavity_mm: Option<f64>,
    /// True when knuckles of different fingers interfere (see module docs).
    pub interference: bool,
}

/// Precomputed hand geometry for repeated clearance queries.
#[derive(Debug, Clone, PartialEq)]
pub struct HandGeometry {
    kin: HandKinematics,
    radii_mm: [f64; 3],
    l3_mm: f64,
    tip_zone_mm: f64,
    tip_penetration_max_mm: f64,
    vent_radius_mm: f64,
    cavity_radius_mm: f64,
    vent_z0_mm: f64,
    /// Base–base clearance per finger pair: the chassis never move.
    base_base_mm: [f64; 3],
}

const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

impl HandGeometry {
    /// From the configuration.
    pub fn new(cfg: &TwinConfig) -> Self {
        let k = &cfg.knuckles;
        let kin = HandKinematics::new(cfg);
        let pts = kin.chain_points_hand_array_mm(&[[0.0, 90.0, 0.0]; 3]);
        let base_base_mm = PAIRS.map(|(i, j)| {
            segment_distance_array(&pts[i][0], &pts[i][1], &pts[j][0], &pts[j][1]).0
                - 2.0 * k.base_radius_mm
        });
        Self {
            kin,
            base_base_mm,
            radii_mm: [k.base_radius_mm, k.middle_radius_mm, k.distal_radius_mm],
            l3_mm: cfg.finger.l3_mm,
            tip_zone_mm: k.tip_zone_mm,
            tip_penetration_max_mm: k.tip_penetration_max_mm,
            vent_radius_mm: cfg.carcass.vent_width_mm / 2.0,
            cavity_radius_mm: cfg.carcass.cavity_width_mm / 2.0,
            vent_z0_mm: cfg.carcass.vent_z_at_zero_depth_mm,
        }
    }

    /// The hand kinematics this geometry uses.
    pub fn kinematics(&self) -> &HandKinematics {
        &self.kin
    }

    /// The nine capsules in the hand frame, `[finger][knuckle]`.
    pub fn capsules(&self, fingers_theta_deg: &[[f64; 3]; 3]) -> [[Capsule; 3]; 3] {
        let pts = self.kin.chain_points_hand_mm(fingers_theta_deg);
        core::array::from_fn(|f| {
            core::array::from_fn(|k| Capsule {
                a: pts[f][k],
                b: pts[f][k + 1],
                radius_mm: self.radii_mm[k],
            })
        })
    }

    /// All clearances at a pose (per-finger θ1, θ2, θ3 in D-H degrees) and stage depth.
    pub fn clearances(&self, fingers_theta_deg: &[[f64; 3]; 3], depth_mm: f64) -> Clearances {
        let pts = self.kin.chain_points_hand_array_mm(fingers_theta_deg);
        let (mut out, _) = self.finger_pairs(&pts);
        (out.vent_mm, out.cavity_mm) = self.carcass(&pts, depth_mm);
        out
    }

    /// The finger–finger part of [`Self::clearances`] from the knuckle points, and the
    /// smallest clearance of any pair of knuckles of different fingers, tip contacts
    /// included (what [`ClearanceTracker`] bounds).
    fn finger_pairs(&self, pts: &[[[f64; 3]; 4]; 3]) -> (Clearances, f64) {
        let r = self.radii_mm;
        let mids: [[([f64; 3], f64); 3]; 3] = core::array::from_fn(|f| {
            core::array::from_fn(|k| mid_half(&pts[f][k], &pts[f][k + 1]))
        });
        let mut out = Clearances {
            finger_finger_mm: f64::INFINITY,
            finger_pair: [0, 0],
            knuckle_pair: [0, 0],
            tip_gap_mm: f64::INFINITY,
            tip_penetration_mm: 0.0,
            vent_mm: None,
            cavity_mm: None,
            interference: false,
        };
        // Pairs skipped by the bound below are no closer than the final finger–finger
        // clearance, so only computed tip contacts can be closer than it.
        let mut tip_contact_min = f64::INFINITY;
        for (p, &(i, j)) in PAIRS.iter().enumerate() {
            if self.base_base_mm[p] < out.finger_finger_mm {
                out.finger_finger_mm = self.base_base_mm[p];
                out.finger_pair = [i, j];
                out.knuckle_pair = [0, 0];
            }
        }
        for &(i, j) in &PAIRS {
            let g = sub(&pts[i][3], &pts[j][3]);
            let tip_gap = dot(&g, &g).sqrt() - 2.0 * r[2];
            out.tip_gap_mm = out.tip_gap_mm.min(tip_gap);
            for ki in 0..3 {
                for kj in 0..3 {
                    if ki == 0 && kj == 0 {
                        continue;
                    }
                    // A cheap lower bound first (midpoint distance minus half lengths): most
                    // pairs are far from the closest one found so far and from touching.
                    let (mi, hi) = mids[i][ki];
                    let (mj, hj) = mids[j][kj];
                    let gm = sub(&mi, &mj);
                    let bound = dot(&gm, &gm).sqrt() - hi - hj - r[ki] - r[kj];
                    if bound >= out.finger_finger_mm && bound >= 0.0 {
                        continue;
                    }
                    let (d, s, t) = segment_distance_array(
                        &pts[i][ki],
                        &pts[i][ki + 1],
                        &pts[j][kj],
                        &pts[j][kj + 1],
                    );
                    let c = d - r[ki] - r[kj];
                    let tip_contact = ki == 2
                        && kj == 2
                        && (1.0 - s) * self.l3_mm <= self.tip_zone_mm
                        && (1.0 - t) * self.l3_mm <= self.tip_zone_mm;
                    if tip_contact {
                        tip_contact_min = tip_contact_min.min(c);
                        if c < 0.0 {
                            out.tip_penetration_mm = out.tip_penetration_mm.max(-c);
                        }
                    } else if c < out.finger_finger_mm {
                        out.finger_finger_mm = c;
                        out.finger_pair = [i, j];
                        out.knuckle_pair = [ki, kj];
                    }
                }
            }
        }
        out.interference =
            out.finger_finger_mm < 0.0 || out.tip_penetration_mm > self.tip_penetration_max_mm;
        let any_pair_min = out.finger_finger_mm.min(tip_contact_min);
        (out, any_pair_min)
    }

    /// Vent and cavity clearances from the knuckle points at a stage depth.
    fn carcass(&self, pts: &[[[f64; 3]; 4]; 3], depth_mm: f64) -> (Option<f64>, Option<f64>) {
        let r = self.radii_mm;
        let (mut vent_mm, mut cavity_mm) = (None, None);
        let dz = depth_mm - self.vent_z0_mm;
        for finger in pts {
            for k in 0..3 {
                let (a, b) = (finger[k], finger[k + 1]);
                let (za, zb) = (a[2] + dz, b[2] + dz);
                let radial = |p: &[f64; 3]| (p[0] * p[0] + p[1] * p[1]).sqrt();
                if (za <= 0.0 && zb >= 0.0) || (za >= 0.0 && zb <= 0.0) {
                    let rad = if za == zb {
                        radial(&a).max(radial(&b))
                    } else {
                        radial(&lerp(&a, &b, -za / (zb - za)))
                    };
                    let c = self.vent_radius_mm - rad - r[k];
                    vent_mm = Some(vent_mm.map_or(c, |v: f64| v.min(c)));
                }
                if za > 0.0 || zb > 0.0 {
                    let pa = if za >= 0.0 {
                        a
                    } else {
                        lerp(&a, &b, -za / (zb - za))
                    };
                    let pb = if zb >= 0.0 {
                        b
                    } else {
                        lerp(&b, &a, -zb / (za - zb))
                    };
                    let c = self.cavity_radius_mm - radial(&pa).max(radial(&pb)) - r[k];
                    cavity_mm = Some(cavity_mm.map_or(c, |v: f64| v.min(c)));
                }
            }
        }
        (vent_mm, cavity_mm)
    }
}

/// Clearances along a trajectory with the finger–finger part computed only where it can
/// matter: when it could be below a floor (a check's limit).
///
/// Why it is safe: a capsule's axis is the segment between two knuckle points, and every
/// point of that segment moves at most as far as the farther of its two ends, so the
/// distance between knuckles of fingers *a* and *b* changes by at most Dₐ + D_b, where D
/// is the largest displacement of a finger's four knuckle points since the last exact
/// computation (the anchor). With C₀ the smallest clearance of any inter-finger pair at
/// the anchor (tip contacts included, so that a pair leaving the tip zone cannot hide a
/// smaller value), C₀ − Dₐ − D_b is a lower bound on the finger–finger clearance now. The
/// knuckle points and the carcass clearances are computed exactly every time (cheap); the
/// 27 knuckle pairs only when the bound reaches the floor.
#[derive(Debug, Clone, Default)]
pub struct ClearanceTracker {
    anchor: Option<([[[f64; 3]; 4]; 3], f64)>,
    exact: u64,
    bounded: u64,
}

/// What [`ClearanceTracker::update`] gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedClearances {
    /// Finger–finger clearance, mm: exact if `exact`, else a lower bound that is at least
    /// the floor asked for.
    pub finger_finger_mm: f64,
    /// Whether `finger_finger_mm` was computed at this pose.
    pub exact: bool,
    /// As [`Clearances::vent_mm`], always exact.
    pub vent_mm: Option<f64>,
    /// As [`Clearances::cavity_mm`], always exact.
    pub cavity_mm: Option<f64>,
}

impl ClearanceTracker {
    /// A tracker with no anchor: the first update computes exactly.
    pub fn new() -> Self {
        Self::default()
    }

    /// The clearances at this pose; the finger–finger clearance exactly whenever it could
    /// be below `floor_mm`.
    pub fn update(
        &mut self,
        geometry: &HandGeometry,
        fingers_theta_deg: &[[f64; 3]; 3],
        depth_mm: f64,
        floor_mm: f64,
    ) -> TrackedClearances {
        let pts = geometry.kin.chain_points_hand_array_mm(fingers_theta_deg);
        let (vent_mm, cavity_mm) = geometry.carcass(&pts, depth_mm);
        if let Some((at, any_pair_min)) = &self.anchor {
            let moved: [f64; 3] = core::array::from_fn(|f| {
                (0..4).fold(0.0, |m: f64, k| {
                    let d = sub(&pts[f][k], &at[f][k]);
                    m.max(dot(&d, &d).sqrt())
                })
            });
            let mut sorted = moved;
            sorted.sort_by(f64::total_cmp);
            // A hair of slack for rounding in the point computations.
            let bound = any_pair_min - sorted[2] - sorted[1] - 1e-9;
            if bound >= floor_mm {
                self.bounded += 1;
                return TrackedClearances {
                    finger_finger_mm: bound,
                    exact: false,
                    vent_mm,
                    cavity_mm,
                };
            }
        }
        let (c, any_pair_min) = geometry.finger_pairs(&pts);
        self.anchor = Some((pts, any_pair_min));
        self.exact += 1;
        TrackedClearances {
            finger_finger_mm: c.finger_finger_mm,
            exact: true,
            vent_mm,
            cavity_mm,
        }
    }

    /// Updates so far that computed the finger pairs, and that were settled by the bound.
    pub fn counts(&self) -> (u64, u64) {
        (self.exact, self.bounded)
    }
}

/// All clearances for a configuration, per-finger angles (θ1, θ2, θ3 D-H degrees, e.g.
/// decoded from CAN) and stage depth. Builds the geometry each call; for a loop, keep a
/// [`HandGeometry`].
pub fn clearances(cfg: &TwinConfig, fingers_theta_deg: [[f64; 3]; 3], depth_mm: f64) -> Clearances {
    HandGeometry::new(cfg).clearances(&fingers_theta_deg, depth_mm)
}
