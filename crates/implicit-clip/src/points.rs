//! Oriented point clouds: readers ([`read_points`]: PLY, `.xyz`) and a fast implicit surface
//! reconstruction ([`ImlsSurface`]).
//!
//! # Readers
//!
//! The readers and their error are `mesh-io`'s ([`mesh_io::points`]), re-exported here:
//!
//! - PLY ([`parse_ply`]): `ascii`, `binary_little_endian` and `binary_big_endian`; the element
//!   `vertex` must have the properties `x y z nx ny nz`, of any scalar type (`float` and
//!   `double` in practice), in any order; other properties (colours, confidence, lists) and
//!   other elements (faces, ...) are skipped. ASCII bodies have one element instance a line.
//!   The reading is `mesh-io`'s PLY reader (`mesh_io::ply::for_each_vertex`).
//! - `.xyz` ([`parse_xyz`]): one point a line, `x y z nx ny nz` separated by white space;
//!   further numbers on a line are ignored; empty lines and lines starting with `#` skipped.
//!
//! Every problem is a [`PointsError`] naming the file and the 1-based line (text) or the
//! element (binary, e.g. `vertex 17`). Nothing here panics on bad input.
//!
//! # Reconstruction: implicit moving least squares
//!
//! [`ImlsSurface`] is the *implicit moving least squares* (IMLS) surface of Shen, O'Brien and
//! Shewchuk (2004, "Interpolating and approximating implicit surfaces from polygon soup") in
//! the point-set form analysed by Kolluri (2008, "Provably good moving least squares"):
//!
//! ```text
//! f(x) = sum_i w_i(x) n_i . (x - p_i) / sum_i w_i(x),    w_i(x) = exp(-|x - p_i|^2 / h^2)
//! ```
//!
//! a weighted average of the signed distances from `x` to the tangent planes of the points,
//! negative inside for outward normals. `h` is `h_factor` (default 0.75) times the mean, over
//! the points, of the mean distance to their `k = 8` nearest neighbours; weights are cut off
//! at `3h` (relative weight `e^-9`). Beyond `3h` from every point, `f(x) = n_j . (x - p_j)` for
//! the nearest point `p_j` (the distance to its tangent plane), so the sign stays defined
//! everywhere; outside the points' box grown by `3h` ([`Implicit::bbox`]) the value is the
//! distance to the nearest point (positive). The gradient is the analytic derivative of `f`
//! (of the fallback `n_j` beyond `3h`).
//!
//! Both queries use a bounding-volume hierarchy of the points ([`geometry::bvh::Bvh`], median
//! splits: a k-d tree with boxes): building is `O(n log n)` plus `n` 8-nearest-neighbour
//! queries (in parallel), an evaluation visits the points within `3h` (about 60 for `h` equal
//! to the neighbour spacing).
//!
//! Orientation: the normals are checked against the divergence theorem,
//! `sum_i s_i^2 n_i . (p_i - c) ~ 3 vol > 0` for outward normals of a closed surface (`s_i`
//! the local spacing as an area weight, `c` the centroid); if the sum is negative all normals
//! are reversed ([`ImlsSurface::flipped`]). Clouds whose normals are *inconsistently* oriented
//! (some in, some out) are not repaired: their reconstruction is wrong near the bad normals.
//!
//! ## Limits versus screened Poisson
//!
//! The thesis used CGAL's Poisson reconstruction; screened Poisson (Kazhdan and Hoppe 2013)
//! solves a global sparse linear system for an indicator function whose gradient fits the
//! normals. Compared with it, IMLS is local: no linear solve, build time dominated by the
//! neighbour search, exact evaluation at any point, but
//! - it does not close holes or fill large gaps in the sampling: where the nearest points are
//!   farther apart than about `2h` the zero set may have holes or spurious sheets (Poisson
//!   always returns a watertight surface);
//! - the sign far from the points (beyond `3h`) is that of the nearest tangent plane, which
//!   can be wrong near thin features or deep concavities, and the zero set is smoothed at the
//!   scale `h` (sharp features rounded, thin parts thinner than `~h` may vanish);
//! - it needs consistently oriented normals (Poisson does too, but is more tolerant of noise
//!   in them);
//! - `f` approximates a signed distance only near the surface (within `~h`); it is not a
//!   distance field farther away.

