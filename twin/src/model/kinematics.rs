//! Finger and hand kinematics (§1.3, §1.4, Table 1, eq. 1 corrected).
//!
//! Frame 0 of a finger has z0 along its joint-1 (gear) axis, origin on the base plate,
//! and x0 pointing at the hand axis when θ1 = 0: θ2 < 90° then bends the finger toward
//! the hand axis. The hand frame has z along the insertion axis, origin at the base plate.

use super::config::{FingerConfig, MountConfig, TwinConfig};
use nalgebra::{Matrix3, Matrix4, Vector3};

/// Finger index of the fixed middle finger.
pub const MIDDLE: usize = 0;
/// Finger index of the side finger whose θ1 = +gear angle.
pub const LEFT: usize = 1;
/// Finger index of the side finger whose θ1 = −gear angle.
pub const RIGHT: usize = 2;

/// Standard D-H link transform `Rot(z,θ)·Trans(0,0,d)·Trans(a,0,0)·Rot(x,α)` (eq. 1 as
/// corrected in PAPER.md), angles in radians, lengths in mm.
pub fn dh_transform(theta_rad: f64, d_mm: f64, a_mm: f64, alpha_rad: f64) -> Matrix4<f64> {
    let (st, ct) = theta_rad.sin_cos();
    let (sa, ca) = alpha_rad.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a_mm * ct,
        st,
        ct * ca,
        -ct * sa,
        a_mm * st,
        0.0,
        sa,
        ca,
        d_mm,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// All frames of one finger, in its frame 0.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerFrames {
    /// `0T1`, `0T2`, `0T3` (frame 3 is the fingertip).
    pub t: [Matrix4<f64>; 3],
    /// Fingertip position, mm.
    pub p_mm: Vector3<f64>,
    /// Fingertip orientation `0R3`.
    pub r: Matrix3<f64>,
}

impl FingerFrames {
    /// Origins of frames 0…3: base, joint 2, joint 3, tip — the knuckle segment ends.
    pub fn origins_mm(&self) -> [Vector3<f64>; 4] {
        let o = |m: &Matrix4<f64>| Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
        [
            Vector3::zeros(),
            o(&self.t[0]),
            o(&self.t[1]),
            o(&self.t[2]),
        ]
    }
}

/// One inverse-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// (θ1, θ2, θ3), degrees, each in (−180, 180].
    pub theta_deg: [f64; 3],
    /// Whether all three lie inside the configured joint ranges.
    pub in_range: bool,
}

/// Every tip-position IK solution (up to four).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IkSolutions {
    /// The solutions: for each θ1 branch (ρ ≥ 0 first, then ρ < 0), both elbows
    /// (θ3 ≤ 0 first). Coincident elbows (θ3 = 0 or 180°) are reported once.
    pub solutions: Vec<IkSolution>,
    /// True when the target is on the joint-1 axis: θ1 is then free; the solutions are
    /// given for θ1 = 0 and hold for any θ1 (the ρ < 0 branch is then the same set).
    pub theta1_free: bool,
}

/// Kinematics of one finger (the three are alike).
#[derive(Debug, Clone, PartialEq)]
pub struct FingerKinematics {
    /// L1, mm.
    pub l1_mm: f64,
    /// L2, mm.
    pub l2_mm: f64,
    /// L3, mm.
    pub l3_mm: f64,
    ranges: FingerConfig,
}

/// Tolerance (mm) under which a target counts as on the joint-1 axis.
const AXIS_EPS_MM: f64 = 1e-9;

fn wrap_deg(a: f64) -> f64 {
    let mut x = a % 360.0;
    if x <= -180.0 {
        x += 360.0;
    } else if x > 180.0 {
        x -= 360.0;
    }
    x
}

impl FingerKinematics {
    /// From the finger section of the configuration.
    pub fn new(f: &FingerConfig) -> Self {
        Self {
            l1_mm: f.l1_mm,
            l2_mm: f.l2_mm,
            l3_mm: f.l3_mm,
            ranges: f.clone(),
        }
    }

    /// Forward kinematics by chaining the D-H transforms of Table 1 (α1 = 90°, PAPER.md).
    pub fn fk(&self, theta_deg: [f64; 3]) -> FingerFrames {
        let [t1, t2, t3] = theta_deg.map(f64::to_radians);
        let a01 = dh_transform(t1, self.l1_mm, 0.0, core::f64::consts::FRAC_PI_2);
        let a12 = dh_transform(t2, 0.0, self.l2_mm, 0.0);
        let a23 = dh_transform(t3, 0.0, self.l3_mm, 0.0);
        let t02 = a01 * a12;
        let t03 = t02 * a23;
        let p_mm = Vector3::new(t03[(0, 3)], t03[(1, 3)], t03[(2, 3)]);
        let r = t03.fixed_view::<3, 3>(0, 0).into_owned();
        FingerFrames {
            t: [a01, t02, t03],
            p_mm,
            r,
        }
    }

