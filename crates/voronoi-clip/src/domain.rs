//! The clippers of this crate as [`Tessellator`]s bound to their domain: [`MeshDomain`] (the
//! volume of a closed triangle mesh, [`crate::clip3`]) and [`PolygonDomain`] (the inside of a
//! simple polygon, [`crate::clip2`]). The optimiser (`cvt-opt`) sees only the
//! [`tessellation::Tessellator`] interface, so a new domain is a new implementation here (or in
//! its own crate), not an edit of the optimiser.
//!
//! State: each keeps the [`Tessellation`] of its last update (cleared before the next clip, so
//! the peak memory is that of one clip). A warm start (reusing the previous Delaunay
//! triangulation and clip when the sites move a little) belongs in this state.

use crate::clip2::{clip_voronoi_2d_with_adjacency, Clip2Error, Polygon};
use crate::mesh::{Inside, TriMesh};
use crate::{clip, clip_mesh_warm, ClipError, ClipOptions, ClipTimes, WarmStart};
use glam::{DVec2, DVec3};
use tessellation::{flat3, sites3, CellMoments, Cells, Density, Tessellation, Tessellator};

/// Keast's 5-point rule on the tetrahedron, exact for degree 3: barycentric points and
/// weights (summing to 1).
const TET_RULE: [([f64; 4], f64); 5] = [
    ([0.25, 0.25, 0.25, 0.25], -0.8),
    ([0.5, 1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0], 0.45),
    ([1.0 / 6.0, 0.5, 1.0 / 6.0, 1.0 / 6.0], 0.45),
    ([1.0 / 6.0, 1.0 / 6.0, 0.5, 1.0 / 6.0], 0.45),
    ([1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0, 0.5], 0.45),
];

/// Strang and Fix's 4-point rule on the triangle, exact for degree 3.
const TRI_RULE: [([f64; 3], f64); 4] = [
    ([1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0], -27.0 / 48.0),
    ([0.6, 0.2, 0.2], 25.0 / 48.0),
    ([0.2, 0.6, 0.2], 25.0 / 48.0),
    ([0.2, 0.2, 0.6], 25.0 / 48.0),
];

/// `∫ rho`, `∫ rho (x - o)`, `∫ rho |x - o|^2` accumulated over signed simplices with apex `o`.
#[derive(Default)]
struct Weighted {
    m: f64,
    first: DVec3,
    second: f64,
}

impl Weighted {
    /// Adds the quadrature of one signed simplex of volume `vol` at the absolute points `pts`.
    fn add(&mut self, o: DVec3, vol: f64, pts: impl Iterator<Item = (DVec3, f64)>, rho: &Density) {
        for (p, w) in pts {
            let r = rho(p) * w * vol;
            let d = p - o;
            self.m += r;
            self.first += d * r;
            self.second += d.length_squared() * r;
        }
    }

    /// The cell moments, centroid absolute.
    fn finish(self, o: DVec3, g: f64, boundary: bool) -> CellMoments {
        if self.m <= 0.0 {
            return CellMoments {
                mass: 0.0,
                centroid: o,
                polar: 0.0,
                g,
                boundary,
            };
        }
        let c = self.first / self.m;
        CellMoments {
            mass: self.m,
            centroid: o + c,
            polar: (self.second - self.m * c.length_squared()).max(0.0),
            g,
            boundary,
        }
    }
}

/// The volume bounded by a closed triangle mesh (validated by the caller, e.g. with
/// [`crate::mesh::load_validated`]), clipped by [`crate::clip`].
pub struct MeshDomain {
    mesh: TriMesh,
    inside: Inside,
    volume: f64,
    threads: usize,
    /// Clip with [`ClipOptions::winding`] (a surface that intersects itself).
    winding: bool,
    density: Option<Density>,
    state: Tessellation,
    /// The sites of the last update (flat), whose tessellation `state` is.
    sites: Vec<f64>,
    /// The clip phases of every update, summed.
    times: ClipTimes,
    /// The warm start carried from one update to the next (`None`: every clip from scratch).
    warm: Option<WarmStart>,
}

