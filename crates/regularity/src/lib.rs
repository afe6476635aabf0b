//! Moments of polytopes and the dimensionless second moment `G` (thesis chapter 3).
//!
//! Every clipper of the workspace reduces a cell to a sum of *signed simplices with a common apex*:
//! a closed, outward-oriented boundary triangulation `{(a, b, c)}` of a polyhedron `P` gives
//! `∫_P f = Σ ∫_{tet(o, a, b, c)} f` (signed) for any apex `o`, by the divergence theorem; a closed
//! oriented polygon boundary `{(a, b)}` gives `∫_P f = Σ ∫_{tri(o, a, b)} f`. The accumulators
//! here take the simplices with coordinates *relative to the apex* (the caller subtracts it, which
//! keeps the numbers small and the sums well conditioned), and return volume, centroid and second
//! moment about the centroid.
//!
//! `G` (eq. 3.4): `G(P) = (1/m) ∫_P |x - c|^2 dx / |P|^(1 + 2/m)`, `m` the dimension, `c` the
//! centroid; invariant under translation, rotation and scaling. Reference values (Table 3.1):
//! [`G2_HEXAGON`] (regular hexagon, optimal in 2D) and [`G3_TRUNCATED_OCTAHEDRON`] (the BCC
//! Voronoi cell, conjectured optimal in 3D).
//!
//! Modules:
//! - [`criteria`]: the regularity criteria of thesis 3.3 (Gmax, Gmean, Gmedian, Grmse, and the
//!   standard deviation the thesis's tables actually report), the optimal energy `E_m` of eq.
//!   3.5 and the stop rule of Algorithm 1, fixed-bin histograms, the workspace's colour map.
//! - [`polytopes`]: the solids of Table 3.1 built from their definitions; the sphere's limit.
//! - [`quality`]: tetrahedron and triangle quality VQ1–VQ4, SQ1–SQ4 (thesis 5.3.4).
//! - [`surface`]: surface accuracy Dmean, Drmse, Nmean, Nrmse (thesis 5.3.3).
//! - [`bvh`]: the bounding-volume hierarchy `surface` and `voronoi-clip` query.
//!
//! # Accuracy
//!
//! The cone decomposition is exact in exact arithmetic for *any* apex, but not in floating
//! point: a cone over a boundary triangle of size `r` seen from an apex at distance `d` has a
//! determinant `det[a, b, c]` of three nearly parallel vectors of length `~d`, whose rounding
//! error is `~eps d^3` while the result is `~r^3`. The relative error of the volume therefore
//! grows like `eps (d / r)^3`, cubically in the distance. Measured (test
//! `accuracy_of_far_apex` in `tests/polyhedra.rs`) on a closed unit icosphere of 1280 triangles:
//!
//! | apex distance `d` | 0 (centre) | 10 | 1e2 | 1e3 | 1e4 | 1e5 | 1e6 |
//! |---|---|---|---|---|---|---|---|
//! | relative volume error | 4.9e-15 | 2.6e-14 | 8.0e-12 | 1.1e-8 | 1.0e-5 | 1.8e-2 | 1.2e1 |
//!
//! Callers should therefore take the apex inside or next to the region (the site of a Voronoi
//! cell, a vertex of the clipped cell) and move the result with [`Moments3::shifted`], never use
//! the global origin for a region far from it.

use glam::{DMat2, DMat3, DVec2, DVec3};

pub mod bvh;
pub mod criteria;
pub mod polytopes;
pub mod quality;
pub mod rng;
pub mod surface;

pub use criteria::{
    colormap, optimal_energy, relative_error, ColorScale, Criteria, Dim, Histogram, StopRule,
};

/// G of the regular hexagon, `5 / (36 sqrt 3)` (thesis section 3.3, `G_2`).
pub const G2_HEXAGON: f64 = 0.080_187_537_387_448_03;
/// G of the truncated octahedron, `19 / (192 cbrt 2)` (thesis section 3.3, `G_3`).
pub const G3_TRUNCATED_OCTAHEDRON: f64 = 0.078_543_281_217_176_54;
/// G of the square and the cube, `1/12`.
pub const G_CUBE: f64 = 1.0 / 12.0;

/// Neumaier's compensated sum: the running total of many terms of mixed sign (e.g. signed
/// simplex volumes) with an error independent of the number of terms, to first order.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct CompensatedSum {
    sum: f64,
    c: f64,
}