    /// The four segment ends (base, joint 2, joint 3, tip) from the closed form — the
    /// hot path of clearance checks, equal to `fk(..).origins_mm()`.
    pub fn chain_points_mm(&self, theta_deg: [f64; 3]) -> [Vector3<f64>; 4] {
        self.chain_points_array_mm(theta_deg).map(Vector3::from)
    }

    /// [`Self::chain_points_mm`] as plain arrays (cheap in unoptimised builds too).
    pub fn chain_points_array_mm(&self, theta_deg: [f64; 3]) -> [[f64; 3]; 4] {
        self.chain_points_from_trig(theta_deg[0].to_radians().sin_cos(), planar_trig(theta_deg))
    }

    /// The chain points from (sin, cos) of θ1 and [sin θ2, cos θ2, sin(θ2+θ3), cos(θ2+θ3)].
    pub fn chain_points_from_trig(
        &self,
        (s1, c1): (f64, f64),
        [s2, c2, s23, c23]: [f64; 4],
    ) -> [[f64; 3]; 4] {
        let rho2 = self.l2_mm * c2;
        let rho3 = rho2 + self.l3_mm * c23;
        let z2 = self.l1_mm + self.l2_mm * s2;
        let z3 = z2 + self.l3_mm * s23;
        [
            [0.0; 3],
            [0.0, 0.0, self.l1_mm],
            [c1 * rho2, s1 * rho2, z2],
            [c1 * rho3, s1 * rho3, z3],
        ]
    }

    /// Whether a pose is inside the configured ranges.
    pub fn in_range(&self, theta_deg: [f64; 3]) -> bool {
        self.ranges.theta1_deg.contains(theta_deg[0])
            && self.ranges.theta2_deg.contains(theta_deg[1])
            && self.ranges.theta3_deg.contains(theta_deg[2])
    }

    /// Every tip-position solution; empty when the target is out of reach.
    ///
    /// The planar 2R problem in (ρ, z − L1) has two elbows; ρ = ±√(x²+y²) gives the two
    /// θ1 branches (θ1 and θ1 + 180°), since ρ may be negative inside Table 1.
    pub fn ik(&self, p_mm: Vector3<f64>) -> IkSolutions {
        let (l2, l3) = (self.l2_mm, self.l3_mm);
        let h = p_mm.z - self.l1_mm;
        let rxy = p_mm.x.hypot(p_mm.y);
        let theta1_free = rxy < AXIS_EPS_MM;
        let mut out = IkSolutions {
            solutions: Vec::with_capacity(4),
            theta1_free,
        };
        let c3 = (rxy * rxy + h * h - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
        if c3.is_nan() || c3.abs() > 1.0 + 1e-12 {
            return out;
        }
        let c3 = c3.clamp(-1.0, 1.0);
        let t3_abs = c3.acos();
        let branches: &[(f64, f64)] = if theta1_free {
            &[(0.0, 0.0)]
        } else {
            &[
                (1.0, p_mm.y.atan2(p_mm.x)),
                (-1.0, (-p_mm.y).atan2(-p_mm.x)),
            ]
        };
        for &(sign, t1) in branches {
            let rho = sign * rxy;
            let elbows: &[f64] = if t3_abs < 1e-12 || (core::f64::consts::PI - t3_abs) < 1e-12 {
                &[1.0]
            } else {
                &[-1.0, 1.0]
            };
            for &e in elbows {
                let t3 = e * t3_abs;
                let t2 = h.atan2(rho) - (l3 * t3.sin()).atan2(l2 + l3 * t3.cos());
                let theta_deg = [
                    wrap_deg(t1.to_degrees()),
                    wrap_deg(t2.to_degrees()),
                    wrap_deg(t3.to_degrees()),
                ];
                out.solutions.push(IkSolution {
                    theta_deg,
                    in_range: self.in_range(theta_deg),
                });
            }
        }
        out
    }
}

/// Placement of one finger's frame 0 in the hand frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerMount {
    /// Joint-1 axis position on the base plate (z = 0), mm.
    pub position_mm: Vector3<f64>,
    /// Rotation of frame 0 about the hand z axis, rad (x0 points at the hand axis).
    pub yaw_rad: f64,
    sin_cos_yaw: (f64, f64),
}

impl FingerMount {
    /// A mount at `position_mm` (z = 0) turned by `yaw_rad` about the hand z axis.
    pub fn new(position_mm: Vector3<f64>, yaw_rad: f64) -> Self {
        Self {
            position_mm,
            yaw_rad,
            sin_cos_yaw: yaw_rad.sin_cos(),
        }
    }

