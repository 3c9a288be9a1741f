//! Every parameter of the twin, with its source.
//!
//! Values the paper gives carry their section or table; values it leaves open say
//! "chosen" and why. A YAML or JSON file may override any subset: unknown keys are
//! errors, missing keys keep their defaults.

use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

mod paths;

pub use paths::{ConfigValue, PathError};

/// Why a configuration could not be loaded or is not usable.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("failed to read config file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not valid YAML/JSON for [`TwinConfig`]; the message names line and column.
    #[error("invalid config file {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A value is outside what the model can work with.
    #[error("invalid config value `{field}`: {reason}")]
    Invalid {
        /// Dotted path of the offending value or section ([`TwinConfig::paths`]).
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

/// A joint's allowed interval, in D-H degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointRange {
    /// Lower bound, degrees.
    pub min_deg: f64,
    /// Upper bound, degrees.
    pub max_deg: f64,
}

impl JointRange {
    /// Whether `deg` lies inside, with a tolerance for round-off of computed angles.
    pub fn contains(&self, deg: f64) -> bool {
        deg >= self.min_deg - 1e-9 && deg <= self.max_deg + 1e-9
    }
}

/// Link lengths and joint ranges of one finger (all three are alike).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FingerConfig {
    /// Base (chassis) knuckle length L1 = D-H d of joint 1, mm. §2.3 optimum.
    pub l1_mm: f64,
    /// Middle knuckle length L2 = D-H a of joint 2, mm. §2.3 optimum.
    pub l2_mm: f64,
    /// Distal knuckle length L3 = D-H a of joint 3, mm. §2.3 optimum.
    pub l3_mm: f64,
    /// θ1 range. Table 1: −90…90°.
    pub theta1_deg: JointRange,
    /// θ2 (D-H) range. Table 1: 86…100° (= 90° − 4° inward … 90° + 10° outward).
    pub theta2_deg: JointRange,
    /// θ3 (D-H) range. Table 1: −37…0°.
    pub theta3_deg: JointRange,
}

impl Default for FingerConfig {
    fn default() -> Self {
        Self {
            l1_mm: 85.0,
            l2_mm: 85.0,
            l3_mm: 41.0,
            theta1_deg: JointRange {
                min_deg: -90.0,
                max_deg: 90.0,
            },
            theta2_deg: JointRange {
                min_deg: 86.0,
                max_deg: 100.0,
            },
            theta3_deg: JointRange {
                min_deg: -37.0,
                max_deg: 0.0,
            },
        }
    }
}

/// Where the fingers sit on the base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountConfig {
    /// Distance of every finger's joint-1 axis from the hand (insertion) axis, mm.
    /// Chosen: 11 mm, so the three chassis (radius `knuckles.base_radius_mm`) stay
    /// inside the 35 mm vent with 1.5 mm to spare — the paper gives no mounting, and
    /// the ~38 mm its grasp pose would need (PAPER.md §2.1) cannot pass the vent.
    pub radius_mm: f64,
    /// Azimuth of the fixed middle finger's axis about the hand axis, degrees. Chosen:
    /// 180° (on −x); the side fingers sit ±120° from it (an equilateral layout).
    pub middle_azimuth_deg: f64,
    /// Angle between the middle finger and each side finger around the hand axis,
    /// degrees. Chosen: 120°, the symmetric layout in which three tips can meet on the axis.
    pub side_spacing_deg: f64,
}

impl Default for MountConfig {
    fn default() -> Self {
        Self {
            radius_mm: 11.0,
            middle_azimuth_deg: 180.0,
            side_spacing_deg: 120.0,
        }
    }
}

/// The tendon (eq. 3 geometry and the wire's mechanics).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TendonConfig {
    /// a1 = AB, mm. §1.5, eq. 3.
    pub a1_mm: f64,
    /// a2 = BC, mm. §1.5, eq. 3.
    pub a2_mm: f64,
    /// Pin radius r, mm. §1.5, eq. 3.
    pub pin_radius_mm: f64,
    /// Axial stiffness of one tendon, N/mm. Chosen: 100 N/mm. The Ø1 mm 304 wire alone
    /// (EA ≈ 150 kN over ~250 mm) is ~600 N/mm; the crimp in the 12×2×4 mm anchor slot,
    /// the holes and the roller wrap add compliance, and 100 N/mm keeps the tendon mode
    /// (1–3 krad/s) resolved by the 200 µs sub-step.
    pub stiffness_n_per_mm: f64,
    /// Tendon damping, N·s/mm, acting only while taut. Chosen: 0.02, about 0.5 of
    /// critical for the distal joint's tendon mode, so tension does not ring.
    pub damping_n_s_per_mm: f64,
    /// Smallest bending lever arm the tendon has on a joint, mm. Chosen: the pin
    /// radius, 1.5 mm. Eq. 3 gives zero and even reversed lever arms within ~1.5° of the
    /// straight finger (its r·θ terms), which would pin a pulled finger on a ridge;
    /// a tendon routed through holes beside the pin always keeps at least that arm.
    pub min_lever_arm_mm: f64,
}

