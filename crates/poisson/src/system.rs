//! The screened Poisson system and its cascadic multigrid solution (Kazhdan and Hoppe 2013,
//! sections "Incorporating point constraints" and "Improved algorithmic complexity"; Kazhdan's
//! `SetLaplacianConstraints`, `SolveSystem` and `_SolveSystemGS`).
//!
//! With `chi = sum_o x_o B_o` over all the nodes of all depths, the paper's screened
//! energy
//!
//! `E(chi) = ∫ |∇chi - V|^2 + alpha * sum_p w(p) (chi(p) - 1/2)^2`
//!
//! gives the normal equations `(L + alpha S) x = b`: `L` the stiffness (Laplacian) matrix `∫ ∇B_o .
//! ∇B_o'`, `S` the screening matrix `sum_p w(p) B_o(p) B_o'(p)`, `b` the divergence constraints `∫
//! ∇B_o . V` (plus the screening target 1/2, which Kazhdan's code uses so that the samples sit on
//! the value 1/2 between inside 1 and outside 0). The system is solved depth by depth from the
//! coarsest (the paper's cascadic multigrid, "Improved algorithmic complexity"): at depth `d` the
//! coarser solution is fixed, its effect moved to the right-hand side (the stiffness against the
//! coarser functions and the coarser function's values at the depth's screening samples), and
//! Gauss-Seidel relaxes depth `d`'s coefficients alone. As in Kazhdan's code the screening term of
//! depth `d` uses the samples aggregated in depth `d`'s nodes, with weight `alpha * count * 2^d`.

use crate::bspline::{eval, Integrals, Tables};
use crate::levels::{prolong, restrict, Level};
use glam::DVec3;
use rayon::prelude::*;

/// The 1D integrals of two nodes of the same depth, per axis.
#[inline]
fn same3(t: &Tables, d: u32, a: [u32; 3], b: [u32; 3]) -> [Integrals; 3] {
    [
        t.same(d, a[0], b[0]),
        t.same(d, a[1], b[1]),
        t.same(d, a[2], b[2]),
    ]
}

/// The 1D integrals of a node `c` of depth `d` (the `g` of [`Integrals`]) and a node `p` of
/// depth `d - 1` (the `f`).
#[inline]
fn child3(t: &Tables, d: u32, c: [u32; 3], p: [u32; 3]) -> [Integrals; 3] {
    [
        t.child(d, c[0], p[0]),
        t.child(d, c[1], p[1]),
        t.child(d, c[2], p[2]),
    ]
}

/// `∫ ∇f . ∇g` from the per-axis integrals.
#[inline]
fn laplacian(i: &[Integrals; 3]) -> f64 {
    i[0].dd * i[1].vv * i[2].vv + i[0].vv * i[1].dd * i[2].vv + i[0].vv * i[1].vv * i[2].dd
}

/// `∫ (∇f) g` (vector) from the per-axis integrals.
#[inline]
fn grad_f_times_g(i: &[Integrals; 3]) -> DVec3 {
    DVec3::new(
        i[0].dv * i[1].vv * i[2].vv,
        i[0].vv * i[1].dv * i[2].vv,
        i[0].vv * i[1].vv * i[2].dv,
    )
}

/// `∫ f (∇g)` (vector) from the per-axis integrals.
#[inline]
fn f_times_grad_g(i: &[Integrals; 3]) -> DVec3 {
    DVec3::new(
        i[0].vd * i[1].vv * i[2].vv,
        i[0].vv * i[1].vd * i[2].vv,
        i[0].vv * i[1].vv * i[2].vd,
    )
}

fn offset(o: [u32; 3], dx: i64, dy: i64, dz: i64) -> [i64; 3] {
    [o[0] as i64 + dx, o[1] as i64 + dy, o[2] as i64 + dz]
}

