//! Moments of regions bounded by signed simplices with a common apex, and compensated sums.
//!
//! Every clipper of the workspace reduces a cell to a sum of *signed simplices with a common apex*:
//! a closed, outward-oriented boundary triangulation `{(a, b, c)}` of a polyhedron `P` gives
//! `∫_P f = Σ ∫_{tet(o, a, b, c)} f` (signed) for any apex `o`, by the divergence theorem; a closed
//! oriented polygon boundary `{(a, b)}` gives `∫_P f = Σ ∫_{tri(o, a, b)} f`. The accumulators
//! here take the simplices with coordinates *relative to the apex* (the caller subtracts it, which
//! keeps the numbers small and the sums well conditioned), and return volume, centroid and second
//! moment about the centroid.
//!
//! # Accuracy
//!
//! The cone decomposition is exact in exact arithmetic for *any* apex, but not in floating
//! point: a cone over a boundary triangle of size `r` seen from an apex at distance `d` has a
//! determinant `det[a, b, c]` of three nearly parallel vectors of length `~d`, whose rounding
//! error is `~eps d^3` while the result is `~r^3`. The relative error of the volume therefore
//! grows like `eps (d / r)^3`, cubically in the distance. Measured (test
//! `accuracy_of_far_apex` in `regularity/tests/polyhedra.rs`) on a closed unit icosphere of 1280 triangles:
//!
//! | apex distance `d` | 0 (centre) | 10 | 1e2 | 1e3 | 1e4 | 1e5 | 1e6 |
//! |---|---|---|---|---|---|---|---|
//! | relative volume error | 4.9e-15 | 2.6e-14 | 8.0e-12 | 1.1e-8 | 1.0e-5 | 1.8e-2 | 1.2e1 |
//!
//! Callers should therefore take the apex inside or next to the region (the site of a Voronoi
//! cell, a vertex of the clipped cell) and move the result with [`Moments3::shifted`], never use
//! the global origin for a region far from it.

use glam::{DMat2, DMat3, DVec2, DVec3};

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
