//! The degree-2 B-spline basis of the octree's function space (Kazhdan and Hoppe 2013, section
//! "Incorporating point constraints" / Discretization, and Kazhdan et al. 2006, "Problem
//! discretization": one tri-quadratic B-spline per node, centred on the node and scaled to its
//! width) with Neumann boundary conditions at the faces of the unit cube, as Kazhdan's
//! `BSplineElements` builds them: the B-spline of node `i` at depth `d` is folded with its mirror
//! images about `0` and `1` (even reflection), so the functions of a depth sum to one everywhere in
//! `[0, 1]` and their normal derivative vanishes on the boundary.
//!
//! Everything here is one-dimensional; the 3D functions are tensor products, their integrals the
//! products of the 1D integrals (the paper's separable stiffness and divergence stencils).

/// A polynomial of degree <= 4 in the local cell coordinate `t`, `c[k] t^k`.
type Poly = [f64; 5];

/// The three pieces of the dual degree-2 B-spline centred on cell `j` (support `[j-1, j+2)` in
/// cell units): on cell `j-1` it rises as `t^2/2`, on cell `j` it is `(1 + 2t - 2t^2)/2`, on cell
/// `j+1` it falls as `(1-t)^2/2` (Kazhdan's `Polynomial<2>::BSplineComponentValues`).
const PIECES: [[f64; 3]; 3] = [[0.0, 0.0, 0.5], [0.5, 1.0, -1.0], [0.5, -1.0, 0.5]];

/// The three B-spline component values at local coordinate `t` of a cell: index 0 is the
/// function of the cell to the left (`(1-t)^2/2`), 1 the cell's own, 2 the right one (`t^2/2`).
#[inline]
pub fn components(t: f64) -> [f64; 3] {
    [0.5 * (1.0 - t) * (1.0 - t), 0.5 + t - t * t, 0.5 * t * t]
}

/// The derivatives (in `t`) of [`components`].
#[inline]
pub fn component_derivatives(t: f64) -> [f64; 3] {
    [t - 1.0, 1.0 - 2.0 * t, t]
}

/// Folds a B-spline index onto the function it belongs to under the Neumann reflections
/// (`-1-i` about 0, `2 res - 1 - i` about 1).
#[inline]
pub fn fold(mut i: i64, res: i64) -> i64 {
    loop {
        if i < 0 {
            i = -1 - i;
        } else if i >= res {
            i = 2 * res - 1 - i;
        } else {
            return i;
        }
    }
}

/// The (at most three) functions of depth `d` that are nonzero at `x` in `[0, 1]`, as
/// `(index, value, derivative in x)`; the count is returned with them. Evaluates the folded
/// basis of the module doc (values of a depth sum to one).
#[inline]
pub fn eval(d: u32, x: f64) -> ([(u32, f64, f64); 3], usize) {
    let res = 1i64 << d;
    let s = x * res as f64;
    let c = (s.floor() as i64).clamp(0, res - 1);
    let t = s - c as f64;
    let v = components(t);
    let g = component_derivatives(t);
    let r = res as f64;
    if c >= 1 && c + 1 < res {
        // Away from the faces nothing folds.
        let c = c as u32;
        let out = [
            (c - 1, v[0], g[0] * r),
            (c, v[1], g[1] * r),
            (c + 1, v[2], g[2] * r),
        ];
        return (out, 3);
    }
    let mut out = [(0u32, 0.0, 0.0); 3];
    let mut n = 0;
    for k in 0..3 {
        let i = fold(c - 1 + k as i64, res) as u32;
        let (val, der) = (v[k], g[k] * res as f64);
        if let Some(e) = out[..n].iter_mut().find(|e| e.0 == i) {
            e.1 += val;
            e.2 += der;
        } else {
            out[n] = (i, val, der);
            n += 1;
        }
    }
    (out, n)
}

/// The restriction of function `i` of a depth with `res` cells to each cell, as
/// `(cell, quadratic in t)`: the B-spline of `i` plus its mirror images, piece by piece.
fn pieces(i: i64, res: i64) -> Vec<(i64, [f64; 3])> {
    let mut out: Vec<(i64, [f64; 3])> = Vec::new();
    for k in -1..=1 {
        for j in [i + 2 * res * k, -1 - i + 2 * res * k] {
            for (p, c) in (j - 1..=j + 1).enumerate() {
                if c < 0 || c >= res {
                    continue;
                }
                let piece = PIECES[p];
                match out.iter_mut().find(|e| e.0 == c) {
                    Some(e) => (0..3).for_each(|q| e.1[q] += piece[q]),
                    None => out.push((c, piece)),
                }
            }
        }
    }
    out
}

