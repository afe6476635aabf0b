//! One mesh triangle clipped against one cell (Sutherland-Hodgman over the cell's bisector
//! half-spaces, with symbolic vertices and the exact, perturbed side tests of `pred`), and the
//! constructions of the new vertices.

use super::pred::{Ap, Exact, Kind};
use super::{CellCtx, Sup, PV};
use geom_predicates::Sign;
use glam::DVec3;

fn side_of(
    v: &PV,
    fl: &[Ap; 3],
    cs: &[i8; 3],
    l: usize,
    ctx: &CellCtx,
    corners: &[DVec3; 3],
    exact: &mut usize,
) -> i8 {
    let norm = match v.kind {
        Kind::Corner(m) => return cs[m as usize],
        Kind::Edge { .. } => 1,
        Kind::Interior { norm, .. } => norm,
    };
    let val = fl[0]
        .times(v.lam[0])
        .plus(fl[1].times(v.lam[1]))
        .plus(fl[2].times(v.lam[2]));
    match val.sign() {
        Some(s) => s as i8 * norm,
        None => {
            *exact += 1;
            Exact::new(ctx.xi, *corners, &ctx.planes).side(v.kind, l) as i8
        }
    }
}

/// Clips triangle `corners` (mesh vertex ids `ids`) against the cell; returns the polygon
/// (empty if the triangle misses the cell).
pub(super) fn clip_triangle(
    ctx: &CellCtx,
    corners: &[DVec3; 3],
    ids: &[u32; 3],
    poly: &mut Vec<PV>,
    tmp: &mut Vec<PV>,
    sides: &mut Vec<i8>,
    exact: &mut usize,
) {
    start_polygon(corners, poly);
    let tc = TriCell { ctx, corners, ids };
    // a ball around the triangle for the planes' cheap pre-test
    let centre = (corners[0] + corners[1] + corners[2]) / 3.0;
    let rho = corners
        .iter()
        .map(|&m| m.distance(centre))
        .fold(0.0, f64::max)
        * (1.0 + 1e-12);
    for (l, pl) in ctx.planes.iter().enumerate() {
        match pl.ball_side(centre, rho) {
            Some(Sign::Negative) => continue,
            Some(_) => {
                poly.clear();
                return;
            }
            None => {}
        }
        let fl = corners.map(|m| pl.f(m));
        let cs = tc.corner_sides(&fl, l, exact);
        if cs == [-1, -1, -1] {
            continue;
        }
        if cs == [1, 1, 1] {
            poly.clear();
            return;
        }
        let (any_in, any_out) = tc.vertex_sides(poly, &fl, &cs, l, sides, exact);
        if !any_out {
            continue;
        }
        if !any_in {
            poly.clear();
            return;
        }
        let plane = CutPlane { l, fl, cs };
        tc.split(&plane, poly, tmp, sides, exact);
        std::mem::swap(poly, tmp);
    }
}

/// The triangle itself as the starting polygon: its corners, each edge on its triangle edge.
fn start_polygon(corners: &[DVec3; 3], poly: &mut Vec<PV>) {
    poly.clear();
    for m in 0..3u8 {
        let mut lam = [Ap::ZERO; 3];
        lam[m as usize] = Ap::exact(1.0);
        poly.push(PV {
            kind: Kind::Corner(m),
            lam,
            p: corners[m as usize],
            out: Sup::Edge(m),
        });
    }
}

/// One triangle clipped against one cell.
struct TriCell<'a> {
    ctx: &'a CellCtx,
    corners: &'a [DVec3; 3],
    ids: &'a [u32; 3],
}

/// The bisector a polygon is cut by: its index in the cell's plane list, its values at the
/// triangle's corners and the corners' (exact) sides.
struct CutPlane {
    l: usize,
    fl: [Ap; 3],
    cs: [i8; 3],
}

