//! [`ImplicitDomain`]: the clipper of this crate as a [`Tessellator`] bound to an implicit
//! shape (thesis 5.2: the CVT iterations of Figure 5.1 alternate the clipping with the
//! optimisation step, `cvt-opt`).
//!
//! State: the [`Tessellation`] of the last update (cleared before the next clip). A warm start
//! from the previous sites belongs in this state.

use crate::{clip_implicit, ClipError, ClipOptions, Implicit};
use glam::DVec3;
use std::fmt;
use std::sync::Arc;
use tessellation::{flat3, sites3, Cells, Tessellation, Tessellator};

/// Sites of the fine clip that estimates the reference volume when no exact one is given.
pub const REFERENCE_SITES: usize = 20_000;

/// Why an [`ImplicitDomain`] could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum DomainError {
    /// No point inside the shape could be sampled in its bounding box.
    NoSample,
    /// The reference volume is not finite and positive.
    BadVolume(f64),
    /// The reference clip failed.
    Clip(ClipError),
}

impl fmt::Display for DomainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DomainError::NoSample => write!(
                f,
                "shape: no point inside could be sampled in its bounding box"
            ),
            DomainError::BadVolume(v) => write!(f, "volume: {v} must be finite and > 0"),
            DomainError::Clip(e) => write!(f, "clip: {e}"),
        }
    }
}

impl std::error::Error for DomainError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DomainError::Clip(e) => Some(e),
            _ => None,
        }
    }
}

/// The volume `V = {f < 0}` of an implicit shape, clipped by [`clip_implicit`] with the given
/// options (CVT1 or CVT2, root finder, tolerance, sharp features, threads).
pub struct ImplicitDomain {
    shape: Arc<dyn Implicit>,
    options: ClipOptions,
    volume: f64,
    state: Tessellation,
}

impl ImplicitDomain {
    /// A domain of `shape`. `volume` is the reference volume of [`Tessellator::measure`] (the
    /// optimal-energy estimate `E_m` scales with it): pass the exact one when known (e.g.
    /// [`crate::AnalyticShape::exact_volume`]); with `None` it is the total volume of a clip
    /// of [`REFERENCE_SITES`] sites sampled uniformly inside the shape (seed 0), which
    /// underestimates a convex shape by the clip's `O(h^2)` hull error (about 0.3 % for a
    /// sphere at 20k sites).
    ///
    /// Errors: [`DomainError::BadVolume`] for a non-positive or non-finite volume,
    /// [`DomainError::NoSample`] for a shape in which no point could be sampled,
    /// [`DomainError::Clip`] when the reference clip fails.
    pub fn new(
        shape: Arc<dyn Implicit>,
        options: ClipOptions,
        volume: Option<f64>,
    ) -> Result<ImplicitDomain, DomainError> {
        let volume = match volume {
            Some(v) => v,
            None => {
                let sites = crate::sample_inside(
                    shape.as_ref(),
                    REFERENCE_SITES,
                    0,
                    REFERENCE_SITES * 1000,
                );
                if sites.len() < 4 {
                    return Err(DomainError::NoSample);
                }
                clip_implicit(shape.as_ref(), &sites, &options)
                    .map_err(DomainError::Clip)?
                    .volume()
            }
        };
        if !(volume > 0.0 && volume.is_finite()) {
            return Err(DomainError::BadVolume(volume));
        }
        Ok(ImplicitDomain {
            shape,
            options,
            volume,
            state: Tessellation::default(),
        })
    }

    /// The shape.
    pub fn shape(&self) -> &Arc<dyn Implicit> {
        &self.shape
    }

    /// The clip options.
    pub fn options(&self) -> &ClipOptions {
        &self.options
    }
}

impl Tessellator for ImplicitDomain {
    type Error = ClipError;

    fn dim(&self) -> usize {
        3
    }
    /// The reference volume (see [`ImplicitDomain::new`]).
    fn measure(&self) -> f64 {
        self.volume
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.shape.bbox()
    }
    /// `f(p) < 0`.
    fn contains(&self, p: &[f64]) -> bool {
        p.len() >= 3 && self.shape.value(DVec3::new(p[0], p[1], p[2])) < 0.0
    }
    /// Rejection sampling in the bounding box (at most `1000 n` candidates: fewer points for a
    /// shape filling less than 0.1 % of its box).
    fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        flat3(&crate::sample_inside(
            self.shape.as_ref(),
            n,
            seed,
            n.saturating_mul(1000),
        ))
    }
    fn update(&mut self, sites: &[f64]) -> Result<&Tessellation, ClipError> {
        self.state = Tessellation::default();
        let pts = sites3(sites);
        let c = clip_implicit(self.shape.as_ref(), &pts, &self.options)?;
        // an optimiser must not be handed cells that no longer tile the shape (their energy
        // is smaller, so it would move on towards empty cells)
        crate::check_coverage(c.volume(), self.volume)?;
        let moments = c.cells.iter().map(crate::Cell::moments).collect();
        self.state = Tessellation {
            moments,
            cells: Cells::Three(c.cells),
            meshes: c.meshes,
            adjacency: None,
        };
        Ok(&self.state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AnalyticShape, Sphere};

    #[test]
    fn reference_volume_by_clip() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let exact = s.exact_volume().expect("volume");
        let d = ImplicitDomain::new(Arc::new(s), ClipOptions::default(), None).expect("domain");
        let rel = (d.measure() - exact) / exact;
        println!("reference volume by a {REFERENCE_SITES}-site clip: rel. error {rel:+.3e}");
        assert!(rel < 0.0 && rel > -0.01);
    }

    #[test]
    fn bad_volumes_are_refused() {
        let s = Arc::new(Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        });
        for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = ImplicitDomain::new(s.clone(), ClipOptions::default(), Some(v));
            assert!(matches!(e, Err(DomainError::BadVolume(_))), "{v}");
        }
    }

    #[test]
    fn update_keeps_one_cell_per_site() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let mut d = ImplicitDomain::new(Arc::new(s), ClipOptions::default(), Some(1.0)).unwrap();
        let x = d.sample(200, 3);
        let t = d.update(&x).expect("update");
        assert_eq!(t.moments.len(), 200);
        assert_eq!(t.cells.len(), 200);
        assert!(
            d.update(&[0.0; 3]).is_err(),
            "one site has no triangulation"
        );
    }

    /// Cells that no longer tile the shape are an error, not an update: 4 sites in the unit
    /// ball have every Voronoi vertex outside (CVT1 keeps nothing), and sites outside the
    /// ball keep nothing either; 1000 sites inside cover it.
    #[test]
    fn lost_volume_is_an_error() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let exact = s.exact_volume();
        let mut d = ImplicitDomain::new(Arc::new(s), ClipOptions::default(), exact).unwrap();
        let x = d.sample(1000, 1);
        let covered: f64 = d
            .update(&x)
            .expect("1000 sites")
            .moments
            .iter()
            .map(|m| m.mass)
            .sum();
        assert!(covered > 0.95 * exact.unwrap(), "{covered}");
        let four = d.sample(4, 1);
        let e = d.update(&four).expect_err("4 sites");
        assert!(matches!(e, ClipError::LostVolume { .. }), "{e}");
        assert!(e.to_string().contains("% of the shape's volume"), "{e}");
        // the 1000 sites pushed out of the ball, 3 radii away
        let out: Vec<f64> = x.iter().map(|c| c * 3.0 + 3.0).collect();
        assert!(matches!(d.update(&out), Err(ClipError::LostVolume { .. })));
    }
}