impl CompensatedSum {
    /// Zero.
    pub const ZERO: Self = CompensatedSum { sum: 0.0, c: 0.0 };
    /// Adds `x`.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }
    /// The compensated total.
    #[inline]
    pub fn value(&self) -> f64 {
        self.sum + self.c
    }
}

impl FromIterator<f64> for CompensatedSum {
    fn from_iter<I: IntoIterator<Item = f64>>(it: I) -> Self {
        let mut s = CompensatedSum::ZERO;
        for x in it {
            s.add(x);
        }
        s
    }
}

/// Raw moments of a 3D region about an origin `o` (not stored): `volume = ∫ 1`,
/// `first = ∫ (x - o)`, `second = ∫ (x - o)(x - o)^T`.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Moments3 {
    /// ∫ 1 dx (signed while accumulating; positive for an outward-oriented closed boundary).
    pub volume: f64,
    /// ∫ (x - o) dx.
    pub first: DVec3,
    /// ∫ (x - o)(x - o)^T dx (symmetric).
    pub second: DMat3,
}

impl Moments3 {
    /// All zero.
    pub const ZERO: Self = Moments3 {
        volume: 0.0,
        first: DVec3::ZERO,
        second: DMat3::ZERO,
    };

    /// Adds the signed tetrahedron `(o, o + a, o + b, o + c)`: volume `det[a, b, c] / 6`, first
    /// moment `V (a + b + c) / 4`, second moment `V/20 (a a^T + b b^T + c c^T + s s^T)` with
    /// `s = a + b + c` (the exact moments of a simplex with a vertex at the origin).
    #[inline(always)]
    pub fn add_tet(&mut self, a: DVec3, b: DVec3, c: DVec3) {
        // multiplications by constant reciprocals instead of divisions (the divisions were a
        // quarter of the time of a cell's moment sum)
        let d = a.dot(b.cross(c));
        let v = d * (1.0 / 6.0);
        let s = a + b + c;
        self.volume += v;
        self.first += s * (d * (1.0 / 24.0));
        // the six distinct entries of the symmetric sum, then scaled once
        let k = d * (1.0 / 120.0);
        let sq = (a * a + b * b + c * c + s * s) * k;
        let xy = (a.x * a.y + b.x * b.y + c.x * c.y + s.x * s.y) * k;
        let xz = (a.x * a.z + b.x * b.z + c.x * c.z + s.x * s.z) * k;
        let yz = (a.y * a.z + b.y * b.z + c.y * c.z + s.y * s.z) * k;
        self.second.x_axis += DVec3::new(sq.x, xy, xz);
        self.second.y_axis += DVec3::new(xy, sq.y, yz);
        self.second.z_axis += DVec3::new(xz, yz, sq.z);
    }

    /// Adds the signed tetrahedron with apex `o` over the triangle `(p, q, r)` given in absolute
    /// coordinates.
    #[inline]
    pub fn add_cone(&mut self, o: DVec3, p: DVec3, q: DVec3, r: DVec3) {
        self.add_tet(p - o, q - o, r - o);
    }

    /// Adds moments taken about the same origin.
    #[inline]
    pub fn add(&mut self, other: &Moments3) {
        self.volume += other.volume;
        self.first += other.first;
        self.second += other.second;
    }

    /// The same region's moments about `o - t` (i.e. after translating the region by `t`
    /// relative to its origin): `first += V t`, `second += t first^T + first t^T + V t t^T`.
    pub fn shifted(&self, t: DVec3) -> Moments3 {
        Moments3 {
            volume: self.volume,
            first: self.first + t * self.volume,
            second: self.second
                + outer3(t, self.first)
                + outer3(self.first, t)
                + outer3(t, t * self.volume),
        }
    }

    /// Centroid relative to the origin (zero for an empty region).
    pub fn centroid(&self) -> DVec3 {
        if self.volume == 0.0 {
            DVec3::ZERO
        } else {
            self.first / self.volume
        }
    }

    /// Second moment about the centroid, `∫ (x - c)(x - c)^T dx`.
    pub fn central_second(&self) -> DMat3 {
        if self.volume == 0.0 {
            return DMat3::ZERO;
        }
        self.second - outer3(self.first, self.first / self.volume)
    }

