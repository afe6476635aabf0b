//! The cells (parallel over cells, in Hilbert order of their sites: the stars of consecutive
//! cells then share cache lines): each cell's moments from its surface pieces and the parts of
//! its Voronoi faces inside `V`, and, when asked for, its closed boundary triangulation.

use super::output::{MeshBuilder, VKey};
use super::{crossings_on, Cell, CellMesh, Crossing, Diagram, Flags, Star, Support, Surface};
use super::{PiecePoly, ON_SURFACE};
use geometry::Moments3;
use glam::{DMat3, DVec3};
use rayon::prelude::*;

/// The results of the passes before the cells: the triangulation, the surface pass, the
/// inside flags and the circumcentres (Voronoi vertices).
pub(super) struct Passes<'a> {
    pub(super) d: &'a Diagram,
    pub(super) s: &'a Surface,
    pub(super) f: &'a Flags,
    pub(super) cc: &'a [DVec3],
}

/// A boundary segment of a Voronoi face inside `V`: the face's neighbour `j`, and the
/// segment's ends (identity, position), counter-clockwise about `x_j - x_i`.
type Seg = (u32, VKey, DVec3, VKey, DVec3);

impl Passes<'_> {
    /// Every real cell, by internal id.
    pub(super) fn cells(&self) -> Vec<Cell> {
        (0..self.d.n_real)
            .into_par_iter()
            .map_init(Star::default, |star, i| self.cell(star, i))
            .collect()
    }

    /// Every real cell's boundary triangulation, by internal id.
    pub(super) fn meshes(&self) -> Vec<CellMesh> {
        (0..self.d.n_real)
            .into_par_iter()
            .map_init(Star::default, |star, i| self.cell_mesh(star, i))
            .collect()
    }

    /// Cell `i` is not empty: not a duplicate, and meeting the surface or inside.
    fn live(&self, i: u32) -> bool {
        let (s, f) = (self.s, self.f);
        !self.d.is_dup(i)
            && f.processed[i as usize]
            && (s.boundary[i as usize] || winding(&f.cell_chi, i) != 0)
    }

    fn cell(&self, star: &mut Star, i: u32) -> Cell {
        let xi = self.d.pts()[i as usize];
        if !self.live(i) {
            return Cell {
                site: i,
                volume: 0.0,
                centroid: xi,
                second: DMat3::ZERO,
                surface_area: 0.0,
                faces: 0,
                boundary: self.s.boundary[i as usize],
                g: f64::NAN,
            };
        }
        let (m, area, _) = self.s.surf[i as usize];
        if self.s.boundary[i as usize] {
            self.boundary_cell(star, i, m, area)
        } else {
            self.whole_cell(i, m, area)
        }
    }

    /// A cell that meets no triangle and is inside: the whole Voronoi cell, as the cones from
    /// the site over the fans (o_ij, c_t, c_next) of its faces; the same edges in the same
    /// order as `Star::build` gives them (canonical); counted `w` times, `w` its winding
    /// number (1 unless the surface overlaps itself here).
    fn whole_cell(&self, i: u32, mut m: Moments3, area: f64) -> Cell {
        let (d, cc) = (self.d, self.cc);
        let w = winding(&self.f.cell_chi, i);
        let pts = d.pts();
        let xi = pts[i as usize];
        for &t in d.stars.of(i) {
            let a = cc[t as usize] - xi;
            let mut e = d.tri.around_edges(t, i);
            e.sort_unstable_by_key(|x| x.0);
            for (j, nt, _) in e {
                let o = (pts[j as usize] - xi) * 0.5;
                add_cone(&mut m, w, o, a, cc[nt as usize] - xi);
            }
        }
        cell_of(i, xi, &m, area, d.adj.of(i).len() as u32, false)
    }

    /// A cell that meets the surface: its surface moments `m` plus the cones over the parts
    /// of its Voronoi edges inside `V`, each face's from its bisector point `o_ij`.
    fn boundary_cell(&self, star: &mut Star, i: u32, mut m: Moments3, area: f64) -> Cell {
        let (d, cc, chi) = (self.d, self.cc, &self.f.chi);
        let pts = d.pts();
        let xi = pts[i as usize];
        let cr = self.s.crossings_of(i);
        star.build(&d.tri, &d.stars, i, true);
        star.met.clear();
        for &(ta, tb, j, k) in &star.edges {
            let o = (xi + pts[j as usize]) * 0.5 - xi;
            let (a, b) = (cc[ta as usize] - xi, cc[tb as usize] - xi);
            // chi(A) [A, B] + sum_c jump_c [c, B], rewritten about a reference point R on
            // the edge that is never a vertex outside V (those can be far away, towards
            // the ghosts, and would only add cancellation):
            // = chi(A) [A, R] + sum_c jump_c [c, R] + chi(B) [R, B]
            // (chi the winding number: 0 or 1 unless the surface overlaps itself)
            let (ca, cb) = (winding(chi, ta), winding(chi, tb));
            let mut cross = crossings_on(cr, j, k).peekable();
            let r = if cb != 0 {
                b
            } else if ca != 0 {
                a
            } else {
                match cross.peek() {
                    Some(&(p, _)) => p - xi,
                    None => continue,
                }
            };
            // with R = B: chi(A) [A, B]; with R = A (chi(B) = 0) or a crossing, both flag
            // terms vanish
            if ca != 0 && cb != 0 {
                add_cone(&mut m, ca, o, a, b);
                star.met.push(j);
            }
            for (p, jump) in cross {
                add_cone(&mut m, jump as i32, o, p - xi, r);
                star.met.push(j);
            }
        }
        star.met.sort_unstable();
        star.met.dedup();
        cell_of(i, xi, &m, area, star.met.len() as u32, true)
    }

    /// Cell `i`'s closed boundary triangulation: the fans of its surface pieces, and its faces'
    /// regions inside `V` bounded by the pieces' cut edges and the parts of the Voronoi edges
    /// inside `V`.
    fn cell_mesh(&self, star: &mut Star, i: u32) -> CellMesh {
        if !self.live(i) {
            return CellMesh::default();
        }
        let mut b = MeshBuilder::default();
        let mut segs: Vec<Seg> = Vec::new();
        let polys = &self.s.polys[self.s.poly_range[i as usize].clone()];
        surface_fans(&mut b, polys, &mut segs);
        let d = self.d;
        let cr = self.s.crossings_of(i);
        let bnd = self.s.boundary[i as usize];
        star.build(&d.tri, &d.stars, i, true);
        let mut along: Vec<(f64, i8, VKey, DVec3)> = Vec::new();
        for &(ta, tb, j, k) in &star.edges {
            let (a, bb) = (self.cc[ta as usize], self.cc[tb as usize]);
            if !bnd {
                segs.push((j, VKey::Tet(ta), a, VKey::Tet(tb), bb));
                continue;
            }
            self.edge_segments(i, cr, (ta, tb, j, k), &mut along, &mut segs);
        }
        self.bisector_faces(&mut b, i, segs);
        b.finish()
    }

    /// The parts inside `V` of the Voronoi edge `(ta, tb, j, k)` of boundary cell `i` (as in
    /// [`Star`]) as segments of face `j`, from the flag of its start and its crossings `cr`
    /// (`along` is scratch).
    fn edge_segments(
        &self,
        i: u32,
        cr: &[Crossing],
        (ta, tb, j, k): (u32, u32, u32, u32),
        along: &mut Vec<(f64, i8, VKey, DVec3)>,
        segs: &mut Vec<Seg>,
    ) {
        let xi = self.d.pts()[i as usize];
        let (a, bb) = (self.cc[ta as usize], self.cc[tb as usize]);
        let (ka, kb) = (VKey::Tet(ta), VKey::Tet(tb));
        along.clear();
        let (lo, hi) = (j.min(k), j.max(k));
        along.extend(cr.iter().filter(|c| c.j == lo && c.k == hi).map(|c| {
            let s = if j < k { c.jump } else { -c.jump };
            ((c.p - a).dot(bb - a), s, VKey::Pierce(c.tri, lo, hi), c.p)
        }));
        along.sort_by(|x, y| x.0.total_cmp(&y.0));
        // events closer than the rounding of their constructed positions (sites a
        // few ulps apart pierce nearby triangles at points that agree to rounding)
        // count as simultaneous: their order comes from the exact jumps. The
        // rounding is absolute (coordinates' magnitude, the cell's size), not
        // relative to this edge, which can be a rounding-length edge itself.
        let reach = along.iter().map(|x| x.3.distance(a)).fold(0.0, f64::max);
        let scale = reach + a.distance(xi) + a.abs().max_element();
        let tol = 1e-12 * bb.distance(a) * scale;
        // the winding number along the edge (0 or 1 unless the surface overlaps itself): a
        // segment runs where it is positive
        let mut level = winding(&self.f.chi, ta);
        let mut start = (level > 0).then_some((ka, a));
        let mut e = 0;
        while e < along.len() {
            // among events at the same position, take the one the state allows
            let want: i8 = if level > 0 { -1 } else { 1 };
            if along[e].1 != want {
                if let Some(f) = (e + 1..along.len())
                    .take_while(|&f| along[f].0 - along[e].0 <= tol)
                    .find(|&f| along[f].1 == want)
                {
                    along.swap(e, f);
                }
            }
            let (_, s, kc, p) = along[e];
            level += s as i32;
            if level > 0 && start.is_none() {
                start = Some((kc, p));
            } else if level <= 0 {
                if let Some((kq, q)) = start.take() {
                    segs.push((j, kq, q, kc, p));
                }
            }
            e += 1;
        }
        if let Some((kq, q)) = start {
            segs.push((j, kq, q, kb, bb));
        }
    }

    /// The faces of cell `i` from their boundary segments, one planar region per neighbour.
    fn bisector_faces(&self, b: &mut MeshBuilder, i: u32, mut segs: Vec<Seg>) {
        let d = self.d;
        let pts = d.pts();
        let xi = pts[i as usize];
        let ext = |j: u32| {
            Support::Bisector(if j < d.n_real {
                d.order[j as usize]
            } else {
                u32::MAX - 1
            })
        };
        segs.sort_by_key(|s| s.0);
        let mut lo = 0;
        while lo < segs.len() {
            let j = segs[lo].0;
            let hi = lo + segs[lo..].partition_point(|s| s.0 == j);
            let face: Vec<(VKey, DVec3, VKey, DVec3)> =
                segs[lo..hi].iter().map(|s| (s.1, s.2, s.3, s.4)).collect();
            b.planar_region(&face, pts[j as usize] - xi, ext(j));
            lo = hi;
        }
    }
}

