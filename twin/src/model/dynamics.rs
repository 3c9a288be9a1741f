//! The plant: servo + roller + three tendons + sprung fingers, the gear drive, the stage.
//!
//! Integrated by semi-implicit (symplectic) Euler at sub-steps of at most
//! `sim.max_substep_ns`; [`Plant::step`] may be called with any `dt`.
//!
//! # Finger joints (θ2, θ3 of each finger, D-H, rad)
//! `I_j·θ̈_j = τ_tendon,j + τ_spring,j − c_j·θ̇_j`, with a diagonal inertia (the knuckles
//! are light and slow against the tendon; the coupling inertia is neglected), no gravity
//! (the hand's orientation is the robot's business).
//! - spring: `τ_spring,j = k_j·(preload + θ_rest,j − θ_j)`, pushing toward the rest
//!   posture, which is the upper chamfer stop of both joints.
//! - tendon: tension `T = max(0, k_t·e + c_t·ė)` while the stretch
//!   `e = reel − stroke(θ) − slack` is positive, else 0 (a tendon cannot push);
//!   `τ_tendon,j = −T·max(−∂S/∂θ_j, r_min)` (see `TendonConfig::min_lever_arm_mm`).
//! - chamfer stops: after each sub-step a joint beyond its range is put back on the
//!   limit and its speed reversed × restitution (0 by default: inelastic). The stops
//!   are therefore never exceeded, by construction.
//!
//! # Servo (one roller, three tendons)
//! A position servo: commanded speed `clamp(k_p·error, ±speed limit)`, torque
//! `clamp(k_v·(ω_cmd − ω), ±min(τ_max, k_t·I_limit))`, `J·ω̇ = τ − R·ΣT − b·ω`. Disabled it
//! gives no torque: the springs pull the fingers back to rest and the tensions
//! back-drive the roller until friction stops it.
//!
//! # Gear drive and stage
//! The same cascade for the side fingers' gear angle γ (θ1 = ±γ) and the stage depth.
//! Disabled, the gear drive holds by gearbox friction (a 100:1 gearbox is not
//! back-drivable by the side fingers' negligible load) and the stage holds by its brake.
//!
//! # Faults
//! [`PlantFaults`]: a stalled drive is locked where it is (its current then rises to the
//! limit as the loop winds up); tendon slack adds free length; a broken tendon carries
//! no tension.

use super::config::TwinConfig;
use super::contact::{
    Bristles, ContactForces, ContactModel, HandPose, KnuckleContact, VisceraState,
};
use super::geometry::{Clearances, HandGeometry};
use super::kinematics::HandKinematics;
use super::tendon::TendonModel;
use hil_time::{DurationNs, TimeNs};
use serde::Serialize;

/// The command to one drive.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveInput {
    /// Whether the drive is powered.
    pub enabled: bool,
    /// Target: servo = stroke in mm (reeled in, +); gear = side-finger θ1 in deg;
    /// stage = depth in mm.
    pub target: f64,
    /// Speed limit in target units per second (mm/s, deg/s, mm/s); capped by the drive.
    pub speed_limit: f64,
    /// Current limit, A.
    pub current_limit_a: f64,
}

impl DriveInput {
    /// A powered drive told to go to `target` at up to `speed_limit`, drawing up to
    /// `current_limit_a`.
    pub const fn on(target: f64, speed_limit: f64, current_limit_a: f64) -> Self {
        Self {
            enabled: true,
            target,
            speed_limit,
            current_limit_a,
        }
    }
}

/// Commands to all drives for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantInputs {
    /// Bending servo.
    pub servo: DriveInput,
    /// Rotation (gear) motor.
    pub gear: DriveInput,
    /// Insertion stage.
    pub stage: DriveInput,
}

/// Injected faults.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantFaults {
    /// The servo output is mechanically locked.
    pub servo_stall: bool,
    /// Extra free tendon length per finger, mm (a slipped anchor or stretched wire).
    pub tendon_slack_mm: [f64; 3],
    /// The tendon of a finger is broken.
    pub tendon_broken: [bool; 3],
    /// The gear train is jammed.
    pub gear_stall: bool,
    /// The stage is jammed.
    pub stage_stall: bool,
}

/// What a drive reports.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DriveReading {
    /// Position: servo reel in mm of tendon (+ = reeled in); gear γ in deg; stage mm.
    pub position: f64,
    /// Speed in position units per second.
    pub speed: f64,
    /// Motor current, A (signed with the torque).
    pub current_a: f64,
    /// Powered.
    pub enabled: bool,
    /// Locked by a fault, or pushing at its torque limit without moving.
    pub stalled: bool,
}

