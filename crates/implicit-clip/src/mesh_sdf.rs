//! [`MeshSdf`]: the signed distance to a closed triangle mesh, robust to small defects.
//!
//! - **Distance**: the exact unsigned distance to the nearest triangle, found with the
//!   bounding-volume hierarchy [`geometry::bvh::Bvh`] and the closest-point routine
//!   [`geometry::surface::closest_point_on_triangle`].
//! - **Sign**: the generalised winding number `w(p)` of Jacobson, Kavan and Sorkine-Hornung
//!   (2013), "Robust inside-outside segmentation using generalized winding numbers": the sum of
//!   the signed solid angles of the triangles seen from `p` over `4 pi` (Van Oosterom–Strackee
//!   formula); `p` is inside iff `w(p) > 1/2`. For a closed outward mesh `w` is 1 inside and
//!   0 outside; for a mesh with small holes, a few flipped triangles or duplicated patches it
//!   stays close to those values away from the defects, which is what makes the sign robust.
//! - **Fast winding numbers**: the hierarchical approximation of Barill, Dickson, Schmidt, Levin
//!   and Jacobson (2018), "Fast winding numbers for soups and clouds", over the same tree: each
//!   node stores the area-weighted normal sum `N = sum a_t n_t` of its triangles, their
//!   area-weighted centroid `c` and the radius `r` of the ball about `c` that contains its box;
//!   a node with `|p - c| > beta r` contributes its far-field expansion, nearer nodes are
//!   opened and their leaves summed exactly. The expansion, the Taylor series of the kernel
//!   `K(r) = r / |r|^3` about `c` to its second derivatives, is, with `r = c - p`, the dipole
//!   `N . r / |r|^3` plus `M : (I / |r|^3 - 3 r r^T / |r|^5)` where
//!   `M = sum_t a_t n_t (c_t - c)^T` (`c_t` the triangle centroids; exact per triangle to this
//!   order because `a_t (c_t - c)` is the
//!   triangle's exact first moment), plus the third-order term
//!   `1/2 sum_ijk C_ijk d^2 K_i / dr_j dr_k` with `C_i = sum_t n_t,i int_t (x - c)(x - c)^T dA`
//!   (the triangles' exact second moments), all over `4 pi`; Barill et al. call this their
//!   order-2 expansion (terms up to the third derivatives of the Green's function).
//!   Measured at `beta = 2` ([`MeshSdf::DEFAULT_BETA`]), points away from the surface:
//!   `|fast - exact| <= 2.1e-3` on an icosphere of 1280 triangles, `<= 3.3e-3` on the shared
//!   bunny-3k, spot and 3holes meshes (the dipole term alone errs by `2.3e-2`, with the
//!   second-order term by `5e-2`: the series must be taken to the third derivatives to pay
//!   off at this `beta`). Larger `beta` is more accurate and slower.
//!
//! The sign is forced to *outside* beyond the mesh's bounding box, so that [`Implicit::bbox`]'s
//! contract holds even for broken meshes whose winding number does not vanish far away.
//!
//! Cost: build `O(T log T)`; a query is `O(log T)` nodes for the distance and, for the
//! winding number, the nodes near `p` at the `beta` scale (a few hundred on typical meshes).

use crate::Implicit;
use geometry::bvh::{box_dist2, Bvh};
use geometry::solid_angle;
use glam::{DMat3, DVec3};

use std::f64::consts::PI;
use std::fmt;

/// Why a [`MeshSdf`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshSdfError {
    /// The mesh has no triangles.
    Empty,
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// 0-based triangle index.
        triangle: usize,
        /// The offending index.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A vertex used by a triangle has a NaN or infinite coordinate.
    BadVertex {
        /// 0-based vertex index.
        vertex: usize,
        /// Its position.
        position: DVec3,
    },
    /// The accuracy parameter `beta` is not finite and at least 1.
    BadBeta {
        /// The value given.
        beta: f64,
    },
    /// More triangles than `u32` indices.
    TooManyTriangles {
        /// The number of triangles.
        triangles: usize,
    },
}

