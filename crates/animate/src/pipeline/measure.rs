//! How well a tracked template explains the truth: the distance between the tracked surface
//! and the true surface, both ways, and the distance of tracked cell centroids to their true
//! material positions (issue 18's criteria, in units of the cell size `h`).

use super::observe::Pieces;
use crate::Rigid;
use geometry::surface::{Surface, SurfaceError, TriSurface};
use glam::DVec3;

/// The surface error of one frame (lengths, not yet divided by `h`).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SurfaceGap {
    /// The mean over the sample points of both directions.
    pub mean: f64,
    /// The largest.
    pub max: f64,
}

/// The template's boundary pieces with every vertex moved by its cell's patch transform:
/// `poses[patch_of_cell[cell]]`.
pub fn moved_pieces(pieces: &Pieces, patch_of_cell: &[u32], poses: &[Rigid]) -> Vec<DVec3> {
    pieces
        .vertices
        .iter()
        .zip(&pieces.vertex_cell)
        .map(|(&v, &c)| poses[patch_of_cell[c as usize] as usize].apply(v))
        .collect()
}

/// The symmetric distance between the surfaces `a` and `b`: `samples` blue-noise points of
/// each, their distances to the other (exact closest points), mean and maximum over all.
pub fn surface_distance(
    a: &TriSurface,
    b: &TriSurface,
    samples: usize,
    seed: u64,
) -> Result<SurfaceGap, SurfaceError> {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    let mut count = 0usize;
    for (from, to) in [(a, b), (b, a)] {
        for s in from.sample(samples, seed)? {
            let d = to.closest(s.point)?.point.distance(s.point);
            sum += d;
            max = max.max(d);
            count += 1;
        }
    }
    Ok(SurfaceGap {
        mean: sum / count.max(1) as f64,
        max,
    })
}

/// The mean distance between `tracked` and `truth` (same length).
pub fn mean_distance(tracked: &[DVec3], truth: &[DVec3]) -> f64 {
    let n = tracked.len().min(truth.len());
    if n == 0 {
        return 0.0;
    }
    tracked
        .iter()
        .zip(truth)
        .map(|(a, b)| a.distance(*b))
        .sum::<f64>()
        / n as f64
}
