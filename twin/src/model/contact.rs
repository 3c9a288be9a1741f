//! Contact: the knuckles against the viscera and the carcass walls, the viscera against the
//! connective tissue that holds them and the vent they leave through.
//!
//! Pure functions of the pose, the rates and the viscera's state; [`Plant`](super::Plant)
//! calls [`ContactModel::evaluate`] once per sub-step and feeds the result back as joint
//! torques, a load on the stage and the viscera's own motion, with the forces' derivatives
//! ([`FingerLinear`]) for its implicit step.
//!
//! # Frames
//! The carcass frame of [`geometry`](super::geometry): z along the insertion axis, the vent
//! plane at z = 0, the cavity at z > 0; a hand-frame point is at carcass z = z_hand + depth −
//! `vent_z_at_zero_depth_mm`. The viscera are an ellipsoid on the axis (semi-axes a, a, c),
//! its top `vent_to_viscera_top_mm` + u below the vent: u is the viscera's displacement
//! along +z (deeper), 0 where the connective tissue holds them at rest. They move along the
//! axis only (one degree of freedom).
//!
//! # Knuckle–viscera (Hunt–Crossley)
//! Each knuckle is the capsule of [`geometry`](super::geometry). Its penetration δ = r − d,
//! with d the distance from the capsule axis to the ellipsoid, taken at the axis point that
//! is deepest in the ellipsoid's unit-sphere space (x ↦ S·x, S = diag(1/a, 1/a, 1/c)) and
//! measured to first order: d = (|S·x| − 1)·|S·x| / |S²·x| (exact for a sphere; the normal is
//! S²·x / |S²·x|). This query is written by hand because it is a few dozen flops (~37 ns):
//! parry's GJK/EPA on a convex mesh of the ellipsoid gives the same depth (a test compares
//! them) at ~59 µs per knuckle (the `plant_rtf` bench prints both), 9 knuckles per 1 ms step.
//!
//! Normal force `F_n = max(0, k·δ^1.5·(1 + α·δ̇))`. Friction is an elasto-plastic spring
//! (a "bristle") per knuckle: its stretch z grows with the sliding velocity v_t of the
//! knuckle point over the viscera (z ← z + v_t·h, kept in the tangent plane), the force is
//! `F_t = −k_s·z`, and where |F_t| would exceed μ·F_n the bristle slips (|z| is cut back
//! to μ·F_n / k_s). It sticks without creep, unlike a regularised Coulomb law (a damper
//! μ·F_n / v_s). The plant steps it implicitly: the force the step applies is
//! `−k_s·(z + h·v_t′)` with the joints' new rates (a sticking bristle is a stiff spring in
//! the solve; one that would slip within the step, at today's sliding speed, adds no
//! stiffness), then [`ContactModel::advance_bristles`] moves z on by `h·v_t′` and cuts it
//! back. Both act at the axis point; joint j feels
//! `τ_j = a_j · ((p − o_j) × F)` (Jᵀ·F, a_j the joint axis, o_j the joint), the stage the
//! axial component, the viscera the opposite.
//!
//! # Knuckle–wall (Kelvin–Voigt)
//! The cavity wall (a cylinder) and the vent rim (a round hole in the plane z = 0) push a
//! knuckle radially inward with `k_w·δ + c_w·δ̇` (≥ 0), at the segment point farthest out
//! (cavity) or where the segment axis crosses the vent plane (rim). No wall friction.
//!
//! # Viscera
//! `m·ü = F_knuckles + F_attachment + F_vent − c_v·u̇`:
//! - attachment: `−k_a·u` until a pull (u < 0) of `attachment_detach_n` tears the tissue
//!   loose (for good); pushed deeper (u > 0) the cavity floor answers with the same spring;
//! - vent: where the ellipsoid crosses the vent plane, its section radius r_s stretches the
//!   rim by e = r_s − r_vent > 0: energy ½·k_v·e², force `−k_v·e·∂r_s/∂u` (resists the wide
//!   part coming in, pushes it out once past the equator) plus rim friction
//!   `μ_v·k_v·e` against the motion.
//!
//! # Grip, hold and slip
//! Grip force = sum over fingers of the knuckles' normal forces on the viscera. A finger holds
//! with at least `hold_min_n`; the viscera are *held* while two fingers or more hold. Slip is
//! the axial distance the hand moves against the viscera while they are held.

use super::config::TwinConfig;
use super::geometry::{dot, lerp, sub};
use rapier3d_f64::parry::math::Vector as PVec;
use rapier3d_f64::parry::shape::ConvexPolyhedron;
use serde::Serialize;

