//! The predicates of the surface clip, exact and symbolically perturbed.
//!
//! # The quantities
//! In the cell of site `i`, the bisector of neighbour `k` is the zero set of the affine function
//! `F_k(x) = |x - x_i|^2 - |x - x_k|^2 = (x_k - x_i) . (2x - x_i - x_k)`; `x` is in the cell's
//! half-space of `k` iff `F_k(x) < 0`. Every point the clipper creates lies on one mesh triangle
//! `(a, b, c)` and is written in barycentric form `x = sum_m L_m corner_m / sum_m L_m` with
//! unnormalised weights `L`:
//! - a corner `m`: `L = e_m`;
//! - the crossing of edge `(a, b)` with bisector `j`: `L_a = F_j(b)`, `L_b = -F_j(a)`;
//! - the crossing of the triangle with bisectors `j` and `k` (a Voronoi edge piercing it):
//!   `L = F_j x F_k`, the cross product of the rows `F_j = (F_j(a), F_j(b), F_j(c))`.
//!
//! Because `F_l` is affine, `F_l(x) = (F_l . L) / sum L`, so every side test is the sign of a
//! small determinant of `F` values at the triangle's corners (`F_l(m)`; a 2x2; a 3x3), times the
//! sign of `sum L` (1 for a corner; positive by construction for an edge point; for an interior
//! point `det[1; F_j; F_k] = 4 ((x_j - x_i) x (x_k - x_i)) . n_T`, fixed when it is created).
//! Only input coordinates enter these determinants, so they are decided exactly: an `f64`
//! evaluation with a rigorous forward error bound ([`Ap`]) first, exact rationals when the bound
//! does not separate the value from zero.
//!
//! # Symbolic perturbation
//! A zero is decided as in the configuration where the mesh is translated by `d = (e, e^2, e^3)`
//! and every site `k` carries an infinitesimal power weight (its lifted coordinate raised by
//! `w_k`, larger for the larger point in lexicographic order, `w << e^3`). That is the weighting
//! under which `delaunay3` breaks co-spherical ties, so the perturbed cells are exactly the ones
//! its triangulation describes, and the whole tessellation stays consistent. Under the
//! perturbation every row `F_k` gains the same constant `g_k = 2 d.(x_k - x_i) + w_i - w_k` on
//! all corners, so a determinant `D` becomes `D + sum_k c_k g_k` (higher terms vanish: two rows
//! proportional to `(1, 1, 1)`), with `c_k` the determinant with row `k` replaced by ones. The
//! sign is that of the first non-zero among the components of `sum_k c_k (x_k - x_i)`, then of
//! the weight coefficients in decreasing lexicographic order of the sites. The coefficient of
//! the tested plane is never zero, so the perturbed sign is never zero.

use crate::{lex_less, IntScale, Sign};
use glam::DVec3;
use num_bigint::BigInt;
use num_traits::{Signed, Zero};

/// Unit round-off bound used by [`Ap`] (slightly above 2^-53 so that bounds computed in
/// floating point stay upper bounds).
const U: f64 = 1.2e-16;
/// Absolute slack per product (underflow).
const TINY: f64 = 1e-290;

/// A floating-point value with a rigorous bound on its absolute error.
#[derive(Copy, Clone, Debug, Default)]
pub struct Ap {
    /// The computed value.
    pub v: f64,
    /// An upper bound of `|v - exact|`.
    pub e: f64,
}

impl Ap {
    /// An exact value.
    #[inline(always)]
    pub fn exact(v: f64) -> Ap {
        Ap { v, e: 0.0 }
    }
    /// Exact zero.
    pub const ZERO: Ap = Ap { v: 0.0, e: 0.0 };