/// The depth `d - 1` functions overlapping the support of function `o` of depth `d`: per
/// axis the four parent offsets from `(o + 1) / 2 - 2` (Kazhdan's `_SetParentOverlapBounds`).
#[inline]
fn parent_overlaps(coarse: &Level, o: [u32; 3], mut f: impl FnMut(u32)) {
    let s = o.map(|c| ((c as i64 + 1) >> 1) - 2);
    for z in s[2]..s[2] + 4 {
        for y in s[1]..s[1] + 4 {
            for x in s[0]..s[0] + 4 {
                if let Some(j) = coarse.at([x, y, z]) {
                    f(j);
                }
            }
        }
    }
}

fn unsigned(o: [i64; 3]) -> [u32; 3] {
    [o[0] as u32, o[1] as u32, o[2] as u32]
}

/// The divergence constraints `b_o = ∫ ∇B_o . V` for every node of every depth (the screened
/// energy's linear term; Kazhdan's `SetLaplacianConstraints`) that come from other depths:
/// the finer depths' normals through their parents and the restriction, the coarser depths'
/// through the prolongation of the normal field. The same depth's normals are added in
/// [`solve`] (`DepthSystem::same_depth_divergence`).
pub fn divergence(levels: &[Level], t: &Tables) -> Vec<Vec<f64>> {
    let depth = levels.len() - 1;
    // The same-depth part is added by `solve`, over the neighbour lists it builds anyway.
    let mut b: Vec<Vec<f64>> = levels.iter().map(|l| vec![0.0; l.len()]).collect();
    // Finer normals into the functions of their parents' depth, then restricted coarser.
    let mut up: Vec<Vec<f64>> = levels.iter().map(|l| vec![0.0; l.len()]).collect();
    for d in 1..=depth {
        let (coarse, fine) = (&levels[d - 1], &levels[d]);
        let c = &mut up[d - 1];
        for (n, v) in fine.normal.iter().enumerate() {
            if *v == DVec3::ZERO {
                continue;
            }
            let o = fine.keys[n];
            parent_overlaps(coarse, o, |j| {
                let ints = child3(t, d as u32, o, coarse.keys[j as usize]);
                c[j as usize] += grad_f_times_g(&ints).dot(*v);
            });
        }
    }
    for d in (1..depth).rev() {
        let (lo, hi) = up.split_at_mut(d);
        restrict(&levels[d - 1], &levels[d], &hi[0], &mut lo[d - 1]);
    }
    for d in 0..depth {
        b[d].iter_mut().zip(&up[d]).for_each(|(x, y)| *x += y);
    }
    // Coarser normals, prolonged to the parent depth, into the finer functions.
    let mut coef: Vec<DVec3> = levels[0].normal.clone();
    for d in 1..=depth {
        let (coarse, fine) = (&levels[d - 1], &levels[d]);
        b[d].par_iter_mut().enumerate().for_each(|(i, out)| {
            let o = fine.keys[i];
            let mut s = 0.0;
            parent_overlaps(coarse, o, |j| {
                let v = coef[j as usize];
                if v != DVec3::ZERO {
                    let ints = child3(t, d as u32, o, coarse.keys[j as usize]);
                    s += f_times_grad_g(&ints).dot(v);
                }
            });
            *out += s;
        });
        if d < depth {
            let mut next = fine.normal.clone();
            prolong(coarse, fine, &coef, &mut next);
            coef = next;
        }
    }
    b
}

/// The 27 functions of depth `l.d` that exist and are nonzero at `q`, with their values.
pub fn point_functions(l: &Level, q: DVec3) -> Vec<(u32, f64)> {
    let (ex, nx) = eval(l.d, q.x);
    let (ey, ny) = eval(l.d, q.y);
    let (ez, nz) = eval(l.d, q.z);
    let mut out = Vec::with_capacity(27);
    for &(z, vz, _) in &ez[..nz] {
        for &(y, vy, _) in &ey[..ny] {
            for &(x, vx, _) in &ex[..nx] {
                if let Some(i) = l.grid.get_u([x, y, z]) {
                    out.push((i, vx * vy * vz));
                }
            }
        }
    }
    out
}

