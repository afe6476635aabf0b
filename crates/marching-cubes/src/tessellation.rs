//! The volumetric tessellation of Marching Cubes (thesis Table 5.1): the grid cubes clipped
//! to the region `value <= iso`.
//!
//! * *Inner* cubes (all 8 corners inside, case index 0) are whole boxes.
//! * Each *boundary* cube (mixed corners) gives the closed polyhedron bounded by its MC
//!   triangles and by the inside parts of its 6 faces. A face's inside part is walked from
//!   its corners and its crossed edges: going round the face counter-clockwise (seen from
//!   outside the cube), an exit through a crossed edge follows the isoline segment of the
//!   cube's MC surface that lies on that face (a boundary edge of the cube's triangle set,
//!   traversed backwards) to the next crossed edge. The pieces are convex, so they are fan
//!   triangulated. This reproduces the face-test pairing of ambiguous faces automatically,
//!   and neighbouring cubes agree on their shared face.
//!
//! Moments are taken about each cube's min corner (cones from it; the three faces through
//! it contribute nothing), with [`geometry::Moments3`].

use crate::{mc, Grid, McError};
use geometry::Moments3;
use glam::DVec3;
use rayon::prelude::*;

/// A boundary cube clipped to the inside.
#[derive(Clone, Copy, Debug)]
pub struct BoundaryCell {
    /// Cube index `(x, y, z)` (its min node).
    pub cube: [u32; 3],
    /// World position of the cube's min corner (the moments' origin).
    pub corner: DVec3,
    /// Moments about `corner`.
    pub moments: Moments3,
}

impl BoundaryCell {
    /// Volume.
    pub fn volume(&self) -> f64 {
        self.moments.volume
    }
    /// Centroid (world).
    pub fn centroid(&self) -> DVec3 {
        self.corner + self.moments.centroid()
    }
    /// Normalised second moment `G` (NaN for an empty cell).
    pub fn g(&self) -> f64 {
        self.moments.g()
    }
}

/// The MC tessellation of the inside of a grid.
#[derive(Clone, Debug)]
pub struct Tessellation {
    /// The cube's size (= the grid spacing).
    pub spacing: DVec3,
    /// Origin of the grid.
    pub origin: DVec3,
    /// The inner cubes' indices.
    pub inner: Vec<[u32; 3]>,
    /// The clipped boundary cubes (possibly of zero volume when the surface only touches
    /// the inside corners).
    pub boundary: Vec<BoundaryCell>,
    /// Boundary cubes where a face walk found an inconsistency (should be 0; their cells are
    /// still listed, built from what was found).
    pub failed: usize,
}

impl Tessellation {
    /// Moments of one inner cube about its min corner.
    pub fn inner_moments(&self) -> Moments3 {
        box_moments(self.spacing)
    }
    /// `G` of an inner cube (`1/12` for a cubic grid).
    pub fn inner_g(&self) -> f64 {
        self.inner_moments().g()
    }
    /// Total volume of all cells.
    pub fn volume(&self) -> f64 {
        let mut s = geometry::CompensatedSum::ZERO;
        let v = self.spacing.x * self.spacing.y * self.spacing.z;
        s.add(v * self.inner.len() as f64);
        for c in &self.boundary {
            s.add(c.volume());
        }
        s.value()
    }
    /// `G` of every cell of positive volume: inner cubes first, then boundary cells.
    pub fn g_values(&self) -> Vec<f64> {
        let gi = self.inner_g();
        let mut out = vec![gi; self.inner.len()];
        out.extend(
            self.boundary
                .iter()
                .filter(|c| c.volume() > 0.0)
                .map(|c| c.g()),
        );
        out
    }
}

/// Moments of the box `[0, h]` about its min corner.
pub fn box_moments(h: DVec3) -> Moments3 {
    let v = h.x * h.y * h.z;
    let first = h * (0.5 * v);
    let d = h * h * (v / 3.0);
    let xy = v * h.x * h.y / 4.0;
    let xz = v * h.x * h.z / 4.0;
    let yz = v * h.y * h.z / 4.0;
    Moments3 {
        volume: v,
        first,
        second: glam::DMat3::from_cols(
            DVec3::new(d.x, xy, xz),
            DVec3::new(xy, d.y, yz),
            DVec3::new(xz, yz, d.z),
        ),
    }
}

/// Faces not through corner 0 (`+x`, `+y`, `+z`): corners counter-clockwise seen from
/// outside, and the edge code between corner `k` and corner `k + 1`.
/// Cones from corner 0 over the faces through it are flat, so the moments skip those faces.
const FACES: [([usize; 4], [usize; 4]); 3] = [
    ([1, 2, 6, 5], [1, 10, 5, 9]),
    ([3, 7, 6, 2], [11, 6, 10, 2]),
    ([4, 5, 6, 7], [4, 5, 6, 7]),
];

