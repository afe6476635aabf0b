//! The surface pass (parallel over mesh triangles): each triangle floods over the cells it
//! meets from the cell of the site nearest to its first corner, and each (triangle, cell)
//! piece adds its moments, its cut edges' cones and its crossings; then everything is grouped
//! by cell.

use super::output::VKey;
use super::pred::Kind;
use super::triangle::clip_triangle;
use super::{
    bucket_by_cell, ranges, spatial_order, CellCtx, ClipError, Crossing, CtxCache, Diagram, Piece,
    PiecePoly, Sup, Surface, PV,
};
use delaunay3::Adjacency;
use geometry::Moments3;
use glam::DVec3;
use rayon::prelude::*;

/// The surface pass over the triangles of the mesh (`vertices`, `triangles`); with `meshes`,
/// the pieces' polygons are kept for the triangulated output.
pub(super) fn surface_pass(
    d: &Diagram,
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    meshes: bool,
) -> Result<Surface, ClipError> {
    let outs = flood_all(d, vertices, triangles, meshes)?;
    Ok(by_cell(d.n_real as usize, outs))
}

/// Every triangle flooded, in chunks of consecutive triangles along a Hilbert curve.
fn flood_all(
    d: &Diagram,
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    meshes: bool,
) -> Result<Vec<SurfOut>, ClipError> {
    // Triangles in Hilbert order of their centroids: consecutive triangles then meet the same
    // cells, and each chunk starts its nearest-site walk at a site with a nearby key.
    let centroids: Vec<DVec3> = triangles
        .par_iter()
        .map(|t| {
            (vertices[t[0] as usize] + vertices[t[1] as usize] + vertices[t[2] as usize]) / 3.0
        })
        .collect();
    let (tri_order, tri_keys) = spatial_order(&d.hilbert, &centroids);
    // small chunks: a few large triangles (a box) may each meet thousands of cells. The
    // chunking depends on the mesh only, not on the thread count: the pieces then come out in
    // an order that is a function of the input, and a stable bucketing by cell (below) gives
    // each cell's sum a reproducible order without sorting the pieces.
    let chunk = (triangles.len() / 32).clamp(1, 256);
    let outs: Vec<Result<SurfOut, ClipError>> = tri_order
        .par_chunks(chunk)
        .enumerate()
        .map(|(ci, tris)| {
            let key = tri_keys[ci * chunk];
            let start = d.site_keys.partition_point(|&k| k < key) as u32;
            let hint = d.canon[start.min(d.n_real - 1) as usize];
            flood_chunk(d, vertices, triangles, tris, hint, meshes)
        })
        .collect();
    outs.into_iter().collect()
}

/// The triangles `tris` flooded one after the other, each walk starting where the last one's
/// started (`hint` for the first).
fn flood_chunk(
    d: &Diagram,
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    tris: &[u32],
    mut hint: u32,
    meshes: bool,
) -> Result<SurfOut, ClipError> {
    let mut out = SurfOut {
        meshes,
        ..SurfOut::default()
    };
    let (mut visited, mut queue) = (Vec::new(), Vec::new());
    let (mut poly, mut tmp, mut sides) = (Vec::new(), Vec::new(), Vec::new());
    let mut cache = CtxCache::default();
    for &t in tris {
        let tr = triangles[t as usize];
        let corners = tr.map(|v| vertices[v as usize]);
        hint = flood_triangle(
            t,
            corners,
            tr,
            hint,
            d.n_real,
            d.pts(),
            &d.adj,
            &mut out,
            &mut visited,
            &mut queue,
            &mut poly,
            &mut tmp,
            &mut sides,
            &mut cache,
        )?;
    }
    Ok(out)
}

/// The chunks' pieces, crossings and polygons grouped by cell (`n` real cells).
fn by_cell(n: usize, outs: Vec<SurfOut>) -> Surface {
    let exact: usize = outs.iter().map(|o| o.exact).sum();
    // each cell's surface moments, summed in the order the pieces were produced (a function of
    // the input only, see the chunking above)
    let mut surf = vec![(Moments3::ZERO, 0.0f64, 0u32); n];
    for p in outs.iter().flat_map(|o| &o.pieces) {
        let s = &mut surf[p.cell as usize];
        s.0.add(&p.m);
        s.1 += p.area;
        s.2 += 1;
    }
    let n_pieces: usize = outs.iter().map(|o| o.pieces.len()).sum();
    let (mut crossings, cross_range) =
        bucket_by_cell(n, outs.iter().flat_map(|o| &o.crossings), |c| c.cell);
    // each cell's crossings by (j, k, position): `crossings_on` looks them up by edge
    for r in &cross_range {
        crossings[r.clone()].sort_unstable_by(|a, b| {
            (a.j, a.k)
                .cmp(&(b.j, b.k))
                .then(a.p.x.total_cmp(&b.p.x))
                .then(a.p.y.total_cmp(&b.p.y))
                .then(a.p.z.total_cmp(&b.p.z))
        });
    }
    let mut polys: Vec<PiecePoly> = outs.into_iter().flat_map(|o| o.polys).collect();
    polys.par_sort_unstable_by_key(|p| (p.cell, p.tri));
    let poly_range = ranges(n, polys.iter().map(|p| p.cell));
    let boundary: Vec<bool> = surf.iter().map(|s| s.2 > 0).collect();
    Surface {
        surf,
        n_pieces,
        crossings,
        cross_range,
        polys,
        poly_range,
        boundary,
        exact,
    }
}

