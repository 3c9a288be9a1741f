//! The plant: servo + roller + three tendons + sprung fingers, the gear drive, the stage.
//!
//! Integrated by linearly implicit (backward) Euler at sub-steps of at most
//! `sim.max_substep_ns` (1 ms: one per firmware tick); [`Plant::step`] may be called with
//! any `dt`.
//!
//! # Integration
//! Each sub-step evaluates the tendons and the contacts once, at the state it starts from
//! (the same evaluation gives the state shown after the previous step), with their
//! derivatives: the tendon's stiffness `k_t·g·gᵀ` and damping, the drives' speed and
//! position loops, and the contacts' stiffness and damping in each finger's joint space
//! ([`FingerLinear`](super::contact::FingerLinear)). The new rates solve
//! `(M + h·D + h²·K)·v′ = M·v + h·(F + D·v)`: the three fingers' 2×2 blocks coupled to the
//! roller through the tendons, solved by eliminating each finger (a Schur complement on
//! the roller); the gear, the stage and the viscera each alone. Positions follow as
//! `x′ = x + h·v′`. Stiff modes (the distal joint on its tendon, ~3 krad/s at full bend; the
//! servo's speed loop, 3000 rad/s; the stage's, 2500 rad/s; a sticking friction bristle)
//! are then damped rather than unstable at 1 ms, where explicit sub-steps needed 200 µs.
//! The switches the linearisation cannot see are decided per step: a joint is held on its
//! chamfer stop while the solution pushes into it (an active set, re-solved until it
//! settles); a drive whose output would end the step beyond its current limit is solved
//! at the limit; a bristle that would slip within the step is linearised as slipping.
//! The loops' integrals take the error at the step's end (backward Euler), so a drive
//! reaching its speed limit within one step does not wind up over it.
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
    Bristles, ContactForces, ContactLinear, ContactModel, HandPose, KnuckleContact, VisceraLoad,
    VisceraState,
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

impl Axis {
    /// Back on `lo`…`hi` where a step passed it, no longer moving outward.
    fn keep_within(&mut self, lo: f64, hi: f64) {
        if self.pos > hi {
            self.pos = hi;
            self.vel = self.vel.min(0.0);
        } else if self.pos < lo {
            self.pos = lo;
            self.vel = self.vel.max(0.0);
        }
    }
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
    bristles: Bristles,
    /// (sin, cos) of each finger's θ1 at the gear angle with these bits.
    theta1_trig: core::cell::Cell<Option<(u64, Theta1Trig)>>,
    joints: [[Joint; 2]; 3],
    /// Tendons and contact at the current state: evaluated once, for the state shown after
    /// a step and for the next sub-step.
    now: Now,
    /// Whether `now` is of the current state and faults.
    now_fresh: bool,
    /// The joints the last sub-step held on their chamfer stops.
    held_on_stop: [[bool; 2]; 3],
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
/// while the output is not saturated. `gains` = `[kp, v_cap, vel, kv, e_max]`.
fn loop_effort(
    integ: &mut f64,
    h: f64,
    enabled: bool,
    err: f64,
    [kp, v_cap, vel, kv, e_max]: [f64; 5],
) -> Loop {
    if !enabled {
        *integ = 0.0;
        return Loop::default();
    }
    let v_demand = kp * err;
    let v_cmd = v_demand.clamp(-v_cap, v_cap);
    let e = v_cmd - vel;
    // The integral over the step, backward Euler: out = kv·(e′ + Ki·(I + h·e′)), linearised
    // about now (∂out/∂e = kv·(1 + Ki·h)); the position loop adds kp while not speed-capped.
    let out = kv * (e + SPEED_LOOP_KI_PER_S * (*integ + h * e));
    let de = kv * (1.0 + SPEED_LOOP_KI_PER_S * h);
    let kp_live = if v_demand.abs() < v_cap { kp } else { 0.0 };
    Loop {
        out,
        de: [-de * kp_live, -de],
        e_max,
        v_cmd,
        kp_live,
    }
}

/// A drive loop's output now and how it changes over a step, for the implicit step.
#[derive(Debug, Clone, Copy, Default)]
struct Loop {
    /// Unclamped output now.
    out: f64,
    /// Its derivatives by position and by speed.
    de: [f64; 2],
    /// The current limit's bound on it.
    e_max: f64,
    /// The speed the position loop asks for now.
    v_cmd: f64,
    /// The position gain while the speed is not capped (else 0).
    kp_live: f64,
}

impl Loop {
    /// The effort now (clamped).
    fn effort(&self) -> f64 {
        self.out.clamp(-self.e_max, self.e_max)
    }