impl Default for TendonConfig {
    fn default() -> Self {
        Self {
            a1_mm: 80.0,
            a2_mm: 36.0,
            pin_radius_mm: 1.5,
            stiffness_n_per_mm: 100.0,
            damping_n_s_per_mm: 0.02,
            min_lever_arm_mm: 1.5,
        }
    }
}

/// Torsion springs, joint inertia and damping of the two bending joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointDynamicsConfig {
    /// Spring preload at the rest posture, degrees. §1.2: initial angle 120°.
    pub spring_preload_deg: f64,
    /// Joint-2 spring stiffness, N·mm/rad. Chosen: 10 N·mm/rad (a small 65Mn spring of
    /// ~0.8 mm wire), giving 21 N·mm preload torque: enough to hold the rest posture,
    /// small against the servo (a few N of tendon tension).
    pub spring2_n_mm_per_rad: f64,
    /// Joint-3 spring stiffness, N·mm/rad. Chosen: as joint 2.
    pub spring3_n_mm_per_rad: f64,
    /// Inertia about joint 2 of middle + distal knuckle, kg·mm². Chosen: ~25 g at ~50 mm
    /// radius of gyration (printed shells).
    pub inertia2_kg_mm2: f64,
    /// Inertia of the distal knuckle about joint 3, kg·mm². Chosen: ~10 g at ~24 mm.
    pub inertia3_kg_mm2: f64,
    /// Joint-2 viscous damping, N·mm·s/rad. Chosen: ~0.6 of critical for the spring.
    pub damping2_n_mm_s_per_rad: f64,
    /// Joint-3 viscous damping, N·mm·s/rad. Chosen: ~0.6 of critical for the spring.
    pub damping3_n_mm_s_per_rad: f64,
    /// Coefficient of restitution at the chamfer stops. Chosen: 0 (printed plastic
    /// on plastic, inelastic).
    pub stop_restitution: f64,
}

impl Default for JointDynamicsConfig {
    fn default() -> Self {
        Self {
            spring_preload_deg: 120.0,
            spring2_n_mm_per_rad: 10.0,
            spring3_n_mm_per_rad: 10.0,
            inertia2_kg_mm2: 60.0,
            inertia3_kg_mm2: 6.0,
            damping2_n_mm_s_per_rad: 1.0,
            damping3_n_mm_s_per_rad: 0.3,
            stop_restitution: 0.0,
        }
    }
}

/// The bending servo and its roller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServoConfig {
    /// Roller radius, mm. Chosen: 8 mm: the 15 mm reel travel is 107° of roller
    /// (a standard servo's range) and 1.5 N·m gives ~190 N of pull over three tendons.
    pub roller_radius_mm: f64,
    /// Stall torque at the output, N·mm. Chosen: 1500 N·mm (a 15 kg·cm hobby servo).
    pub max_torque_n_mm: f64,
    /// No-load output speed, rad/s. Chosen: 6 rad/s (0.17 s/60°, typical at 6 V).
    pub max_speed_rad_s: f64,
    /// Output torque per ampere, N·mm/A. Chosen: 600 (2.5 A at stall).
    pub torque_per_amp_n_mm: f64,
    /// Reflected output inertia (rotor × ratio² + roller), kg·mm². Chosen: 100.
    pub inertia_kg_mm2: f64,
    /// Output viscous friction, N·mm·s/rad; it alone stops a back-driven roller. Chosen: 2.
    pub friction_n_mm_s_per_rad: f64,
    /// Position-loop gain (commanded speed per position error), 1/s. Chosen: 40.
    pub position_gain_per_s: f64,
    /// Speed-loop gain, N·mm·s/rad. Chosen: 300 (3000 rad/s loop bandwidth), so the
    /// torque saturates for speed errors above 5 rad/s, like a hobby servo.
    pub speed_gain_n_mm_s_per_rad: f64,
    /// Reel travel, mm of tendon (negative = paid out from rest). Chosen: −5…15 mm,
    /// covering eq. 3's 9.35 mm full-bend stroke and a release margin.
    pub reel_min_mm: f64,
    /// Upper reel travel, mm.
    pub reel_max_mm: f64,
}