/// Scratch of one thread of the surface pass.
#[derive(Default)]
struct SurfOut {
    pieces: Vec<Piece>,
    crossings: Vec<Crossing>,
    polys: Vec<PiecePoly>,
    meshes: bool,
    exact: usize,
}

/// The nearest site to `p` by a greedy walk on the Delaunay graph from `start`.
fn nearest_site(p: DVec3, start: u32, pts: &[DVec3], adj: &Adjacency) -> u32 {
    let mut s = start;
    let mut best = pts[s as usize].distance_squared(p);
    loop {
        let mut next = s;
        for &k in adj.of(s) {
            let d = pts[k as usize].distance_squared(p);
            if d < best {
                best = d;
                next = k;
            }
        }
        if next == s {
            return s;
        }
        s = next;
    }
}

/// Clips one triangle against every cell it meets, flooding from the cell nearest to its first
/// corner. Returns the start hint for the next triangle.
#[allow(clippy::too_many_arguments)]
fn flood_triangle(
    t: u32,
    corners: [DVec3; 3],
    ids: [u32; 3],
    hint: u32,
    n_real: u32,
    pts: &[DVec3],
    adj: &Adjacency,
    out: &mut SurfOut,
    visited: &mut Vec<u32>,
    queue: &mut Vec<u32>,
    poly: &mut Vec<PV>,
    tmp: &mut Vec<PV>,
    sides: &mut Vec<i8>,
    cache: &mut CtxCache,
) -> Result<u32, ClipError> {
    let s0 = nearest_site(corners[0], hint, pts, adj);
    visited.clear();
    queue.clear();
    queue.push(s0);
    visited.push(s0);
    let mut head = 0;
    let mut found = false;
    // before the first non-empty piece, the queue searches around s0 (a corner exactly on a
    // bisector may belong to a neighbour under the perturbation)
    while head < queue.len() {
        let c = queue[head];
        head += 1;
        if c >= n_real {
            continue;
        }
        let ctx = cache.get(c, pts, adj);
        clip_triangle(ctx, &corners, &ids, poly, tmp, sides, &mut out.exact);
        if poly.is_empty() {
            if !found {
                if visited.len() > 256 {
                    return Err(ClipError::InvalidMesh {
                        message: format!("triangle {t}: no cell meets it"),
                    });
                }
                for &k in adj.of(c) {
                    if !visited.contains(&k) {
                        visited.push(k);
                        queue.push(k);
                    }
                }
            }
            continue;
        }
        if !found {
            // restart the flood from this cell only
            found = true;
            visited.clear();
            visited.push(c);
            queue.clear();
            queue.push(c);
            head = 1;
        }
        emit_piece(t, &ids, ctx, poly, out);
        for v in poly.iter() {
            if let Sup::Bis(j) = v.out {
                let k = ctx.planes[j as usize].site;
                if !visited.contains(&k) {
                    visited.push(k);
                    queue.push(k);
                }
            }
        }
    }
    Ok(s0)
}

/// The moments of the surface piece and of its cut edges (reversed, as parts of the faces'
/// boundaries), and the crossings.
fn emit_piece(t: u32, ids: &[u32; 3], ctx: &CellCtx, poly: &[PV], out: &mut SurfOut) {
    let xi = ctx.xi;
    let mut m = Moments3::ZERO;
    let n = poly.len();
    let p0 = poly[0].p - xi;
    let mut area2 = DVec3::ZERO;
    for k in 1..n - 1 {
        let (a, b) = (poly[k].p - xi, poly[k + 1].p - xi);
        m.add_tet(p0, a, b);
        area2 += (a - p0).cross(b - p0);
    }
    for k in 0..n {
        if let Sup::Bis(j) = poly[k].out {
            let pl = &ctx.planes[j as usize];
            let o = (xi + pl.x) * 0.5;
            let q = poly[(k + 1) % n].p;
            m.add_tet(o - xi, q - xi, poly[k].p - xi);
        }
        if let Kind::Interior { j, k: kk, norm } = poly[k].kind {
            let (sj, sk) = (ctx.planes[j as usize].site, ctx.planes[kk as usize].site);
            // det[1; F_j; F_k] has the sign of ((x_j - x_i) x (x_k - x_i)) . n_T: moving along
            // that direction enters V iff it is negative
            let (a, b, s) = if sj < sk {
                (sj, sk, norm)
            } else {
                (sk, sj, -norm)
            };
            out.crossings.push(Crossing {
                cell: ctx.site,
                tri: t,
                j: a,
                k: b,
                p: poly[k].p,
                jump: -s,
            });
        }
    }
    out.pieces.push(Piece {
        cell: ctx.site,
        m,
        area: 0.5 * area2.length(),
    });
    if out.meshes {
        out.polys.push(PiecePoly {
            cell: ctx.site,
            tri: t,
            pts: poly.iter().map(|v| v.p).collect(),
            keys: poly
                .iter()
                .map(|v| match v.kind {
                    Kind::Corner(m) => VKey::Mesh(ids[m as usize]),
                    Kind::Edge { a, b, j } => {
                        let (x, y) = (ids[a as usize], ids[b as usize]);
                        VKey::EdgeX(x.min(y), x.max(y), ctx.planes[j as usize].site)
                    }
                    Kind::Interior { j, k, .. } => {
                        let (x, y) = (ctx.planes[j as usize].site, ctx.planes[k as usize].site);
                        VKey::Pierce(t, x.min(y), x.max(y))
                    }
                })
                .collect(),
            out: poly
                .iter()
                .map(|v| match v.out {
                    Sup::Bis(j) => ctx.planes[j as usize].site,
                    Sup::Edge(_) => u32::MAX,
                })
                .collect(),
        });
    }
}