use crate::Implicit;
use geometry::bvh::{box_dist2, Bvh};
use glam::DVec3;
use rayon::prelude::*;

pub use mesh_io::points::{parse_ply, parse_xyz, read_points, OrientedPoints, PointsError};

// ---------------------------------------------------------------------------------------------
// reconstruction

/// Parameters of [`ImlsSurface`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ImlsParams {
    /// Neighbours per point for the local spacing (default 8).
    pub k: usize,
    /// `h` = `h_factor` times the mean neighbour distance (default 0.75).
    pub h_factor: f64,
    /// Weight cut-off radius in units of `h` (default 3).
    pub cutoff: f64,
    /// Reverse all normals when they point inward on the whole (default true).
    pub orient: bool,
}

impl Default for ImlsParams {
    fn default() -> ImlsParams {
        ImlsParams {
            k: 8,
            h_factor: 0.75,
            cutoff: 3.0,
            orient: true,
        }
    }
}

/// The IMLS implicit surface of an oriented point cloud; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct ImlsSurface {
    bvh: Bvh,
    /// Points and unit normals in leaf order.
    leaf_pts: Vec<DVec3>,
    leaf_nrm: Vec<DVec3>,
    /// The same by original index (the nearest-point query hands out item indices).
    pts: Vec<DVec3>,
    nrm: Vec<DVec3>,
    spacing: f64,
    h: f64,
    inv_h2: f64,
    cutoff2: f64,
    flipped: bool,
    lo: DVec3,
    hi: DVec3,
}

/// The `k` smallest squared distances from `p` to the points (leaf order), ascending, into
/// `best` (length `k`, prefilled with infinity): a near-child-first traversal with pruning.
fn knn(bvh: &Bvh, pts: &[DVec3], p: DVec3, best: &mut [f64]) {
    let nodes = bvh.nodes();
    let Some(root) = nodes.first() else { return };
    let k = best.len();
    if k == 0 {
        return;
    }
    let mut stack: [(u32, f64); 64] = [(0, 0.0); 64];
    stack[0] = (0, box_dist2(p, root.lo, root.hi));
    let mut top = 1usize;
    while top > 0 {
        top -= 1;
        let (mut n, mut bd) = stack[top];
        loop {
            if bd > best[k - 1] {
                break;
            }
            let node = &nodes[n as usize];
            if node.count > 0 {
                for q in &pts[node.first as usize..(node.first + node.count) as usize] {
                    let d2 = (*q - p).length_squared();
                    if d2 < best[k - 1] {
                        let mut j = k - 1;
                        while j > 0 && best[j - 1] > d2 {
                            best[j] = best[j - 1];
                            j -= 1;
                        }
                        best[j] = d2;
                    }
                }
                break;
            }
            let (l, r) = (n + 1, node.first);
            let (nl, nr) = (&nodes[l as usize], &nodes[r as usize]);
            let (dl, dr) = (box_dist2(p, nl.lo, nl.hi), box_dist2(p, nr.lo, nr.hi));
            let (near, dn, far, df) = if dr < dl {
                (r, dr, l, dl)
            } else {
                (l, dl, r, dr)
            };
            if df <= best[k - 1] && top < stack.len() {
                stack[top] = (far, df);
                top += 1;
            }
            n = near;
            bd = dn;
        }
    }
}

impl ImlsSurface {
    /// The reconstruction with the default [`ImlsParams`].
    pub fn new(cloud: &OrientedPoints) -> Result<ImlsSurface, PointsError> {
        ImlsSurface::with_params(cloud, ImlsParams::default())
    }

