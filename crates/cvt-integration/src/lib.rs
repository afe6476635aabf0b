//! Integration tests and examples of the optimisers on the real clippers.
//!
//! `cvt-opt` and `hier-cvt` see cells only through `tessellation::Tessellator`; the clippers
//! (`voronoi-clip`, `implicit-clip`) implement it. The two sides sit on one level of the order in
//! `docs/architecture.md` and never depend on each other, not even for tests. Their tests together
//! (Lloyd and L-BFGS on `MeshDomain`, `PolygonDomain` and `ImplicitDomain`, the initialisations,
//! the Monte-Carlo check of the energy, the hierarchical CVT) live here, in `tests/`, with the
//! examples `cvtrun`, `lbfgs_compare` and `hier` in `examples/`.
//!
//! The library itself is empty.
