//! Morphing (thesis 6.2.7.3, Figure 6.10): the cells of a source sequence turn, one after the
//! other, into the cells of a target sequence while both move.
//!
//! - Matching: source cells ordered from the outside in (by depth, ascending), target cells
//!   from the inside out (depth descending); the `k`-th of each are a pair, and pair `k` is the
//!   `k`-th to morph. With unequal counts the extra cells of the larger side are left out.
//! - Shape: the thesis uses Kent et al. (1992); we use the equivalent correspondence of convex
//!   polyhedra that is exact at every instant, the Minkowski combination
//!   `P(w) = (1 - w) hull(A) ⊕ w hull(B)` of the two cells centred at their centroids
//!   ([`geometry::minkowski`]): one combinatorial type for all `w` in (0, 1), every vertex
//!   moving linearly, so a glTF morph target replays it exactly. A concave boundary cell is
//!   replaced by its hull while it morphs.
//! - Motion: the morphing cell sits at `lerp(x_A(t), x_B(t), w)` turned by
//!   `slerp(R_A(t), R_B(t), w)`, where `x`, `R` are the two cells' acquired centroids and
//!   rotations in their own sequences (time measured from each sequence's start).

use super::acquired::Acquired;
use super::body::CellBody;
use crate::Rigid;
use geometry::minkowski::MorphBuilder;
use glam::DVec3;
use rayon::prelude::*;
use std::fmt;

/// Why a morph could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum MorphError {
    /// A bad schedule, named.
    Config(String),
    /// The hull of source cell `source` or of target cell `target` spans no volume.
    Flat {
        /// The source body.
        source: usize,
        /// The target body.
        target: usize,
    },
}

impl fmt::Display for MorphError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MorphError::Config(m) => f.write_str(m),
            MorphError::Flat { source, target } => write!(
                f,
                "morph of source cell {source} into target cell {target}: a hull is flat"
            ),
        }
    }
}

impl std::error::Error for MorphError {}

/// When each pair morphs: pair `k` of `n` from `start + spread · k / n` for `duration`
/// seconds, its weight rising linearly from 0 to 1.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MorphSchedule {
    /// Seconds (from the start) when the first pair begins.
    pub start: f64,
    /// Seconds over which the pairs' beginnings are spread.
    pub spread: f64,
    /// Seconds one pair takes.
    pub duration: f64,
}

impl MorphSchedule {
    /// Checks the numbers: the problem, named.
    pub fn check(&self) -> Result<(), MorphError> {
        let ok = self.start.is_finite()
            && self.start >= 0.0
            && self.spread.is_finite()
            && self.spread >= 0.0
            && self.duration.is_finite()
            && self.duration > 0.0;
        if ok {
            Ok(())
        } else {
            Err(MorphError::Config(format!(
                "morph schedule: start {} and spread {} must be >= 0, duration {} > 0",
                self.start, self.spread, self.duration
            )))
        }
    }

    /// Pair `k` of `n`'s weight at time `t`.
    pub fn weight(&self, k: usize, n: usize, t: f64) -> f64 {
        let begin = self.start + self.spread * k as f64 / n.max(1) as f64;
        ((t - begin) / self.duration).clamp(0.0, 1.0)
    }
}

/// One cell's morph: its vertices at `w = 0` and `w = 1` (centred at the centroid, each in
/// its own template's axes) over one triangulation.
#[derive(Clone, Debug)]
pub struct MorphShape {
    /// The source body.
    pub source: usize,
    /// The target body.
    pub target: usize,
    /// Vertex positions at the start: on the source cell's hull.
    pub start: Vec<DVec3>,
    /// Vertex positions at the end: on the target cell's hull.
    pub end: Vec<DVec3>,
    /// Triangles (counter-clockwise seen from outside), the same at every weight.
    pub triangles: Vec<[u32; 3]>,
}

/// The pairs `(source, target)` in morph order: the source bodies by `source_depth` ascending
/// (the outer first), the target bodies by `target_depth` descending (the inner first); ties
/// by index.
pub fn match_cells(source_depth: &[f64], target_depth: &[f64]) -> Vec<(usize, usize)> {
    let order = |d: &[f64], outer_first: bool| {
        let mut o: Vec<usize> = (0..d.len()).collect();
        o.sort_by(|&a, &b| {
            let c = d[a].total_cmp(&d[b]);
            (if outer_first { c } else { c.reverse() }).then(a.cmp(&b))
        });
        o
    };
    order(source_depth, true)
        .into_iter()
        .zip(order(target_depth, false))
        .collect()
}

/// The morph shapes of `pairs` (indices into `source` and `target`), in parallel.
pub fn morph_shapes(
    source: &[CellBody],
    target: &[CellBody],
    pairs: &[(usize, usize)],
) -> Result<Vec<MorphShape>, MorphError> {
    pairs
        .par_iter()
        .map_init(MorphBuilder::default, |builder, &(s, t)| {
            let flat = MorphError::Flat {
                source: s,
                target: t,
            };
            let (Some(a), Some(b)) = (source.get(s), target.get(t)) else {
                return Err(flat);
            };
            let la: Vec<DVec3> = a.hull.iter().map(|p| *p - a.centroid).collect();
            let lb: Vec<DVec3> = b.hull.iter().map(|p| *p - b.centroid).collect();
            let m = builder.build(&la, &lb).map_err(|_| flat)?;
            Ok(MorphShape {
                source: s,
                target: t,
                start: m.positions(&la, &lb, 0.0),
                end: m.positions(&la, &lb, 1.0),
                triangles: m.triangles,
            })
        })
        .collect()
}