/// One depth's system, matrix-free: the 125 same-depth neighbours of each row, the
/// interior stencil, the screening samples touching each row.
struct DepthSystem<'a> {
    level: &'a Level,
    tables: &'a Tables,
    /// `125 * rows` neighbour indices, `rows` (a zero slot of the solution) where absent.
    nb: Vec<u32>,
    /// The Laplacian stencil of rows away from the boundary.
    stencil: [f64; 125],
    /// The divergence stencil `∫ ∇B_o B_o'` of those rows.
    dstencil: [DVec3; 125],
    /// Rows whose stencil is [`DepthSystem::stencil`].
    interior: Vec<bool>,
    /// The 125 Laplacian entries of each other row, at `125 * boundary[row]`.
    boundary: Vec<u32>,
    bvals: Vec<f64>,
    /// CSR: the screening samples (index, value of the row's function there) of each row.
    p_start: Vec<u32>,
    p_list: Vec<(u32, f64)>,
    /// Diagonal of `L + alpha S`.
    diag: Vec<f64>,
}

impl<'a> DepthSystem<'a> {
    fn new(level: &'a Level, tables: &'a Tables, pf: &[Vec<(u32, f64)>]) -> DepthSystem<'a> {
        let n = level.len();
        let res = 1i64 << level.d;
        let mut nb = vec![n as u32; 125 * n];
        nb.par_chunks_mut(125).enumerate().for_each(|(i, row)| {
            let o = level.keys[i];
            let mut k = 0;
            for dz in -2..=2 {
                for dy in -2..=2 {
                    for dx in -2..=2 {
                        row[k] = level.at(offset(o, dx, dy, dz)).unwrap_or(n as u32);
                        k += 1;
                    }
                }
            }
        });
        let interior: Vec<bool> = level
            .keys
            .iter()
            .map(|o| o.iter().all(|&c| c as i64 >= 3 && c as i64 + 4 <= res))
            .collect();
        let mut boundary = vec![u32::MAX; n];
        let mut bvals = Vec::new();
        for i in (0..n).filter(|&i| !interior[i]) {
            boundary[i] = (bvals.len() / 125) as u32;
            for &j in &nb[125 * i..125 * i + 125] {
                bvals.push(if j as usize == n {
                    0.0
                } else {
                    let (a, b) = (level.keys[i], level.keys[j as usize]);
                    laplacian(&same3(tables, level.d, a, b))
                });
            }
        }
        let mut stencil = [0.0; 125];
        let mut dstencil = [DVec3::ZERO; 125];
        if res >= 8 {
            let c = (res / 2) as u32;
            let mut k = 0;
            for dz in -2..=2 {
                for dy in -2..=2 {
                    for dx in -2..=2 {
                        let b = unsigned(offset([c; 3], dx, dy, dz));
                        let ints = same3(tables, level.d, [c; 3], b);
                        stencil[k] = laplacian(&ints);
                        dstencil[k] = grad_f_times_g(&ints);
                        k += 1;
                    }
                }
            }
        }
        // Transpose the sample -> function lists into function -> sample lists.
        let mut count = vec![0u32; n + 1];
        pf.iter()
            .flatten()
            .for_each(|&(i, _)| count[i as usize + 1] += 1);
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut p_list = vec![(0u32, 0.0); count[n] as usize];
        for (p, fs) in pf.iter().enumerate() {
            for &(i, v) in fs {
                p_list[fill[i as usize] as usize] = (p as u32, v);
                fill[i as usize] += 1;
            }
        }
        let mut sys = DepthSystem {
            level,
            tables,
            nb,
            stencil,
            dstencil,
            interior,
            boundary,
            bvals,
            p_start: count,
            p_list,
            diag: Vec::new(),
        };
        sys.diag = (0..n).into_par_iter().map(|i| sys.diagonal(i)).collect();
        sys
    }

    /// The divergence constraints from the same depth's normals (Kazhdan's gather "from the
    /// current depth" in `SetLaplacianConstraints`).
    fn same_depth_divergence(&self) -> Vec<f64> {
        let (l, n) = (self.level, self.level.len());
        let mut normal = l.normal.clone();
        normal.push(DVec3::ZERO);
        (0..n)
            .into_par_iter()
            .map(|i| {
                let row = &self.nb[125 * i..125 * i + 125];
                if self.interior[i] {
                    return row
                        .iter()
                        .zip(&self.dstencil)
                        .map(|(&j, g)| g.dot(normal[j as usize]))
                        .sum();
                }
                row.iter()
                    .filter(|&&j| j as usize != n && normal[j as usize] != DVec3::ZERO)
                    .map(|&j| {
                        let ints = same3(self.tables, l.d, l.keys[i], l.keys[j as usize]);
                        grad_f_times_g(&ints).dot(normal[j as usize])
                    })
                    .sum()
            })
            .collect()
    }

    fn samples(&self, i: usize) -> &[(u32, f64)] {
        &self.p_list[self.p_start[i] as usize..self.p_start[i + 1] as usize]
    }

    /// The Laplacian entries of row `i` against its 125 neighbour slots.
    fn row_values(&self, i: usize) -> &[f64] {
        if self.interior[i] {
            return &self.stencil;
        }
        let b = self.boundary[i] as usize;
        &self.bvals[125 * b..125 * b + 125]
    }

    fn diagonal(&self, i: usize) -> f64 {
        let pts = &self.level.points;
        let s: f64 = self
            .samples(i)
            .iter()
            .map(|&(p, v)| pts[p as usize].w * v * v)
            .sum();
        self.row_values(i)[62] + s
    }

    /// The Gauss-Seidel correction of row `i`: `(rhs_i - (A x)_i) / A_ii`, with `v` the current
    /// values of depth `d`'s function at the samples.
    fn correction(&self, i: usize, rhs: f64, x: &[f64], v: &[f64]) -> f64 {
        let row = &self.nb[125 * i..125 * i + 125];
        // x has a trailing zero slot for the absent neighbours: no branch in the loop.
        let r = rhs
            - row
                .iter()
                .zip(self.row_values(i))
                .map(|(&j, a)| a * x[j as usize])
                .sum::<f64>();
        let pts = &self.level.points;
        let r = r - self
            .samples(i)
            .iter()
            .map(|&(p, phi)| pts[p as usize].w * phi * v[p as usize])
            .sum::<f64>();
        if self.diag[i] > 0.0 {
            r / self.diag[i]
        } else {
            0.0
        }
    }
}

