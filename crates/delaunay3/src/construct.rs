//! Constructions of Voronoi points, accurate to rounding for every admissible input: an `f64`
//! evaluation with a forward error bound first, and where the bound is too loose (slivers,
//! nearly coincident or nearly collinear sites), the exact rational value rounded once.
//!
//! Every point here is the intersection of three planes whose equations have integer
//! coefficients once the input coordinates are scaled by one common power of two (every finite
//! `f64` is an integer multiple of `2^-1074`): the bisector of two sites `p, q` is
//! `2 (q - p) . x = |q|^2 - |p|^2`, the plane of a triangle `t` is `n . x = n . t_0` with
//! `n = (t_1 - t_0) x (t_2 - t_0)`. Cramer's rule over big integers gives each coordinate as
//! a quotient of two exact integers, which is rounded to the nearest `f64` (round half to
//! even, as the hardware would). The cost is paid only where the filter fails: on 10^5 random
//! sites, for 195 of 672,703 tetrahedra (0.03 %, the test `filter_rarely_fails`). With
//! [`FILTER_REL`] at 1e-13 it was 28,776 (4.3 %): the bound is a worst case, and 1e-11 of a
//! tetrahedron's size is far below what the cells' moments can resolve.
//!
//! Decisions never depend on these points (they are taken by the exact predicates of
//! `geom-predicates`); the points only carry the geometry of the cells (moments, meshes).

use glam::DVec3;
use num_bigint::{BigInt, Sign as BigSign};
use num_traits::{Signed, Zero};

/// Unit round-off (slightly above `2^-53`, so that bounds computed in `f64` stay bounds).
const U: f64 = 1.2e-16;

/// The relative accuracy a filtered result must certify (of the larger of the construction's
/// extent and its distance to the base point); otherwise the exact path runs.
pub const FILTER_REL: f64 = 1e-11;

/// A plane `n . (x - o) = d` for the filter, with the magnitudes its error bound needs.
#[derive(Copy, Clone, Debug)]
pub struct Row {
    /// Normal.
    pub n: DVec3,
    /// The magnitude the normal's rounding errors are relative to: `|n|` for a difference of
    /// two inputs (one rounding), `|a| |b|` for a cross product `a x b` of such.
    pub nmag: f64,
    /// Right-hand side about the base point.
    pub d: f64,
    /// The magnitude `d`'s rounding errors are relative to (`nmag |r|` for `n . r`, `r` a
    /// rounded vector).
    pub dmag: f64,
}

/// `x = o + (d_0 (n_1 x n_2) + d_1 (n_2 x n_0) + d_2 (n_0 x n_1)) / (n_0 . (n_1 x n_2))` in
/// `f64`, with a bound on `|x - exact|` (infinite when the determinant is not certainly
/// non-zero). The bound allows a relative error `64u` per product of input magnitudes in the
/// determinant and the numerator (each is a sum of six products of three or four rounded
/// factors), and propagates it through the quotient.
pub fn solve_rows(o: DVec3, rows: [Row; 3]) -> (DVec3, f64) {
    let [r0, r1, r2] = rows;
    let (c12, c20, c01) = (r1.n.cross(r2.n), r2.n.cross(r0.n), r0.n.cross(r1.n));
    let den = r0.n.dot(c12);
    let num = r0.d * c12 + r1.d * c20 + r2.d * c01;
    let (l0, l1, l2) = (r0.nmag, r1.nmag, r2.nmag);
    let err_den = 64.0 * U * l0 * l1 * l2;
    let err_num = 64.0 * U * (r0.dmag * l1 * l2 + r1.dmag * l2 * l0 + r2.dmag * l0 * l1);
    let x = num / den;
    let slack = den.abs() - err_den;
    if slack.is_nan() || slack <= 0.0 || !x.is_finite() {
        return (o + x, f64::INFINITY);
    }
    let err = (err_num + x.length() * err_den) / slack;
    (o + x, err * (1.0 + 1e-6))
}

/// A row of [`solve_rows`] for the bisector of `p` and `q`, about `o`:
/// `(q - p) . (x - o) = (q - p) . ((p - o) + (q - p) / 2)`.
pub fn bisector_row(p: DVec3, q: DVec3, o: DVec3) -> Row {
    let n = q - p;
    let r = (p - o) + n * 0.5;
    Row {
        n,
        nmag: n.length(),
        d: n.dot(r),
        dmag: n.length() * (r.length() + n.length()),
    }
}

pub use geom_predicates::IntScale;

type V3 = [BigInt; 3];

fn sub(a: &V3, b: &V3) -> V3 {
    [&a[0] - &b[0], &a[1] - &b[1], &a[2] - &b[2]]
}

fn dot(a: &V3, b: &V3) -> BigInt {
    &a[0] * &b[0] + &a[1] * &b[1] + &a[2] * &b[2]
}

fn cross(a: &V3, b: &V3) -> V3 {
    [
        &a[1] * &b[2] - &a[2] * &b[1],
        &a[2] * &b[0] - &a[0] * &b[2],
        &a[0] * &b[1] - &a[1] * &b[0],
    ]
}

