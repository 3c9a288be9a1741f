//! Real-time factor of the plant at 1 kHz through scripted insertion → rotation → grasp →
//! release cycles: alone, with exact clearances every step, and with tracked clearances;
//! ns per step and per clearance query.

use hil_time::DurationNs;
use rapier3d_f64::parry::math::{Pose, Vector as PVec};
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::Capsule;
use std::hint::black_box;
use std::time::Instant;
use twin::model::contact::ContactModel;
use twin::model::geometry::segment_distance_array;
use twin::model::{ClearanceTracker, DriveInput, HandGeometry, Plant, PlantInputs, TwinConfig};

fn main() {
    let cfg = TwinConfig::default();
    let off = DriveInput::default();
    let phases = [
        (
            "insertion",
            PlantInputs {
                servo: DriveInput::on(1.5, 40.0, 2.5),
                gear: DriveInput::on(0.0, 90.0, 1.0),
                stage: DriveInput::on(180.0, 150.0, 2.0),
            },
            1500u64,
        ),
        (
            "rotation",
            PlantInputs {
                servo: DriveInput::on(1.5, 40.0, 2.5),
                gear: DriveInput::on(40.0, 90.0, 1.0),
                stage: DriveInput::on(180.0, 150.0, 2.0),
            },
            800,
        ),
        (
            "grasp",
            PlantInputs {
                servo: DriveInput::on(6.0, 40.0, 2.5),
                gear: DriveInput::on(40.0, 90.0, 1.0),
                stage: DriveInput::on(180.0, 150.0, 2.0),
            },
            1000,
        ),
        (
            "release",
            PlantInputs {
                servo: off,
                gear: DriveInput::on(0.0, 90.0, 1.0),
                stage: DriveInput::on(0.0, 150.0, 2.0),
            },
            1700,
        ),
    ];
    let cycle_ms: u64 = phases.iter().map(|p| p.2).sum();
    let cycles = 40;
    let dt = DurationNs::from_ms(1);
    let simulated = (cycles * cycle_ms) as f64 * 1e-3;
    println!(
        "plant @1 kHz, {} sub-steps/step, {cycles} insertion → rotation → grasp → release cycles:",
        1_000_000 / cfg.sim.max_substep_ns
    );
    // The plant alone, then with the clearances exact every step, then with them tracked
    // against a 0 mm floor as the harness's ground-truth interference check does.
    let mut tracker = ClearanceTracker::new();
    for (label, mode) in [
        ("plant alone", 0),
        ("clearances exact every step", 1),
        ("clearances tracked (floor 0 mm)", 2),
    ] {
        let mut plant = Plant::new(&cfg);
        let start = Instant::now();
        let mut steps = 0u64;
        for _ in 0..cycles {
            for (_, inp, ms) in &phases {
                for _ in 0..*ms {
                    plant.step(dt, inp);
                    match mode {
                        1 => {
                            black_box(plant.clearances().finger_finger_mm);
                        }
                        2 => {
                            let s = plant.state();
                            let th = s.fingers.map(|f| f.theta_deg);
                            let c = tracker.update(plant.geometry(), &th, s.stage.position, 0.0);
                            black_box(c.finger_finger_mm);
                        }
                        _ => {}
                    }
                    steps += 1;
                }
            }
        }
        let wall = start.elapsed().as_secs_f64();
        println!(
            "  {label:32} {simulated:.1} s simulated in {wall:.3} s: {:.0}× real time, {:.0} ns per 1 ms step",
            simulated / wall,
            wall * 1e9 / steps as f64
        );
    }
    let (exact, bounded) = tracker.counts();
    println!(
        "  tracked: finger pairs computed at {exact} of {} steps",
        exact + bounded
    );

    let geo = HandGeometry::new(&cfg);
    let n = 1_000_000u64;
    let start = Instant::now();
    for k in 0..n {
        let t2 = 86.0 + (k % 14) as f64;
        let t3 = -((k % 37) as f64);
        let th = [[0.0, t2, t3], [30.0, t2, t3], [-30.0, t2, t3]];
        black_box(geo.clearances(black_box(&th), black_box(150.0)));
    }
    println!(
        "  {:.0} ns per clearance query (3 fingers, 27 capsule pairs + vent + cavity)",
        start.elapsed().as_secs_f64() * 1e9 / n as f64
    );

    let start = Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        let x = (k % 97) as f64 * 0.1;
        let (d, _, _) = segment_distance_array(
            black_box(&[0.0, 0.0, 0.0]),
            black_box(&[85.0, x, 3.0]),
            black_box(&[10.0, 20.0, -5.0]),
            black_box(&[40.0 - x, -30.0, 60.0]),
        );
        acc += d;
    }
    black_box(acc);
    println!(
        "  {:.1} ns per segment-segment distance",
        start.elapsed().as_secs_f64() * 1e9 / n as f64
    );
    extraction(&cfg);
    penetration_queries(&cfg);
}