    /// Where the output, moved on by `dx` and `dv`, hits the current limit: that limit.
    fn saturates(&self, dx: f64, dv: f64) -> Option<f64> {
        let e = self.out + self.de[0] * dx + self.de[1] * dv;
        (e.abs() > self.e_max).then(|| self.e_max.copysign(e))
    }

    /// The loop held at effort `e` (saturated: no derivatives).
    fn held_at(e: f64) -> Self {
        Self {
            out: e,
            de: [0.0; 2],
            e_max: f64::INFINITY,
            ..Self::default()
        }
    }

    /// The speed loop's integral after a step that ended at speed `v_new`, or left where
    /// it was while the output saturates (anti-windup).
    fn integrate(&self, integ: &mut f64, h: f64, v_new: f64, v_old: f64) {
        if self.e_max == 0.0 || self.saturates(h * v_new, v_new - v_old).is_some() {
            return;
        }
        *integ += h * (self.v_cmd - self.kp_live * h * v_new - v_new);
    }
}

/// New speed of an axis of mass (or inertia) `m` at speed `v` after `h` seconds under its
/// drive `lp` and `load`, linearly implicit in the drive's derivatives:
/// `m·(v′ − v) = h·(E + E_v·(v′ − v) + E_x·h·v′ + load)`, or at the current limit where
/// the drive ends the step saturated.
fn implicit_axis(m: f64, v: f64, h: f64, lp: &Loop, load: f64) -> f64 {
    let de = lp.de;
    let lin = (m * v + h * (lp.out + load) - h * de[1] * v) / (m - h * de[1] - h * h * de[0]);
    match lp.saturates(h * lin, lin - v) {
        None => lin,
        Some(e) => v + h * (e + load) / m,
    }
}

fn dot2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// A tendon at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct TendonNow {
    /// Stroke of the pose (eq. 3), mm.
    stroke_mm: f64,
    /// ∂stroke/∂θ2, ∂stroke/∂θ3, mm/rad.
    grad: [f64; 2],
    /// Reel − stroke − slack, mm (≤ 0: slack).
    stretch_mm: f64,
    /// Its rate, mm/s.
    rate_mm_s: f64,
    /// Tension, N (0 slack or broken).
    tension_n: f64,
}

/// What a [`HandPose`] refers to.
struct PoseParts {
    points_mm: [[[f64; 3]; 4]; 3],
    axes: [[f64; 3]; 3],
    yaw_sin_cos: [(f64, f64); 3],
    same_as: [Option<usize>; 3],
    omega_rad_s: [[f64; 2]; 3],
    depth_mm: f64,
    depth_rate_mm_s: f64,
}

impl PoseParts {
    fn pose(&self) -> HandPose<'_> {
        HandPose {
            points_mm: &self.points_mm,
            axes: &self.axes,
            yaw_sin_cos: &self.yaw_sin_cos,
            same_as: self.same_as,
            omega_rad_s: &self.omega_rad_s,
            depth_mm: self.depth_mm,
            depth_rate_mm_s: self.depth_rate_mm_s,
        }
    }
}

/// Tendons and contact at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Now {
    tendon: [TendonNow; 3],
    forces: ContactForces,
    linear: ContactLinear,
}

