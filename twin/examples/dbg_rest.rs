//! Scratch: clearances during insertion.
use twin::model::{DriveInput, Plant, PlantInputs, TwinConfig};
use twin::time::DurationNs;
fn main() {
    let cfg = TwinConfig::default();
    let mut p = Plant::new(&cfg);
    let mut inp = PlantInputs {
        servo: DriveInput { enabled: true, target: 3.0, speed_limit: 10.0, current_limit_a: 2.5 },
        gear: DriveInput { enabled: true, target: 60.0, speed_limit: 90.0, current_limit_a: 2.0 },
        stage: DriveInput::default(),
    };
    for _ in 0..2000 { p.step(DurationNs::from_ms(1), &inp); }
    let g = p.geometry().clone();
    inp.stage = DriveInput { enabled: true, target: 200.0, speed_limit: 100.0, current_limit_a: 2.0 };
    for i in 0..2200 {
        p.step(DurationNs::from_ms(1), &inp);
        if i % 100 == 0 {
            let s = p.state();
            let th = [s.fingers[0].theta_deg, s.fingers[1].theta_deg, s.fingers[2].theta_deg];
            let pts = g.kinematics().chain_points_hand_mm(&th);
            let tips: Vec<String> = pts.iter().map(|f| format!("({:.1},{:.1},{:.1})", f[3].x, f[3].y, f[3].z)).collect();
            println!("depth {:6.1} th {:?} vent {:?} cav {:?} tips {:?}", s.stage.position, th[1].map(|x| (x * 10.0).round() / 10.0), s.clearances.vent_mm.map(|v| (v * 100.0).round() / 100.0), s.clearances.cavity_mm.map(|v| (v * 100.0).round() / 100.0), tips);
        }
    }
}