/// `num / den * 2^scale` rounded to the nearest `f64` (ties to even); `den != 0`.
pub fn round_quotient(num: &BigInt, den: &BigInt, scale: i32) -> f64 {
    if num.is_zero() {
        return 0.0;
    }
    let negative = (num.sign() == BigSign::Minus) != (den.sign() == BigSign::Minus);
    let (n, d) = (num.abs(), den.abs());
    // a quotient of 66 or 67 bits: shift so that n / d >= 2^65
    let k = d.bits() as i64 - n.bits() as i64 + 66;
    let (n, d) = if k >= 0 {
        (n << (k as usize), d)
    } else {
        (n, d << ((-k) as usize))
    };
    let q = &n / &d;
    let sticky = !(&n - &q * &d).is_zero();
    // q < 2^67 fits in u128; the sticky bit below its 14 discarded bits makes the single
    // rounding of the u128 -> f64 conversion correct
    let (_, digits) = q.to_u64_digits();
    let mut qi: u128 = digits
        .iter()
        .rev()
        .fold(0u128, |acc, &w| (acc << 64) | w as u128);
    if sticky {
        qi |= 1;
    }
    let mut v = qi as f64;
    // v * 2^(scale - k), in steps that neither overflow nor underflow early
    let mut e = scale as i64 - k;
    while e > 0 {
        let s = e.min(1000);
        v *= 2f64.powi(s as i32);
        e -= s;
    }
    while e < 0 {
        let s = (-e).min(1000);
        v *= 2f64.powi(-(s as i32));
        e += s;
    }
    if negative {
        -v
    } else {
        v
    }
}

/// The exact intersection of three planes `a_k . x = b_k` (integers of `s`'s scale: `x`'s
/// coordinates are `x_c * 2^scale`), rounded; `None` when they do not meet in one point.
fn solve_exact(s: &IntScale, a: [V3; 3], b: [BigInt; 3]) -> Option<DVec3> {
    let c12 = cross(&a[1], &a[2]);
    let den = dot(&a[0], &c12);
    if den.is_zero() {
        return None;
    }
    let (c20, c01) = (cross(&a[2], &a[0]), cross(&a[0], &a[1]));
    let num: Vec<BigInt> = (0..3)
        .map(|c| &b[0] * &c12[c] + &b[1] * &c20[c] + &b[2] * &c01[c])
        .collect();
    // the equations are in units 2^scale for x and 2^(2 scale) for b: x = num/den * 2^scale
    Some(DVec3::new(
        round_quotient(&num[0], &den, s.scale),
        round_quotient(&num[1], &den, s.scale),
        round_quotient(&num[2], &den, s.scale),
    ))
}

/// The bisector row `2 (q - p) . x = |q|^2 - |p|^2` in integers.
fn bisector_exact(p: &V3, q: &V3) -> (V3, BigInt) {
    let n = sub(q, p);
    let two = BigInt::from(2);
    (
        [&n[0] * &two, &n[1] * &two, &n[2] * &two],
        dot(q, q) - dot(p, p),
    )
}

/// The exact circumcentre of four points, rounded to the nearest `f64` per coordinate;
/// `None` for a flat tetrahedron.
pub fn circumcenter_exact(p: [DVec3; 4]) -> Option<DVec3> {
    let s = IntScale::new(p);
    let q = p.map(|x| s.vec3(x));
    let rows = [1, 2, 3].map(|k| bisector_exact(&q[0], &q[k]));
    let [(a0, b0), (a1, b1), (a2, b2)] = rows;
    solve_exact(&s, [a0, a1, a2], [b0, b1, b2])
}

/// The exact point where the Voronoi edge of the sites `x` (equidistant from all three) meets
/// the plane of the triangle `t`, rounded; `None` when the edge is parallel to the plane or
/// the sites are collinear.
pub fn edge_plane_exact(x: [DVec3; 3], t: [DVec3; 3]) -> Option<DVec3> {
    let all = [x[0], x[1], x[2], t[0], t[1], t[2]];
    let s = IntScale::new(all);
    let q = x.map(|v| s.vec3(v));
    let tq = t.map(|v| s.vec3(v));
    let n = cross(&sub(&tq[1], &tq[0]), &sub(&tq[2], &tq[0]));
    // n . x = n . t_0 in the integer units (a row may be scaled freely: Cramer's rule does not
    // see it)
    let b_t = dot(&n, &tq[0]);
    let (a1, b1) = bisector_exact(&q[0], &q[1]);
    let (a2, b2) = bisector_exact(&q[0], &q[2]);
    solve_exact(&s, [n, a1, a2], [b_t, b1, b2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_of_quotients() {
        let one = BigInt::from(1);
        let three = BigInt::from(3);
        assert_eq!(round_quotient(&one, &three, 0), 1.0 / 3.0);
        assert_eq!(round_quotient(&-one.clone(), &three, 0), -1.0 / 3.0);
        assert_eq!(round_quotient(&BigInt::from(10), &BigInt::from(4), 0), 2.5);
        assert_eq!(round_quotient(&one, &one, 1023), 2f64.powi(1023));
        assert_eq!(round_quotient(&BigInt::from(7), &one, -3), 0.875);
    }

    #[test]
    fn exact_circumcentre_of_a_unit_corner() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        assert_eq!(circumcenter_exact(p), Some(DVec3::splat(0.5)));
        let flat = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        assert_eq!(circumcenter_exact(flat), None);
    }

    #[test]
    fn exact_edge_point() {
        // sites on the x axis at 0 and 2 and at (1, 2, 0): the edge is the line x = 1, y = 0.75
        // (|(1, y) - (0,0)|^2 = |(1, y) - (1, 2)|^2 -> 1 + y^2 = (2 - y)^2 -> y = 3/4),
        // parallel to z; the plane z = 0.5 (a triangle in it) meets it at (1, 0.75, 0.5)
        let x = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, 2.0, 0.0),
        ];
        let t = [
            DVec3::new(0.0, 0.0, 0.5),
            DVec3::new(5.0, 0.0, 0.5),
            DVec3::new(0.0, 5.0, 0.5),
        ];
        assert_eq!(edge_plane_exact(x, t), Some(DVec3::new(1.0, 0.75, 0.5)));
    }
}
