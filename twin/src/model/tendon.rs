//! The tendon stroke model (§1.5, eq. 3) and its mapping to D-H angles.
//!
//! Eq. 3, as printed (angles in rad; a1 = 80, a2 = 36, r = 1.5 mm):
//!
//! ```text
//! S_β = (a1 + a2)(cos β − 1) + r·β                                 0 ≤ β ≤ 10°
//! S_θ = a2·cos(θ2+θ3) + a1·cos θ2 + r·θ2 + r·(θ2+θ3) − a1 − a2      0 ≤ θ2 ≤ 4°, 0 ≤ θ3 ≤ 37°
//! ```
//!
//! Inclination ↔ D-H: θ2_DH = 90° + β (outward) or 90° − θ2 (inward), θ3_DH = −θ3.
//!
//! # The paper's figures do not follow from eq. 3
//! The text quotes 0.8 mm of contraction at β = 0.17 rad and a plateau near 2.5 mm while
//! bending. Eq. 3 gives S_β(0.17 rad) = −1.418 mm (S_β(10°) = −1.500 mm) and, at Table 1's
//! full bend (θ2 = 4°, θ3 = 37°), S_θ = −7.848 mm, with no plateau (S_θ keeps falling
//! with θ3). The twin implements the equation, not the quoted figures.
//!
//! # Sign of the outward branch, and the stroke
//! The cosines are even in the angle, so eq. 3 shortens the tendon for an outward tilt
//! as well as for bending. Taken literally, a pulled tendon would then drive the finger
//! further outward against its own rest stop and could never bend it. The twin keeps
//! eq. 3's magnitudes and gives the outward branch the sign Fig. 5's geometry needs
//! (tilting away from the tendon side lengthens its path): the tendon path, relative to
//! the straight finger, is
//!
//! ```text
//! Δℓ = S_θ(u, v)                                  u ≥ 0 (inward, u = 90° − θ2_DH)
//! Δℓ = −S_β(−u) + a2·(cos v − 1) + r·v            u < 0 (outward; the distal term is
//!                                                        S_θ(0, v), so Δℓ is continuous)
//! ```
//!
//! with v = −θ3_DH. The **stroke** is what the servo has reeled in since the rest
//! posture, positive = reeled in (the CAN protocol's convention):
//! `stroke = Δℓ(rest) − Δℓ(pose)`. It is 0 at rest, +1.500 mm at the straight finger and
//! +9.348 mm at Table 1's full bend.

use super::config::TwinConfig;

/// The eq. 3 parameters and the rest posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TendonModel {
    /// a1 = AB, mm.
    pub a1_mm: f64,
    /// a2 = BC, mm.
    pub a2_mm: f64,
    /// Pin radius r, mm.
    pub r_mm: f64,
    /// Rest posture (D-H θ2, θ3), degrees.
    pub rest_deg: [f64; 2],
    rest_path_mm: f64,
}

/// Eq. 3, state a→b, as printed: tendon length change for the rest tilt β (deg in, rad
/// inside), mm, negative = shorter.
pub fn s_beta_mm(a1_mm: f64, a2_mm: f64, r_mm: f64, beta_deg: f64) -> f64 {
    let b = beta_deg.to_radians();
    (a1_mm + a2_mm) * (b.cos() - 1.0) + r_mm * b
}

/// Eq. 3, state b→c, as printed: tendon length change for the inward inclinations θ2, θ3
/// (deg in, rad inside), mm, negative = shorter.
pub fn s_theta_mm(a1_mm: f64, a2_mm: f64, r_mm: f64, theta2_deg: f64, theta3_deg: f64) -> f64 {
    let (t2, t3) = (theta2_deg.to_radians(), theta3_deg.to_radians());
    a2_mm * (t2 + t3).cos() + a1_mm * t2.cos() + r_mm * t2 + r_mm * (t2 + t3) - a1_mm - a2_mm
}

/// Inclination angles of Fig. 5 for a D-H pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inclination {
    /// Outward tilt β of the middle knuckle, deg (0 when tilted inward).
    pub beta_deg: f64,
    /// Inward tilt θ2 of the middle knuckle, deg (0 when tilted outward).
    pub theta2_deg: f64,
    /// Inward tilt θ3 of the distal knuckle against the middle, deg.
    pub theta3_deg: f64,
}

/// D-H (θ2, θ3) → inclinations: θ2_DH = 90° + β or 90° − θ2, θ3_DH = −θ3.
pub fn dh_to_inclination(theta2_dh_deg: f64, theta3_dh_deg: f64) -> Inclination {
    let u = 90.0 - theta2_dh_deg;
    Inclination {
        beta_deg: (-u).max(0.0),
        theta2_deg: u.max(0.0),
        theta3_deg: -theta3_dh_deg,
    }
}

/// Inclinations → D-H (θ2, θ3); a β > 0 wins over θ2 (they exclude each other).
pub fn inclination_to_dh(inc: Inclination) -> [f64; 2] {
    let t2 = if inc.beta_deg > 0.0 {
        90.0 + inc.beta_deg
    } else {
        90.0 - inc.theta2_deg
    };
    [t2, 0.0 - inc.theta3_deg]
}

impl TendonModel {
    /// From the configuration.
    pub fn new(cfg: &TwinConfig) -> Self {
        let t = &cfg.tendon;
        let mut m = Self {
            a1_mm: t.a1_mm,
            a2_mm: t.a2_mm,
            r_mm: t.pin_radius_mm,
            rest_deg: cfg.rest_theta23_deg(),
            rest_path_mm: 0.0,
        };
        // The same arithmetic as the plant's (π/2 − θ2 in rad), so the rest stroke is 0.0
        // exactly rather than within round-off.
        m.rest_path_mm = m.path_change_rad(
            core::f64::consts::FRAC_PI_2 - m.rest_deg[0].to_radians(),
            -m.rest_deg[1].to_radians(),
        );
        m
    }

