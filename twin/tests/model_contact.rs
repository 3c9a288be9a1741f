//! Contact, from physics: every expected number is computed here independently of the code
//! under test (finite differences of the kinematics and of eq. 3, parry's GJK/EPA, energy
//! bookkeeping), never copied from its output.

use hil_time::DurationNs;
use rapier3d_f64::parry::math::{Pose, Vector as PVec};
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::Capsule;
use twin::model::contact::ContactModel;
use twin::model::{DriveInput, HandKinematics, Plant, PlantInputs, TendonModel, TwinConfig};

const MS: DurationNs = DurationNs::from_ms(1);

fn run(plant: &mut Plant, inputs: PlantInputs, ms: u64) {
    for _ in 0..ms {
        plant.step(MS, &inputs);
    }
}

fn inputs(gear_deg: f64, stroke_mm: f64, depth_mm: f64, servo_mm_s: f64) -> PlantInputs {
    PlantInputs {
        servo: DriveInput::on(stroke_mm, servo_mm_s, 3.0),
        gear: DriveInput::on(gear_deg, 90.0, 3.0),
        stage: DriveInput::on(depth_mm, 100.0, 3.0),
    }
}

/// The shipped cycle's way to a grasp: in side by side, open at depth, spread (γ = 0), go
/// down the viscera's flank, then reel `stroke_mm` slowly and let it settle.
fn grasped(cfg: &TwinConfig, stroke_mm: f64) -> Plant {
    let mut plant = Plant::new(cfg);
    run(&mut plant, inputs(60.0, 2.1, 0.0, 35.0), 1000);
    run(&mut plant, inputs(60.0, 2.1, 170.0, 35.0), 2000);
    run(&mut plant, inputs(60.0, 0.0, 170.0, 35.0), 1000);
    run(&mut plant, inputs(0.0, 0.0, 170.0, 35.0), 1500);
    run(&mut plant, inputs(0.0, 0.0, 230.0, 35.0), 1000);
    run(&mut plant, inputs(0.0, stroke_mm, 230.0, 5.0), 2500);
    plant
}

fn lerp(a: &[f64; 3], b: &[f64; 3], s: f64) -> [f64; 3] {
    core::array::from_fn(|i| a[i] + s * (b[i] - a[i]))
}

/// Segment parameter of `p` on `a`–`b`.
fn param(a: &[f64; 3], b: &[f64; 3], p: &[f64; 3]) -> f64 {
    let d: [f64; 3] = core::array::from_fn(|i| b[i] - a[i]);
    let dd: f64 = d.iter().map(|x| x * x).sum();
    (0..3).map(|i| (p[i] - a[i]) * d[i]).sum::<f64>() / dd
}

#[test]
fn a_grasp_touches_the_viscera_with_every_finger() {
    let plant = grasped(&TwinConfig::default(), 1.2);
    let g = &plant.state().grasp;
    assert!(g.held, "{g:?}");
    for f in 0..3 {
        assert!(g.contact_n[f] > 0.2, "finger {f}: {:?}", g.contact_n);
    }
    assert!((g.grip_n - g.contact_n.iter().sum::<f64>()).abs() < 1e-9);
}

/// The live joint torques are Jᵀ·F: the Jacobian of each contact point from central finite
/// differences of the forward kinematics, dotted with the force on the knuckle.
#[test]
fn contact_torques_are_jacobian_transpose_times_force() {
    let cfg = TwinConfig::default();
    let plant = grasped(&cfg, 1.2);
    let s = plant.state();
    let kin = HandKinematics::new(&cfg);
    let thetas = s.fingers.map(|f| f.theta_deg);
    let pts = kin.chain_points_hand_array_mm(&thetas);
    let mut checked = 0;
    for f in 0..3 {
        let mut tau = [0.0; 2];
        for k in 0..3 {
            let c = &s.grasp.knuckles[f][k];
            let force: [f64; 3] =
                core::array::from_fn(|i| c.viscera_force_n[i] + c.wall_force_n[i]);
            if force == [0.0; 3] {
                continue;
            }
            let sp = param(&pts[f][k], &pts[f][k + 1], &c.point_mm);
            for (j, tau_j) in tau.iter_mut().enumerate() {
                let eps_deg = 1e-4;
                let at = |d: f64| {
                    let mut th = thetas;
                    th[f][j + 1] += d;
                    let p = kin.chain_points_hand_array_mm(&th);
                    lerp(&p[f][k], &p[f][k + 1], sp)
                };
                let (hi, lo) = (at(eps_deg), at(-eps_deg));
                let jac: [f64; 3] =
                    core::array::from_fn(|i| (hi[i] - lo[i]) / (2.0 * eps_deg.to_radians()));
                *tau_j += (0..3).map(|i| jac[i] * force[i]).sum::<f64>();
            }
            checked += 1;
        }
        for (j, (live, expected)) in s.grasp.joint_torque_n_mm[f].iter().zip(tau).enumerate() {
            assert!(
                (live - expected).abs() <= 1e-4 * expected.abs().max(1.0),
                "finger {f} joint {}: live {live} vs Jᵀ·F {expected}",
                j + 2
            );
        }
    }
    assert!(checked >= 3, "no contacts to check");
}

