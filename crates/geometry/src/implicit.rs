//! Implicit shapes: a function `f: R^3 -> R` with **`f(x) < 0` inside the volume `V`, `f(x) > 0`
//! outside and `f(x) = 0` on its surface `S`** (the convention of signed distance functions).
//! The thesis's indicator function (1 inside, 0 outside) is accepted through [`Indicator`],
//! which maps it onto this convention. The clipper of such shapes is the `implicit-clip` crate.

use glam::DVec3;
use std::sync::Arc;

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

/// Implements [`Implicit`] for a smart pointer by forwarding to the shape it points to.
macro_rules! forward_implicit {
    ($($ptr:ident),*) => {$(
        impl<T: Implicit + ?Sized> Implicit for $ptr<T> {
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
    )*};
}

forward_implicit!(Box, Arc);
