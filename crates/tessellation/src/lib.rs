//! The vocabulary of clipped Voronoi tessellations, shared by the clippers (`voronoi-clip`'s
//! mesh and polygon clippers, `implicit-clip`) and by everything that consumes their output
//! (`cvt-opt`, `hier-cvt`, `cvt-render`, `vcvt`, later `animate`) without depending on a
//! clipper:
//!
//! - [`Cell`] (3D) and [`Cell2`] (2D): one clipped cell `Omega_i ∩ V` with its moments;
//! - [`CellMesh`]: a cell's closed boundary triangulation, each triangle with a typed
//!   [`Support`] (the surface, or the bisector with a Delaunay neighbour);
//! - [`Adjacency`]: the cell adjacency (the sites' Delaunay neighbour graph, which holds every
//!   pair of cells sharing a face inside the domain), CSR;
//! - [`Lattice3`], [`Lattice2`]: the lattice bases of thesis 3.3 (the initialisations place
//!   sites on them; `voronoi-clip` computes their cells);
//! - [`Tessellator`]: the stateful interface `update(sites) -> &Tessellation` that each clipper
//!   implements in its own crate, and [`Tessellation`], what one update produces.
//!
//! The crate depends on `glam` only: it holds data and contracts, no clipping.

mod adjacency;
mod cell;
mod lattice;
mod mesh;
mod tessellator;

pub use adjacency::Adjacency;
pub use cell::{Cell, Cell2};
pub use lattice::{Lattice2, Lattice3};
pub use mesh::{CellMesh, Support};
pub use tessellator::{flat3, sites3, CellMoments, Cells, Density, Tessellation, Tessellator};