    /// `∫ |x - c|^2 dx` (the trace of [`Self::central_second`]).
    pub fn polar(&self) -> f64 {
        let m = self.central_second();
        m.x_axis.x + m.y_axis.y + m.z_axis.z
    }

    /// `∫ |x - s|^2 dx` for a point `s` given relative to the origin: the region's term of the
    /// CVT energy `E(X)` (thesis 3.4) for a site `s`; `trace(second) - 2 s·first + V |s|^2`.
    pub fn energy_about(&self, s: DVec3) -> f64 {
        let tr = self.second.x_axis.x + self.second.y_axis.y + self.second.z_axis.z;
        tr - 2.0 * s.dot(self.first) + self.volume * s.length_squared()
    }

    /// G of eq. 3.4 with m = 3: `∫ |x - c|^2 / (3 V^(5/3))`; `NaN` for an empty region.
    pub fn g(&self) -> f64 {
        if self.volume <= 0.0 {
            return f64::NAN;
        }
        self.polar() / (3.0 * self.volume.powf(5.0 / 3.0))
    }
}

/// Raw moments of a 2D region about an origin (see [`Moments3`]).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Moments2 {
    /// ∫ 1 dx (the area; signed while accumulating).
    pub area: f64,
    /// ∫ (x - o) dx.
    pub first: DVec2,
    /// ∫ (x - o)(x - o)^T dx.
    pub second: DMat2,
}

impl Moments2 {
    /// All zero.
    pub const ZERO: Self = Moments2 {
        area: 0.0,
        first: DVec2::ZERO,
        second: DMat2::ZERO,
    };

    /// Adds the signed triangle `(o, o + a, o + b)`: area `(a x b) / 2`, first moment
    /// `A (a + b) / 3`, second moment `A/12 (a a^T + b b^T + s s^T)`, `s = a + b`.
    #[inline]
    pub fn add_tri(&mut self, a: DVec2, b: DVec2) {
        let ar = a.perp_dot(b) / 2.0;
        let s = a + b;
        self.area += ar;
        self.first += s * (ar / 3.0);
        let k = ar / 12.0;
        self.second += outer2(a, a * k) + outer2(b, b * k) + outer2(s, s * k);
    }

    /// Adds moments taken about the same origin.
    #[inline]
    pub fn add(&mut self, other: &Moments2) {
        self.area += other.area;
        self.first += other.first;
        self.second += other.second;
    }

    /// Centroid relative to the origin (zero for an empty region).
    pub fn centroid(&self) -> DVec2 {
        if self.area == 0.0 {
            DVec2::ZERO
        } else {
            self.first / self.area
        }
    }

    /// Second moment about the centroid.
    pub fn central_second(&self) -> DMat2 {
        if self.area == 0.0 {
            return DMat2::ZERO;
        }
        self.second - outer2(self.first, self.first / self.area)
    }

    /// `∫ |x - c|^2 dx`.
    pub fn polar(&self) -> f64 {
        let m = self.central_second();
        m.x_axis.x + m.y_axis.y
    }

    /// `∫ |x - s|^2 dx` for a point `s` relative to the origin (see [`Moments3::energy_about`]).
    pub fn energy_about(&self, s: DVec2) -> f64 {
        let tr = self.second.x_axis.x + self.second.y_axis.y;
        tr - 2.0 * s.dot(self.first) + self.area * s.length_squared()
    }

    /// G of eq. 3.4 with m = 2: `∫ |x - c|^2 / (2 A^2)`; `NaN` for an empty region.
    pub fn g(&self) -> f64 {
        if self.area <= 0.0 {
            return f64::NAN;
        }
        self.polar() / (2.0 * self.area * self.area)
    }
}

/// Solid angle of the triangle `(a, b, c)` seen from the origin (positions relative to the
/// viewpoint), by Van Oosterom–Strackee: `2 atan2(a · (b × c), |a||b||c| + (a · b)|c| +
/// (a · c)|b| + (b · c)|a|)`; positive when the triangle is counter-clockwise seen from the
/// origin (its normal `(b - a) × (c - a)` pointing away). Summed over a closed outward mesh it
/// is `4π` times the winding number of the origin (the inside tests of `voronoi-clip`, the
/// generalised winding numbers of `implicit-clip`).
#[inline]
pub fn solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

