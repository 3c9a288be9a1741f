//! Clearances against analytic cases.

use nalgebra::Vector3;
use twin::model::geometry::{Capsule, segment_distance};
use twin::model::{TwinConfig, clearances};

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

#[test]
fn parallel_segments_at_a_known_gap() {
    let (d, _, _) = segment_distance(
        &v(0., 0., 0.),
        &v(10., 0., 0.),
        &v(0., 5., 0.),
        &v(10., 5., 0.),
    );
    assert!((d - 5.0).abs() < 1e-12);
    let a = Capsule {
        a: v(0., 0., 0.),
        b: v(10., 0., 0.),
        radius_mm: 1.0,
    };
    let b = Capsule {
        a: v(3., 5., 0.),
        b: v(30., 5., 0.),
        radius_mm: 1.5,
    };
    assert!((a.clearance_mm(&b) - 2.5).abs() < 1e-12);
    // Parallel but offset along the axis: the gap is between the end points.
    let (d, s, t) = segment_distance(
        &v(0., 0., 0.),
        &v(10., 0., 0.),
        &v(13., 4., 0.),
        &v(20., 4., 0.),
    );
    assert!((d - 5.0).abs() < 1e-12 && s == 1.0 && t == 0.0);
}

#[test]
fn crossing_and_skew_segments() {
    let (d, s, t) = segment_distance(
        &v(-1., 0., 0.),
        &v(1., 0., 0.),
        &v(0., -1., 2.5),
        &v(0., 1., 2.5),
    );
    assert!((d - 2.5).abs() < 1e-12 && (s - 0.5).abs() < 1e-12 && (t - 0.5).abs() < 1e-12);
    // Crossing through each other: zero distance, capsules overlap by both radii.
    let a = Capsule {
        a: v(-1., 0., 0.),
        b: v(1., 0., 0.),
        radius_mm: 0.5,
    };
    let b = Capsule {
        a: v(0., -1., 0.),
        b: v(0., 1., 0.),
        radius_mm: 0.25,
    };
    assert!((a.clearance_mm(&b) + 0.75).abs() < 1e-12);
    // Skew, closest points at the ends: (1,0,0)–(2,1,0), √2.
    let (d, _, _) = segment_distance(
        &v(0., 0., 0.),
        &v(1., 0., 0.),
        &v(2., 1., 0.),
        &v(3., 1., 0.),
    );
    assert!((d - 2f64.sqrt()).abs() < 1e-12);
    // A point against a segment.
    let (d, _, t) = segment_distance(
        &v(5., 3., 4.),
        &v(5., 3., 4.),
        &v(0., 0., 0.),
        &v(10., 0., 0.),
    );
    assert!((d - 5.0).abs() < 1e-12 && (t - 0.5).abs() < 1e-12);
}

#[test]
fn segment_distance_agrees_with_brute_force_sampling() {
    // Deterministic pseudo-random segments (LCG), compared with a dense grid search.
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 20.0 - 10.0
    };
    for _ in 0..30 {
        let p = [
            v(rnd(), rnd(), rnd()),
            v(rnd(), rnd(), rnd()),
            v(rnd(), rnd(), rnd()),
            v(rnd(), rnd(), rnd()),
        ];
        let (d, _, _) = segment_distance(&p[0], &p[1], &p[2], &p[3]);
        let n = 200;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            let a = p[0] + (p[1] - p[0]) * (i as f64 / n as f64);
            for j in 0..=n {
                let b = p[2] + (p[3] - p[2]) * (j as f64 / n as f64);
                best = best.min((a - b).norm());
            }
        }
        // The grid can only over-estimate; with 200 steps over ≤ 35 mm, by < 0.2 mm.
        assert!(d <= best + 1e-9, "{d} > {best}");
        assert!(best - d < 0.2, "{d} vs {best}");
    }
}

const STRAIGHT: [f64; 3] = [0.0, 90.0, 0.0];
const REST: [f64; 3] = [0.0, 100.0, 0.0];

#[test]
fn finger_to_finger_at_rest_is_the_base_spacing() {
    // Three parallel chassis on an 11 mm circle, 120° apart: 11·√3 apart, radius 5 each.
    let c = clearances(&TwinConfig::default(), [REST; 3], 0.0);
    assert!((c.finger_finger_mm - (11.0 * 3f64.sqrt() - 10.0)).abs() < 1e-9);
    assert!(!c.interference);
}

#[test]
fn capsule_through_the_vent_slot() {
    let cfg = TwinConfig::default();
    // Before insertion nothing is in the vent plane.
    let c = clearances(&cfg, [REST; 3], 0.0);
    assert!(c.vent_mm.is_none() && c.cavity_mm.is_none());
    // Straight fingers, vent plane at hand z = 211 − 171 = 40 mm: on the vertical chassis,
    // 11 mm off the axis, radius 5, in a 17.5 mm half-width vent.
    let c = clearances(&cfg, [STRAIGHT; 3], 171.0);
    assert!((c.vent_mm.unwrap() - (17.5 - 11.0 - 5.0)).abs() < 1e-9);
    // Rest posture, vent plane at hand z = 125 mm: 40 mm up the middle knuckle, which is
    // tilted 10° outward, so 40·cot(100°) = −7.053 mm further out (radius 5).
    let c = clearances(&cfg, [REST; 3], 211.0 - 125.0);
    let radial = 11.0 - 40.0 * (100f64.to_radians().cos() / 100f64.to_radians().sin());
    assert!((c.vent_mm.unwrap() - (17.5 - radial - 5.0)).abs() < 1e-9);
    assert!(
        c.vent_mm.unwrap() < 0.0,
        "the splayed rest posture does not pass the vent"
    );
}

