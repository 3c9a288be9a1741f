//! The pure physics model of the gripper: kinematics, tendon, dynamics, geometry and
//! analyses. No clock, no I/O (except [`TwinConfig::from_file`] for the CLI edge), no
//! global state; the same inputs give bit-identical outputs. `twin/MODEL.md` is the short
//! version of this page. Units: mm, deg (rad inside), N, N·mm, s; time as [`crate::time`].
//!
//! # Layout
//! - [`config`]: [`TwinConfig`], every parameter with its source, each by a dotted path
//!   ([`TwinConfig::paths`], [`TwinConfig::get_path`], [`TwinConfig::with_path`]).
//! - [`kinematics`]: D-H chain, FK, all-solution IK, finger placement on the base.
//! - [`tendon`]: eq. 3 as printed, the inclination ↔ D-H mapping, the stroke.
//! - [`dynamics`]: [`Plant`], the steppable servo/tendon/spring/gear/stage model.
//! - [`geometry`]: capsule knuckles, [`clearances`] (finger–finger, vent, cavity).
//! - [`contact`]: contact forces on the knuckles, the viscera's motion, grip, hold and slip.
//! - [`analysis`]: envelope V1 vs V0, Jᵀ·F joint torques vs the printed M1–M3, Table 2.
//!
//! # Equations
//! **Kinematics (§1.3, eq. 1 corrected, Table 1 with α1 = 90°).**
//! `T(θ,d,a,α) = Rot(z,θ)·Trans(0,0,d)·Trans(a,0,0)·Rot(x,α)`; joints (θ1, L1, 0, 90°),
//! (θ2, 0, L2, 0), (θ3, 0, L3, 0). Tip: `ρ = L2·cos θ2 + L3·cos(θ2+θ3)`,
//! `p = (cos θ1·ρ, sin θ1·ρ, L1 + L2·sin θ2 + L3·sin(θ2+θ3))`, R as in PAPER.md (o_z =
//! cos(θ2+θ3)). IK: planar 2R in (ρ, z − L1) with two elbows, times ρ = ±√(x²+y²) (θ1 and
//! θ1 + 180°): up to four solutions, each flagged `in_range`; on the axis θ1 is free and
//! reported as 0 with `theta1_free`.
//!
//! **Placement (chosen).** Frame 0 of each finger sits on its joint-1 axis on the base plate,
//! x0 pointing at the hand axis at θ1 = 0; the hand frame has z along the insertion axis.
//! Axes on a circle of `mount.radius_mm` = 11 mm, middle finger at azimuth 180°, side
//! fingers ±120° from it. The middle finger is fixed (θ1 = 0); the external spur pair turns
//! the side fingers oppositely: left θ1 = +γ, right θ1 = −γ (γ = gear angle, 1:1).
//!
//! **Tendon (§1.5, eq. 3).** `S_β = (a1+a2)(cos β − 1) + r·β`;
//! `S_θ = a2·cos(θ2+θ3) + a1·cos θ2 + r·θ2 + r·(θ2+θ3) − a1 − a2`; θ2_DH = 90° + β or
//! 90° − θ2, θ3_DH = −θ3. The stroke (reeled in since rest, +) is
//! `stroke = Δℓ(rest) − Δℓ(pose)` with Δℓ = S_θ inward and −S_β + a2(cos v − 1) + r·v
//! outward (see [`tendon`] for why the outward sign is flipped). 0 at rest, 1.500 mm
//! straight, 9.348 mm at full bend.
//!
//! **Dynamics.** Per bending joint j of each finger (diagonal inertia, no gravity):
//! `I_j·θ̈_j = −T·max(−∂S/∂θ_j, r_min) + k_j·(120° + θ_rest,j − θ_j) − c_j·θ̇_j`; tendon
//! `T = max(0, k_t·e + c_t·ė)` for stretch `e = R·φ − S(θ) − slack > 0`, else 0; chamfer
//! stops as hard limits (position clamped, velocity × −restitution). Servo
//! `J·φ̈ = τ − R·ΣT − b·φ̇`, `τ = clamp(k_v·(clamp(k_p·err, ±ω_max) − φ̇), ±min(τ_max, k_τ·I_lim))`.
//! Gear drive and stage: the same cascade on γ and depth. Semi-implicit Euler with sub-steps
//! ≤ 200 µs. Energy = springs + tendon stretch + kinetic.
//!
//! **Geometry.** Capsules on the segments base→joint 2→joint 3→tip; clearance = exact
//! segment–segment distance − radii. Carcass z = z_hand + depth − 211 mm (vent plane at 0).
//!
//! # Parameters (defaults; sources in [`config`])
//! From the paper: L1 = 85, L2 = 85, L3 = 41 mm (§2.3); θ1 −90…90°, θ2 86…100°, θ3 −37…0°
//! (Table 1); a1 = 80, a2 = 36, r = 1.5 mm (eq. 3); spring preload 120° (§1.2); vent 35 mm,
//! cavity 73 mm, vent→top of viscera 180 mm (§1.1), viscera 36.5 × 36.5 × 90 mm (§2.3).
//! Chosen (the paper leaves them open): servo 1500 N·mm, 6 rad/s, 600 N·mm/A, roller
//! R = 8 mm; tendon 100 N/mm, 0.02 N·s/mm, min lever arm 1.5 mm; springs 10 N·mm/rad;
//! inertias 60 / 6 kg·mm²; damping 1.0 / 0.3 N·mm·s/rad; inelastic stops; gear motor
//! 10 N·mm/A × 100:1 × η 0.7, 6000 rpm, spur 1:1; stage 0…250 mm, 2 kg, 200 N/A, 200 mm/s;
//! knuckle radii 5 / 5 / 4 mm; mounting radius 11 mm.
//!
//! # Paper inconsistencies and how the twin resolves them
//! - Eq. 1's typos (a_{i−1} printed α_{i−1}, a 0 for the bottom-right 1, the sign of (2,2)):
//!   the standard D-H transform is used.
//! - Table 1 gives α = 0 for joint 1, its own 0T1 needs 90°: α1 = 90°.
//! - o_z of the closed-form 0T3 printed sin(θ2+θ3): cos(θ2+θ3) (tested against the chain).
//! - The printed M1–M3 are not self-consistent: [`analysis::joint_torques`] computes Jᵀ·F
//!   from the chain and reports the printed values beside them (they agree, up to sign, only
//!   for forces distal to each joint on a straight finger).
//! - The optimisation pose (θ2 = 4.5°, θ3 = 45.8°) lies outside Table 1 and Table 2's group
//!   10: limits come from configuration, default Table 1; the pose is only evaluated in the
//!   envelope report.
//! - Eq. 3 vs the quoted figures: S_β(0.17 rad) = −1.418 mm (text: 0.8 mm), S_θ(4°, 37°) =
//!   −7.848 mm with no plateau (text: ~2.5 mm). The equation is implemented.
//! - Eq. 3's outward branch, taken literally, shortens the tendon too, so a pulled tendon
//!   could never leave the rest posture: the outward branch's sign is flipped (documented
//!   in [`tendon`]); eq. 3's near-straight ridge (zero lever arm within ~1.5°) is bridged by
//!   a minimum lever arm of r = 1.5 mm in the dynamics only.
//! - Mounting vs vent: tips meeting at the paper's pose needs finger axes ~30–38 mm from
//!   the hand axis, but the vent's half width is 17.5 mm. The fingers enter side by side
//!   (default axes 11 mm from the hand axis, straight or rest posture clearances reported)
//!   and spread by the gear after insertion; with the default mounting the tips meet at
//!   ρ ≈ 6.4 mm (partial bend), so every Table 2 group's full bend interferes — the study
//!   also reports each group's meet radius (29.7 mm for group 10).
//!
//! # Working postures under the defaults (§2.4)
//! - *Insertion*: gear γ = 60° turns both side fingers' bending planes parallel to the
//!   middle finger's (all along x: "side by side"); a 2.1 mm pull, reeled briskly (35 mm/s),
//!   closes the middle knuckles onto their inward stops before the distal ones bend. The hand
//!   then passes the vent with about 0.5 mm to spare; reeled slowly, the distal knuckles bend
//!   first, the middle ones stay ~6° out and the hand does not fit.
//!   The rest posture (splayed 10°) does not pass (tips 32.9 mm out: −19.4 mm), nor does a "straight" hold:
//!   eq. 3 is so flat near the straight finger (1.42 mm at 3° outward vs 1.50 mm straight)
//!   that the servo's droop leaves the fingers ~3° outward, and past the ridge the middle
//!   knuckle snaps to its stop.
//! - *Rotation*: γ → 0 puts every bending plane through the hand axis; the splayed rest
//!   posture then touches the cavity wall (−0.38 mm); a 0.8 mm hold clears it.
//! - *Grasp* (as the shipped scenarios do it): side by side (γ = 60°) the fingers bend in
//!   parallel planes and can close to the chamfer stops without touching each other (0.6 mm
//!   between knuckles), which is how the shipped cycle reaches the paper's chamfer pose.
//! - *Grasp at γ = 0*: the tips touch at ρ = 11 − 8/√3 = 6.4 mm and count as interference past 2 mm
//!   of penetration (ρ = 7.5 mm); the middle knuckle on its stop alone reaches ρ = 8.8 mm,
//!   so pulling to the stops reports interference under the 11 mm mounting (no contact
//!   forces are modelled to stop it). `mount.radius_mm` ≈ 30 gives the paper's grasp
//!   geometry instead, at the cost of the vent.
//!
//! # Contact
//! [`contact`]: the knuckles against the viscera (Hunt–Crossley normal force, elasto-plastic
//! friction) and the carcass walls (Kelvin–Voigt), the viscera on the insertion axis held by
//! connective tissue and squeezed by the vent; the forces act back as joint torques (Jᵀ·F),
//! a load on the stage and the viscera's motion. `twin/MODEL.md` § Contact has every
//! parameter's source or reason and the model's limits.
//!
//! # Not modelled
//! Finger–finger contact (clearances report it; the fingers pass through each other), coupled
//! link inertia, gravity, tendon friction in the holes.

pub mod analysis;
pub mod config;
pub mod contact;
pub mod dynamics;
pub mod geometry;
pub mod kinematics;
pub mod tendon;

pub use config::{CarcassPreset, ConfigError, ConfigValue, PathError, TwinConfig};
pub use contact::{ContactForces, ContactModel, KnuckleContact, VisceraState};
pub use dynamics::{
    DriveInput, DriveReading, Energy, FingerState, GraspState, Plant, PlantFaults, PlantInputs,
    PlantState,
};
pub use geometry::{ClearanceTracker, Clearances, HandGeometry, TrackedClearances, clearances};
pub use kinematics::{FingerFrames, FingerKinematics, HandKinematics, IkSolution, IkSolutions};
pub use tendon::TendonModel;