/// One finger's rows of the implicit step, solved for the roller's unknown speed w′:
/// ω′ = y − z·w′; its terms in the roller's row: `servo_row·ω′`, `servo_diag·w′`, and
/// `servo_rhs` on the right.
#[derive(Debug, Clone, Copy, Default)]
struct FingerBlock {
    y: [f64; 2],
    z: [f64; 2],
    /// The rows as built, before any joint was held on its stop: `(A, b, c)`.
    rows: ([[f64; 2]; 2], [f64; 2], [f64; 2]),
    servo_row: [f64; 2],
    servo_diag: f64,
    servo_rhs: f64,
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
            bristles: Bristles::default(),
            theta1_trig: core::cell::Cell::new(None),
            joints: [[joint(0), joint(1)]; 3],
            now: Now::default(),
            now_fresh: false,
            held_on_stop: [[false; 2]; 3],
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
        self.now_fresh = false;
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

    /// Whether fingers `a` and `b` are in exactly the same state, tendon, contact and faults
    /// (then one finger's step is the other's).
    fn same_finger(&self, a: usize, b: usize) -> bool {
        let bits = |j: &[Joint; 2]| j.map(|j| (j.theta_rad.to_bits(), j.omega_rad_s.to_bits()));
        let n = &self.now;
        let torque = |f: usize| n.forces.joint_torque_n_mm[f].map(f64::to_bits);
        let lin = |f: usize| {
            let l = &n.linear[f];
            let m = |m: &[[f64; 2]; 2]| m.map(|r| r.map(f64::to_bits));
            (
                m(&l.stiffness_n_mm_per_rad),
                m(&l.damping_n_mm_s_per_rad),
                l.axial_n_mm_per_mm.map(f64::to_bits),
            )
        };
        bits(&self.joints[a]) == bits(&self.joints[b])
            && torque(a) == torque(b)
            && lin(a) == lin(b)
            && self.faults.tendon_slack_mm[a].to_bits() == self.faults.tendon_slack_mm[b].to_bits()
            && self.faults.tendon_broken[a] == self.faults.tendon_broken[b]
    }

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

    /// Each tendon at the current state: stroke, its gradient, tension.
    fn tendons_now(&self, trig: &[JointTrig; 3]) -> [TendonNow; 3] {
        let p = &self.p;
        let reel = p.roller_r * self.servo.pos;
        let reel_rate = p.roller_r * self.servo.vel;
        let mut out = [TendonNow::default(); 3];
        for f in 0..3 {
            let same = |g: usize| {
                let bits =
                    |j: &[Joint; 2]| j.map(|j| (j.theta_rad.to_bits(), j.omega_rad_s.to_bits()));
                bits(&self.joints[g]) == bits(&self.joints[f])
                    && self.faults.tendon_slack_mm[g].to_bits()
                        == self.faults.tendon_slack_mm[f].to_bits()
                    && self.faults.tendon_broken[g] == self.faults.tendon_broken[f]
            };
            if f > 0 && same(f - 1) {
                out[f] = out[f - 1];
                continue;
            }
            let [j2, j3] = self.joints[f];
            let u = core::f64::consts::FRAC_PI_2 - j2.theta_rad;
            let v = -j3.theta_rad;
            let (su_cu, sv_cv) = trig[f];
            let (stroke_mm, grad) = self.tendon.stroke_and_gradient_trig(u, v, su_cu, sv_cv);
            let stretch_mm = reel - stroke_mm - self.faults.tendon_slack_mm[f];
            let rate_mm_s = reel_rate - grad[0] * j2.omega_rad_s - grad[1] * j3.omega_rad_s;
            let tension_n = if self.faults.tendon_broken[f] || stretch_mm <= 0.0 {
                0.0
            } else {
                (p.k_t * stretch_mm + p.c_t * rate_mm_s).max(0.0)
            };
            out[f] = TendonNow {
                stroke_mm,
                grad,
                stretch_mm,
                rate_mm_s,
                tension_n,
            };
        }
        out
    }