    /// The reconstruction of `cloud` (normals outward, any non-zero length).
    ///
    /// Errors: no points, fewer than 2 distinct points, points and normals of different
    /// numbers, a non-finite position or normal, a zero normal (naming the point), parameters
    /// out of range (`k >= 1`, `h_factor > 0`, `cutoff >= 1`, finite).
    pub fn with_params(
        cloud: &OrientedPoints,
        params: ImlsParams,
    ) -> Result<ImlsSurface, PointsError> {
        let n = cloud.points.len();
        if n == 0 {
            return Err(PointsError::Empty { path: None });
        }
        if cloud.normals.len() != n {
            return Err(PointsError::BadPoint {
                index: n.min(cloud.normals.len()),
                message: format!("{n} points but {} normals", cloud.normals.len()),
            });
        }
        if params.k == 0
            || !(params.h_factor.is_finite() && params.h_factor > 0.0)
            || !(params.cutoff.is_finite() && params.cutoff >= 1.0)
        {
            return Err(PointsError::BadParameter {
                message: format!(
                    "k = {}, h_factor = {}, cutoff = {}: need k >= 1, h_factor > 0, cutoff >= 1",
                    params.k, params.h_factor, params.cutoff
                ),
            });
        }
        if u32::try_from(n).is_err() {
            return Err(PointsError::BadParameter {
                message: format!("{n} points exceed the u32 index range"),
            });
        }
        let mut nrm = Vec::with_capacity(n);
        for (index, (&p, &m)) in cloud.points.iter().zip(&cloud.normals).enumerate() {
            if !p.is_finite() {
                return Err(PointsError::BadPoint {
                    index,
                    message: format!("position {p} is not finite"),
                });
            }
            let len = m.length();
            if !(len.is_finite() && len > 0.0) {
                return Err(PointsError::BadPoint {
                    index,
                    message: format!("normal {m} is zero or not finite"),
                });
            }
            nrm.push(m / len);
        }
        let pts = cloud.points.clone();
        let boxes: Vec<(DVec3, DVec3)> = pts.iter().map(|&p| (p, p)).collect();
        let bvh = Bvh::build(&boxes, [true; 3]);
        let leaf_pts: Vec<DVec3> = bvh.order().iter().map(|&i| pts[i as usize]).collect();
        // local spacing: mean distance to the k nearest other points
        let k = params.k.min(n - 1).max(1);
        let local: Vec<f64> = pts
            .par_iter()
            .map_init(
                || vec![f64::INFINITY; k + 1],
                |best, &p| {
                    best.fill(f64::INFINITY);
                    knn(&bvh, &leaf_pts, p, best);
                    // best[0] is the point itself (or a duplicate of it)
                    let s: f64 = best[1..]
                        .iter()
                        .filter(|d| d.is_finite())
                        .map(|d| d.sqrt())
                        .sum();
                    s / k as f64
                },
            )
            .collect();
        let spacing = local.iter().sum::<f64>() / n as f64;
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(PointsError::BadParameter {
                message: "the points coincide (zero neighbour spacing)".into(),
            });
        }
        let mut flipped = false;
        if params.orient {
            let c = pts.iter().copied().sum::<DVec3>() / n as f64;
            let flux: f64 = pts
                .iter()
                .zip(&nrm)
                .zip(&local)
                .map(|((&p, &m), &s)| s * s * m.dot(p - c))
                .sum();
            if flux < 0.0 {
                flipped = true;
                for m in &mut nrm {
                    *m = -*m;
                }
            }
        }
        let leaf_nrm: Vec<DVec3> = bvh.order().iter().map(|&i| nrm[i as usize]).collect();
        let h = params.h_factor * spacing;
        let cut = params.cutoff * h;
        let (lo, hi) = cloud.bbox();
        Ok(ImlsSurface {
            bvh,
            leaf_pts,
            leaf_nrm,
            pts,
            nrm,
            spacing,
            h,
            inv_h2: 1.0 / (h * h),
            cutoff2: cut * cut,
            flipped,
            lo: lo - DVec3::splat(cut),
            hi: hi + DVec3::splat(cut),
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.pts.len()
    }

    /// No points? (Never true: construction needs points.)
    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    /// The mean neighbour distance of the points.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// The Gaussian width `h`.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Were all normals reversed to point outward?
    pub fn flipped(&self) -> bool {
        self.flipped
    }

    /// The unit normals as used (after the orientation check), by point index.
    pub fn normals(&self) -> &[DVec3] {
        &self.nrm
    }

    /// The nearest point `(index, squared distance)`; `None` for NaN.
    fn nearest(&self, x: DVec3) -> Option<(u32, f64)> {
        let pts = &self.pts;
        self.bvh
            .nearest(x, |i| (pts[i as usize] - x).length_squared())
    }

    /// The value and gradient of `f` at `x` (see the module docs); `(NaN, NaN)` for NaN.
    pub fn value_and_gradient(&self, x: DVec3) -> (f64, DVec3) {
        self.eval(x, true)
    }

    #[inline]
    fn eval(&self, x: DVec3, want_grad: bool) -> (f64, DVec3) {
        let nan = (f64::NAN, DVec3::NAN);
        if box_dist2(x, self.lo, self.hi) > 0.0 {
            // beyond the box: the distance to the nearest point
            let Some((j, d2)) = self.nearest(x) else {
                return nan;
            };
            let d = d2.sqrt();
            let g = if d > 0.0 {
                (x - self.pts[j as usize]) / d
            } else {
                DVec3::ZERO
            };
            return (d, g);
        }
        if x.is_nan() {
            return nan;
        }
        let nodes = self.bvh.nodes();
        let (mut sw, mut swd) = (0.0f64, 0.0f64);
        let (mut gn, mut gd) = (DVec3::ZERO, DVec3::ZERO);
        let mut stack: [u32; 64] = [0; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let k = stack[top] as usize;
            let node = &nodes[k];
            if box_dist2(x, node.lo, node.hi) > self.cutoff2 {
                continue;
            }
            if node.count > 0 {
                let range = node.first as usize..(node.first + node.count) as usize;
                for (p, m) in self.leaf_pts[range.clone()]
                    .iter()
                    .zip(&self.leaf_nrm[range])
                {
                    let d = x - *p;
                    let r2 = d.length_squared();
                    if r2 <= self.cutoff2 {
                        let w = (-r2 * self.inv_h2).exp();
                        let dist = m.dot(d);
                        sw += w;
                        swd += w * dist;
                        if want_grad {
                            let gw = d * (-2.0 * self.inv_h2 * w);
                            gn += gw * dist + *m * w;
                            gd += gw;
                        }
                    }
                }
                continue;
            }
            if top + 2 <= stack.len() {
                stack[top] = node.first;
                stack[top + 1] = (k + 1) as u32;
                top += 2;
            }
        }
        if sw > 0.0 {
            let f = swd / sw;
            (f, (gn - gd * f) / sw)
        } else {
            // no point within the cut-off: the nearest point's tangent plane
            let Some((j, _)) = self.nearest(x) else {
                return nan;
            };
            let m = self.nrm[j as usize];
            (m.dot(x - self.pts[j as usize]), m)
        }
    }
}

impl Implicit for ImlsSurface {
    fn value(&self, p: DVec3) -> f64 {
        self.eval(p, false).0
    }

    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        let (_, g) = self.eval(p, true);
        g.is_finite().then_some(g)
    }

    /// The points' box grown by the cut-off radius `3h`.
    fn bbox(&self) -> (DVec3, DVec3) {
        (self.lo, self.hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reconstruction_errors() {
        let mut c = OrientedPoints {
            points: vec![DVec3::ZERO, DVec3::X],
            normals: vec![DVec3::Z, DVec3::ZERO],
        };
        assert!(matches!(
            ImlsSurface::new(&c),
            Err(PointsError::BadPoint { index: 1, .. })
        ));
        c.normals[1] = DVec3::Z;
        assert!(ImlsSurface::new(&c).is_ok());
        c.points[1] = DVec3::ZERO;
        assert!(matches!(
            ImlsSurface::new(&c),
            Err(PointsError::BadParameter { .. })
        ));
        assert!(matches!(
            ImlsSurface::new(&OrientedPoints::default()),
            Err(PointsError::Empty { .. })
        ));
    }
}