    /// `self + o`.
    #[inline(always)]
    pub fn plus(self, o: Ap) -> Ap {
        let v = self.v + o.v;
        Ap {
            v,
            e: self.e + o.e + U * v.abs(),
        }
    }
    /// `self - o`.
    #[inline(always)]
    pub fn minus(self, o: Ap) -> Ap {
        let v = self.v - o.v;
        Ap {
            v,
            e: self.e + o.e + U * v.abs(),
        }
    }
    /// `self * o`.
    #[inline(always)]
    pub fn times(self, o: Ap) -> Ap {
        let v = self.v * o.v;
        Ap {
            v,
            e: self.v.abs() * o.e + o.v.abs() * self.e + self.e * o.e + U * v.abs() + TINY,
        }
    }
    /// `-self`.
    #[inline(always)]
    pub fn negated(self) -> Ap {
        Ap {
            v: -self.v,
            e: self.e,
        }
    }
    /// The certain sign (never [`Sign::Zero`]), or `None`.
    #[inline(always)]
    pub fn sign(self) -> Option<Sign> {
        // the bound itself was computed with a few roundings
        let e = self.e * (1.0 + 1e-10);
        if self.v > e {
            Some(Sign::Positive)
        } else if self.v < -e {
            Some(Sign::Negative)
        } else {
            None
        }
    }
}

/// One side of the clip: the site of the cell and one neighbour, with the `f64` pieces of
/// `F_k` precomputed (`d = x_k - x_i` and `s = x_i + x_k` with their error bounds).
#[derive(Copy, Clone, Debug)]
pub struct Plane {
    /// The neighbour's site index.
    pub site: u32,
    /// The neighbour's position.
    pub x: DVec3,
    d: [Ap; 3],
    s: [Ap; 3],
    /// `f64` copies for the sphere pre-test: `d`, `s`, `|d|` (rounded up), `|d_c|`, and
    /// `|x_i| + |x_k|` per component.
    df: DVec3,
    sf: DVec3,
    dn: f64,
    dabs: DVec3,
    sabs: DVec3,
}

impl Plane {
    /// The bisector of cell site `xi` and neighbour `site` at `x`.
    pub fn new(xi: DVec3, site: u32, x: DVec3) -> Plane {
        let d = [0, 1, 2].map(|c| Ap::exact(x[c]).minus(Ap::exact(xi[c])));
        let s = [0, 1, 2].map(|c| Ap::exact(x[c]).plus(Ap::exact(xi[c])));
        let df = x - xi;
        Plane {
            site,
            x,
            d,
            s,
            df,
            sf: x + xi,
            dn: df.length() * (1.0 + 1e-12) + 1e-300,
            dabs: df.abs(),
            sabs: x.abs() + xi.abs(),
        }
    }

    /// The pre-test of a clip: `Some(Negative)` when every point within `rho` of `c` is
    /// certainly strictly inside the half-space (`F_k < 0`), `Some(Positive)` when certainly
    /// strictly outside,
    /// `None` otherwise. `rho` must bound the distance from `c` to the points. `F_k` is affine
    /// with gradient `2 (x_k - x_i)`, so over the ball it lies within `2 |d| rho` of `F_k(c)`;
    /// the rounding of `F_k(c)` is below `6u sum_c |d_c| (2|c_c| + |x_ic| + |x_kc|)` (bounded
    /// here by `1e-15` instead of `6u = 6.7e-16`).
    #[inline(always)]
    pub fn ball_side(&self, c: DVec3, rho: f64) -> Option<Sign> {
        let v = self.df.dot(2.0 * c - self.sf);
        let e = 1e-15 * self.dabs.dot(2.0 * c.abs() + self.sabs) + 2.0 * self.dn * rho;
        if v + e < 0.0 {
            Some(Sign::Negative)
        } else if v - e > 0.0 {
            Some(Sign::Positive)
        } else {
            None
        }
    }

    /// `F_k(m)` with its error bound.
    #[inline(always)]
    pub fn f(&self, m: DVec3) -> Ap {
        let mut acc = Ap::ZERO;
        for c in 0..3 {
            // 2 m_c is exact
            let w = Ap::exact(2.0 * m[c]).minus(self.s[c]);
            acc = acc.plus(self.d[c].times(w));
        }
        acc
    }
}

/// What a clipped-polygon vertex is, symbolically (the corners are the triangle's, in order).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Kind {
    /// Corner `m` of the triangle.
    Corner(u8),
    /// On the triangle edge from corner `a` to corner `b`, crossed by the bisector of `j`;
    /// oriented so that `a` is inside (perturbed `F_j(a) < 0 < F_j(b)`).
    Edge {
        /// Corner inside the half-space of `j`.
        a: u8,
        /// Corner outside it.
        b: u8,
        /// Index of `j` in the cell's plane list.
        j: u16,
    },
    /// Inside the triangle, on the bisectors of `j` and `k` (a Voronoi edge of the cell
    /// pierces the triangle there); `norm` is the sign of `det[1; F_j; F_k]`.
    Interior {
        /// Index of `j` in the cell's plane list.
        j: u16,
        /// Index of `k` in the cell's plane list.
        k: u16,
        /// Sign of `sum L`.
        norm: i8,
    },
}

