//! A clipped cell as a homogeneous rigid body.

use glam::{DMat3, DVec3};
use tessellation::{Cell, CellMesh};

/// A cell's rigid-body data in template coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct CellBody {
    /// Mass `ρ V`.
    pub mass: f64,
    /// Centre of mass: the cell's exact centroid.
    pub centroid: DVec3,
    /// Inertia tensor about the centroid, template axes: `ρ (tr(S) Id - S)` with the cell's
    /// exact second moment `S = ∫ (x - c)(x - c)ᵀ`.
    pub inertia: DMat3,
    /// The cell's vertices (its collider is their convex hull: the cell itself where the
    /// volume clipped it convexly, a convex approximation where the surface cut it).
    pub hull: Vec<DVec3>,
}

impl CellBody {
    /// The body of one clipped cell of density `density`: `None` for an empty cell or one
    /// whose mesh is missing (fewer than 4 vertices).
    pub fn from_cell(cell: &Cell, mesh: &CellMesh, density: f64) -> Option<CellBody> {
        if cell.volume <= 0.0 || mesh.vertices.len() < 4 {
            return None;
        }
        let s = cell.second;
        let trace = s.x_axis.x + s.y_axis.y + s.z_axis.z;
        Some(CellBody {
            mass: density * cell.volume,
            centroid: cell.centroid,
            inertia: (DMat3::from_diagonal(DVec3::splat(trace)) - s) * density,
            hull: mesh.vertices.clone(),
        })
    }
}

/// The bodies of a CVT's cells (`None` for an empty cell or a missing mesh), density
/// `density`.
pub fn bodies(cells: &[Cell], meshes: &[CellMesh], density: f64) -> Vec<Option<CellBody>> {
    cells
        .iter()
        .zip(meshes)
        .map(|(c, m)| CellBody::from_cell(c, m, density))
        .collect()
}

/// Whether `points` span a volume (four of them not coplanar), decided exactly: whether
/// [`geometry::hull::convex_hull`] (exact predicates) has a hull of them.
pub fn spans_volume(points: &[DVec3]) -> bool {
    geometry::hull::convex_hull(points).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_of_a_unit_cube_cell() {
        // S of the unit cube about its centre: diag(1/12)
        let cell = Cell {
            site: 0,
            volume: 1.0,
            centroid: DVec3::splat(0.5),
            second: DMat3::from_diagonal(DVec3::splat(1.0 / 12.0)),
            surface_area: 0.0,
            faces: 6,
            boundary: false,
            g: f64::NAN,
        };
        let corners: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64))
            .collect();
        let mesh = CellMesh {
            vertices: corners,
            triangles: Vec::new(),
            support: Vec::new(),
        };
        let b = CellBody::from_cell(&cell, &mesh, 2.0).unwrap();
        assert_eq!(b.mass, 2.0);
        // m a²/6 about every axis of a cube of side a
        let want = DMat3::from_diagonal(DVec3::splat(2.0 / 6.0));
        assert!(
            (b.inertia - want).abs_diff_eq(DMat3::ZERO, 1e-15),
            "{:?}",
            b.inertia
        );
        assert!(spans_volume(&b.hull));
        let flat: Vec<DVec3> = b.hull.iter().map(|v| DVec3::new(v.x, v.y, 0.0)).collect();
        assert!(!spans_volume(&flat));
        assert!(!spans_volume(&[
            DVec3::ZERO,
            DVec3::X,
            DVec3::X * 2.0,
            DVec3::X * 3.0
        ]));
        let empty = Cell {
            volume: 0.0,
            ..cell
        };
        assert!(CellBody::from_cell(&empty, &mesh, 1.0).is_none());
    }
}