    /// Evaluates tendons and contact at the current state into `now`.
    fn evaluate_now(&mut self, detail: Option<&mut [[KnuckleContact; 3]; 3]>) {
        let trig = self.joint_trig();
        self.now.tendon = self.tendons_now(&trig);
        self.now_fresh = true;
        if !self.p.contact || self.stage.pos + self.p.reach_mm <= self.p.vent_z0_mm {
            // Wholly outside the carcass: no contact.
            self.now.forces = ContactForces::default();
            self.now.linear = ContactLinear::default();
            if let Some(d) = detail {
                *d = [[KnuckleContact::default(); 3]; 3];
            }
        } else {
            // Written in place (they are large): the pose is built first, then the fields
            // it does not borrow are filled.
            let parts = self.pose_parts(&trig);
            let horizon_s = self.p.max_substep_ns as f64 * 1e-9;
            self.contact.evaluate(
                &parts.pose(),
                &self.viscera,
                &self.bristles,
                horizon_s,
                &mut self.now.forces,
                &mut self.now.linear,
                detail,
            );
        }
        self.bristles = self.now.forces.bristles_mm;
    }

    /// The hand as contact needs it, at the current joints, gear and stage.
    fn pose_parts(&self, trig: &[JointTrig; 3]) -> PoseParts {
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
        PoseParts {
            points_mm: points,
            axes,
            yaw_sin_cos: kin.mounts.map(|m| m.sin_cos_yaw()),
            same_as,
            omega_rad_s: self.joints.map(|j| j.map(|j| j.omega_rad_s)),
            depth_mm: self.stage.pos,
            depth_rate_mm_s: self.stage.vel,
        }
    }

    /// One sub-step of `h` seconds: linearly implicit Euler (see the module's § Integration).
    fn substep(&mut self, h: f64, inp: &PlantInputs) {
        if !self.now_fresh {
            self.evaluate_now(None);
        }
        self.now_fresh = false;
        self.step_gear(h, &inp.gear);
        self.step_stage(h, &inp.stage);
        let axial_mm_s = self.stage.vel - self.viscera.v_mm_s;
        let omega = self.step_fingers_and_servo(h, &inp.servo, axial_mm_s);
        let now = &self.now;
        self.bristles = self.contact.advance_bristles(
            &now.linear,
            &now.forces.bristles_mm,
            &omega,
            axial_mm_s,
            h,
        );
        let held = self.contact.held(&now.forces.finger_viscera_n);
        let mut load = VisceraLoad {
            axial_n: now.forces.viscera_axial_n,
            ..VisceraLoad::default()
        };
        for (lin, om) in now.linear.iter().zip(&omega) {
            load.stiffness_n_per_mm += lin.viscera_stiffness_n_per_mm;
            load.damping_n_s_per_mm += lin.viscera_damping_n_s_per_mm;
            load.push_n += h * dot2(&lin.axial_n_mm_per_mm, om);
        }
        load.push_n += h * load.stiffness_n_per_mm * self.stage.vel;
        self.contact
            .step_viscera(&mut self.viscera, h, &load, self.stage.pos, held);
    }

    /// The gear drive: its speed loop implicit, the side fingers' load negligible.
    fn step_gear(&mut self, h: f64, gi: &DriveInput) {
        let p = &self.p;
        let tmax = p.gear_kt_out * gi.current_limit_a.max(0.0);
        let target = gi.target.clamp(p.gear_lo_deg, p.gear_hi_deg);
        let w_cap = gi.speed_limit.max(0.0).min(p.gear_wmax_deg_s).to_radians();
        let w = self.gear.vel.to_radians();
        let lp = loop_effort(
            &mut self.gear.integ,
            h,
            gi.enabled,
            (target - self.gear.pos).to_radians(),
            [p.gear_kp, w_cap, w, p.gear_kv, tmax],
        );
        self.gear.effort = lp.effort();
        if self.faults.gear_stall || !gi.enabled {
            self.gear.vel = 0.0;
            return;
        }
        let w_new = implicit_axis(p.gear_j, w, h, &lp, 0.0);
        lp.integrate(&mut self.gear.integ, h, w_new, w);
        self.gear.vel = w_new.to_degrees();
        self.gear.pos += h * self.gear.vel;
        self.gear.keep_within(p.gear_lo_deg, p.gear_hi_deg);
    }