/// All six faces (the three of [`FACES`], then `-x`, `-y`, `-z`), in the same convention:
/// the closed boundary of a cell ([`cell_triangles`]).
const ALL_FACES: [([usize; 4], [usize; 4]); 6] = [
    FACES[0],
    FACES[1],
    FACES[2],
    ([0, 4, 7, 3], [8, 7, 11, 3]),
    ([0, 1, 5, 4], [0, 9, 4, 8]),
    ([0, 3, 2, 1], [3, 2, 1, 0]),
];

/// The moments of the clipped polyhedron of one boundary cube, and `false` where a face
/// walk was inconsistent (an exit without its isoline segment).
fn boundary_cell(v: &[f64; 8], index: usize, h: DVec3) -> (Moments3, bool) {
    let mut m = Moments3::ZERO;
    let ok = boundary_cell_triangles(v, index, h, &FACES, |a, b, c| m.add_tet(a, b, c));
    (m, ok)
}

/// The closed boundary of the clipped polyhedron of one boundary cube as triangles
/// (outward, about the cube's min corner) passed to `tri`: the MC triangles of the cube and
/// the inside parts of `faces`; `false` where a face walk was inconsistent.
fn boundary_cell_triangles(
    v: &[f64; 8],
    index: usize,
    h: DVec3,
    faces: &[([usize; 4], [usize; 4])],
    mut tri_out: impl FnMut(DVec3, DVec3, DVec3),
) -> bool {
    let codes = mc::tiling(v, index);
    let mut pts = [DVec3::ZERO; 13];
    let mut have = [false; 13];
    let mut pt = |c: usize| -> DVec3 {
        if !have[c] {
            let p = if c < 12 {
                mc::edge_point(v, c)
            } else {
                mc::center_point(v)
            };
            pts[c] = h * DVec3::from_array(p);
            have[c] = true;
        }
        pts[c]
    };
    // directed edges of the cube's triangles; boundary edges are those without a reverse
    let mut dir = [(0u8, 0u8); 36];
    let mut nd = 0;
    for t in codes.chunks_exact(3) {
        let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
        let tri = crate::orient([a, b, c]);
        tri_out(pt(tri[0]), pt(tri[1]), pt(tri[2]));
        for k in 0..3 {
            dir[nd] = (tri[k] as u8, tri[(k + 1) % 3] as u8);
            nd += 1;
        }
    }
    // chord[q] = p: the reversed boundary edge q -> p (q, p edge codes on one face)
    let mut chord = [u8::MAX; 12];
    for i in 0..nd {
        let (a, b) = dir[i];
        if !dir[..nd].contains(&(b, a)) && (a as usize) < 12 && (b as usize) < 12 {
            chord[b as usize] = a;
        }
    }
    let inside = |c: usize| v[c] <= 0.0;
    let mut ok = true;
    for &(corners, edges) in faces {
        let crossed: [bool; 4] =
            std::array::from_fn(|k| inside(corners[k]) != inside(corners[(k + 1) % 4]));
        if !crossed.iter().any(|&c| c) {
            if inside(corners[0]) {
                let q = corners.map(|c| h * DVec3::from_array(mc::CORNER[c].map(|x| x as f64)));
                tri_out(q[0], q[1], q[2]);
                tri_out(q[0], q[2], q[3]);
            }
            continue;
        }
        let mut used = [false; 4];
        for start in 0..4 {
            // start at an entry: a crossed edge whose next corner is inside
            if !crossed[start] || used[start] || !inside(corners[(start + 1) % 4]) {
                continue;
            }
            let mut poly = [DVec3::ZERO; 12];
            let mut np = 0;
            let mut k = start;
            let mut steps = 0;
            loop {
                used[k] = true;
                poly[np] = pt(edges[k]);
                np += 1;
                // walk the inside corners to the exit
                let mut j = (k + 1) % 4;
                loop {
                    poly[np] = h * DVec3::from_array(mc::CORNER[corners[j]].map(|x| x as f64));
                    np += 1;
                    if crossed[j] {
                        break;
                    }
                    j = (j + 1) % 4;
                }
                poly[np] = pt(edges[j]);
                np += 1;
                let next = chord[edges[j]];
                let nk = edges.iter().position(|&e| e as u8 == next);
                steps += 1;
                match nk {
                    Some(nk) if nk == start => break,
                    Some(nk) if steps < 3 && np + 6 <= 12 => k = nk,
                    _ => {
                        ok = false;
                        break;
                    }
                }
            }
            for i in 1..np - 1 {
                tri_out(poly[0], poly[i], poly[i + 1]);
            }
        }
    }
    ok
}