impl Default for ServoConfig {
    fn default() -> Self {
        Self {
            roller_radius_mm: 8.0,
            max_torque_n_mm: 1500.0,
            max_speed_rad_s: 6.0,
            torque_per_amp_n_mm: 600.0,
            inertia_kg_mm2: 100.0,
            friction_n_mm_s_per_rad: 2.0,
            position_gain_per_s: 40.0,
            speed_gain_n_mm_s_per_rad: 300.0,
            reel_min_mm: -5.0,
            reel_max_mm: 15.0,
        }
    }
}

/// The rotation drive: DC motor, gearbox, external spur pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GearConfig {
    /// Gearbox ratio (motor turns per gear-shaft turn). Chosen: 100:1.
    pub gearbox_ratio: f64,
    /// Spur pair ratio (1:1: both side fingers turn by the same angle, opposite ways).
    pub spur_ratio: f64,
    /// Motor torque constant, N·mm/A. Chosen: 10 (a 12 V, 6000 rpm can motor).
    pub motor_torque_per_amp_n_mm: f64,
    /// Gearbox efficiency. Chosen: 0.7.
    pub efficiency: f64,
    /// Motor no-load speed, rad/s. Chosen: 628 (6000 rpm) → 360°/s at the fingers.
    pub motor_no_load_rad_s: f64,
    /// Output-referred inertia, kg·mm². Chosen: 2000 (rotor 2·10⁻⁷ kg·m² × 100²).
    pub inertia_kg_mm2: f64,
    /// Position-loop gain, 1/s. Chosen: 30.
    pub position_gain_per_s: f64,
    /// Speed-loop gain, N·mm·s/rad. Chosen: 1000 (500 rad/s loop bandwidth), so the
    /// torque saturates for speed errors above ~40°/s.
    pub speed_gain_n_mm_s_per_rad: f64,
}

impl Default for GearConfig {
    fn default() -> Self {
        Self {
            gearbox_ratio: 100.0,
            spur_ratio: 1.0,
            motor_torque_per_amp_n_mm: 10.0,
            efficiency: 0.7,
            motor_no_load_rad_s: 628.0,
            inertia_kg_mm2: 2000.0,
            position_gain_per_s: 30.0,
            speed_gain_n_mm_s_per_rad: 1000.0,
        }
    }
}

/// The insertion stage (depth axis, along the hand axis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StageConfig {
    /// Travel, mm. Chosen: 0…250: the splayed tips reach 50 mm down the flank of the
    /// viscera (top at 180 mm, §1.1), where a friction grip can hold them (MODEL.md § Contact).
    pub depth_max_mm: f64,
    /// Moving mass, kg. Chosen: 2 kg (hand + carriage).
    pub mass_kg: f64,
    /// Force per ampere, N/A. Chosen: 200 (lead-screw stepper/servo).
    pub force_per_amp_n: f64,
    /// Top speed of the axis itself, mm/s. Chosen: 200.
    pub max_speed_mm_s: f64,
    /// Position-loop gain, 1/s. Chosen: 20.
    pub position_gain_per_s: f64,
    /// Speed-loop gain, N·s/mm. Chosen: 5 (2500 rad/s loop bandwidth), so the force
    /// saturates for speed errors above 40 mm/s at 1 A.
    pub speed_gain_n_s_per_mm: f64,
}

impl Default for StageConfig {
    fn default() -> Self {
        Self {
            depth_max_mm: 250.0,
            mass_kg: 2.0,
            force_per_amp_n: 200.0,
            max_speed_mm_s: 200.0,
            position_gain_per_s: 20.0,
            speed_gain_n_s_per_mm: 5.0,
        }
    }
}

