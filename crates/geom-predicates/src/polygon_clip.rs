//! Exact, symbolically perturbed predicates of the 2D clipper (`voronoi_clip::clip2`).
//!
//! Every decision of `voronoi_clip::clip2::clip_voronoi_2d` is the sign of a polynomial in the input
//! coordinates (sites and polygon vertices), evaluated as a cascade:
//!
//! 1. a floating-point evaluation with a running forward error bound ([`Fe`]): certain when
//!    `|value| > 2 · bound`;
//! 2. exact evaluation in dyadic big integers ([`Dyadic`]: `m · 2^e`, no division, no gcd);
//! 3. when the exact value is zero, the **symbolic perturbation** of the module doc of
//!    `voronoi_clip::clip2`: the polygon is translated by `(ε, ε²)` for an infinitesimal `ε > 0`. The
//!    polynomial is evaluated over `Q[ε]` ([`EpsPoly`]), polygon coordinates entering as
//!    `x + ε` and `y + ε²`, sites unchanged; the sign is that of the first non-zero coefficient.
//!
//! Because the perturbation is a genuine translation of the polygon, all perturbed answers are
//! consistent with one geometric configuration (the polygon moved by a tiny vector in general
//! position with respect to the fixed Voronoi diagram), so the combinatorics built from them
//! are always those of a valid arrangement.

use crate::Sign;
use glam::DVec2;
use num_bigint::BigInt;
use num_traits::{Signed, Zero};

/// A commutative ring the predicate polynomials can be evaluated in.
pub(crate) trait Ring: Clone {
    /// The exact value of an `f64` (a site coordinate).
    fn c(x: f64) -> Self;
    /// A polygon x coordinate (perturbed by `+ε` in [`EpsPoly`]).
    fn px(x: f64) -> Self {
        Self::c(x)
    }
    /// A polygon y coordinate (perturbed by `+ε²` in [`EpsPoly`]).
    fn py(y: f64) -> Self {
        Self::c(y)
    }
    /// `self + o`.
    fn add(&self, o: &Self) -> Self;
    /// `self - o`.
    fn sub(&self, o: &Self) -> Self;
    /// `self · o`.
    fn mul(&self, o: &Self) -> Self;
}

/// Floating-point value with a rigorous bound on its absolute error.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fe {
    v: f64,
    e: f64,
}

/// Twice the unit roundoff: `|fl(x) - x| <= U |fl(x)|` for every rounded operation.
const U: f64 = f64::EPSILON;
/// Absolute slack per operation, covering gradual underflow.
const TINY: f64 = f64::MIN_POSITIVE;

impl Ring for Fe {
    #[inline(always)]
    fn c(x: f64) -> Self {
        Fe { v: x, e: 0.0 }
    }
    #[inline(always)]
    fn add(&self, o: &Self) -> Self {
        let v = self.v + o.v;
        Fe {
            v,
            e: self.e + o.e + U * v.abs() + TINY,
        }
    }
    #[inline(always)]
    fn sub(&self, o: &Self) -> Self {
        let v = self.v - o.v;
        Fe {
            v,
            e: self.e + o.e + U * v.abs() + TINY,
        }
    }
    #[inline(always)]
    fn mul(&self, o: &Self) -> Self {
        let v = self.v * o.v;
        Fe {
            v,
            e: self.v.abs() * o.e + o.v.abs() * self.e + self.e * o.e + U * v.abs() + TINY,
        }
    }
}

impl Fe {
    /// The sign when the filter is certain of it.
    #[inline(always)]
    fn certain(&self) -> Option<Sign> {
        if self.v.abs() > 2.0 * self.e {
            Some(Sign::of(self.v))
        } else {
            None
        }
    }
}

/// An exact dyadic rational `m · 2^e`.
#[derive(Clone, Debug)]
pub(crate) struct Dyadic {
    m: BigInt,
    e: i32,
}

