//! The adaptive octree and the data splatted into it (Kazhdan et al. 2006,
//! "Problem discretization" and "Non-uniform samples"; Kazhdan's
//! `Octree::SetTree`, `_ClipTree` and `EnableMultigrid`).
//!
//! Depth `d` has `2^d` cells per axis over the unit cube; the tree is complete to the *full depth*
//! (5) and refined below it only along the samples: each sample's normal is splatted at a depth
//! chosen from the sampling density (the adaptive splatting of Kazhdan et al. 2006, "Non-uniform
//! samples", which the 2013 code keeps), which creates the nodes it touches. Branches without
//! normals are clipped, then every refined node gets its same-depth neighbours within the B-spline
//! overlap radius (2), so that the functions of a depth can always be expressed on the next finer
//! one (the multigrid's prolongation is exact where it is needed).

use crate::bspline::components;
use crate::grid::SparseGrid;
use glam::DVec3;

/// Kazhdan's `EPSILON`: a second splat at the parent depth is skipped when its weight is this
/// small.
const EPSILON: f64 = 1e-6;

/// One depth of the tree while it is built.
#[derive(Clone, Debug)]
pub struct BuildLevel {
    /// Offsets to node index.
    pub grid: SparseGrid,
    /// The node's integer offsets.
    pub keys: Vec<[u32; 3]>,
    /// Has children.
    pub refined: Vec<bool>,
    /// The splatted (inward) normal field coefficient.
    pub normal: Vec<DVec3>,
    /// Sum of the positions of the samples whose path reaches this node.
    pub pt_sum: Vec<DVec3>,
    /// Their count.
    pub pt_count: Vec<f64>,
}

impl BuildLevel {
    fn new(d: u32) -> BuildLevel {
        BuildLevel {
            grid: SparseGrid::new(1 << d),
            keys: Vec::new(),
            refined: Vec::new(),
            normal: Vec::new(),
            pt_sum: Vec::new(),
            pt_count: Vec::new(),
        }
    }

    fn push(&mut self, o: [u32; 3]) -> u32 {
        let i = self.keys.len() as u32;
        self.grid.insert(o, i);
        self.keys.push(o);
        self.refined.push(false);
        self.normal.push(DVec3::ZERO);
        self.pt_sum.push(DVec3::ZERO);
        self.pt_count.push(0.0);
        i
    }
}

/// The tree under construction: `levels[d]` is depth `d`.
#[derive(Clone, Debug)]
pub struct Builder {
    /// The depths `0..=max_depth`.
    pub levels: Vec<BuildLevel>,
}

/// The cell of depth `d` containing `q` in the unit cube.
#[inline]
pub fn cell(q: DVec3, d: u32) -> [u32; 3] {
    let r = (1u32 << d) as f64;
    let c = |x: f64| ((x * r).floor().max(0.0) as u32).min((1u32 << d) - 1);
    [c(q.x), c(q.y), c(q.z)]
}

impl Builder {
    /// The root alone, with room for depths `0..=max_depth`.
    pub fn new(max_depth: u32) -> Builder {
        let mut levels: Vec<BuildLevel> = (0..=max_depth).map(BuildLevel::new).collect();
        levels[0].push([0, 0, 0]);
        Builder { levels }
    }

    /// Gives node `i` of depth `d` its eight children (no-op when it has them).
    pub fn refine(&mut self, d: u32, i: u32) {
        if self.levels[d as usize].refined[i as usize] {
            return;
        }
        self.levels[d as usize].refined[i as usize] = true;
        let o = self.levels[d as usize].keys[i as usize];
        let next = &mut self.levels[d as usize + 1];
        for c in 0..8u32 {
            next.push([
                2 * o[0] + (c & 1),
                2 * o[1] + ((c >> 1) & 1),
                2 * o[2] + (c >> 2),
            ]);
        }
    }

    /// The node at offset `o` of depth `d`, created (with its ancestors and their siblings)
    /// when missing: Kazhdan's `getNeighbors<true>` / `initChildren`.
    pub fn ensure(&mut self, d: u32, o: [u32; 3]) -> u32 {
        if let Some(i) = self.levels[d as usize].grid.get_u(o) {
            return i;
        }
        let parent = self.ensure(d - 1, [o[0] >> 1, o[1] >> 1, o[2] >> 1]);
        self.refine(d - 1, parent);
        self.levels[d as usize]
            .grid
            .get_u(o)
            .expect("refining the parent creates the child")
    }

    /// Makes depths `0..=full` complete (Kazhdan's `_setFullDepth`).
    pub fn set_full_depth(&mut self, full: u32) {
        for d in 0..full {
            for i in 0..self.levels[d as usize].keys.len() as u32 {
                self.refine(d, i);
            }
        }
    }

