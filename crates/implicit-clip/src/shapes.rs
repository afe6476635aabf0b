//! Analytic implicit shapes with exact gradients, and CSG combinations (thesis 5.2: the
//! implicit inputs of the clipped CVT; these are the test shapes of thesis 5.3).
//!
//! Every shape follows the crate convention (`value < 0` inside). Sphere, torus, box and
//! capsule are exact signed distance functions; the gyroid sheet is not (see
//! [`GyroidInSphere`]). CSG uses `min` / `max` (union / intersection, difference
//! `max(a, -b)`), which keeps the sign convention exactly but is only a bound on the distance.

use crate::Implicit;
use glam::DVec3;
use std::f64::consts::PI;

/// An analytic shape: an [`Implicit`] that may also know its exact volume and its sharp
/// features (thesis 5.2.2.3, Figure 5.3).
pub trait AnalyticShape: Implicit {
    /// The exact volume of `V`, where known in closed form (`None` otherwise, e.g. for CSG).
    fn exact_volume(&self) -> Option<f64> {
        None
    }
    /// Points on the shape's sharp features (edges and corners) about `spacing` apart, to be
    /// passed as [`crate::clip::ClipOptions::features`] (thesis 5.2.2.3). Smooth shapes have
    /// none. A non-positive or non-finite `spacing` gives only the corners.
    fn feature_points(&self, _spacing: f64) -> Vec<DVec3> {
        Vec::new()
    }
}

impl<T: AnalyticShape + ?Sized> AnalyticShape for Box<T> {
    fn exact_volume(&self) -> Option<f64> {
        (**self).exact_volume()
    }
    fn feature_points(&self, spacing: f64) -> Vec<DVec3> {
        (**self).feature_points(spacing)
    }
}

impl<T: AnalyticShape + ?Sized> AnalyticShape for std::sync::Arc<T> {
    fn exact_volume(&self) -> Option<f64> {
        (**self).exact_volume()
    }
    fn feature_points(&self, spacing: f64) -> Vec<DVec3> {
        (**self).feature_points(spacing)
    }
}

/// `v / |v|`, or `None` for a zero (or non-finite) vector.
fn unit(v: DVec3) -> Option<DVec3> {
    let l = v.length();
    (l > 0.0 && l.is_finite()).then(|| v / l)
}

/// The ball of centre `center` and radius `r`: `f(x) = |x - c| - r`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: DVec3,
    /// Radius (`> 0`).
    pub r: f64,
}

impl Implicit for Sphere {
    fn value(&self, p: DVec3) -> f64 {
        (p - self.center).length() - self.r
    }
    /// `(x - c) / |x - c|`; `None` at the centre.
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        unit(p - self.center)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (self.center - self.r, self.center + self.r)
    }
}

impl AnalyticShape for Sphere {
    /// `4/3 pi r^3`.
    fn exact_volume(&self) -> Option<f64> {
        Some(4.0 / 3.0 * PI * self.r.powi(3))
    }
}

/// The solid torus about the `z` axis, centred at the origin, of major radius `big_r` (centre
/// of the tube to the axis) and minor radius `r < big_r`:
/// `f(x) = |(sqrt(x^2 + y^2) - R, z)| - r` (a signed distance function).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Torus {
    /// Major radius `R`.
    pub big_r: f64,
    /// Minor (tube) radius `r`.
    pub r: f64,
}

impl Implicit for Torus {
    fn value(&self, p: DVec3) -> f64 {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        (rho - self.big_r).hypot(p.z) - self.r
    }
    /// The unit vector from the nearest point of the tube's core circle; `None` on the core
    /// circle and on the `z` axis.
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        if rho == 0.0 {
            return None;
        }
        let core = DVec3::new(p.x / rho * self.big_r, p.y / rho * self.big_r, 0.0);
        unit(p - core)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        let e = self.big_r + self.r;
        (DVec3::new(-e, -e, -self.r), DVec3::new(e, e, self.r))
    }
}

impl AnalyticShape for Torus {
    /// `2 pi^2 R r^2` (Pappus).
    fn exact_volume(&self) -> Option<f64> {
        Some(2.0 * PI * PI * self.big_r * self.r * self.r)
    }
}