impl Dyadic {
    fn sign(&self) -> Sign {
        if self.m.is_zero() {
            Sign::Zero
        } else if self.m.is_positive() {
            Sign::Positive
        } else {
            Sign::Negative
        }
    }
    fn is_zero(&self) -> bool {
        self.m.is_zero()
    }
    fn align(&self, o: &Self) -> (BigInt, BigInt, i32) {
        if self.is_zero() {
            return (BigInt::zero(), o.m.clone(), o.e);
        }
        if o.is_zero() {
            return (self.m.clone(), BigInt::zero(), self.e);
        }
        let e = self.e.min(o.e);
        let a = &self.m << (self.e - e) as u32;
        let b = &o.m << (o.e - e) as u32;
        (a, b, e)
    }
}

impl Ring for Dyadic {
    fn c(x: f64) -> Self {
        debug_assert!(x.is_finite());
        if x == 0.0 {
            return Dyadic {
                m: BigInt::zero(),
                e: 0,
            };
        }
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as i32;
        let frac = bits & ((1u64 << 52) - 1);
        let (mant, e) = if exp == 0 {
            (frac, -1074)
        } else {
            (frac | (1u64 << 52), exp - 1075)
        };
        let m = BigInt::from(mant);
        Dyadic {
            m: if x < 0.0 { -m } else { m },
            e,
        }
    }
    fn add(&self, o: &Self) -> Self {
        let (a, b, e) = self.align(o);
        Dyadic { m: a + b, e }
    }
    fn sub(&self, o: &Self) -> Self {
        let (a, b, e) = self.align(o);
        Dyadic { m: a - b, e }
    }
    fn mul(&self, o: &Self) -> Self {
        Dyadic {
            m: &self.m * &o.m,
            e: self.e + o.e,
        }
    }
}

/// A polynomial in the perturbation parameter `ε` with exact coefficients (index = power).
#[derive(Clone, Debug)]
pub(crate) struct EpsPoly(Vec<Dyadic>);

impl EpsPoly {
    fn zero() -> Dyadic {
        Dyadic {
            m: BigInt::zero(),
            e: 0,
        }
    }
    /// Sign of the polynomial for infinitesimal `ε > 0`: that of its lowest non-zero
    /// coefficient.
    fn sign(&self) -> Sign {
        self.0
            .iter()
            .map(Dyadic::sign)
            .find(|s| !s.is_zero())
            .unwrap_or(Sign::Zero)
    }
    fn zip(&self, o: &Self, f: impl Fn(&Dyadic, &Dyadic) -> Dyadic) -> Self {
        let n = self.0.len().max(o.0.len());
        let z = Self::zero();
        EpsPoly(
            (0..n)
                .map(|k| f(self.0.get(k).unwrap_or(&z), o.0.get(k).unwrap_or(&z)))
                .collect(),
        )
    }
}

impl Ring for EpsPoly {
    fn c(x: f64) -> Self {
        EpsPoly(vec![Dyadic::c(x)])
    }
    fn px(x: f64) -> Self {
        EpsPoly(vec![Dyadic::c(x), Dyadic::c(1.0)])
    }
    fn py(y: f64) -> Self {
        EpsPoly(vec![Dyadic::c(y), Self::zero(), Dyadic::c(1.0)])
    }
    fn add(&self, o: &Self) -> Self {
        self.zip(o, Dyadic::add)
    }
    fn sub(&self, o: &Self) -> Self {
        self.zip(o, Dyadic::sub)
    }
    fn mul(&self, o: &Self) -> Self {
        if self.0.is_empty() || o.0.is_empty() {
            return EpsPoly(Vec::new());
        }
        let mut r = vec![Self::zero(); self.0.len() + o.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            if a.is_zero() {
                continue;
            }
            for (j, b) in o.0.iter().enumerate() {
                if !b.is_zero() {
                    r[i + j] = r[i + j].add(&a.mul(b));
                }
            }
        }
        EpsPoly(r)
    }
}

/// A site (unperturbed) as a ring point.
#[inline(always)]
fn site<R: Ring>(p: DVec2) -> [R; 2] {
    [R::c(p.x), R::c(p.y)]
}

