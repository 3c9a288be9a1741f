//! The carcass and the drawing sizes of the 3D scene, in one place (mm).
//!
//! Carcass frame ([`CARCASS_FRAME`](crate::CARCASS_FRAME)): z along the insertion axis,
//! the vent plane at z = 0, the cavity at z > 0 — the twin's convention
//! (`twin::model::geometry`). Values are the twin's defaults for a Cherry Valley duck.

/// Vent opening width (diameter of the round opening on the axis).
pub const VENT_WIDTH_MM: f64 = 35.0;
/// Body cavity width.
pub const CAVITY_WIDTH_MM: f64 = 73.0;
/// Vent plane to the top of the viscera, along the axis.
pub const VENT_TO_VISCERA_TOP_MM: f64 = 180.0;
/// Viscera ellipsoid semi-axes (x, y, z along the insertion axis).
pub const VISCERA_SEMI_AXES_MM: [f64; 3] = [36.5, 36.5, 90.0];
/// Hand-frame height of the vent plane at stage depth 0 (L1 + L2 + L3: the straight
/// fingertips just touch the vent plane).
pub const VENT_Z_AT_ZERO_DEPTH_MM: f64 = 211.0;
/// Line width the fingers are drawn with.
pub const FINGER_DRAW_WIDTH_MM: f64 = 8.0;
/// Diameter of the sphere drawn on each knuckle.
pub const JOINT_DRAW_DIAMETER_MM: f64 = 12.0;

/// Carcass-frame z of the hand frame's origin at stage depth `depth_mm`: a hand point
/// is at carcass z = z_hand + depth − [`VENT_Z_AT_ZERO_DEPTH_MM`].
pub fn hand_z_mm(depth_mm: f64) -> f64 {
    depth_mm - VENT_Z_AT_ZERO_DEPTH_MM
}

/// Centre of the viscera ellipsoid in the carcass frame when their top is
/// `viscera_depth_mm` below the vent plane ([`VENT_TO_VISCERA_TOP_MM`] at rest).
pub fn viscera_center_mm(viscera_depth_mm: f64) -> [f64; 3] {
    [0.0, 0.0, viscera_depth_mm + VISCERA_SEMI_AXES_MM[2]]
}

/// A contact force is drawn as an arrow this long per newton, mm/N.
pub const ARROW_MM_PER_N: f64 = 5.0;
/// Arrow head length, at most (shorter arrows get a head of 40 % of their length).
pub const ARROW_HEAD_MM: f64 = 8.0;
/// Arrow shaft diameter.
pub const ARROW_SHAFT_DIAMETER_MM: f64 = 3.0;
/// Arrow head diameter.
pub const ARROW_HEAD_DIAMETER_MM: f64 = 7.0;

/// How a contact force is drawn: shaft and head lengths, mm, summing to
/// [`ARROW_MM_PER_N`] × |force|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrowSize {
    /// Shaft length.
    pub shaft_mm: f64,
    /// Head length.
    pub head_mm: f64,
}

/// The arrow of a force `force_n` (N), or `None` for no force (no contact) or one that
/// is not finite.
pub fn arrow(force_n: [f64; 3]) -> Option<ArrowSize> {
    let n = force_n.iter().map(|c| c * c).sum::<f64>().sqrt();
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    let length = ARROW_MM_PER_N * n;
    let head_mm = ARROW_HEAD_MM.min(0.4 * length);
    Some(ArrowSize {
        shaft_mm: length - head_mm,
        head_mm,
    })
}