/// The shipped extraction cycle (insert side by side, spread, down the viscera's flank,
/// grasp, pull out, release) with contact and without.
fn extraction(cfg: &TwinConfig) {
    let on = |gear: f64, stroke: f64, depth: f64, servo: f64, stage: f64| PlantInputs {
        servo: DriveInput::on(stroke, servo, 3.0),
        gear: DriveInput::on(gear, 90.0, 3.0),
        stage: DriveInput::on(depth, stage, 3.0),
    };
    let phases = [
        (on(60.0, 2.1, 0.0, 35.0, 100.0), 1000u64),
        (on(60.0, 2.1, 170.0, 35.0, 100.0), 2000),
        (on(60.0, 0.0, 170.0, 35.0, 100.0), 1000),
        (on(0.0, 0.0, 170.0, 35.0, 100.0), 1500),
        (on(0.0, 0.0, 230.0, 35.0, 100.0), 1000),
        (on(0.0, 1.4, 230.0, 5.0, 100.0), 1500),
        (on(0.0, 1.4, 0.0, 5.0, 60.0), 4500),
        (on(0.0, 0.0, 0.0, 20.0, 60.0), 1000),
    ];
    let cycle_ms: u64 = phases.iter().map(|p| p.1).sum();
    let cycles = 20;
    println!(
        "extraction cycle ({:.1} s) × {cycles}:",
        cycle_ms as f64 * 1e-3
    );
    for contact in [false, true] {
        let mut cfg = cfg.clone();
        cfg.sim.contact = contact;
        let start = Instant::now();
        let mut out = 0.0;
        let (mut pull, mut lowest) = (0.0f64, f64::INFINITY);
        for _ in 0..cycles {
            let mut plant = Plant::new(&cfg);
            for (inp, ms) in &phases {
                for _ in 0..*ms {
                    plant.step(DurationNs::from_ms(1), inp);
                    let g = &plant.state().grasp;
                    pull = pull.max(g.stage_load_n);
                    lowest = lowest.min(g.viscera_depth_mm);
                }
            }
            out = plant.state().grasp.viscera_depth_mm;
        }
        let wall = start.elapsed().as_secs_f64();
        let simulated = (cycles * cycle_ms) as f64 * 1e-3;
        println!(
            "  contact {:3}  {:.0}× real time, {:.0} ns per 1 ms step; viscera top out to \
             {lowest:.1} mm, ends at {out:.1} mm; peak pull on the stage {pull:.2} N",
            if contact { "on" } else { "off" },
            simulated / wall,
            wall * 1e9 / (cycles * cycle_ms) as f64
        );
    }
}

/// One knuckle against the viscera: the hand-written query against parry's GJK/EPA on a
/// convex mesh of the ellipsoid (why the twin does not use parry here).
fn penetration_queries(cfg: &TwinConfig) {
    let model = ContactModel::new(cfg);
    let hull = model.viscera_mesh(32, 64).expect("ellipsoid hull");
    let id = Pose::translation(0.0, 0.0, 0.0);
    let n = 100_000u64;
    let seg = |k: u64| {
        let x = 28.0 + (k % 7) as f64;
        ([x, 0.5, 215.0], [x + 4.0, 0.5, 185.0])
    };
    let start = Instant::now();
    for k in 0..n {
        let (p, q) = seg(k);
        black_box(model.penetration(black_box(&p), black_box(&q), 4.0, 0.0));
    }
    let mine = start.elapsed().as_secs_f64() * 1e9 / n as f64;
    let start = Instant::now();
    for k in 0..n / 10 {
        let (p, q) = seg(k);
        let cap = Capsule::new(
            PVec::new(p[0], p[1], p[2]),
            PVec::new(q[0], q[1], q[2]),
            4.0,
        );
        black_box(query::contact(&id, &cap, &id, &hull, 0.0).ok());
    }
    let parry = start.elapsed().as_secs_f64() * 1e9 / (n / 10) as f64;
    println!(
        "  capsule–viscera depth: {mine:.0} ns hand-written, {parry:.0} ns parry (convex mesh, {} vertices); \
         at 9 knuckles per 1 ms step (one evaluation per tick): {:.2} µs vs {:.1} µs",
        hull.points().len(),
        9.0 * mine * 1e-3,
        9.0 * parry * 1e-3
    );
}