    /// Δℓ(u, v): tendon path against the straight finger, mm (u, v inward, rad).
    fn path_change_rad(&self, u: f64, v: f64) -> f64 {
        let (a1, a2, r) = (self.a1_mm, self.a2_mm, self.r_mm);
        if u >= 0.0 {
            a2 * (u + v).cos() + a1 * u.cos() + r * u + r * (u + v) - a1 - a2
        } else {
            -((a1 + a2) * (u.cos() - 1.0) - r * u) + a2 * (v.cos() - 1.0) + r * v
        }
    }

    /// ∂Δℓ/∂u, ∂Δℓ/∂v, mm/rad.
    fn path_gradient_rad(&self, u: f64, v: f64) -> [f64; 2] {
        let (a1, a2, r) = (self.a1_mm, self.a2_mm, self.r_mm);
        if u >= 0.0 {
            [
                -a1 * u.sin() - a2 * (u + v).sin() + 2.0 * r,
                -a2 * (u + v).sin() + r,
            ]
        } else {
            [(a1 + a2) * u.sin() + r, -a2 * v.sin() + r]
        }
    }

    /// Reeled-in tendon length since the rest posture (positive = reeled in), mm, for a
    /// D-H pose. Defined for any angles; meaningful inside Table 1's box.
    pub fn stroke_mm(&self, theta2_dh_deg: f64, theta3_dh_deg: f64) -> f64 {
        self.stroke_rad(
            core::f64::consts::FRAC_PI_2 - theta2_dh_deg.to_radians(),
            -theta3_dh_deg.to_radians(),
        )
    }

    /// [`Self::stroke_mm`] with u = 90° − θ2_DH, v = −θ3_DH in rad (the dynamics' form).
    pub fn stroke_rad(&self, u: f64, v: f64) -> f64 {
        self.rest_path_mm - self.path_change_rad(u, v)
    }

    /// Stroke and its gradient (see [`Self::stroke_gradient_dh`]) at once, from u =
    /// π/2 − θ2_DH and v = −θ3_DH in rad, with two `sin_cos` calls: the dynamics' hot path.
    pub fn stroke_and_gradient_rad(&self, u: f64, v: f64) -> (f64, [f64; 2]) {
        self.stroke_and_gradient_trig(u, v, u.sin_cos(), v.sin_cos())
    }

    /// [`Self::stroke_and_gradient_rad`] with (sin, cos) of u and of v already at hand.
    pub fn stroke_and_gradient_trig(
        &self,
        u: f64,
        v: f64,
        (su, cu): (f64, f64),
        (sv, cv): (f64, f64),
    ) -> (f64, [f64; 2]) {
        let (a1, a2, r) = (self.a1_mm, self.a2_mm, self.r_mm);
        if u >= 0.0 {
            let s_uv = su * cv + cu * sv;
            let c_uv = cu * cv - su * sv;
            let path = a2 * c_uv + a1 * cu + r * u + r * (u + v) - a1 - a2;
            (
                self.rest_path_mm - path,
                [-a1 * su - a2 * s_uv + 2.0 * r, -a2 * s_uv + r],
            )
        } else {
            let path = -((a1 + a2) * (cu - 1.0) - r * u) + a2 * (cv - 1.0) + r * v;
            (self.rest_path_mm - path, [(a1 + a2) * su + r, -a2 * sv + r])
        }
    }

    /// ∂stroke/∂θ2_DH, ∂stroke/∂θ3_DH, mm/rad: the tendon's generalized moment arms
    /// (τ_j = T·∂S/∂θ_j). Negative = pulling bends the joint inward.
    pub fn stroke_gradient_dh(&self, theta2_dh_rad: f64, theta3_dh_rad: f64) -> [f64; 2] {
        let u = core::f64::consts::FRAC_PI_2 - theta2_dh_rad;
        let v = -theta3_dh_rad;
        let [gu, gv] = self.path_gradient_rad(u, v);
        // stroke = const − Δℓ; u = π/2 − θ2 ⇒ ∂/∂θ2 = −∂/∂u; v = −θ3 ⇒ ∂/∂θ3 = −∂/∂v.
        [gu, gv]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_finite_difference() {
        let m = TendonModel::new(&TwinConfig::default());
        for &(t2, t3) in &[
            (95.0f64, -10.0f64),
            (88.0, -30.0),
            (99.0, -1.0),
            (87.0, -5.0),
        ] {
            let (a, b) = (t2.to_radians(), t3.to_radians());
            let h = 1e-7;
            let s = |x: f64, y: f64| m.stroke_mm(x.to_degrees(), y.to_degrees());
            let d2 = (s(a + h, b) - s(a - h, b)) / (2.0 * h);
            let d3 = (s(a, b + h) - s(a, b - h)) / (2.0 * h);
            let g = m.stroke_gradient_dh(a, b);
            assert!((g[0] - d2).abs() < 1e-5, "{t2} {t3}: {g:?} vs {d2}");
            assert!((g[1] - d3).abs() < 1e-5, "{t2} {t3}: {g:?} vs {d3}");
            let (s2, g2) = m.stroke_and_gradient_rad(core::f64::consts::FRAC_PI_2 - a, -b);
            assert!((s2 - s(a, b)).abs() < 1e-12);
            assert!((g2[0] - g[0]).abs() < 1e-12 && (g2[1] - g[1]).abs() < 1e-12);
        }
    }
}
