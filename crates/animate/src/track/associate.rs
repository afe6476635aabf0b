//! The soft-ICP data term (thesis eqs. 6.3-6.4): associations between a frame's observations and
//! the template's samples under the current pose, with the compatibility tests and weights.
//!
//! Each observation is associated to its nearest compatible template sample (transformed by its
//! patch's current transform) and, when bidirectional, each template sample to its nearest
//! compatible observation. Compatible: surface to surface with `n_a · n_b >= cos θ_max`
//! (template normals rotated by their patch), inner to inner with `|depth_a - depth_b| <= ε`.
//! Nearest neighbours come from a [`Bvh`] over points, the compatibility test in its per-item
//! distance (incompatible items at infinity). The weight of an association at distance `d` is
//! `exp(-d² / 2σ²)`, `σ = max(σ_min, median d)`.

use geometry::bvh::PointBvh;
use glam::DVec3;
use rayon::prelude::*;

use super::{Kind, Sample, TrackOptions};

/// One association: template sample `q` explains the point `y` with weight `w` (eq. 6.3).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Assoc {
    /// The template sample.
    pub q: u32,
    /// The observed point.
    pub y: DVec3,
    /// The observed normal for a surface association (the residual is then the distance to
    /// the observed tangent plane, point-to-plane); zero for an inner one (point-to-point).
    pub n: DVec3,
    /// The weight `α`.
    pub w: f64,
}

/// A nearest-neighbour index over samples of one kind.
#[derive(Clone, Debug)]
struct KindIndex {
    /// Indices of the samples, in the caller's numbering.
    items: Vec<u32>,
    /// Their positions, indexed.
    points: PointBvh,
}

/// Indices of a set of samples: one over the inner, one over the surface samples.
#[derive(Clone, Debug)]
pub struct Index {
    inner: KindIndex,
    surface: KindIndex,
}

impl Index {
    /// Indexes `samples`.
    pub fn new(samples: &[Sample]) -> Index {
        let of_kind = |surface: bool| {
            let items: Vec<u32> = (0..samples.len() as u32)
                .filter(|&i| matches!(samples[i as usize].kind, Kind::Surface { .. }) == surface)
                .collect();
            let points = items.iter().map(|&i| samples[i as usize].p).collect();
            KindIndex {
                items,
                points: PointBvh::new(points),
            }
        };
        Index {
            inner: of_kind(false),
            surface: of_kind(true),
        }
    }

    /// The nearest sample of `samples` (the indexed set) compatible with `s`: `(index, d²)`.
    pub fn nearest(
        &self,
        samples: &[Sample],
        s: &Sample,
        cos_max: f64,
        epsilon: f64,
    ) -> Option<(u32, f64)> {
        let (index, compatible): (&KindIndex, &dyn Fn(&Kind) -> bool) = match s.kind {
            Kind::Inner { depth } => (&self.inner, &move |k: &Kind| match *k {
                Kind::Inner { depth: d } => (d - depth).abs() <= epsilon,
                Kind::Surface { .. } => false,
            }),
            Kind::Surface { normal } => (&self.surface, &move |k: &Kind| match *k {
                Kind::Surface { normal: n } => n.dot(normal) >= cos_max,
                Kind::Inner { .. } => false,
            }),
        };
        index
            .points
            .nearest_where(s.p, |i| {
                compatible(&samples[index.items[i as usize] as usize].kind)
            })
            .map(|(i, d2)| (index.items[i as usize], d2))
    }
}

/// The template's samples under the pose: positions by their patch's transform, normals by its
/// rotation.
pub fn transformed(samples: &[Sample], patch: &[u32], pose: &[crate::Rigid]) -> Vec<Sample> {
    samples
        .par_iter()
        .zip(patch.par_iter())
        .map(|(s, &k)| s.moved(&pose[k as usize]))
        .collect()
}

/// The associations between the transformed template `now` and the observations `obs` (indexed
/// by `obs_index`), with their weights.
pub fn associate(
    now: &[Sample],
    obs: &[Sample],
    obs_index: &Index,
    options: &TrackOptions,
) -> Vec<Assoc> {
    let cos_max = options.theta_max.cos();
    let eps = options.epsilon;
    let template_index = Index::new(now);
    let forward: Vec<Option<Found>> = obs
        .par_iter()
        .map(|o| {
            template_index
                .nearest(now, o, cos_max, eps)
                .map(|(q, d2)| (q, o.p, normal_of(o), d2))
        })
        .collect();
    let backward: Vec<Option<Found>> = if options.bidirectional {
        now.par_iter()
            .enumerate()
            .map(|(q, s)| {
                obs_index.nearest(obs, s, cos_max, eps).map(|(o, d2)| {
                    let o = &obs[o as usize];
                    (q as u32, o.p, normal_of(o), d2)
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    let found: Vec<Found> = forward.into_iter().chain(backward).flatten().collect();
    weigh(found, options.sigma)
}

/// An association found: template sample, observed point, observed normal (or zero), d².
type Found = (u32, DVec3, DVec3, f64);

/// The normal of a surface sample, zero for an inner one.
fn normal_of(s: &Sample) -> DVec3 {
    match s.kind {
        Kind::Surface { normal } => normal,
        Kind::Inner { .. } => DVec3::ZERO,
    }
}

/// Gaussian weights `exp(-d² / 2σ²)` with `σ = max(sigma_min, median d)`.
fn weigh(found: Vec<Found>, sigma_min: f64) -> Vec<Assoc> {
    if found.is_empty() {
        return Vec::new();
    }
    let mut d2: Vec<f64> = found.iter().map(|f| f.3).collect();
    let mid = d2.len() / 2;
    let (_, median, _) = d2.select_nth_unstable_by(mid, f64::total_cmp);
    let sigma = sigma_min.max(median.sqrt());
    let inv = 1.0 / (2.0 * sigma * sigma);
    found
        .into_iter()
        .map(|(q, y, n, d2)| Assoc {
            q,
            y,
            n,
            w: (-d2 * inv).exp(),
        })
        .collect()
}
