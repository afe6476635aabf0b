//! A rigid transform of SE(3) (thesis eq. 6.2: `x_{k,q} = T_k(x_q^0)`).

use glam::{DMat4, DQuat, DVec3};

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

    /// As a 4x4 matrix.
    pub fn matrix(&self) -> DMat4 {
        DMat4::from_rotation_translation(self.rot, self.trans)
    }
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
}