#[test]
fn cavity_wall_at_full_depth() {
    let cfg = TwinConfig::default();
    // Rest posture at depth 200: the tip is 11 + 126·sin 10° from the axis, radius 4,
    // inside the 36.5 mm half-width cavity.
    let c = clearances(&cfg, [REST; 3], 200.0);
    let tip_radial = 11.0 + 126.0 * 10f64.to_radians().sin();
    assert!((c.cavity_mm.unwrap() - (36.5 - tip_radial - 4.0)).abs() < 1e-9);
}

fn tip_meet_pose(rho_mm: f64) -> [[f64; 3]; 3] {
    // Middle knuckle straight, distal bent so the tip is rho inward of its finger's axis.
    [[0.0, 90.0, -(rho_mm / 41.0).asin().to_degrees()]; 3]
}

#[test]
fn tip_contact_is_intended_until_it_penetrates() {
    let cfg = TwinConfig::default();
    // Tips on a circle of radius 11 − ρ, 120° apart: √3·(11 − ρ) apart, radius 4 each.
    // They touch at ρ = 11 − 8/√3.
    let touch = 11.0 - 8.0 / 3f64.sqrt();
    for (rho, penetration) in [
        (touch - 1.0, 0.0),
        (touch + 0.5, 0.5 * 3f64.sqrt()),
        (touch + 1.0, 3f64.sqrt()),
    ] {
        let c = clearances(&cfg, tip_meet_pose(rho), 0.0);
        let expected_gap = 3f64.sqrt() * (11.0 - rho) - 8.0;
        assert!((c.tip_gap_mm - expected_gap).abs() < 1e-9, "{rho}");
        assert!(
            (c.tip_penetration_mm - penetration).abs() < 1e-6,
            "{rho}: {c:?}"
        );
        assert_eq!(c.interference, penetration > 2.0, "{rho}");
        assert!(
            c.finger_finger_mm > 0.0,
            "{rho}: only the tips touch: {c:?}"
        );
    }
    // 3 mm of penetration is beyond the allowed 2 mm: interference.
    let c = clearances(&cfg, tip_meet_pose(touch + 3.0 / 3f64.sqrt()), 0.0);
    assert!((c.tip_penetration_mm - 3.0).abs() < 1e-6);
    assert!(c.interference);
}

#[test]
fn crossed_distal_knuckles_interfere() {
    // Tips pushed 15 mm past the axis: the distal knuckles cross along their length.
    let c = clearances(&TwinConfig::default(), tip_meet_pose(26.0), 0.0);
    assert!(c.interference);
    assert!(c.finger_finger_mm < 0.0);
    assert_eq!(c.knuckle_pair, [2, 2]);
}

/// Random joint-space walks through tip contact, crossing and free space: the tracker's
/// finger–finger clearance is never above the exact one, equals it whenever the exact one
/// is below the floor (so a check with that limit sees the same violations), and its
/// carcass clearances are always exact.
mod tracker {
    use proptest::prelude::*;
    use twin::model::{ClearanceTracker, HandGeometry, TwinConfig};

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn bounds_never_hide_a_violation(
            start in prop::array::uniform3(prop::array::uniform3(-1.0f64..1.0)),
            steps in prop::collection::vec(
                prop::array::uniform3(prop::array::uniform3(-1.0f64..1.0)), 1..300),
            step_deg in 0.01f64..3.0,
            floor_mm in -5.0f64..10.0,
        ) {
            let geo = HandGeometry::new(&TwinConfig::default());
            let mut tracker = ClearanceTracker::new();
            // θ1 in ±70°, θ2 in 0…120°, θ3 in −70…0°: the reachable ranges and beyond.
            let map = |u: [[f64; 3]; 3]| u.map(|f| [70.0 * f[0], 60.0 + 60.0 * f[1], -35.0 + 35.0 * f[2]]);
            let mut theta = map(start);
            for (k, d) in steps.iter().enumerate() {
                for f in 0..3 {
                    for j in 0..3 {
                        theta[f][j] += step_deg * d[f][j];
                    }
                }
                let depth = 150.0 + (k as f64).sin() * 40.0;
                let exact = geo.clearances(&theta, depth);
                let t = tracker.update(&geo, &theta, depth, floor_mm);
                prop_assert!(t.finger_finger_mm <= exact.finger_finger_mm + 1e-9,
                    "bound {} above exact {}", t.finger_finger_mm, exact.finger_finger_mm);
                if exact.finger_finger_mm < floor_mm {
                    prop_assert!(t.exact);
                    prop_assert_eq!(t.finger_finger_mm, exact.finger_finger_mm);
                } else if !t.exact {
                    prop_assert!(t.finger_finger_mm >= floor_mm);
                }
                prop_assert_eq!(t.vent_mm, exact.vent_mm);
                prop_assert_eq!(t.cavity_mm, exact.cavity_mm);
            }
        }
    }

    #[test]
    fn a_slow_motion_far_from_the_limit_is_mostly_bounded() {
        let geo = HandGeometry::new(&TwinConfig::default());
        let mut tracker = ClearanceTracker::new();
        // Spread side fingers bending slowly (0.1° per step): tens of mm from each other.
        for k in 0..1000 {
            let t2 = 90.0 + 0.01 * f64::from(k);
            let theta = [[0.0, t2, 0.0], [60.0, t2, 0.0], [-60.0, t2, 0.0]];
            let t = tracker.update(&geo, &theta, 100.0, 0.0);
            assert!(t.finger_finger_mm >= 0.0);
        }
        let (exact, bounded) = tracker.counts();
        assert_eq!(exact + bounded, 1000);
        assert!(exact < 20, "{exact} exact of 1000");
    }
}
