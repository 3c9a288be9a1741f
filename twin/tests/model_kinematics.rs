//! Kinematics against the paper's closed form (PAPER.md §1.4, corrected) and against
//! independent planar constructions; IK round trips.

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use twin::model::TwinConfig;
use twin::model::kinematics::{FingerKinematics, HandKinematics, LEFT, MIDDLE, RIGHT};

fn kin() -> FingerKinematics {
    FingerKinematics::new(&TwinConfig::default().finger)
}

/// PAPER.md's closed form of 0T3 (with o_z = cos(θ2+θ3), the corrected entry).
fn paper_closed_form(t: [f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
    let [t1, t2, t3] = t.map(f64::to_radians);
    let (s1, c1) = t1.sin_cos();
    let (s23, c23) = (t2 + t3).sin_cos();
    let rho = 85.0 * t2.cos() + 41.0 * (t2 + t3).cos();
    let p = Vector3::new(
        c1 * rho,
        s1 * rho,
        85.0 + 85.0 * t2.sin() + 41.0 * (t2 + t3).sin(),
    );
    let r = Matrix3::new(
        c1 * c23,
        -c1 * s23,
        s1,
        s1 * c23,
        -s1 * s23,
        -c1,
        s23,
        c23,
        0.0,
    );
    (p, r)
}

#[test]
fn fk_matches_paper_closed_form_on_a_grid() {
    let k = kin();
    for t1 in [-90.0, -35.0, 0.0, 20.0, 90.0] {
        for t2 in [86.0, 90.0, 93.5, 100.0] {
            for t3 in [-37.0, -20.0, -3.0, 0.0] {
                let f = k.fk([t1, t2, t3]);
                let (p, r) = paper_closed_form([t1, t2, t3]);
                assert!((f.p_mm - p).norm() < 1e-10, "{t1} {t2} {t3}");
                assert!((f.r - r).norm() < 1e-12, "{t1} {t2} {t3}");
            }
        }
    }
}

#[test]
fn fk_hand_computed_poses() {
    let k = kin();
    // Straight finger: 85 + 85 + 41 up the axis.
    assert!((k.fk([0.0, 90.0, 0.0]).p_mm - Vector3::new(0.0, 0.0, 211.0)).norm() < 1e-12);
    // Middle straight, distal bent 90° inward: the distal knuckle lies along +x0 at z = 170.
    assert!((k.fk([0.0, 90.0, -90.0]).p_mm - Vector3::new(41.0, 0.0, 170.0)).norm() < 1e-12);
    // Middle knuckle folded flat outward (θ2 = 180°) and turned by θ1 = 90°: along −y0.
    assert!((k.fk([90.0, 180.0, 0.0]).p_mm - Vector3::new(0.0, -126.0, 85.0)).norm() < 1e-12);
    // θ1 = 90° maps the bending plane x0 onto y0; x of the tip vanishes.
    let p = k.fk([90.0, 86.0, -37.0]).p_mm;
    assert!(p.x.abs() < 1e-12);
    // Planar construction by vector addition in the bending plane, θ1 = 30°.
    let (a2, a23) = (86f64.to_radians(), (86f64 - 37.0).to_radians());
    let joint3 = [85.0 * a2.cos(), 85.0 + 85.0 * a2.sin()];
    let tip = [joint3[0] + 41.0 * a23.cos(), joint3[1] + 41.0 * a23.sin()];
    let dir = [30f64.to_radians().cos(), 30f64.to_radians().sin()];
    let f = k.fk([30.0, 86.0, -37.0]);
    assert!((f.p_mm - Vector3::new(dir[0] * tip[0], dir[1] * tip[0], tip[1])).norm() < 1e-12);
    // The tip's x axis points along the distal knuckle.
    let axis = f.r.column(0).into_owned();
    let along = (f.p_mm - f.origins_mm()[2]) / 41.0;
    assert!((axis - along).norm() < 1e-12);
}

#[test]
fn rotation_is_proper_orthonormal() {
    let f = kin().fk([12.0, 95.0, -17.0]);
    assert!((f.r.transpose() * f.r - Matrix3::identity()).norm() < 1e-12);
    assert!((f.r.determinant() - 1.0).abs() < 1e-12);
}

#[test]
fn chain_points_equal_fk_origins() {
    let k = kin();
    for t in [
        [10.0, 88.0, -30.0],
        [-70.0, 100.0, 0.0],
        [45.0, 91.0, -12.0],
    ] {
        let a = k.chain_points_mm(t);
        let b = k.fk(t).origins_mm();
        for i in 0..4 {
            assert!((a[i] - b[i]).norm() < 1e-10);
        }
    }
}

#[test]
fn ik_on_axis_reports_theta1_free() {
    let s = kin().ik(Vector3::new(0.0, 0.0, 211.0));
    assert!(s.theta1_free);
    assert_eq!(
        s.solutions.len(),
        1,
        "straight finger: a single (coincident) elbow"
    );
    let t = s.solutions[0].theta_deg;
    assert!((t[1] - 90.0).abs() < 1e-9 && t[2].abs() < 1e-9);
    assert!(s.solutions[0].in_range);
}

#[test]
fn ik_out_of_reach_is_empty() {
    assert!(
        kin()
            .ik(Vector3::new(0.0, 0.0, 85.0 + 126.0 + 1.0))
            .solutions
            .is_empty()
    );
    // Closer to joint 2 than L2 − L3 = 44 mm is unreachable too.
    assert!(
        kin()
            .ik(Vector3::new(10.0, 0.0, 85.0 + 20.0))
            .solutions
            .is_empty()
    );
}

#[test]
fn ik_negative_rho_branch_is_found() {
    // θ2 = 100°, θ3 = 0: ρ < 0 inside Table 1 (PAPER.md).
    let k = kin();
    let t = [30.0, 100.0, 0.0];
    let s = k.ik(k.fk(t).p_mm);
    assert!(s.solutions.iter().any(|s| s.in_range
        && (s.theta_deg[0] - 30.0).abs() < 1e-9
        && (s.theta_deg[1] - 100.0).abs() < 1e-9));
    // And its mirror in the other θ1 branch, θ1 − 180°, θ2 = 80°.
    assert!(
        s.solutions
            .iter()
            .any(|s| (s.theta_deg[0] + 150.0).abs() < 1e-9
                && (s.theta_deg[1] - 80.0).abs() < 1e-9
                && !s.in_range)
    );
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

proptest! {
    #[test]
    fn ik_round_trip(t1 in -90.0f64..90.0, t2 in 86.0f64..100.0, t3 in -37.0f64..-0.01) {
        let k = kin();
        let p = k.fk([t1, t2, t3]).p_mm;
        let s = k.ik(p);
        prop_assert!(s.solutions.len() == 4);
        prop_assert!(s.solutions.iter().any(|s| s.in_range
            && angle_diff(s.theta_deg[0], t1) < 1e-6
            && angle_diff(s.theta_deg[1], t2) < 1e-6
            && angle_diff(s.theta_deg[2], t3) < 1e-6));
        for sol in &s.solutions {
            prop_assert!((k.fk(sol.theta_deg).p_mm - p).norm() < 1e-9);
        }
    }
}

#[test]
fn side_fingers_counter_rotate_symmetrically() {
    let cfg = TwinConfig::default();
    let h = HandKinematics::new(&cfg);
    for gear in [-60.0, -15.0, 0.0, 25.0, 90.0] {
        let th = HandKinematics::theta1_deg_for_gear(gear).map(|t1| [t1, 90.0, -30.0]);
        assert_eq!(th[LEFT][0], gear);
        assert_eq!(th[RIGHT][0], -gear);
        assert_eq!(th[MIDDLE][0], 0.0);
        let pts = h.chain_points_hand_mm(&th);
        // The layout is mirror-symmetric about the plane through the middle finger and
        // the hand axis (the xz plane): left and right tips are mirror images.
        let (l, r) = (pts[LEFT][3], pts[RIGHT][3]);
        assert!((l.x - r.x).abs() < 1e-9 && (l.y + r.y).abs() < 1e-9 && (l.z - r.z).abs() < 1e-9);
    }
    // At gear 0 the three bending planes contain the hand axis: each tip lies on the line
    // from its finger's axis through the hand axis.
    let pts = h.chain_points_hand_mm(&[[0.0, 88.0, -20.0]; 3]);
    for f in &pts {
        let (base, tip) = (f[0].xy(), f[3].xy());
        assert!(base.perp(&tip).abs() < 1e-9);
    }
}