impl MeshDomain {
    /// A domain of `mesh`; `threads` as in [`ClipOptions::threads`] (0: all cores).
    pub fn new(mesh: TriMesh, threads: usize) -> MeshDomain {
        let inside = Inside::new(&mesh);
        let volume = mesh.volume();
        MeshDomain {
            mesh,
            inside,
            volume,
            threads,
            winding: false,
            density: None,
            state: Tessellation::default(),
            sites: Vec::new(),
            times: ClipTimes::default(),
            warm: Some(WarmStart::default()),
        }
    }

    /// The same domain without the warm start: every update triangulates from scratch (the
    /// results are the same bit for bit; for measuring what the warm start saves).
    pub fn cold(mut self) -> MeshDomain {
        self.warm = None;
        self
    }

    /// The warm start's counters (`None` for a [`MeshDomain::cold`] domain).
    pub fn warm_start(&self) -> Option<&WarmStart> {
        self.warm.as_ref()
    }

    /// The last update's tessellation when it was of `sites` (flat), else `None`: what an
    /// optimiser's caller takes instead of clipping the final sites once more.
    pub fn last_at(&self, sites: &[f64]) -> Option<&Tessellation> {
        (self.sites == sites).then_some(&self.state)
    }

    /// [`MeshDomain::last_at`], taken out of the domain.
    pub fn into_last_at(self, sites: &[f64]) -> Option<Tessellation> {
        (self.sites == sites).then_some(self.state)
    }

    /// The clip phases of all updates so far, summed.
    pub fn clip_times(&self) -> &ClipTimes {
        &self.times
    }

    /// The same domain with the density `rho`: each cell's moments are then integrated by a
    /// degree-3 quadrature (Keast) on the signed tetrahedra that cone its closed boundary
    /// triangulation from its site (exact for `rho` linear). Costs the cell triangulations.
    pub fn with_density(mut self, rho: Density) -> MeshDomain {
        self.density = Some(rho);
        self
    }

    /// The same domain for a closed surface that may intersect itself: clipped with
    /// [`ClipOptions::winding`], the volume counted with the winding number as multiplicity
    /// (the domain's measure, the mesh's signed volume, is that integral), sites sampled where
    /// the winding number is nonzero ([`Inside::contains`]).
    pub fn with_winding(mut self) -> MeshDomain {
        self.winding = true;
        self
    }

    /// The mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }
}

/// The moments of a 3D cell weighted by `rho`, from its boundary mesh coned from the site `o`.
fn weighted3(cell: &crate::Cell, mesh: &crate::CellMesh, o: DVec3, rho: &Density) -> CellMoments {
    let mut w = Weighted::default();
    for t in &mesh.triangles {
        let [a, b, cc] = t.map(|v| mesh.vertices[v as usize]);
        let vol = (a - o).dot((b - o).cross(cc - o)) / 6.0;
        let pts = TET_RULE
            .iter()
            .map(|(l, wt)| (o * l[0] + a * l[1] + b * l[2] + cc * l[3], *wt));
        w.add(o, vol, pts, rho);
    }
    w.finish(o, cell.g, cell.boundary)
}

impl Tessellator for MeshDomain {
    type Error = ClipError;