fn widen(q: [f64; 3]) -> Poly {
    [q[0], q[1], q[2], 0.0, 0.0]
}

fn derivative(p: Poly) -> Poly {
    [p[1], 2.0 * p[2], 3.0 * p[3], 4.0 * p[4], 0.0]
}

fn product(a: Poly, b: Poly) -> Poly {
    let mut out = [0.0; 5];
    for i in 0..5 {
        for j in 0..5 - i {
            out[i + j] += a[i] * b[j];
        }
    }
    out
}

fn integral01(p: Poly) -> f64 {
    (0..5).map(|k| p[k] / (k + 1) as f64).sum()
}

/// `q((a + t) / 2)` for a quadratic `q`: a parent's piece in the coordinate of a child cell
/// (`a` = 0 for the left child, 1 for the right one).
fn to_child(q: [f64; 3], a: f64) -> Poly {
    // q(s) = q0 + q1 s + q2 s^2 with s = (a + t)/2.
    let (s0, s1) = (a / 2.0, 0.5);
    [
        q[0] + q[1] * s0 + q[2] * s0 * s0,
        q[1] * s1 + 2.0 * q[2] * s0 * s1,
        q[2] * s1 * s1,
        0.0,
        0.0,
    ]
}

/// The four 1D integrals of a pair of functions: `vv = ∫ f g`, `dd = ∫ f' g'`, `dv = ∫ f' g`,
/// `vd = ∫ f g'` over `[0, 1]`.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Integrals {
    /// `∫ f g`.
    pub vv: f64,
    /// `∫ f' g'`.
    pub dd: f64,
    /// `∫ f' g`.
    pub dv: f64,
    /// `∫ f g'`.
    pub vd: f64,
}

/// The exact 1D integrals of the basis (Kazhdan et al. 2006 "Problem discretization", Kazhdan and
/// Hoppe 2013 "Discretization": the entries of the stiffness, mass and divergence matrices are
/// products of these): `same[d][i][j - i + 2]` for two functions of depth `d`,
/// `child[d][j][i - j/2 + 2]` for function `j` of depth `d` against function `i` of depth `d - 1`
/// (its parent's depth; `f` is the parent, `g` the child).
#[derive(Clone, Debug)]
pub struct Tables {
    /// Same-depth integrals.
    pub same: Vec<Vec<[Integrals; 5]>>,
    /// Child-parent integrals (`child[0]` is empty).
    pub child: Vec<Vec<[Integrals; 5]>>,
}

impl Tables {
    /// The tables of depths `0..=max_depth`.
    pub fn new(max_depth: u32) -> Tables {
        let same = (0..=max_depth).map(same_depth).collect();
        let child = (0..=max_depth)
            .map(|d| if d == 0 { Vec::new() } else { child_depth(d) })
            .collect();
        Tables { same, child }
    }

    /// The integrals of functions `i` and `j` of depth `d` (zero when they do not overlap).
    #[inline]
    pub fn same(&self, d: u32, i: u32, j: u32) -> Integrals {
        let k = j as i64 - i as i64 + 2;
        if !(0..5).contains(&k) {
            return Integrals::default();
        }
        self.same[d as usize][i as usize][k as usize]
    }

    /// The integrals of the parent-depth function `i` (depth `d - 1`) and the function `j` of
    /// depth `d`.
    #[inline]
    pub fn child(&self, d: u32, j: u32, i: u32) -> Integrals {
        let k = i as i64 - (j as i64 >> 1) + 2;
        if !(0..5).contains(&k) {
            return Integrals::default();
        }
        self.child[d as usize][j as usize][k as usize]
    }
}

fn same_depth(d: u32) -> Vec<[Integrals; 5]> {
    let res = 1i64 << d;
    let r = res as f64;
    let all: Vec<_> = (0..res).map(|i| pieces(i, res)).collect();
    (0..res)
        .map(|i| {
            let mut row = [Integrals::default(); 5];
            for (k, slot) in row.iter_mut().enumerate() {
                let j = i + k as i64 - 2;
                if j < 0 || j >= res {
                    continue;
                }
                for &(c, f) in &all[i as usize] {
                    let Some(&(_, g)) = all[j as usize].iter().find(|e| e.0 == c) else {
                        continue;
                    };
                    let (f, g) = (widen(f), widen(g));
                    // dx = dt / r; d/dx = r d/dt.
                    slot.vv += integral01(product(f, g)) / r;
                    slot.dd += integral01(product(derivative(f), derivative(g))) * r;
                    slot.dv += integral01(product(derivative(f), g));
                    slot.vd += integral01(product(f, derivative(g)));
                }
            }
            row
        })
        .collect()
}

