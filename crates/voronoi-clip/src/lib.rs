//! Clipped Voronoi tessellations (thesis section 6.1, eq. 2.10): the Voronoi cells of sites
//! `x_i` intersected with the volume `V` bounded by a closed triangle mesh (module `clip3`), or
//! with a simple polygon in 2D (module `clip2`).

pub mod clip2;
pub mod clip3;
pub mod domain;
pub mod lattice;
pub mod mesh;

pub use domain::{MeshDomain, PolygonDomain};
pub use tessellation::{Tessellation, Tessellator};

pub use clip3::{
    clip_mesh, clip_mesh_warm, Cell, CellMesh, ClipError, ClipOptions, ClipStats, ClipTimes,
    Clipped, Support, WarmStart, ON_SURFACE,
};

/// [`clip_mesh`] for a [`mesh::TriMesh`] (validate it first: [`mesh::validate`]).
pub fn clip(
    mesh: &mesh::TriMesh,
    sites: &[glam::DVec3],
    opts: &ClipOptions,
) -> Result<Clipped, ClipError> {
    clip_mesh(&mesh.vertices, &mesh.triangles, sites, opts)
}
