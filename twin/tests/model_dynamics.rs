//! Dynamics: grasp and release, stops, energy over a 10-minute run, faults, drives,
//! determinism.

use hil_time::DurationNs;
use twin::model::{DriveInput, Plant, PlantFaults, PlantInputs, PlantState, TwinConfig};

const MS: DurationNs = DurationNs::from_ms(1);

/// The servo powered towards `target` mm; gear and stage off.
fn servo(target: f64, speed: f64, current: f64) -> PlantInputs {
    inputs(DriveInput::on(target, speed, current), off(), off())
}

fn off() -> DriveInput {
    DriveInput::default()
}

fn inputs(servo: DriveInput, gear: DriveInput, stage: DriveInput) -> PlantInputs {
    PlantInputs { servo, gear, stage }
}

fn run(plant: &mut Plant, inputs: &PlantInputs, ms: u64) {
    for _ in 0..ms {
        plant.step(MS, inputs);
    }
}

fn assert_in_ranges(s: &PlantState, cfg: &TwinConfig) {
    for f in &s.fingers {
        let [_, t2, t3] = f.theta_deg;
        assert!(
            cfg.finger.theta2_deg.min_deg <= t2 && t2 <= cfg.finger.theta2_deg.max_deg,
            "θ2 = {t2}"
        );
        assert!(
            cfg.finger.theta3_deg.min_deg <= t3 && t3 <= cfg.finger.theta3_deg.max_deg,
            "θ3 = {t3}"
        );
    }
}

#[test]
fn starts_at_rest() {
    let cfg = TwinConfig::default();
    let p = Plant::new(&cfg);
    let s = p.state();
    for f in &s.fingers {
        assert_eq!(f.theta_deg, [f.theta_deg[0], 100.0, 0.0]);
        assert_eq!(f.tension_n, 0.0);
        assert_eq!(f.stroke_mm, 0.0);
    }
    assert_eq!(s.stage.position, 0.0);
    assert_eq!(s.gear.position, 0.0);
    // Spring energy is the 120° preload of six springs: 6 · ½ · 10 · (2π/3)².
    let e = 6.0 * 0.5 * 10.0 * (120f64.to_radians()).powi(2);
    assert!((s.energy.spring_n_mm - e).abs() < 1e-9);
}

#[test]
fn partial_pull_settles_in_static_equilibrium() {
    // Reel 0.7 mm: the middle knuckle leaves its rest stop and stops where tendon torque
    // balances the spring; the distal stays on its stop (its arm a2·sin v − r < 0 there).
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    run(&mut p, &servo(0.7, 20.0, 2.5), 1500);
    let f = p.state().fingers[0];
    let t2 = f.theta_deg[1].to_radians();
    assert!(f.theta_deg[1] < 100.0 && f.theta_deg[1] > 90.0, "{f:?}");
    // Independent statics: T·|∂S/∂θ2| = k·(preload + θ_rest − θ2), with
    // ∂S/∂θ2 = (a1 + a2)·sin(90° − θ2) + r by hand from eq. 3's outward branch.
    let arm = -(116.0 * (core::f64::consts::FRAC_PI_2 - t2).sin() + 1.5);
    let spring = 10.0 * (120f64.to_radians() + 100f64.to_radians() - t2);
    assert!(
        (f.tension_n * arm - spring).abs() < 1e-3 * spring,
        "{} vs {spring}",
        f.tension_n * arm
    );
    // And the stroke of the pose is what was reeled, less the tendon's stretch T/k.
    assert!((f.stroke_mm - (p.state().servo.position - f.tension_n / 100.0)).abs() < 1e-6);
}

#[test]
fn grasp_then_release_returns_to_rest() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    run(&mut p, &servo(9.0, 40.0, 2.5), 2000);
    for f in &p.state().fingers {
        assert!(
            f.theta_deg[1] < 87.0 && f.theta_deg[2] < -30.0,
            "bent: {f:?}"
        );
        assert!(f.tension_n > 0.0);
    }
    // Release: servo unpowered; the springs restore the rest posture, back-driving the roller.
    run(&mut p, &inputs(off(), off(), off()), 3000);
    let s = p.state();
    for f in &s.fingers {
        assert_eq!([f.theta_deg[1], f.theta_deg[2]], [100.0, 0.0], "{f:?}");
        assert_eq!(f.tension_n, 0.0);
        assert_eq!(f.at_stop, [true, true]);
    }
    assert!(
        s.servo.position < 0.5,
        "roller back-driven: {}",
        s.servo.position
    );
    assert_eq!(s.servo.current_a, 0.0);
}