    /// The stage: its speed loop implicit, the contacts' axial load explicit.
    fn step_stage(&mut self, h: f64, sti: &DriveInput) {
        let p = &self.p;
        let fmax = p.stage_kf * sti.current_limit_a.max(0.0);
        let target = sti.target.clamp(0.0, p.stage_max);
        let v_cap = sti.speed_limit.max(0.0).min(p.stage_vmax);
        let lp = loop_effort(
            &mut self.stage.integ,
            h,
            sti.enabled,
            target - self.stage.pos,
            [p.stage_kp, v_cap, self.stage.vel, p.stage_kv, fmax],
        );
        self.stage.effort = lp.effort();
        if self.faults.stage_stall || !sti.enabled {
            self.stage.vel = 0.0;
            return;
        }
        let load = self.now.forces.hand_axial_n;
        let v_new = implicit_axis(p.stage_m, self.stage.vel, h, &lp, load);
        lp.integrate(&mut self.stage.integ, h, v_new, self.stage.vel);
        self.stage.vel = v_new;
        self.stage.pos += h * self.stage.vel;
        self.stage.keep_within(0.0, p.stage_max);
    }

    /// The fingers and the servo, coupled by the tendons: one linear solve for the new
    /// joint rates and roller speed (each finger's 2×2 block, the roller by its Schur
    /// complement), then positions, stops and reel limits. Returns the joints' new rates.
    fn step_fingers_and_servo(
        &mut self,
        h: f64,
        si: &DriveInput,
        axial_mm_s: f64,
    ) -> [[f64; 2]; 3] {
        let p = &self.p;
        let reel = p.roller_r * self.servo.pos;
        let tmax = p.servo_tmax.min(p.servo_kt * si.current_limit_a.max(0.0));
        let target = si.target.clamp(p.reel_lo, p.reel_hi);
        let w_cap = (si.speed_limit.max(0.0) / p.roller_r).min(p.servo_wmax);
        let lp = loop_effort(
            &mut self.servo.integ,
            h,
            si.enabled,
            (target - reel) / p.roller_r,
            [p.servo_kp, w_cap, self.servo.vel, p.servo_kv, tmax],
        );
        self.servo.effort = lp.effort();
        // The joints held on their stops: those the last step left there, then (rarely more
        // than one round) any the solution pushes into a stop or pulls off one.
        let mut held = self.held_on_stop;
        let mut blocks = [FingerBlock::default(); 3];
        let mut w_new = 0.0;
        for _ in 0..4 {
            for f in 0..3 {
                blocks[f] = if f > 0 && held[f] == held[f - 1] && self.same_finger(f - 1, f) {
                    blocks[f - 1]
                } else {
                    self.finger_block(f, h, axial_mm_s, held[f])
                };
            }
            w_new = if self.faults.servo_stall {
                // Locked: the loop winds up against the lock (its current rises to the limit).
                0.0
            } else {
                let w = self.roller_speed(h, &lp, &blocks);
                match lp.saturates(h * w, w - self.servo.vel) {
                    None => w,
                    Some(e) => self.roller_speed(h, &Loop::held_at(e), &blocks),
                }
            };
            let next = core::array::from_fn(|f| self.on_stop(&blocks[f], f, w_new, held[f]));
            if next == held {
                break;
            }
            held = next;
        }
        self.held_on_stop = held;
        lp.integrate(&mut self.servo.integ, h, w_new, self.servo.vel);
        let omega = blocks.map(|blk| [0, 1].map(|k| blk.y[k] - blk.z[k] * w_new));
        self.move_fingers_and_roller(h, &omega, w_new);
        self.joints.map(|j| j.map(|j| j.omega_rad_s))
    }