/// Knuckle shapes for clearance: capsules around the D-H segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KnuckleConfig {
    /// Base (chassis) knuckle radius, mm. Chosen: 5 (10 mm wide).
    pub base_radius_mm: f64,
    /// Middle knuckle radius, mm. Chosen: 5.
    pub middle_radius_mm: f64,
    /// Distal knuckle radius, mm. Chosen: 4 (the pointed shell, averaged).
    pub distal_radius_mm: f64,
    /// Length from the tip within which distal–distal contact counts as the intended
    /// tip contact, mm. Chosen: 8 (two distal radii).
    pub tip_zone_mm: f64,
    /// Penetration allowed for intended tip contact before it counts as interference,
    /// mm. Chosen: 2 (shell and viscera compliance; more means the tips pass each other).
    pub tip_penetration_max_mm: f64,
}

impl Default for KnuckleConfig {
    fn default() -> Self {
        Self {
            base_radius_mm: 5.0,
            middle_radius_mm: 5.0,
            distal_radius_mm: 4.0,
            tip_zone_mm: 8.0,
            tip_penetration_max_mm: 2.0,
        }
    }
}

/// The carcass preset (Cherry Valley duck, §1.1, §2.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CarcassConfig {
    /// Vent opening width, mm (§1.1); treated as a round opening on the hand axis.
    pub vent_width_mm: f64,
    /// Abdominal cavity width, mm (§1.1); treated as a cylinder on the hand axis.
    pub cavity_width_mm: f64,
    /// Vent to top of viscera, mm (§1.1).
    pub vent_to_viscera_top_mm: f64,
    /// Viscera ellipsoid semi-axes (x, y, z along the insertion axis), mm (§2.3); x and y
    /// must be equal (the contact model relies on the viscera being round about the axis).
    pub viscera_semi_axes_mm: [f64; 3],
    /// Hand-frame height of the vent plane at stage depth 0, mm. Chosen: 211 = L1+L2+L3,
    /// so at depth 0 the straight fingertips just touch the vent plane.
    pub vent_z_at_zero_depth_mm: f64,
    /// Whether the cavity holds viscera (false: an empty, already eviscerated carcass).
    pub viscera_present: bool,
}

/// The carcass presets: the paper's bird and two others. The vent is the line's vent cut
/// (35 mm, §1.1) for every bird: its size is set by the cutter, not by the bird.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CarcassPreset {
    /// Cherry Valley duck: the paper's bird (§1.1, §2.3).
    CherryValleyDuck,
    /// A small broiler. Chosen: the duck's cavity and viscera scaled by 0.82 (a ~2.4 kg
    /// broiler against a ~3.5 kg duck at slaughter; length scales as mass^(1/3)).
    Broiler,
    /// A large duck. Chosen: the duck's cavity and viscera scaled by 1.12 (a ~5 kg Muscovy
    /// drake against ~3.5 kg; length scales as mass^(1/3)).
    LargeDuck,
}

impl CarcassPreset {
    /// Every preset.
    pub const ALL: [CarcassPreset; 3] = [Self::CherryValleyDuck, Self::Broiler, Self::LargeDuck];

    /// The name scenarios and the CLI use.
    pub const fn name(self) -> &'static str {
        match self {
            Self::CherryValleyDuck => "cherry-valley-duck",
            Self::Broiler => "broiler",
            Self::LargeDuck => "large-duck",
        }
    }

    /// Length scale of this bird against the paper's duck.
    pub const fn scale(self) -> f64 {
        match self {
            Self::CherryValleyDuck => 1.0,
            Self::Broiler => 0.82,
            Self::LargeDuck => 1.12,
        }
    }

    /// The carcass of this preset, its viscera scaled by a further `viscera_scale`.
    pub fn carcass(self, viscera_scale: f64) -> CarcassConfig {
        let duck = CarcassConfig::default();
        let k = self.scale();
        CarcassConfig {
            cavity_width_mm: duck.cavity_width_mm * k,
            vent_to_viscera_top_mm: duck.vent_to_viscera_top_mm * k,
            viscera_semi_axes_mm: duck.viscera_semi_axes_mm.map(|a| a * k * viscera_scale),
            ..duck
        }
    }
}

impl Default for CarcassConfig {
    fn default() -> Self {
        Self {
            vent_width_mm: 35.0,
            cavity_width_mm: 73.0,
            vent_to_viscera_top_mm: 180.0,
            viscera_semi_axes_mm: [36.5, 36.5, 90.0],
            vent_z_at_zero_depth_mm: 211.0,
            viscera_present: true,
        }
    }
}

/// Default of [`TissueConfig::hold_min_n`], N: also what the harness counts as a finger
/// holding when it reads the knuckle force sensors off the bus.
pub const DEFAULT_HOLD_MIN_N: f64 = 0.2;

