//! Offline analyses: grasp envelope vs viscera (§2.3), joint torques (§2.2), the Table 2
//! chamfer study (§2.1).

use super::config::TwinConfig;
use super::geometry::HandGeometry;
use super::kinematics::HandKinematics;
use rapier3d_f64::parry::math::Vector as PVec;
use rapier3d_f64::parry::shape::{ConvexPolyhedron, Shape};
use serde::Serialize;

/// Viscera volume V0 = 4/3·π·a·b·c of the configured ellipsoid (§2.3: ≈ 502 246 mm³).
pub fn viscera_volume_mm3(cfg: &TwinConfig) -> f64 {
    let [a, b, c] = cfg.carcass.viscera_semi_axes_mm;
    4.0 / 3.0 * core::f64::consts::PI * a * b * c
}

/// The grasp envelope at a pose: V1 = volume of the convex hull of the bending knuckles'
/// segment ends (joint 2, joint 3 and tip of all three fingers) — the space the closed
/// fingers enclose. `None` if the points are degenerate (e.g. coplanar).
pub fn envelope_volume_mm3(cfg: &TwinConfig, fingers_theta_deg: &[[f64; 3]; 3]) -> Option<f64> {
    let pts = HandKinematics::new(cfg).chain_points_hand_mm(fingers_theta_deg);
    let cloud: Vec<PVec> = pts
        .iter()
        .flat_map(|f| f[1..].iter().map(|p| PVec::new(p.x, p.y, p.z)))
        .collect();
    let hull = ConvexPolyhedron::from_convex_hull(&cloud)?;
    Some(hull.mass_properties(1.0).mass())
}

/// Envelope report at one pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnvelopeReport {
    /// What the pose is.
    pub pose: &'static str,
    /// (θ2, θ3) D-H, deg, of every finger; θ1 from the gear at 0.
    pub theta23_deg: [f64; 2],
    /// V1, mm³.
    pub v1_mm3: Option<f64>,
    /// V0, mm³.
    pub v0_mm3: f64,
    /// V1 / V0.
    pub ratio: Option<f64>,
}

/// Envelopes at the rest posture, Table 1's full bend and the paper's optimisation pose
/// (θ2 = 4.5°, θ3 = 45.8° inward, outside Table 1 — evaluated geometrically anyway).
pub fn envelope_reports(cfg: &TwinConfig) -> Vec<EnvelopeReport> {
    let f = &cfg.finger;
    let poses = [
        ("rest", [f.theta2_deg.max_deg, f.theta3_deg.max_deg]),
        ("full_bend", [f.theta2_deg.min_deg, f.theta3_deg.min_deg]),
        ("paper_optimum", [90.0 - 4.5, -45.8]),
    ];
    let v0 = viscera_volume_mm3(cfg);
    poses
        .iter()
        .map(|&(pose, [t2, t3])| {
            let th = HandKinematics::theta1_deg_for_gear(0.0).map(|t1| [t1, t2, t3]);
            let v1 = envelope_volume_mm3(cfg, &th);
            EnvelopeReport {
                pose,
                theta23_deg: [t2, t3],
                v1_mm3: v1,
                v0_mm3: v0,
                ratio: v1.map(|v| v / v0),
            }
        })
        .collect()
}

/// A normal force on one knuckle: magnitude F (N, positive pressing the knuckle's inner
/// face outward, as the grasped object does) at distance `d_mm` from its proximal joint.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct KnuckleForce {
    /// Magnitude, N.
    pub f_n: f64,
    /// Distance from the proximal joint, mm.
    pub d_mm: f64,
}

/// Joint torques of one finger in its bending plane, N·mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointTorques {
    /// From the chain geometry (Jᵀ·F): torque about J1 (the base knuckle's root), J2,
    /// J3, positive = opening (outward). The torque each joint must hold is the negative.
    pub chain_n_mm: [f64; 3],
    /// The paper's printed M1, M2, M3 (§2.2), evaluated with the inclination angles
    /// θ2 = 90° − θ2_DH, θ3 = −θ3_DH, for comparison only (PAPER.md: inconsistent).
    pub printed_n_mm: [f64; 3],
}