/// The axis-aligned box `[-half, half]` centred at the origin, with its exact signed distance
/// `|max(q, 0)| + min(max_i q_i, 0)`, `q = |x| - half`. It has 12 sharp edges and 8 corners
/// (the cube of thesis Figure 5.3).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BoxShape {
    /// Half side lengths (all `> 0`).
    pub half: DVec3,
}

impl Implicit for BoxShape {
    fn value(&self, p: DVec3) -> f64 {
        let q = p.abs() - self.half;
        q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
    }
    /// Outside: the unit vector from the nearest box point; inside: the outward normal of the
    /// nearest face (ties between faces broken towards `x`, then `y`).
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        let q = p.abs() - self.half;
        let s = DVec3::new(
            if p.x < 0.0 { -1.0 } else { 1.0 },
            if p.y < 0.0 { -1.0 } else { 1.0 },
            if p.z < 0.0 { -1.0 } else { 1.0 },
        );
        if q.max_element() > 0.0 {
            return unit(q.max(DVec3::ZERO) * s);
        }
        let axis = if q.x >= q.y && q.x >= q.z {
            0
        } else if q.y >= q.z {
            1
        } else {
            2
        };
        let mut g = DVec3::ZERO;
        g[axis] = s[axis];
        Some(g)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (-self.half, self.half)
    }
}

impl AnalyticShape for BoxShape {
    /// `8 hx hy hz`.
    fn exact_volume(&self) -> Option<f64> {
        Some(8.0 * self.half.x * self.half.y * self.half.z)
    }
    /// The 8 corners, then points along each of the 12 edges at about `spacing` (each edge
    /// divided into `ceil(length / spacing)` equal parts; interior division points only).
    fn feature_points(&self, spacing: f64) -> Vec<DVec3> {
        let h = self.half;
        let mut out = Vec::new();
        for k in 0..8 {
            let s = DVec3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            out.push(h * s);
        }
        if !(spacing > 0.0 && spacing.is_finite()) {
            return out;
        }
        for axis in 0..3 {
            let len = 2.0 * h[axis];
            let parts = ((len / spacing).ceil() as usize).clamp(1, 1 << 20);
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for su in [-1.0, 1.0] {
                for sv in [-1.0, 1.0] {
                    for i in 1..parts {
                        let mut p = DVec3::ZERO;
                        p[axis] = -h[axis] + len * i as f64 / parts as f64;
                        p[u] = su * h[u];
                        p[v] = sv * h[v];
                        out.push(p);
                    }
                }
            }
        }
        out
    }
}

/// The capsule (a segment `a b` swept by a ball of radius `r`): `f(x) = dist(x, [a, b]) - r`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the axis segment.
    pub a: DVec3,
    /// The other end.
    pub b: DVec3,
    /// Radius (`> 0`).
    pub r: f64,
}

impl Capsule {
    fn closest(&self, p: DVec3) -> DVec3 {
        let ab = self.b - self.a;
        let l2 = ab.length_squared();
        if l2 == 0.0 {
            return self.a;
        }
        let t = ((p - self.a).dot(ab) / l2).clamp(0.0, 1.0);
        self.a + ab * t
    }
}

impl Implicit for Capsule {
    fn value(&self, p: DVec3) -> f64 {
        (p - self.closest(p)).length() - self.r
    }
    /// The unit vector from the nearest axis point; `None` on the axis.
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        unit(p - self.closest(p))
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (self.a.min(self.b) - self.r, self.a.max(self.b) + self.r)
    }
}

impl AnalyticShape for Capsule {
    /// `pi r^2 |b - a| + 4/3 pi r^3`.
    fn exact_volume(&self) -> Option<f64> {
        let r = self.r;
        Some(PI * r * r * (self.b - self.a).length() + 4.0 / 3.0 * PI * r * r * r)
    }
}

/// A gyroid sheet inside a ball centred at the origin:
/// `f(x) = max(|g(x)| - thickness, |x| - radius)` with
/// `g(x) = sin(k x) cos(k y) + sin(k y) cos(k z) + sin(k z) cos(k x)`, `k = 2 pi / period`.
///
/// `|g| - t` is not a distance (`|grad g|` is up to about `1.5 k`), so the sheet is about
/// `2 t / (1.2 k)` thick; its surface is smooth except where the sheet meets the sphere (a sharp
/// curve) and on `g = 0` inside the sheet where `|g|` is not differentiable (away from the
/// surface, harmless). A shape of genus far above 0 for tests of topology.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct GyroidInSphere {
    /// The gyroid's period (`> 0`).
    pub period: f64,
    /// Threshold `t` on `|g|` (`0 < t < 1.5`).
    pub thickness: f64,
    /// Radius of the bounding ball (`> 0`).
    pub radius: f64,
}