/// The tissue the hand touches: the viscera (a compliant body) and the carcass walls (vent
/// rim, cavity wall), with the connective tissue that holds the viscera in. Sources and
/// reasons: `twin/MODEL.md` § Contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TissueConfig {
    /// Hunt–Crossley stiffness of a knuckle pressing into the viscera, N/mm^1.5:
    /// F = k·δ^1.5·(1 + α·δ̇). Chosen: 0.18, Hertz (4/3·E*·√R) for a 4 mm knuckle on the
    /// 36.5 mm body with E* ≈ 70 kPa (soft organ moduli are a few kPa, muscle tens of kPa;
    /// MODEL.md).
    pub viscera_stiffness_n_per_mm1_5: f64,
    /// Hunt–Crossley damping α, s/mm. Chosen: 0.001 (MODEL.md: first chosen for the explicit
    /// sub-steps the plant had; kept, as the grasp is tuned with it).
    pub viscera_damping_s_per_mm: f64,
    /// Knuckle–viscera friction coefficient. Chosen: 0.5 (MODEL.md: what published grasper
    /// studies measure, and what a grip on the viscera's flank needs).
    pub friction_coefficient: f64,
    /// Tangential stiffness of a sticking contact (the friction bristle), N/mm. Chosen: 20:
    /// 0.1 mm of give per 2 N (MODEL.md).
    pub friction_stiffness_n_per_mm: f64,
    /// Viscera density, kg/m³. Chosen: 1050, soft tissue (the mass is this times V0).
    pub viscera_density_kg_m3: f64,
    /// Drag on the viscera moving in the cavity, N·s/mm. Chosen: 0.02.
    pub viscera_drag_n_s_per_mm: f64,
    /// Stiffness of the connective tissue that holds the viscera in the cavity, N/mm.
    /// Chosen: 0.4 (the pack gives ~8 mm before it tears loose).
    pub attachment_stiffness_n_per_mm: f64,
    /// Pull at which the connective tissue tears loose, N. Chosen: 3 (Buhr & Dickens 2001
    /// measured 34–46 N to pull a broiler's crop out by hand, most of it adhesion to the skin;
    /// the twin's servo grips with at most ~17 N: MODEL.md).
    pub attachment_detach_n: f64,
    /// Radial stiffness of the vent rim stretched by the viscera, N/mm. Chosen: 0.25: the
    /// 73 mm pack through the 35 mm cut resists with up to ~5 N (MODEL.md).
    pub vent_stiffness_n_per_mm: f64,
    /// Friction of the viscera sliding through the stretched vent. Chosen: 0.2.
    pub vent_friction_coefficient: f64,
    /// Stiffness of the cavity wall and vent rim against a knuckle, N/mm (Kelvin–Voigt).
    /// Chosen: 0.5.
    pub wall_stiffness_n_per_mm: f64,
    /// Damping of the cavity wall and vent rim against a knuckle, N·s/mm. Chosen: 0.005.
    pub wall_damping_n_s_per_mm: f64,
    /// Normal force from which a finger counts as holding the viscera, N; the viscera are held
    /// while at least two fingers hold. Chosen: 0.2.
    pub hold_min_n: f64,
}

impl Default for TissueConfig {
    fn default() -> Self {
        Self {
            viscera_stiffness_n_per_mm1_5: 0.18,
            viscera_damping_s_per_mm: 0.001,
            friction_coefficient: 0.5,
            friction_stiffness_n_per_mm: 20.0,
            viscera_density_kg_m3: 1050.0,
            viscera_drag_n_s_per_mm: 0.005,
            attachment_stiffness_n_per_mm: 0.4,
            attachment_detach_n: 3.0,
            vent_stiffness_n_per_mm: 0.25,
            vent_friction_coefficient: 0.2,
            wall_stiffness_n_per_mm: 0.5,
            wall_damping_n_s_per_mm: 0.005,
            hold_min_n: DEFAULT_HOLD_MIN_N,
        }
    }
}

/// Integration settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Longest internal sub-step, ns. Chosen: 1 ms, one per firmware tick: the plant's
    /// linearly implicit Euler (`model::dynamics` § Integration) damps the stiff modes (the
    /// distal joint on its tendon ~3 krad/s, the servo's speed loop 3000 rad/s) instead of
    /// going unstable; shorter sub-steps converge to the same motion (a test runs both).
    pub max_substep_ns: u64,
    /// Whether contact is simulated (knuckles against viscera and carcass walls). Off, the
    /// bodies pass through each other as before contact was modelled (clearances still
    /// report it); the `plant_rtf` bench compares the cost.
    pub contact: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            max_substep_ns: 1_000_000,
            contact: true,
        }
    }
}