/// One finger's state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FingerState {
    /// θ1, θ2, θ3 (D-H), deg.
    pub theta_deg: [f64; 3],
    /// θ̇2, θ̇3, deg/s.
    pub omega_deg_s: [f64; 2],
    /// Stroke of the pose (eq. 3, reeled-in convention), mm.
    pub stroke_mm: f64,
    /// Tendon tension, N.
    pub tension_n: f64,
    /// Whether θ2, θ3 sit on a chamfer stop.
    pub at_stop: [bool; 2],
}

/// Stored energy, N·mm (= mJ).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Energy {
    /// Torsion springs (from their free angle, so including the preload).
    pub spring_n_mm: f64,
    /// Elastic tendon stretch.
    pub tendon_n_mm: f64,
    /// Kinetic energy of joints, roller, gear train, stage and viscera.
    pub kinetic_n_mm: f64,
    /// Elastic energy of the contacts (knuckles in viscera and walls), the connective
    /// tissue and the stretched vent.
    pub contact_n_mm: f64,
}

impl Energy {
    /// Sum.
    pub fn total_n_mm(&self) -> f64 {
        self.spring_n_mm + self.tendon_n_mm + self.kinetic_n_mm + self.contact_n_mm
    }
}

/// The grasp: contact forces, the viscera and whether they are held (see
/// [`contact`](super::contact)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspState {
    /// Whether the cavity holds viscera.
    pub viscera_present: bool,
    /// Total grip force: the fingers' normal forces on the viscera, N.
    pub grip_n: f64,
    /// Per finger (middle, left, right): normal force on the viscera, N.
    pub contact_n: [f64; 3],
    /// Per finger: force of the carcass wall and vent rim, N.
    pub wall_n: [f64; 3],
    /// Contact torque on θ2, θ3 of each finger (the paper's M1–M3, live), N·mm.
    pub joint_torque_n_mm: [[f64; 2]; 3],
    /// Axial load of the contacts on the stage (+ = pushing the hand deeper), N.
    pub stage_load_n: f64,
    /// Carcass depth of the viscera's top below the vent plane, mm (negative: out).
    pub viscera_depth_mm: f64,
    /// The viscera's speed along the insertion axis (+ = deeper), mm/s.
    pub viscera_speed_mm_s: f64,
    /// Axial distance the hand moved against the held viscera, mm.
    pub viscera_slip_mm: f64,
    /// At least two fingers hold the viscera.
    pub held: bool,
    /// The connective tissue still holds the viscera in the cavity.
    pub attached: bool,
    /// Per finger and knuckle: contact point and forces.
    pub knuckles: [[KnuckleContact; 3]; 3],
}

/// Everything observable about the plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlantState {
    /// Simulated time since [`Plant::new`].
    #[serde(serialize_with = "ser_time")]
    pub time: TimeNs,
    /// Middle, left, right.
    pub fingers: [FingerState; 3],
    /// Bending servo (position = reel, mm of tendon).
    pub servo: DriveReading,
    /// Servo output (roller) angle, deg: reel / roller radius.
    pub servo_angle_deg: f64,
    /// Gear motor (position = γ, the left finger's θ1).
    pub gear: DriveReading,
    /// Insertion stage.
    pub stage: DriveReading,
    /// Stored energy.
    pub energy: Energy,
    /// Contact, viscera and grip.
    pub grasp: GraspState,
}