impl fmt::Display for MeshSdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshSdfError::Empty => write!(f, "mesh SDF: the mesh has no triangles"),
            MeshSdfError::IndexOutOfRange {
                triangle,
                index,
                vertices,
            } => write!(
                f,
                "mesh SDF: triangle {triangle} refers to vertex {index}, but there are only \
                 {vertices} vertices"
            ),
            MeshSdfError::BadVertex { vertex, position } => write!(
                f,
                "mesh SDF: vertex {vertex} has a non-finite position {position}"
            ),
            MeshSdfError::BadBeta { beta } => write!(
                f,
                "mesh SDF: accuracy parameter beta = {beta} is not finite and >= 1"
            ),
            MeshSdfError::TooManyTriangles { triangles } => write!(
                f,
                "mesh SDF: {triangles} triangles exceed the u32 index range"
            ),
        }
    }
}

impl std::error::Error for MeshSdfError {}

/// Far-field data of a tree node.
#[derive(Copy, Clone, Debug, PartialEq)]
struct Dipole {
    /// Area-weighted centroid of the node's triangles.
    centre: DVec3,
    /// Sum of the area-weighted normals `(b - a) x (c - a) / 2`.
    normal: DVec3,
    /// Second-order term `sum_t a_t n_t (c_t - centre)^T` (`c_t` the triangle centroids:
    /// exact first moments of the triangles about `centre`).
    moment: DMat3,
    /// Third-order term: `third[i] = sum_t n_t,i int_t (x - centre)(x - centre)^T dA`
    /// (`n_t` the unit normal; exact second moments of the triangles).
    third: [DMat3; 3],
    /// `(beta * r)^2`, `r` the radius of the ball about `centre` containing the node's box.
    far2: f64,
}

/// The closest point of a mesh to a query: see [`MeshSdf::closest`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Closest {
    /// The closest point on the surface.
    pub point: DVec3,
    /// The triangle it lies on (index into the mesh's triangle list).
    pub triangle: u32,
    /// The (unsigned) distance.
    pub distance: f64,
}

/// The signed distance to a triangle mesh (negative inside), signed by the fast generalised
/// winding number; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct MeshSdf {
    bvh: Bvh,
    /// Triangle corners, by triangle index.
    tris: Vec<[DVec3; 3]>,
    /// Triangle corners in leaf order (`bvh.order()`), for the winding-number sums.
    leaf_tris: Vec<[DVec3; 3]>,
    /// Far-field data per node.
    dipoles: Vec<Dipole>,
    beta: f64,
    lo: DVec3,
    hi: DVec3,
}

impl MeshSdf {
    /// The default accuracy parameter of the fast winding number (Barill et al. 2018).
    pub const DEFAULT_BETA: f64 = 2.0;

    /// Builds the tree and the far-field data over the mesh `(vertices, triangles)`; the
    /// triangles should be counter-clockwise seen from outside (normal `(b - a) x (c - a)`
    /// pointing out). The mesh need not be perfectly closed or consistent (see the module
    /// docs); degenerate triangles are accepted.
    ///
    /// Errors: no triangles, an index out of range, a non-finite vertex used by a triangle.
    pub fn new(vertices: &[DVec3], triangles: &[[u32; 3]]) -> Result<MeshSdf, MeshSdfError> {
        MeshSdf::with_beta(vertices, triangles, MeshSdf::DEFAULT_BETA)
    }

