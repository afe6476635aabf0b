//! Clipped Voronoi tessellations of implicit shapes (thesis section 5.2).
//!
//! An implicit shape is a function `f: R^3 -> R` with **`f(x) < 0` inside the volume `V`,
//! `f(x) > 0` outside and `f(x) = 0` on its surface `S`** (the convention of signed distance
//! functions). The thesis's indicator function (1 inside, 0 outside) is accepted through
//! [`Indicator`], which maps it onto this convention.
//!
//! Modules:
//! - [`shapes`]: analytic shapes with exact gradients and volumes, CSG (the test shapes of
//!   thesis 5.3);
//! - [`spec`]: the command-line syntax of those shapes (`difference(box(1,1,1), sphere(1.3))`);
//! - [`hull`]: an exact-predicate 3D convex hull (thesis 5.2.2.2);
//! - [`clip`]: the clipped Voronoi tessellation, CVT1 / CVT2 and sharp features (thesis 5.2.2,
//!   Figures 5.1 and 5.3), and the reconstructed boundary surface.

pub mod grid;
pub mod mesh_sdf;
pub mod points;

use glam::DVec3;

pub mod clip;
pub mod dual;
pub mod hull;
pub mod shapes;
pub mod spec;

pub use clip::{
    boundary_surface, clip_implicit, Cell, CellMesh, ClipError, ClipOptions, ClipStats, Cvt2Rays,
    ImplicitClip, Method, RootFinder, Support, VertexKey,
};
pub use hull::{convex_hull, Hull, HullError};
pub use shapes::{
    AnalyticShape, BoxShape, Capsule, Difference, GyroidInSphere, Intersection, Sphere, Torus,
    Union,
};
pub use spec::{parse, SpecError, SpecProblem};

pub use regularity::rng::SplitMix64;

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

/// An implicit shape: `value(x) < 0` inside, `> 0` outside, `= 0` on the surface.
///
/// Implementations must be deterministic and thread-safe (cells are clipped in parallel).
pub trait Implicit: Send + Sync {
    /// The function value at `p` (negative inside).
    fn value(&self, p: DVec3) -> f64;
    /// The gradient at `p`, when the shape knows it (Hermite root finding uses it).
    fn gradient(&self, _p: DVec3) -> Option<DVec3> {
        None
    }
    /// A box `(lo, hi)` that contains the volume `V` (`value > 0` outside it).
    fn bbox(&self) -> (DVec3, DVec3);
}

/// The thesis's indicator function (`1` inside, `0` outside) as an [`Implicit`]:
/// `value = 0.5 - indicator`, so `-0.5` inside and `0.5` outside.
pub struct Indicator<F> {
    /// `true` inside the volume.
    pub inside: F,
    /// A box containing the volume.
    pub bbox: (DVec3, DVec3),
}

impl<F: Fn(DVec3) -> bool + Send + Sync> Implicit for Indicator<F> {
    fn value(&self, p: DVec3) -> f64 {
        if (self.inside)(p) {
            -0.5
        } else {
            0.5
        }
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.bbox
    }
}

impl<T: Implicit + ?Sized> Implicit for Box<T> {
    fn value(&self, p: DVec3) -> f64 {
        (**self).value(p)
    }
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        (**self).gradient(p)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (**self).bbox()
    }
}

impl<T: Implicit + ?Sized> Implicit for std::sync::Arc<T> {
    fn value(&self, p: DVec3) -> f64 {
        (**self).value(p)
    }
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        (**self).gradient(p)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (**self).bbox()
    }
}
