//! Envelope volume, joint torques and the chamfer study against hand computations.

use twin::model::TwinConfig;
use twin::model::analysis::{
    KnuckleForce, TABLE2_GROUPS_DEG, chamfer_study, envelope_volume_mm3, joint_torques,
    mounting_study, viscera_volume_mm3,
};

#[test]
fn viscera_volume_is_the_papers() {
    // §2.3: V0 = 4/3·π·36.5·36.5·90 ≈ 502 246 mm³.
    let v0 = viscera_volume_mm3(&TwinConfig::default());
    assert!((v0 - 502_246.0).abs() < 1.0, "{v0}");
}

#[test]
fn envelope_of_straight_fingers_is_a_triangular_prism() {
    // Joint 2, joint 3 and tip of three straight fingers lie on three vertical lines 11 mm
    // from the axis, 120° apart, from z = 85 to 211: a prism of side 11·√3, height 126.
    let v1 = envelope_volume_mm3(&TwinConfig::default(), &[[0.0, 90.0, 0.0]; 3]).unwrap();
    let side = 11.0 * 3f64.sqrt();
    let expected = 3f64.sqrt() / 4.0 * side * side * 126.0;
    assert!(
        (v1 - expected).abs() < 1e-6 * expected,
        "{v1} vs {expected}"
    );
}

#[test]
fn chain_torques_of_a_straight_finger_match_the_printed_formulas_up_to_sign() {
    let cfg = TwinConfig::default();
    let f = KnuckleForce {
        f_n: 2.0,
        d_mm: 30.0,
    };
    let t = joint_torques(
        &cfg,
        90.0,
        0.0,
        [KnuckleForce::default(), KnuckleForce::default(), f],
    );
    // A push on the distal knuckle 30 mm from J3 of a straight finger: lever arms
    // 30 (J3), 85 + 30 (J2), 85 + 85 + 30 (J1), opening.
    for (got, arm) in t.chain_n_mm.iter().zip([200.0, 115.0, 30.0]) {
        assert!((got - 2.0 * arm).abs() < 1e-9, "{t:?}");
    }
    // §2.2's M1…M3 count the same lever arms (with the opposite sign: holding torque).
    for k in 0..3 {
        assert!((t.printed_n_mm[k] + t.chain_n_mm[k]).abs() < 1e-9, "{t:?}");
    }
}

#[test]
fn printed_m2_counts_a_force_proximal_to_its_joint() {
    // A force on the base knuckle cannot load J2 or J3 of a serial chain; the printed M2
    // and M3 still include it (PAPER.md §2.2).
    let f1 = KnuckleForce {
        f_n: 1.0,
        d_mm: 40.0,
    };
    let t = joint_torques(
        &TwinConfig::default(),
        88.0,
        -20.0,
        [f1, KnuckleForce::default(), KnuckleForce::default()],
    );
    assert!((t.chain_n_mm[0] - 40.0).abs() < 1e-9);
    assert_eq!([t.chain_n_mm[1], t.chain_n_mm[2]], [0.0, 0.0]);
    assert!(
        (t.printed_n_mm[1] - (85.0 + 40.0)).abs() < 1e-9,
        "M2 = F1·(a0 + d1)"
    );
    assert!(t.printed_n_mm[2].abs() > 1.0);
}

#[test]
fn chamfer_study_groups_and_meet_radii() {
    let r = chamfer_study(&TwinConfig::default());
    assert_eq!(r.len(), 14);
    assert_eq!(
        r[9].chamfer_deg,
        [10.0, 3.0, 35.0],
        "group 10, the paper's choice"
    );
    assert_eq!(
        r[13].chamfer_deg,
        [10.0, 4.0, 37.0],
        "group 14, Table 1's ranges"
    );
    for g in &r {
        let [_, t2, t3] = g.chamfer_deg.map(f64::to_radians);
        // ρ at full bend by hand: 85·sin θ2 + 41·sin(θ2 + θ3) (inclinations from vertical).
        let rho = 85.0 * t2.sin() + 41.0 * (t2 + t3).sin();
        assert!((g.meet_radius_mm - rho).abs() < 1e-9);
        // With the default 11 mm mounting every group bends its tips past each other.
        assert!(g.interferes, "group {}", g.group);
    }
}

#[test]
fn chamfer_study_on_a_40_mm_mounting() {
    let mut cfg = TwinConfig::default();
    cfg.mount.radius_mm = 40.0;
    let r = chamfer_study(&cfg);
    for (g, [_, t2, t3]) in r.iter().zip(TABLE2_GROUPS_DEG) {
        // At full bend the tips sit on a circle of radius 40 − ρ, 120° apart: √3·(40 − ρ)
        // apart, radius 4 each; more than 2 mm of penetration is interference.
        let (t2, t3) = (t2.to_radians(), t3.to_radians());
        let rho = 85.0 * t2.sin() + 41.0 * (t2 + t3).sin();
        let penetration = 8.0 - 3f64.sqrt() * (40.0 - rho);
        assert_eq!(
            g.interferes,
            penetration > 2.0,
            "group {}: penetration {penetration}: {g:?}",
            g.group
        );
    }
    assert!(!r[9].interferes && r[6].interferes);
}

#[test]
fn over_the_mounting_the_best_clear_group_is_the_one_whose_tips_close_most() {
    // The tip model of the 40 mm test: at full bend the tips sit √3·(R − ρ) apart (radius 4
    // each, 120° apart), more than 2 mm of penetration interferes; the clear group whose tips
    // close the most is the one with the largest ρ (the first of equal ones).
    let rho = |[_, t2, t3]: [f64; 3]| {
        let (t2, t3) = (f64::to_radians(t2), f64::to_radians(t3));
        85.0 * t2.sin() + 41.0 * (t2 + t3).sin()
    };
    let clear = |r: f64, g: [f64; 3]| 8.0 - 3f64.sqrt() * (r - rho(g)) <= 2.0;
    let radii: Vec<f64> = (0..=60).map(|i| 30.0 + 0.25 * f64::from(i)).collect();
    let study = mounting_study(&TwinConfig::default(), &radii, &[120.0]);
    let mut group10 = Vec::new();
    for m in &study {
        let r = m.radius_mm;
        // Away from a transition of the tip model (the geometry's knuckles are not points).
        if TABLE2_GROUPS_DEG
            .iter()
            .any(|&g| (8.0 - 3f64.sqrt() * (r - rho(g)) - 2.0).abs() < 0.35)
        {
            continue;
        }
        let expected: Vec<usize> = (1..=14)
            .filter(|&g| clear(r, TABLE2_GROUPS_DEG[g - 1]))
            .collect();
        assert_eq!(m.clear_groups, expected, "at {r} mm");
        let best = expected.iter().copied().reduce(|a, b| {
            if rho(TABLE2_GROUPS_DEG[b - 1]) > rho(TABLE2_GROUPS_DEG[a - 1]) + 1e-9 {
                b
            } else {
                a
            }
        });
        assert_eq!(m.best_group, best, "at {r} mm");
        if best == Some(10) {
            group10.push(r);
        }
    }
    // Group 10 (ρ = 29.69 mm) is the best clear group between R = ρ10 + 6/√3 = 33.15 mm and
    // the radius where group 5 (ρ = 30.93 mm) clears, 34.39 mm.
    assert!(!group10.is_empty());
    assert!(
        group10.iter().all(|&r| (33.15..34.39).contains(&r)),
        "{group10:?}"
    );
}
