//! The bridge from measured signals to the twin's kinematic model, so interference is
//! checked from what the bus says (the same code runs against real boards), and from the
//! twin's ground truth when the target is the twin.

use twin::Twin;
use twin::model::{ClearanceTracker, HandGeometry, TwinConfig};

use crate::observe::{GraspObserved, Observed};
use crate::scenario::model::Scenario;

/// Clearances from a pose: finger–finger and the nearer of vent rim and cavity wall.
pub fn clearances_mm(
    geometry: &HandGeometry,
    theta_deg: &[[f64; 3]; 3],
    depth_mm: f64,
) -> (f64, f64) {
    let c = geometry.clearances(theta_deg, depth_mm);
    (c.finger_finger_mm, carcass_mm(c.vent_mm, c.cavity_mm))
}

/// The hand geometry the checks use (the twin's default configuration: the real hand's
/// dimensions from the paper).
pub fn default_geometry() -> HandGeometry {
    HandGeometry::new(&TwinConfig::default())
}

/// The hand of `scenario`: its carcass and its `twin:` values on the defaults, which the
/// clearances a scenario's checks measure are taken against.
pub fn geometry(scenario: &Scenario) -> HandGeometry {
    let model = scenario
        .twin_model(&TwinConfig::default())
        .unwrap_or_else(|_| scenario.carcass.twin_config());
    HandGeometry::new(&model)
}

/// Recomputes the clearances of `obs` from its measured angles and depth.
pub fn update_clearances(geometry: &HandGeometry, obs: &mut Observed) {
    let (f, c) = clearances_mm(geometry, &obs.theta_deg, obs.stage.position);
    obs.finger_clearance_mm = f;
    obs.carcass_clearance_mm = c;
}

/// The twin's ground truth, as if every sensor were perfect. The finger–finger clearance
/// comes from `tracker`: exact wherever it could be below `floor_mm` (the interference
/// check's limit), else a lower bound that is at least the floor, so the check's verdict
/// is the one exact clearances would give.
pub fn truth(twin: &Twin, tracker: &mut ClearanceTracker, floor_mm: f64) -> Observed {
    let s = twin.plant().state();
    let mut o = Observed::default();
    for (i, f) in s.fingers.iter().enumerate() {
        o.theta_deg[i] = f.theta_deg;
        o.theta_seen[i] = true;
    }
    o.servo.position = s.servo.position;
    o.servo.speed = s.servo.speed;
    o.servo.current_a = s.servo.current_a.abs();
    o.gear.position = s.gear.position;
    o.stage.position = s.stage.position;
    for d in [&mut o.servo, &mut o.gear, &mut o.stage] {
        d.seen = true;
    }
    o.tension_n = s.fingers.iter().map(|f| f.tension_n).fold(0.0, f64::max);
    o.grasp = grasp(&s.grasp);
    let c = tracker.update(
        twin.plant().geometry(),
        &o.theta_deg,
        o.stage.position,
        floor_mm,
    );
    o.finger_clearance_mm = c.finger_finger_mm;
    o.carcass_clearance_mm = carcass_mm(c.vent_mm, c.cavity_mm);
    o
}

/// The nearer of vent rim and cavity wall; infinite when the hand is in neither.
fn carcass_mm(vent_mm: Option<f64>, cavity_mm: Option<f64>) -> f64 {
    match (vent_mm, cavity_mm) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => f64::INFINITY,
    }
}

/// The twin's grasp state as the harness observes it.
fn grasp(g: &twin::model::GraspState) -> GraspObserved {
    let add = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    GraspObserved {
        grip_n: g.grip_n,
        contact_n: g.contact_n,
        torque_n_mm: g.joint_torque_n_mm,
        viscera_depth_mm: g.viscera_depth_mm,
        slip_mm: g.viscera_slip_mm,
        held: g.held,
        known: true,
        contact_seen: true,
        arrows: g
            .knuckles
            .map(|f| f.map(|k| (k.point_mm, add(k.viscera_force_n, k.wall_force_n)))),
    }
}
