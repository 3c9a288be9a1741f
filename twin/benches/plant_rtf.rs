//! Real-time factor of the plant at 1 kHz through scripted insertion → rotation → grasp →
//! release cycles: alone, with exact clearances every step, and with tracked clearances;
//! ns per step and per clearance query.

use hil_time::DurationNs;
use std::hint::black_box;
use std::time::Instant;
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
}