#[test]
fn stops_are_never_exceeded_under_a_saturating_servo() {
    for restitution in [0.0, 0.6] {
        let mut cfg = TwinConfig::default();
        cfg.joints.stop_restitution = restitution;
        let mut p = Plant::new(&cfg);
        let pull = inputs(DriveInput::on(15.0, 1000.0, 10.0), off(), off());
        for _ in 0..2000 {
            p.step(MS, &pull);
            assert_in_ranges(p.state(), &cfg);
        }
        let s = p.state();
        assert!(
            s.servo.stalled,
            "pulling on the stops at full torque: {:?}",
            s.servo
        );
        assert!(
            (s.servo.current_a - 1500.0 / 600.0).abs() < 1e-6,
            "torque limit 1500 N·mm / 600 N·mm/A"
        );
        for f in &s.fingers {
            assert_eq!([f.theta_deg[1], f.theta_deg[2]], [86.0, -37.0]);
            assert_eq!(f.at_stop, [true, true]);
        }
        // Torque balance on the roller: 3 tensions × 8 mm = 1500 N·mm (static).
        let sum: f64 = s.fingers.iter().map(|f| f.tension_n).sum();
        assert!((sum * 8.0 - 1500.0).abs() < 1.0, "{sum}");
        // Snap back from full pull.
        for _ in 0..2000 {
            p.step(MS, &inputs(off(), off(), off()));
            assert_in_ranges(p.state(), &cfg);
        }
    }
}

#[test]
fn energy_stays_bounded_over_ten_minutes_at_1_khz() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    let rest_energy = p.state().energy.total_n_mm();
    // Bound from the parameters: springs wound over their whole range, every tendon
    // at the servo's full pull (1500 N·mm / 8 mm), drives at top speed.
    let springs = 3.0
        * 0.5
        * 10.0
        * ((120f64 + 14.0).to_radians().powi(2) + (120f64 + 37.0).to_radians().powi(2));
    let t_max = 1500.0 / 8.0;
    let tendons = 3.0 * 0.5 * t_max * t_max / 100.0;
    let bound = springs + tendons + 50.0;
    let cycle = [
        (
            inputs(
                DriveInput::on(0.0, 40.0, 2.5),
                DriveInput::on(0.0, 90.0, 1.0),
                DriveInput::on(150.0, 150.0, 2.0),
            ),
            1700,
        ),
        (
            inputs(
                DriveInput::on(0.0, 40.0, 2.5),
                DriveInput::on(45.0, 90.0, 1.0),
                DriveInput::on(150.0, 150.0, 2.0),
            ),
            800,
        ),
        (
            inputs(
                DriveInput::on(12.0, 40.0, 2.5),
                DriveInput::on(45.0, 90.0, 1.0),
                DriveInput::on(150.0, 150.0, 2.0),
            ),
            1000,
        ),
        (
            inputs(
                off(),
                DriveInput::on(45.0, 90.0, 1.0),
                DriveInput::on(150.0, 150.0, 2.0),
            ),
            1000,
        ),
        (
            inputs(
                off(),
                DriveInput::on(0.0, 90.0, 1.0),
                DriveInput::on(0.0, 150.0, 2.0),
            ),
            1500,
        ),
    ];
    let started = std::time::Instant::now();
    let mut steps = 0u64;
    let mut max_e: f64 = 0.0;
    while steps < 600_000 {
        for (inp, ms) in &cycle {
            for _ in 0..*ms {
                p.step(MS, inp);
                let e = p.state().energy.total_n_mm();
                assert!(e.is_finite() && e <= bound, "step {steps}: {e} > {bound}");
                max_e = max_e.max(e);
                steps += 1;
            }
        }
        // After each release the hand is back at rest: no energy crept in.
        let e = p.state().energy.total_n_mm();
        assert!(
            (e - rest_energy).abs() < 1e-6 * rest_energy,
            "drift after {steps} steps: {e} vs {rest_energy}"
        );
        assert_in_ranges(p.state(), &cfg);
    }
    assert_eq!(p.state().time.0, 600_000 * 1_000_000);
    eprintln!(
        "10 min at 1 kHz: max energy {max_e:.1} N·mm (bound {bound:.1}), wall {:?}",
        started.elapsed()
    );
}