/// The sweep order of Kazhdan's `_SolveSystemGS` coarse to fine: slices of constant `z` from
/// the top down, in each the nine colours `(y mod 3, x mod 3)` from the last to the first;
/// rows of one colour in one slice are at least three cells apart and are relaxed in parallel.
fn colour_groups(level: &Level) -> Vec<Vec<u32>> {
    let mut groups = Vec::new();
    let keys = &level.keys;
    let mut end = keys.len();
    while end > 0 {
        let z = keys[end - 1][2];
        let mut start = end;
        while start > 0 && keys[start - 1][2] == z {
            start -= 1;
        }
        let mut colours: Vec<Vec<u32>> = vec![Vec::new(); 9];
        for i in start..end {
            let k = keys[i];
            colours[(3 * (k[1] % 3) + k[0] % 3) as usize].push(i as u32);
        }
        groups.extend(colours.into_iter().rev().filter(|c| !c.is_empty()));
        end = start;
    }
    groups
}

/// Solves depth by depth, coarse to fine (Kazhdan and Hoppe 2013, cascadic multigrid of
/// "Improved algorithmic complexity"; Kazhdan's cascadic
/// `SolveSystem`): returns the coefficients of every depth.
pub fn solve(levels: &[Level], t: &Tables, b: &[Vec<f64>], iters: usize) -> Vec<Vec<f64>> {
    let mut x: Vec<Vec<f64>> = Vec::with_capacity(levels.len());
    // met: the cumulative coarser solution expressed at depth d - 1.
    let mut met: Vec<f64> = Vec::new();
    for (d, level) in levels.iter().enumerate() {
        if d >= 1 {
            let mut next = x[d - 1].clone();
            if d >= 2 {
                prolong(&levels[d - 2], &levels[d - 1], &met, &mut next);
            }
            met = next;
        }
        let pf: Vec<Vec<(u32, f64)>> = level
            .points
            .par_iter()
            .map(|p| point_functions(level, p.pos))
            .collect();
        // The coarser solution at the depth's samples, minus the target 1/2, times the weight
        // (Kazhdan's `weightedCoarserDValue`; zero at the coarsest depth).
        let coarser: Vec<f64> = if d == 0 {
            vec![0.0; level.points.len()]
        } else {
            let coarse = &levels[d - 1];
            level
                .points
                .par_iter()
                .map(|p| {
                    let v: f64 = point_functions(coarse, p.pos)
                        .iter()
                        .map(|&(j, phi)| met[j as usize] * phi)
                        .sum();
                    (v - 0.5) * p.w
                })
                .collect()
        };
        let sys = DepthSystem::new(level, t, &pf);
        let mut bd = sys.same_depth_divergence();
        bd.iter_mut().zip(&b[d]).for_each(|(x, y)| *x += y);
        let rhs = depth_rhs(levels, t, d, &bd, &met, &sys, &coarser);
        x.push(gauss_seidel(
            &sys,
            &rhs,
            iters.max(if d == 0 { 1 } else { 0 }),
        ));
    }
    x
}