/// One side of a morph: its bodies, each one's patch, its acquired sequence.
#[derive(Copy, Clone)]
pub struct MorphSide<'a> {
    /// The bodies.
    pub bodies: &'a [CellBody],
    /// Each body's patch.
    pub patch: &'a [usize],
    /// The patches' tracked poses.
    pub acquired: &'a Acquired,
}

impl MorphSide<'_> {
    /// Body `i`'s acquired centroid and rotation `t` seconds after the sequence's start.
    fn at(&self, i: usize, t: f64) -> (DVec3, glam::DQuat) {
        let c = self.acquired.target(
            self.patch[i],
            self.bodies[i].centroid,
            self.acquired.start() + t,
        );
        (c.position, c.rotation)
    }
}

/// The recorded morph: per frame `k / fps` (`k` from 0 to `duration · fps`), every shape's
/// node pose (its centred vertices to world) and weight.
pub fn morph_frames(
    source: MorphSide<'_>,
    target: MorphSide<'_>,
    shapes: &[MorphShape],
    schedule: &MorphSchedule,
    duration: f64,
    fps: f64,
) -> (Vec<Vec<Rigid>>, Vec<Vec<f64>>) {
    let frames = (duration * fps).round() as usize + 1;
    let n = shapes.len();
    let mut poses = Vec::with_capacity(frames);
    let mut weights = Vec::with_capacity(frames);
    for k in 0..frames {
        let t = k as f64 / fps;
        let (p, w): (Vec<Rigid>, Vec<f64>) = shapes
            .iter()
            .enumerate()
            .map(|(order, m)| {
                let w = schedule.weight(order, n, t);
                let (xa, ra) = source.at(m.source, t);
                let (xb, rb) = target.at(m.target, t);
                (Rigid::new(ra.slerp(rb, w), xa.lerp(xb, w)), w)
            })
            .unzip();
        poses.push(p);
        weights.push(w);
    }
    (poses, weights)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DQuat};

    /// A box cell of half-extents `h` at `c`.
    fn cuboid(c: DVec3, h: DVec3) -> CellBody {
        let hull = (0..8)
            .map(|i| {
                let s = DVec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                );
                c + s * h
            })
            .collect();
        CellBody {
            mass: 1.0,
            centroid: c,
            inertia: DMat3::IDENTITY,
            hull,
        }
    }

    #[test]
    fn outer_source_cells_go_to_inner_target_cells_first() {
        let pairs = match_cells(&[0.3, 0.1, 0.2], &[5.0, 1.0, 3.0, 9.0]);
        assert_eq!(pairs, vec![(1, 3), (2, 0), (0, 2)]);
    }

    #[test]
    fn the_schedule_ramps_each_pair_in_turn() {
        let s = MorphSchedule {
            start: 1.0,
            spread: 2.0,
            duration: 0.5,
        };
        assert_eq!(s.weight(0, 4, 0.9), 0.0);
        assert_eq!(s.weight(0, 4, 1.25), 0.5);
        assert_eq!(s.weight(2, 4, 2.0), 0.0);
        assert_eq!(s.weight(2, 4, 2.5), 1.0);
        let bad = MorphSchedule { duration: 0.0, ..s };
        assert!(bad.check().unwrap_err().to_string().contains("duration 0"));
    }

    #[test]
    fn a_cube_morphs_into_a_flat_box_through_boxes() {
        let a = [cuboid(DVec3::ONE, DVec3::splat(1.0))];
        let b = [cuboid(DVec3::ZERO, DVec3::new(2.0, 0.5, 1.0))];
        let shapes = morph_shapes(&a, &b, &[(0, 0)]).unwrap();
        let m = &shapes[0];
        // at the ends: the source's and the target's centred vertices
        let corners = |v: &[DVec3]| v.iter().fold(DVec3::ZERO, |acc, p| acc.max(p.abs()));
        assert_eq!(corners(&m.start), DVec3::splat(1.0));
        assert_eq!(corners(&m.end), DVec3::new(2.0, 0.5, 1.0));
        // halfway: the box of the mean half-extents, volume 1.5 · 0.75 · 1 · 8
        let mid: Vec<DVec3> = m
            .start
            .iter()
            .zip(&m.end)
            .map(|(p, q)| p.lerp(*q, 0.5))
            .collect();
        let volume: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let [p, q, r] = t.map(|i| mid[i as usize]);
                p.dot(q.cross(r)) / 6.0
            })
            .sum();
        assert!((volume - 9.0).abs() < 1e-12, "{volume}");
    }

    #[test]
    fn a_morphing_cell_moves_from_its_source_to_its_target() {
        let still = |x: DVec3| {
            let frames = vec![vec![Rigid::new(DQuat::IDENTITY, x)]; 3];
            Acquired::new(0.0, 1.0, frames).unwrap()
        };
        let (sa, sb) = (still(DVec3::ZERO), still(DVec3::X * 10.0));
        let a = [cuboid(DVec3::ZERO, DVec3::ONE)];
        let b = [cuboid(DVec3::ZERO, DVec3::ONE)];
        let side = |bodies, acquired| MorphSide {
            bodies,
            patch: &[0],
            acquired,
        };
        let shapes = morph_shapes(&a, &b, &[(0, 0)]).unwrap();
        let schedule = MorphSchedule {
            start: 0.5,
            spread: 0.0,
            duration: 1.0,
        };
        let (poses, weights) =
            morph_frames(side(&a, &sa), side(&b, &sb), &shapes, &schedule, 2.0, 4.0);
        assert_eq!(poses.len(), 9);
        let x: Vec<f64> = poses.iter().map(|p| p[0].trans.x).collect();
        assert_eq!(x[0], 0.0);
        assert!((x[4] - 5.0).abs() < 1e-12, "halfway at t = 1: {x:?}");
        assert_eq!(x[8], 10.0);
        assert_eq!(weights[6][0], 1.0);
    }
}