#[test]
fn identical_inputs_give_bit_identical_states() {
    let cfg = TwinConfig::default();
    let (mut a, mut b) = (Plant::new(&cfg), Plant::new(&cfg));
    for k in 0..3000u64 {
        let inp = inputs(
            DriveInput::on((k % 1700) as f64 * 0.007, 30.0, 2.0),
            DriveInput::on(((k / 500) % 3) as f64 * 20.0, 60.0, 1.0),
            DriveInput::on((k / 10) as f64 % 120.0, 80.0, 2.0),
        );
        let dt = DurationNs(250_000 + (k % 7) * 150_000);
        a.step(dt, &inp);
        b.step(dt, &inp);
    }
    let bits = |s: &PlantState| {
        let mut v: Vec<u64> = s
            .fingers
            .iter()
            .flat_map(|f| {
                f.theta_deg
                    .iter()
                    .chain(&f.omega_deg_s)
                    .chain([&f.tension_n, &f.stroke_mm])
                    .map(|x| x.to_bits())
            })
            .collect();
        v.extend(
            [
                s.servo.position,
                s.servo.current_a,
                s.gear.position,
                s.stage.position,
            ]
            .map(f64::to_bits),
        );
        v
    };
    assert_eq!(bits(a.state()), bits(b.state()));
    assert_eq!(a.state(), b.state());
}

#[test]
fn gear_counter_rotates_the_side_fingers_within_its_speed_limit() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    let go = inputs(off(), DriveInput::on(45.0, 90.0, 1.0), off());
    run(&mut p, &go, 400);
    assert!(
        p.state().gear.position < 45.0 * 0.95,
        "45° at ≤ 90°/s takes ≥ 0.5 s"
    );
    run(&mut p, &go, 1100);
    let s = *p.state();
    assert!((s.gear.position - 45.0).abs() < 0.05, "{:?}", s.gear);
    let th1: Vec<f64> = s.fingers.iter().map(|f| f.theta_deg[0]).collect();
    assert_eq!(th1, vec![0.0, s.gear.position, -s.gear.position]);
    // Disabled: the gearbox holds.
    run(&mut p, &inputs(off(), off(), off()), 500);
    assert_eq!(p.state().gear.position, s.gear.position);
    assert_eq!(p.state().gear.speed, 0.0);
}

#[test]
fn stage_respects_its_speed_limit_and_brakes_when_disabled() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    let go = inputs(off(), off(), DriveInput::on(100.0, 50.0, 2.0));
    let mut max_speed: f64 = 0.0;
    for _ in 0..1900 {
        p.step(MS, &go);
        max_speed = max_speed.max(p.state().stage.speed.abs());
    }
    assert!(
        p.state().stage.position < 100.0,
        "100 mm at 50 mm/s takes 2 s"
    );
    // The speed loop has integral action (so a drive can push a load at a low speed
    // limit); it overshoots the limit by a fraction of a percent while accelerating.
    assert!(max_speed <= 50.0 * 1.01, "max speed {max_speed}");
    run(&mut p, &go, 1500);
    assert!((p.state().stage.position - 100.0).abs() < 0.01);
    let held = p.state().stage.position;
    run(
        &mut p,
        &inputs(off(), off(), DriveInput::on(0.0, 50.0, 2.0)),
        200,
    );
    run(&mut p, &inputs(off(), off(), off()), 300);
    let moved = p.state().stage.position;
    run(&mut p, &inputs(off(), off(), off()), 300);
    assert!(moved < held);
    assert_eq!(p.state().stage.position, moved, "brake holds");
}

#[test]
fn servo_stall_locks_the_roller_and_saturates_current() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    p.set_faults(PlantFaults {
        servo_stall: true,
        ..Default::default()
    });
    run(&mut p, &servo(9.0, 40.0, 1.0), 500);
    let s = p.state();
    assert_eq!(s.servo.position, 0.0);
    assert!(s.servo.stalled);
    assert!(
        (s.servo.current_a - 1.0).abs() < 1e-9,
        "at the 1 A limit: {:?}",
        s.servo
    );
    assert_eq!(s.fingers[0].theta_deg[1], 100.0);
}

#[test]
fn broken_and_slack_tendons() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    p.set_faults(PlantFaults {
        tendon_broken: [false, true, false],
        tendon_slack_mm: [0.0, 0.0, 2.0],
        ..Default::default()
    });
    run(&mut p, &servo(6.0, 40.0, 2.5), 2000);
    let s = p.state();
    // Broken: no tension, the finger stays at rest.
    assert_eq!(s.fingers[1].tension_n, 0.0);
    assert_eq!(
        [s.fingers[1].theta_deg[1], s.fingers[1].theta_deg[2]],
        [100.0, 0.0]
    );
    // Slack: 2 mm less stroke than the intact finger (the same tension stretch).
    let (intact, slack) = (s.fingers[0], s.fingers[2]);
    let stretch = |t: f64| t / 100.0;
    assert!(
        ((intact.stroke_mm + stretch(intact.tension_n))
            - (slack.stroke_mm + stretch(slack.tension_n))
            - 2.0)
            .abs()
            < 1e-6
    );
    assert!(slack.theta_deg[2] > intact.theta_deg[2]);
}