    /// Adds `v * B(q)` to the 3x3x3 nodes of depth `d` around the cell of `q` whose B-splines
    /// are nonzero at `q`, creating them (Kazhdan's `_SplatPointData`: the normal field is
    /// represented in the same degree-2 basis, Kazhdan et al. 2006 "Non-uniform samples").
    pub fn splat(&mut self, d: u32, q: DVec3, v: DVec3) {
        let c = cell(q, d);
        let r = (1u32 << d) as f64;
        let w: [[f64; 3]; 3] = [0, 1, 2].map(|a| components(q[a] * r - c[a] as f64));
        let res = 1i64 << d;
        for k in 0..3 {
            for j in 0..3 {
                for i in 0..3 {
                    let o = [
                        c[0] as i64 + i as i64 - 1,
                        c[1] as i64 + j as i64 - 1,
                        c[2] as i64 + k as i64 - 1,
                    ];
                    if o.iter().any(|&x| x < 0 || x >= res) {
                        continue; // outside the cube: an invalid node Kazhdan ignores
                    }
                    let n = self.ensure(d, [o[0] as u32, o[1] as u32, o[2] as u32]);
                    self.levels[d as usize].normal[n as usize] += v * (w[0][i] * w[1][j] * w[2][k]);
                }
            }
        }
    }

    /// Adds the sample `q` to every node on its path from the root to the current leaf
    /// (Kazhdan's screening `PointData`; Kazhdan and Hoppe 2013, "Hierarchical clustering of
    /// point constraints": the samples of a node are replaced
    /// by their centroid and count).
    pub fn add_screening_point(&mut self, q: DVec3) {
        for d in 0..self.levels.len() as u32 {
            let lvl = &mut self.levels[d as usize];
            let Some(i) = lvl.grid.get_u(cell(q, d)) else {
                break;
            };
            lvl.pt_sum[i as usize] += q;
            lvl.pt_count[i as usize] += 1.0;
            if !lvl.refined[i as usize] {
                break;
            }
        }
    }

    /// The child indices of node `i` of depth `d` (only for refined nodes).
    fn children(&self, d: u32, i: u32) -> [u32; 8] {
        let o = self.levels[d as usize].keys[i as usize];
        let next = &self.levels[d as usize + 1].grid;
        let mut out = [0; 8];
        for (c, slot) in out.iter_mut().enumerate() {
            let c = c as u32;
            let k = [
                2 * o[0] + (c & 1),
                2 * o[1] + ((c >> 1) & 1),
                2 * o[2] + (c >> 2),
            ];
            *slot = next.get_u(k).expect("refined node has its children");
        }
        out
    }

    /// Kazhdan's `_ClipTree`: a refined node at depth `>= full` loses its children when no node
    /// below it carries a nonzero normal. Returns the clipped tree (data moved along).
    pub fn clipped(&self, full: u32) -> Builder {
        let depth = self.levels.len() as u32 - 1;
        // has[d][i]: the subtree of node i (itself included) carries a normal.
        let mut has: Vec<Vec<bool>> = self
            .levels
            .iter()
            .map(|l| l.normal.iter().map(|n| *n != DVec3::ZERO).collect())
            .collect();
        for d in (0..depth).rev() {
            for i in 0..self.levels[d as usize].keys.len() as u32 {
                if self.levels[d as usize].refined[i as usize] {
                    let below = self
                        .children(d, i)
                        .iter()
                        .any(|&c| has[d as usize + 1][c as usize]);
                    has[d as usize][i as usize] |= below;
                }
            }
        }
        let mut out = Builder::new(depth);
        out.copy_node(self, 0, 0, 0);
        for d in 0..depth {
            for i in 0..out.levels[d as usize].keys.len() as u32 {
                let o = out.levels[d as usize].keys[i as usize];
                let src = self.levels[d as usize].grid.get_u(o).expect("copied node");
                if !self.levels[d as usize].refined[src as usize] {
                    continue;
                }
                let kids = self.children(d, src);
                if d >= full && !kids.iter().any(|&c| has[d as usize + 1][c as usize]) {
                    continue;
                }
                out.refine(d, i);
                for &c in &kids {
                    let k = self.levels[d as usize + 1].keys[c as usize];
                    let dst = out.levels[d as usize + 1].grid.get_u(k).expect("child");
                    out.copy_node(self, d + 1, c, dst);
                }
            }
        }
        out
    }

    fn copy_node(&mut self, src: &Builder, d: u32, from: u32, to: u32) {
        let (s, t) = (&src.levels[d as usize], &mut self.levels[d as usize]);
        t.normal[to as usize] = s.normal[from as usize];
        t.pt_sum[to as usize] = s.pt_sum[from as usize];
        t.pt_count[to as usize] = s.pt_count[from as usize];
    }

