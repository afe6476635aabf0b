//! Clipped Voronoi tessellations of implicit shapes (thesis section 5.2).
//!
//! An implicit shape is a function `f: R^3 -> R` with **`f(x) < 0` inside the volume `V`,
//! `f(x) > 0` outside and `f(x) = 0` on its surface `S`** (the convention of signed distance
//! functions). The thesis's indicator function (1 inside, 0 outside) is accepted through
//! [`Indicator`], which maps it onto this convention. The trait [`Implicit`] and [`Indicator`]
//! live in `geometry::implicit` (re-exported here): any crate can define a shape without
//! depending on this clipper.
//!
//! Modules:
//! - [`shapes`]: analytic shapes with exact gradients and volumes, CSG (the test shapes of
//!   thesis 5.3);
//! - [`spec`]: the command-line syntax of those shapes (`difference(box(1,1,1), sphere(1.3))`);
//! - [`hull`]: an exact-predicate 3D convex hull (thesis 5.2.2.2), `geometry::hull`
//!   re-exported;
//! - [`domain`]: [`ImplicitDomain`], the clipper as a `tessellation::Tessellator` (what
//!   `cvt-opt` optimises);
//! - [`clip`]: the clipped Voronoi tessellation, CVT1 / CVT2 and sharp features (thesis 5.2.2,
//!   Figures 5.1 and 5.3), and the reconstructed boundary surface.

pub mod grid;
pub mod mesh_sdf;
pub mod points;

use glam::DVec3;

pub mod clip;
pub mod domain;
pub mod dual;
pub mod shapes;
pub mod spec;

pub use clip::{
    boundary_surface, check_coverage, clip_implicit, Cell, ClipError, ClipOptions, ClipStats,
    Cvt2Rays, ImplicitClip, Method, RootFinder, Support, VertexKey, MIN_COVERAGE,
};
pub use domain::{DomainError, ImplicitDomain, REFERENCE_SITES};
pub use geometry::hull::{self, convex_hull, Hull, HullError};
pub use geometry::implicit::{Implicit, Indicator};
pub use shapes::{
    AnalyticShape, BoxShape, Capsule, Difference, GyroidInSphere, Intersection, Sphere, Torus,
    Union,
};
pub use spec::{parse, SpecError, SpecProblem};
pub use tessellation::CellMesh;

pub use geometry::rng::SplitMix64;

/// `n` points uniformly distributed inside `shape` (`value < 0`), by rejection sampling in its
/// bounding box; fewer when `max_tries` candidates are exhausted (a shape with a tiny volume
/// fraction of its box). Reproducible for `seed`.
pub fn sample_inside(shape: &dyn Implicit, n: usize, seed: u64, max_tries: usize) -> Vec<DVec3> {
    let (lo, hi) = shape.bbox();
    let mut r = SplitMix64::new(seed);
    let mut out = Vec::with_capacity(n);
    let mut tries = 0;
    while out.len() < n && tries < max_tries {
        tries += 1;
        let p = r.in_box(lo, hi);
        if shape.value(p) < 0.0 {
            out.push(p);
        }
    }
    out
}