#[test]
fn gear_and_stage_stall_faults() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    p.set_faults(PlantFaults {
        gear_stall: true,
        stage_stall: true,
        ..Default::default()
    });
    run(
        &mut p,
        &inputs(
            off(),
            DriveInput::on(30.0, 90.0, 1.0),
            DriveInput::on(50.0, 50.0, 1.0),
        ),
        500,
    );
    let s = p.state();
    assert_eq!(s.gear.position, 0.0);
    assert_eq!(s.stage.position, 0.0);
    assert!(s.gear.stalled && s.stage.stalled);
    assert!((s.stage.current_a - 1.0).abs() < 1e-9 && (s.gear.current_a - 1.0).abs() < 1e-9);
}

#[test]
fn closed_side_by_side_fingers_pass_the_vent_then_spread() {
    // Insertion posture: gear at 60° turns both side fingers' bending planes parallel to
    // the middle finger's (all along x), and a 2.1 mm pull closes the middle knuckles onto
    // their inward stops (2.1 mm: the knuckles snap onto the stops past ~1.95 mm, and every
    // further 0.1 mm tilts the distal knuckles ~0.6° closer to the vent rim): a compact spear
    // whose vent clearance stays positive. (The rest
    // posture, splayed 10° outward, would not pass: see model_geometry.)
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    run(
        &mut p,
        &inputs(
            DriveInput::on(2.1, 40.0, 2.5),
            DriveInput::on(60.0, 90.0, 1.0),
            off(),
        ),
        1500,
    );
    let mut min_vent = f64::INFINITY;
    let insert = inputs(
        DriveInput::on(2.1, 40.0, 2.5),
        DriveInput::on(60.0, 90.0, 1.0),
        DriveInput::on(180.0, 100.0, 2.0),
    );
    for _ in 0..2500 {
        p.step(MS, &insert);
        let c = p.clearances();
        if let Some(v) = c.vent_mm {
            min_vent = min_vent.min(v);
        }
        assert!(!c.interference, "{c:?}");
    }
    assert!((p.state().stage.position - 180.0).abs() < 0.01);
    assert!(
        min_vent > 0.0 && min_vent < 2.5,
        "{min_vent} {:?}",
        p.state().fingers
    );
    // At depth: turn the bending planes back through the hand axis (gear 0) and open to
    // the fully splayed rest posture: its tips would be 11 + 126·sin 10° mm out, radius 4,
    // 0.38 mm into the 36.5 mm cavity wall; the wall (tissue, k_w) pushes them back a little
    // against the springs, and a 0.8 mm hold clears it.
    run(
        &mut p,
        &inputs(
            off(),
            DriveInput::on(0.0, 90.0, 1.0),
            DriveInput::on(180.0, 100.0, 2.0),
        ),
        1500,
    );
    let s = *p.state();
    assert!(s.gear.position.abs() < 0.05);
    let free = 36.5 - (11.0 + 126.0 * 10f64.to_radians().sin()) - 4.0;
    let pressed = p.clearances().cavity_mm.unwrap();
    assert!(
        free < pressed && pressed < 0.0 && s.fingers[0].theta_deg[1] < 100.0,
        "{free} {pressed} {:?}",
        s.fingers[0]
    );
    // The wall's push is Kelvin–Voigt on the penetration (at rest: the spring part alone).
    let k_w = cfg.tissue.wall_stiffness_n_per_mm;
    for f in 0..3 {
        let push = s.grasp.wall_n[f];
        assert!(
            (push - k_w * -pressed).abs() < 0.01 * k_w * -pressed,
            "{push} vs {pressed}"
        );
    }
    run(
        &mut p,
        &inputs(
            DriveInput::on(0.8, 40.0, 2.5),
            DriveInput::on(0.0, 90.0, 1.0),
            DriveInput::on(180.0, 100.0, 2.0),
        ),
        1000,
    );
    let c = p.clearances();
    assert!(
        c.cavity_mm.unwrap() > 0.0 && !c.interference,
        "{c:?} {:?}",
        p.state().fingers[0]
    );
}
