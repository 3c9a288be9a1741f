//! Eq. 3 at the paper's sample points and the twin's stroke convention.

use twin::model::tendon::{
    Inclination, dh_to_inclination, inclination_to_dh, s_beta_mm, s_theta_mm,
};
use twin::model::{TendonModel, TwinConfig};

const A1: f64 = 80.0;
const A2: f64 = 36.0;
const R: f64 = 1.5;

#[test]
fn s_beta_at_the_papers_point() {
    // β = 0.17 rad (the text's "outward limit"): (80+36)(cos 0.17 − 1) + 1.5·0.17.
    let beta_deg = 0.17f64.to_degrees();
    let expected = 116.0 * (0.17f64.cos() - 1.0) + 1.5 * 0.17;
    assert!((s_beta_mm(A1, A2, R, beta_deg) - expected).abs() < 1e-12);
    assert!((expected - -1.4171).abs() < 1e-3);
    // The text quotes 0.8 mm: eq. 3 does not give it.
    assert!((s_beta_mm(A1, A2, R, beta_deg).abs() - 0.8).abs() > 0.5);
}

#[test]
fn s_theta_at_the_box_corner_has_no_2_5_mm_plateau() {
    // θ2 = 4°, θ3 = 37°, in rad inside.
    let (t2, t3) = (4f64.to_radians(), 37f64.to_radians());
    let expected = 36.0 * (t2 + t3).cos() + 80.0 * t2.cos() + 1.5 * t2 + 1.5 * (t2 + t3) - 116.0;
    let s = s_theta_mm(A1, A2, R, 4.0, 37.0);
    assert!((s - expected).abs() < 1e-12);
    assert!((s - -7.847).abs() < 1e-3);
    // Still falling at the end of the range: no plateau near −2.5 mm.
    assert!(s_theta_mm(A1, A2, R, 4.0, 37.0) < s_theta_mm(A1, A2, R, 4.0, 36.0) - 0.2);
}

#[test]
fn both_branches_first_lengthen_then_shorten() {
    // PAPER.md: near zero the r terms win (S > 0), later the cosines (S < 0).
    assert!(s_beta_mm(A1, A2, R, 0.5) > 0.0);
    assert!(s_beta_mm(A1, A2, R, 10.0) < 0.0);
    assert!(s_theta_mm(A1, A2, R, 0.5, 0.5) > 0.0);
    assert!(s_theta_mm(A1, A2, R, 4.0, 20.0) < 0.0);
    // S_β crosses zero where (a1+a2)(1 − cos β) = rβ, β ≈ 2r/(a1+a2) = 0.02586 rad.
    let b0 = (2.0 * R / 116.0f64).to_degrees();
    assert!(s_beta_mm(A1, A2, R, b0 * 0.9) > 0.0 && s_beta_mm(A1, A2, R, b0 * 1.1) < 0.0);
}

#[test]
fn inclination_box_maps_onto_table_1() {
    assert_eq!(
        inclination_to_dh(Inclination {
            beta_deg: 10.0,
            theta2_deg: 0.0,
            theta3_deg: 0.0
        }),
        [100.0, 0.0]
    );
    assert_eq!(
        inclination_to_dh(Inclination {
            beta_deg: 0.0,
            theta2_deg: 4.0,
            theta3_deg: 37.0
        }),
        [86.0, -37.0]
    );
    let inc = dh_to_inclination(95.0, -12.0);
    assert_eq!(
        (inc.beta_deg, inc.theta2_deg, inc.theta3_deg),
        (5.0, 0.0, 12.0)
    );
    let inc = dh_to_inclination(87.0, -30.0);
    assert_eq!(
        (inc.beta_deg, inc.theta2_deg, inc.theta3_deg),
        (0.0, 3.0, 30.0)
    );
}

#[test]
fn stroke_convention() {
    let m = TendonModel::new(&TwinConfig::default());
    let s_beta_rest = 116.0 * (10f64.to_radians().cos() - 1.0) + 1.5 * 10f64.to_radians();
    // Zero at rest.
    assert!(m.stroke_mm(100.0, 0.0).abs() < 1e-12);
    // Straightening from the 10° tilt reels in |S_β(10°)| = 1.5005 mm.
    assert!((m.stroke_mm(90.0, 0.0) - -s_beta_rest).abs() < 1e-12);
    assert!((m.stroke_mm(90.0, 0.0) - 1.5005).abs() < 1e-4);
    // Full bend: that plus |S_θ(4°, 37°)|.
    let full = -s_beta_rest - s_theta_mm(A1, A2, R, 4.0, 37.0);
    assert!((m.stroke_mm(86.0, -37.0) - full).abs() < 1e-12);
    assert!((full - 9.348).abs() < 1e-3);
    // Continuous across the straight posture, for any distal angle.
    for t3 in [0.0, -5.0, -20.0, -37.0] {
        let a = m.stroke_mm(90.0 + 1e-9, t3);
        let b = m.stroke_mm(90.0 - 1e-9, t3);
        assert!((a - b).abs() < 1e-8, "{t3}");
    }
}

#[test]
fn moment_arms_bend_inward_away_from_the_ridge() {
    let m = TendonModel::new(&TwinConfig::default());
    // At rest: ∂S/∂θ2 = (a1+a2)·sin(−10°) + r < 0 (pulling tilts inward), by hand.
    let g = m.stroke_gradient_dh(100f64.to_radians(), 0.0);
    assert!((g[0] - (116.0 * (-10f64).to_radians().sin() + 1.5)).abs() < 1e-9);
    assert!(g[0] < 0.0);
    // Bent: both arms pull inward.
    let g = m.stroke_gradient_dh(87f64.to_radians(), -30f64.to_radians());
    assert!(g[0] < 0.0 && g[1] < 0.0);
}
