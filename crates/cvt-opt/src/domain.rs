//! What the optimiser clips against: a [`Domain`] turns sites into cell moments. The optimiser
//! knows nothing else about the shape: every domain is a [`tessellation::Tessellator`]
//! implemented in its clipper's crate (`voronoi_clip::MeshDomain`, `voronoi_clip::PolygonDomain`,
//! `implicit_clip::ImplicitDomain`), seen through the [`Tessellated`] adapter. A new domain is a
//! new tessellator, not an edit of the optimiser.

use glam::DVec3;
use regularity::Dim;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use tessellation::Tessellator;

use crate::CvtError;

pub use tessellation::{CellMoments, Density};

/// A shape to tessellate: sites in, one [`CellMoments`] per site (input order) out.
pub trait Domain: Sync {
    /// The dimension `m`.
    fn dim(&self) -> Dim;
    /// The volume (area) of the shape.
    fn volume(&self) -> f64;
    /// The clipped cells of `sites` (`m` coordinates per site, flat).
    fn cells(&self, sites: &[f64]) -> Result<Vec<CellMoments>, CvtError>;
    /// `n` uniform random points inside (flat), reproducible for `seed`.
    fn sample(&self, n: usize, seed: u64) -> Vec<f64>;
    /// Whether the point `p` (`m` coordinates) is inside the shape.
    fn contains(&self, p: &[f64]) -> bool;
    /// The axis-aligned bounding box `(min, max)` of the shape (unused components 0 in 2D),
    /// where the initialisations of thesis 2.4.2 (Hammersley sampling, lattices) place their
    /// candidate points.
    fn bbox(&self) -> (DVec3, DVec3);
}

/// A [`Tessellator`] as the optimiser's [`Domain`]: the tessellator is chosen once (by the
/// caller) and owned here for the whole optimisation, so its state (the last tessellation, a
/// later warm start) carries from one evaluation to the next. The evaluations of one
/// optimisation are sequential; the lock only makes the adapter `Sync`.
pub struct Tessellated<T> {
    inner: Mutex<T>,
    dim: Dim,
    volume: f64,
    bbox: (DVec3, DVec3),
}

impl<T: Tessellator> Tessellated<T> {
    /// Wraps `t` (its dimension must be 2 or 3: anything but 2 is taken as 3).
    pub fn new(t: T) -> Tessellated<T> {
        let dim = if t.dim() == 2 { Dim::Two } else { Dim::Three };
        Tessellated {
            volume: t.measure(),
            bbox: t.bbox(),
            dim,
            inner: Mutex::new(t),
        }
    }

    /// The tessellator (locked while the guard lives).
    pub fn lock(&self) -> MutexGuard<'_, T> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The tessellator, mutably.
    pub fn get_mut(&mut self) -> &mut T {
        self.inner.get_mut().unwrap_or_else(PoisonError::into_inner)
    }

    /// The tessellator back.
    pub fn into_inner(self) -> T {
        self.inner
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner)
    }
}

impl<T: Tessellator + Send> Domain for Tessellated<T> {
    fn dim(&self) -> Dim {
        self.dim
    }
    fn volume(&self) -> f64 {
        self.volume
    }
    fn cells(&self, sites: &[f64]) -> Result<Vec<CellMoments>, CvtError> {
        crate::check_sites(self, sites)?;
        let mut t = self.lock();
        let tess = t.update(sites).map_err(|e| CvtError::Clip(Arc::new(e)))?;
        Ok(tess.moments.clone())
    }
    fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        self.lock().sample(n, seed)
    }
    fn contains(&self, p: &[f64]) -> bool {
        self.lock().contains(p)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.bbox
    }
}