impl TriCell<'_> {
    fn ex(&self) -> Exact<'_> {
        Exact::new(self.ctx.xi, *self.corners, &self.ctx.planes)
    }

    /// The exact side of each corner of the triangle to plane `l` (values `fl`).
    fn corner_sides(&self, fl: &[Ap; 3], l: usize, exact: &mut usize) -> [i8; 3] {
        let mut cs = [0i8; 3];
        for m in 0..3 {
            cs[m] = match fl[m].sign() {
                Some(s) => s as i8,
                None => {
                    *exact += 1;
                    self.ex().side(Kind::Corner(m as u8), l) as i8
                }
            };
        }
        cs
    }

    /// The side of every polygon vertex into `sides`; returns whether any is inside, whether
    /// any is outside.
    fn vertex_sides(
        &self,
        poly: &[PV],
        fl: &[Ap; 3],
        cs: &[i8; 3],
        l: usize,
        sides: &mut Vec<i8>,
        exact: &mut usize,
    ) -> (bool, bool) {
        sides.clear();
        let mut any_out = false;
        let mut any_in = false;
        for v in poly.iter() {
            let s = side_of(v, fl, cs, l, self.ctx, self.corners, exact);
            any_out |= s > 0;
            any_in |= s < 0;
            sides.push(s);
        }
        (any_in, any_out)
    }

    /// Sutherland-Hodgman: the part of `poly` inside the plane (vertex sides `sides`) into
    /// `tmp`.
    fn split(
        &self,
        plane: &CutPlane,
        poly: &[PV],
        tmp: &mut Vec<PV>,
        sides: &[i8],
        exact: &mut usize,
    ) {
        let n = poly.len();
        tmp.clear();
        for a in 0..n {
            let b = (a + 1) % n;
            let pa = poly[a];
            let (sa, sb) = (sides[a], sides[b]);
            if sa < 0 {
                tmp.push(pa);
            }
            if sa != sb {
                // the crossing point on edge a -> b
                let mut nv = match pa.out {
                    Sup::Edge(e) => self.edge_crossing(plane, e, pa.out),
                    Sup::Bis(j) => self.bisector_crossing(plane, j, pa.out, exact),
                };
                if sa < 0 {
                    // leaving: the edge from the new vertex runs along plane l
                    nv.out = Sup::Bis(plane.l as u16);
                } else {
                    nv.out = pa.out;
                }
                tmp.push(nv);
            }
        }
    }

    /// Where the plane crosses the polygon edge on triangle edge `e` (support `out`).
    fn edge_crossing(&self, plane: &CutPlane, e: u8, out: Sup) -> PV {
        let (fl, cs, l) = (&plane.fl, &plane.cs, plane.l);
        let (c0, c1) = (e as usize, (e as usize + 1) % 3);
        let (ia, ib) = if cs[c0] < 0 { (c0, c1) } else { (c1, c0) };
        debug_assert!(cs[ia] < 0 && cs[ib] > 0);
        let mut lam = [Ap::ZERO; 3];
        lam[ia] = fl[ib];
        lam[ib] = fl[ia].negated();
        // position computed from the lower mesh vertex id, so that the two
        // triangles of the edge construct the same point
        let ids = self.ids;
        let (u, w) = if ids[c0] < ids[c1] {
            (c0, c1)
        } else {
            (c1, c0)
        };
        let p = edge_point(fl, u, w, self.corners, || {
            edge_point_exact(&self.ex(), l, u, w)
        });
        PV {
            kind: Kind::Edge {
                a: ia as u8,
                b: ib as u8,
                j: l as u16,
            },
            lam,
            p,
            out,
        }
    }

    /// Where the plane crosses the polygon edge on bisector `j` (support `out`): the point
    /// where the Voronoi edge of the planes `j` and `l` pierces the triangle.
    fn bisector_crossing(&self, plane: &CutPlane, j: u16, out: Sup, exact: &mut usize) -> PV {
        let (ctx, corners) = (self.ctx, self.corners);
        let (fl, l) = (&plane.fl, plane.l);
        let fj = corners.map(|m| ctx.planes[j as usize].f(m));
        let lam = [
            fj[1].times(fl[2]).minus(fj[2].times(fl[1])),
            fj[2].times(fl[0]).minus(fj[0].times(fl[2])),
            fj[0].times(fl[1]).minus(fj[1].times(fl[0])),
        ];
        let sum = lam[0].plus(lam[1]).plus(lam[2]);
        let norm = match sum.sign() {
            Some(s) => s as i8,
            None => {
                *exact += 1;
                self.ex().norm(j as usize, l) as i8
            }
        };
        debug_assert!(norm != 0, "Voronoi edge parallel to the triangle");
        let norm = if norm == 0 { 1 } else { norm };
        let (pj, pl) = (&ctx.planes[j as usize], &ctx.planes[l]);
        let p = pierce_point(
            [(ctx.site, ctx.xi), (pj.site, pj.x), (pl.site, pl.x)],
            corners,
        );
        PV {
            kind: Kind::Interior {
                j,
                k: l as u16,
                norm,
            },
            lam,
            p,
            out,
        }
    }
}

/// Where the triangle's edge from corner `u` to `w` crosses the bisector whose values at the
/// corners are `fl`: `u + (w - u) F(u) / (F(u) - F(w))` in `f64` where the values' error
/// bounds certify the quotient to 1e-13, else `exact` (the exact point rounded once). The `f64`
/// values are certain in sign when this runs, but near-duplicate sites or tiny meshes can leave
/// them nearly equal, with a quotient that is all rounding (infinite, measured: a fuzz input
/// with an octahedron of radius 2^-20).
fn edge_point(
    fl: &[Ap; 3],
    u: usize,
    w: usize,
    corners: &[DVec3; 3],
    exact: impl FnOnce() -> Option<DVec3>,
) -> DVec3 {
    let diff = fl[u].v - fl[w].v;
    let t = fl[u].v / diff;
    if (fl[u].e + fl[w].e) <= 1e-13 * diff.abs() && t.is_finite() {
        return corners[u] + (corners[w] - corners[u]) * t;
    }
    exact().unwrap_or(corners[u] + (corners[w] - corners[u]) * t)
}