    /// The joints and the roller at their new rates for `h` seconds, put back on a chamfer
    /// stop (speed reversed × restitution) or the reel's limit where they pass it.
    fn move_fingers_and_roller(&mut self, h: f64, omega: &[[f64; 2]; 3], w_new: f64) {
        let p = &self.p;
        for (f, om) in omega.iter().enumerate() {
            for (k, joint) in self.joints[f].iter_mut().enumerate() {
                joint.omega_rad_s = om[k];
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
        self.servo.vel = w_new;
        self.servo.pos += h * w_new;
        self.servo
            .keep_within(p.reel_lo / p.roller_r, p.reel_hi / p.roller_r);
    }

    /// The roller's new speed: `J·(w′ − w) = h·(E − R·ΣT − b·w′)`, the drive `lp` and the
    /// tensions linearised, each finger eliminated (ω′ = y − z·w′).
    fn roller_speed(&self, h: f64, lp: &Loop, blocks: &[FingerBlock; 3]) -> f64 {
        let p = &self.p;
        let w = self.servo.vel;
        let de = lp.de;
        let mut a = p.servo_j + h * (p.servo_b - de[1]) - h * h * de[0];
        let mut b = p.servo_j * w - h * de[1] * w + h * lp.out;
        for blk in blocks {
            a += blk.servo_diag - dot2(&blk.servo_row, &blk.z);
            b += blk.servo_rhs - dot2(&blk.servo_row, &blk.y);
        }
        b / a
    }

    /// Finger `f`'s rows of the implicit step: `A·ω′ + c·w′ = b`, solved as `ω′ = y − z·w′`,
    /// and its terms in the roller's row; `axial_mm_s` is the hand's speed into the viscera.
    /// A joint `held` on its chamfer stop has rate 0 (so the other joint does not move as
    /// if it could give).
    fn finger_block(&self, f: usize, h: f64, axial_mm_s: f64, held: [bool; 2]) -> FingerBlock {
        let p = &self.p;
        let t = &self.now.tendon[f];
        let lin = &self.now.linear[f];
        let tau_c = &self.now.forces.joint_torque_n_mm[f];
        let joints = &self.joints[f];
        let taut = if t.tension_n > 0.0 { 1.0 } else { 0.0 };
        // ΔT = (h·k_t + c_t)·q′ − c_t·q, q = R·w − g·ω the tendon's rate.
        let kc = taut * (h * p.k_t + p.c_t);
        let arm = t.grad.map(|g| (-g).max(p.min_arm));
        let mut a = [[0.0; 2]; 2];
        let mut b = [0.0; 2];
        let mut c = [0.0; 2];
        for k in 0..2 {
            let om = joints[k].omega_rad_s;
            let spring = p.k_spring[k] * (p.preload_rad + p.rest_rad[k] - joints[k].theta_rad);
            let tau = -t.tension_n * arm[k] + spring - p.damping[k] * om + tau_c[k];
            let d_om: f64 = (0..2)
                .map(|j| lin.damping_n_mm_s_per_rad[k][j] * joints[j].omega_rad_s)
                .sum();
            b[k] = p.inertia[k] * om
                + h * (tau + p.damping[k] * om + d_om + taut * arm[k] * p.c_t * t.rate_mm_s)
                - h * h * lin.axial_n_mm_per_mm[k] * axial_mm_s;
            c[k] = h * arm[k] * p.roller_r * kc;
            for (j, a_kj) in a[k].iter_mut().enumerate() {
                let diag = if j == k {
                    p.inertia[k] + h * (p.damping[k] + h * p.k_spring[k])
                } else {
                    0.0
                };
                *a_kj = diag
                    + h * (h * lin.stiffness_n_mm_per_rad[k][j] + lin.damping_n_mm_s_per_rad[k][j])
                    - h * arm[k] * kc * t.grad[j];
            }
        }
        let solve = |a: &[[f64; 2]; 2], r: [f64; 2]| {
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            [
                (a[1][1] * r[0] - a[0][1] * r[1]) / det,
                (a[0][0] * r[1] - a[1][0] * r[0]) / det,
            ]
        };
        let rows = (a, b, c);
        let mut servo_row = t.grad.map(|g| -h * p.roller_r * kc * g);
        for k in 0..2 {
            if held[k] {
                a[k] = [0.0; 2];
                a[k][k] = 1.0;
                b[k] = 0.0;
                c[k] = 0.0;
                servo_row[k] = 0.0;
            }
        }
        FingerBlock {
            y: solve(&a, b),
            z: solve(&a, c),
            rows,
            servo_row,
            servo_diag: h * p.roller_r * p.roller_r * kc,
            servo_rhs: h * p.roller_r * (taut * p.c_t * t.rate_mm_s - t.tension_n),
        }
    }

    /// Which joints of finger `f` the solution `blk` (roller at `w_new`) leaves on their stops:
    /// a free joint on a stop that it would move further into, and a held one whose own row
    /// would not move it off.
    fn on_stop(&self, blk: &FingerBlock, f: usize, w_new: f64, held: [bool; 2]) -> [bool; 2] {
        let p = &self.p;
        let omega = [0, 1].map(|k| blk.y[k] - blk.z[k] * w_new);
        let (a, b, c) = &blk.rows;
        core::array::from_fn(|k| {
            let theta = self.joints[f][k].theta_rad;
            let (hi, lo) = (theta >= p.lim_hi[k], theta <= p.lim_lo[k]);
            let free = if held[k] {
                // Its own row with the other joint as solved.
                let j = 1 - k;
                (b[k] - c[k] * w_new - a[k][j] * omega[j]) / a[k][k]
            } else {
                omega[k]
            };
            (hi && free > 0.0) || (lo && free < 0.0)
        })
    }

    /// The state shown after a step: tendons and contact evaluated at the end (kept in
    /// `now` for the next sub-step), energies, readings.
    fn refresh_state(&mut self) {
        let mut knuckles = [[KnuckleContact::default(); 3]; 3];
        self.evaluate_now(Some(&mut knuckles));
        let p = &self.p;
        let theta1 = HandKinematics::theta1_deg_for_gear(self.gear.pos);
        let mut spring = 0.0;
        let mut tendon_e = 0.0;
        let mut kinetic = 0.0;
        let reel = p.roller_r * self.servo.pos;
        for (f, theta1) in theta1.iter().enumerate() {
            let [j2, j3] = self.joints[f];
            let t = &self.now.tendon[f];
            if t.stretch_mm > 0.0 && !self.faults.tendon_broken[f] {
                tendon_e += 0.5 * p.k_t * t.stretch_mm * t.stretch_mm;
            }
            for (k, j) in self.joints[f].iter().enumerate() {
                let wind = p.preload_rad + p.rest_rad[k] - j.theta_rad;
                spring += 0.5 * p.k_spring[k] * wind * wind;
                kinetic += 0.5 * p.inertia[k] * j.omega_rad_s * j.omega_rad_s;
            }
            self.state.fingers[f] = FingerState {
                theta_deg: [
                    *theta1,
                    j2.theta_rad.to_degrees(),
                    j3.theta_rad.to_degrees(),
                ],
                omega_deg_s: [j2.omega_rad_s.to_degrees(), j3.omega_rad_s.to_degrees()],
                stroke_mm: t.stroke_mm,
                tension_n: t.tension_n,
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
        let forces = self.now.forces;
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