/// The exact side of a clipped-polygon vertex with respect to a plane, when the filter failed;
/// also the exact `det[1; F_j; F_k]` sign. All inputs are `f64`: they are scaled by one common
/// power of two to integers (`BigInt`, exact), which multiplies every determinant of a test by
/// the same positive factor, so the signs are those of the rational values.
pub struct Exact<'a> {
    /// The cell's site.
    pub xi: DVec3,
    /// The triangle's corners.
    pub corners: [DVec3; 3],
    /// The cell's planes.
    pub planes: &'a [Plane],
    /// The common scale: every input is an integer multiple of `2^scale.scale`.
    scale: IntScale,
}

type Int = BigInt;

fn det3(m: &[[Int; 3]; 3]) -> Int {
    &m[0][0] * (&m[1][1] * &m[2][2] - &m[1][2] * &m[2][1])
        - &m[0][1] * (&m[1][0] * &m[2][2] - &m[1][2] * &m[2][0])
        + &m[0][2] * (&m[1][0] * &m[2][1] - &m[1][1] * &m[2][0])
}

fn sign_of(s: i8) -> Sign {
    match s {
        1 => Sign::Positive,
        -1 => Sign::Negative,
        _ => Sign::Zero,
    }
}

fn sgn(x: &Int) -> i8 {
    if x.is_zero() {
        0
    } else if x.is_positive() {
        1
    } else {
        -1
    }
}

impl<'a> Exact<'a> {
    /// The exact evaluator of one (triangle, cell) pair.
    pub fn new(xi: DVec3, corners: [DVec3; 3], planes: &'a [Plane]) -> Exact<'a> {
        let points = std::iter::once(xi)
            .chain(corners.iter().copied())
            .chain(planes.iter().map(|p| p.x));
        Exact {
            xi,
            corners,
            planes,
            scale: IntScale::new(points),
        }
    }

    /// `x / 2^scale` as an exact integer.
    fn q(&self, x: f64) -> Int {
        self.scale.int(x)
    }
}

impl Exact<'_> {
    fn d(&self, k: usize) -> [Int; 3] {
        let x = self.planes[k].x;
        [0, 1, 2].map(|c| self.q(x[c]) - self.q(self.xi[c]))
    }
    /// The exact row `F_k` over the three corners (times `2^(-2 scale)`).
    fn row(&self, k: usize) -> [Int; 3] {
        let d = self.d(k);
        let x = self.planes[k].x;
        self.corners.map(|m| {
            let mut acc = Int::zero();
            for c in 0..3 {
                let w = (self.q(m[c]) << 1usize) - self.q(self.xi[c]) - self.q(x[c]);
                acc += &d[c] * w;
            }
            acc
        })
    }

    /// The common scale of the inputs (every one an integer multiple of `2^scale`).
    pub fn scale(&self) -> IntScale {
        self.scale
    }

    /// The exact row `F_l` over the three corners, times `2^(-2 scale)`: the values the side
    /// tests take signs of, for constructions that round them once (`voronoi-clip`'s exact
    /// edge crossings).
    pub fn exact_row(&self, l: usize) -> [BigInt; 3] {
        self.row(l)
    }

    /// A corner coordinate `x / 2^scale`, exactly.
    pub fn int(&self, x: f64) -> BigInt {
        self.q(x)
    }

    /// Exact sign of `det[1; F_j; F_k]` (perturbation-invariant; zero when the line of the
    /// two bisectors is parallel to the triangle).
    pub fn norm(&self, j: usize, k: usize) -> Sign {
        let one = Int::from(1);
        let m = [[one.clone(), one.clone(), one], self.row(j), self.row(k)];
        sign_of(sgn(&det3(&m)))
    }

    /// The perturbed sign of `F_l` at the vertex `kind` (never zero).
    pub fn side(&self, kind: Kind, l: usize) -> Sign {
        sign_of(self.side_i8(kind, l))
    }