/// Joint torques at a pose (D-H θ2, θ3 in deg) for forces on base, middle, distal knuckle.
pub fn joint_torques(
    cfg: &TwinConfig,
    theta2_dh_deg: f64,
    theta3_dh_deg: f64,
    forces: [KnuckleForce; 3],
) -> JointTorques {
    let (a0, a1) = (cfg.finger.l1_mm, cfg.finger.l2_mm);
    let t2 = theta2_dh_deg.to_radians();
    let t23 = t2 + theta3_dh_deg.to_radians();
    // Bending plane (ρ, z): base knuckle along z; links at absolute angles 90°, θ2, θ2+θ3.
    let angles = [core::f64::consts::FRAC_PI_2, t2, t23];
    let joints = [[0.0, 0.0], [0.0, a0], [a1 * t2.cos(), a0 + a1 * t2.sin()]];
    let mut chain = [0.0; 3];
    for (i, f) in forces.iter().enumerate() {
        let (s, c) = angles[i].sin_cos();
        let point = [joints[i][0] + f.d_mm * c, joints[i][1] + f.d_mm * s];
        // The inner face (toward the hand axis, +ρ) has normal (sin, −cos); the object
        // pushes on it outward, along −n_in.
        let n_in = [s, -c];
        let force = [-f.f_n * n_in[0], -f.f_n * n_in[1]];
        for (j, joint) in joints.iter().enumerate().take(i + 1) {
            let r = [point[0] - joint[0], point[1] - joint[1]];
            // z of r × F in the (ρ, z) plane; positive = turning from +ρ toward +z,
            // i.e. opening for the bending joints (raising θ_DH).
            chain[j] += r[0] * force[1] - r[1] * force[0];
        }
    }
    let th2 = (90.0 - theta2_dh_deg).to_radians();
    let th3 = (-theta3_dh_deg).to_radians();
    let [f1, f2, f3] = forces.map(|f| f.f_n);
    let [d1, d2, d3] = forces.map(|f| f.d_mm);
    let m1 =
        -f1 * d1 - f2 * (d2 + a1 * th2.cos()) - f3 * (d3 + a1 * th3.cos() + a0 * (th2 + th3).cos());
    let m2 = f1 * (a0 + d1) - f2 * d2 - f3 * (d3 + a1 * th3.cos());
    let m3 = f1 * ((a0 - d1) * (th2 + th3).cos() + a1 * th2.cos()) + f2 * (a1 - d2) - f3 * d3;
    JointTorques {
        chain_n_mm: chain,
        printed_n_mm: [m1, m2, m3],
    }
}

/// Table 2 of the source paper (§2.1): (β, θ2, θ3) chamfer groups, degrees.
pub const TABLE2_GROUPS_DEG: [[f64; 3]; 14] = [
    [10.0, 5.0, 40.0],
    [15.0, 5.0, 40.0],
    [15.0, 5.0, 35.0],
    [15.0, 5.0, 45.0],
    [10.0, 5.0, 30.0],
    [10.0, 5.0, 35.0],
    [10.0, 8.0, 35.0],
    [10.0, 8.0, 30.0],
    [10.0, 3.0, 40.0],
    [10.0, 3.0, 35.0],
    [10.0, 4.0, 40.0],
    [10.0, 4.0, 35.0],
    [10.0, 4.0, 30.0],
    [10.0, 4.0, 37.0],
];

/// One group's result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChamferResult {
    /// 1-based group number of Table 2.
    pub group: usize,
    /// β, θ2, θ3 (inclinations), deg.
    pub chamfer_deg: [f64; 3],
    /// Tip distance from its own joint-1 axis at full bend (ρ), mm: the mounting radius
    /// at which the three tips would meet on the hand axis.
    pub meet_radius_mm: f64,
    /// Whether any pose on the straight path from rest to full bend interferes.
    pub interferes: bool,
    /// Fraction of the path (0 = rest, 1 = full bend) at the first interference.
    pub first_interference_at: Option<f64>,
    /// Smallest finger–finger clearance along the path (tip contact excluded), mm.
    pub min_finger_clearance_mm: f64,
    /// Tip gap at full bend, mm (negative = tips pressed together or crossed).
    pub tip_gap_full_bend_mm: f64,
    /// Rest-posture clearance to the cavity wall at full insertion, mm.
    pub rest_cavity_clearance_mm: Option<f64>,
}

