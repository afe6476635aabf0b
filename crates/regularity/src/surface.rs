//! Surface accuracy metrics Dmean, Drmse, Nmean, Nrmse (thesis section 5.3.3).
//!
//! The thesis measures how close a reconstructed boundary surface is to the reference
//! (implicit) surface, following Berger et al. 2013: evaluation points regularly distributed
//! on *both* surfaces; from each, the closest point on the other surface; then
//!
//! - `Dmean`: the mean of the distances, both directions pooled;
//! - `Drmse`: their root mean square;
//! - `Nmean`: the mean angle between the normals at the evaluation point and at its closest
//!   point (in degrees here);
//! - `Nrmse`: the root mean square of those angles.
//!
//! [`accuracy`] computes the four (plus maxima and the two one-sided sets, [`OneSided`]) for any
//! two [`Surface`]s: a triangle mesh ([`TriSurface`]) or an implicit surface
//! ([`ImplicitSurface`]).
//!
//! The surfaces themselves ([`Surface`], [`TriSurface`], [`ImplicitSurface`]), their closest
//! points and evaluation points are `geometry::surface`, re-exported here.

pub use geometry::surface::*;

use crate::CompensatedSum;
use geometry::rng::SplitMix64 as Rng;
use glam::DVec3;

/// Angle between two unit vectors in degrees, `atan2(|a x b|, a . b)` (accurate near 0 and
/// 180 degrees).
#[inline]
pub fn angle_degrees(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Distance and normal-deviation statistics of one direction (evaluation points of one
/// surface against the other), thesis 5.3.3.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct OneSided {
    /// Mean distance to the other surface.
    pub d_mean: f64,
    /// Root mean square distance.
    pub d_rmse: f64,
    /// Largest distance: a one-sided Hausdorff distance estimated at the evaluation points.
    pub d_max: f64,
    /// Mean normal deviation, degrees.
    pub n_mean: f64,
    /// Root mean square normal deviation, degrees.
    pub n_rmse: f64,
    /// Largest normal deviation, degrees.
    pub n_max: f64,
    /// Number of evaluation points.
    pub samples: usize,
}

/// The accuracy metrics of thesis 5.3.3, both directions pooled, and each direction.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Accuracy {
    /// Dmean: mean distance, both directions.
    pub d_mean: f64,
    /// Drmse: root mean square distance, both directions.
    pub d_rmse: f64,
    /// Largest distance, both directions (a symmetric Hausdorff distance estimate).
    pub d_max: f64,
    /// Nmean: mean normal deviation in degrees, both directions.
    pub n_mean: f64,
    /// Nrmse: root mean square normal deviation in degrees, both directions.
    pub n_rmse: f64,
    /// Largest normal deviation in degrees, both directions.
    pub n_max: f64,
    /// Evaluation points in all (both surfaces).
    pub samples: usize,
    /// Evaluation points on the reconstructed surface against the reference.
    pub reconstructed_to_reference: OneSided,
    /// Evaluation points on the reference surface against the reconstructed one.
    pub reference_to_reconstructed: OneSided,
}

/// Running sums of one direction.
#[derive(Clone, Debug, Default)]
struct Sums {
    n: usize,
    d: CompensatedSum,
    d2: CompensatedSum,
    d_max: f64,
    a: CompensatedSum,
    a2: CompensatedSum,
    a_max: f64,
}

impl Sums {
    fn add(&mut self, d: f64, a: f64) {
        self.n += 1;
        self.d.add(d);
        self.d2.add(d * d);
        self.d_max = self.d_max.max(d);
        self.a.add(a);
        self.a2.add(a * a);
        self.a_max = self.a_max.max(a);
    }
    fn merged(&self, o: &Sums) -> Sums {
        let mut s = self.clone();
        s.n += o.n;
        s.d.add(o.d.value());
        s.d2.add(o.d2.value());
        s.d_max = s.d_max.max(o.d_max);
        s.a.add(o.a.value());
        s.a2.add(o.a2.value());
        s.a_max = s.a_max.max(o.a_max);
        s
    }
    fn finish(&self) -> OneSided {
        let k = 1.0 / self.n.max(1) as f64;
        OneSided {
            d_mean: self.d.value() * k,
            d_rmse: (self.d2.value() * k).max(0.0).sqrt(),
            d_max: self.d_max,
            n_mean: self.a.value() * k,
            n_rmse: (self.a2.value() * k).max(0.0).sqrt(),
            n_max: self.a_max,
            samples: self.n,
        }
    }
}

