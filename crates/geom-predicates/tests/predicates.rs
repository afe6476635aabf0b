//! Property tests of `geom-predicates` against exact references.
//!
//! * **Exact signs**: every determinant is recomputed from its *definition* (see the conventions
//!   at the top of `src/lib.rs`) in big-integer arithmetic. Each `f64` is exactly `n * 2^e`; a set
//!   of coordinates is written over one common exponent, so a determinant of coordinates (and of
//!   lifted coordinates `|p|^2`, in units of `2^(2e)`) is a positive multiple of an integer
//!   determinant, whose sign Bareiss' fraction-free elimination gives exactly. The conversion is
//!   itself checked against `BigRational::from_float`.
//! * **SoS**: the lifted scheme (`insphere_sos`, `incircle_sos`) is checked against the sign of the
//!   exact perturbed determinant with a literal `eps = 2^-200`; the coordinate scheme
//!   (`orient3d_sos`, `orient2d_sos`) against a symbolic expansion of the perturbed determinant as
//!   a polynomial in `eps` (and in 2D also against a literal `eps = 2^-60`), plus structural
//!   properties and Delaunay tilings of co-spherical lattices.
//! * **Input validation** of `check_coord` / `check_point3` / `check_point2`.
//! * A **cross-check** against the independent `geogram_predicates` crate.

use std::collections::BTreeMap;

use geom_predicates::{
    check_coord, check_point2, check_point3, incircle, incircle_sos, insphere, insphere_sos,
    orient2d, orient2d_sos, orient3d, orient3d_approx, orient3d_sos, InputError, Sign,
    MAX_ALLOWED_VALUE, MIN_ALLOWED_VALUE,
};
use glam::{DVec2, DVec3};
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{Float, One, Signed, Zero};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;

// ------------------------------------------------------------------------------------------------
// Small helpers
// ------------------------------------------------------------------------------------------------

fn v2(p: &[f64]) -> DVec2 {
    DVec2::new(p[0], p[1])
}
fn v3(p: &[f64]) -> DVec3 {
    DVec3::new(p[0], p[1], p[2])
}
fn arr2<const N: usize>(p: &[Vec<f64>]) -> [DVec2; N] {
    std::array::from_fn(|i| v2(&p[i]))
}
fn arr3<const N: usize>(p: &[Vec<f64>]) -> [DVec3; N] {
    std::array::from_fn(|i| v3(&p[i]))
}
fn admissible(p: &[Vec<f64>]) -> bool {
    p.iter().flatten().all(|&x| check_coord(x).is_ok())
}

/// All permutations of `0..n`, each with its parity (`true` = odd).
fn permutations(n: usize) -> Vec<(Vec<usize>, bool)> {
    fn rec(cur: &mut Vec<usize>, n: usize, out: &mut Vec<Vec<usize>>) {
        if cur.len() == n {
            out.push(cur.clone());
            return;
        }
        for i in 0..n {
            if !cur.contains(&i) {
                cur.push(i);
                rec(cur, n, out);
                cur.pop();
            }
        }
    }
    let mut out = Vec::new();
    rec(&mut Vec::new(), n, &mut out);
    out.into_iter()
        .map(|p| {
            let odd = parity_odd(&p);
            (p, odd)
        })
        .collect()
}

fn parity_odd(p: &[usize]) -> bool {
    let mut inv = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if p[i] > p[j] {
                inv += 1;
            }
        }
    }
    inv % 2 == 1
}

/// Moves `x` by `k` steps along the ordered line of doubles.
fn step_ulps(x: f64, k: i64) -> f64 {
    let to_ord = |x: f64| -> i64 {
        let b = x.to_bits();
        if b >> 63 == 1 {
            -((b & !(1u64 << 63)) as i64)
        } else {
            b as i64
        }
    };
    let o = to_ord(x) + k;
    if o < 0 {
        f64::from_bits((-o) as u64 | (1u64 << 63))
    } else {
        f64::from_bits(o as u64)
    }
}

// ------------------------------------------------------------------------------------------------
// Exact references
// ------------------------------------------------------------------------------------------------

mod exact {
    use super::*;

    /// Writes every value exactly as `n_i * 2^e` over one common exponent `e`.
    pub fn to_ints(xs: &[f64]) -> (Vec<BigInt>, i64) {
        let dec: Vec<(u64, i16, i8)> = xs.iter().map(|&x| Float::integer_decode(x)).collect();
        let e = dec
            .iter()
            .filter(|d| d.0 != 0)
            .map(|d| d.1 as i64)
            .min()
            .unwrap_or(0);
        let ints = dec
            .iter()
            .map(|&(m, ex, s)| {
                if m == 0 {
                    BigInt::zero()
                } else {
                    let v = BigInt::from(m) << ((ex as i64 - e) as usize);
                    if s < 0 {
                        -v
                    } else {
                        v
                    }
                }
            })
            .collect();
        (ints, e)
    }

    pub fn sign(x: &BigInt) -> Sign {
        if x.is_positive() {
            Sign::Positive
        } else if x.is_negative() {
            Sign::Negative
        } else {
            Sign::Zero
        }
    }

    /// Exact sign of a square integer determinant (Bareiss fraction-free elimination).
    pub fn det_sign(mut m: Vec<Vec<BigInt>>) -> Sign {
        let n = m.len();
        let mut negate = false;
        let mut prev = BigInt::one();
        for k in 0..n {
            if m[k][k].is_zero() {
                match (k + 1..n).find(|&i| !m[i][k].is_zero()) {
                    Some(i) => {
                        m.swap(k, i);
                        negate = !negate;
                    }
                    None => return Sign::Zero,
                }
            }
            for i in k + 1..n {
                for j in k + 1..n {
                    let v = (&m[i][j] * &m[k][k] - &m[i][k] * &m[k][j]) / &prev;
                    m[i][j] = v;
                }
            }
            prev = m[k][k].clone();
        }
        let s = sign(&m[n - 1][n - 1]);
        if negate {
            s.reversed()
        } else {
            s
        }
    }

    /// Leibniz expansion (for testing [`det_sign`]).
    pub fn det_leibniz(m: &[Vec<BigInt>]) -> BigInt {
        let n = m.len();
        let mut acc = BigInt::zero();
        for (p, odd) in permutations(n) {
            let mut t = BigInt::one();
            for (r, &c) in p.iter().enumerate() {
                t *= &m[r][c];
            }
            if odd {
                acc -= t;
            } else {
                acc += t;
            }
        }
        acc
    }

    /// Rows `p_i - p_0` (i >= 1) of integer coordinates.
    fn diff_rows(v: &[BigInt], n: usize, d: usize) -> Vec<Vec<BigInt>> {
        (1..n)
            .map(|i| (0..d).map(|j| &v[i * d + j] - &v[j]).collect())
            .collect()
    }

    /// `sign det[b - a, c - a]`.
    pub fn orient2d(p: &[Vec<f64>]) -> Sign {
        let (v, _) = to_ints(&p.concat());
        det_sign(diff_rows(&v, 3, 2))
    }

    /// `sign det[b - a, c - a, d - a]`.
    pub fn orient3d(p: &[Vec<f64>]) -> Sign {
        let (v, _) = to_ints(&p.concat());
        det_sign(diff_rows(&v, 4, 3))
    }

    /// Rows `[p_i, |p_i|^2, 1]` (lifted column in units `2^(2e)`, times `2^shift`).
    fn lifted_rows(v: &[BigInt], n: usize, d: usize, shift: usize) -> Vec<Vec<BigInt>> {
        (0..n)
            .map(|i| {
                let c = &v[i * d..(i + 1) * d];
                let mut row: Vec<BigInt> = c.to_vec();
                let lift: BigInt = c.iter().map(|x| x * x).sum();
                row.push(lift << shift);
                row.push(BigInt::one());
                row
            })
            .collect()
    }

    /// `+ sign det[[p, |p|^2, 1]]`, rows `a, b, c, d`.
    pub fn incircle(p: &[Vec<f64>]) -> Sign {
        let (v, _) = to_ints(&p.concat());
        det_sign(lifted_rows(&v, 4, 2, 0))
    }

    /// `- sign det[[p, |p|^2, 1]]`, rows `a, b, c, d, e`.
    pub fn insphere(p: &[Vec<f64>]) -> Sign {
        let (v, _) = to_ints(&p.concat());
        det_sign(lifted_rows(&v, 5, 3, 0)).reversed()
    }