    fn side_i8(&self, kind: Kind, l: usize) -> i8 {
        let fl = self.row(l);
        let one = || Int::from(1);
        // the determinant, and the coefficients c_k of the rows' perturbation (plane index,
        // coefficient), and the normalisation sign
        let (v, coefs, norm): (Int, Vec<(usize, Int)>, i8) = match kind {
            Kind::Corner(m) => (fl[m as usize].clone(), vec![(l, one())], 1),
            Kind::Edge { a, b, j } => {
                let fj = self.row(j as usize);
                let (a, b) = (a as usize, b as usize);
                let v = &fl[a] * &fj[b] - &fl[b] * &fj[a];
                let cl = &fj[b] - &fj[a];
                let cj = &fl[a] - &fl[b];
                (v, vec![(l, cl), (j as usize, cj)], 1)
            }
            Kind::Interior { j, k, norm } => {
                let fj = self.row(j as usize);
                let fk = self.row(k as usize);
                let ones = [one(), one(), one()];
                let v = det3(&[fj.clone(), fk.clone(), fl.clone()]);
                let cj = det3(&[ones.clone(), fk.clone(), fl.clone()]);
                let ck = det3(&[fj.clone(), ones.clone(), fl]);
                let cl = det3(&[fj, fk, ones]);
                (v, vec![(j as usize, cj), (k as usize, ck), (l, cl)], norm)
            }
        };
        let s = sgn(&v);
        if s != 0 {
            return s * norm;
        }
        // translation of the mesh: sum_k c_k (x_k - x_i), first non-zero component
        let mut dsum = [Int::zero(), Int::zero(), Int::zero()];
        for (k, c) in &coefs {
            let d = self.d(*k);
            for t in 0..3 {
                dsum[t] += c * &d[t];
            }
        }
        for t in dsum.iter() {
            let s = sgn(t);
            if s != 0 {
                return s * norm;
            }
        }
        // weights: g_k contains w_i - w_k: site i has coefficient sum_k c_k, site k has -c_k;
        // the lexicographically largest site with a non-zero coefficient decides
        let mut terms: Vec<(DVec3, Int)> = Vec::with_capacity(4);
        let mut ci = Int::zero();
        for (k, c) in &coefs {
            ci += c;
            terms.push((self.planes[*k].x, -c.clone()));
        }
        terms.push((self.xi, ci));
        terms.sort_by(|a, b| {
            if lex_less(b.0, a.0) {
                std::cmp::Ordering::Less
            } else if lex_less(a.0, b.0) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        });
        for (_, c) in &terms {
            let s = sgn(c);
            if s != 0 {
                return s * norm;
            }
        }
        unreachable!("the tested plane's coefficient is never zero")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ap_bounds_hold_on_cancellation() {
        let a = Ap::exact(1.0 + 2f64.powi(-40));
        let b = Ap::exact(1.0);
        let d = a.times(a).minus(b.times(b));
        // exact value 2^-39 + 2^-80
        let exact = 2f64.powi(-39) + 2f64.powi(-80);
        assert!((d.v - exact).abs() <= d.e);
        assert_eq!(d.sign(), Some(Sign::Positive));
        let z = a.minus(a);
        assert_eq!(z.sign(), None);
    }

    #[test]
    fn corner_on_bisector_is_decided_by_translation() {
        // site i at 0, neighbour k at (2, 0, 0): bisector x = 1; corner exactly on it
        let xi = DVec3::ZERO;
        let planes = [Plane::new(xi, 1, DVec3::new(2.0, 0.0, 0.0))];
        let corners = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        assert_eq!(planes[0].f(corners[0]).sign(), None);
        let ex = Exact::new(xi, corners, &planes);
        // moving the mesh by +e in x moves the corner towards k: outside (positive)
        assert_eq!(ex.side(Kind::Corner(0), 0), Sign::Positive);
        assert_eq!(ex.side(Kind::Corner(1), 0), Sign::Negative);
        // a neighbour at (-2, 0, 0): the corner (-1, 0, 0) moved by +e is inside
        let planes = [Plane::new(xi, 1, DVec3::new(-2.0, 0.0, 0.0))];
        let ex = Exact::new(
            xi,
            [DVec3::new(-1.0, 0.0, 0.0), corners[1], corners[2]],
            &planes,
        );
        assert_eq!(ex.side(Kind::Corner(0), 0), Sign::Negative);
    }
}