/// A polygon vertex (perturbed) as a ring point.
#[inline(always)]
fn vert<R: Ring>(p: DVec2) -> [R; 2] {
    [R::px(p.x), R::py(p.y)]
}

/// `f_ab(x) = |x - a|^2 - |x - b|^2 = (b - a) · (2x - a - b)`: positive iff `x` is closer to
/// `b` than to `a` (the bisector side test of eq. 2.8 / 2.10).
#[inline(always)]
fn bis<R: Ring>(x: &[R; 2], a: &[R; 2], b: &[R; 2]) -> R {
    let ux = b[0].sub(&a[0]);
    let uy = b[1].sub(&a[1]);
    let wx = x[0].add(&x[0]).sub(&a[0]).sub(&b[0]);
    let wy = x[1].add(&x[1]).sub(&a[1]).sub(&b[1]);
    ux.mul(&wx).add(&uy.mul(&wy))
}

/// Sign of `u × v = u.x v.y - u.y v.x` of two ring vectors.
#[inline(always)]
fn cross<R: Ring>(u: &[R; 2], v: &[R; 2]) -> R {
    u[0].mul(&v[1]).sub(&u[1].mul(&v[0]))
}

#[inline(always)]
fn diff<R: Ring>(a: &[R; 2], b: &[R; 2]) -> [R; 2] {
    [a[0].sub(&b[0]), a[1].sub(&b[1])]
}

/// A polynomial predicate, evaluable in any [`Ring`].
trait Pred {
    fn eval<R: Ring>(&self) -> R;
}

/// The perturbed sign of a predicate (filter, exact, symbolic). `Zero` only when the
/// polynomial vanishes identically in `ε` (which the callers document as impossible for
/// valid input).
#[inline]
fn perturbed_sign<P: Pred>(p: &P) -> Sign {
    if let Some(s) = p.eval::<Fe>().certain() {
        return s;
    }
    exact_sign(p)
}

#[cold]
#[inline(never)]
fn exact_sign<P: Pred>(p: &P) -> Sign {
    let d = p.eval::<Dyadic>().sign();
    if !d.is_zero() {
        return d;
    }
    p.eval::<EpsPoly>().sign()
}

struct Side {
    x: DVec2,
    a: DVec2,
    b: DVec2,
}

impl Pred for Side {
    #[inline(always)]
    fn eval<R: Ring>(&self) -> R {
        bis(&vert::<R>(self.x), &site(self.a), &site(self.b))
    }
}

/// Perturbed sign of `|x - a|^2 - |x - b|^2` for a polygon vertex `x` and sites `a != b`:
/// `Positive` iff (the translated) `x` is strictly closer to `b`. Never `Zero` for `a != b`:
/// on the bisector, the `ε` and `ε²` coefficients are `2 (b - a).x` and `2 (b - a).y`.
#[inline]
pub fn closer_to_b(x: DVec2, a: DVec2, b: DVec2) -> Sign {
    perturbed_sign(&Side { x, a, b })
}

struct ExitOrder {
    a: DVec2,
    bj: DVec2,
    bk: DVec2,
    p: DVec2,
    q: DVec2,
}

impl Pred for ExitOrder {
    #[inline(always)]
    fn eval<R: Ring>(&self) -> R {
        let (a, bj, bk) = (site::<R>(self.a), site::<R>(self.bj), site::<R>(self.bk));
        let (p, q) = (vert(self.p), vert(self.q));
        let fjp = bis(&p, &a, &bj);
        let fjq = bis(&q, &a, &bj);
        let fkp = bis(&p, &a, &bk);
        let fkq = bis(&q, &a, &bk);
        fjq.mul(&fkp).sub(&fjp.mul(&fkq))
    }
}

