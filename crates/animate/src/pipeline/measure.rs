//! How well a tracked template explains the truth: the distance between the tracked surface
//! and the true surface, both ways, and the distance of tracked cell centroids to their true
//! material positions (issue 18's criteria, in units of the cell size `h`).

use super::observe::Pieces;
use crate::Rigid;
use geometry::surface::{Surface, SurfaceError, SurfacePoint, TriSurface};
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

/// The floor of any tracking by rigid patches (an oracle, not a tracker): for each patch,
/// the rigid motion that takes its cells' piece vertices closest, in least squares, to their
/// true positions `truth` (one per piece vertex; [`Rigid::fit`]). The surface error of these
/// poses estimates the least surface error any pose of the patches can reach (estimates:
/// the fit minimises vertex distances, the error measures surface distances). A patch
/// without piece vertices keeps the identity.
pub fn floor_poses(
    pieces: &Pieces,
    patch_of_cell: &[u32],
    patches: usize,
    truth: &[DVec3],
) -> Vec<Rigid> {
    let mut src = vec![Vec::new(); patches];
    let mut dst = vec![Vec::new(); patches];
    for ((&v, &c), &t) in pieces.vertices.iter().zip(&pieces.vertex_cell).zip(truth) {
        let p = patch_of_cell[c as usize] as usize;
        src[p].push(v);
        dst[p].push(t);
    }
    src.iter()
        .zip(&dst)
        .map(|(s, d)| Rigid::fit(s, d).unwrap_or(Rigid::IDENTITY))
        .collect()
}

/// The symmetric distance between the tracked surface and the true one: `samples`
/// blue-noise points of `tracked`, their distances to `truth` (exact closest points), and the
/// distances of `truth_points` (points of the true surface) to `tracked`; mean and maximum
/// over all.
pub fn surface_distance(
    tracked: &TriSurface,
    truth: &TriSurface,
    truth_points: &[SurfacePoint],
    samples: usize,
    seed: u64,
) -> Result<SurfaceGap, SurfaceError> {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    let mut count = 0usize;
    let mut add = |d: f64| {
        sum += d;
        max = max.max(d);
        count += 1;
    };
    for s in tracked.sample(samples, seed)? {
        add(truth.closest(s.point)?.point.distance(s.point));
    }
    for s in truth_points {
        add(tracked.closest(s.point)?.point.distance(s.point));
    }
    Ok(SurfaceGap {
        mean: sum / count.max(1) as f64,
        max,
    })
}

/// The points of a self-intersecting closed mesh's surface (`inside` its inside test) that
/// bound its volume: those where
/// the exact winding number just outside (`eps` along the outward normal) is 0
/// ([`geometry::mesh::Inside::bounds`]) — the parts of a skinned frame buried inside another
/// part (a leg pressed into the body) bound nothing and are left out. (Of a mesh without
/// self-intersections every point bounds the volume: the caller, who knows, keeps them all.)
pub fn outer_points(
    inside: &geometry::mesh::Inside,
    points: Vec<SurfacePoint>,
    eps: f64,
) -> Vec<SurfacePoint> {
    points
        .into_iter()
        .filter(|s| inside.bounds(s.point, s.normal, eps))
        .collect()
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
