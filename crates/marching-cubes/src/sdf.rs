//! Sampled test shapes: the sphere and torus signed-distance grids of the chapter 5
//! comparison, on the same nodes as `../shared/anchors/skimage_mc.py`
//! (`np.linspace(-1.5, 1.5, n)` on each axis).

use glam::DVec3;

/// `np.linspace(lo, hi, n)`: `lo + i * step` with `step = (hi - lo) / (n - 1)`, the last
/// node exactly `hi`.
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let step = (hi - lo) / (n - 1) as f64;
    let mut v: Vec<f64> = (0..n).map(|i| i as f64 * step + lo).collect();
    if n > 1 {
        v[n - 1] = hi;
    }
    v
}

/// Samples `f` at the nodes `(xs[i], xs[j], xs[k])` into `values[i + n * (j + n * k)]`.
pub fn sample(xs: &[f64], f: impl Fn(DVec3) -> f64 + Sync) -> Vec<f64> {
    use rayon::prelude::*;
    let n = xs.len();
    let mut out = vec![0.0; n * n * n];
    out.par_chunks_mut(n * n).enumerate().for_each(|(k, s)| {
        for j in 0..n {
            for i in 0..n {
                s[i + n * j] = f(DVec3::new(xs[i], xs[j], xs[k]));
            }
        }
    });
    out
}

/// Signed distance to the sphere of radius `r` at the origin.
pub fn sphere(r: f64) -> impl Fn(DVec3) -> f64 + Sync {
    move |p: DVec3| (p.x * p.x + p.y * p.y + p.z * p.z).sqrt() - r
}

/// Signed distance to the torus of radii `big` (around the z axis) and `small`.
pub fn torus(big: f64, small: f64) -> impl Fn(DVec3) -> f64 + Sync {
    move |p: DVec3| {
        let q = (p.x * p.x + p.y * p.y).sqrt() - big;
        (q * q + p.z * p.z).sqrt() - small
    }
}

/// The chapter 5 grid: `n^3` nodes over `[-1.5, 1.5]^3`, `"sphere"` (R = 1) or `"torus"`
/// (R = 1, r = 0.4); returns `(values, origin, spacing)`.
pub fn chapter5_grid(shape: &str, n: usize) -> (Vec<f64>, DVec3, DVec3) {
    let xs = linspace(-1.5, 1.5, n);
    let h = xs[1] - xs[0];
    let v = if shape == "torus" {
        sample(&xs, torus(1.0, 0.4))
    } else {
        sample(&xs, sphere(1.0))
    };
    (v, DVec3::splat(-1.5), DVec3::splat(h))
}
