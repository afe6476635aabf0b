//! The stateful interface of a clipper: sites in, a [`Tessellation`] out.

use crate::{Adjacency, Cell, Cell2, CellMesh};
use glam::DVec3;
use std::sync::Arc;

/// The moments of one clipped cell that the CVT energy needs (thesis eq. 2.11–2.12), weighted
/// by the domain's density `rho` (1 unless the tessellator was given one).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CellMoments {
    /// `m_i = ∫_{Ω_i} rho` (the volume, or area in 2D, for `rho = 1`; 0 for an empty cell).
    pub mass: f64,
    /// The centroid `c_i = ∫ rho x / m_i` (unused components 0; the site itself for an empty
    /// cell).
    pub centroid: DVec3,
    /// `∫_{Ω_i} rho |x - c_i|^2`.
    pub polar: f64,
    /// `G(Ω_i)` (eq. 3.4) of the cell's shape (unweighted); NaN for an empty cell.
    pub g: f64,
    /// The cell meets the shape's boundary.
    pub boundary: bool,
}

/// A density `rho(x) > 0` over the domain (thesis eq. 2.11; future work 7.2 wants smaller
/// cells near the boundary). In 2D the `z` component is 0.
pub type Density = Arc<dyn Fn(DVec3) -> f64 + Send + Sync>;

/// The clipped cells of one update, in the tessellator's dimension.
#[derive(Clone, Debug, PartialEq)]
pub enum Cells {
    /// A 2D tessellation (a polygon).
    Two(Vec<Cell2>),
    /// A 3D tessellation (a mesh, an implicit shape).
    Three(Vec<Cell>),
}

impl Default for Cells {
    fn default() -> Self {
        Cells::Three(Vec::new())
    }
}

impl Cells {
    /// The number of cells.
    pub fn len(&self) -> usize {
        match self {
            Cells::Two(c) => c.len(),
            Cells::Three(c) => c.len(),
        }
    }

    /// No cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What one [`Tessellator::update`] produces: one entry per site, in input order.
#[derive(Clone, Debug, Default)]
pub struct Tessellation {
    /// The cells' (density-weighted) moments, what the optimiser reads.
    pub moments: Vec<CellMoments>,
    /// The cells themselves (unweighted moments, surface areas, faces, loops).
    pub cells: Cells,
    /// Each cell's boundary triangulation when the tessellator keeps them (3D only), else
    /// empty.
    pub meshes: Vec<CellMesh>,
    /// The cell adjacency (the sites' Delaunay neighbour graph, see [`Adjacency`]) when the
    /// tessellator computes it (`voronoi-clip`'s mesh and polygon domains do), else `None`.
    pub adjacency: Option<Adjacency>,
}

/// A clipper bound to one domain (a triangle mesh, a polygon, an implicit shape) that turns
/// sites into their clipped Voronoi tessellation.
///
/// It is stateful: [`Tessellator::update`] takes `&mut self`, so a tessellator keeps what one
/// update computed for the next (today the last [`Tessellation`]; a warm start of the Delaunay
/// triangulation and of the clip from the previous sites belongs here too). The result is a
/// function of the sites alone: an update gives the same bits whatever came before.
///
/// Sites are flat `f64` slices, [`Tessellator::dim`] coordinates per site.
pub trait Tessellator {
    /// Why an update failed.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The dimension `m` (2 or 3).
    fn dim(&self) -> usize;
    /// The volume (area in 2D) of the domain, the reference measure of the optimiser.
    fn measure(&self) -> f64;
    /// The axis-aligned bounding box `(min, max)` of the domain (unused components 0 in 2D).
    fn bbox(&self) -> (DVec3, DVec3);
    /// Whether the point `p` ([`Tessellator::dim`] coordinates) is inside the domain.
    fn contains(&self, p: &[f64]) -> bool;
    /// `n` uniform random points inside (flat), reproducible for `seed`.
    fn sample(&self, n: usize, seed: u64) -> Vec<f64>;
    /// The clipped tessellation of `sites` (flat); kept until the next update.
    fn update(&mut self, sites: &[f64]) -> Result<&Tessellation, Self::Error>;
}

/// The flat sites of [`Tessellator::update`] (3 coordinates a site) as points; a trailing
/// incomplete site is ignored.
pub fn sites3(sites: &[f64]) -> Vec<DVec3> {
    sites
        .chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect()
}

/// Points as the flat coordinates of [`Tessellator::sample`] (3 a point).
pub fn flat3(points: &[DVec3]) -> Vec<f64> {
    points.iter().flat_map(|p| p.to_array()).collect()
}
