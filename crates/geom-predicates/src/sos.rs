//! Simulation of Simplicity (SoS): symbolic perturbations by global point index.
//!
//! Two perturbation schemes are used, each consistent within its own family of predicates:
//!
//! * **Lifted (weight) perturbation** for [`insphere_sos`] / [`incircle_sos`], as in geogram's
//!   `side*_SOS` and Edelsbrunner-Mücke for Delaunay: the lifted coordinate `|p_i|^2` of point `i`
//!   is raised by `delta_i`, with `delta_i >> delta_j` whenever `index_i > index_j`. The
//!   perturbed points define a *regular* triangulation with infinitesimal weights, so every answer
//!   is consistent with one valid Delaunay triangulation. Because the determinant is linear in the
//!   lifted column, the perturbed sign is the sign of the first non-zero cofactor, i.e. of an
//!   `orient` of four (three in 2D) of the points. The only input it cannot decide is five
//!   coplanar (four collinear) points, which never occurs for a Delaunay query against a
//!   non-degenerate simplex.
//! * **Coordinate perturbation** (Edelsbrunner & Mücke 1990) for [`orient3d_sos`] /
//!   [`orient2d_sos`]: coordinate `j` of the point of rank `r` (ranks by increasing index) is
//!   moved by `eps^(2^(r*d + d-1-j))`. The perturbed determinant is a polynomial in `eps` whose
//!   coefficients are signed minors; they are enumerated in decreasing order of magnitude and the
//!   first non-zero one decides. Never answers zero for pairwise distinct indices.

use crate::{incircle, insphere, insphere_int, orient2d, orient3d, orient3d_int, Sign};
use glam::{DVec2, DVec3};

/// [`insphere`] with symbolic perturbation: never [`Sign::Zero`] unless all five points are
/// coplanar. `idx` are the points' global indices (pairwise distinct).
///
/// The perturbation lifts the point of larger index more (it is "further outside"): a point with
/// the largest index that is exactly co-spherical with a positive tetrahedron of smaller indices
/// is reported outside (`Negative`).
#[inline]
pub fn insphere_sos(p: [DVec3; 5], idx: [u32; 5]) -> Sign {
    let s = insphere(p[0], p[1], p[2], p[3], p[4]);
    if !s.is_zero() {
        return s;
    }
    insphere_sos_perturbed(p, idx)
}

/// The symbolic-perturbation stage of [`insphere_sos`] alone, for callers that already know the
/// exact (unperturbed) sign is zero.
#[cold]
#[inline(never)]
pub fn insphere_sos_perturbed(p: [DVec3; 5], idx: [u32; 5]) -> Sign {
    lifted_sos5(idx, |i| {
        let q = others(&p, i);
        orient3d(q[0], q[1], q[2], q[3])
    })
}

/// [`insphere_sos`] for integer (lattice) points, see [`crate::LatticeScale`]; same
/// perturbation, so the two agree on the points they represent.
#[inline]
pub fn insphere_sos_int(p: [[i64; 3]; 5], idx: [u32; 5]) -> Sign {
    let s = insphere_int(p[0], p[1], p[2], p[3], p[4]);
    if !s.is_zero() {
        return s;
    }
    lifted_sos5(idx, |i| {
        let q = others(&p, i);
        orient3d_int(q[0], q[1], q[2], q[3])
    })
}

pub(crate) fn others<T: Copy + Default>(p: &[T; 5], i: usize) -> [T; 4] {
    let mut q = [T::default(); 4];
    let mut k = 0;
    for (j, &pj) in p.iter().enumerate() {
        if j != i {
            q[k] = pj;
            k += 1;
        }
    }
    q
}

/// The lifted perturbation of a 5-point in-sphere determinant, given the cofactor orientations
/// `orient(i)` = orientation of the four points other than `i`, in argument order.
#[inline]
pub(crate) fn lifted_sos5(idx: [u32; 5], orient: impl Fn(usize) -> Sign) -> Sign {
    debug_assert!(distinct(&idx), "insphere_sos: indices must be distinct");
    let mut order = [0usize, 1, 2, 3, 4];
    order.sort_unstable_by(|&a, &b| idx[b].cmp(&idx[a]));
    for &i in &order {
        let o = orient(i);
        if !o.is_zero() {
            // d(det_ours)/d(delta_i) has sign -(-1)^i * orient3d(others), see module docs.
            return if i % 2 == 0 { o.reversed() } else { o };
        }
    }
    Sign::Zero
}