impl GyroidInSphere {
    fn k(&self) -> f64 {
        2.0 * PI / self.period
    }
    fn g(&self, p: DVec3) -> f64 {
        let q = p * self.k();
        q.x.sin() * q.y.cos() + q.y.sin() * q.z.cos() + q.z.sin() * q.x.cos()
    }
    fn grad_g(&self, p: DVec3) -> DVec3 {
        let k = self.k();
        let q = p * k;
        let (sx, cx) = q.x.sin_cos();
        let (sy, cy) = q.y.sin_cos();
        let (sz, cz) = q.z.sin_cos();
        DVec3::new(cx * cy - sz * sx, -sx * sy + cy * cz, -sy * sz + cz * cx) * k
    }
}

impl Implicit for GyroidInSphere {
    fn value(&self, p: DVec3) -> f64 {
        (self.g(p).abs() - self.thickness).max(p.length() - self.radius)
    }
    /// The gradient of the active operand of the `max`.
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        let g = self.g(p);
        if g.abs() - self.thickness >= p.length() - self.radius {
            Some(self.grad_g(p) * if g < 0.0 { -1.0 } else { 1.0 })
        } else {
            unit(p)
        }
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (DVec3::splat(-self.radius), DVec3::splat(self.radius))
    }
}

impl AnalyticShape for GyroidInSphere {}

/// Keeps the features of an operand that lie on the combined surface (`|f| <= 1e-9 * diag`).
fn features_on(shape: &dyn Implicit, pts: Vec<DVec3>) -> Vec<DVec3> {
    let (lo, hi) = shape.bbox();
    let tol = 1e-9 * (hi - lo).length().max(f64::MIN_POSITIVE);
    pts.into_iter()
        .filter(|&p| shape.value(p).abs() <= tol)
        .collect()
}

/// CSG union `min(f_a, f_b)`; gradient of the smaller operand; bbox the union of both.
#[derive(Clone, Debug)]
pub struct Union<A, B>(pub A, pub B);

impl<A: Implicit, B: Implicit> Implicit for Union<A, B> {
    fn value(&self, p: DVec3) -> f64 {
        self.0.value(p).min(self.1.value(p))
    }
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        if self.0.value(p) <= self.1.value(p) {
            self.0.gradient(p)
        } else {
            self.1.gradient(p)
        }
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        let (a, b) = (self.0.bbox(), self.1.bbox());
        (a.0.min(b.0), a.1.max(b.1))
    }
}

impl<A: AnalyticShape, B: AnalyticShape> AnalyticShape for Union<A, B> {
    /// Both operands' features that lie on the union's surface.
    fn feature_points(&self, spacing: f64) -> Vec<DVec3> {
        let mut f = self.0.feature_points(spacing);
        f.extend(self.1.feature_points(spacing));
        features_on(self, f)
    }
}

/// CSG intersection `max(f_a, f_b)`; gradient of the larger operand; bbox the intersection of
/// both (a box with `lo > hi` on some axis when the boxes are disjoint: the shape is empty).
#[derive(Clone, Debug)]
pub struct Intersection<A, B>(pub A, pub B);

impl<A: Implicit, B: Implicit> Implicit for Intersection<A, B> {
    fn value(&self, p: DVec3) -> f64 {
        self.0.value(p).max(self.1.value(p))
    }
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        if self.0.value(p) >= self.1.value(p) {
            self.0.gradient(p)
        } else {
            self.1.gradient(p)
        }
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        let (a, b) = (self.0.bbox(), self.1.bbox());
        (a.0.max(b.0), a.1.min(b.1))
    }
}

impl<A: AnalyticShape, B: AnalyticShape> AnalyticShape for Intersection<A, B> {
    /// Both operands' features that lie on the intersection's surface (the new edges where
    /// the two surfaces cross are not found).
    fn feature_points(&self, spacing: f64) -> Vec<DVec3> {
        let mut f = self.0.feature_points(spacing);
        f.extend(self.1.feature_points(spacing));
        features_on(self, f)
    }
}