    /// Maps a point from this finger's frame 0 to the hand frame.
    pub fn to_hand(&self, p: Vector3<f64>) -> Vector3<f64> {
        Vector3::from(self.to_hand_array([p.x, p.y, p.z]))
    }

    /// (sin, cos) of the yaw.
    pub fn sin_cos_yaw(&self) -> (f64, f64) {
        self.sin_cos_yaw
    }

    /// [`Self::to_hand`] on plain arrays.
    pub fn to_hand_array(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.sin_cos_yaw;
        let o = &self.position_mm;
        [
            c * p[0] - s * p[1] + o.x,
            s * p[0] + c * p[1] + o.y,
            p[2] + o.z,
        ]
    }
}

/// The three fingers on the base.
///
/// The middle finger is fixed at θ1 = 0; the side fingers sit on the external spur pair,
/// which counter-rotates them: left θ1 = +γ, right θ1 = −γ for gear angle γ.
#[derive(Debug, Clone, PartialEq)]
pub struct HandKinematics {
    /// The (identical) finger chain.
    pub finger: FingerKinematics,
    /// Mounts, indexed by [`MIDDLE`], [`LEFT`], [`RIGHT`].
    pub mounts: [FingerMount; 3],
}

impl HandKinematics {
    /// From the configuration.
    pub fn new(cfg: &TwinConfig) -> Self {
        Self {
            finger: FingerKinematics::new(&cfg.finger),
            mounts: mounts(&cfg.mount),
        }
    }

    /// θ1 of each finger for a gear angle γ (degrees).
    pub fn theta1_deg_for_gear(gear_deg: f64) -> [f64; 3] {
        [0.0, gear_deg, 0.0 - gear_deg]
    }

    /// [`Self::chain_points_hand_mm`] as plain arrays.
    pub fn chain_points_hand_array_mm(
        &self,
        fingers_theta_deg: &[[f64; 3]; 3],
    ) -> [[[f64; 3]; 4]; 3] {
        // The fingers usually share θ2 and θ3 (one tendon): their sines are taken once.
        let mut planar = [[0.0; 4]; 3];
        core::array::from_fn(|k| {
            let th = fingers_theta_deg[k];
            let same = |j: usize| {
                let o = fingers_theta_deg[j];
                o[1].to_bits() == th[1].to_bits() && o[2].to_bits() == th[2].to_bits()
            };
            planar[k] = match (0..k).find(|&j| same(j)) {
                Some(j) => planar[j],
                None => planar_trig(th),
            };
            let trig = planar[k];
            self.finger
                .chain_points_from_trig(th[0].to_radians().sin_cos(), trig)
                .map(|p| self.mounts[k].to_hand_array(p))
        })
    }

    /// Segment ends of every finger in the hand frame.
    pub fn chain_points_hand_mm(
        &self,
        fingers_theta_deg: &[[f64; 3]; 3],
    ) -> [[Vector3<f64>; 4]; 3] {
        core::array::from_fn(|k| {
            self.finger
                .chain_points_mm(fingers_theta_deg[k])
                .map(|p| self.mounts[k].to_hand(p))
        })
    }
}

/// (sin θ2, cos θ2, sin(θ2+θ3), cos(θ2+θ3)) of a finger's angles in degrees.
fn planar_trig(theta_deg: [f64; 3]) -> [f64; 4] {
    let t2 = theta_deg[1].to_radians();
    let t3 = theta_deg[2].to_radians();
    let (s2, c2) = t2.sin_cos();
    let (s23, c23) = (t2 + t3).sin_cos();
    [s2, c2, s23, c23]
}

fn mounts(m: &MountConfig) -> [FingerMount; 3] {
    let az = [
        m.middle_azimuth_deg,
        m.middle_azimuth_deg + m.side_spacing_deg,
        m.middle_azimuth_deg - m.side_spacing_deg,
    ];
    az.map(|a| {
        let a = a.to_radians();
        FingerMount::new(
            Vector3::new(m.radius_mm * a.cos(), m.radius_mm * a.sin(), 0.0),
            a + core::f64::consts::PI,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_finger_tip_is_211_mm_up() {
        let k = FingerKinematics::new(&FingerConfig::default());
        let f = k.fk([0.0, 90.0, 0.0]);
        assert!((f.p_mm - Vector3::new(0.0, 0.0, 211.0)).norm() < 1e-12);
    }

    #[test]
    fn mounts_point_at_the_axis() {
        let h = HandKinematics::new(&TwinConfig::default());
        for m in &h.mounts {
            let inward = m.to_hand(Vector3::new(1.0, 0.0, 0.0)) - m.position_mm;
            let to_axis = -m.position_mm.normalize();
            assert!((inward - to_axis).norm() < 1e-12);
        }
    }
}
