//! Exact geometric predicates for the CVT workspace.
//!
//! Every predicate returns the **exact** sign of its determinant for any admissible `f64` input
//! (see [`check_coord`]). Each is a cascade, as in geogram:
//!
//! 1. a floating-point filter (Shewchuk's stage-A error bound, evaluated inline),
//! 2. adaptive exact arithmetic (the [`robust`] crate, Shewchuk's expansions),
//! 3. for the `*_sos` variants, *Simulation of Simplicity*: a symbolic perturbation driven by the
//!    points' global indices, so that a predicate used for a combinatorial decision never
//!    answers [`Sign::Zero`] (see `docs/decisions/0001-predicates.md`).
//!
//! # Orientation conventions (differ from Shewchuk's / `robust`'s raw sign!)
//! - [`orient2d`]`(a, b, c)` is **positive** when `a, b, c` turn counter-clockwise
//!   (`c` left of the directed line `a -> b`); `= sign det[b - a, c - a]`.
//! - [`orient3d`]`(a, b, c, d)` is **positive** when `det[b - a, c - a, d - a] > 0`, i.e. `d` lies
//!   on the side of plane `abc` that the normal `(b - a) x (c - a)` points to (right-handed).
//!   The tetrahedron `(0,0,0), (1,0,0), (0,1,0), (0,0,1)` is positive. `robust::orient3d` has the
//!   opposite sign.
//! - [`incircle`]`(a, b, c, d)` is **positive** when `d` lies strictly inside the circle through
//!   `a, b, c` and `orient2d(a, b, c)` is positive (the sign flips with the orientation).
//! - [`insphere`]`(a, b, c, d, e)` is **positive** when `e` lies strictly inside the sphere through
//!   `a, b, c, d` and `orient3d(a, b, c, d)` is positive (the sign flips with the orientation).
//!   `robust::insphere` has the opposite sign.
//!
//! Predicates are kept apart from constructions (CGAL's rule): this crate decides, it never builds
//! a point.
//!
//! Besides the classic four, the crate holds the clippers' exact side tests, as cascades of the
//! same shape (a filter with a rigorous forward error bound, exact big integers, a symbolic
//! perturbation consistent with the triangulation's): [`surface_clip`] for the cells of a
//! triangle mesh (`voronoi_clip::clip3`) and [`polygon_clip`] for the 2D clipper
//! (`voronoi_clip::clip2`). [`IntScale`] turns `f64` inputs into exact integers at one common
//! power-of-two scale (also used by `delaunay3`'s exact constructions).
#![deny(missing_docs)]

use glam::{DVec2, DVec3};
use robust::{Coord, Coord3D};

mod int_scale;
mod lattice;
pub mod polygon_clip;
mod sos;
pub mod surface_clip;
pub use int_scale::IntScale;
pub use lattice::{insphere_int, orient3d_int, LatticeScale, LATTICE_MAX};
pub use sos::{
    incircle_sos, insphere_sos, insphere_sos_int, insphere_sos_lex, insphere_sos_perturbed,
    lex_less, lex_ranks, orient2d_sos, orient3d_sos,
};

/// The sign of a predicate's determinant.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(i8)]
pub enum Sign {
    /// Strictly negative.
    Negative = -1,
    /// Exactly zero (only the non-SoS predicates, or fully degenerate SoS input, answer this).
    Zero = 0,
    /// Strictly positive.
    Positive = 1,
}

impl Sign {
    /// The sign of an `f64` (`NaN` maps to `Zero`; callers validate input first).
    #[inline(always)]
    pub fn of(x: f64) -> Sign {
        if x > 0.0 {
            Sign::Positive
        } else if x < 0.0 {
            Sign::Negative
        } else {
            Sign::Zero
        }
    }
    /// The opposite sign.
    #[inline(always)]
    #[must_use]
    pub fn reversed(self) -> Sign {
        match self {
            Sign::Negative => Sign::Positive,
            Sign::Zero => Sign::Zero,
            Sign::Positive => Sign::Negative,
        }
    }
    /// `-1`, `0` or `1`.
    #[inline(always)]
    pub fn as_i32(self) -> i32 {
        self as i8 as i32
    }
    /// `true` for [`Sign::Positive`].
    #[inline(always)]
    pub fn is_positive(self) -> bool {
        self == Sign::Positive
    }
    /// `true` for [`Sign::Negative`].
    #[inline(always)]
    pub fn is_negative(self) -> bool {
        self == Sign::Negative
    }
    /// `true` for [`Sign::Zero`].
    #[inline(always)]
    pub fn is_zero(self) -> bool {
        self == Sign::Zero
    }
}