/// The fans of a cell's surface pieces, and the pieces' cut edges (reversed) as segments of
/// the faces they lie on.
fn surface_fans(b: &mut MeshBuilder, polys: &[PiecePoly], segs: &mut Vec<Seg>) {
    for pp in polys {
        let m = pp.pts.len();
        for k in 1..m - 1 {
            b.triangle(
                [pp.keys[0], pp.keys[k], pp.keys[k + 1]],
                [pp.pts[0], pp.pts[k], pp.pts[k + 1]],
                ON_SURFACE,
            );
        }
        for k in 0..m {
            if pp.out[k] != u32::MAX {
                let q = (k + 1) % m;
                segs.push((pp.out[k], pp.keys[q], pp.pts[q], pp.keys[k], pp.pts[k]));
            }
        }
    }
}

/// The winding number of flag `k` (a Voronoi vertex's or a cell's); a flag the flood never set
/// ([`super::flags::UNSET`]) counts as outside, 0.
#[inline]
fn winding(flags: &[i8], k: u32) -> i32 {
    match flags[k as usize] {
        super::flags::UNSET => 0,
        v => v as i32,
    }
}

/// Adds `w` times the signed cone from the site over the triangle `(o, p, q)` (relative to the
/// site): the cone over the segment `[p, q]` of a face, `o` on its bisector, with multiplicity
/// `w` (negative: reversed).
#[inline]
fn add_cone(m: &mut Moments3, w: i32, o: DVec3, p: DVec3, q: DVec3) {
    for _ in 0..w.unsigned_abs() {
        if w > 0 {
            m.add_tet(o, p, q);
        } else {
            m.add_tet(o, q, p);
        }
    }
}

/// Cell `i` (site `xi`) from its moments `m` about the site, surface area, face count and
/// boundary flag: the centroid moved back to absolute coordinates, G from the moments.
fn cell_of(i: u32, xi: DVec3, m: &Moments3, area: f64, faces: u32, boundary: bool) -> Cell {
    Cell {
        site: i,
        volume: m.volume,
        centroid: xi + m.centroid(),
        second: m.central_second(),
        surface_area: area,
        faces,
        boundary,
        g: m.g(),
    }
}