/// Walking the polygon edge `p -> q` through the cell of site `a`, with `f_{a b}(p) < 0 <
/// f_{a b}(q)` for both `b = bj` and `b = bk`: does the edge cross the bisector of `(a, bj)`
/// strictly before that of `(a, bk)`? With `t_b = f_b(p) / (f_b(p) - f_b(q))`, `t_j < t_k` iff
/// `E = f_j(q) f_k(p) - f_j(p) f_k(q) < 0` (degree 4). Under the translation perturbation the
/// `ε` and `ε²` coefficients of `E` are `4 r.y (u_k × u_j)` and `-4 r.x (u_k × u_j)` (`r = q -
/// p`, `u = b - a`): never both zero unless `a, bj, bk` are collinear, whose bisectors are
/// parallel and cannot cross the edge at one point.
#[inline]
pub fn exits_before(a: DVec2, bj: DVec2, bk: DVec2, p: DVec2, q: DVec2) -> bool {
    perturbed_sign(&ExitOrder { a, bj, bk, p, q }).is_negative()
}

struct CrossOrient {
    a: DVec2,
    b: DVec2,
    p1: DVec2,
    q1: DVec2,
    p2: DVec2,
    q2: DVec2,
}

impl Pred for CrossOrient {
    #[inline(always)]
    fn eval<R: Ring>(&self) -> R {
        let (a, b) = (site::<R>(self.a), site::<R>(self.b));
        let (p1, q1, p2, q2) = (vert(self.p1), vert(self.q1), vert(self.p2), vert(self.q2));
        let r1 = diff(&q1, &p1);
        let r2 = diff(&q2, &p2);
        let fp2 = bis(&p2, &a, &b);
        let d2 = fp2.sub(&bis(&q2, &a, &b));
        d2.mul(&cross(&r1, &diff(&p2, &p1)))
            .add(&fp2.mul(&cross(&r1, &r2)))
    }
}

struct DotDir {
    a: DVec2,
    b: DVec2,
    p: DVec2,
    q: DVec2,
}

impl Pred for DotDir {
    #[inline(always)]
    fn eval<R: Ring>(&self) -> R {
        let u = diff(&site::<R>(self.b), &site(self.a));
        let r = diff(&site::<R>(self.q), &site(self.p));
        u[0].mul(&r[0]).add(&u[1].mul(&r[1]))
    }
}

/// Exact sign of `(b - a) · (q - p)`: positive iff the polygon edge `p -> q` runs from the side
/// of `a` to the side of `b` of their bisector (unaffected by the translation perturbation).
#[inline]
pub fn dir_sign(a: DVec2, b: DVec2, p: DVec2, q: DVec2) -> Sign {
    perturbed_sign(&DotDir { a, b, p, q })
}