    /// Sign of `det[[p_i, |p_i|^2 + delta_i, 1]]` (rows in argument order) with
    /// `delta_i = eps^rank_i`, `eps = 2^-eps_log2`, rank 1 for the largest index, 2 for the next...
    pub fn lifted_perturbed(p: &[Vec<f64>], idx: &[u32], eps_log2: i64) -> Sign {
        let n = p.len();
        let d = p[0].len();
        let (v, e) = to_ints(&p.concat());
        // The lifted column is in units of 2^(2e - t); t makes every delta an integer.
        let t = (eps_log2 * n as i64 + 2 * e).max(0);
        let mut rows = lifted_rows(&v, n, d, t as usize);
        for i in 0..n {
            let rank = 1 + idx.iter().filter(|&&j| j > idx[i]).count() as i64;
            let sh = t - eps_log2 * rank - 2 * e;
            assert!(sh >= 0);
            rows[i][d] += BigInt::one() << (sh as usize);
        }
        det_sign(rows)
    }

    /// Polynomial in the formal `eps`: exponent -> coefficient.
    type Poly = BTreeMap<u64, BigInt>;

    fn poly_mul(a: &Poly, b: &Poly) -> Poly {
        let mut out = Poly::new();
        for (ea, ca) in a {
            for (eb, cb) in b {
                *out.entry(ea + eb).or_insert_with(BigInt::zero) += ca * cb;
            }
        }
        out
    }

    /// Edelsbrunner-Mücke: coordinate `j` of the point of rank `r` (ranks by increasing index,
    /// `r = 0` for the smallest) is moved by `eps^(2^(r*d + d-1-j))`. Returns the sign of the
    /// lowest-order non-zero coefficient of `det[p_1 - p_0, ..., p_d - p_0]` as a polynomial in
    /// `eps`, i.e. the sign for all small enough `eps > 0`. (Coordinates are scaled to integers
    /// and the perturbation is not: that multiplies the coefficient of `eps^E` by a positive
    /// factor that depends only on `popcount(E)`, so no sign changes.)
    pub fn orient_em_symbolic(p: &[Vec<f64>], idx: &[u32]) -> Sign {
        let n = p.len();
        let d = n - 1;
        let (v, _) = to_ints(&p.concat());
        let rank = |i: usize| idx.iter().filter(|&&j| j < idx[i]).count() as u64;
        let entry = |i: usize, j: usize| -> Poly {
            let mut q = Poly::new();
            q.insert(0, v[i * d + j].clone());
            q.insert(
                1u64 << (rank(i) * d as u64 + (d - 1 - j) as u64),
                BigInt::one(),
            );
            q
        };
        let m: Vec<Vec<Poly>> = (1..n)
            .map(|i| {
                (0..d)
                    .map(|j| {
                        let mut q = entry(i, j);
                        for (e, c) in entry(0, j) {
                            *q.entry(e).or_insert_with(BigInt::zero) -= c;
                        }
                        q
                    })
                    .collect()
            })
            .collect();
        let mut det = Poly::new();
        for (perm, odd) in permutations(d) {
            let mut t = Poly::new();
            t.insert(0, BigInt::one());
            for (r, &c) in perm.iter().enumerate() {
                t = poly_mul(&t, &m[r][c]);
            }
            for (e, c) in t {
                let slot = det.entry(e).or_insert_with(BigInt::zero);
                if odd {
                    *slot -= c;
                } else {
                    *slot += c;
                }
            }
        }
        det.values()
            .find(|c| !c.is_zero())
            .map(sign)
            .unwrap_or(Sign::Zero)
    }

    /// The same 2D perturbation with a literal `eps = 2^-eps_log2`: sign of `det[b - a, c - a]`.
    pub fn orient2d_em_numeric(p: &[Vec<f64>], idx: &[u32], eps_log2: i64) -> Sign {
        let (v, e) = to_ints(&p.concat());
        // largest perturbation exponent is 2^(2*2 + 1) = 32
        let u = e.min(-eps_log2 * 32);
        let rank = |i: usize| idx.iter().filter(|&&j| j < idx[i]).count() as i64;
        let coord = |i: usize, j: usize| -> BigInt {
            let x = &v[i * 2 + j] << ((e - u) as usize);
            let pe = -eps_log2 * (1i64 << (rank(i) * 2 + 1 - j as i64)) - u;
            x + (BigInt::one() << (pe as usize))
        };
        let rows = (1..3)
            .map(|i| (0..2).map(|j| coord(i, j) - coord(0, j)).collect())
            .collect();
        det_sign(rows)
    }
}

// ------------------------------------------------------------------------------------------------
// Naive floating-point evaluations (what the exact stage exists to correct)
// ------------------------------------------------------------------------------------------------

mod naive {
    use super::*;

    pub fn orient2d(a: DVec2, b: DVec2, c: DVec2) -> Sign {
        Sign::of((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x))
    }

    pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
        Sign::of(orient3d_approx(a, b, c, d))
    }

    /// Determinant by Gaussian elimination with partial pivoting, in `f64`.
    pub fn det(mut m: Vec<Vec<f64>>) -> f64 {
        let n = m.len();
        let mut det = 1.0;
        for k in 0..n {
            let piv = (k..n)
                .max_by(|&i, &j| m[i][k].abs().total_cmp(&m[j][k].abs()))
                .unwrap();
            if m[piv][k] == 0.0 {
                return 0.0;
            }
            if piv != k {
                m.swap(piv, k);
                det = -det;
            }
            det *= m[k][k];
            for i in k + 1..n {
                let f = m[i][k] / m[k][k];
                for j in k..n {
                    let v = m[i][j] - f * m[k][j];
                    m[i][j] = v;
                }
            }
        }
        det
    }

    /// The textbook formulas, untranslated: `det[[p, 1]]` and `det[[p, |p|^2, 1]]` in `f64`.
    pub fn raw(p: &[Vec<f64>], lifted: bool) -> f64 {
        det(p
            .iter()
            .map(|q| {
                let mut row = q.clone();
                if lifted {
                    row.push(q.iter().map(|x| x * x).sum());
                }
                row.push(1.0);
                row
            })
            .collect())
    }

    /// Shewchuk's `incirclefast` (translated to `d`), our convention.
    pub fn incircle(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Sign {
        let (ad, bd, cd) = (a - d, b - d, c - d);
        let alift = ad.x * ad.x + ad.y * ad.y;
        let blift = bd.x * bd.x + bd.y * bd.y;
        let clift = cd.x * cd.x + cd.y * cd.y;
        let bc = bd.x * cd.y - bd.y * cd.x;
        let ca = cd.x * ad.y - cd.y * ad.x;
        let ab = ad.x * bd.y - ad.y * bd.x;
        Sign::of(alift * bc + blift * ca + clift * ab)
    }

    /// Shewchuk's `inspherefast` (translated to `e`), negated to our convention.
    pub fn insphere(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> Sign {
        let (ae, be, ce, de) = (a - e, b - e, c - e, d - e);
        let ab = ae.x * be.y - be.x * ae.y;
        let bc = be.x * ce.y - ce.x * be.y;
        let cd = ce.x * de.y - de.x * ce.y;
        let da = de.x * ae.y - ae.x * de.y;
        let ac = ae.x * ce.y - ce.x * ae.y;
        let bd = be.x * de.y - de.x * be.y;
        let abc = ae.z * bc - be.z * ac + ce.z * ab;
        let bcd = be.z * cd - ce.z * bd + de.z * bc;
        let cda = ce.z * da + de.z * ac + ae.z * cd;
        let dab = de.z * ab + ae.z * bd + be.z * da;
        let al = ae.length_squared();
        let bl = be.length_squared();
        let cl = ce.length_squared();
        let dl = de.length_squared();
        Sign::of((dl * abc - cl * dab) + (bl * cda - al * bcd)).reversed()
    }
}

// ------------------------------------------------------------------------------------------------
// Input generators
// ------------------------------------------------------------------------------------------------

mod gen {
    use super::*;
    use std::sync::OnceLock;

    /// Integer points with `|p|^2 = r^2`: 3D for r in {3, 5, 7} ((1,2,2), (0,3,4), (2,3,6) and
    /// the axis points, with all permutations and sign flips), 2D for r^2 in {25, 65}.
    pub fn spheres(dim: usize) -> &'static [Vec<Vec<i64>>] {
        static S3: OnceLock<Vec<Vec<Vec<i64>>>> = OnceLock::new();
        static S2: OnceLock<Vec<Vec<Vec<i64>>>> = OnceLock::new();
        if dim == 3 {
            S3.get_or_init(|| {
                [9i64, 25, 49]
                    .iter()
                    .map(|&r2| {
                        let r = (r2 as f64).sqrt() as i64;
                        let mut v = Vec::new();
                        for x in -r..=r {
                            for y in -r..=r {
                                for z in -r..=r {
                                    if x * x + y * y + z * z == r2 {
                                        v.push(vec![x, y, z]);
                                    }
                                }
                            }
                        }
                        v
                    })
                    .collect()
            })
        } else {
            S2.get_or_init(|| {
                [25i64, 65]
                    .iter()
                    .map(|&r2| {
                        let r = (r2 as f64).sqrt() as i64;
                        let mut v = Vec::new();
                        for x in -r..=r {
                            for y in -r..=r {
                                if x * x + y * y == r2 {
                                    v.push(vec![x, y]);
                                }
                            }
                        }
                        v
                    })
                    .collect()
            })
        }
    }

    /// Exactly degenerate integer configurations of `n` points in `dim` dimensions.
    pub fn lattice(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<i64>>> {
        let cospherical = (0..2usize)
            .prop_flat_map(move |s| {
                let pts = &spheres(dim)[s];
                prop::collection::vec(0..pts.len(), n)
                    .prop_map(move |ix| ix.iter().map(|&i| spheres(dim)[s][i].clone()).collect())
            })
            .boxed();
        // base + sum_l t_l * u_l with k directions: hyperplane (k = dim-1), line (k = 1),
        // a single repeated point (k = 0)
        let flat = move |k: usize| {
            (
                prop::collection::vec(-5i64..=5, dim),
                prop::collection::vec(prop::collection::vec(-3i64..=3, dim), k),
                prop::collection::vec(prop::collection::vec(-4i64..=4, k), n),
            )
                .prop_map(move |(base, dirs, ts)| {
                    ts.iter()
                        .map(|t| {
                            (0..dim)
                                .map(|j| base[j] + (0..k).map(|l| t[l] * dirs[l][j]).sum::<i64>())
                                .collect()
                        })
                        .collect()
                })
                .boxed()
        };
        let tiny = prop::collection::vec(prop::collection::vec(-1i64..=1, dim), n).boxed();
        prop_oneof![
            3 => cospherical,
            3 => flat(dim - 1),
            2 => flat(1),
            1 => flat(0),
            2 => tiny,
        ]
        .boxed()
    }

    /// Where a lattice configuration is put.
    #[derive(Clone, Debug)]
    pub enum Place {
        /// `p + t` (exact)
        Shift(Vec<i64>),
        /// `(p + t) * 2^s` (exact, `s` over the whole admissible range)
        Dyadic(i32, Vec<i64>),
        /// `p + offset` with a large offset (exact: the offsets leave room for small integers)
        Offset(f64),
        /// `p * f + c` with a non-dyadic `f` (rounded: nearly degenerate, full mantissas)
        Scale(f64, Vec<f64>),
    }

    pub fn place(dim: usize, exact_small: bool) -> BoxedStrategy<Place> {
        let shift = prop::collection::vec(-8i64..=8, dim);
        if exact_small {
            return prop_oneof![
                shift.clone().prop_map(Place::Shift),
                (-3i32..=3, shift).prop_map(|(s, t)| Place::Dyadic(s, t)),
            ]
            .boxed();
        }
        prop_oneof![
            2 => shift.clone().prop_map(Place::Shift),
            2 => (-118i32..=108, shift).prop_map(|(s, t)| Place::Dyadic(s, t)),
            2 => prop::sample::select(vec![1e6, 16777216.0, 1e9, -3.3e7, 1e12])
                .prop_map(Place::Offset),
            3 => (
                prop::sample::select(vec![0.1, 1.0 / 3.0, 0.7, 1e-3, 12.3, 3.7e5]),
                prop::collection::vec(-1.0f64..1.0, dim)
            )
                .prop_map(|(f, c)| Place::Scale(f, c)),
        ]
        .boxed()
    }

    pub fn apply(place: &Place, p: &[Vec<i64>]) -> Vec<Vec<f64>> {
        p.iter()
            .map(|q| {
                q.iter()
                    .enumerate()
                    .map(|(j, &x)| match place {
                        Place::Shift(t) => (x + t[j]) as f64,
                        Place::Dyadic(s, t) => (x + t[j]) as f64 * 2f64.powi(*s),
                        Place::Offset(o) => x as f64 + o,
                        Place::Scale(f, c) => x as f64 * f + c[j],
                    })
                    .collect()
            })
            .collect()
    }

    /// A perturbation of one coordinate.
    #[derive(Clone, Debug)]
    pub enum Nudge {
        None,
        /// move by this many ulps
        Ulps(usize, usize, i64),
        /// add this (rounded)
        Add(usize, usize, f64),
    }

    pub fn nudge(n: usize, dim: usize) -> BoxedStrategy<Nudge> {
        prop_oneof![
            1 => Just(Nudge::None),
            3 => (0..n, 0..dim, prop_oneof![-3i64..=-1, 1i64..=3])
                .prop_map(|(i, j, k)| Nudge::Ulps(i, j, k)),
            1 => (0..n, 0..dim, prop::sample::select(vec![1e-15, -1e-15]))
                .prop_map(|(i, j, x)| Nudge::Add(i, j, x)),
        ]
        .boxed()
    }

    pub fn apply_nudge(nu: &Nudge, mut p: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        let (i, j, y) = match *nu {
            Nudge::None => return p,
            Nudge::Ulps(i, j, k) => {
                let x = p[i][j];
                // one ulp of zero is subnormal: use the smallest admissible magnitude instead
                let y = if x == 0.0 {
                    k as f64 * MIN_ALLOWED_VALUE
                } else {
                    step_ulps(x, k)
                };
                (i, j, y)
            }
            Nudge::Add(i, j, d) => (i, j, p[i][j] + d),
        };
        if check_coord(y).is_ok() {
            p[i][j] = y;
        }
        p
    }

    /// Exactly degenerate configurations, placed anywhere, optionally nudged.
    pub fn degenerate(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<f64>>> {
        (lattice(n, dim), place(dim, false), nudge(n, dim))
            .prop_map(|(l, pl, nu)| apply_nudge(&nu, apply(&pl, &l)))
            .boxed()
    }

    fn pts_from(
        n: usize,
        dim: usize,
        c: impl Strategy<Value = f64> + 'static,
    ) -> BoxedStrategy<Vec<Vec<f64>>> {
        prop::collection::vec(prop::collection::vec(c, dim), n).boxed()
    }

    pub fn uniform(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<f64>>> {
        pts_from(n, dim, -1.0f64..=1.0)
    }

    /// `k * 2^-m`, one `m` per configuration.
    pub fn grid(n: usize, dim: usize, kmax: i64, mmax: i32) -> BoxedStrategy<Vec<Vec<f64>>> {
        (
            0..=mmax,
            prop::collection::vec(prop::collection::vec(-kmax..=kmax, dim), n),
        )
            .prop_map(|(m, k)| {
                k.iter()
                    .map(|q| q.iter().map(|&x| x as f64 * 2f64.powi(-m)).collect())
                    .collect()
            })
            .boxed()
    }

    /// Large offset plus a small grid.
    pub fn offset_grid(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<f64>>> {
        (
            prop::sample::select(vec![1e6, -1e6, 16777216.0, 1e9, 3.3e7]),
            0..=24i32,
            prop::collection::vec(prop::collection::vec(-16i64..=16, dim), n),
        )
            .prop_map(|(o, m, k)| {
                k.iter()
                    .map(|q| q.iter().map(|&x| o + x as f64 * 2f64.powi(-m)).collect())
                    .collect()
            })
            .boxed()
    }

    /// Exactly degenerate lattice configurations translated by a large offset, optionally nudged.
    pub fn offset_degenerate(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<f64>>> {
        (
            lattice(n, dim),
            prop::sample::select(vec![1e6, -1e6, 16777216.0, 1e9, -3.3e7, 1e12]),
            nudge(n, dim),
        )
            .prop_map(|(l, o, nu)| apply_nudge(&nu, apply(&Place::Offset(o), &l)))
            .boxed()
    }

    /// Magnitudes over the whole admissible range, zeros and the range's ends included.
    pub fn wide(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<f64>>> {
        let c = prop_oneof![
            1 => Just(0.0),
            8 => (1.0f64..2.0, -120i32..=119, any::<bool>())
                .prop_map(|(m, k, neg)| if neg { -m } else { m } * 2f64.powi(k)),
            1 => prop::sample::select(vec![
                MAX_ALLOWED_VALUE,
                -MAX_ALLOWED_VALUE,
                MIN_ALLOWED_VALUE,
                -MIN_ALLOWED_VALUE,
            ]),
        ];
        pts_from(n, dim, c)
    }

    /// Everything: random, grids, wide magnitudes, large offsets, degenerate and nearly so.
    pub fn points(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<f64>>> {
        prop_oneof![
            2 => uniform(n, dim),
            2 => grid(n, dim, 8, 8),
            1 => wide(n, dim),
            1 => offset_grid(n, dim),
            5 => degenerate(n, dim),
        ]
        .boxed()
    }

    /// Small dyadic inputs, mostly exactly degenerate, for the literal-eps SoS brute force
    /// (coordinates are multiples of 2^-3 of magnitude below 2^5, so eps = 2^-200 is far below
    /// every non-zero coefficient's scale).
    pub fn sos_points(n: usize, dim: usize) -> BoxedStrategy<Vec<Vec<f64>>> {
        prop_oneof![
            2 => grid(n, dim, 2, 2),
            5 => (lattice(n, dim), place(dim, true)).prop_map(|(l, pl)| apply(&pl, &l)),
        ]
        .boxed()
    }

    /// `n` pairwise distinct indices in random order.
    pub fn indices(n: usize) -> BoxedStrategy<Vec<u32>> {
        prop_oneof![
            // arbitrary u32 (a collision is astronomically rare and only costs a retry)
            prop::collection::btree_set(any::<u32>(), n)
                .prop_map(|s| s.into_iter().collect::<Vec<_>>())
                .prop_shuffle(),
            // a random choice from 0..8 (no rejections)
            Just((0u32..8).collect::<Vec<_>>())
                .prop_shuffle()
                .prop_map(move |v| v[..n].to_vec()),
        ]
        .boxed()
    }
}

fn cfg(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // failures are reported with their shrunk input; no regression files are written
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

// ------------------------------------------------------------------------------------------------
// 0. The reference itself
// ------------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(cfg(2000))]

    /// The integer scaling is exact: `n_i * 2^e == BigRational::from_float(x_i)`.
    #[test]
    fn to_ints_agrees_with_bigrational(p in gen::points(3, 3)) {
        let xs = p.concat();
        let (ints, e) = exact::to_ints(&xs);
        let two = BigRational::from_integer(BigInt::from(2));
        let scale = two.pow(e as i32);
        for (x, n) in xs.iter().zip(&ints) {
            let r = BigRational::from_float(*x).unwrap();
            prop_assert_eq!(r, BigRational::from_integer(n.clone()) * &scale);
        }
    }

    /// Bareiss elimination gives the sign of the Leibniz expansion.
    #[test]
    fn bareiss_agrees_with_leibniz(n in 1usize..=5, seed in prop::collection::vec(-3i64..=3, 25)) {
        let m: Vec<Vec<BigInt>> = (0..n)
            .map(|i| (0..n).map(|j| BigInt::from(seed[i * 5 + j])).collect())
            .collect();
        prop_assert_eq!(exact::det_sign(m.clone()), exact::sign(&exact::det_leibniz(&m)));
    }
}

// ------------------------------------------------------------------------------------------------
// 1. Exact signs against the rational reference
// ------------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(cfg(4000))]

    #[test]
    fn orient2d_matches_reference(p in gen::points(3, 2)) {
        prop_assert!(admissible(&p));
        let [a, b, c] = arr2::<3>(&p);
        prop_assert_eq!(orient2d(a, b, c), exact::orient2d(&p));
    }

    #[test]
    fn orient3d_matches_reference(p in gen::points(4, 3)) {
        prop_assert!(admissible(&p));
        let [a, b, c, d] = arr3::<4>(&p);
        prop_assert_eq!(orient3d(a, b, c, d), exact::orient3d(&p));
    }

    #[test]
    fn incircle_matches_reference(p in gen::points(4, 2)) {
        prop_assert!(admissible(&p));
        let [a, b, c, d] = arr2::<4>(&p);
        prop_assert_eq!(incircle(a, b, c, d), exact::incircle(&p));
    }

    #[test]
    fn insphere_matches_reference(p in gen::points(5, 3)) {
        prop_assert!(admissible(&p));
        let [a, b, c, d, e] = arr3::<5>(&p);
        prop_assert_eq!(insphere(a, b, c, d, e), exact::insphere(&p));
    }
}

#[test]
fn conventions_of_the_reference() {
    // the reference encodes the documented conventions literally; pin them on textbook inputs
    let p3 = |v: &[[f64; 3]]| v.iter().map(|q| q.to_vec()).collect::<Vec<_>>();
    let tet = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
    assert_eq!(exact::orient3d(&p3(&tet)), Sign::Positive);
    let mut inside = tet.to_vec();
    inside.push([0.25, 0.25, 0.25]);
    assert_eq!(exact::insphere(&p3(&inside)), Sign::Positive);
    let tri = vec![vec![0., 0.], vec![1., 0.], vec![0., 1.]];
    assert_eq!(exact::orient2d(&tri), Sign::Positive);
    let mut c = tri.clone();
    c.push(vec![0.25, 0.25]);
    assert_eq!(exact::incircle(&c), Sign::Positive);
}

/// A naive `f64` evaluation gets the sign wrong on nearly degenerate inputs and on large offsets
/// (so the exact stage is what makes the predicates pass), while ours matches the reference on
/// every input.
#[test]
fn naive_f64_fails_where_exact_stage_is_needed() {
    let mut runner = TestRunner::deterministic();
    let mut sample = |s: &BoxedStrategy<Vec<Vec<f64>>>| s.new_tree(&mut runner).unwrap().current();
    let n = 3000;
    let mut wrong = [0usize; 4];
    // nearly degenerate inputs with full mantissas: the naive formulas suffer rounding
    let hard = |n, dim| {
        (
            gen::lattice(n, dim),
            gen::place(dim, false),
            gen::nudge(n, dim),
        )
            .prop_map(move |(l, pl, nu)| {
                let pl = match pl {
                    gen::Place::Scale(..) => pl,
                    _ => gen::Place::Scale(0.1, vec![0.3; dim]),
                };
                gen::apply_nudge(&nu, gen::apply(&pl, &l))
            })
            .boxed()
    };
    let (h2_3, h3_4, h2_4, h3_5) = (hard(3, 2), hard(4, 3), hard(4, 2), hard(5, 3));
    for _ in 0..n {
        let p = sample(&h2_3);
        let [a, b, c] = arr2::<3>(&p);
        let r = exact::orient2d(&p);
        assert_eq!(orient2d(a, b, c), r, "{p:?}");
        wrong[0] += (naive::orient2d(a, b, c) != r) as usize;

        let p = sample(&h3_4);
        let [a, b, c, d] = arr3::<4>(&p);
        let r = exact::orient3d(&p);
        assert_eq!(orient3d(a, b, c, d), r, "{p:?}");
        wrong[1] += (naive::orient3d(a, b, c, d) != r) as usize;

        let p = sample(&h2_4);
        let [a, b, c, d] = arr2::<4>(&p);
        let r = exact::incircle(&p);
        assert_eq!(incircle(a, b, c, d), r, "{p:?}");
        wrong[2] += (naive::incircle(a, b, c, d) != r) as usize;

        let p = sample(&h3_5);
        let [a, b, c, d, e] = arr3::<5>(&p);
        let r = exact::insphere(&p);
        assert_eq!(insphere(a, b, c, d, e), r, "{p:?}");
        wrong[3] += (naive::insphere(a, b, c, d, e) != r) as usize;
    }
    eprintln!("naive f64 wrong signs out of {n}: orient2d/orient3d/incircle/insphere = {wrong:?}");
    for (name, w) in ["orient2d", "orient3d", "incircle", "insphere"]
        .iter()
        .zip(wrong)
    {
        assert!(
            w > 0,
            "naive {name} never failed: the test inputs are too easy"
        );
    }
    // Large offsets (1e6 .. 1e12 plus small grids / lattice configurations, possibly nudged):
    // the translated formulas above lose little there (the differences are exact), but the
    // untranslated textbook determinants det[[p, 1]] / det[[p, |p|^2, 1]] cancel catastrophically.
    let mut raw_wrong = [0usize; 4];
    let mut translated_wrong = [0usize; 4];
    let (o3, o2) = (
        prop_oneof![gen::offset_grid(5, 3), gen::offset_degenerate(5, 3)].boxed(),
        prop_oneof![gen::offset_grid(4, 2), gen::offset_degenerate(4, 2)].boxed(),
    );
    for _ in 0..n {
        let p = sample(&o3);
        let p2 = sample(&o2);
        let (p3_4, p2_3) = (&p[..4], &p2[..3]);
        let refs = [
            exact::orient2d(p2_3),
            exact::orient3d(p3_4),
            exact::incircle(&p2),
            exact::insphere(&p),
        ];
        let [a, b, c, d, e] = arr3::<5>(&p);
        let [a2, b2, c2, d2] = arr2::<4>(&p2);
        let ours = [
            orient2d(a2, b2, c2),
            orient3d(a, b, c, d),
            incircle(a2, b2, c2, d2),
            insphere(a, b, c, d, e),
        ];
        assert_eq!(ours, refs, "{p:?} {p2:?}");
        // orient3d = -det[[p, 1]] and insphere = -det[[p, |p|^2, 1]] (see src/sos.rs)
        let raw = [
            Sign::of(naive::raw(p2_3, false)),
            Sign::of(naive::raw(p3_4, false)).reversed(),
            Sign::of(naive::raw(&p2, true)),
            Sign::of(naive::raw(&p, true)).reversed(),
        ];
        let translated = [
            naive::orient2d(a2, b2, c2),
            naive::orient3d(a, b, c, d),
            naive::incircle(a2, b2, c2, d2),
            naive::insphere(a, b, c, d, e),
        ];
        for k in 0..4 {
            raw_wrong[k] += (raw[k] != refs[k]) as usize;
            translated_wrong[k] += (translated[k] != refs[k]) as usize;
        }
    }
    eprintln!(
        "large offsets, wrong signs out of {n}: untranslated f64 {raw_wrong:?}, translated f64 {translated_wrong:?}"
    );
    for (name, w) in ["orient2d", "orient3d", "incircle", "insphere"]
        .iter()
        .zip(raw_wrong)
    {
        assert!(
            w > 0,
            "untranslated naive {name} never failed on large offsets"
        );
    }
    // and on easy random input the naive formulas do agree (they encode the same convention)
    let easy = |n, dim| gen::uniform(n, dim);
    let (e2_3, e3_4, e2_4, e3_5) = (easy(3, 2), easy(4, 3), easy(4, 2), easy(5, 3));
    for _ in 0..200 {
        let p = sample(&e2_3);
        let [a, b, c] = arr2::<3>(&p);
        assert_eq!(naive::orient2d(a, b, c), exact::orient2d(&p));
        let p = sample(&e3_4);
        let [a, b, c, d] = arr3::<4>(&p);
        assert_eq!(naive::orient3d(a, b, c, d), exact::orient3d(&p));
        let p = sample(&e2_4);
        let [a, b, c, d] = arr2::<4>(&p);
        assert_eq!(naive::incircle(a, b, c, d), exact::incircle(&p));
        let p = sample(&e3_5);
        let [a, b, c, d, e] = arr3::<5>(&p);
        assert_eq!(naive::insphere(a, b, c, d, e), exact::insphere(&p));
        assert_eq!(
            Sign::of(naive::raw(&p, true)).reversed(),
            exact::insphere(&p)
        );
        let p2: Vec<Vec<f64>> = p[..4].iter().map(|v| v[..2].to_vec()).collect();
        assert_eq!(Sign::of(naive::raw(&p2, true)), exact::incircle(&p2));
        assert_eq!(
            Sign::of(naive::raw(&p[..4], false)).reversed(),
            exact::orient3d(&p[..4])
        );
        assert_eq!(
            Sign::of(naive::raw(&p2[..3], false)),
            exact::orient2d(&p2[..3])
        );
    }
}

/// The classic example of Kettner et al. ("Classroom examples of robustness problems"):
/// orient2d of (0.5 + x*u, 0.5 + y*u), (12, 12), (24, 24) on a 256 x 256 grid of ulps u = 2^-53.
#[test]
fn kettner_orient2d_grid() {
    let u = 2f64.powi(-53);
    let (q, r) = (DVec2::new(12.0, 12.0), DVec2::new(24.0, 24.0));
    let mut naive_wrong = 0;
    for i in 0..256 {
        for j in 0..256 {
            let p = DVec2::new(0.5 + i as f64 * u, 0.5 + j as f64 * u);
            let pts = vec![
                p.to_array().to_vec(),
                q.to_array().to_vec(),
                r.to_array().to_vec(),
            ];
            let want = exact::orient2d(&pts);
            assert_eq!(orient2d(p, q, r), want, "{p:?}");
            naive_wrong += (naive::orient2d(p, q, r) != want) as usize;
        }
    }
    assert!(
        naive_wrong > 1000,
        "naive orient2d wrong on only {naive_wrong} of 65536"
    );
}

// ------------------------------------------------------------------------------------------------
// 2. Simulation of Simplicity
// ------------------------------------------------------------------------------------------------

/// `eps = 2^-200` for the literal lifted perturbation.
const LIFT_EPS_LOG2: i64 = 200;

proptest! {
    #![proptest_config(cfg(3000))]

    /// insphere_sos = sign of `-det[[p_i, |p_i|^2 + eps^rank_i, 1]]`, rank 1 for the largest index.
    #[test]
    fn insphere_sos_matches_lifted_bruteforce(p in gen::sos_points(5, 3), idx in gen::indices(5)) {
        let want = exact::lifted_perturbed(&p, &idx, LIFT_EPS_LOG2).reversed();
        let got = insphere_sos(arr3::<5>(&p), idx.clone().try_into().unwrap());
        prop_assert_eq!(got, want);
    }

    /// incircle_sos = sign of `+det[[p_i, |p_i|^2 + eps^rank_i, 1]]`.
    #[test]
    fn incircle_sos_matches_lifted_bruteforce(p in gen::sos_points(4, 2), idx in gen::indices(4)) {
        let want = exact::lifted_perturbed(&p, &idx, LIFT_EPS_LOG2);
        let got = incircle_sos(arr2::<4>(&p), idx.clone().try_into().unwrap());
        prop_assert_eq!(got, want);
    }

    /// orient3d_sos = symbolic Edelsbrunner-Mücke sign; never zero; refines orient3d.
    #[test]
    fn orient3d_sos_matches_symbolic(p in gen::points(4, 3), idx in gen::indices(4)) {
        let pts = arr3::<4>(&p);
        let ix: [u32; 4] = idx.clone().try_into().unwrap();
        let got = orient3d_sos(pts, ix);
        prop_assert_ne!(got, Sign::Zero);
        let exact_sign = orient3d(pts[0], pts[1], pts[2], pts[3]);
        if !exact_sign.is_zero() {
            prop_assert_eq!(got, exact_sign);
        }
        prop_assert_eq!(got, exact::orient_em_symbolic(&p, &idx));
    }

    /// orient2d_sos = symbolic sign = literal eps = 2^-60 sign (small inputs); never zero.
    #[test]
    fn orient2d_sos_matches_symbolic_and_numeric(p in gen::points(3, 2), q in gen::sos_points(3, 2), idx in gen::indices(3)) {
        let ix: [u32; 3] = idx.clone().try_into().unwrap();
        for (pts, numeric) in [(&p, false), (&q, true)] {
            let a = arr2::<3>(pts);
            let got = orient2d_sos(a, ix);
            prop_assert_ne!(got, Sign::Zero);
            let exact_sign = orient2d(a[0], a[1], a[2]);
            if !exact_sign.is_zero() {
                prop_assert_eq!(got, exact_sign);
            }
            let sym = exact::orient_em_symbolic(pts, &idx);
            prop_assert_eq!(got, sym);
            if numeric {
                prop_assert_eq!(got, exact::orient2d_em_numeric(pts, &idx, 60));
            }
        }
    }

    /// insphere_sos refines insphere, and is never zero when abcd is a proper tetrahedron.
    #[test]
    fn insphere_sos_refines_and_decides(p in gen::points(5, 3), idx in gen::indices(5)) {
        let a = arr3::<5>(&p);
        let ix: [u32; 5] = idx.clone().try_into().unwrap();
        let got = insphere_sos(a, ix);
        let s = insphere(a[0], a[1], a[2], a[3], a[4]);
        if !s.is_zero() {
            prop_assert_eq!(got, s);
        }
        if !orient3d(a[0], a[1], a[2], a[3]).is_zero() {
            prop_assert_ne!(got, Sign::Zero);
        }
    }

    /// incircle_sos refines incircle, and is never zero when abc is a proper triangle.
    #[test]
    fn incircle_sos_refines_and_decides(p in gen::points(4, 2), idx in gen::indices(4)) {
        let a = arr2::<4>(&p);
        let ix: [u32; 4] = idx.clone().try_into().unwrap();
        let got = incircle_sos(a, ix);
        let s = incircle(a[0], a[1], a[2], a[3]);
        if !s.is_zero() {
            prop_assert_eq!(got, s);
        }
        if !orient2d(a[0], a[1], a[2]).is_zero() {
            prop_assert_ne!(got, Sign::Zero);
        }
    }

    /// Permuting (point, index) pairs together multiplies every SoS answer by the permutation's
    /// sign: even permutations leave it unchanged, odd ones (e.g. one swap) flip it.
    #[test]
    fn sos_answers_follow_permutation_parity(
        p3 in gen::sos_points(5, 3),
        p2 in gen::sos_points(4, 2),
        idx in gen::indices(5),
        perm5 in Just((0..5usize).collect::<Vec<_>>()).prop_shuffle(),
        perm4 in Just((0..4usize).collect::<Vec<_>>()).prop_shuffle(),
        perm3 in Just((0..3usize).collect::<Vec<_>>()).prop_shuffle(),
    ) {
        let flip = |s: Sign, odd: bool| if odd { s.reversed() } else { s };
        // insphere_sos, all five and the first four
        let a = arr3::<5>(&p3);
        let ix: [u32; 5] = idx.clone().try_into().unwrap();
        let s = insphere_sos(a, ix);
        let pa: [DVec3; 5] = std::array::from_fn(|i| a[perm5[i]]);
        let pi: [u32; 5] = std::array::from_fn(|i| ix[perm5[i]]);
        prop_assert_eq!(insphere_sos(pa, pi), flip(s, parity_odd(&perm5)));
        let mut q4 = perm4.clone();
        q4.push(4);
        let pa: [DVec3; 5] = std::array::from_fn(|i| a[q4[i]]);
        let pi: [u32; 5] = std::array::from_fn(|i| ix[q4[i]]);
        prop_assert_eq!(insphere_sos(pa, pi), flip(s, parity_odd(&perm4)));
        // orient3d_sos on the first four
        let t: [DVec3; 4] = std::array::from_fn(|i| a[i]);
        let ti: [u32; 4] = std::array::from_fn(|i| ix[i]);
        let o = orient3d_sos(t, ti);
        let pt: [DVec3; 4] = std::array::from_fn(|i| t[perm4[i]]);
        let pti: [u32; 4] = std::array::from_fn(|i| ti[perm4[i]]);
        prop_assert_eq!(orient3d_sos(pt, pti), flip(o, parity_odd(&perm4)));
        // incircle_sos and orient2d_sos
        let b = arr2::<4>(&p2);
        let bi: [u32; 4] = std::array::from_fn(|i| ix[i]);
        let c = incircle_sos(b, bi);
        let pb: [DVec2; 4] = std::array::from_fn(|i| b[perm4[i]]);
        let pbi: [u32; 4] = std::array::from_fn(|i| bi[perm4[i]]);
        prop_assert_eq!(incircle_sos(pb, pbi), flip(c, parity_odd(&perm4)));
        let tr: [DVec2; 3] = std::array::from_fn(|i| b[i]);
        let tri: [u32; 3] = std::array::from_fn(|i| ix[i]);
        let o2 = orient2d_sos(tr, tri);
        let ptr: [DVec2; 3] = std::array::from_fn(|i| tr[perm3[i]]);
        let ptri: [u32; 3] = std::array::from_fn(|i| tri[perm3[i]]);
        prop_assert_eq!(orient2d_sos(ptr, ptri), flip(o2, parity_odd(&perm3)));
    }

    /// Only the order of the indices matters (a strictly increasing relabelling changes nothing).
    #[test]
    fn sos_depends_only_on_index_order(
        p3 in gen::sos_points(5, 3),
        p2 in gen::sos_points(4, 2),
        idx in prop::collection::btree_set(0u32..1000, 5)
            .prop_map(|s| s.into_iter().collect::<Vec<_>>())
            .prop_shuffle(),
        mul in 1u32..1000,
        add in 0u32..1000,
    ) {
        let ix: [u32; 5] = idx.clone().try_into().unwrap();
        let jx: [u32; 5] = ix.map(|i| i * mul + add);
        let a = arr3::<5>(&p3);
        prop_assert_eq!(insphere_sos(a, ix), insphere_sos(a, jx));
        let t: [DVec3; 4] = std::array::from_fn(|i| a[i]);
        let (ti, tj): ([u32; 4], [u32; 4]) = (std::array::from_fn(|i| ix[i]), std::array::from_fn(|i| jx[i]));
        prop_assert_eq!(orient3d_sos(t, ti), orient3d_sos(t, tj));
        let b = arr2::<4>(&p2);
        prop_assert_eq!(incircle_sos(b, ti), incircle_sos(b, tj));
        let tr: [DVec2; 3] = std::array::from_fn(|i| b[i]);
        let (ri, rj): ([u32; 3], [u32; 3]) = (std::array::from_fn(|i| ix[i]), std::array::from_fn(|i| jx[i]));
        prop_assert_eq!(orient2d_sos(tr, ri), orient2d_sos(tr, rj));
    }
}

fn cube_corners(scale: f64) -> Vec<DVec3> {
    (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * scale)
        .collect()
}

/// Every (tetrahedron, fifth point) of the cube's corners: exactly co-spherical (insphere = 0),
/// decided by SoS, and equal to the literal lifted perturbation, for several index labellings.
#[test]
fn cube_corners_cospherical_decided_and_match_bruteforce() {
    let c = cube_corners(1.0);
    let labellings: [[u32; 8]; 3] = [
        [0, 1, 2, 3, 4, 5, 6, 7],
        [7, 6, 5, 4, 3, 2, 1, 0],
        [3, 70, 12, 5, 40, 1, 9, 22],
    ];
    let mut decided = 0;
    for lab in labellings {
        for t in combinations(8, 4) {
            let o = orient3d(c[t[0]], c[t[1]], c[t[2]], c[t[3]]);
            if o.is_zero() {
                continue;
            }
            for e in (0..8).filter(|e| !t.contains(e)) {
                let ids = [t[0], t[1], t[2], t[3], e];
                let p: [DVec3; 5] = ids.map(|i| c[i]);
                let ix: [u32; 5] = ids.map(|i| lab[i]);
                assert_eq!(insphere(p[0], p[1], p[2], p[3], p[4]), Sign::Zero);
                let s = insphere_sos(p, ix);
                assert_ne!(s, Sign::Zero);
                let rows: Vec<Vec<f64>> = p.iter().map(|q| q.to_array().to_vec()).collect();
                assert_eq!(
                    s,
                    exact::lifted_perturbed(&rows, &ix, LIFT_EPS_LOG2).reversed()
                );
                decided += 1;
            }
        }
    }
    assert!(decided > 0);
}

fn combinations(n: usize, k: usize) -> Vec<Vec<usize>> {
    fn rec(start: usize, n: usize, k: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for i in start..n {
            cur.push(i);
            rec(i + 1, n, k, cur, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    rec(0, n, k, &mut Vec::new(), &mut out);
    out
}

/// Six times the total volume of the tetrahedra that are empty for `insphere_sos` (every other
/// point strictly outside). With a consistent perturbation these are the cells of the Delaunay
/// triangulation of the perturbed points, which tile the convex hull.
fn sos_delaunay_volume6(p: &[DVec3], lab: &[u32]) -> (f64, usize) {
    let mut vol = 0.0;
    let mut cells = 0;
    for t in combinations(p.len(), 4) {
        let mut t = [t[0], t[1], t[2], t[3]];
        let o = orient3d(p[t[0]], p[t[1]], p[t[2]], p[t[3]]);
        if o.is_zero() {
            continue;
        }
        if o.is_negative() {
            t.swap(0, 1);
        }
        let empty = (0..p.len()).filter(|q| !t.contains(q)).all(|q| {
            let s = insphere_sos(
                [p[t[0]], p[t[1]], p[t[2]], p[t[3]], p[q]],
                [lab[t[0]], lab[t[1]], lab[t[2]], lab[t[3]], lab[q]],
            );
            assert_ne!(s, Sign::Zero);
            s.is_negative()
        });
        if empty {
            // small dyadic coordinates: exact in f64
            vol += orient3d_approx(p[t[0]], p[t[1]], p[t[2]], p[t[3]]);
            cells += 1;
        }
    }
    (vol, cells)
}

fn labellings(n: usize) -> Vec<Vec<u32>> {
    let id: Vec<u32> = (0..n as u32).collect();
    let rev: Vec<u32> = id.iter().rev().copied().collect();
    // a fixed pseudo-random labelling
    let mut mixed = id.clone();
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    for i in (1..n).rev() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        mixed.swap(i, (s % (i as u64 + 1)) as usize);
    }
    vec![id, rev, mixed]
}

/// Co-spherical lattice configurations (cube corners, a 3x3x3 grid, BCC patches) are decided
/// consistently: the SoS-empty tetrahedra tile the convex hull, for every labelling.
#[test]
fn sos_delaunay_tiles_cospherical_lattices() {
    let cube = cube_corners(1.0);
    let mut grid3 = Vec::new();
    for x in 0..3 {
        for y in 0..3 {
            for z in 0..3 {
                grid3.push(DVec3::new(x as f64, y as f64, z as f64));
            }
        }
    }
    // body-centred cubic: the unit cube's corners and its centre
    let mut bcc1 = cube.clone();
    bcc1.push(DVec3::splat(0.5));
    // BCC patch: the 3x3x3 grid and the 8 cell centres
    let mut bcc2 = grid3.clone();
    for x in 0..2 {
        for y in 0..2 {
            for z in 0..2 {
                bcc2.push(DVec3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5));
            }
        }
    }
    for (name, pts, hull_vol) in [
        ("cube corners", &cube, 1.0),
        ("3x3x3 grid", &grid3, 8.0),
        ("BCC cell", &bcc1, 1.0),
        ("BCC patch", &bcc2, 8.0),
    ] {
        for lab in labellings(pts.len()) {
            let (v6, cells) = sos_delaunay_volume6(pts, &lab);
            assert_eq!(v6, 6.0 * hull_vol, "{name}, labels {lab:?}: {cells} cells");
        }
    }
    // without SoS the co-spherical cube has no strictly empty tetrahedron at all
    let mut strict = 0;
    for t in combinations(8, 4) {
        if orient3d(cube[t[0]], cube[t[1]], cube[t[2]], cube[t[3]]).is_zero() {
            continue;
        }
        if (0..8).filter(|q| !t.contains(q)).all(|q| {
            insphere(cube[t[0]], cube[t[1]], cube[t[2]], cube[t[3]], cube[q]).is_negative()
        }) {
            strict += 1;
        }
    }
    assert_eq!(strict, 0);
}

/// The 2D analogue: SoS-empty triangles of a 4x4 grid and of the 12 lattice points on the
/// circle x^2 + y^2 = 25 (plus its centre) tile their convex hulls.
#[test]
fn sos_delaunay_tiles_cocircular_lattices() {
    let mut grid = Vec::new();
    for x in 0..4 {
        for y in 0..4 {
            grid.push(DVec2::new(x as f64, y as f64));
        }
    }
    let mut circle: Vec<DVec2> = gen::spheres(2)[0]
        .iter()
        .map(|q| DVec2::new(q[0] as f64, q[1] as f64))
        .collect();
    circle.sort_by(|a, b| a.y.atan2(a.x).total_cmp(&b.y.atan2(b.x)));
    // twice the area of the convex 12-gon (shoelace)
    let area2: f64 = (0..circle.len())
        .map(|i| circle[i].perp_dot(circle[(i + 1) % circle.len()]))
        .sum();
    circle.push(DVec2::ZERO);
    for (name, pts, hull_area2) in [("4x4 grid", &grid, 18.0), ("circle r=5", &circle, area2)] {
        for lab in labellings(pts.len()) {
            let mut a2 = 0.0;
            for t in combinations(pts.len(), 3) {
                let mut t = [t[0], t[1], t[2]];
                let o = orient2d(pts[t[0]], pts[t[1]], pts[t[2]]);
                if o.is_zero() {
                    continue;
                }
                if o.is_negative() {
                    t.swap(0, 1);
                }
                let empty = (0..pts.len()).filter(|q| !t.contains(q)).all(|q| {
                    let s = incircle_sos(
                        [pts[t[0]], pts[t[1]], pts[t[2]], pts[q]],
                        [lab[t[0]], lab[t[1]], lab[t[2]], lab[q]],
                    );
                    assert_ne!(s, Sign::Zero);
                    s.is_negative()
                });
                if empty {
                    a2 += (pts[t[1]] - pts[t[0]]).perp_dot(pts[t[2]] - pts[t[0]]);
                }
            }
            assert_eq!(a2, hull_area2, "{name}, labels {lab:?}");
        }
    }
}

#[test]
fn sos_fully_degenerate_inputs() {
    // all points equal: orient SoS still decides, and a swap of (point, index) flips it
    let p = DVec3::new(0.25, -3.0, 1e6);
    for ix in [[0u32, 1, 2, 3], [3, 1, 2, 0], [9, 4, 100, 7]] {
        let s = orient3d_sos([p; 4], ix);
        assert_ne!(s, Sign::Zero);
        assert_eq!(
            orient3d_sos([p; 4], [ix[1], ix[0], ix[2], ix[3]]),
            s.reversed()
        );
        let rows = vec![p.to_array().to_vec(); 4];
        assert_eq!(s, exact::orient_em_symbolic(&rows, &ix));
    }
    // five coplanar points: the lifted scheme cannot decide (documented), both agree on zero
    let q: [DVec3; 5] = [
        DVec3::new(0., 0., 0.),
        DVec3::new(1., 0., 0.),
        DVec3::new(0., 1., 0.),
        DVec3::new(1., 1., 0.),
        DVec3::new(2., 5., 0.),
    ];
    assert_eq!(insphere_sos(q, [0, 1, 2, 3, 4]), Sign::Zero);
    let rows: Vec<Vec<f64>> = q.iter().map(|v| v.to_array().to_vec()).collect();
    assert_eq!(
        exact::lifted_perturbed(&rows, &[0, 1, 2, 3, 4], LIFT_EPS_LOG2),
        Sign::Zero
    );
    // documented: the largest index, co-spherical with a positive tetrahedron, is outside
    let c = cube_corners(1.0);
    assert_eq!(
        insphere_sos([c[0], c[1], c[2], c[4], c[7]], [0, 1, 2, 4, 7]),
        Sign::Negative
    );
    // ... and the smallest index inside
    assert_eq!(
        insphere_sos([c[0], c[1], c[2], c[4], c[7]], [1, 2, 3, 4, 0]),
        Sign::Positive
    );
}

// ------------------------------------------------------------------------------------------------
// 3. Input validation
// ------------------------------------------------------------------------------------------------

fn expected_check(x: f64) -> Result<(), InputError> {
    if x.is_nan() {
        Err(InputError::NaN)
    } else if x.is_infinite() {
        Err(InputError::Infinite(x))
    } else if x.abs() > 2f64.powi(120) {
        Err(InputError::TooLarge(x))
    } else if x != 0.0 && x.abs() < 2f64.powi(-120) {
        Err(InputError::TooSmall(x))
    } else {
        Ok(())
    }
}

fn same(a: Result<(), InputError>, b: Result<(), InputError>) -> bool {
    // compare by bits so that the carried values (and -0.0 vs 0.0) count
    match (a, b) {
        (Ok(()), Ok(())) => true,
        (Err(InputError::NaN), Err(InputError::NaN)) => true,
        (Err(InputError::Infinite(x)), Err(InputError::Infinite(y)))
        | (Err(InputError::TooLarge(x)), Err(InputError::TooLarge(y)))
        | (Err(InputError::TooSmall(x)), Err(InputError::TooSmall(y))) => {
            x.to_bits() == y.to_bits()
        }
        _ => false,
    }
}

proptest! {
    #![proptest_config(cfg(5000))]

    #[test]
    fn check_coord_classifies_every_double(bits in any::<u64>(), near in -3i64..=3, which in 0usize..4) {
        // arbitrary bit patterns, and values within a few ulps of the four range ends
        let ends = [MAX_ALLOWED_VALUE, -MAX_ALLOWED_VALUE, MIN_ALLOWED_VALUE, -MIN_ALLOWED_VALUE];
        for x in [f64::from_bits(bits), step_ulps(ends[which], near)] {
            prop_assert!(same(check_coord(x), expected_check(x)), "{:e}: {:?}", x, check_coord(x));
        }
    }

    #[test]
    fn check_point_reports_first_bad_axis(
        coords in prop::collection::vec(
            prop_oneof![
                4 => -10.0f64..10.0,
                1 => prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e37, -1e-37, 5e-324, 0.0, -0.0]),
            ],
            3,
        )
    ) {
        let first_bad = coords.iter().position(|&x| check_coord(x).is_err());
        let want3 = first_bad.map(|i| (i, check_coord(coords[i]).unwrap_err()));
        let got3 = check_point3(v3(&coords)).err();
        prop_assert_eq!(got3.map(|e| e.0), want3.map(|e| e.0));
        if let (Some(g), Some(w)) = (got3, want3) {
            prop_assert!(same(Err(g.1), Err(w.1)));
        }
        let first_bad2 = coords[..2].iter().position(|&x| check_coord(x).is_err());
        let got2 = check_point2(v2(&coords)).err();
        prop_assert_eq!(got2.map(|e| e.0), first_bad2);
    }
}

#[test]
fn check_coord_edges() {
    let max = MAX_ALLOWED_VALUE;
    let min = MIN_ALLOWED_VALUE;
    assert_eq!(max, 2f64.powi(120));
    assert_eq!(min, 2f64.powi(-120));
    for ok in [
        0.0,
        -0.0,
        max,
        -max,
        min,
        -min,
        step_ulps(max, -1),
        step_ulps(min, 1),
        1.0,
        -1.0,
    ] {
        assert_eq!(check_coord(ok), Ok(()), "{ok:e}");
    }
    for nan in [
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff0_0000_0000_0001),
        f64::from_bits(0xfff8_dead_beef_0000),
    ] {
        assert_eq!(check_coord(nan), Err(InputError::NaN));
    }
    assert_eq!(
        check_coord(f64::INFINITY),
        Err(InputError::Infinite(f64::INFINITY))
    );
    assert_eq!(
        check_coord(f64::NEG_INFINITY),
        Err(InputError::Infinite(f64::NEG_INFINITY))
    );
    for big in [
        step_ulps(max, 1),
        -step_ulps(max, 1),
        1e37,
        f64::MAX,
        f64::MIN,
    ] {
        assert_eq!(check_coord(big), Err(InputError::TooLarge(big)), "{big:e}");
    }
    for small in [
        step_ulps(min, -1),
        -step_ulps(min, -1),
        min / 2.0,
        1e-37,
        f64::MIN_POSITIVE,
        f64::from_bits(1), // smallest subnormal
        -f64::from_bits(1),
    ] {
        assert_eq!(
            check_coord(small),
            Err(InputError::TooSmall(small)),
            "{small:e}"
        );
    }
    // points
    assert_eq!(check_point3(DVec3::new(1.0, -0.0, max)), Ok(()));
    assert_eq!(
        check_point3(DVec3::new(f64::NAN, f64::INFINITY, 0.0)),
        Err((0, InputError::NaN))
    );
    assert_eq!(
        check_point3(DVec3::new(0.0, 1.0, 1e-300)),
        Err((2, InputError::TooSmall(1e-300)))
    );
    assert_eq!(check_point2(DVec2::new(-min, 0.0)), Ok(()));
    assert_eq!(
        check_point2(DVec2::new(1.0, -1e300)),
        Err((1, InputError::TooLarge(-1e300)))
    );
    // messages name the value and the limit
    let msg = check_coord(1e37).unwrap_err().to_string();
    assert!(msg.contains("1e37") && msg.contains("exceeds"), "{msg}");
    let msg = check_coord(-1e-300).unwrap_err().to_string();
    assert!(msg.contains("-1e-300"), "{msg}");
    let e: Box<dyn std::error::Error> = Box::new(InputError::NaN);
    assert_eq!(e.to_string(), "coordinate is NaN");
}

// ------------------------------------------------------------------------------------------------
// 4. Cross-check against geogram_predicates (independent port of Geogram's PCK)
// ------------------------------------------------------------------------------------------------

mod geogram {
    use super::*;
    use geogram_predicates as gp;

    fn s(g: gp::Sign) -> Sign {
        match g {
            gp::Sign::Negative => Sign::Negative,
            gp::Sign::Zero => Sign::Zero,
            gp::Sign::Positive => Sign::Positive,
        }
    }
    fn a2(p: &[f64]) -> [f64; 2] {
        [p[0], p[1]]
    }
    fn a3(p: &[f64]) -> [f64; 3] {
        [p[0], p[1], p[2]]
    }

    /// Cross-check on every input family. geogram's orient_2d / orient_3d use our sign
    /// convention (not `robust`'s). Its in_circle_2d is orientation-independent (= ours times
    /// orient2d(a, b, c)); its in_sphere_3d is compared on positively oriented tetrahedra only
    /// (its contract; on negative ones its filter and exact stage disagree on the convention).
    /// Its side predicates assert on a degenerate simplex, so they are only called on proper
    /// triangles / tetrahedra.
    ///
    /// geogram_predicates 0.4's in-circle / in-sphere *filters* are unsound (the 2D one bounds
    /// the degree-6 value `r` with the degree-4 error bound of its sub-determinant `Delta`): they
    /// return wrong signs on nearly degenerate and wide-range inputs. Where geogram disagrees
    /// with us, the test asserts that the exact reference sides with us; on the well-conditioned
    /// families (uniform, small grids, large offsets) it asserts full agreement.
    #[test]
    fn signs_agree_with_geogram() {
        let mut runner = TestRunner::deterministic();
        // (name, inputs, whether geogram must agree on all of them)
        type Family = (&'static str, BoxedStrategy<Vec<Vec<f64>>>, bool);
        let families: Vec<Family> = vec![
            ("uniform", gen::uniform(5, 3), true),
            ("grid", gen::grid(5, 3, 8, 8), true),
            ("offset grid", gen::offset_grid(5, 3), true),
            ("wide", gen::wide(5, 3), false),
            ("degenerate", gen::degenerate(5, 3), false),
        ];
        for (name, st, must_agree) in families {
            let (mut circle_bad, mut circle_n, mut sphere_bad, mut sphere_n) = (0, 0, 0, 0);
            for _ in 0..1500 {
                let p = st.new_tree(&mut runner).unwrap().current();
                // 2D: the first two coordinates of the first four points
                let p2: Vec<Vec<f64>> = p[..4].iter().map(|v| v[..2].to_vec()).collect();
                let r: Vec<[f64; 2]> = p2.iter().map(|v| a2(v)).collect();
                let [a, b, c, d] = arr2::<4>(&p2);
                let o2 = orient2d(a, b, c);
                assert_eq!(s(gp::orient_2d(&r[0], &r[1], &r[2])), o2, "{p2:?}");
                if !o2.is_zero() {
                    circle_n += 1;
                    let g = s(gp::in_circle_2d(&r[0], &r[1], &r[2], &r[3]));
                    let ours = incircle(a, b, c, d);
                    if g != if o2.is_positive() {
                        ours
                    } else {
                        ours.reversed()
                    } {
                        assert!(!must_agree, "{name}: in_circle_2d {p2:?}");
                        assert_eq!(ours, exact::incircle(&p2));
                        circle_bad += 1;
                    }
                }
                // 3D
                let q: Vec<[f64; 3]> = p.iter().map(|v| a3(v)).collect();
                let [a, b, c, d, e] = arr3::<5>(&p);
                let o3 = orient3d(a, b, c, d);
                assert_eq!(s(gp::orient_3d(&q[0], &q[1], &q[2], &q[3])), o3, "{p:?}");
                if !o3.is_zero() {
                    sphere_n += 1;
                    let (i, j) = if o3.is_positive() { (0, 1) } else { (1, 0) };
                    let g = s(gp::in_sphere_3d(&q[i], &q[j], &q[2], &q[3], &q[4]));
                    let ours = insphere(a, b, c, d, e);
                    if g != if o3.is_positive() {
                        ours
                    } else {
                        ours.reversed()
                    } {
                        assert!(!must_agree, "{name}: in_sphere_3d {p:?}");
                        assert_eq!(ours, exact::insphere(&p));
                        sphere_bad += 1;
                    }
                }
            }
            eprintln!(
                "geogram_predicates vs exact, {name}: in_circle_2d wrong {circle_bad}/{circle_n}, \
                 in_sphere_3d wrong {sphere_bad}/{sphere_n}"
            );
        }
        // two minimal witnesses (see docs/decisions/0001-predicates.md)
        let r = [
            [7.000000000000001, -14.0],
            [19.0, -26.0],
            [10.0, -17.0],
            [19.0, -26.0],
        ];
        let w = r.map(DVec2::from_array);
        assert_eq!(incircle(w[0], w[1], w[2], w[3]), Sign::Zero); // d == b
        let q = [
            [-134.47852450933388, -159.9224024514735, -196.48496163894842],
            [-85.27852450933389, -159.9224024514735, -221.0849616389484],
            [160.72147549066614, 36.877597548526516, 98.71503836105161],
            [148.42147549066615, 12.277597548526515, 49.51503836105161],
            [-109.87852450933389, -159.9224024514735, -208.78496163894843],
        ];
        let v = q.map(DVec3::from_array);
        let rows: Vec<Vec<f64>> = q.iter().map(|x| x.to_vec()).collect();
        assert_eq!(orient3d(v[0], v[1], v[2], v[3]), Sign::Positive);
        assert_eq!(
            insphere(v[0], v[1], v[2], v[3], v[4]),
            exact::insphere(&rows)
        );
        assert_eq!(exact::insphere(&rows), Sign::Positive);
        eprintln!(
            "geogram_predicates witnesses: in_circle_2d = {:?} (exact Zero), in_sphere_3d = {:?} (exact Positive)",
            gp::in_circle_2d(&r[0], &r[1], &r[2], &r[3]),
            gp::in_sphere_3d(&q[0], &q[1], &q[2], &q[3], &q[4])
        );
    }
}
