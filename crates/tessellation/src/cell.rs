//! Clipped cells with their moments.

use crate::CellMoments;
use glam::{DMat2, DMat3, DVec2, DVec3};

/// One clipped cell `Omega_i ∩ V` of a 3D tessellation (a mesh or an implicit shape).
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The site's index in the input.
    pub site: u32,
    /// Volume (0 for an empty cell: a site outside `V` whose cell misses it, or a duplicate).
    pub volume: f64,
    /// Centroid (the site itself for an empty cell).
    pub centroid: DVec3,
    /// Second moment about the centroid, `∫ (x - c)(x - c)^T`.
    pub second: DMat3,
    /// Area of the surface `S` inside the cell.
    pub surface_area: f64,
    /// Number of Voronoi faces (Delaunay neighbours) whose face meets `V`. Faces are counted
    /// per Delaunay neighbour of the symbolically perturbed triangulation, so in co-spherical
    /// configurations some have zero area (measured with `voronoi_clip::lattice`): the cubic
    /// lattice's cell counts 14 (6 squares, 8 faces shrunk to corners), the FCC cell 14 (12
    /// rhombi, 2 points), the hexagonal prism 14 (8 faces, 6 points), the BCC cell 14 (all
    /// real).
    pub faces: u32,
    /// The cell meets the surface.
    pub boundary: bool,
    /// G of eq. 3.4 (m = 3); `NaN` for an empty cell.
    pub g: f64,
}

impl Cell {
    /// The cell's unweighted moments as the optimiser reads them (the polar moment is the
    /// trace of [`Cell::second`]): what a 3D tessellator without a density reports.
    pub fn moments(&self) -> CellMoments {
        CellMoments {
            mass: self.volume,
            centroid: self.centroid,
            polar: self.second.x_axis.x + self.second.y_axis.y + self.second.z_axis.z,
            g: self.g,
            boundary: self.boundary,
        }
    }
}

/// One clipped Voronoi cell `Ω_i = C_i ∩ P` of a polygon (eq. 2.10) with its moments.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell2 {
    /// Index of the site (input order).
    pub site: u32,
    /// `|Ω_i|` (0 for an empty cell).
    pub area: f64,
    /// Centroid `∫ x / |Ω_i|` (eq. 2.11 with uniform density); the site itself for an empty
    /// cell.
    pub centroid: DVec2,
    /// Second moment about the centroid, `∫ (x - c)(x - c)^T` (its trace is the cell's term of
    /// the CVT energy, eq. 2.12).
    pub second: DMat2,
    /// The cell meets the polygon boundary (see `voronoi_clip::clip2` on the perturbation for
    /// cells touching `∂P` only along a Voronoi edge or in a point).
    pub boundary: bool,
    /// `G` of eq. 3.4 with m = 2; NaN for an empty cell.
    pub g: f64,
    /// Boundary loops of `Ω_i`, each closed (the last vertex joins the first, not repeated)
    /// and counter-clockwise; several when `C_i` meets a non-convex polygon in several pieces;
    /// empty for an empty cell. Consecutive equal points are merged and loops of fewer than
    /// three points (zero area) dropped. With degenerate input two loops, or two stretches of
    /// one loop, may touch (the limit of the perturbed configuration).
    pub loops: Vec<Vec<DVec2>>,
}

impl Cell2 {
    /// The cell's unweighted moments as the optimiser reads them (centroid with `z = 0`, the
    /// polar moment the trace of [`Cell2::second`]).
    pub fn moments(&self) -> CellMoments {
        CellMoments {
            mass: self.area,
            centroid: self.centroid.extend(0.0),
            polar: self.second.x_axis.x + self.second.y_axis.y,
            g: self.g,
            boundary: self.boundary,
        }
    }
}