/// `b_d - L(d, coarser) met - S(d) (coarser values - 1/2)` (Kazhdan's
/// `_UpdateConstraintsFromCoarser`).
fn depth_rhs(
    levels: &[Level],
    t: &Tables,
    d: usize,
    b: &[f64],
    met: &[f64],
    sys: &DepthSystem<'_>,
    coarser: &[f64],
) -> Vec<f64> {
    let level = &levels[d];
    (0..level.len())
        .into_par_iter()
        .map(|i| {
            let mut r = b[i];
            if d >= 1 {
                let coarse = &levels[d - 1];
                let o = level.keys[i];
                parent_overlaps(coarse, o, |j| {
                    let m = met[j as usize];
                    if m != 0.0 {
                        let ints = child3(t, d as u32, o, coarse.keys[j as usize]);
                        r -= laplacian(&ints) * m;
                    }
                });
            }
            for &(p, phi) in sys.samples(i) {
                r -= phi * coarser[p as usize];
            }
            r
        })
        .collect()
}

/// `iters` multicolour Gauss-Seidel sweeps from zero (Kazhdan's 8 by default).
fn gauss_seidel(sys: &DepthSystem<'_>, rhs: &[f64], iters: usize) -> Vec<f64> {
    let n = sys.level.len();
    let mut x = vec![0.0; n + 1];
    let mut v = vec![0.0; sys.level.points.len()];
    let groups = colour_groups(sys.level);
    for _ in 0..iters {
        for g in &groups {
            let delta: Vec<f64> = if g.len() >= 256 {
                g.par_iter()
                    .map(|&i| sys.correction(i as usize, rhs[i as usize], &x, &v))
                    .collect()
            } else {
                g.iter()
                    .map(|&i| sys.correction(i as usize, rhs[i as usize], &x, &v))
                    .collect()
            };
            for (&i, &dl) in g.iter().zip(&delta) {
                x[i as usize] += dl;
                for &(p, phi) in sys.samples(i as usize) {
                    v[p as usize] += phi * dl;
                }
            }
        }
    }
    x.truncate(n);
    x
}