/// What one knuckle touches.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct KnuckleContact {
    /// Contact point (on the knuckle axis), hand frame, mm.
    pub point_mm: [f64; 3],
    /// Force of the viscera on the knuckle (normal + friction), hand frame, N.
    pub viscera_force_n: [f64; 3],
    /// Its normal part, N (≥ 0; 0 = no contact).
    pub viscera_normal_n: f64,
    /// Force of the carcass wall or vent rim on the knuckle, hand frame, N.
    pub wall_force_n: [f64; 3],
}

/// The viscera's own state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VisceraState {
    /// Displacement along +z (deeper) from where the connective tissue holds them, mm.
    pub u_mm: f64,
    /// Its rate, mm/s.
    pub v_mm_s: f64,
    /// Still held by the connective tissue.
    pub attached: bool,
    /// Axial distance the hand moved against the viscera since they were last taken hold
    /// of, mm (kept once they are let go).
    pub slip_mm: f64,
    /// Hand depth minus u when the hold began (`None` while not held).
    pub hold_ref_mm: Option<f64>,
}

impl Default for VisceraState {
    fn default() -> Self {
        Self {
            u_mm: 0.0,
            v_mm_s: 0.0,
            attached: true,
            slip_mm: 0.0,
            hold_ref_mm: None,
        }
    }
}

/// Everything contact produced in one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForces {
    /// Contact torque on θ2, θ3 of each finger (positive increases the angle), N·mm.
    pub joint_torque_n_mm: [[f64; 2]; 3],
    /// Sum of the normal forces on the viscera, per finger, N.
    pub finger_viscera_n: [f64; 3],
    /// Axial (+z, deeper) force of all contacts on the hand, N.
    pub hand_axial_n: f64,
    /// Axial force of the knuckles on the viscera, N.
    pub viscera_axial_n: f64,
    /// Elastic energy stored in the contacts (viscera, walls, friction bristles), N·mm.
    pub energy_n_mm: f64,
    /// The friction bristles after this evaluation, `[finger][knuckle]`, mm.
    pub bristles_mm: Bristles,
}

/// Friction bristle stretch per finger and knuckle (each finger's own frame), mm.
pub type Bristles = [[[f64; 3]; 3]; 3];

/// What the plant's implicit step needs of one finger's contacts: how their torques on θ2,
/// θ3 change with the joints' motion (the forces linearised at the evaluation), and each
/// knuckle's contact point to advance its friction bristle with the joints' new rates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FingerLinear {
    /// −∂τ/∂θ of the contacts, `[θ2, θ3]²`, N·mm/rad.
    pub stiffness_n_mm_per_rad: [[f64; 2]; 2],
    /// −∂τ/∂θ̇ of the contacts, N·mm·s/rad.
    pub damping_n_mm_s_per_rad: [[f64; 2]; 2],
    /// −∂τ/∂z: the torque change per mm the hand moves deeper against the viscera, N·mm/mm
    /// (also the viscera's axial force change per radian of each joint, N/rad).
    pub axial_n_mm_per_mm: [f64; 2],
    /// −∂F_z/∂u of this finger's knuckles on the viscera, N/mm.
    pub viscera_stiffness_n_per_mm: f64,
    /// −∂F_z/∂u̇ of them, N·s/mm.
    pub viscera_damping_n_s_per_mm: f64,
    knuckles: [KnuckleLinear; 3],
}

/// One knuckle's contact with the viscera, for its bristle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct KnuckleLinear {
    /// The knuckle touches the viscera (its bristle advances; else it is 0).
    touching: bool,
    /// ∂p/∂θ2, ∂p/∂θ3 of the contact point (own frame, mm/rad; 0 for a joint distal to it).
    jac_mm_per_rad: [[f64; 3]; 2],
    /// The viscera's outward normal there.
    normal: [f64; 3],
    /// Longest stretch the normal force lets the bristle hold (μ·F_n / k_s), mm.
    cap_mm: f64,
}

/// [`FingerLinear`] of each finger.
pub type ContactLinear = [FingerLinear; 3];

/// What the knuckles do to the viscera over one step, for [`ContactModel::step_viscera`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VisceraLoad {
    /// Their axial force now (+ = deeper), N.
    pub axial_n: f64,
    /// Its stiffness against the viscera's own motion, N/mm.
    pub stiffness_n_per_mm: f64,
    /// Its damping, N·s/mm.
    pub damping_n_s_per_mm: f64,
    /// What the hand's motion over the step adds (the joints' new rates and the stage's
    /// new speed through that stiffness, times h), N.
    pub push_n: f64,
}

impl ContactForces {
    /// Total grip force, N.
    pub fn grip_n(&self) -> f64 {
        self.finger_viscera_n.iter().sum()
    }
}