/// The point where the triangle's edge from corner `u` to corner `w` crosses the bisector of
/// plane `l`, exactly (`t = F_l(u) / (F_l(u) - F_l(w))`, from the side tests' exact rows) and
/// rounded once; `None` when the edge is parallel to the bisector (then it has no crossing,
/// perturbed or not).
fn edge_point_exact(ex: &Exact<'_>, l: usize, u: usize, w: usize) -> Option<DVec3> {
    let f = ex.exact_row(l);
    let den = &f[u] - &f[w];
    if num_traits::Zero::is_zero(&den) {
        return None;
    }
    let (cu, cw) = (ex.corners[u], ex.corners[w]);
    let c = |k: usize| {
        let num = ex.int(cw[k]) * &f[u] - ex.int(cu[k]) * &f[w];
        delaunay3::construct::round_quotient(&num, &den, ex.scale().scale)
    };
    Some(DVec3::new(c(0), c(1), c(2)))
}

/// Where the Voronoi edge of the sites `s` (three (id, position) pairs, any order) pierces the
/// plane of the triangle `corners`: the intersection of that plane with the bisectors of the
/// two shortest of the three sites' edges (a construction in `f64`; the decisions about the
/// point are the exact tests of `pred`).
///
/// The three cells that share the Voronoi edge construct the point identically: the sites are
/// taken in id order, the triangle's corners in mesh order. Two bisectors through the site of
/// the cell, as the side tests use them, would meet at a grazing angle when the other two
/// sites nearly coincide: their normals `x_j - x_i` and `x_k - x_i` are then nearly equal, and
/// the intersection's rounding error is of order `ulp / |x_j - x_k|` (1e-5 for sites 1e-11
/// apart, issue 16). The shortest two edges always include the close pair, whose difference
/// is a single, exact subtraction (Sterbenz), as in [`delaunay3::circumcenter_stable`].
fn pierce_point(mut s: [(u32, DVec3); 3], corners: &[DVec3; 3]) -> DVec3 {
    use delaunay3::construct::{bisector_row, edge_plane_exact, solve_rows, Row, FILTER_REL};
    s.sort_unstable_by_key(|x| x.0);
    let x = s.map(|x| x.1);
    const EDGES: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];
    let len = EDGES.map(|(a, b)| (x[b] - x[a]).length_squared());
    // drop the longest edge (the first of equal longest ones)
    let mut drop = 0;
    for e in 1..3 {
        if len[e] > len[drop] {
            drop = e;
        }
    }
    let o = corners[0];
    let (e0, e1) = (corners[1] - o, corners[2] - o);
    let n = e0.cross(e1);
    // the triangle's plane about its own corner: d = 0 exactly
    let mut rows = [Row {
        n,
        nmag: e0.length() * e1.length(),
        d: 0.0,
        dmag: 0.0,
    }; 3];
    let mut k = 1;
    for (e, &(a, b)) in EDGES.iter().enumerate() {
        if e != drop {
            rows[k] = bisector_row(x[a], x[b], o);
            k += 1;
        }
    }
    let (p, err) = solve_rows(o, rows);
    let size = corners
        .iter()
        .chain(x.iter())
        .map(|q| q.distance(o))
        .fold(p.distance(o), f64::max);
    if err <= FILTER_REL * size && p.is_finite() {
        return p;
    }
    let q = edge_plane_exact(x, *corners).unwrap_or(p);
    if q.is_finite() {
        return q;
    }
    along_the_plane(x, corners)
}

/// The stand-in for [`pierce_point`] when the Voronoi edge of the sites `x` is parallel to the
/// triangle's plane (exactly: its crossing was decided by the symbolic perturbation of the side
/// tests, and no intersection point exists; found by the fuzzer, a site on an octahedron's
/// face): the point of the edge's line nearest the triangle's centroid. The three cells of the
/// edge compute it identically, so their pieces stay consistent; `NaN` only for collinear sites
/// (which have no Voronoi edge).
fn along_the_plane(x: [DVec3; 3], corners: &[DVec3; 3]) -> DVec3 {
    let (a, b) = (x[1] - x[0], x[2] - x[0]);
    let n = a.cross(b);
    let nn = n.length_squared();
    // the circumcentre of the three sites, then along the normal to the centroid's level
    let c = x[0] + (b * a.length_squared() - a * b.length_squared()).cross(n) / (2.0 * nn);
    let g = (corners[0] + corners[1] + corners[2]) / 3.0;
    c + n * ((g - c).dot(n) / nn)
}