/// The whole twin's parameters.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TwinConfig {
    /// Finger links and joint ranges.
    pub finger: FingerConfig,
    /// Finger placement on the base.
    pub mount: MountConfig,
    /// Tendon geometry and mechanics.
    pub tendon: TendonConfig,
    /// Springs, inertia, damping, stops.
    pub joints: JointDynamicsConfig,
    /// Bending servo.
    pub servo: ServoConfig,
    /// Rotation drive.
    pub gear: GearConfig,
    /// Insertion stage.
    pub stage: StageConfig,
    /// Knuckle capsules.
    pub knuckles: KnuckleConfig,
    /// Carcass preset.
    pub carcass: CarcassConfig,
    /// Viscera, walls and connective tissue (contact).
    pub tissue: TissueConfig,
    /// Integration.
    pub sim: SimConfig,
}

impl TwinConfig {
    /// The springs, dampers and drives: each gain, limit and rate the dynamics divide by or
    /// multiply with has its sign (a negative damper or gain would feed energy in, a zero
    /// speed or torque limit would freeze a drive).
    fn validate_drives(&self) -> Result<(), ConfigError> {
        let (j, s, g, st) = (&self.joints, &self.servo, &self.gear, &self.stage);
        for (field, v) in [
            ("joints.spring2_n_mm_per_rad", j.spring2_n_mm_per_rad),
            ("joints.spring3_n_mm_per_rad", j.spring3_n_mm_per_rad),
            ("joints.damping2_n_mm_s_per_rad", j.damping2_n_mm_s_per_rad),
            ("joints.damping3_n_mm_s_per_rad", j.damping3_n_mm_s_per_rad),
            ("tendon.damping_n_s_per_mm", self.tendon.damping_n_s_per_mm),
            ("servo.friction_n_mm_s_per_rad", s.friction_n_mm_s_per_rad),
            ("knuckles.tip_zone_mm", self.knuckles.tip_zone_mm),
            (
                "knuckles.tip_penetration_max_mm",
                self.knuckles.tip_penetration_max_mm,
            ),
        ] {
            non_negative(field, v)?;
        }
        for (field, v) in [
            ("servo.max_torque_n_mm", s.max_torque_n_mm),
            ("servo.max_speed_rad_s", s.max_speed_rad_s),
            ("servo.position_gain_per_s", s.position_gain_per_s),
            (
                "servo.speed_gain_n_mm_s_per_rad",
                s.speed_gain_n_mm_s_per_rad,
            ),
            (
                "gear.motor_torque_per_amp_n_mm",
                g.motor_torque_per_amp_n_mm,
            ),
            ("gear.motor_no_load_rad_s", g.motor_no_load_rad_s),
            ("gear.position_gain_per_s", g.position_gain_per_s),
            (
                "gear.speed_gain_n_mm_s_per_rad",
                g.speed_gain_n_mm_s_per_rad,
            ),
            ("stage.force_per_amp_n", st.force_per_amp_n),
            ("stage.max_speed_mm_s", st.max_speed_mm_s),
            ("stage.position_gain_per_s", st.position_gain_per_s),
            ("stage.speed_gain_n_s_per_mm", st.speed_gain_n_s_per_mm),
        ] {
            positive(field, v)?;
        }
        let spacing = self.mount.side_spacing_deg;
        if !(spacing > 0.0 && spacing < 180.0) {
            return Err(ConfigError::Invalid {
                field: "mount.side_spacing_deg",
                reason: format!("must be within (0, 180)°, got {spacing}"),
            });
        }
        if !(g.efficiency > 0.0 && g.efficiency <= 1.0) {
            return Err(ConfigError::Invalid {
                field: "gear.efficiency",
                reason: format!("must be within (0, 1], got {}", g.efficiency),
            });
        }
        for (field, v) in [
            ("joints.spring_preload_deg", j.spring_preload_deg),
            ("mount.middle_azimuth_deg", self.mount.middle_azimuth_deg),
            ("servo.reel_min_mm", s.reel_min_mm),
            ("servo.reel_max_mm", s.reel_max_mm),
            (
                "carcass.vent_z_at_zero_depth_mm",
                self.carcass.vent_z_at_zero_depth_mm,
            ),
        ] {
            if !v.is_finite() {
                return Err(ConfigError::Invalid {
                    field,
                    reason: format!("must be a finite number, got {v}"),
                });
            }
        }
        Ok(())
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            field,
            reason: format!("must be a positive number, got {v}"),
        })
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            field,
            reason: format!("must be a number ≥ 0, got {v}"),
        })
    }
}