fn child_depth(d: u32) -> Vec<[Integrals; 5]> {
    let res = 1i64 << d;
    let pres = res / 2;
    let r = res as f64;
    let kids: Vec<_> = (0..res).map(|j| pieces(j, res)).collect();
    let parents: Vec<_> = (0..pres).map(|i| pieces(i, pres)).collect();
    (0..res)
        .map(|j| {
            let mut row = [Integrals::default(); 5];
            for (k, slot) in row.iter_mut().enumerate() {
                let i = (j >> 1) + k as i64 - 2;
                if i < 0 || i >= pres {
                    continue;
                }
                for &(c, g) in &kids[j as usize] {
                    let Some(&(_, f)) = parents[i as usize].iter().find(|e| e.0 == c >> 1) else {
                        continue;
                    };
                    let f = to_child(f, (c & 1) as f64);
                    let g = widen(g);
                    // f is in the child coordinate t, so df/dx = r df/dt as well.
                    slot.vv += integral01(product(f, g)) / r;
                    slot.dd += integral01(product(derivative(f), derivative(g))) * r;
                    slot.dv += integral01(product(derivative(f), g));
                    slot.vd += integral01(product(f, derivative(g)));
                }
            }
            row
        })
        .collect()
}

/// The two-scale relation of the folded basis: function `i` of depth `d - 1` is
/// `sum_k UP[k] * phi_{d, fold(2i - 1 + k)}` (the quadratic B-spline's refinement mask
/// `(1, 3, 3, 1) / 4`, folded at the boundary as Kazhdan's `BSplineElements::upSample` does).
pub const UP: [f64; 4] = [0.25, 0.75, 0.75, 0.25];

/// The children of function `i` of depth `d - 1` with their weights, folded, merged.
pub fn refine(i: u32, d: u32) -> ([(u32, f64); 4], usize) {
    let res = 1i64 << d;
    let mut out = [(0u32, 0.0); 4];
    let mut n = 0;
    for (k, w) in UP.iter().enumerate() {
        let j = fold(2 * i as i64 - 1 + k as i64, res) as u32;
        if let Some(e) = out[..n].iter_mut().find(|e| e.0 == j) {
            e.1 += w;
        } else {
            out[n] = (j, *w);
            n += 1;
        }
    }
    (out, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phi(d: u32, i: u32, x: f64) -> f64 {
        let (v, n) = eval(d, x);
        v[..n].iter().find(|e| e.0 == i).map_or(0.0, |e| e.1)
    }

    #[test]
    fn depth_zero_is_the_constant_one() {
        for x in [0.0, 0.1, 0.5, 0.99] {
            assert!((phi(0, 0, x) - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn refinement_reproduces_the_coarse_function() {
        for d in 1..6 {
            for i in 0..(1u32 << (d - 1)) {
                let (c, n) = refine(i, d);
                for s in 0..=50 {
                    let x = s as f64 / 50.0 * 0.999_999;
                    let fine: f64 = c[..n].iter().map(|&(j, w)| w * phi(d, j, x)).sum();
                    assert!((fine - phi(d - 1, i, x)).abs() < 1e-12, "d {d} i {i} x {x}");
                }
            }
        }
    }

    #[test]
    fn integrals_match_quadrature() {
        let t = Tables::new(4);
        let quad = |f: &dyn Fn(f64) -> f64| {
            let n = 20_000;
            (0..n).map(|k| f((k as f64 + 0.5) / n as f64)).sum::<f64>() / n as f64
        };
        let d = 3;
        for i in 0..8u32 {
            for j in i.saturating_sub(2)..(i + 3).min(8) {
                let num = quad(&|x| phi(d, i, x) * phi(d, j, x));
                assert!((t.same(d, i, j).vv - num).abs() < 1e-6, "{i} {j}");
            }
        }
        // Child against parent: value products.
        for j in 0..8u32 {
            for i in 0..4u32 {
                let num = quad(&|x| phi(d - 1, i, x) * phi(d, j, x));
                assert!((t.child(d, j, i).vv - num).abs() < 1e-6, "{j} {i}");
            }
        }
    }
}