    /// Kazhdan's `EnableMultigrid`: from the finest depth up, every refined node gets all its
    /// same-depth neighbours within the overlap radius 2 (those inside the cube).
    pub fn close_neighbourhoods(&mut self) {
        let depth = self.levels.len() as u32 - 1;
        for d in (0..depth).rev() {
            let res = 1i64 << d;
            let refined: Vec<[u32; 3]> = {
                let l = &self.levels[d as usize];
                (0..l.keys.len())
                    .filter(|&i| l.refined[i])
                    .map(|i| l.keys[i])
                    .collect()
            };
            for o in refined {
                for dz in -2..=2i64 {
                    for dy in -2..=2i64 {
                        for dx in -2..=2i64 {
                            let n = [o[0] as i64 + dx, o[1] as i64 + dy, o[2] as i64 + dz];
                            if n.iter().all(|&c| (0..res).contains(&c)) {
                                self.ensure(d, [n[0] as u32, n[1] as u32, n[2] as u32]);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The density estimate at depth 0 (Kazhdan's `_AddWeightContribution` /
/// `_GetSamplesPerNode` at the splat depth geogram's wrapper passes, 0): eight coefficients on
/// the root and its `+1` neighbours (the `-1` ones lie outside Kazhdan's tree root).
#[derive(Clone, Debug, Default)]
pub struct Density {
    coeff: [f64; 8],
}

/// `1 / sum of the squared component values at the cell centre` (Kazhdan's `GetScaleValue<2>`):
/// the density of a plane of samples evaluated on the plane.
fn scale_value() -> f64 {
    let c = components(0.5);
    1.0 / c.iter().map(|v| v * v).sum::<f64>()
}

#[inline]
fn root_weights(q: DVec3) -> [f64; 8] {
    let f = |x: f64| {
        let c = components(x);
        [c[1], c[2]]
    };
    let (wx, wy, wz) = (f(q.x), f(q.y), f(q.z));
    let mut out = [0.0; 8];
    for (k, o) in out.iter_mut().enumerate() {
        *o = wx[k & 1] * wy[(k >> 1) & 1] * wz[k >> 2];
    }
    out
}

impl Density {
    /// Splats every sample with weight `1 / samples_per_node`.
    pub fn new(points: &[DVec3], samples_per_node: f64) -> Density {
        let s = scale_value() / samples_per_node;
        let mut coeff = [0.0; 8];
        for q in points {
            let w = root_weights(*q);
            for k in 0..8 {
                coeff[k] += s * w[k];
            }
        }
        Density { coeff }
    }

    /// The estimated samples per root node at `q`.
    pub fn at(&self, q: DVec3) -> f64 {
        let w = root_weights(q);
        (0..8).map(|k| w[k] * self.coeff[k]).sum()
    }
}

/// The fractional splat depth and the sample's weight (Kazhdan's `_GetSampleDepthAndWeight`,
/// Kazhdan et al. 2006 "Non-uniform samples": the depth at which a node holds about
/// `samples_per_node` samples, `log_4` of the density since the samples lie on a surface; weight
/// `4^-depth`).
pub fn sample_depth_and_weight(density: f64) -> (f64, f64) {
    // Kazhdan walks to the parent when the density is below one sample; at the root there is
    // no parent inside the cube, so the logarithm is extended below zero (clamped by the caller).
    let depth = density.max(f64::MIN_POSITIVE).ln() / 4f64.ln();
    (depth, 4f64.powf(-depth))
}

/// Splats the normal of one sample at its (fractional) depth, split between the two enclosing
/// integer depths (Kazhdan's `_SplatPointData` with the density), and returns its weight.
pub fn splat_sample(tree: &mut Builder, density: &Density, q: DVec3, n: DVec3) -> f64 {
    let max = tree.levels.len() as u32 - 1;
    let (depth, weight) = sample_depth_and_weight(density.at(q));
    let depth = depth.clamp(0.0, max as f64);
    let mut top = depth.ceil();
    let mut dx = 1.0 - (top - depth);
    if top <= 0.0 {
        top = 0.0;
        dx = 1.0;
    }
    let top = top as u32;
    tree.ensure(top, cell(q, top));
    let v = n * (weight * 8f64.powi(top as i32) * dx);
    tree.splat(top, q, v);
    if (1.0 - dx).abs() > EPSILON {
        let v = n * (weight * 8f64.powi(top as i32 - 1) * (1.0 - dx));
        tree.splat(top - 1, q, v);
    }
    weight
}