/// Order of two crossings of the (translated) bisector of `(a, b)` by the polygon edges
/// `e1 = p1 -> q1` and `e2 = p2 -> q2`, along the direction `d = perp(b - a)` (the direction in
/// which the Voronoi edge of `a` runs counter-clockwise around `a`). Returns `Positive` when
/// the crossing `x2` of `e2` comes after `x1`, `Negative` when before, `Zero` only for
/// identical crossings (impossible for distinct edges of a simple polygon).
///
/// For `y = x1 + s d` on the bisector, `orient(p1, q1, y) = s (r1 × d) = s (r1 · u)`, `u = b -
/// a`; and `orient(p1, q1, x2) = N / D2` with `N = D2 (r1 × (p2 - p1)) + f(p2) (r1 × r2)`,
/// `D2 = f(p2) - f(q2) = -2 u · r2` (degree 4).
pub fn crossing_order(
    a: DVec2,
    b: DVec2,
    (p1, q1): (DVec2, DVec2),
    (p2, q2): (DVec2, DVec2),
) -> Sign {
    let n = perturbed_sign(&CrossOrient {
        a,
        b,
        p1,
        q1,
        p2,
        q2,
    });
    let s_r1u = dir_sign(a, b, p1, q1);
    let s_d2 = dir_sign(a, b, p2, q2).reversed();
    // sign(orient(p1, q1, x2)) * sign(r1 . u)
    Sign::of((n.as_i32() * s_d2.as_i32() * s_r1u.as_i32()) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn dyadic_is_exact() {
        let a = Dyadic::c(0.1);
        let b = Dyadic::c(0.2);
        let c = Dyadic::c(0.1 + 0.2);
        // 0.1 + 0.2 != 0.30000000000000004 exactly, but the rounded sum is what `c` holds
        assert!(!a.add(&b).sub(&c).is_zero());
        let tiny = Dyadic::c(f64::from_bits(1));
        assert_eq!(tiny.mul(&tiny).sign(), Sign::Positive);
        assert_eq!(
            Dyadic::c(-3.0)
                .mul(&Dyadic::c(2.5))
                .sub(&Dyadic::c(-7.5))
                .sign(),
            Sign::Zero
        );
    }

    #[test]
    fn side_test_and_perturbation() {
        let (a, b) = (v(0.0, 0.0), v(2.0, 0.0));
        assert_eq!(closer_to_b(v(1.5, 3.0), a, b), Sign::Positive);
        assert_eq!(closer_to_b(v(0.5, -3.0), a, b), Sign::Negative);
        // on the bisector x = 1: translated by +ε in x, so closer to b (to the right)
        assert_eq!(closer_to_b(v(1.0, 7.0), a, b), Sign::Positive);
        assert_eq!(closer_to_b(v(1.0, 7.0), b, a), Sign::Negative);
        // horizontal bisector y = 1 of (0,0), (0,2): decided by the ε² term, up
        assert_eq!(
            closer_to_b(v(5.0, 1.0), v(0.0, 0.0), v(0.0, 2.0)),
            Sign::Positive
        );
        // a near tie that the filter cannot decide but exact arithmetic does
        let x = v(1.0 + f64::EPSILON, 1e10);
        assert_eq!(closer_to_b(x, a, b), Sign::Positive);
    }

    #[test]
    fn exit_order() {
        // from the cell of a = (0,0), edge along y = 0.25 to the right; bisectors x = 1 (b=(2,0))
        // and x = 0.5 + ... (b = (1, 1): bisector x + y = 1, crossing at x = 0.75)
        let a = v(0.0, 0.0);
        let (p, q) = (v(0.1, 0.25), v(5.0, 0.25));
        assert!(exits_before(a, v(1.0, 1.0), v(2.0, 0.0), p, q));
        assert!(!exits_before(a, v(2.0, 0.0), v(1.0, 1.0), p, q));
        // both bisectors through the point (1, 0.25) exactly: perturbation decides, consistently
        let bj = v(2.0, 0.0); // bisector x = 1
        let bk = v(2.0, 0.5); // bisector 2x + y/2 = 17/8, also through (1, 0.25)
        assert_eq!(bis::<Fe>(&vert(v(1.0, 0.25)), &site(a), &site(bk)).v, 0.0);
        assert_eq!(bis::<Fe>(&vert(v(1.0, 0.25)), &site(a), &site(bj)).v, 0.0);
        let jk = exits_before(a, bj, bk, p, q);
        let kj = exits_before(a, bk, bj, p, q);
        // translated by (ε, ε²) the edge runs at y = 1/4 + ε², where the second bisector is
        // at x = 1 - ε²/8 < 1: it is crossed first
        assert!(kj);
        assert_ne!(jk, kj);
    }

    #[test]
    fn crossing_order_along_bisector() {
        // bisector x = 1 of a = (0,0), b = (2,0); d = perp(2, 0) = (0, 2): upward
        let (a, b) = (v(0.0, 0.0), v(2.0, 0.0));
        let e_low = (v(0.0, 0.0), v(3.0, 0.0)); // crosses at y = 0
        let e_high = (v(3.0, 2.0), v(0.0, 2.0)); // crosses at y = 2, other direction
        assert_eq!(crossing_order(a, b, e_low, e_high), Sign::Positive);
        assert_eq!(crossing_order(a, b, e_high, e_low), Sign::Negative);
        // a slanted edge crossing x = 1 at y = 1
        let e_mid = (v(0.0, 0.5), v(2.0, 1.5));
        assert_eq!(crossing_order(a, b, e_low, e_mid), Sign::Positive);
        assert_eq!(crossing_order(a, b, e_mid, e_high), Sign::Positive);
        assert_eq!(crossing_order(a, b, e_high, e_mid), Sign::Negative);
    }
}