    /// [`MeshSdf::new`] with the accuracy parameter `beta >= 1` of the fast winding number
    /// (a node is treated as a dipole beyond `beta` times its radius).
    pub fn with_beta(
        vertices: &[DVec3],
        triangles: &[[u32; 3]],
        beta: f64,
    ) -> Result<MeshSdf, MeshSdfError> {
        if !(beta.is_finite() && beta >= 1.0) {
            return Err(MeshSdfError::BadBeta { beta });
        }
        if triangles.is_empty() {
            return Err(MeshSdfError::Empty);
        }
        if u32::try_from(triangles.len()).is_err() {
            return Err(MeshSdfError::TooManyTriangles {
                triangles: triangles.len(),
            });
        }
        let n = vertices.len();
        let mut tris = Vec::with_capacity(triangles.len());
        for (triangle, t) in triangles.iter().enumerate() {
            let mut c = [DVec3::ZERO; 3];
            for (k, &index) in t.iter().enumerate() {
                let Some(&p) = vertices.get(index as usize) else {
                    return Err(MeshSdfError::IndexOutOfRange {
                        triangle,
                        index,
                        vertices: n,
                    });
                };
                if !p.is_finite() {
                    return Err(MeshSdfError::BadVertex {
                        vertex: index as usize,
                        position: p,
                    });
                }
                c[k] = p;
            }
            tris.push(c);
        }
        let boxes: Vec<(DVec3, DVec3)> = tris
            .iter()
            .map(|[a, b, c]| (a.min(*b).min(*c), a.max(*b).max(*c)))
            .collect();
        let bvh = Bvh::build(&boxes, [true; 3]);
        let leaf_tris: Vec<[DVec3; 3]> = bvh.order().iter().map(|&i| tris[i as usize]).collect();
        let dipoles = dipoles(&bvh, &leaf_tris, beta);
        let (lo, hi) = bvh
            .bounds()
            .unwrap_or((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)));
        Ok(MeshSdf {
            bvh,
            tris,
            leaf_tris,
            dipoles,
            beta,
            lo,
            hi,
        })
    }

    /// The accuracy parameter of the fast winding number.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Number of triangles.
    pub fn num_triangles(&self) -> usize {
        self.tris.len()
    }

    /// The closest point of the surface to `p` (exact up to rounding); `None` for a NaN `p`.
    pub fn closest(&self, p: DVec3) -> Option<Closest> {
        let (t, point, d2) = geometry::closest_on_triangles(&self.bvh, &self.tris, p)?;
        Some(Closest {
            point,
            triangle: t,
            distance: d2.sqrt(),
        })
    }

    /// The unsigned distance from `p` to the surface (NaN for a NaN `p`).
    pub fn unsigned_distance(&self, p: DVec3) -> f64 {
        self.closest(p).map_or(f64::NAN, |c| c.distance)
    }

    /// The generalised winding number at `p` by the exact sum over all triangles (`O(T)`; a
    /// reference for [`MeshSdf::winding_number`]).
    pub fn winding_number_exact(&self, p: DVec3) -> f64 {
        geometry::winding_number(&self.tris, p)
    }

    /// The generalised winding number at `p` by the hierarchical dipole approximation (Barill
    /// et al. 2018, first order, accuracy parameter [`MeshSdf::beta`]).
    pub fn winding_number(&self, p: DVec3) -> f64 {
        let nodes = self.bvh.nodes();
        if nodes.is_empty() {
            return 0.0;
        }
        let mut total = 0.0;
        let mut stack: [u32; 64] = [0; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let k = stack[top] as usize;
            let n = &nodes[k];
            let dp = &self.dipoles[k];
            let d = dp.centre - p;
            let r2 = d.length_squared();
            if r2 > dp.far2 {
                // far: dipole N . r / |r|^3 plus the second-order term
                // M : (I / |r|^3 - 3 r r^T / |r|^5), r = c - p (solid angle units)
                let inv3 = 1.0 / (r2 * r2.sqrt());
                let m = &dp.moment;
                let trace = m.x_axis.x + m.y_axis.y + m.z_axis.z;
                // r . (M r): M's rows are the normal components, columns the offsets
                let rmr = d.dot(*m * d);
                // 1/2 sum_ijk C_ijk d_j d_k K_i(r): with C_i symmetric,
                // -3 / |r|^5 (2 sum_i (C_i r)_i + sum_i tr(C_i) r_i) + 15 / |r|^7 sum_i r_i r.C_i r
                let (mut lin, mut cub) = (0.0, 0.0);
                for (i, ci) in dp.third.iter().enumerate() {
                    let cr = *ci * d;
                    lin += 2.0 * cr[i] + (ci.x_axis.x + ci.y_axis.y + ci.z_axis.z) * d[i];
                    cub += d[i] * d.dot(cr);
                }
                let third = 0.5 * inv3 / r2 * (-3.0 * lin + 15.0 * cub / r2);
                total += inv3 * (dp.normal.dot(d) + trace - 3.0 * rmr / r2) + third;
                continue;
            }
            if n.count > 0 {
                let range = n.first as usize..(n.first + n.count) as usize;
                for [a, b, c] in &self.leaf_tris[range] {
                    total += solid_angle(*a - p, *b - p, *c - p);
                }
                continue;
            }
            // inner node: left child next, right child at `first` (depth < 64: median split)
            if top + 2 <= stack.len() {
                stack[top] = n.first;
                stack[top + 1] = (k + 1) as u32;
                top += 2;
            }
        }
        total / (4.0 * PI)
    }

    /// Inside the volume (fast winding number above 1/2, and within the bounding box)?
    pub fn inside(&self, p: DVec3) -> bool {
        self.in_box(p) && self.winding_number(p) > 0.5
    }

    /// Within the closed bounding box of the triangles (false for NaN).
    #[inline]
    fn in_box(&self, p: DVec3) -> bool {
        box_dist2(p, self.lo, self.hi) == 0.0
    }
}