/// At rest each free joint balances: tendon tension × lever arm (eq. 3's gradient by finite
/// differences, at least the minimum lever arm) = spring torque + contact torque.
#[test]
fn a_grasp_at_rest_balances_tendon_springs_and_contact() {
    let cfg = TwinConfig::default();
    let plant = grasped(&cfg, 1.2);
    let s = plant.state();
    let tendon = TendonModel::new(&cfg);
    let j = &cfg.joints;
    let k = [j.spring2_n_mm_per_rad, j.spring3_n_mm_per_rad];
    let rest = cfg.rest_theta23_deg().map(f64::to_radians);
    let mut checked = 0;
    for (f, finger) in s.fingers.iter().enumerate() {
        let th = [
            finger.theta_deg[1].to_radians(),
            finger.theta_deg[2].to_radians(),
        ];
        let stroke = |t2: f64, t3: f64| tendon.stroke_rad(core::f64::consts::FRAC_PI_2 - t2, -t3);
        let h = 1e-7;
        let grad = [
            (stroke(th[0] + h, th[1]) - stroke(th[0] - h, th[1])) / (2.0 * h),
            (stroke(th[0], th[1] + h) - stroke(th[0], th[1] - h)) / (2.0 * h),
        ];
        for jn in 0..2 {
            if finger.at_stop[jn] {
                continue;
            }
            let arm = (-grad[jn]).max(cfg.tendon.min_lever_arm_mm);
            let tendon_n_mm = finger.tension_n * arm;
            let spring = k[jn] * (j.spring_preload_deg.to_radians() + rest[jn] - th[jn]);
            let contact = s.grasp.joint_torque_n_mm[f][jn];
            let residual = spring + contact - tendon_n_mm;
            assert!(
                residual.abs() <= 0.01 * tendon_n_mm.abs() + 0.05,
                "finger {f} joint {}: tendon {tendon_n_mm:.3} vs spring {spring:.3} + contact \
                 {contact:.3} N·mm",
                jn + 2
            );
            checked += 1;
        }
    }
    assert!(checked >= 3, "every joint on a stop: nothing balanced");
}

/// With every drive off (the servo free, the gear and stage braked) nothing does work on the
/// system: the springs, tendons, contacts, connective tissue and vent can only lose energy.
#[test]
fn contact_never_adds_energy() {
    let cfg = TwinConfig::default();
    let mut plant = grasped(&cfg, 1.4);
    let off = PlantInputs::default();
    let e0 = plant.state().energy.total_n_mm();
    assert!(
        plant.state().energy.contact_n_mm > 1.0,
        "not pressing: {e0}"
    );
    let mut prev = e0;
    let mut rise = 0.0f64;
    for _ in 0..3000 {
        plant.step(MS, &off);
        let e = plant.state().energy.total_n_mm();
        rise = rise.max(e - prev);
        prev = e;
    }
    assert!(
        rise <= 1e-3 * e0,
        "energy rose by {rise} N·mm in one step (start {e0})"
    );
    assert!(prev < e0, "no dissipation: {e0} → {prev}");
}

/// Against a body that cannot move (connective tissue 1000 N/mm), reeling in further only
/// presses harder.
#[test]
fn grip_grows_with_stroke_against_a_fixed_body() {
    let mut cfg = TwinConfig::default();
    cfg.tissue.attachment_stiffness_n_per_mm = 1000.0;
    cfg.tissue.attachment_detach_n = 1e6;
    let mut plant = grasped(&cfg, 0.8);
    let mut last = plant.state().grasp.grip_n;
    let mut rises = 0;
    for i in 1..=10 {
        let stroke = 0.8 + 0.06 * f64::from(i);
        run(&mut plant, inputs(0.0, stroke, 230.0, 5.0), 800);
        let s = plant.state();
        if s.servo.stalled {
            break;
        }
        let grip = s.grasp.grip_n;
        assert!(
            grip >= last - 1e-9,
            "stroke {stroke:.2}: grip {grip} < {last}"
        );
        if grip > last + 1e-6 {
            rises += 1;
        }
        last = grip;
    }
    assert!(rises >= 3, "grip did not grow: {last}");
}