/// The chamfer study under the configured geometry.
///
/// "Interferes" = with the side fingers in the grasp orientation (gear 0), some pose on
/// the straight joint-space path from the group's rest posture (θ2_DH = 90°+β, θ3 = 0)
/// to its full bend (90°−θ2, −θ3), sampled at 100 steps, has knuckles of different
/// fingers overlapping, other than intended tip contact (see `geometry` docs).
pub fn chamfer_study(cfg: &TwinConfig) -> Vec<ChamferResult> {
    let geo = HandGeometry::new(cfg);
    let depth = cfg.stage.depth_max_mm;
    TABLE2_GROUPS_DEG
        .iter()
        .enumerate()
        .map(|(i, &[beta, t2, t3])| {
            let rest = [90.0 + beta, 0.0];
            let full = [90.0 - t2, -t3];
            let pose = |x: f64| {
                let a = rest[0] + (full[0] - rest[0]) * x;
                let b = rest[1] + (full[1] - rest[1]) * x;
                HandKinematics::theta1_deg_for_gear(0.0).map(|t1| [t1, a, b])
            };
            let mut first = None;
            let mut min_c = f64::INFINITY;
            const N: usize = 100;
            for s in 0..=N {
                let x = s as f64 / N as f64;
                let c = geo.clearances(&pose(x), depth);
                min_c = min_c.min(c.finger_finger_mm);
                if c.interference && first.is_none() {
                    first = Some(x);
                }
            }
            let (t2r, t23r) = (full[0].to_radians(), (full[0] + full[1]).to_radians());
            let meet = cfg.finger.l2_mm * t2r.cos() + cfg.finger.l3_mm * t23r.cos();
            ChamferResult {
                group: i + 1,
                chamfer_deg: [beta, t2, t3],
                meet_radius_mm: meet,
                interferes: first.is_some(),
                first_interference_at: first,
                min_finger_clearance_mm: min_c,
                tip_gap_full_bend_mm: geo.clearances(&pose(1.0), depth).tip_gap_mm,
                rest_cavity_clearance_mm: geo.clearances(&pose(0.0), depth).cavity_mm,
            }
        })
        .collect()
}

/// One mounting of [`mounting_study`]: which Table 2 groups interfere there, and which of
/// the others closes the hand the tightest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountingResult {
    /// Distance of each finger's joint-1 axis from the hand axis, mm.
    pub radius_mm: f64,
    /// Angle between the middle finger and each side finger about the hand axis, deg.
    pub side_spacing_deg: f64,
    /// The groups (1-based) whose path from rest to full bend does not interfere.
    pub clear_groups: Vec<usize>,
    /// Of those, the one whose tips end closest together at full bend (the smallest tip
    /// gap): the tightest grasp without interference. `None` when every group interferes.
    pub best_group: Option<usize>,
    /// The best group's tip gap at full bend, mm.
    pub best_tip_gap_mm: Option<f64>,
}

/// The Table 2 chamfer study ([`chamfer_study`]) at every mounting of `radii_mm` ×
/// `spacings_deg` (the rest of `base` as it is): which groups interfere under which
/// mounting, and which non-interfering group closes the hand the tightest.
pub fn mounting_study(
    base: &TwinConfig,
    radii_mm: &[f64],
    spacings_deg: &[f64],
) -> Vec<MountingResult> {
    let mut out = Vec::with_capacity(radii_mm.len() * spacings_deg.len());
    for &side_spacing_deg in spacings_deg {
        for &radius_mm in radii_mm {
            let mut cfg = base.clone();
            cfg.mount.radius_mm = radius_mm;
            cfg.mount.side_spacing_deg = side_spacing_deg;
            let groups = chamfer_study(&cfg);
            let clear: Vec<&ChamferResult> = groups.iter().filter(|g| !g.interferes).collect();
            let best = clear
                .iter()
                .min_by(|a, b| a.tip_gap_full_bend_mm.total_cmp(&b.tip_gap_full_bend_mm));
            out.push(MountingResult {
                radius_mm,
                side_spacing_deg,
                clear_groups: clear.iter().map(|g| g.group).collect(),
                best_group: best.map(|g| g.group),
                best_tip_gap_mm: best.map(|g| g.tip_gap_full_bend_mm),
            });
        }
    }
    out
}
