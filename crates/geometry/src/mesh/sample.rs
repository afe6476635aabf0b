//! [`sample_inside`]: uniform random points in the volume.

use super::{Inside, TriMesh};
use crate::rng::SplitMix64;
use glam::DVec3;
use rayon::prelude::*;

/// Candidates per block: each block has its own random stream, seeded by `(seed, block)`.
const BLOCK: usize = 4096;

/// The next 64 bits of [`SplitMix64`] with state `x` (the blocks' streams).
#[inline]
fn splitmix(x: &mut u64) -> u64 {
    let mut g = SplitMix64(*x);
    let r = g.next_u64();
    *x = g.0;
    r
}

/// A uniform `f64` in `[0, 1)` (53 random bits) from the stream with state `x`.
#[inline]
fn unit(x: &mut u64) -> f64 {
    let mut g = SplitMix64(*x);
    let r = g.f64();
    *x = g.0;
    r
}

/// The accepted candidates of block `b`: `BLOCK` draws of `candidate` from the block's own
/// stream.
fn block<T>(seed: u64, b: u64, candidate: &(impl Fn(&mut u64) -> Option<T> + Sync)) -> Vec<T> {
    let mut s = seed ^ 0x5851_F42D_4C95_7F2D;
    let mut state = splitmix(&mut s) ^ b.wrapping_mul(0xD1B5_4A32_D192_ED03);
    splitmix(&mut state);
    (0..BLOCK).filter_map(|_| candidate(&mut state)).collect()
}

/// Rejection sampling shared by the 3D and 2D samplers: `n` accepted candidates, drawn in
/// blocks of 4096 with per-block streams derived from `(seed, block index)`, blocks tested in
/// parallel and kept in block order (the result does not depend on the number of threads);
/// gives up after `10^4 n / rate + 10^7` candidates (`rate` the expected acceptance rate).
/// `candidate` draws from the block's stream with [`unit_f64`].
pub fn rejection_sample<T: Send + Copy>(
    n: usize,
    rate: f64,
    seed: u64,
    candidate: impl Fn(&mut u64) -> Option<T> + Sync,
) -> Vec<T> {
    let rate = rate.clamp(1e-12, 1.0);
    let limit = (1e4 * n as f64 / rate + 1e7) / BLOCK as f64;
    let mut out: Vec<T> = Vec::with_capacity(n.min(1 << 22));
    let mut next_block = 0u64;
    while out.len() < n && (next_block as f64) < limit {
        let missing = (n - out.len()) as f64;
        // enough blocks for the missing points, with 10% margin; at least one per thread
        let want = (missing / (rate * BLOCK as f64) * 1.1).ceil() as u64 + 1;
        let count = want.max(rayon::current_num_threads() as u64).min(1 << 16);
        let blocks: Vec<Vec<T>> = (next_block..next_block + count)
            .into_par_iter()
            .map(|b| block(seed, b, &candidate))
            .collect();
        next_block += count;
        for pts in blocks {
            let take = (n - out.len()).min(pts.len());
            out.extend_from_slice(&pts[..take]);
            if out.len() == n {
                break;
            }
        }
    }
    out
}

/// A uniform `f64` in `[0, 1)` from a sampler stream (for the 2D sampler).
pub fn unit_f64(state: &mut u64) -> f64 {
    unit(state)
}

/// `n` independent uniform random points inside the volume of `mesh` (a [`validate`]d mesh):
/// rejection sampling in the bounding box with the exact [`Inside::contains`].
///
/// Deterministic for a `seed`: candidates come in blocks of 4096, each with its own
/// SplitMix64 stream derived from `(seed, block index)`; blocks are tested in parallel (rayon)
/// and the accepted points kept in block order, so the result does not depend on the number
/// of threads. Returns no points when the mesh encloses no volume (or `n == 0`); for a mesh
/// that is not closed the "inside" is whatever the ray parity says, and sampling gives up
/// (returning fewer than `n` points) after `10^4 n / f + 10^7` candidates, `f` the expected
/// acceptance rate `volume / box volume`.
///
/// # Panics
/// If a triangle has an index out of range (see [`TriMesh::volume`]).
///
/// [`validate`]: super::validate
pub fn sample_inside(mesh: &TriMesh, n: usize, seed: u64) -> Vec<DVec3> {
    if n == 0 || mesh.triangles.is_empty() {
        return Vec::new();
    }
    let inside = Inside::new(mesh);
    let (lo, hi) = inside.bbox();
    let size = hi - lo;
    let box_volume = size.x * size.y * size.z;
    let volume = mesh.volume().abs();
    if !(box_volume > 0.0 && volume > 0.0 && box_volume.is_finite()) {
        return Vec::new();
    }
    rejection_sample(n, volume / box_volume, seed, |state| {
        let u = DVec3::new(unit(state), unit(state), unit(state));
        let p = lo + size * u;
        inside.contains(p).then_some(p)
    })
}