/// The hand-written capsule–ellipsoid depth against parry's contact query on a convex mesh
/// of the ellipsoid (64 × 32 points; the mesh is inside the ellipsoid by at most
/// a·(1 − cos(π/64)) ≈ 0.05 mm, so parry's depth is low by up to that).
#[test]
fn penetration_agrees_with_parry() {
    let cfg = TwinConfig::default();
    let model = ContactModel::new(&cfg);
    let [a, _, c] = cfg.carcass.viscera_semi_axes_mm;
    let zc = cfg.carcass.vent_to_viscera_top_mm + c;
    let hull = model.viscera_mesh(32, 64).expect("ellipsoid hull");
    let id = Pose::translation(0.0, 0.0, 0.0);
    let mut compared = 0;
    let mut worst = 0.0f64;
    // Knuckle-sized capsules laid against the flank and the top at several depths.
    for (zi, z) in [185.0, 200.0, 220.0, 250.0, 270.0].into_iter().enumerate() {
        for pen in [0.5, 2.0, 4.0, 6.0] {
            let r = 4.0;
            let t = (z - zc) / c;
            let surface = a * (1.0 - t * t).max(0.0).sqrt();
            let az = 0.7 * zi as f64;
            let rho = surface + r - pen;
            let p = [rho * az.cos(), rho * az.sin(), z];
            let q = [p[0] * 1.15, p[1] * 1.15, z - 30.0];
            let Some((_, mine, _)) = model.penetration(&p, &q, r, 0.0) else {
                continue;
            };
            let capsule = Capsule::new(PVec::new(p[0], p[1], p[2]), PVec::new(q[0], q[1], q[2]), r);
            let contact = query::contact(&id, &capsule, &id, &hull, 0.0)
                .expect("supported")
                .expect("touching");
            let theirs = -contact.dist;
            worst = worst.max((mine - theirs).abs() / theirs.max(0.5));
            assert!(
                (mine - theirs).abs() <= 0.1 * theirs + 0.15,
                "z {z}, pen {pen}: mine {mine:.3} vs parry {theirs:.3} mm"
            );
            compared += 1;
        }
    }
    assert!(
        compared >= 12,
        "only {compared} poses compared (worst {worst})"
    );
}

#[test]
fn contact_off_leaves_the_hand_passing_through() {
    let mut cfg = TwinConfig::default();
    cfg.sim.contact = false;
    let plant = grasped(&cfg, 1.2);
    let g = &plant.state().grasp;
    assert_eq!(g.grip_n, 0.0);
    assert!(!g.held);
    assert_eq!(g.viscera_depth_mm, cfg.carcass.vent_to_viscera_top_mm);
}

#[test]
fn an_empty_cavity_gives_no_grip() {
    let mut cfg = TwinConfig::default();
    cfg.carcass.viscera_present = false;
    let plant = grasped(&cfg, 1.2);
    assert_eq!(plant.state().grasp.grip_n, 0.0);
}

/// The 1 ms implicit sub-steps follow the motion that fine sub-steps converge to: the grasp
/// and the extraction at 1 ms, 0.5 ms and 50 µs agree, and halving the step brings the
/// grasp closer to the fine one (a first-order method's error shrinks with the step).
#[test]
fn one_ms_steps_follow_the_converged_motion() {
    let at = |substep_ns: u64| {
        let mut cfg = TwinConfig::default();
        cfg.sim.max_substep_ns = substep_ns;
        let mut plant = grasped(&cfg, 1.4);
        let g = *plant.state();
        run(&mut plant, inputs(0.0, 1.4, 60.0, 5.0), 2500);
        (g, *plant.state())
    };
    let (fine_g, fine_x) = at(50_000);
    let mut errs = vec![];
    for ns in [1_000_000, 500_000] {
        let (g, x) = at(ns);
        let theta_err = (0..3)
            .flat_map(|f| (1..3).map(move |j| (f, j)))
            .map(|(f, j)| (g.fingers[f].theta_deg[j] - fine_g.fingers[f].theta_deg[j]).abs())
            .fold(0.0, f64::max);
        let grip_err = (g.grasp.grip_n - fine_g.grasp.grip_n).abs();
        let pulled = (x.grasp.viscera_depth_mm - fine_x.grasp.viscera_depth_mm).abs();
        eprintln!("{ns} ns: θ {theta_err:.4}°, grip {grip_err:.4} N, viscera {pulled:.3} mm");
        // Bounds: a tenth of what the checks resolve (0.5°, 1 N of grip, 2 mm).
        assert!(theta_err < 0.05, "{ns} ns: θ off by {theta_err}°");
        assert!(grip_err < 0.1, "{ns} ns: grip off by {grip_err} N");
        assert!(pulled < 0.2, "{ns} ns: viscera off by {pulled} mm");
        errs.push(theta_err / 0.05 + grip_err / 0.1 + pulled / 0.2);
    }
    assert!(
        errs[1] < 0.75 * errs[0],
        "halving the step did not bring it closer: {errs:?}"
    );
}