    fn dim(&self) -> usize {
        3
    }
    fn measure(&self) -> f64 {
        self.volume
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.inside.bbox()
    }
    fn contains(&self, p: &[f64]) -> bool {
        self.inside.contains(DVec3::new(p[0], p[1], p[2]))
    }
    fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        flat3(&crate::mesh::sample_inside(&self.mesh, n, seed))
    }
    fn update(&mut self, sites: &[f64]) -> Result<&Tessellation, ClipError> {
        self.state = Tessellation::default();
        self.sites.clear();
        let pts = sites3(sites);
        let opts = ClipOptions {
            threads: self.threads,
            meshes: self.density.is_some(),
            winding: self.winding,
        };
        let (v, t) = (&self.mesh.vertices, &self.mesh.triangles);
        let c = match self.warm.as_mut() {
            Some(w) => clip_mesh_warm(v, t, &pts, &opts, w)?,
            None => clip(&self.mesh, &pts, &opts)?,
        };
        self.times.add(&c.times);
        let moments = match &self.density {
            Some(rho) => c
                .cells
                .iter()
                .zip(&c.meshes)
                .zip(&pts)
                .map(|((cell, mesh), &o)| weighted3(cell, mesh, o, rho))
                .collect(),
            None => c.cells.iter().map(crate::Cell::moments).collect(),
        };
        self.state = Tessellation {
            moments,
            cells: Cells::Three(c.cells),
            meshes: c.meshes,
            adjacency: Some(c.adjacency),
        };
        self.sites.extend_from_slice(sites);
        Ok(&self.state)
    }
}

/// The inside of a simple polygon (2D), clipped by [`crate::clip2::clip_voronoi_2d`].
pub struct PolygonDomain {
    poly: Polygon,
    area: f64,
    density: Option<Density>,
    lo: DVec2,
    hi: DVec2,
    state: Tessellation,
}

impl PolygonDomain {
    /// A domain of `poly` (validated by [`Polygon::new`]).
    pub fn new(poly: Polygon) -> PolygonDomain {
        let area = poly.area();
        let (lo, hi) = poly.vertices.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        PolygonDomain {
            poly,
            area,
            density: None,
            lo,
            hi,
            state: Tessellation::default(),
        }
    }

    /// The same domain with the density `rho` (called with `z = 0`): cell moments by a
    /// degree-3 quadrature (Strang–Fix) on the signed triangles that fan each cell's boundary
    /// loops from its site (exact for `rho` linear).
    pub fn with_density(mut self, rho: Density) -> PolygonDomain {
        self.density = Some(rho);
        self
    }

    /// The polygon.
    pub fn polygon(&self) -> &Polygon {
        &self.poly
    }
}

/// The moments of a 2D cell weighted by `rho`, from its loops fanned from the site `o`.
fn weighted2(cell: &crate::clip2::Cell2, o: DVec2, rho: &Density) -> CellMoments {
    let o3 = o.extend(0.0);
    let mut w = Weighted::default();
    for lp in &cell.loops {
        for k in 0..lp.len() {
            let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
            let area = (a - o).perp_dot(b - o) / 2.0;
            let pts = TRI_RULE
                .iter()
                .map(|(l, wt)| ((o * l[0] + a * l[1] + b * l[2]).extend(0.0), *wt));
            w.add(o3, area, pts, rho);
        }
    }
    w.finish(o3, cell.g, cell.boundary)
}

impl Tessellator for PolygonDomain {
    type Error = Clip2Error;

    fn dim(&self) -> usize {
        2
    }
    fn measure(&self) -> f64 {
        self.area
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (self.lo.extend(0.0), self.hi.extend(0.0))
    }
    fn contains(&self, p: &[f64]) -> bool {
        self.poly.contains(DVec2::new(p[0], p[1]))
    }
    fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        self.poly
            .sample(n, seed)
            .iter()
            .flat_map(|p| p.to_array())
            .collect()
    }
    fn update(&mut self, sites: &[f64]) -> Result<&Tessellation, Clip2Error> {
        self.state = Tessellation::default();
        let pts: Vec<DVec2> = sites
            .chunks_exact(2)
            .map(|c| DVec2::new(c[0], c[1]))
            .collect();
        let (cells, adjacency) = clip_voronoi_2d_with_adjacency(&self.poly, &pts)?;
        let moments = match &self.density {
            Some(rho) => cells
                .iter()
                .zip(&pts)
                .map(|(cell, &o)| weighted2(cell, o, rho))
                .collect(),
            None => cells.iter().map(crate::clip2::Cell2::moments).collect(),
        };
        self.state = Tessellation {
            moments,
            cells: Cells::Two(cells),
            meshes: Vec::new(),
            adjacency: Some(adjacency),
        };
        Ok(&self.state)
    }
}
