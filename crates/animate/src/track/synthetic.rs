//! Synthetic tracking inputs (tests, the speed example, benchmarks): samples of an ellipsoid,
//! patches by nearest of random centres, and an articulated (bent) motion whose truth is known.

use geometry::rng::SplitMix64;
use glam::{DQuat, DVec3};

use super::{Kind, Sample, Template};
use crate::Rigid;

/// `inner` random points inside the ellipsoid of semi-axes `axes` (centred at the origin) and
/// `surface` random points on it, deterministic for `seed`. Depths are approximate,
/// `(1 - ρ) min(axes)` for the ellipsoidal radius `ρ = |p / axes|` (exact for a sphere); normals
/// are exact.
pub fn ellipsoid_samples(axes: DVec3, inner: usize, surface: usize, seed: u64) -> Vec<Sample> {
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::with_capacity(inner + surface);
    let min_axis = axes.min_element();
    while out.len() < inner {
        let u = rng.in_box(DVec3::splat(-1.0), DVec3::splat(1.0));
        let rho = u.length();
        if rho < 1.0 {
            out.push(Sample {
                p: u * axes,
                kind: Kind::Inner {
                    depth: (1.0 - rho) * min_axis,
                },
            });
        }
    }
    for _ in 0..surface {
        let d = rng.direction();
        let p = d * axes;
        out.push(Sample {
            p,
            kind: Kind::Surface {
                normal: (p / (axes * axes)).normalize(),
            },
        });
    }
    out
}

/// A template from `samples`: patches by nearest of `patches` centres (distinct samples drawn
/// for `seed`), neighbours the pairs `(k, l)` of patches such that some sample's second nearest
/// centre `l` is less than `gap` farther than its nearest `k` (an approximate Voronoi adjacency
/// of the centres). `patches` must not exceed the number of samples.
pub fn nearest_centre_template(
    samples: Vec<Sample>,
    patches: usize,
    gap: f64,
    seed: u64,
) -> Template {
    let mut rng = SplitMix64::new(seed);
    let mut order: Vec<usize> = (0..samples.len()).collect();
    for i in 0..patches.min(order.len()) {
        let j = i + rng.below(order.len() - i);
        order.swap(i, j);
    }
    let centres: Vec<DVec3> = order[..patches].iter().map(|&i| samples[i].p).collect();
    let mut patch = Vec::with_capacity(samples.len());
    let mut pairs = Vec::new();
    for s in &samples {
        let (mut b1, mut b2) = ((f64::INFINITY, 0u32), (f64::INFINITY, 0u32));
        for (k, c) in centres.iter().enumerate() {
            let d = (s.p - *c).length();
            if d < b1.0 {
                b2 = b1;
                b1 = (d, k as u32);
            } else if d < b2.0 {
                b2 = (d, k as u32);
            }
        }
        patch.push(b1.1);
        if b2.0 - b1.0 < gap {
            pairs.push([b1.1.min(b2.1), b1.1.max(b2.1)]);
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    Template {
        samples,
        patch,
        patches,
        neighbours: pairs,
    }
}

/// The bend of angle `angle` about the axis `z` through the origin: the rigid motion of the
/// points with `x > 0` (the identity elsewhere).
pub fn bend_motion(angle: f64) -> Rigid {
    Rigid::new(DQuat::from_rotation_z(angle), DVec3::ZERO)
}

/// The samples moved by `motion` where `x > 0` (normals rotated with them), then all of them by
/// `global`: an articulated shape with one joint at the origin.
pub fn bend(samples: &[Sample], angle: f64, global: &Rigid) -> Vec<Sample> {
    let m = bend_motion(angle);
    samples
        .iter()
        .map(|s| {
            let t = if s.p.x > 0.0 {
                global.compose(&m)
            } else {
                *global
            };
            moved(s, &t)
        })
        .collect()
}

/// A sample moved by a rigid transform (its normal rotated): [`Sample::moved`].
pub fn moved(s: &Sample, t: &Rigid) -> Sample {
    s.moved(t)
}
