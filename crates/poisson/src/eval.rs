//! Evaluation of the indicator function `chi = sum_o x_o B_o` and its gradient at a point (Kazhdan
//! and Hoppe 2013, section "Incorporating point constraints": the implicit function; its surface is
//! the level set at the iso-value), and the iso-value (Kazhdan's `GetIsoValue`).
//!
//! A query finds the deepest node containing the point (depth `D`), then sums the 27 functions
//! of depth `D - 1` with the *cumulative* coefficients (all coarser depths prolonged into depth
//! `D - 1`, exact there because the tree holds the overlap neighbourhoods of refined nodes) and
//! the 27 of each depth `>= D` that exist: `O(depth)` lookups for the leaf, then usually 54 to
//! 81 functions.

use crate::bspline::eval;
use crate::grid::BlockValues;
use crate::levels::Level;
use crate::tree::cell;
use glam::DVec3;
use rayon::prelude::*;

/// The coefficients a query needs, stored by offset (in 8x8x8 blocks of values).
#[derive(Clone, Debug)]
pub struct Field {
    /// Per-depth coefficients.
    x: Vec<BlockValues>,
    /// `met[d]`: the coefficients of depths `<= d` expressed at depth `d`.
    met: Vec<BlockValues>,
    /// The depth to which the tree is complete.
    full: u32,
}

/// Sums `c_o B_o(q)` and its gradient over the (at most 27) functions of depth `d` nonzero at
/// `q`; the flag says whether a block of any of them holds nodes (when none does, no node of
/// this depth, hence of any finer one, overlaps `q`).
#[inline]
fn sum_level(d: u32, c: &BlockValues, q: DVec3, grad: bool) -> (f64, DVec3, bool) {
    let (ex, nx) = eval(d, q.x);
    let (ey, ny) = eval(d, q.y);
    let (ez, nz) = eval(d, q.z);
    let (mut v, mut g, mut any) = (0.0, DVec3::ZERO, false);
    for &(z, vz, gz) in &ez[..nz] {
        for &(y, vy, gy) in &ey[..ny] {
            for &(x, vx, gx) in &ex[..nx] {
                let Some(ci) = c.get([x, y, z]) else {
                    continue;
                };
                any = true;
                v += ci * vx * vy * vz;
                if grad {
                    g += ci * DVec3::new(gx * vy * vz, vx * gy * vz, vx * vy * gz);
                }
            }
        }
    }
    (v, g, any)
}

impl Field {
    /// The field of the per-depth coefficients `x`, with the cumulative ones `met`.
    pub fn new(levels: &[Level], x: &[Vec<f64>], met: &[Vec<f64>], full: u32) -> Field {
        let grids = |c: &[Vec<f64>]| -> Vec<BlockValues> {
            levels
                .iter()
                .zip(c)
                .map(|(l, v)| BlockValues::new(1 << l.d, &l.keys, v))
                .collect()
        };
        Field {
            x: grids(x),
            met: grids(met),
            full,
        }
    }

    /// The depth of the deepest node containing `q` (unit cube).
    pub fn leaf_depth(&self, levels: &[Level], q: DVec3) -> u32 {
        let max = levels.len() as u32 - 1;
        let mut d = self.full.min(max);
        while d < max && levels[d as usize + 1].grid.get_u(cell(q, d + 1)).is_some() {
            d += 1;
        }
        d
    }

    /// `chi(q)` and its gradient (unit-cube coordinates). With `limit`, only the depths up to
    /// the leaf's (Kazhdan's centre values).
    pub fn eval(&self, levels: &[Level], q: DVec3, grad: bool, limit: bool) -> (f64, DVec3) {
        let leaf = self.leaf_depth(levels, q);
        let (mut v, mut g) = (0.0, DVec3::ZERO);
        if leaf >= 1 {
            let d = leaf as usize - 1;
            let (a, b, _) = sum_level(d as u32, &self.met[d], q, grad);
            v += a;
            g += b;
        }
        for d in leaf as usize..levels.len() {
            let (a, b, any) = sum_level(d as u32, &self.x[d], q, grad);
            v += a;
            g += b;
            if limit || (!any && d > leaf as usize) {
                break;
            }
        }
        (v, g)
    }

    /// The iso-value of Kazhdan's `GetIsoValue`: the average of `chi` over the nodes carrying a
    /// normal, weighted by the length of that normal; a leaf's value is `chi` at its centre
    /// (coarser depths and its own only), an inner node's the mean of its eight children's
    /// values (children without normals count as zero, as in Kazhdan's code).
    pub fn iso_value(&self, levels: &[Level]) -> f64 {
        let mut below: Vec<f64> = Vec::new();
        let (mut sum, mut wsum) = (0.0, 0.0);
        for d in (0..levels.len()).rev() {
            let l = &levels[d];
            let res = (1u64 << d) as f64;
            let values: Vec<f64> = (0..l.len())
                .into_par_iter()
                .map(|i| {
                    let o = l.keys[i];
                    if l.refined[i] {
                        let next = &levels[d + 1];
                        let mut s = 0.0;
                        for c in 0..8u32 {
                            let k = [
                                2 * o[0] + (c & 1),
                                2 * o[1] + ((c >> 1) & 1),
                                2 * o[2] + (c >> 2),
                            ];
                            s += below[next.grid.get_u(k).expect("child") as usize];
                        }
                        s / 8.0
                    } else if l.weight[i] > 0.0 {
                        let q = DVec3::new(o[0] as f64 + 0.5, o[1] as f64 + 0.5, o[2] as f64 + 0.5)
                            / res;
                        self.eval(levels, q, false, true).0
                    } else {
                        0.0
                    }
                })
                .collect();
            for (i, &v) in values.iter().enumerate() {
                let w = l.weight[i];
                if w > 0.0 {
                    sum += v * w;
                    wsum += w;
                }
            }
            below = values;
        }
        if wsum > 0.0 {
            sum / wsum
        } else {
            0.5
        }
    }
}