/// The hand at one instant, as contact needs it. Each finger is given in its own frame: the
/// hand frame turned about the hand axis by minus the finger's mount yaw (so the finger's
/// frame 0 sits on the x axis, x pointing at the hand axis). The viscera and the carcass are
/// axisymmetric, so fingers in the same pose meet the same contact in their own frames: it is
/// computed once and shared bit for bit, like the plant's identical fingers.
#[derive(Debug, Clone, Copy)]
pub struct HandPose<'a> {
    /// Base, joint 2, joint 3 and tip of each finger, in its own frame, mm.
    pub points_mm: &'a [[[f64; 3]; 4]; 3],
    /// Each finger's θ2/θ3 axis in its own frame (unit vector; positive rotation increases θ).
    pub axes: &'a [[f64; 3]; 3],
    /// (sin, cos) of each finger's mount yaw: its frame to the hand frame.
    pub yaw_sin_cos: &'a [(f64, f64); 3],
    /// A finger whose points, axis and rates are those of an earlier one (its index).
    pub same_as: [Option<usize>; 3],
    /// θ̇2, θ̇3 of each finger.
    pub omega_rad_s: &'a [[f64; 2]; 3],
    /// Stage depth, mm.
    pub depth_mm: f64,
    /// Stage speed, mm/s.
    pub depth_rate_mm_s: f64,
}

/// One finger's contact, in its own frame.
#[derive(Debug, Clone, Copy, Default)]
struct FingerContact {
    torque_n_mm: [f64; 2],
    viscera_n: f64,
    hand_axial_n: f64,
    viscera_axial_n: f64,
    energy_n_mm: f64,
    bristles_mm: [[f64; 3]; 3],
}

fn rotate(v: &[f64; 3], (s, c): (f64, f64)) -> [f64; 3] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// The contact model's parameters, from [`TwinConfig`].
#[derive(Debug, Clone, PartialEq)]
pub struct ContactModel {
    present: bool,
    inv_semi: [f64; 3],
    inv_semi2: [f64; 3],
    semi: [f64; 3],
    top0_mm: f64,
    vent_r_mm: f64,
    cavity_r_mm: f64,
    vent_z0_mm: f64,
    radii_mm: [f64; 3],
    k_hc: f64,
    alpha: f64,
    mu: f64,
    k_bristle: f64,
    mass_n_s2_per_mm: f64,
    drag: f64,
    k_attach: f64,
    detach_n: f64,
    k_vent: f64,
    mu_vent: f64,
    k_wall: f64,
    c_wall: f64,
    hold_min_n: f64,
}

#[inline(always)]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn scale(a: &[f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