/// Far-field data of every node: children come after their parent in the node array, so a
/// reverse sweep sees the children first.
fn dipoles(bvh: &Bvh, leaf_tris: &[[DVec3; 3]], beta: f64) -> Vec<Dipole> {
    let nodes = bvh.nodes();
    // (area, area * centroid, area-weighted normal, sum of (area-weighted normal) c^T) about
    // the leaf's box centre (shifted when merged, to limit cancellation)
    #[derive(Copy, Clone)]
    struct Sums {
        area: f64,
        ac: DVec3,
        normal: DVec3,
        /// `sum_t a_t n_t (c_t - origin)^T`
        s: DMat3,
        /// `sum_t n_t,i int_t (x - origin)(x - origin)^T dA`
        c: [DMat3; 3],
        origin: DVec3,
    }
    // n c^T
    let outer = |n: DVec3, c: DVec3| DMat3::from_cols(n * c.x, n * c.y, n * c.z);
    // the tensors about `o` from those about `o + shift`: (x - o) = (x - o') + shift
    let moved = |sm: &Sums, shift: DVec3| -> [DMat3; 3] {
        let mut c = sm.c;
        for (i, ci) in c.iter_mut().enumerate() {
            let m = sm.s.row(i);
            *ci += outer(m, shift) + outer(shift, m) + outer(shift, shift) * sm.normal[i];
        }
        c
    };
    let mut sums = vec![
        Sums {
            area: 0.0,
            ac: DVec3::ZERO,
            normal: DVec3::ZERO,
            s: DMat3::ZERO,
            c: [DMat3::ZERO; 3],
            origin: DVec3::ZERO,
        };
        nodes.len()
    ];
    for k in (0..nodes.len()).rev() {
        let n = &nodes[k];
        let origin = (n.lo + n.hi) * 0.5;
        sums[k] = if n.count > 0 {
            let range = n.first as usize..(n.first + n.count) as usize;
            let mut acc = Sums {
                area: 0.0,
                ac: DVec3::ZERO,
                normal: DVec3::ZERO,
                s: DMat3::ZERO,
                c: [DMat3::ZERO; 3],
                origin,
            };
            for [p, q, r] in &leaf_tris[range] {
                let nrm = 0.5 * (*q - *p).cross(*r - *p);
                let area = nrm.length();
                let c = (*p + *q + *r) / 3.0;
                acc.area += area;
                acc.ac += area * c;
                acc.normal += nrm;
                acc.s += outer(nrm, c - origin);
                // int (x - o)(x - o)^T dA / area = sum_v (v - c)(v - c)^T / 12 + (c - o)(c - o)^T
                let (ep, eq, er, co) = (*p - c, *q - c, *r - c, c - origin);
                let second =
                    (outer(ep, ep) + outer(eq, eq) + outer(er, er)) * (1.0 / 12.0) + outer(co, co);
                for i in 0..3 {
                    acc.c[i] += second * nrm[i];
                }
            }
            acc
        } else {
            let (l, r) = (sums[k + 1], sums[n.first as usize]);
            // sum a n (c - o)^T = sum a n (c - o')^T + N (o' - o)^T
            let (lc, rc) = (moved(&l, l.origin - origin), moved(&r, r.origin - origin));
            Sums {
                area: l.area + r.area,
                ac: l.ac + r.ac,
                normal: l.normal + r.normal,
                s: l.s
                    + outer(l.normal, l.origin - origin)
                    + r.s
                    + outer(r.normal, r.origin - origin),
                c: [lc[0] + rc[0], lc[1] + rc[1], lc[2] + rc[2]],
                origin,
            }
        };
    }
    nodes
        .iter()
        .zip(&sums)
        .map(|(n, sm)| {
            let (area, ac, normal) = (sm.area, sm.ac, sm.normal);
            let centre = if area > 0.0 {
                ac / area
            } else {
                (n.lo + n.hi) * 0.5
            };
            // the ball about `centre` containing the box; the centroid lies in the box
            let r = (centre - n.lo).abs().max((n.hi - centre).abs()).length();
            let far = beta * r;
            Dipole {
                centre,
                normal,
                moment: sm.s + outer(normal, sm.origin - centre),
                third: moved(sm, sm.origin - centre),
                far2: far * far,
            }
        })
        .collect()
}