fn range(field: &'static str, r: &JointRange) -> Result<(), ConfigError> {
    if r.min_deg.is_finite() && r.max_deg.is_finite() && r.min_deg < r.max_deg {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            field,
            reason: format!("needs min_deg < max_deg, got {} … {}", r.min_deg, r.max_deg),
        })
    }
}

/// Largest configuration file read, bytes: a full configuration is a few kB.
pub const CONFIG_MAX_BYTES: u64 = 1 << 20;

/// The text of a configuration file: a regular file (a directory, a FIFO or a device such
/// as `/dev/zero` is refused before it is opened, so nothing blocks or reads forever) of at
/// most [`CONFIG_MAX_BYTES`].
pub fn read_config_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::other(
            "not a regular file (a directory, a FIFO or a device?)",
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(CONFIG_MAX_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > CONFIG_MAX_BYTES {
        return Err(std::io::Error::other(format!(
            "larger than {CONFIG_MAX_BYTES} bytes: not a configuration"
        )));
    }
    Ok(text)
}

/// The configuration file at `path` ([`read_config_file`]) as a `T`: JSON by its `.json`
/// extension, else YAML; not validated. Errors name the file.
pub fn parse_config_file<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let shown = path.display().to_string();
    let text = read_config_file(path).map_err(|source| ConfigError::Io {
        path: shown.clone(),
        source,
    })?;
    let parsed = if path.extension().is_some_and(|e| e == "json") {
        serde_json::from_str::<T>(&text).map_err(|e| e.to_string())
    } else {
        serde_saphyr::from_str::<T>(&text).map_err(|e| e.to_string())
    };
    parsed.map_err(|message| ConfigError::Parse {
        path: shown,
        message,
    })
}