/// Ranks of distinct points in lexicographic `(x, y, z)` order (0 = smallest).
///
/// Passing these as the indices of the `*_sos` predicates perturbs by *coordinates* instead of
/// input positions: the outcome then depends only on the set of points, not on how they are
/// numbered or which copy of a repeated point is kept (what `delaunay3` uses).
#[inline]
pub fn lex_ranks<const N: usize>(p: &[DVec3; N]) -> [u32; N] {
    let mut r = [0u32; N];
    for i in 0..N {
        for j in i + 1..N {
            // distinct points: exactly one of the two is smaller (branch-free update)
            let jl = lex_less(p[j], p[i]) as u32;
            r[i] += jl;
            r[j] += 1 - jl;
        }
    }
    r
}

/// `a < b` in lexicographic `(x, y, z)` order: the order behind [`lex_ranks`]. Callers that
/// must agree with the perturbation of `delaunay3` (a point of larger lexicographic rank is
/// lifted more) compare sites with it.
#[inline(always)]
pub fn lex_less(a: DVec3, b: DVec3) -> bool {
    (a.x < b.x) | ((a.x == b.x) & ((a.y < b.y) | ((a.y == b.y) & (a.z < b.z))))
}

/// [`insphere_sos`] perturbed by lexicographic rank of the points ([`lex_ranks`]): depends only on
/// the five points, never answers zero for a non-degenerate first tetrahedron.
#[inline]
pub fn insphere_sos_lex(p: [DVec3; 5]) -> Sign {
    let s = insphere(p[0], p[1], p[2], p[3], p[4]);
    if !s.is_zero() {
        return s;
    }
    insphere_sos_perturbed(p, lex_ranks(&p))
}

/// [`incircle`] with symbolic perturbation: never [`Sign::Zero`] unless all four points are
/// collinear. Same lifted scheme as [`insphere_sos`].
#[inline]
pub fn incircle_sos(p: [DVec2; 4], idx: [u32; 4]) -> Sign {
    let s = incircle(p[0], p[1], p[2], p[3]);
    if !s.is_zero() {
        return s;
    }
    incircle_sos_perturbed(p, idx)
}

#[cold]
#[inline(never)]
fn incircle_sos_perturbed(p: [DVec2; 4], idx: [u32; 4]) -> Sign {
    debug_assert!(distinct(&idx), "incircle_sos: indices must be distinct");
    let mut order = [0usize, 1, 2, 3];
    order.sort_unstable_by(|&a, &b| idx[b].cmp(&idx[a]));
    for &i in &order {
        let mut q = [DVec2::ZERO; 3];
        let mut k = 0;
        for (j, &pj) in p.iter().enumerate() {
            if j != i {
                q[k] = pj;
                k += 1;
            }
        }
        let o = orient2d(q[0], q[1], q[2]);
        if !o.is_zero() {
            // d(det_ours)/d(delta_i) has sign (-1)^i * orient2d(others).
            return if i % 2 == 0 { o } else { o.reversed() };
        }
    }
    Sign::Zero
}

/// [`orient3d`] with symbolic perturbation of the coordinates (Edelsbrunner-Mücke): never
/// [`Sign::Zero`] for pairwise distinct indices.
#[inline]
pub fn orient3d_sos(p: [DVec3; 4], idx: [u32; 4]) -> Sign {
    let s = orient3d(p[0], p[1], p[2], p[3]);
    if !s.is_zero() {
        return s;
    }
    let rows: Vec<Vec<f64>> = p.iter().map(|q| q.to_array().to_vec()).collect();
    // orient3d_ours = -det[[p_i, 1]]: (-1)^d with d = 3.
    em_perturbed(&rows, &idx).reversed()
}

/// [`orient2d`] with symbolic perturbation of the coordinates (Edelsbrunner-Mücke): never
/// [`Sign::Zero`] for pairwise distinct indices.
#[inline]
pub fn orient2d_sos(p: [DVec2; 3], idx: [u32; 3]) -> Sign {
    let s = orient2d(p[0], p[1], p[2]);
    if !s.is_zero() {
        return s;
    }
    let rows: Vec<Vec<f64>> = p.iter().map(|q| q.to_array().to_vec()).collect();
    // orient2d_ours = +det[[p_i, 1]]: (-1)^d with d = 2.
    em_perturbed(&rows, &idx)
}

fn distinct(idx: &[u32]) -> bool {
    (0..idx.len()).all(|i| (i + 1..idx.len()).all(|j| idx[i] != idx[j]))
}