impl std::ops::Neg for Sign {
    type Output = Sign;
    #[inline(always)]
    fn neg(self) -> Sign {
        self.reversed()
    }
}

/// Largest admissible coordinate magnitude: `2^120` (about `1.33e36`).
///
/// The insphere determinant is a degree-5 polynomial in coordinate differences; with magnitudes
/// below `2^120` no product or expansion component of Shewchuk's arithmetic (including Dekker's
/// splitting by `2^27 + 1`) can overflow.
pub const MAX_ALLOWED_VALUE: f64 = 1.329_227_995_784_916e36; // 2^120
/// Smallest admissible non-zero coordinate magnitude: `2^-120` (about `7.52e-37`).
///
/// Every non-zero difference of admissible coordinates is a multiple of `2^(-120-52)`, so every
/// component of the degree-5 insphere expansion is a multiple of `2^-860`, far above the
/// subnormal range where Shewchuk's two-product would stop being exact. Zero is admissible.
pub const MIN_ALLOWED_VALUE: f64 = 7.523_163_845_262_64e-37; // 2^-120

/// Why a coordinate is not admissible for the exact predicates.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum InputError {
    /// The coordinate is NaN.
    NaN,
    /// The coordinate is `+inf` or `-inf`.
    Infinite(f64),
    /// `|x| > MAX_ALLOWED_VALUE`.
    TooLarge(f64),
    /// `0 < |x| < MIN_ALLOWED_VALUE`.
    TooSmall(f64),
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            InputError::NaN => write!(f, "coordinate is NaN"),
            InputError::Infinite(x) => write!(f, "coordinate is infinite ({x})"),
            InputError::TooLarge(x) => write!(
                f,
                "coordinate {x:e} exceeds the exact-predicate range (|x| <= {MAX_ALLOWED_VALUE:e})"
            ),
            InputError::TooSmall(x) => write!(
                f,
                "coordinate {x:e} is non-zero but below the exact-predicate range (|x| >= {MIN_ALLOWED_VALUE:e})"
            ),
        }
    }
}

impl std::error::Error for InputError {}

/// Checks that one coordinate is admissible: finite, and zero or of magnitude in
/// [`MIN_ALLOWED_VALUE`, `MAX_ALLOWED_VALUE`].
#[inline]
pub fn check_coord(x: f64) -> Result<(), InputError> {
    if x.is_nan() {
        return Err(InputError::NaN);
    }
    if x.is_infinite() {
        return Err(InputError::Infinite(x));
    }
    let a = x.abs();
    if a > MAX_ALLOWED_VALUE {
        return Err(InputError::TooLarge(x));
    }
    if a != 0.0 && a < MIN_ALLOWED_VALUE {
        return Err(InputError::TooSmall(x));
    }
    Ok(())
}

/// Checks the three coordinates of a 3D point; the error carries the axis (0, 1, 2).
pub fn check_point3(p: DVec3) -> Result<(), (usize, InputError)> {
    for (axis, x) in p.to_array().into_iter().enumerate() {
        check_coord(x).map_err(|e| (axis, e))?;
    }
    Ok(())
}

/// Checks the two coordinates of a 2D point; the error carries the axis (0, 1).
pub fn check_point2(p: DVec2) -> Result<(), (usize, InputError)> {
    for (axis, x) in p.to_array().into_iter().enumerate() {
        check_coord(x).map_err(|e| (axis, e))?;
    }
    Ok(())
}

/// `max` without NaN handling (one `maxsd`): the filters only see validated, finite input.
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// `min` without NaN handling (one `minsd`).
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn c2(p: DVec2) -> Coord<f64> {
    Coord { x: p.x, y: p.y }
}
#[inline(always)]
fn c3(p: DVec3) -> Coord3D<f64> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// Exact sign of `det[b - a, c - a]`: positive when `a, b, c` are counter-clockwise.
#[inline]
pub fn orient2d(a: DVec2, b: DVec2, c: DVec2) -> Sign {
    // robust::orient2d is positive for counter-clockwise: same convention.
    Sign::of(robust::orient2d(c2(a), c2(b), c2(c)))
}

/// Exact sign of `det[b - a, c - a, d - a]` (positive for the right-handed unit tetrahedron).
///
/// Cascade: CGAL's semi-static filter (bound `5.1107127829973299e-15 * maxx * maxy * maxz` for
/// this evaluation order, used here with a safety factor of 2), then `robust` (Shewchuk's
/// adaptive stages and exact expansion arithmetic).
#[inline]
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
    match orient3d_filtered(a, b, c, d) {
        Some(s) => s,
        None => orient3d_exact(a, b, c, d),
    }
}