fn sums(from: &[SurfacePoint], to: &dyn Surface) -> Result<Sums, SurfaceError> {
    let mut s = Sums::default();
    for p in from {
        let q = to.closest(p.point)?;
        s.add(
            (p.point - q.point).length(),
            angle_degrees(p.normal, q.normal),
        );
    }
    Ok(s)
}

/// One direction of the metrics (thesis 5.3.3): for each evaluation point `p` of `from`, the
/// closest point `q` on `to`; distance `|p - q|` and the angle in degrees between the normals
/// at `p` and at `q` (oriented normals: an inward-oriented mesh against an outward one gives
/// angles near 180). Errors of `to.closest` are passed on.
pub fn one_sided(from: &[SurfacePoint], to: &dyn Surface) -> Result<OneSided, SurfaceError> {
    Ok(sums(from, to)?.finish())
}

/// Dmean, Drmse, Nmean, Nrmse of thesis 5.3.3: `samples_per_surface` regularly distributed
/// evaluation points on each surface ([`Surface::sample`], seeds derived from `seed`), the
/// closest point on the other surface from each (the true closest point, not the thesis'
/// search along the facet normal: see the module docs), distances and normal deviations in
/// degrees of both directions pooled. Also the maxima and each direction ([`OneSided`]).
///
/// Errors: [`SurfaceError::NoSamples`] for zero points, and whatever sampling or a
/// closest-point query returns.
pub fn accuracy(
    reconstructed: &dyn Surface,
    reference: &dyn Surface,
    samples_per_surface: usize,
    seed: u64,
) -> Result<Accuracy, SurfaceError> {
    if samples_per_surface == 0 {
        return Err(SurfaceError::NoSamples);
    }
    let on_ref = reference.sample(samples_per_surface, reference_seed(seed))?;
    accuracy_with_reference_samples(reconstructed, reference, &on_ref, samples_per_surface, seed)
}

/// The seed [`accuracy`] samples the reference surface with, for `seed`.
pub fn reference_seed(seed: u64) -> u64 {
    let mut rng = Rng::new(seed);
    rng.next_u64();
    rng.next_u64()
}

/// [`accuracy`] with the reference's evaluation points given (`on_reference`, e.g.
/// `reference.sample(n, reference_seed(seed))`, sampled once when several reconstructions are
/// measured against one reference) and `samples_per_surface` points on the reconstruction.
/// The same numbers as [`accuracy`] for the same points.
///
/// Errors: [`SurfaceError::NoSamples`] for zero points, and whatever sampling or a
/// closest-point query returns.
pub fn accuracy_with_reference_samples(
    reconstructed: &dyn Surface,
    reference: &dyn Surface,
    on_reference: &[SurfacePoint],
    samples_per_surface: usize,
    seed: u64,
) -> Result<Accuracy, SurfaceError> {
    if samples_per_surface == 0 || on_reference.is_empty() {
        return Err(SurfaceError::NoSamples);
    }
    let mut rng = Rng::new(seed);
    let s1 = rng.next_u64();
    let on_rec = reconstructed.sample(samples_per_surface, s1)?;
    let on_ref = on_reference;
    let a = sums(&on_rec, reference)?;
    let b = sums(on_ref, reconstructed)?;
    let all = a.merged(&b).finish();
    Ok(Accuracy {
        d_mean: all.d_mean,
        d_rmse: all.d_rmse,
        d_max: all.d_max,
        n_mean: all.n_mean,
        n_rmse: all.n_rmse,
        n_max: all.n_max,
        samples: all.samples,
        reconstructed_to_reference: a.finish(),
        reference_to_reconstructed: b.finish(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accuracy_with_given_reference_points_is_accuracy() {
        let sphere = ImplicitSurface::sphere(DVec3::ZERO, 1.0).unwrap();
        let big = ImplicitSurface::sphere(DVec3::ZERO, 1.1).unwrap();
        let a = accuracy(&big, &sphere, 300, 5).unwrap();
        let on_ref = sphere.sample(300, reference_seed(5)).unwrap();
        let b = accuracy_with_reference_samples(&big, &sphere, &on_ref, 300, 5).unwrap();
        assert_eq!(a.d_mean.to_bits(), b.d_mean.to_bits());
        assert_eq!(a.n_rmse.to_bits(), b.n_rmse.to_bits());
        assert!((a.d_mean - 0.1).abs() < 1e-6, "{}", a.d_mean);
        assert!(accuracy_with_reference_samples(&big, &sphere, &[], 300, 5).is_err());
    }
}
