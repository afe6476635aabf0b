//! Closed triangle meshes: the volume `V` of the clipped tessellations.
//!
//! The mesh type and its queries ([`TriMesh`], [`validate`], [`Inside`], [`sample_inside`],
//! [`self_intersections`], [`MeshError`]) live in `geometry::mesh`, the readers ([`load`],
//! [`load_validated`], [`ply`]) in `mesh-io`; both are re-exported here at their old paths.

pub use geometry::mesh::*;
pub use mesh_io::{load, load_validated, load_validated_with, ply};