/// The floating-point filter of [`orient3d`] alone: `Some(sign)` when the sign is certain,
/// `None` when exact arithmetic is needed.
#[inline(always)]
pub fn orient3d_filtered(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Option<Sign> {
    let (p, q, r) = (b - a, c - a, d - a);
    let maxx = fmax(fmax(p.x.abs(), q.x.abs()), r.x.abs());
    let maxy = fmax(fmax(p.y.abs(), q.y.abs()), r.y.abs());
    let maxz = fmax(fmax(p.z.abs(), q.z.abs()), r.z.abs());
    let lo = fmin(fmin(maxx, maxy), maxz);
    let hi = fmax(fmax(maxx, maxy), maxz);
    if lo >= 1e-97 && hi < 1e102 {
        let eps = 2.0 * 5.110_712_782_997_33e-15 * maxx * maxy * maxz;
        let m01 = p.x * q.y - q.x * p.y;
        let m02 = p.x * r.y - r.x * p.y;
        let m12 = q.x * r.y - r.x * q.y;
        let det = m01 * r.z - m02 * q.z + m12 * p.z;
        return certain(det, eps);
    }
    None
}

/// Filters for the four orientations of a tetrahedron `v` with one vertex replaced by a query
/// point `p`, as a point-location walk needs them: `orient(i)` is the filtered sign of
/// [`orient3d`] of `v` with `v[i]` replaced by `p`. The four share the differences `v[k] - p`
/// and one CGAL `Orientation_3` bound (times 2) taken over all four difference vectors, a
/// superset of each determinant's three.
#[derive(Copy, Clone, Debug)]
pub struct FaceOrientFilter {
    d: [DVec3; 4],
    eps: f64,
}

impl FaceOrientFilter {
    /// Prepares the differences and the bound.
    #[inline(always)]
    pub fn new(v: [DVec3; 4], p: DVec3) -> Self {
        let d = [v[0] - p, v[1] - p, v[2] - p, v[3] - p];
        let m = |f: fn(&DVec3) -> f64| {
            fmax(
                fmax(f(&d[0]).abs(), f(&d[1]).abs()),
                fmax(f(&d[2]).abs(), f(&d[3]).abs()),
            )
        };
        let (mx, my, mz) = (m(|v| v.x), m(|v| v.y), m(|v| v.z));
        let lo = fmin(fmin(mx, my), mz);
        let hi = fmax(fmax(mx, my), mz);
        // outside the range where the bound holds, NaN makes every test undecided
        let eps = if lo >= 1e-97 && hi < 1e102 {
            2.0 * 5.110_712_782_997_33e-15 * mx * my * mz
        } else {
            f64::NAN
        };
        FaceOrientFilter { d, eps }
    }

    /// Filtered sign with `v[i]` replaced by `p`: `+det(d1,d2,d3)`, `-det(d0,d2,d3)`,
    /// `+det(d0,d1,d3)`, `-det(d0,d1,d2)` for `i = 0..3`; `None` when exact arithmetic is needed.
    #[inline(always)]
    pub fn orient(&self, i: usize) -> Option<Sign> {
        let d = &self.d;
        let (r0, r1, r2, neg) = match i {
            0 => (d[1], d[2], d[3], false),
            1 => (d[0], d[2], d[3], true),
            2 => (d[0], d[1], d[3], false),
            _ => (d[0], d[1], d[2], true),
        };
        let m01 = r0.x * r1.y - r1.x * r0.y;
        let m02 = r0.x * r2.y - r2.x * r0.y;
        let m12 = r1.x * r2.y - r2.x * r1.y;
        let det = m01 * r2.z - m02 * r1.z + m12 * r0.z;
        certain(if neg { -det } else { det }, self.eps)
    }
}

/// The sign of `det` when `|det| > eps` (the filter succeeded).
#[inline(always)]
fn certain(det: f64, eps: f64) -> Option<Sign> {
    if det > eps {
        Some(Sign::Positive)
    } else if det < -eps {
        Some(Sign::Negative)
    } else {
        None
    }
}

/// The exact stage of [`orient3d`] alone (adaptive expansions).
#[cold]
#[inline(never)]
pub fn orient3d_exact(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
    // robust::orient3d(a,b,c,d) = det[a-d, b-d, c-d] = -det[b-a, c-a, d-a].
    Sign::of(robust::orient3d(c3(a), c3(b), c3(c), c3(d))).reversed()
}

/// Exact incircle sign: positive when `d` is strictly inside the circle `abc` and `abc` is
/// counter-clockwise.
#[inline]
pub fn incircle(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Sign {
    Sign::of(robust::incircle(c2(a), c2(b), c2(c), c2(d)))
}

/// Exact insphere sign: positive when `e` is strictly inside the sphere `abcd` and
/// [`orient3d`]`(a, b, c, d)` is positive.
///
/// Cascade: CGAL's semi-static filter for `Side_of_oriented_sphere_3` (bound
/// `1.2466136531027298e-13 * maxx * maxy * maxz * maxz^2` with sorted maxima, for this evaluation
/// order; used here with a safety factor of 2), then `robust`.
#[inline]
pub fn insphere(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> Sign {
    match insphere_filtered(a, b, c, d, e) {
        Some(s) => s,
        None => insphere_exact(a, b, c, d, e),
    }
}

/// The floating-point filter of [`insphere`] alone: `Some(sign)` when the sign is certain,
/// `None` when exact arithmetic is needed.
#[inline(always)]
pub fn insphere_filtered(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> Option<Sign> {
    let (p, q, r, s) = (a - e, b - e, c - e, d - e);
    let maxx = fmax(fmax(p.x.abs(), q.x.abs()), fmax(r.x.abs(), s.x.abs()));
    let maxy = fmax(fmax(p.y.abs(), q.y.abs()), fmax(r.y.abs(), s.y.abs()));
    let maxz = fmax(fmax(p.z.abs(), q.z.abs()), fmax(r.z.abs(), s.z.abs()));
    // CGAL sorts the three maxima and uses maxx * maxy * maxz * max^2; the product of the three
    // does not depend on the order, so min and max suffice (no data-dependent branches).
    let lo = fmin(fmin(maxx, maxy), maxz);
    let hi = fmax(fmax(maxx, maxy), maxz);
    if lo >= 1e-58 && hi < 1e61 {
        let eps = 2.0 * 1.246_613_653_102_729_8e-13 * (maxx * maxy * maxz) * (hi * hi);
        let p2 = p.x * p.x + p.y * p.y + p.z * p.z;
        let q2 = q.x * q.x + q.y * q.y + q.z * q.z;
        let r2 = r.x * r.x + r.y * r.y + r.z * r.z;
        let s2 = s.x * s.x + s.y * s.y + s.z * s.z;
        // CGAL::determinant 4x4 of the rows (p, r, q, s), columns (x, y, z, lift)
        let (a00, a01, a02, a03) = (p.x, p.y, p.z, p2);
        let (a10, a11, a12, a13) = (r.x, r.y, r.z, r2);
        let (a20, a21, a22, a23) = (q.x, q.y, q.z, q2);
        let (a30, a31, a32, a33) = (s.x, s.y, s.z, s2);
        let m01 = a10 * a01 - a00 * a11;
        let m02 = a20 * a01 - a00 * a21;
        let m03 = a30 * a01 - a00 * a31;
        let m12 = a20 * a11 - a10 * a21;
        let m13 = a30 * a11 - a10 * a31;
        let m23 = a30 * a21 - a20 * a31;
        let m012 = m12 * a02 - m02 * a12 + m01 * a22;
        let m013 = m13 * a02 - m03 * a12 + m01 * a32;
        let m023 = m23 * a02 - m03 * a22 + m02 * a32;
        let m123 = m23 * a12 - m13 * a22 + m12 * a32;
        let det = m123 * a03 - m023 * a13 + m013 * a23 - m012 * a33;
        return certain(det, eps);
    }
    None
}

/// The exact stage of [`insphere`] alone (adaptive expansions).
#[cold]
#[inline(never)]
pub fn insphere_exact(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> Sign {
    // robust::insphere is positive for e inside when robust::orient3d(a,b,c,d) > 0, which is our
    // negative orientation: the two conventions differ by a sign.
    Sign::of(robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e))).reversed()
}

/// Exactly: do `a`, `b`, `c` lie on one line? (All three coordinate-plane projections have a zero
/// [`orient2d`]; a 3D triple is collinear iff its cross product vanishes, i.e. iff all three
/// projected 2D orientations are zero.)
#[inline]
pub fn collinear3(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let xy = |p: DVec3| DVec2::new(p.x, p.y);
    let yz = |p: DVec3| DVec2::new(p.y, p.z);
    let zx = |p: DVec3| DVec2::new(p.z, p.x);
    orient2d(xy(a), xy(b), xy(c)).is_zero()
        && orient2d(yz(a), yz(b), yz(c)).is_zero()
        && orient2d(zx(a), zx(b), zx(c)).is_zero()
}

/// Raw value of the floating-point [`orient3d`] determinant (no guarantee on its sign). Useful for
/// constructions and heuristics, never for decisions.
#[inline]
pub fn orient3d_approx(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).dot((c - a).cross(d - a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    #[test]
    fn face_orient_filter_agrees_with_orient3d() {
        let mut st = 99u64;
        let mut r = || {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            (st >> 11) as f64 / (1u64 << 53) as f64
        };
        for k in 0..5000 {
            // every fifth case exactly degenerate (p on a face plane or a vertex)
            let t = [
                v(r(), r(), r()),
                v(r(), r(), r()),
                v(r(), r(), r()),
                v(r(), r(), r()),
            ];
            let p = match k % 5 {
                0 => (t[0] + t[1]) * 0.5,
                1 => t[2],
                _ => v(r(), r(), r()),
            };
            let f = FaceOrientFilter::new(t, p);
            for i in 0..4 {
                let mut q = t;
                q[i] = p;
                let exact = orient3d(q[0], q[1], q[2], q[3]);
                if let Some(s) = f.orient(i) {
                    assert_eq!(s, exact, "case {k} face {i}");
                }
            }
        }
    }

    #[test]
    fn collinearity() {
        assert!(collinear3(v(0., 0., 0.), v(1., 2., 3.), v(2., 4., 6.)));
        assert!(collinear3(v(1., 1., 1.), v(1., 1., 1.), v(5., 0., 0.)));
        assert!(!collinear3(
            v(0., 0., 0.),
            v(1., 2., 3.),
            v(2., 4., 6.000000000000001)
        ));
        assert!(!collinear3(v(0., 0., 0.), v(1., 0., 0.), v(0., 0., 1.)));
    }

    #[test]
    fn conventions() {
        let (o, x, y, z) = (v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., 0., 1.));
        assert_eq!(orient3d(o, x, y, z), Sign::Positive);
        assert_eq!(orient3d(o, y, x, z), Sign::Negative);
        assert_eq!(orient3d(o, x, y, v(3., 4., 0.)), Sign::Zero);
        // centre of the circumsphere is inside, a far point is outside
        assert_eq!(insphere(o, x, y, z, v(0.5, 0.5, 0.5)), Sign::Positive);
        assert_eq!(insphere(o, x, y, z, v(5., 5., 5.)), Sign::Negative);
        assert_eq!(insphere(o, x, y, z, v(1., 1., 0.)), Sign::Zero);
        assert_eq!(insphere(o, y, x, z, v(0.5, 0.5, 0.5)), Sign::Negative);
        let (a, b, c) = (DVec2::ZERO, DVec2::X, DVec2::Y);
        assert_eq!(orient2d(a, b, c), Sign::Positive);
        assert_eq!(orient2d(a, c, b), Sign::Negative);
        assert_eq!(incircle(a, b, c, DVec2::new(0.4, 0.4)), Sign::Positive);
        assert_eq!(incircle(a, b, c, DVec2::new(1.0, 1.0)), Sign::Zero);
        assert_eq!(incircle(a, b, c, DVec2::new(2.0, 1.0)), Sign::Negative);
    }

    #[test]
    fn input_errors() {
        assert_eq!(check_coord(f64::NAN), Err(InputError::NaN));
        assert!(matches!(
            check_coord(f64::INFINITY),
            Err(InputError::Infinite(_))
        ));
        assert!(matches!(check_coord(1e37), Err(InputError::TooLarge(_))));
        assert!(matches!(check_coord(-1e-37), Err(InputError::TooSmall(_))));
        assert_eq!(check_coord(0.0), Ok(()));
        assert_eq!(check_coord(-0.0), Ok(()));
        assert_eq!(check_coord(MAX_ALLOWED_VALUE), Ok(()));
        assert_eq!(check_coord(MIN_ALLOWED_VALUE), Ok(()));
        assert_eq!(MAX_ALLOWED_VALUE, 2f64.powi(120));
        assert_eq!(MIN_ALLOWED_VALUE, 2f64.powi(-120));
        assert_eq!(
            check_point3(v(0.0, f64::NAN, 1.0)),
            Err((1, InputError::NaN))
        );
    }
}