/// Sign of the first non-zero `eps` coefficient of `det[[p_i + E_i, 1]]` (rows in argument order,
/// `(d+1) x (d+1)`), where `E[row][col] = eps^(2^(rank(row)*d + d-1-col))`.
#[cold]
#[inline(never)]
fn em_perturbed(rows: &[Vec<f64>], idx: &[u32]) -> Sign {
    let n = rows.len();
    let d = n - 1;
    assert!(distinct(idx), "SoS orient: indices must be distinct");
    let mut rank = vec![0usize; n];
    for i in 0..n {
        rank[i] = (0..n).filter(|&j| idx[j] < idx[i]).count();
    }
    // bit e -> (row, col)
    let nbits = n * d;
    let mut bit_of = vec![(0usize, 0usize); nbits];
    for r in 0..n {
        for c in 0..d {
            bit_of[rank[r] * d + (d - 1 - c)] = (r, c);
        }
    }
    for mask in 1u32..(1u32 << nbits) {
        let mut used_r = 0u32;
        let mut used_c = 0u32;
        let mut ok = true;
        let mut sel: Vec<(usize, usize)> = Vec::with_capacity(d);
        for (e, &(r, c)) in bit_of.iter().enumerate() {
            if mask & (1 << e) != 0 {
                if used_r & (1 << r) != 0 || used_c & (1 << c) != 0 {
                    ok = false;
                    break;
                }
                used_r |= 1 << r;
                used_c |= 1 << c;
                sel.push((r, c));
            }
        }
        if !ok {
            continue;
        }
        // generalized Laplace expansion along the selected rows
        sel.sort_unstable();
        let mut parity = 0usize;
        for &(r, c) in &sel {
            parity += r + c;
        }
        for i in 0..sel.len() {
            for j in i + 1..sel.len() {
                if sel[i].1 > sel[j].1 {
                    parity += 1;
                }
            }
        }
        let rem_rows: Vec<usize> = (0..n).filter(|r| used_r & (1 << r) == 0).collect();
        let rem_cols: Vec<usize> = (0..d).filter(|c| used_c & (1 << c) == 0).collect();
        let q: Vec<Vec<f64>> = rem_rows
            .iter()
            .map(|&r| rem_cols.iter().map(|&c| rows[r][c]).collect())
            .collect();
        let m = lifted_minor_sign(&q);
        if !m.is_zero() {
            return if parity % 2 == 0 { m } else { m.reversed() };
        }
    }
    unreachable!("a full matching leaves the constant minor 1")
}

/// Exact sign of `det[[q_1, 1], ..., [q_{k+1}, 1]]` for `k + 1` points in `R^k`, `k <= 3`.
fn lifted_minor_sign(q: &[Vec<f64>]) -> Sign {
    let k = q.len() - 1;
    match k {
        0 => Sign::Positive,
        1 => cmp_exact(q[0][0], q[1][0]),
        2 => orient2d(
            DVec2::new(q[0][0], q[0][1]),
            DVec2::new(q[1][0], q[1][1]),
            DVec2::new(q[2][0], q[2][1]),
        ),
        3 => orient3d(
            DVec3::new(q[0][0], q[0][1], q[0][2]),
            DVec3::new(q[1][0], q[1][1], q[1][2]),
            DVec3::new(q[2][0], q[2][1], q[2][2]),
            DVec3::new(q[3][0], q[3][1], q[3][2]),
        )
        .reversed(),
        _ => unreachable!(),
    }
}

/// Sign of `a - b`, decided by comparison (exact even where the subtraction would round).
fn cmp_exact(a: f64, b: f64) -> Sign {
    if a > b {
        Sign::Positive
    } else if a < b {
        Sign::Negative
    } else {
        Sign::Zero
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cospherical_cube_corners_are_decided() {
        // the 8 corners of a cube are co-spherical: every insphere is zero, SoS decides
        let c: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let t = [c[0], c[1], c[2], c[4]];
        assert_eq!(orient3d(t[0], t[1], t[2], t[3]), Sign::Positive);
        assert_eq!(insphere(t[0], t[1], t[2], t[3], c[7]), Sign::Zero);
        let s = insphere_sos([t[0], t[1], t[2], t[3], c[7]], [0, 1, 2, 4, 7]);
        // largest index is lifted most: outside
        assert_eq!(s, Sign::Negative);
        let s2 = insphere_sos([t[0], t[1], t[2], t[3], c[7]], [10, 11, 12, 14, 7]);
        assert_ne!(s2, Sign::Zero);
    }

    #[test]
    fn sos_orient_never_zero() {
        let a = DVec3::new(0., 0., 0.);
        let b = DVec3::new(1., 0., 0.);
        let c = DVec3::new(2., 0., 0.);
        let d = DVec3::new(3., 0., 0.);
        let s = orient3d_sos([a, b, c, d], [0, 1, 2, 3]);
        assert_ne!(s, Sign::Zero);
        // swapping two points flips the sign (the perturbation follows the indices)
        assert_eq!(orient3d_sos([b, a, c, d], [1, 0, 2, 3]), s.reversed());
        // all equal points
        assert_ne!(orient3d_sos([a, a, a, a], [3, 1, 2, 0]), Sign::Zero);
        let p = DVec2::new(1.0, 1.0);
        let s2 = orient2d_sos([p, p, p], [0, 1, 2]);
        assert_ne!(s2, Sign::Zero);
        assert_eq!(orient2d_sos([p, p, p], [1, 0, 2]), s2.reversed());
    }
}