#[inline(always)]
fn add(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

impl ContactModel {
    /// From the configuration (which must have passed [`TwinConfig::validate`]).
    pub fn new(cfg: &TwinConfig) -> Self {
        let c = &cfg.carcass;
        let t = &cfg.tissue;
        let semi = c.viscera_semi_axes_mm;
        let volume_mm3 = 4.0 / 3.0 * core::f64::consts::PI * semi[0] * semi[1] * semi[2];
        // kg/m³ · mm³ = 1e-9 kg; 1 kg = 1e-3 N·s²/mm.
        let mass_kg = t.viscera_density_kg_m3 * volume_mm3 * 1e-9;
        let k = &cfg.knuckles;
        Self {
            present: c.viscera_present,
            inv_semi: semi.map(|a| 1.0 / a),
            inv_semi2: semi.map(|a| 1.0 / (a * a)),
            semi,
            top0_mm: c.vent_to_viscera_top_mm,
            vent_r_mm: c.vent_width_mm / 2.0,
            cavity_r_mm: c.cavity_width_mm / 2.0,
            vent_z0_mm: c.vent_z_at_zero_depth_mm,
            radii_mm: [k.base_radius_mm, k.middle_radius_mm, k.distal_radius_mm],
            k_hc: t.viscera_stiffness_n_per_mm1_5,
            alpha: t.viscera_damping_s_per_mm,
            mu: t.friction_coefficient,
            k_bristle: t.friction_stiffness_n_per_mm,
            mass_n_s2_per_mm: mass_kg * 1e-3,
            drag: t.viscera_drag_n_s_per_mm,
            k_attach: t.attachment_stiffness_n_per_mm,
            detach_n: t.attachment_detach_n,
            k_vent: t.vent_stiffness_n_per_mm,
            mu_vent: t.vent_friction_coefficient,
            k_wall: t.wall_stiffness_n_per_mm,
            c_wall: t.wall_damping_n_s_per_mm,
            hold_min_n: t.hold_min_n,
        }
    }

    /// Whether there are viscera in the cavity.
    pub fn viscera_present(&self) -> bool {
        self.present
    }

    /// Semi-axes of the viscera ellipsoid (x, y, z), mm.
    pub fn viscera_semi_axes_mm(&self) -> [f64; 3] {
        self.semi
    }

    /// A convex mesh of the viscera at rest (carcass frame, mm) through `rings` + 1 rings of
    /// `segments` surface points each: the reference the tests and the bench put parry's
    /// contact query on. `None` for a degenerate mesh (too few points).
    pub fn viscera_mesh(&self, rings: u32, segments: u32) -> Option<ConvexPolyhedron> {
        let [a, b, c] = self.semi;
        let zc = self.top0_mm + c;
        let mut points = Vec::with_capacity(((rings + 1) * segments) as usize);
        for i in 0..=rings {
            let v = core::f64::consts::PI * f64::from(i) / f64::from(rings);
            for j in 0..segments {
                let u = 2.0 * core::f64::consts::PI * f64::from(j) / f64::from(segments);
                points.push(PVec::new(
                    a * v.sin() * u.cos(),
                    b * v.sin() * u.sin(),
                    zc - c * v.cos(),
                ));
            }
        }
        ConvexPolyhedron::from_convex_hull(&points)
    }

    /// Carcass z of the viscera's top for a displacement `u_mm`.
    pub fn viscera_top_mm(&self, u_mm: f64) -> f64 {
        self.top0_mm + u_mm
    }

    /// The viscera's mass, kg.
    pub fn viscera_mass_kg(&self) -> f64 {
        self.mass_n_s2_per_mm * 1e3
    }

    /// Whether the per-finger normal forces amount to a hold ([`held`]).
    pub fn held(&self, finger_viscera_n: &[f64; 3]) -> bool {
        held(finger_viscera_n, self.hold_min_n)
    }

    /// The contact forces at one instant, into `out` (overwritten), with their linearisation
    /// for the plant's implicit step into `linear`. The friction bristles are read as they
    /// stand (projected on the current tangent planes, cut back to what friction holds);
    /// [`ContactModel::advance_bristles`] moves them on. With `detail`, also each knuckle's
    /// contact point and forces in the hand frame (`[finger][knuckle]`: base, middle,
    /// distal), for the state. `horizon_s` is the step the linearisation is for (a bristle
    /// that would slip within it is linearised as slipping).
    #[expect(clippy::too_many_arguments, reason = "inputs and the three outputs")]
    pub fn evaluate(
        &self,
        hand: &HandPose<'_>,
        viscera: &VisceraState,
        bristles: &Bristles,
        horizon_s: f64,
        out: &mut ContactForces,
        linear: &mut ContactLinear,
        mut detail: Option<&mut [[KnuckleContact; 3]; 3]>,
    ) {
        out.hand_axial_n = 0.0;
        out.viscera_axial_n = 0.0;
        out.energy_n_mm = 0.0;
        // Each finger's sums (hand axial, viscera axial, energy), for one shared by another.
        let mut sums = [[0.0; 3]; 3];
        // The knuckles' detail in each finger's own frame, kept only when asked for.
        let mut local = detail
            .is_some()
            .then(|| [[KnuckleContact::default(); 3]; 3]);
        for f in 0..3 {
            match (0..f).find(|&g| self.same_inputs(hand, bristles, f, g)) {
                Some(g) => {
                    out.joint_torque_n_mm[f] = out.joint_torque_n_mm[g];
                    out.finger_viscera_n[f] = out.finger_viscera_n[g];
                    out.bristles_mm[f] = out.bristles_mm[g];
                    linear[f] = linear[g];
                    sums[f] = sums[g];
                    if let Some(l) = local.as_mut() {
                        l[f] = l[g];
                    }
                }
                None => {
                    let knuckles = local.as_mut().map(|l| &mut l[f]);
                    linear[f] = FingerLinear::default();
                    let fc = self.finger(
                        hand,
                        horizon_s,
                        viscera,
                        &bristles[f],
                        f,
                        &mut linear[f],
                        knuckles,
                    );
                    out.joint_torque_n_mm[f] = fc.torque_n_mm;
                    out.finger_viscera_n[f] = fc.viscera_n;
                    out.bristles_mm[f] = fc.bristles_mm;
                    sums[f] = [fc.hand_axial_n, fc.viscera_axial_n, fc.energy_n_mm];
                }
            }
            if let (Some(d), Some(l)) = (detail.as_deref_mut(), local.as_ref()) {
                let yaw = hand.yaw_sin_cos[f];
                d[f] = l[f].map(|k| KnuckleContact {
                    point_mm: rotate(&k.point_mm, yaw),
                    viscera_force_n: rotate(&k.viscera_force_n, yaw),
                    viscera_normal_n: k.viscera_normal_n,
                    wall_force_n: rotate(&k.wall_force_n, yaw),
                });
            }
            out.hand_axial_n += sums[f][0];
            out.viscera_axial_n += sums[f][1];
            out.energy_n_mm += sums[f][2];
        }
    }

    /// The friction bristles after `h` seconds of sliding from `bristles` (as
    /// [`ContactModel::evaluate`] left them): each advances by the tangential velocity of
    /// its contact point over the viscera, from the joints' new rates `omega_rad_s` and the
    /// hand's axial speed against the viscera `axial_mm_s`, and is cut back to what the
    /// evaluated normal force holds.
    pub fn advance_bristles(
        &self,
        linear: &ContactLinear,
        bristles: &Bristles,
        omega_rad_s: &[[f64; 2]; 3],
        axial_mm_s: f64,
        h: f64,
    ) -> Bristles {
        let mut next = [[[0.0; 3]; 3]; 3];
        for f in 0..3 {
            for (k, kl) in linear[f].knuckles.iter().enumerate() {
                if !kl.touching {
                    continue;
                }
                let [j2, j3] = kl.jac_mm_per_rad;
                let [w2, w3] = omega_rad_s[f];
                let v = add(
                    &add(&scale(&j2, w2), &scale(&j3, w3)),
                    &[0.0, 0.0, axial_mm_s],
                );
                let n = &kl.normal;
                let v_t = sub(&v, &scale(n, dot(&v, n)));
                let mut z = add(&bristles[f][k], &scale(&v_t, h));
                let stretch = dot(&z, &z).sqrt();
                if stretch > kl.cap_mm {
                    z = scale(&z, kl.cap_mm / stretch);
                }
                next[f][k] = z;
            }
        }
        next
    }

    /// Whether fingers `f` and `g` meet contact in exactly the same state (own frames): the
    /// caller marks a finger that shares another's pose and rates (`HandPose::same_as`), and
    /// their friction bristles must agree to the bit as well.
    fn same_inputs(&self, hand: &HandPose<'_>, bristles: &Bristles, f: usize, g: usize) -> bool {
        hand.same_as[f] == Some(g)
            && bristles[f].map(|z| z.map(f64::to_bits)) == bristles[g].map(|z| z.map(f64::to_bits))
    }

    /// One finger's contacts, in its own frame (each knuckle's into `knuckles` when given),
    /// linearised into `linear`.
    #[expect(
        clippy::too_many_arguments,
        reason = "the pose, the viscera and the outputs"
    )]
    fn finger(
        &self,
        hand: &HandPose<'_>,
        horizon_s: f64,
        viscera: &VisceraState,
        bristles: &[[f64; 3]; 3],
        f: usize,
        linear: &mut FingerLinear,
        mut knuckles: Option<&mut [KnuckleContact; 3]>,
    ) -> FingerContact {
        let mut out = FingerContact::default();
        let off = hand.depth_mm - self.vent_z0_mm;
        let top = self.viscera_top_mm(viscera.u_mm);
        let centre_z = top + self.semi[2];
        let pts = &hand.points_mm[f];
        for k in 0..3 {
            let a = pts[k];
            let b = pts[k + 1];
            let r = self.radii_mm[k];
            let ca = [a[0], a[1], a[2] + off];
            let cb = [b[0], b[1], b[2] + off];
            let mut kc = KnuckleContact::default();
            let touching = (self.present && ca[2].max(cb[2]) + r > top)
                .then(|| self.viscera_depth(&ca, &cb, r, centre_z))
                .flatten();
            if let Some((s, delta, n)) = touching {
                let p = lerp(&a, &b, s);
                let (force, fn_) = self.viscera_knuckle(
                    hand,
                    horizon_s,
                    viscera,
                    &bristles[k],
                    (f, k),
                    &p,
                    delta,
                    &n,
                    &mut out,
                    linear,
                );
                kc.point_mm = p;
                kc.viscera_force_n = force;
                kc.viscera_normal_n = fn_;
            }
            let wall = self.wall(&a, &b, &ca, &cb, r, hand, f, k, linear);
            if let Some((p, force, e)) = wall {
                if kc.viscera_normal_n == 0.0 {
                    kc.point_mm = p;
                }
                kc.wall_force_n = force;
                out.energy_n_mm += e;
                add_torques(&mut out.torque_n_mm, pts, &hand.axes[f], k, &p, &force);
            }
            out.hand_axial_n += kc.viscera_force_n[2] + kc.wall_force_n[2];
            if let Some(d) = knuckles.as_deref_mut() {
                d[k] = kc;
            }
        }
        out
    }

    /// One knuckle pressing into the viscera at `p` (own frame), `delta` deep along the
    /// outward normal `n`: its force on the knuckle and the normal part, with its torques,
    /// energy, bristle and linearisation added to `out`.
    #[expect(
        clippy::too_many_arguments,
        reason = "one contact's geometry and its finger"
    )]
    fn viscera_knuckle(
        &self,
        hand: &HandPose<'_>,
        horizon_s: f64,
        viscera: &VisceraState,
        bristle: &[f64; 3],
        (f, k): (usize, usize),
        p: &[f64; 3],
        delta: f64,
        n: &[f64; 3],
        out: &mut FingerContact,
        lin: &mut FingerLinear,
    ) -> ([f64; 3], f64) {
        let v = self.point_velocity(hand, f, k, p);
        let v_rel = [v[0], v[1], v[2] - viscera.v_mm_s];
        let v_n = dot(&v_rel, n);
        let elastic = self.k_hc * delta * delta.sqrt();
        let fn_ = (elastic * (1.0 - self.alpha * v_n)).max(0.0);
        let mut z = sub(bristle, &scale(n, dot(bristle, n)));
        let cap = self.mu * fn_;
        let stretch = dot(&z, &z).sqrt();
        // Sticking through the next step if the bristle, moved on at today's sliding speed,
        // would still hold (else it slips: its force stays at μ·F_n, no stiffness).
        let ahead = add(&z, &scale(&sub(&v_rel, &scale(n, v_n)), horizon_s));
        let sticking = self.k_bristle * dot(&ahead, &ahead).sqrt() < cap;
        if self.k_bristle * stretch > cap {
            z = scale(&z, cap / (self.k_bristle * stretch));
        }
        let force = add(&scale(n, fn_), &scale(&z, -self.k_bristle));
        out.energy_n_mm += 0.5 * self.k_bristle * dot(&z, &z) + elastic * delta / 2.5;
        out.bristles_mm[k] = z;
        out.viscera_n += fn_;
        out.viscera_axial_n -= force[2];
        let pts = &hand.points_mm[f];
        let axis = &hand.axes[f];
        add_torques(&mut out.torque_n_mm, pts, axis, k, p, &force);
        // Linearised: the normal force stiffens as 1.5·k·√δ·(1 − α·δ̇) and damps as k·δ^1.5·α
        // along n; a sticking bristle adds k_s across it (a slipping one holds μ·F_n).
        let jac = jacobian(pts, axis, k, p);
        let pressing = fn_ > 0.0;
        let k_n = if pressing {
            1.5 * self.k_hc * delta.sqrt() * (1.0 - self.alpha * v_n)
        } else {
            0.0
        };
        let c_n = if pressing { elastic * self.alpha } else { 0.0 };
        let k_t = if sticking && pressing {
            self.k_bristle
        } else {
            0.0
        };
        let jn = jac.map(|j| dot(&j, n));
        for i in 0..2 {
            for j in 0..2 {
                lin.stiffness_n_mm_per_rad[i][j] +=
                    k_n * jn[i] * jn[j] + k_t * (dot(&jac[i], &jac[j]) - jn[i] * jn[j]);
                lin.damping_n_mm_s_per_rad[i][j] += c_n * jn[i] * jn[j];
            }
            lin.axial_n_mm_per_mm[i] += k_n * jn[i] * n[2] + k_t * (jac[i][2] - jn[i] * n[2]);
        }
        lin.viscera_stiffness_n_per_mm += k_n * n[2] * n[2] + k_t * (1.0 - n[2] * n[2]);
        lin.viscera_damping_n_s_per_mm += c_n * n[2] * n[2];
        lin.knuckles[k] = KnuckleLinear {
            touching: true,
            jac_mm_per_rad: jac,
            normal: *n,
            cap_mm: cap / self.k_bristle,
        };
        (force, fn_)
    }

    /// Penetration of the capsule `a`–`b` (carcass frame, radius `r`, mm) into the viscera
    /// displaced by `u_mm`: (segment parameter of the contact point, depth in mm, the
    /// ellipsoid's outward normal there); `None` when they do not touch.
    pub fn penetration(
        &self,
        a: &[f64; 3],
        b: &[f64; 3],
        r: f64,
        u_mm: f64,
    ) -> Option<(f64, f64, [f64; 3])> {
        self.viscera_depth(a, b, r, self.viscera_top_mm(u_mm) + self.semi[2])
    }

    /// Penetration of the capsule `a`–`b` (carcass frame, radius `r`) into the viscera
    /// centred at carcass z `centre_z`: (segment parameter, depth, outward normal).
    fn viscera_depth(
        &self,
        a: &[f64; 3],
        b: &[f64; 3],
        r: f64,
        centre_z: f64,
    ) -> Option<(f64, f64, [f64; 3])> {
        let s_ = &self.inv_semi;
        let qa = [a[0] * s_[0], a[1] * s_[1], (a[2] - centre_z) * s_[2]];
        let qb = [b[0] * s_[0], b[1] * s_[1], (b[2] - centre_z) * s_[2]];
        let dq = sub(&qb, &qa);
        let dd = dot(&dq, &dq);
        let s = if dd > 1e-18 {
            (-dot(&qa, &dq) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let x = [
            a[0] + s * (b[0] - a[0]),
            a[1] + s * (b[1] - a[1]),
            a[2] + s * (b[2] - a[2]) - centre_z,
        ];
        let sx = [x[0] * s_[0], x[1] * s_[1], x[2] * s_[2]];
        let m = dot(&sx, &sx).sqrt();
        let s2 = &self.inv_semi2;
        let g = [x[0] * s2[0], x[1] * s2[1], x[2] * s2[2]];
        let gn = dot(&g, &g).sqrt();
        if gn < 1e-12 {
            // On the centre: deep inside, normal undefined; push along the axis out.
            return Some((s, r + self.semi[2], [0.0, 0.0, -1.0]));
        }
        let d = (m - 1.0) * m / gn;
        let delta = r - d;
        (delta > 0.0).then(|| (s, delta, scale(&g, 1.0 / gn)))
    }

    /// Velocity (hand frame, relative to the carcass) of point `p` of knuckle `k` of finger `f`.
    fn point_velocity(&self, hand: &HandPose<'_>, f: usize, k: usize, p: &[f64; 3]) -> [f64; 3] {
        let mut v = [0.0, 0.0, hand.depth_rate_mm_s];
        let axis = &hand.axes[f];
        // Joint 2 (at point 1) turns the middle and distal knuckles, joint 3 (point 2) the distal.
        for j in 0..2 {
            if k > j {
                let o = &hand.points_mm[f][j + 1];
                let w = scale(axis, hand.omega_rad_s[f][j]);
                v = add(&v, &cross(&w, &sub(p, o)));
            }
        }
        v
    }

    /// The cavity wall's or vent rim's push on a knuckle: (point, force, stored energy).
    #[allow(clippy::too_many_arguments)]
    fn wall(
        &self,
        a: &[f64; 3],
        b: &[f64; 3],
        ca: &[f64; 3],
        cb: &[f64; 3],
        r: f64,
        hand: &HandPose<'_>,
        f: usize,
        k: usize,
        linear: &mut FingerLinear,
    ) -> Option<([f64; 3], [f64; 3], f64)> {
        if ca[2].max(cb[2]) <= 0.0 {
            return None;
        }
        // Radial distance is convex along a segment: no point of it is farther out than an
        // end, and the vent is the narrower opening.
        let reach = self.vent_r_mm.min(self.cavity_r_mm) - r;
        let r2 = |p: &[f64; 3]| p[0] * p[0] + p[1] * p[1];
        if reach > 0.0 && r2(ca).max(r2(cb)) <= reach * reach {
            return None;
        }
        let radial = |p: &[f64; 3]| r2(p).sqrt();
        // The inserted part of the segment: its farther end from the axis meets the wall
        // first (radial distance is convex along a segment).
        let t0 = if ca[2] < 0.0 {
            -ca[2] / (cb[2] - ca[2])
        } else {
            0.0
        };
        let t1 = if cb[2] < 0.0 {
            ca[2] / (ca[2] - cb[2])
        } else {
            1.0
        };
        let mut best: Option<(f64, f64)> = None;
        for t in [t0, t1] {
            let p = lerp(ca, cb, t);
            let pen = radial(&p) + r - self.cavity_r_mm;
            if pen > 0.0 && best.is_none_or(|(_, d)| pen > d) {
                best = Some((t, pen));
            }
        }
        let crossing = (ca[2] < 0.0) != (cb[2] < 0.0);
        if crossing {
            let t = -ca[2] / (cb[2] - ca[2]);
            let pen = radial(&lerp(ca, cb, t)) + r - self.vent_r_mm;
            if pen > 0.0 && best.is_none_or(|(_, d)| pen > d) {
                best = Some((t, pen));
            }
        }
        let (t, pen) = best?;
        let p = lerp(a, b, t);
        let rho = radial(&p);
        if rho < 1e-9 {
            return None;
        }
        let out_dir = [p[0] / rho, p[1] / rho, 0.0];
        let v = self.point_velocity(hand, f, k, &p);
        let rate = dot(&v, &out_dir);
        let fn_ = (self.k_wall * pen + self.c_wall * rate).max(0.0);
        if fn_ > 0.0 {
            // Linearised: k_w and c_w along the radial direction (no z part: no axial term).
            let jo = jacobian(&hand.points_mm[f], &hand.axes[f], k, &p).map(|j| dot(&j, &out_dir));
            for i in 0..2 {
                for j in 0..2 {
                    linear.stiffness_n_mm_per_rad[i][j] += self.k_wall * jo[i] * jo[j];
                    linear.damping_n_mm_s_per_rad[i][j] += self.c_wall * jo[i] * jo[j];
                }
            }
        }
        Some((p, scale(&out_dir, -fn_), 0.5 * self.k_wall * pen * pen))
    }

    /// Advances the viscera by `h` seconds under the knuckles' `load`, linearly implicit in
    /// the connective tissue's spring, the drags and the knuckles' stiffness; the hand's
    /// depth gives the slip while `held`.
    pub fn step_viscera(
        &self,
        v: &mut VisceraState,
        h: f64,
        load: &VisceraLoad,
        depth_mm: f64,
        held: bool,
    ) {
        if !self.present {
            return;
        }
        let (f_body, _) = self.body_forces(v);
        let k_attach = if v.attached || v.u_mm > 0.0 {
            self.k_attach
        } else {
            0.0
        };
        let c_vent = self.vent_drag(v);
        let damping = c_vent + load.damping_n_s_per_mm;
        let m = self.mass_n_s2_per_mm;
        v.v_mm_s = (m * v.v_mm_s + h * (load.axial_n + f_body + damping * v.v_mm_s + load.push_n))
            / (m + h * (self.drag + damping) + h * h * (k_attach + load.stiffness_n_per_mm));
        v.u_mm += h * v.v_mm_s;
        if v.attached && -self.k_attach * v.u_mm > self.detach_n {
            v.attached = false;
        }
        let offset = depth_mm - v.u_mm;
        match (held, v.hold_ref_mm) {
            (true, None) => {
                v.hold_ref_mm = Some(offset);
                v.slip_mm = 0.0;
            }
            (true, Some(r)) => v.slip_mm = (offset - r).abs(),
            (false, _) => v.hold_ref_mm = None,
        }
    }

    /// −∂F/∂u̇ of the vent rim's friction on the viscera (its regularised part), N·s/mm.
    fn vent_drag(&self, v: &VisceraState) -> f64 {
        let [a, _, c] = self.semi;
        let zc = self.top0_mm + v.u_mm + c;
        if zc.abs() >= c || v.v_mm_s.abs() >= VENT_SLIP_SPEED_MM_S {
            return 0.0;
        }
        let stretch = a * (1.0 - (zc / c).powi(2)).sqrt() - self.vent_r_mm;
        (self.mu_vent * self.k_vent * stretch / VENT_SLIP_SPEED_MM_S).max(0.0)
    }

    /// The connective tissue's and the vent's force on the viscera, and their stored energy.
    pub fn body_forces(&self, v: &VisceraState) -> (f64, f64) {
        let mut f = 0.0;
        let mut e = 0.0;
        if v.attached || v.u_mm > 0.0 {
            f -= self.k_attach * v.u_mm;
            e += 0.5 * self.k_attach * v.u_mm * v.u_mm;
        }
        let [a, _, c] = self.semi;
        let zc = self.top0_mm + v.u_mm + c;
        if zc.abs() < c {
            let rs = a * (1.0 - (zc / c).powi(2)).sqrt();
            let stretch = rs - self.vent_r_mm;
            if stretch > 0.0 {
                let drs_du = -a * a * zc / (c * c * rs);
                let ring = self.k_vent * stretch;
                let slide = v.v_mm_s / v.v_mm_s.abs().max(VENT_SLIP_SPEED_MM_S);
                f += -ring * drs_du - self.mu_vent * ring * slide;
                e += 0.5 * self.k_vent * stretch * stretch;
            }
        }
        (f, e)
    }
}

/// Whether per-finger normal forces on the viscera amount to a hold: two fingers or more
/// pressing with at least `hold_min_n` (and more than nothing). The harness applies the same
/// rule to the forces the knuckle sensors report.
pub fn held(finger_viscera_n: &[f64; 3], hold_min_n: f64) -> bool {
    finger_viscera_n
        .iter()
        .filter(|&&f| f >= hold_min_n && f > 0.0)
        .count()
        >= 2
}

/// ∂p/∂θ2, ∂p/∂θ3 of point `p` on knuckle `k` (`axis × (p − joint)` for the joints
/// proximal to it, 0 for the others), mm/rad.
fn jacobian(pts: &[[f64; 3]; 4], axis: &[f64; 3], k: usize, p: &[f64; 3]) -> [[f64; 3]; 2] {
    core::array::from_fn(|j| {
        if k > j {
            cross(axis, &sub(p, &pts[j + 1]))
        } else {
            [0.0; 3]
        }
    })
}

/// Adds the torques of `force` at `p` on knuckle `k` to the joints proximal to it
/// (joint 2 at point 1 turns the middle and distal knuckles, joint 3 at point 2 the distal).
fn add_torques(
    torque: &mut [f64; 2],
    pts: &[[f64; 3]; 4],
    axis: &[f64; 3],
    k: usize,
    p: &[f64; 3],
    force: &[f64; 3],
) {
    for (j, t) in torque.iter_mut().enumerate() {
        if k > j {
            *t += dot(axis, &cross(&sub(p, &pts[j + 1]), force));
        }
    }
}

/// Sliding speed below which the vent rim's friction on the viscera is proportional to it
/// (regularised Coulomb), mm/s: the rim's damper μ_v·k_v·e / v_s (implicit in the viscera's
/// step).
const VENT_SLIP_SPEED_MM_S: f64 = 2.0;