/// CSG difference `A \ B = max(f_a, -f_b)`; gradient of the active operand (negated for `B`);
/// bbox that of `A`.
#[derive(Clone, Debug)]
pub struct Difference<A, B>(pub A, pub B);

impl<A: Implicit, B: Implicit> Implicit for Difference<A, B> {
    fn value(&self, p: DVec3) -> f64 {
        self.0.value(p).max(-self.1.value(p))
    }
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        if self.0.value(p) >= -self.1.value(p) {
            self.0.gradient(p)
        } else {
            self.1.gradient(p).map(|g| -g)
        }
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.0.bbox()
    }
}

impl<A: AnalyticShape, B: AnalyticShape> AnalyticShape for Difference<A, B> {
    /// Both operands' features that lie on the difference's surface.
    fn feature_points(&self, spacing: f64) -> Vec<DVec3> {
        let mut f = self.0.feature_points(spacing);
        f.extend(self.1.feature_points(spacing));
        features_on(self, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences against the analytic gradient.
    fn check_gradient(s: &dyn Implicit, p: DVec3) {
        let h = 1e-6;
        let mut fd = DVec3::ZERO;
        for a in 0..3 {
            let mut e = DVec3::ZERO;
            e[a] = h;
            fd[a] = (s.value(p + e) - s.value(p - e)) / (2.0 * h);
        }
        let g = s.gradient(p).expect("gradient");
        assert!((g - fd).length() < 1e-5, "at {p}: {g} vs {fd}");
    }

    #[test]
    fn gradients_match_finite_differences() {
        let pts = [
            DVec3::new(0.3, 0.2, 0.1),
            DVec3::new(1.3, -0.7, 0.4),
            DVec3::new(-0.2, 0.9, -1.1),
        ];
        let shapes: Vec<Box<dyn Implicit>> = vec![
            Box::new(Sphere {
                center: DVec3::new(0.1, 0.0, 0.0),
                r: 1.0,
            }),
            Box::new(Torus { big_r: 1.0, r: 0.3 }),
            Box::new(BoxShape {
                half: DVec3::new(0.5, 0.6, 0.7),
            }),
            Box::new(Capsule {
                a: DVec3::new(0.0, 0.0, -0.5),
                b: DVec3::new(0.0, 0.0, 0.5),
                r: 0.4,
            }),
            Box::new(GyroidInSphere {
                period: 1.0,
                thickness: 0.3,
                radius: 1.5,
            }),
        ];
        for s in &shapes {
            for &p in &pts {
                check_gradient(s.as_ref(), p);
            }
        }
    }

    #[test]
    fn box_distance_and_features() {
        let b = BoxShape {
            half: DVec3::new(1.0, 2.0, 3.0),
        };
        assert_eq!(b.value(DVec3::ZERO), -1.0);
        assert_eq!(b.value(DVec3::new(2.0, 0.0, 0.0)), 1.0);
        assert!((b.value(DVec3::new(2.0, 3.0, 0.0)) - 2f64.sqrt()).abs() < 1e-15);
        let f = b.feature_points(0.5);
        // 8 corners + 4 * (3 + 7 + 11) interior edge points
        assert_eq!(f.len(), 8 + 4 * (3 + 7 + 11));
        for p in f {
            assert!(b.value(p).abs() < 1e-15);
        }
        assert_eq!(b.exact_volume(), Some(48.0));
    }

    #[test]
    fn csg_signs_and_boxes() {
        let a = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let b = Sphere {
            center: DVec3::X,
            r: 1.0,
        };
        let u = Union(a, b);
        let i = Intersection(a, b);
        let d = Difference(a, b);
        let p = DVec3::new(-0.9, 0.0, 0.0);
        assert!(u.value(p) < 0.0 && i.value(p) > 0.0 && d.value(p) < 0.0);
        assert_eq!(u.bbox().1.x, 2.0);
        assert_eq!(i.bbox().0.x, 0.0);
        assert_eq!(d.bbox(), a.bbox());
        let cube = BoxShape {
            half: DVec3::splat(1.0),
        };
        let cut = Difference(
            cube,
            Sphere {
                center: DVec3::ONE,
                r: 0.5,
            },
        );
        // the corner (1,1,1) is removed
        assert_eq!(cut.feature_points(f64::NAN).len(), 7);
    }
}
