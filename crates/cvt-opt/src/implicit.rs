//! [`ImplicitDomain`]: the optimiser's [`Domain`] for an implicit shape (thesis 5.2: the CVT
//! iterations of Figure 5.1 alternate the clipping of `implicit-clip` with the optimisation
//! step).

use crate::domain::{CellMoments, Domain};
use crate::CvtError;
use glam::DVec3;
use implicit_clip::{clip_implicit, ClipOptions, Implicit};
use regularity::Dim;
use std::sync::Arc;

/// Sites of the fine clip that estimates the reference volume when no exact one is given.
pub const REFERENCE_SITES: usize = 20_000;

/// The volume `V = {f < 0}` of an implicit shape, clipped by `implicit_clip::clip_implicit`
/// with the given options (CVT1 or CVT2, root finder, tolerance, sharp features, threads).
pub struct ImplicitDomain {
    shape: Arc<dyn Implicit>,
    options: ClipOptions,
    volume: f64,
}

impl ImplicitDomain {
    /// A domain of `shape`. `volume` is the reference volume of [`Domain::volume`] (the
    /// optimal-energy estimate `E_m` scales with it): pass the exact one when known (e.g.
    /// `implicit_clip::AnalyticShape::exact_volume`); with `None` it is the total volume of a
    /// clip of [`REFERENCE_SITES`] sites sampled uniformly inside the shape (seed 0), which
    /// underestimates a convex shape by the clip's `O(h^2)` hull error (about 0.3 % for a
    /// sphere at 20k sites).
    ///
    /// Errors: [`CvtError::BadParameter`] for a non-positive or non-finite volume, or a shape
    /// in which no point could be sampled; [`CvtError::Clip`] when the reference clip fails.
    pub fn new(
        shape: Arc<dyn Implicit>,
        options: ClipOptions,
        volume: Option<f64>,
    ) -> Result<ImplicitDomain, CvtError> {
        let volume = match volume {
            Some(v) => v,
            None => {
                let sites = implicit_clip::sample_inside(
                    shape.as_ref(),
                    REFERENCE_SITES,
                    0,
                    REFERENCE_SITES * 1000,
                );
                if sites.len() < 4 {
                    return Err(CvtError::BadParameter {
                        name: "shape",
                        problem: "no point inside could be sampled in its bounding box".into(),
                    });
                }
                clip_implicit(shape.as_ref(), &sites, &options)
                    .map_err(|e| CvtError::Clip(e.to_string()))?
                    .volume()
            }
        };
        if !(volume > 0.0 && volume.is_finite()) {
            return Err(CvtError::BadParameter {
                name: "volume",
                problem: format!("{volume} must be finite and > 0"),
            });
        }
        Ok(ImplicitDomain {
            shape,
            options,
            volume,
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

impl Domain for ImplicitDomain {
    fn dim(&self) -> Dim {
        Dim::Three
    }
    /// The reference volume (see [`ImplicitDomain::new`]).
    fn volume(&self) -> f64 {
        self.volume
    }
    fn cells(&self, sites: &[f64]) -> Result<Vec<CellMoments>, CvtError> {
        if sites.is_empty() || sites.len() % 3 != 0 {
            return Err(CvtError::BadSites {
                message: format!(
                    "{} coordinates is not a positive multiple of 3",
                    sites.len()
                ),
            });
        }
        let pts: Vec<DVec3> = sites
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let c = clip_implicit(self.shape.as_ref(), &pts, &self.options)
            .map_err(|e| CvtError::Clip(e.to_string()))?;
        Ok(c.cells
            .iter()
            .map(|c| CellMoments {
                mass: c.volume,
                centroid: c.centroid,
                polar: c.second.x_axis.x + c.second.y_axis.y + c.second.z_axis.z,
                g: c.g,
                boundary: c.boundary,
            })
            .collect())
    }
    /// Rejection sampling in the bounding box (at most `1000 n` candidates: fewer points for a
    /// shape filling less than 0.1 % of its box).
    fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        implicit_clip::sample_inside(self.shape.as_ref(), n, seed, n.saturating_mul(1000))
            .iter()
            .flat_map(|p| p.to_array())
            .collect()
    }
    /// `f(p) < 0`.
    fn contains(&self, p: &[f64]) -> bool {
        p.len() >= 3 && self.shape.value(DVec3::new(p[0], p[1], p[2])) < 0.0
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.shape.bbox()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{evaluate, lbfgs, GradStop, Stop};
    use implicit_clip::{AnalyticShape, Sphere};

    #[test]
    fn lbfgs_on_a_sphere() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let v = s.exact_volume();
        let d = ImplicitDomain::new(Arc::new(s), ClipOptions::default(), v).expect("domain");
        let x = d.sample(1000, 1);
        assert_eq!(x.len(), 3000);
        assert!(x.chunks(3).all(|p| d.contains(p)));
        let e0 = evaluate(&d, &x).expect("eval");
        let g0 = e0.g_mean(Dim::Three);
        let out = lbfgs(
            &d,
            &x,
            Stop {
                max_iters: 8,
                grad: GradStop::Off,
                rel_error: None,
            },
            |_| true,
        )
        .expect("lbfgs");
        let g1 = out.progress.g_mean;
        println!(
            "energy {:.6e} -> {:.6e}, Gmean {g0:.5} -> {g1:.5}",
            e0.energy, out.eval.energy
        );
        assert!(out.eval.energy < e0.energy);
        // G of a cube 1/12 = 0.0833, of the BCC (truncated octahedron) cell 0.0785
        assert!(g1 > 0.078 && g1 < g0 && g1 < 0.095, "Gmean {g1}");
    }

    #[test]
    fn reference_volume_by_clip() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let exact = s.exact_volume().expect("volume");
        let d = ImplicitDomain::new(Arc::new(s), ClipOptions::default(), None).expect("domain");
        let rel = (d.volume() - exact) / exact;
        println!("reference volume by a {REFERENCE_SITES}-site clip: rel. error {rel:+.3e}");
        assert!(rel < 0.0 && rel > -0.01);
        assert!(d.cells(&[0.0; 4]).is_err());
    }
}