/// `u v^T`.
#[inline(always)]
pub fn outer3(u: DVec3, v: DVec3) -> DMat3 {
    DMat3::from_cols(u * v.x, u * v.y, u * v.z)
}

/// `u v^T`.
#[inline(always)]
pub fn outer2(u: DVec2, v: DVec2) -> DMat2 {
    DMat2::from_cols(u * v.x, u * v.y)
}

/// Moments of a closed, outward-oriented triangle mesh about `origin` (cones from `origin`).
pub fn mesh_moments(vertices: &[DVec3], triangles: &[[u32; 3]], origin: DVec3) -> Moments3 {
    let mut m = Moments3::ZERO;
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize] - origin);
        m.add_tet(a, b, c);
    }
    m
}

/// Moments of a simple polygon (either orientation; the result has positive area) about
/// `origin`.
pub fn polygon_moments(poly: &[DVec2], origin: DVec2) -> Moments2 {
    let mut m = Moments2::ZERO;
    let n = poly.len();
    for i in 0..n {
        m.add_tri(poly[i] - origin, poly[(i + 1) % n] - origin);
    }
    if m.area < 0.0 {
        m.area = -m.area;
        m.first = -m.first;
        m.second = -m.second;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = polytopes::cuboid(DVec3::ZERO, DVec3::ONE);
        (p.vertices, p.triangles)
    }

    #[test]
    fn unit_cube() {
        let (v, t) = cube();
        for o in [DVec3::ZERO, DVec3::new(0.3, -2.0, 5.0)] {
            let m = mesh_moments(&v, &t, o);
            assert!((m.volume - 1.0).abs() < 1e-14);
            assert!((m.centroid() + o - DVec3::splat(0.5)).length() < 1e-13);
            let c = m.central_second();
            assert!((c.x_axis.x - 1.0 / 12.0).abs() < 1e-13);
            assert!(c.x_axis.y.abs() < 1e-13);
            assert!((m.g() - G_CUBE).abs() < 1e-13);
        }
    }

    #[test]
    fn square_and_hexagon() {
        let sq = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        let m = polygon_moments(&sq, DVec2::new(5.0, 1.0));
        assert!((m.area - 4.0).abs() < 1e-14);
        assert!((m.g() - G_CUBE).abs() < 1e-14);
        let hex: Vec<DVec2> = (0..6)
            .rev()
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 3.0;
                DVec2::new(a.cos(), a.sin()) * 3.0
            })
            .collect();
        let m = polygon_moments(&hex, DVec2::ZERO);
        assert!((m.g() - G2_HEXAGON).abs() < 1e-14, "{}", m.g());
        assert!((G2_HEXAGON - 5.0 / (36.0 * 3f64.sqrt())).abs() < 1e-17);
        assert!((G3_TRUNCATED_OCTAHEDRON - 19.0 / (192.0 * 2f64.cbrt())).abs() < 1e-17);
    }

    #[test]
    fn shift_matches_recomputation() {
        let (v, t) = cube();
        let m0 = mesh_moments(&v, &t, DVec3::ZERO);
        let d = DVec3::new(1.5, -0.25, 3.0);
        let m1 = mesh_moments(&v, &t, -d);
        let s = m0.shifted(d);
        assert!((s.first - m1.first).length() < 1e-12);
        let e = s.second - m1.second;
        assert!(e.x_axis.length() + e.y_axis.length() + e.z_axis.length() < 1e-11);
    }

    #[test]
    fn energy_about_a_site() {
        let (v, t) = cube();
        let m = mesh_moments(&v, &t, DVec3::ZERO);
        // about the centroid: 3 * 1/12; about a corner: ∫ x^2+y^2+z^2 = 1
        assert!((m.energy_about(DVec3::splat(0.5)) - 0.25).abs() < 1e-14);
        assert!((m.energy_about(DVec3::ZERO) - 1.0).abs() < 1e-14);
        let sq = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        let m2 = polygon_moments(&sq, DVec2::ZERO);
        assert!((m2.energy_about(DVec2::splat(0.5)) - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn compensated_sum_cancels() {
        let s: CompensatedSum = [1e16, 1.0, -1e16, 1.0].into_iter().collect();
        assert_eq!(s.value(), 2.0);
    }
}