impl Implicit for MeshSdf {
    /// The signed distance: `-d` where the fast winding number exceeds 1/2 inside the
    /// bounding box, `+d` elsewhere (NaN for a NaN `p`).
    fn value(&self, p: DVec3) -> f64 {
        let d = self.unsigned_distance(p);
        if d > 0.0 && self.inside(p) {
            -d
        } else {
            d
        }
    }

    /// `(p - closest) / d` times the sign; `None` on the surface (`d = 0`) or for NaN.
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        let c = self.closest(p)?;
        if !(c.distance > 0.0 && c.distance.is_finite()) {
            return None;
        }
        let g = (p - c.point) / c.distance;
        Some(if self.inside(p) { -g } else { g })
    }

    /// The bounding box of the triangles.
    fn bbox(&self) -> (DVec3, DVec3) {
        (self.lo, self.hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors() {
        let v = [DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(MeshSdf::new(&v, &[]).unwrap_err(), MeshSdfError::Empty);
        assert_eq!(
            MeshSdf::new(&v, &[[0, 1, 3]]).unwrap_err(),
            MeshSdfError::IndexOutOfRange {
                triangle: 0,
                index: 3,
                vertices: 3
            }
        );
        let bad = [DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0), DVec3::Y];
        assert!(matches!(
            MeshSdf::new(&bad, &[[0, 1, 2]]),
            Err(MeshSdfError::BadVertex { vertex: 1, .. })
        ));
        assert!(matches!(
            MeshSdf::with_beta(&v, &[[0, 1, 2]], 0.5),
            Err(MeshSdfError::BadBeta { .. })
        ));
    }
}
