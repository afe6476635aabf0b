//! What the tracker sees (thesis 6.2.5.3): the template's points and each frame's observations,
//! each a CVT's sites (inner points, with their distance to the surface) and points of the
//! surface (with their normals).

use crate::decompose::FrameCvt;
use crate::track::{Kind, Observation, Sample, Template};
use geometry::bvh::PointBvh;
use geometry::surface::{Surface, SurfaceError, SurfacePoint, TriSurface};
use glam::DVec3;
use tessellation::Support;

/// The surface pieces of a CVT's cells (their `Support::Surface` triangles) as one triangle
/// soup, with the cell of each triangle.
pub struct Pieces {
    /// Vertices (each piece keeps its own).
    pub vertices: Vec<DVec3>,
    /// Triangles, outward.
    pub triangles: Vec<[u32; 3]>,
    /// The cell of each triangle.
    pub cell: Vec<u32>,
    /// The cell of each vertex.
    pub vertex_cell: Vec<u32>,
}

/// The boundary pieces of `cvt`'s cells (it must hold the cells' meshes).
pub fn pieces(cvt: &FrameCvt) -> Pieces {
    let mut p = Pieces {
        vertices: Vec::new(),
        triangles: Vec::new(),
        cell: Vec::new(),
        vertex_cell: Vec::new(),
    };
    for (i, m) in cvt.meshes.iter().enumerate() {
        let mut map = vec![u32::MAX; m.vertices.len()];
        for (t, s) in m.triangles.iter().zip(&m.support) {
            if *s != Support::Surface {
                continue;
            }
            let tri = t.map(|v| {
                let slot = &mut map[v as usize];
                if *slot == u32::MAX {
                    *slot = p.vertices.len() as u32;
                    p.vertices.push(m.vertices[v as usize]);
                    p.vertex_cell.push(i as u32);
                }
                *slot
            });
            p.triangles.push(tri);
            p.cell.push(i as u32);
        }
    }
    p
}

/// The pieces of `p` that bound the volume `inside` answers for (a self-intersecting frame's,
/// the template's): a triangle is kept when its centroid does
/// ([`geometry::mesh::Inside::bounding_triangles`], `eps` along its normal); the pieces of
/// triangles buried inside another part (a leg pressed into the body) are dropped, as the
/// measure drops those parts of the true surface ([`super::measure::outer_points`]).
pub fn bounding(p: Pieces, inside: &geometry::mesh::Inside, eps: f64) -> Pieces {
    let keep = inside.bounding_triangles(&p.vertices, &p.triangles, eps);
    let mut out = Pieces {
        vertices: Vec::new(),
        triangles: Vec::new(),
        cell: Vec::new(),
        vertex_cell: Vec::new(),
    };
    let mut map = vec![u32::MAX; p.vertices.len()];
    for k in keep {
        let tri = p.triangles[k as usize].map(|v| {
            let slot = &mut map[v as usize];
            if *slot == u32::MAX {
                *slot = out.vertices.len() as u32;
                out.vertices.push(p.vertices[v as usize]);
                out.vertex_cell.push(p.vertex_cell[v as usize]);
            }
            *slot
        });
        out.triangles.push(tri);
        out.cell.push(p.cell[k as usize]);
    }
    out
}

/// Points for nearest-neighbour queries (distances, not squared): `geometry::bvh::PointBvh`.
pub struct PointIndex(PointBvh);

impl PointIndex {
    /// An index of `points`.
    pub fn new(points: Vec<DVec3>) -> PointIndex {
        PointIndex(PointBvh::new(points))
    }

    /// The index of the point nearest to `p` and its distance (`None` without points).
    pub fn nearest(&self, p: DVec3) -> Option<(u32, f64)> {
        self.0.nearest(p).map(|(i, d2)| (i, d2.sqrt()))
    }
}

/// The inner samples of a CVT: the sites of its non-empty cells, each with its distance to the
/// surface (`depth`), and the index of its cell.
pub fn inner_samples(
    cvt: &FrameCvt,
    depth: impl Fn(DVec3) -> Result<f64, SurfaceError>,
) -> Result<(Vec<Sample>, Vec<u32>), SurfaceError> {
    let mut samples = Vec::with_capacity(cvt.sites.len());
    let mut cells = Vec::with_capacity(cvt.sites.len());
    for (i, (&p, c)) in cvt.sites.iter().zip(&cvt.cells).enumerate() {
        if c.volume > 0.0 {
            let depth = depth(p)?;
            samples.push(Sample {
                p,
                kind: Kind::Inner { depth },
            });
            cells.push(i as u32);
        }
    }
    Ok((samples, cells))
}

/// Surface points as samples.
pub fn surface_samples(points: &[SurfacePoint]) -> Vec<Sample> {
    points
        .iter()
        .map(|s| Sample {
            p: s.point,
            kind: Kind::Surface { normal: s.normal },
        })
        .collect()
}

/// The template of thesis 6.2.5 from a CVT with its cells' meshes and its patches
/// (`patch_of_cell`): its sites as inner points and `surface_points` blue-noise points of its
/// boundary pieces as surface points, each in the patch of the cell that holds it (the cell of
/// the nearest site: a clipped cell is its Voronoi cell in the shape).
pub fn template(
    cvt: &FrameCvt,
    p: &Pieces,
    patch_of_cell: &[u32],
    patches: usize,
    neighbours: Vec<[u32; 2]>,
    surface_points: usize,
    seed: u64,
) -> Result<Template, SurfaceError> {
    let surface = TriSurface::new(p.vertices.clone(), p.triangles.clone())?;
    let (mut samples, cells) = inner_samples(cvt, |x| Ok(surface.closest(x)?.point.distance(x)))?;
    let mut patch: Vec<u32> = cells.iter().map(|&c| patch_of_cell[c as usize]).collect();
    let sites = PointIndex::new(cvt.sites.clone());
    let points = surface.sample(surface_points, seed)?;
    for s in &points {
        let cell = sites.nearest(s.point).map_or(0, |(c, _)| c);
        patch.push(patch_of_cell[cell as usize]);
    }
    samples.extend(surface_samples(&points));
    Ok(Template {
        samples,
        patch,
        patches,
        neighbours,
    })
}

/// One frame's observation: its CVT's sites (with `depth`, their distance to the frame's
/// surface) and its surface points.
pub fn observation(
    cvt: &FrameCvt,
    depth: impl Fn(DVec3) -> Result<f64, SurfaceError>,
    points: &[SurfacePoint],
) -> Result<Observation, SurfaceError> {
    let (mut samples, _) = inner_samples(cvt, depth)?;
    samples.extend(surface_samples(points));
    Ok(Observation { samples })
}