/// The closed, outward triangulated boundary (world coordinates) of the tessellation's cell
/// of cube `cube` (its min node): the whole cube for an inner cube, the clipped polyhedron
/// for a boundary cube (as [`tessellate`] integrates it), `None` for a cube outside, off the
/// grid, or whose face walk was inconsistent. For pictures of the cells (thesis Figure 5.6).
pub fn cell_triangles(grid: &Grid<'_>, iso: f64, cube: [u32; 3]) -> Option<Vec<[DVec3; 3]>> {
    let [nx, ny, nz] = grid.dims;
    let [x, y, z] = cube.map(|c| c as usize);
    if x + 1 >= nx || y + 1 >= ny || z + 1 >= nz {
        return None;
    }
    let v = grid.cube(x, y, z, iso);
    let index = mc::cube_index(&v);
    let corner = grid.world([x as f64, y as f64, z as f64]);
    let h = grid.spacing;
    let mut out = Vec::new();
    if index == 0 {
        for (corners, _) in ALL_FACES {
            let q =
                corners.map(|c| corner + h * DVec3::from_array(mc::CORNER[c].map(|x| x as f64)));
            out.push([q[0], q[1], q[2]]);
            out.push([q[0], q[2], q[3]]);
        }
        return Some(out);
    }
    if index == 255 {
        return None;
    }
    let ok = boundary_cell_triangles(&v, index, h, &ALL_FACES, |a, b, c| {
        out.push([corner + a, corner + b, corner + c]);
    });
    ok.then_some(out)
}

/// The MC tessellation of `value <= iso` over `grid` (parallel over z layers).
pub fn tessellate(grid: &Grid<'_>, iso: f64) -> Result<Tessellation, McError> {
    grid.validate(iso)?;
    let [nx, ny, nz] = grid.dims;
    let h = grid.spacing;
    let layers: Vec<(Vec<[u32; 3]>, Vec<BoundaryCell>, usize)> = (0..nz - 1)
        .into_par_iter()
        .map(|z| {
            let mut inner = Vec::new();
            let mut bnd = Vec::new();
            let mut failed = 0;
            for y in 0..ny - 1 {
                for x in 0..nx - 1 {
                    let v = grid.cube(x, y, z, iso);
                    let index = mc::cube_index(&v);
                    let cube = [x as u32, y as u32, z as u32];
                    if index == 0 {
                        inner.push(cube);
                    } else if index != 255 {
                        let (moments, ok) = boundary_cell(&v, index, h);
                        failed += usize::from(!ok);
                        bnd.push(BoundaryCell {
                            cube,
                            corner: grid.world([x as f64, y as f64, z as f64]),
                            moments,
                        });
                    }
                }
            }
            (inner, bnd, failed)
        })
        .collect();
    let mut t = Tessellation {
        spacing: h,
        origin: grid.origin,
        inner: Vec::new(),
        boundary: Vec::new(),
        failed: 0,
    };
    for (i, b, f) in layers {
        t.inner.extend_from_slice(&i);
        t.boundary.extend_from_slice(&b);
        t.failed += f;
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_triangles_bound_the_cells_volumes() {
        let (v, o, h) = crate::sdf::chapter5_grid("sphere", 16);
        let g = Grid::new(&v, [16; 3]).with_frame(o, h);
        let t = tessellate(&g, 0.0).unwrap();
        let vol = |tris: &[[DVec3; 3]]| -> f64 {
            tris.iter().map(|[a, b, c]| a.dot(b.cross(*c)) / 6.0).sum()
        };
        let inner = cell_triangles(&g, 0.0, t.inner[0]).unwrap();
        assert_eq!(inner.len(), 12);
        assert!((vol(&inner) - h.x * h.y * h.z).abs() < 1e-12);
        assert!(!t.boundary.is_empty());
        for b in t.boundary.iter().take(200) {
            let tris = cell_triangles(&g, 0.0, b.cube).unwrap();
            assert!((vol(&tris) - b.volume()).abs() < 1e-12, "{:?}", b.cube);
        }
        // closed: the area vector of a closed surface vanishes
        for b in t.boundary.iter().take(200) {
            let tris = cell_triangles(&g, 0.0, b.cube).unwrap();
            let a: DVec3 = tris.iter().map(|[p, q, r]| (*q - *p).cross(*r - *p)).sum();
            assert!(a.length() < 1e-12, "{:?} {a}", b.cube);
        }
        assert!(cell_triangles(&g, 0.0, [0, 0, 0]).is_none()); // outside
        assert!(cell_triangles(&g, 0.0, [15, 0, 0]).is_none()); // off the grid
    }
}