fn ser_time<S: serde::Serializer>(t: &TimeNs, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u64(t.0)
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Joint {
    theta_rad: f64,
    omega_rad_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    pos: f64,
    vel: f64,
    effort: f64,
    /// Integral of the speed-loop error.
    integ: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct Params {
    k_spring: [f64; 2],
    preload_rad: f64,
    rest_rad: [f64; 2],
    inertia: [f64; 2],
    damping: [f64; 2],
    lim_lo: [f64; 2],
    lim_hi: [f64; 2],
    restitution: f64,
    k_t: f64,
    c_t: f64,
    min_arm: f64,
    roller_r: f64,
    servo_j: f64,
    servo_b: f64,
    servo_tmax: f64,
    servo_wmax: f64,
    servo_kt: f64,
    servo_kp: f64,
    servo_kv: f64,
    reel_lo: f64,
    reel_hi: f64,
    gear_j: f64,
    gear_kt_out: f64,
    gear_wmax_deg_s: f64,
    gear_kp: f64,
    gear_kv: f64,
    gear_lo_deg: f64,
    gear_hi_deg: f64,
    stage_m: f64,
    stage_kf: f64,
    stage_vmax: f64,
    stage_kp: f64,
    stage_kv: f64,
    stage_max: f64,
    max_substep_ns: u64,
    /// L1 + L2 + L3: no hand point is farther up the hand frame.
    reach_mm: f64,
    /// Hand-frame height of the vent plane at depth 0.
    vent_z0_mm: f64,
    /// Contact simulated.
    contact: bool,
    /// Distance of the fingers' joint-1 axes from the hand axis.
    mount_radius_mm: f64,
}

/// The steppable plant. Pure and deterministic: same config, inputs and faults give
/// bit-identical states.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    p: Params,
    tendon: TendonModel,
    geometry: HandGeometry,
    contact: ContactModel,
    viscera: VisceraState,
    contact_forces: ContactForces,
    bristles: Bristles,
    /// (sin, cos) of each finger's θ1 at the gear angle with these bits.
    theta1_trig: core::cell::Cell<Option<(u64, Theta1Trig)>>,
    joints: [[Joint; 2]; 3],
    /// The joints as a sub-step found them (to tell identical fingers apart).
    before: [[Joint; 2]; 3],
    tension_n: [f64; 3],
    servo: Axis,
    gear: Axis,
    stage: Axis,
    faults: PlantFaults,
    last_inputs: PlantInputs,
    state: PlantState,
}

const KG_MM2_TO_N_MM_S2: f64 = 1e-3;

/// Fingers whose θ1 differ by less than this (and whose bending joints are identical) meet
/// contact alike: the gear's approach to 0° leaves the side fingers 1e-16…1e-28° off the
/// middle finger's 0 for ever, far below anything contact can resolve.
const SAME_THETA1_DEG: f64 = 1e-9;

/// (sin, cos) of u = π/2 − θ2 and of v = −θ3.
type JointTrig = ((f64, f64), (f64, f64));

/// (sin, cos) of each finger's θ1.
type Theta1Trig = [(f64, f64); 3];
const KG_TO_N_S2_PER_MM: f64 = 1e-3;

/// Integral gain of every drive's speed loop, 1/s. Chosen: 20 (well below the speed
/// loop's own bandwidth, kv/J ≈ 3000 rad/s for the servo).
const SPEED_LOOP_KI_PER_S: f64 = 20.0;

/// Position loop (P, speed-capped) → speed loop (PI), as drive firmware has it. Without the
/// integral a low speed limit would also cap the effort (kv·v_cap) and the drive would
/// stall under load far below its current limit. Anti-windup: the integral only grows
/// while the output is not saturated.
#[expect(clippy::too_many_arguments, reason = "one loop's gains and state")]
fn loop_effort(
    integ: &mut f64,
    h: f64,
    enabled: bool,
    err: f64,
    kp: f64,
    v_cap: f64,
    vel: f64,
    kv: f64,
    e_max: f64,
) -> f64 {
    if !enabled {
        *integ = 0.0;
        return 0.0;
    }
    let v_cmd = (kp * err).clamp(-v_cap, v_cap);
    let e = v_cmd - vel;
    let next = *integ + h * e;
    let out = kv * (e + SPEED_LOOP_KI_PER_S * next);
    if out.abs() < e_max {
        *integ = next;
    }
    out.clamp(-e_max, e_max)
}

impl Plant {
    /// At rest: fingers on their rest stops, tendons just taut, gear at 0 (side fingers'
    /// bending planes through the hand axis), stage at depth 0. The configuration must
    /// have passed [`TwinConfig::validate`].
    pub fn new(cfg: &TwinConfig) -> Self {
        let j = &cfg.joints;
        let f = &cfg.finger;
        let s = &cfg.servo;
        let g = &cfg.gear;
        let st = &cfg.stage;
        let rest = cfg.rest_theta23_deg().map(f64::to_radians);
        let gear_lo_deg = f.theta1_deg.min_deg.max(-f.theta1_deg.max_deg);
        let gear_hi_deg = f.theta1_deg.max_deg.min(-f.theta1_deg.min_deg);
        let p = Params {
            k_spring: [j.spring2_n_mm_per_rad, j.spring3_n_mm_per_rad],
            preload_rad: j.spring_preload_deg.to_radians(),
            rest_rad: rest,
            inertia: [
                j.inertia2_kg_mm2 * KG_MM2_TO_N_MM_S2,
                j.inertia3_kg_mm2 * KG_MM2_TO_N_MM_S2,
            ],
            damping: [j.damping2_n_mm_s_per_rad, j.damping3_n_mm_s_per_rad],
            lim_lo: [
                f.theta2_deg.min_deg.to_radians(),
                f.theta3_deg.min_deg.to_radians(),
            ],
            lim_hi: [
                f.theta2_deg.max_deg.to_radians(),
                f.theta3_deg.max_deg.to_radians(),
            ],
            restitution: j.stop_restitution,
            k_t: cfg.tendon.stiffness_n_per_mm,
            c_t: cfg.tendon.damping_n_s_per_mm,
            min_arm: cfg.tendon.min_lever_arm_mm,
            roller_r: s.roller_radius_mm,
            servo_j: s.inertia_kg_mm2 * KG_MM2_TO_N_MM_S2,
            servo_b: s.friction_n_mm_s_per_rad,
            servo_tmax: s.max_torque_n_mm,
            servo_wmax: s.max_speed_rad_s,
            servo_kt: s.torque_per_amp_n_mm,
            servo_kp: s.position_gain_per_s,
            servo_kv: s.speed_gain_n_mm_s_per_rad,
            reel_lo: s.reel_min_mm,
            reel_hi: s.reel_max_mm,
            gear_j: g.inertia_kg_mm2 * KG_MM2_TO_N_MM_S2,
            gear_kt_out: g.motor_torque_per_amp_n_mm * g.gearbox_ratio * g.efficiency
                / g.spur_ratio,
            gear_wmax_deg_s: (g.motor_no_load_rad_s / (g.gearbox_ratio * g.spur_ratio))
                .to_degrees(),
            gear_kp: g.position_gain_per_s,
            gear_kv: g.speed_gain_n_mm_s_per_rad,
            gear_lo_deg,
            gear_hi_deg,
            stage_m: st.mass_kg * KG_TO_N_S2_PER_MM,
            stage_kf: st.force_per_amp_n,
            stage_vmax: st.max_speed_mm_s,
            stage_kp: st.position_gain_per_s,
            stage_kv: st.speed_gain_n_s_per_mm,
            stage_max: st.depth_max_mm,
            max_substep_ns: cfg.sim.max_substep_ns,
            reach_mm: f.l1_mm + f.l2_mm + f.l3_mm,
            vent_z0_mm: cfg.carcass.vent_z_at_zero_depth_mm,
            contact: cfg.sim.contact,
            mount_radius_mm: cfg.mount.radius_mm,
        };
        let joint = |k| Joint {
            theta_rad: rest[k],
            omega_rad_s: 0.0,
        };
        let geometry = HandGeometry::new(cfg);
        let axis = Axis {
            pos: 0.0,
            vel: 0.0,
            effort: 0.0,
            integ: 0.0,
        };
        let mut plant = Self {
            p,
            tendon: TendonModel::new(cfg),
            geometry,
            contact: ContactModel::new(cfg),
            viscera: VisceraState::default(),
            contact_forces: ContactForces::default(),
            bristles: Bristles::default(),
            theta1_trig: core::cell::Cell::new(None),
            joints: [[joint(0), joint(1)]; 3],
            before: [[joint(0), joint(1)]; 3],
            tension_n: [0.0; 3],
            servo: axis,
            gear: axis,
            stage: axis,
            faults: PlantFaults::default(),
            last_inputs: PlantInputs::default(),
            state: PlantState {
                time: TimeNs::ZERO,
                fingers: [FingerState::default(); 3],
                servo: DriveReading::default(),
                servo_angle_deg: 0.0,
                gear: DriveReading::default(),
                stage: DriveReading::default(),
                energy: Energy::default(),
                grasp: GraspState {
                    viscera_present: cfg.carcass.viscera_present,
                    grip_n: 0.0,
                    contact_n: [0.0; 3],
                    wall_n: [0.0; 3],
                    joint_torque_n_mm: [[0.0; 2]; 3],
                    stage_load_n: 0.0,
                    viscera_depth_mm: cfg.carcass.vent_to_viscera_top_mm,
                    viscera_speed_mm_s: 0.0,
                    viscera_slip_mm: 0.0,
                    held: false,
                    attached: true,
                    knuckles: [[KnuckleContact::default(); 3]; 3],
                },
            },
        };
        plant.refresh_state();
        plant
    }

    /// The state after the last step.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Replaces the injected faults (from the next step on).
    pub fn set_faults(&mut self, faults: PlantFaults) {
        self.faults = faults;
    }

    /// The faults in force.
    pub fn faults(&self) -> &PlantFaults {
        &self.faults
    }

    /// The contact model (viscera and walls).
    pub fn contact(&self) -> &ContactModel {
        &self.contact
    }

    /// The viscera's state.
    pub fn viscera(&self) -> &VisceraState {
        &self.viscera
    }

    /// The hand geometry (for clearance queries on other poses).
    pub fn geometry(&self) -> &HandGeometry {
        &self.geometry
    }

    /// The clearances at the current pose and stage depth, computed on each call (they are
    /// not part of the step: most callers need them far less often than the plant steps;
    /// along a run, [`ClearanceTracker`](super::ClearanceTracker) computes them only where
    /// they can matter).
    pub fn clearances(&self) -> Clearances {
        let thetas = self.state.fingers.map(|f| f.theta_deg);
        self.geometry.clearances(&thetas, self.stage.pos)
    }

    /// Advances by `dt` under `inputs`, in equal sub-steps no longer than the configured
    /// maximum; clearances and readings are refreshed once, at the end.
    pub fn step(&mut self, dt: DurationNs, inputs: &PlantInputs) {
        if dt.0 == 0 {
            return;
        }
        let n = dt.0.div_ceil(self.p.max_substep_ns);
        let h = dt.as_secs_f64() / n as f64;
        for _ in 0..n {
            self.substep(h, inputs);
        }
        self.last_inputs = *inputs;
        self.state.time += dt;
        self.refresh_state();
    }

    /// Whether fingers `a` and `b` enter this sub-step in exactly the same state.
    fn same_finger_inputs(&self, a: usize, b: usize) -> bool {
        let bits = |j: &[Joint; 2]| j.map(|j| (j.theta_rad.to_bits(), j.omega_rad_s.to_bits()));
        let torque = |f: usize| self.contact_forces.joint_torque_n_mm[f].map(f64::to_bits);
        bits(&self.before[a]) == bits(&self.before[b])
            && torque(a) == torque(b)
            && self.faults.tendon_slack_mm[a].to_bits() == self.faults.tendon_slack_mm[b].to_bits()
            && self.faults.tendon_broken[a] == self.faults.tendon_broken[b]
    }

    /// The contact forces at the current joints, gear and stage (none while the hand is
    /// wholly outside the carcass).
    /// (sin, cos) of u = π/2 − θ2 and of v = −θ3 for each finger (eq. 3's angles; the
    /// forward kinematics takes the same numbers), computed once for identical fingers.
    fn joint_trig(&self) -> [JointTrig; 3] {
        let mut trig = [((0.0, 0.0), (0.0, 0.0)); 3];
        for f in 0..3 {
            let bits = |j: &[Joint; 2]| j.map(|j| j.theta_rad.to_bits());
            if let Some(g) = (0..f).find(|&g| bits(&self.joints[g]) == bits(&self.joints[f])) {
                trig[f] = trig[g];
                continue;
            }
            let [j2, j3] = self.joints[f];
            trig[f] = (
                (core::f64::consts::FRAC_PI_2 - j2.theta_rad).sin_cos(),
                (-j3.theta_rad).sin_cos(),
            );
        }
        trig
    }

    fn contacts_now(
        &self,
        h: f64,
        out: &mut ContactForces,
        trig: &[JointTrig; 3],
        detail: Option<&mut [[KnuckleContact; 3]; 3]>,
    ) {
        if !self.p.contact || self.stage.pos + self.p.reach_mm <= self.p.vent_z0_mm {
            *out = ContactForces::default();
            if let Some(d) = detail {
                *d = [[KnuckleContact::default(); 3]; 3];
            }
            return;
        }
        // Each finger in its own frame (the hand frame turned by minus its mount yaw, see
        // `HandPose`): frame 0's points moved so the hand axis is the origin.
        let theta1 = HandKinematics::theta1_deg_for_gear(self.gear.pos).map(|t| t + 0.0);
        let kin = self.geometry.kinematics();
        let mut points = [[[0.0; 3]; 4]; 3];
        let mut axes = [[0.0; 3]; 3];
        let mut same_as = [None; 3];
        // θ1 changes only while the gear turns: its (sin, cos) are kept by the gear's bits.
        let gear_bits = self.gear.pos.to_bits();
        let theta1_trig = match self.theta1_trig.get() {
            Some((bits, t)) if bits == gear_bits => t,
            _ => {
                let t = theta1.map(|t| t.to_radians().sin_cos());
                self.theta1_trig.set(Some((gear_bits, t)));
                t
            }
        };
        for f in 0..3 {
            let shared = (0..f).find(|&g| {
                let bits =
                    |j: &[Joint; 2]| j.map(|j| (j.theta_rad.to_bits(), j.omega_rad_s.to_bits()));
                (theta1[g] - theta1[f]).abs() < SAME_THETA1_DEG
                    && bits(&self.joints[g]) == bits(&self.joints[f])
            });
            if let Some(g) = shared {
                points[f] = points[g];
                axes[f] = axes[g];
                same_as[f] = Some(g);
                continue;
            }
            // θ2 = π/2 − u, θ2 + θ3 = π/2 − (u + v).
            let ((su, cu), (sv, cv)) = trig[f];
            let s_uv = su * cv + cu * sv;
            let c_uv = cu * cv - su * sv;
            let r_mount = self.p.mount_radius_mm;
            points[f] = kin
                .finger
                .chain_points_from_trig(theta1_trig[f], [cu, su, c_uv, s_uv])
                .map(|p| [p[0] - r_mount, p[1], p[2]]);
            let (s, c) = theta1_trig[f];
            axes[f] = [s, -c, 0.0];
        }
        let yaw = kin.mounts.map(|m| m.sin_cos_yaw());
        let omega = self.joints.map(|j| j.map(|j| j.omega_rad_s));
        let pose = HandPose {
            points_mm: &points,
            axes: &axes,
            yaw_sin_cos: &yaw,
            same_as,
            omega_rad_s: &omega,
            depth_mm: self.stage.pos,
            depth_rate_mm_s: self.stage.vel,
        };
        self.contact
            .evaluate(&pose, &self.viscera, &self.bristles, h, out, detail);
    }

    fn substep(&mut self, h: f64, inp: &PlantInputs) {
        self.before = self.joints;
        let trig = self.joint_trig();
        let mut forces = self.contact_forces;
        self.contacts_now(h, &mut forces, &trig, None);
        self.contact_forces = forces;
        self.bristles = self.contact_forces.bristles_mm;
        let p = &self.p;
        let reel = p.roller_r * self.servo.pos;
        let reel_rate = p.roller_r * self.servo.vel;
        let mut load_n_mm = 0.0;
        for (f, &(su_cu, sv_cv)) in trig.iter().enumerate() {
            // The fingers are alike: a finger whose state and faults are bit-for-bit those of
            // the previous one gets the same result without recomputing it (usually all three).
            if f > 0 && self.same_finger_inputs(f - 1, f) {
                self.joints[f] = self.joints[f - 1];
                self.tension_n[f] = self.tension_n[f - 1];
                load_n_mm += self.tension_n[f] * p.roller_r;
                continue;
            }
            let [j2, j3] = self.joints[f];
            let u = core::f64::consts::FRAC_PI_2 - j2.theta_rad;
            let v = -j3.theta_rad;
            let (stroke, g) = self.tendon.stroke_and_gradient_trig(u, v, su_cu, sv_cv);
            let stretch = reel - stroke - self.faults.tendon_slack_mm[f];
            let t = if self.faults.tendon_broken[f] || stretch <= 0.0 {
                0.0
            } else {
                let rate = reel_rate - g[0] * j2.omega_rad_s - g[1] * j3.omega_rad_s;
                (p.k_t * stretch + p.c_t * rate).max(0.0)
            };
            self.tension_n[f] = t;
            load_n_mm += t * p.roller_r;
            for (k, joint) in self.joints[f].iter_mut().enumerate() {
                let arm = (-g[k]).max(p.min_arm);
                let spring = p.k_spring[k] * (p.preload_rad + p.rest_rad[k] - joint.theta_rad);
                let tau = -t * arm + spring - p.damping[k] * joint.omega_rad_s
                    + self.contact_forces.joint_torque_n_mm[f][k];
                joint.omega_rad_s += h * tau / p.inertia[k];
                joint.theta_rad += h * joint.omega_rad_s;
                if joint.theta_rad > p.lim_hi[k] {
                    joint.theta_rad = p.lim_hi[k];
                    if joint.omega_rad_s > 0.0 {
                        joint.omega_rad_s *= -p.restitution;
                    }
                } else if joint.theta_rad < p.lim_lo[k] {
                    joint.theta_rad = p.lim_lo[k];
                    if joint.omega_rad_s < 0.0 {
                        joint.omega_rad_s *= -p.restitution;
                    }
                }
            }
        }

        let si = &inp.servo;
        let tmax = p.servo_tmax.min(p.servo_kt * si.current_limit_a.max(0.0));
        let target = si.target.clamp(p.reel_lo, p.reel_hi);
        let w_cap = (si.speed_limit.max(0.0) / p.roller_r).min(p.servo_wmax);
        self.servo.effort = loop_effort(
            &mut self.servo.integ,
            h,
            si.enabled,
            (target - reel) / p.roller_r,
            p.servo_kp,
            w_cap,
            self.servo.vel,
            p.servo_kv,
            tmax,
        );
        if self.faults.servo_stall {
            self.servo.vel = 0.0;
        } else {
            let acc = (self.servo.effort - load_n_mm - p.servo_b * self.servo.vel) / p.servo_j;
            self.servo.vel += h * acc;
            self.servo.pos += h * self.servo.vel;
            let (lo, hi) = (p.reel_lo / p.roller_r, p.reel_hi / p.roller_r);
            if self.servo.pos > hi {
                self.servo.pos = hi;
                self.servo.vel = self.servo.vel.min(0.0);
            } else if self.servo.pos < lo {
                self.servo.pos = lo;
                self.servo.vel = self.servo.vel.max(0.0);
            }
        }

        let gi = &inp.gear;
        let tmax = p.gear_kt_out * gi.current_limit_a.max(0.0);
        let target = gi.target.clamp(p.gear_lo_deg, p.gear_hi_deg);
        let w_cap = gi.speed_limit.max(0.0).min(p.gear_wmax_deg_s).to_radians();
        self.gear.effort = loop_effort(
            &mut self.gear.integ,
            h,
            gi.enabled,
            (target - self.gear.pos).to_radians(),
            p.gear_kp,
            w_cap,
            self.gear.vel.to_radians(),
            p.gear_kv,
            tmax,
        );
        if self.faults.gear_stall || !gi.enabled {
            self.gear.vel = 0.0;
        } else {
            let acc_deg = (self.gear.effort / p.gear_j).to_degrees();
            self.gear.vel += h * acc_deg;
            self.gear.pos += h * self.gear.vel;
            if self.gear.pos > p.gear_hi_deg {
                self.gear.pos = p.gear_hi_deg;
                self.gear.vel = self.gear.vel.min(0.0);
            } else if self.gear.pos < p.gear_lo_deg {
                self.gear.pos = p.gear_lo_deg;
                self.gear.vel = self.gear.vel.max(0.0);
            }
        }

        let sti = &inp.stage;
        let fmax = p.stage_kf * sti.current_limit_a.max(0.0);
        let target = sti.target.clamp(0.0, p.stage_max);
        let v_cap = sti.speed_limit.max(0.0).min(p.stage_vmax);
        self.stage.effort = loop_effort(
            &mut self.stage.integ,
            h,
            sti.enabled,
            target - self.stage.pos,
            p.stage_kp,
            v_cap,
            self.stage.vel,
            p.stage_kv,
            fmax,
        );
        if self.faults.stage_stall || !sti.enabled {
            self.stage.vel = 0.0;
        } else {
            let load = self.contact_forces.hand_axial_n;
            self.stage.vel += h * (self.stage.effort + load) / p.stage_m;
            self.stage.pos += h * self.stage.vel;
            if self.stage.pos > p.stage_max {
                self.stage.pos = p.stage_max;
                self.stage.vel = self.stage.vel.min(0.0);
            } else if self.stage.pos < 0.0 {
                self.stage.pos = 0.0;
                self.stage.vel = self.stage.vel.max(0.0);
            }
        }

        let held = self.contact.held(&self.contact_forces.finger_viscera_n);
        self.contact.step_viscera(
            &mut self.viscera,
            h,
            self.contact_forces.viscera_axial_n,
            self.stage.pos,
            held,
        );
    }

    fn refresh_state(&mut self) {
        let p = &self.p;
        let theta1 = HandKinematics::theta1_deg_for_gear(self.gear.pos);
        let mut spring = 0.0;
        let mut tendon_e = 0.0;
        let mut kinetic = 0.0;
        let reel = p.roller_r * self.servo.pos;
        let mut thetas = [[0.0; 3]; 3];
        let mut strokes = [0.0; 3];
        for f in 0..3 {
            let [j2, j3] = self.joints[f];
            // A finger in the previous one's pose (usually all three) has its stroke.
            let same_pose = |g: usize| {
                self.joints[g].map(|j| j.theta_rad.to_bits())
                    == [j2, j3].map(|j| j.theta_rad.to_bits())
            };
            let stroke = if f > 0 && same_pose(f - 1) {
                strokes[f - 1]
            } else {
                self.tendon
                    .stroke_rad(core::f64::consts::FRAC_PI_2 - j2.theta_rad, -j3.theta_rad)
            };
            strokes[f] = stroke;
            let stretch = reel - stroke - self.faults.tendon_slack_mm[f];
            if stretch > 0.0 && !self.faults.tendon_broken[f] {
                tendon_e += 0.5 * p.k_t * stretch * stretch;
            }
            for (k, j) in self.joints[f].iter().enumerate() {
                let wind = p.preload_rad + p.rest_rad[k] - j.theta_rad;
                spring += 0.5 * p.k_spring[k] * wind * wind;
                kinetic += 0.5 * p.inertia[k] * j.omega_rad_s * j.omega_rad_s;
            }
            thetas[f] = [
                theta1[f],
                j2.theta_rad.to_degrees(),
                j3.theta_rad.to_degrees(),
            ];
            self.state.fingers[f] = FingerState {
                theta_deg: thetas[f],
                omega_deg_s: [j2.omega_rad_s.to_degrees(), j3.omega_rad_s.to_degrees()],
                stroke_mm: stroke,
                tension_n: self.tension_n[f],
                at_stop: [0, 1].map(|k| {
                    let t = self.joints[f][k].theta_rad;
                    t <= p.lim_lo[k] || t >= p.lim_hi[k]
                }),
            };
        }
        let gear_w = self.gear.vel.to_radians();
        let m_v = self.contact.viscera_mass_kg() * KG_TO_N_S2_PER_MM;
        kinetic += 0.5 * p.servo_j * self.servo.vel * self.servo.vel
            + 0.5 * p.gear_j * gear_w * gear_w
            + 0.5 * p.stage_m * self.stage.vel * self.stage.vel
            + 0.5 * m_v * self.viscera.v_mm_s * self.viscera.v_mm_s;
        let mut forces = ContactForces::default();
        let mut knuckles = [[KnuckleContact::default(); 3]; 3];
        let trig = self.joint_trig();
        self.contacts_now(0.0, &mut forces, &trig, Some(&mut knuckles));
        let (_, body_e) = if self.contact.viscera_present() {
            self.contact.body_forces(&self.viscera)
        } else {
            (0.0, 0.0)
        };
        self.state.energy = Energy {
            spring_n_mm: spring,
            tendon_n_mm: tendon_e,
            kinetic_n_mm: kinetic,
            contact_n_mm: forces.energy_n_mm + body_e,
        };
        self.state.grasp = self.grasp_state(&forces, knuckles);
        let inp = &self.last_inputs;
        let s_tmax = p
            .servo_tmax
            .min(p.servo_kt * inp.servo.current_limit_a.max(0.0));
        self.state.servo = DriveReading {
            position: reel,
            speed: p.roller_r * self.servo.vel,
            current_a: self.servo.effort / p.servo_kt,
            enabled: inp.servo.enabled,
            stalled: stalled(
                self.faults.servo_stall,
                inp.servo.enabled,
                self.servo.effort,
                s_tmax,
                self.servo.vel,
            ),
        };
        self.state.servo_angle_deg = self.servo.pos.to_degrees();
        self.state.gear =
            linear_reading(&self.gear, &inp.gear, p.gear_kt_out, self.faults.gear_stall);
        self.state.stage =
            linear_reading(&self.stage, &inp.stage, p.stage_kf, self.faults.stage_stall);
    }
}

impl Plant {
    fn grasp_state(
        &self,
        forces: &ContactForces,
        knuckles: [[KnuckleContact; 3]; 3],
    ) -> GraspState {
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        GraspState {
            viscera_present: self.contact.viscera_present(),
            grip_n: forces.grip_n(),
            contact_n: forces.finger_viscera_n,
            wall_n: knuckles.map(|f| f.iter().map(|k| norm(&k.wall_force_n)).sum()),
            joint_torque_n_mm: forces.joint_torque_n_mm,
            stage_load_n: forces.hand_axial_n,
            viscera_depth_mm: self.contact.viscera_top_mm(self.viscera.u_mm),
            viscera_speed_mm_s: self.viscera.v_mm_s,
            viscera_slip_mm: self.viscera.slip_mm,
            held: self.contact.held(&forces.finger_viscera_n),
            attached: self.viscera.attached,
            knuckles,
        }
    }
}

/// What the gear or the stage drive reports: its axis, the current its effort draws (`k`:
/// torque or force per ampere), and whether it is stalled at its current limit.
fn linear_reading(ax: &Axis, input: &DriveInput, k: f64, stall_fault: bool) -> DriveReading {
    let effort_max = k * input.current_limit_a.max(0.0);
    DriveReading {
        position: ax.pos,
        speed: ax.vel,
        current_a: ax.effort / k,
        enabled: input.enabled,
        stalled: stalled(stall_fault, input.enabled, ax.effort, effort_max, ax.vel),
    }
}

/// A drive is stalled when told to (an injected fault), or when it pushes at its current
/// limit and does not move.
fn stalled(fault: bool, enabled: bool, effort: f64, effort_max: f64, vel: f64) -> bool {
    fault || (enabled && effort_max > 0.0 && effort.abs() >= 0.999 * effort_max && vel.abs() < 1e-3)
}
