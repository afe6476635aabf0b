//! A rigid transform of SE(3) (thesis eq. 6.2: `x_{k,q} = T_k(x_q^0)`).

use glam::{DMat3, DMat4, DQuat, DVec3};

/// `p -> rot * p + trans`: a rotation (unit quaternion) then a translation, in world
/// coordinates.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Rigid {
    /// The rotation (unit quaternion).
    pub rot: DQuat,
    /// The translation, applied after the rotation.
    pub trans: DVec3,
}

impl Default for Rigid {
    fn default() -> Self {
        Rigid::IDENTITY
    }
}

impl Rigid {
    /// The identity transform.
    pub const IDENTITY: Rigid = Rigid {
        rot: DQuat::IDENTITY,
        trans: DVec3::ZERO,
    };

    /// The transform `p -> rot * p + trans`.
    pub fn new(rot: DQuat, trans: DVec3) -> Rigid {
        Rigid { rot, trans }
    }

    /// The image of the point `p`.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rot * p + self.trans
    }

    /// The image of the direction `v` (rotation only).
    pub fn rotate(&self, v: DVec3) -> DVec3 {
        self.rot * v
    }

    /// `self ∘ other`: `other` first, then `self`.
    pub fn compose(&self, other: &Rigid) -> Rigid {
        Rigid {
            rot: (self.rot * other.rot).normalize(),
            trans: self.rot * other.trans + self.trans,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Rigid {
        let inv = self.rot.conjugate();
        Rigid {
            rot: inv,
            trans: -(inv * self.trans),
        }
    }

    /// The rigid motion that takes the points `src` closest to `dst` in least squares
    /// (`min Σ |T(src_i) - dst_i|²`; the Kabsch / Procrustes problem): the translation matches
    /// the centroids and the rotation maximises `tr(Rᵀ A)` of the cross-covariance
    /// `A = Σ (dst_i - d̄)(src_i - s̄)ᵀ`, found by the fixed-point iteration of Müller, Bender,
    /// Chentanez and Macklin, "A robust method to extract the rotational part of
    /// deformations" (MIG 2016), which needs no SVD and is stable for flat or collinear sets
    /// (whose rotation about the line is then arbitrary). `None` for no points or different
    /// lengths.
    pub fn fit(src: &[DVec3], dst: &[DVec3]) -> Option<Rigid> {
        if src.is_empty() || src.len() != dst.len() {
            return None;
        }
        let n = src.len() as f64;
        let cs = src.iter().copied().sum::<DVec3>() / n;
        let cd = dst.iter().copied().sum::<DVec3>() / n;
        let a = src.iter().zip(dst).fold(DMat3::ZERO, |a, (s, d)| {
            let (s, d) = (*s - cs, *d - cd);
            a + DMat3::from_cols(d * s.x, d * s.y, d * s.z)
        });
        let rot = rotation_of(&a);
        Some(Rigid::new(rot, cd - rot * cs))
    }

    /// As a 4x4 matrix.
    pub fn matrix(&self) -> DMat4 {
        DMat4::from_rotation_translation(self.rot, self.trans)
    }
}

/// The rotation `R` maximising `tr(Rᵀ A)` (Müller et al. 2016): `R ← exp(ω) R` with
/// `ω = Σ_i r_i × a_i / |Σ_i r_i · a_i|` over the columns, until `ω` vanishes.
fn rotation_of(a: &DMat3) -> DQuat {
    let scale = a.x_axis.length() + a.y_axis.length() + a.z_axis.length();
    let mut q = DQuat::IDENTITY;
    if scale == 0.0 {
        return q;
    }
    for _ in 0..200 {
        let r = DMat3::from_quat(q);
        let num = r.x_axis.cross(a.x_axis) + r.y_axis.cross(a.y_axis) + r.z_axis.cross(a.z_axis);
        let den = (r.x_axis.dot(a.x_axis) + r.y_axis.dot(a.y_axis) + r.z_axis.dot(a.z_axis)).abs()
            + 1e-12 * scale;
        let w = num / den;
        let angle = w.length();
        if angle < 1e-15 {
            break;
        }
        q = (DQuat::from_axis_angle(w / angle, angle) * q).normalize();
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_and_inverse() {
        let a = Rigid::new(DQuat::from_rotation_y(0.7), DVec3::new(1.0, -2.0, 0.5));
        let b = Rigid::new(DQuat::from_rotation_x(-0.3), DVec3::new(0.2, 0.0, 3.0));
        let p = DVec3::new(0.3, 0.4, -1.2);
        let ab = a.compose(&b).apply(p);
        assert!((ab - a.apply(b.apply(p))).length() < 1e-14);
        assert!((a.inverse().apply(a.apply(p)) - p).length() < 1e-14);
        assert!((a.matrix().transform_point3(p) - a.apply(p)).length() < 1e-14);
    }

    #[test]
    fn fit_recovers_a_rigid_motion() {
        let t = Rigid::new(
            DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 2.9),
            DVec3::new(4.0, -1.0, 0.25),
        );
        let src: Vec<DVec3> = (0..20)
            .map(|i| {
                let f = i as f64;
                DVec3::new((f * 0.7).sin(), (f * 1.3).cos() * 2.0, f * 0.1 - 1.0)
            })
            .collect();
        let dst: Vec<DVec3> = src.iter().map(|&p| t.apply(p)).collect();
        let fit = Rigid::fit(&src, &dst).unwrap();
        for (s, d) in src.iter().zip(&dst) {
            assert!((fit.apply(*s) - *d).length() < 1e-9, "{:?}", fit);
        }
    }

    #[test]
    fn fit_of_a_deformed_set_is_the_least_squares_rotation() {
        // a stretched square: the best rotation is still the one applied (symmetry)
        let rot = DQuat::from_rotation_z(0.4);
        let src = [
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
        ];
        let dst: Vec<DVec3> = src
            .iter()
            .map(|p| rot * (*p * DVec3::new(2.0, 1.0, 1.0)))
            .collect();
        let fit = Rigid::fit(&src, &dst).unwrap();
        assert!(fit.rot.angle_between(rot) < 1e-9, "{:?}", fit.rot);
        assert!(fit.trans.length() < 1e-12);
        assert!(Rigid::fit(&[], &[]).is_none());
        assert!(Rigid::fit(&src, &dst[..2]).is_none());
    }
}
