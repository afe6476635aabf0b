//! The finished octree, depth by depth, in the order the solver sweeps it (by `z`, then `y`,
//! then `x`, as Kazhdan's `SortedTreeNodes` slices), and the inter-depth transfer of
//! coefficients (prolongation and its transpose, the restriction).

use crate::bspline::refine;
use crate::grid::SparseGrid;
use crate::tree::Builder;
use glam::DVec3;
use rayon::prelude::*;

/// An aggregated screening sample of one node (Kazhdan and Hoppe 2013, section "Hierarchical
/// clustering of point constraints"; Kazhdan's `PointData`).
#[derive(Copy, Clone, Debug)]
pub struct ScreenPoint {
    /// The centroid of the node's samples, unit cube.
    pub pos: DVec3,
    /// The screening weight `alpha * count * 2^depth`.
    pub w: f64,
}

/// One depth of the finished tree.
#[derive(Clone, Debug)]
pub struct Level {
    /// The depth.
    pub d: u32,
    /// Offsets to node index.
    pub grid: SparseGrid,
    /// Node offsets, sorted by `(z, y, x)`.
    pub keys: Vec<[u32; 3]>,
    /// Has children.
    pub refined: Vec<bool>,
    /// Splatted normal field coefficient (inward).
    pub normal: Vec<DVec3>,
    /// Iso-value weight (the length of the splatted normal; Kazhdan's `nodeWeights`).
    pub weight: Vec<f64>,
    /// The screening samples of this depth.
    pub points: Vec<ScreenPoint>,
}

impl Level {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// No nodes at this depth.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The node at signed offset `o`, if any.
    #[inline]
    pub fn at(&self, o: [i64; 3]) -> Option<u32> {
        self.grid.get(o)
    }
}

/// Sorts the builder's depths into [`Level`]s, with the screening weight
/// `alpha * count * 2^d` (Kazhdan's `adaptiveExponent` 1) and the iso weights.
pub fn finish(tree: Builder, alpha: f64) -> Vec<Level> {
    tree.levels
        .into_iter()
        .enumerate()
        .map(|(d, b)| {
            let mut order: Vec<u32> = (0..b.keys.len() as u32).collect();
            order.sort_unstable_by_key(|&i| {
                let k = b.keys[i as usize];
                (k[2], k[1], k[0])
            });
            let mut grid = SparseGrid::new(1 << d);
            let keys: Vec<[u32; 3]> = order.iter().map(|&i| b.keys[i as usize]).collect();
            for (n, k) in keys.iter().enumerate() {
                grid.insert(*k, n as u32);
            }
            let pick = |i: &u32| b.normal[*i as usize];
            let normal: Vec<DVec3> = order.iter().map(pick).collect();
            let weight = normal.iter().map(|n| n.length()).collect();
            let refined = order.iter().map(|&i| b.refined[i as usize]).collect();
            let scale = alpha * (1u64 << d) as f64;
            let points = order
                .iter()
                .filter(|&&i| b.pt_count[i as usize] > 0.0)
                .map(|&i| ScreenPoint {
                    pos: b.pt_sum[i as usize] / b.pt_count[i as usize],
                    w: b.pt_count[i as usize] * scale,
                })
                .collect();
            Level {
                d: d as u32,
                grid,
                keys,
                refined,
                normal,
                weight,
                points,
            }
        })
        .collect()
}

/// The depth `d - 1` functions whose refinement contains function `j` of depth `d`, with the
/// weights, per axis: the transpose of [`refine`].
#[inline]
fn parents_1d(j: u32, d: u32) -> ([(u32, f64); 3], usize) {
    let res = 1u32 << d;
    let mut out = [(0u32, 0.0); 3];
    if j >= 1 && j + 2 <= res {
        // Away from the faces: j = 2m is 3/4 of m and 1/4 of m - 1, j = 2m + 1 is 3/4 of m and
        // 1/4 of m + 1 (the mask (1, 3, 3, 1) / 4 of `refine`).
        let m = j >> 1;
        out[0] = (m, 0.75);
        out[1] = if j & 1 == 0 {
            (m - 1, 0.25)
        } else {
            (m + 1, 0.25)
        };
        return (out, 2);
    }
    let mut n = 0;
    let pres = 1i64 << (d - 1);
    for k in (j as i64 >> 1) - 1..=(j as i64 >> 1) + 1 {
        if k < 0 || k >= pres {
            continue;
        }
        let (c, m) = refine(k as u32, d);
        if let Some(e) = c[..m].iter().find(|e| e.0 == j) {
            out[n] = (k as u32, e.1);
            n += 1;
        }
    }
    (out, n)
}

/// The parents of node `o` of depth `d` (which must be `>= 1`) that exist, with the 3D
/// two-scale weights, passed to `f`.
#[inline]
pub fn for_parents(coarse: &Level, o: [u32; 3], d: u32, mut f: impl FnMut(u32, f64)) {
    let (px, nx) = parents_1d(o[0], d);
    let (py, ny) = parents_1d(o[1], d);
    let (pz, nz) = parents_1d(o[2], d);
    for &(z, wz) in &pz[..nz] {
        for &(y, wy) in &py[..ny] {
            for &(x, wx) in &px[..nx] {
                if let Some(i) = coarse.grid.get_u([x, y, z]) {
                    f(i, wx * wy * wz);
                }
            }
        }
    }
}

/// Prolongation (Kazhdan's `_UpSample`): adds to `fine` (depth `d`) the coarse coefficients
/// (depth `d - 1`) expressed in the finer basis, on the finer nodes that exist.
pub fn prolong<T>(coarse: &Level, fine: &Level, src: &[T], dst: &mut [T])
where
    T: Copy + Send + Sync + std::ops::AddAssign + std::ops::Mul<f64, Output = T>,
{
    dst.par_iter_mut().enumerate().for_each(|(j, out)| {
        for_parents(coarse, fine.keys[j], fine.d, |i, w| {
            *out += src[i as usize] * w
        });
    });
}

/// Restriction (Kazhdan's `_DownSample`, the transpose of [`prolong`]): adds the finer
/// constraints (depth `d`) to the coarser functions they refine.
pub fn restrict(coarse: &Level, fine: &Level, src: &[f64], dst: &mut [f64]) {
    for (j, &v) in src.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        for_parents(coarse, fine.keys[j], fine.d, |i, w| {
            dst[i as usize] += v * w
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast interior path of [`parents_1d`] is the transpose of [`refine`].
    #[test]
    fn parents_are_the_transpose_of_refine() {
        for d in 1..8u32 {
            let res = 1u32 << d;
            let mut want: Vec<Vec<(u32, f64)>> = vec![Vec::new(); res as usize];
            for k in 0..res / 2 {
                let (c, m) = refine(k, d);
                for &(j, w) in &c[..m] {
                    want[j as usize].push((k, w));
                }
            }
            for j in 0..res {
                let (p, n) = parents_1d(j, d);
                let mut got = p[..n].to_vec();
                got.sort_by_key(|e| e.0);
                want[j as usize].sort_by_key(|e| e.0);
                assert_eq!(got, want[j as usize], "depth {d} function {j}");
            }
        }
    }
}