impl TwinConfig {
    /// Parses YAML (a superset of JSON) and validates.
    pub fn from_yaml_str(text: &str, path_for_errors: &str) -> Result<Self, ConfigError> {
        let cfg: Self = serde_saphyr::from_str(text).map_err(|e| ConfigError::Parse {
            path: path_for_errors.to_owned(),
            message: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads a YAML or JSON file. This is the only I/O in the model, kept for the CLI edge.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let cfg: Self = parse_config_file(path)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks what the equations need (positive lengths, ordered ranges, rest posture
    /// inside the ranges).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = &self.finger;
        positive("finger.l1_mm", f.l1_mm)?;
        positive("finger.l2_mm", f.l2_mm)?;
        positive("finger.l3_mm", f.l3_mm)?;
        range("finger.theta1_deg", &f.theta1_deg)?;
        range("finger.theta2_deg", &f.theta2_deg)?;
        range("finger.theta3_deg", &f.theta3_deg)?;
        if !(self.mount.radius_mm.is_finite() && self.mount.radius_mm >= 0.0) {
            return Err(ConfigError::Invalid {
                field: "mount.radius_mm",
                reason: format!("must be a distance ≥ 0, got {}", self.mount.radius_mm),
            });
        }
        positive("knuckles.base_radius_mm", self.knuckles.base_radius_mm)?;
        positive("knuckles.middle_radius_mm", self.knuckles.middle_radius_mm)?;
        positive("knuckles.distal_radius_mm", self.knuckles.distal_radius_mm)?;
        positive("tendon.a1_mm", self.tendon.a1_mm)?;
        positive("tendon.a2_mm", self.tendon.a2_mm)?;
        positive("tendon.pin_radius_mm", self.tendon.pin_radius_mm)?;
        positive("tendon.stiffness_n_per_mm", self.tendon.stiffness_n_per_mm)?;
        positive("tendon.min_lever_arm_mm", self.tendon.min_lever_arm_mm)?;
        positive("joints.inertia2_kg_mm2", self.joints.inertia2_kg_mm2)?;
        positive("joints.inertia3_kg_mm2", self.joints.inertia3_kg_mm2)?;
        positive("servo.roller_radius_mm", self.servo.roller_radius_mm)?;
        positive("servo.inertia_kg_mm2", self.servo.inertia_kg_mm2)?;
        positive("servo.torque_per_amp_n_mm", self.servo.torque_per_amp_n_mm)?;
        positive("gear.inertia_kg_mm2", self.gear.inertia_kg_mm2)?;
        positive("gear.gearbox_ratio", self.gear.gearbox_ratio)?;
        positive("gear.spur_ratio", self.gear.spur_ratio)?;
        positive("stage.mass_kg", self.stage.mass_kg)?;
        positive("stage.depth_max_mm", self.stage.depth_max_mm)?;
        positive("carcass.vent_width_mm", self.carcass.vent_width_mm)?;
        positive("carcass.cavity_width_mm", self.carcass.cavity_width_mm)?;
        let c = &self.carcass;
        for (field, v) in [
            ("carcass.viscera_semi_axes_mm.0", c.viscera_semi_axes_mm[0]),
            ("carcass.viscera_semi_axes_mm.1", c.viscera_semi_axes_mm[1]),
            ("carcass.viscera_semi_axes_mm.2", c.viscera_semi_axes_mm[2]),
        ] {
            positive(field, v)?;
        }
        positive("carcass.vent_to_viscera_top_mm", c.vent_to_viscera_top_mm)?;
        if c.viscera_semi_axes_mm[0] != c.viscera_semi_axes_mm[1] {
            return Err(ConfigError::Invalid {
                field: "carcass.viscera_semi_axes_mm",
                reason: format!(
                    "the contact model needs viscera round about the insertion axis: give x and y \
                     the same semi-axis, got {} and {}",
                    c.viscera_semi_axes_mm[0], c.viscera_semi_axes_mm[1]
                ),
            });
        }
        let t = &self.tissue;
        positive(
            "tissue.viscera_stiffness_n_per_mm1_5",
            t.viscera_stiffness_n_per_mm1_5,
        )?;
        positive(
            "tissue.friction_stiffness_n_per_mm",
            t.friction_stiffness_n_per_mm,
        )?;
        positive("tissue.viscera_density_kg_m3", t.viscera_density_kg_m3)?;
        positive("tissue.attachment_detach_n", t.attachment_detach_n)?;
        for (field, v) in [
            (
                "tissue.viscera_damping_s_per_mm",
                t.viscera_damping_s_per_mm,
            ),
            ("tissue.friction_coefficient", t.friction_coefficient),
            ("tissue.viscera_drag_n_s_per_mm", t.viscera_drag_n_s_per_mm),
            (
                "tissue.attachment_stiffness_n_per_mm",
                t.attachment_stiffness_n_per_mm,
            ),
            ("tissue.vent_stiffness_n_per_mm", t.vent_stiffness_n_per_mm),
            (
                "tissue.vent_friction_coefficient",
                t.vent_friction_coefficient,
            ),
            ("tissue.wall_stiffness_n_per_mm", t.wall_stiffness_n_per_mm),
            ("tissue.wall_damping_n_s_per_mm", t.wall_damping_n_s_per_mm),
            ("tissue.hold_min_n", t.hold_min_n),
        ] {
            non_negative(field, v)?;
        }
        self.validate_drives()?;
        if self.sim.max_substep_ns == 0 {
            return Err(ConfigError::Invalid {
                field: "sim.max_substep_ns",
                reason: "must be at least 1 ns".into(),
            });
        }
        if !(0.0..=1.0).contains(&self.joints.stop_restitution) {
            return Err(ConfigError::Invalid {
                field: "joints.stop_restitution",
                reason: format!("must be within 0…1, got {}", self.joints.stop_restitution),
            });
        }
        for (field, bad) in [
            ("servo.reel_min_mm", self.servo.reel_min_mm > 0.0),
            ("servo.reel_max_mm", self.servo.reel_max_mm <= 0.0),
        ] {
            if bad {
                return Err(ConfigError::Invalid {
                    field,
                    reason: "the reel travel must contain 0 (the rest posture)".into(),
                });
            }
        }
        Ok(())
    }

    /// The rest posture (D-H θ2, θ3): outward against both upper chamfer stops, where
    /// the preloaded springs hold it.
    pub fn rest_theta23_deg(&self) -> [f64; 2] {
        [
            self.finger.theta2_deg.max_deg,
            self.finger.theta3_deg.max_deg,
        ]
    }
}
