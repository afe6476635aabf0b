//! From a tracked template to a simulation (thesis 6.2.6): its cells as rigid bodies with
//! their patches, their depths for the erosion, the top cells for the heat, the ground.

use crate::simulate::{Acquired, CellBody, Pendulum, Scene};
use crate::skin::Skinned;
use crate::{AnimateError, Rigid};
use geometry::surface::{Surface, TriSurface};
use glam::DVec3;

use super::{FrameResult, TemplateCvt, TrackConfig};

/// The template's non-empty cells as bodies of density 1: the bodies, each one's template cell
/// and patch.
pub fn template_bodies(template: &TemplateCvt) -> (Vec<CellBody>, Vec<usize>, Vec<usize>) {
    let mut bodies = Vec::new();
    let (mut cell, mut patch) = (Vec::new(), Vec::new());
    let cvt = &template.cvt;
    for (i, (c, m)) in cvt.cells.iter().zip(&cvt.meshes).enumerate() {
        if let Some(b) = CellBody::from_cell(c, m, 1.0) {
            bodies.push(b);
            cell.push(i);
            patch.push(template.patches.of_cell[i] as usize);
        }
    }
    (bodies, cell, patch)
}

/// The tracked poses of `results` as the acquired sequence (frame `k` at `k / fps`).
pub fn acquired(cfg: &TrackConfig, frames: Vec<Vec<Rigid>>) -> Result<Acquired, AnimateError> {
    Acquired::new(cfg.time(cfg.frames.0), cfg.fps, frames).ok_or_else(|| {
        AnimateError::Config("the tracked poses are empty or of different patch counts".into())
    })
}

/// The poses of tracked frames, in frame order.
pub fn poses_of(results: &[FrameResult]) -> Vec<Vec<Rigid>> {
    results.iter().map(|r| r.poses.clone()).collect()
}

/// The scene of a template's bodies driven by `acquired`, and each body's template cell.
pub fn scene<'a>(template: &TemplateCvt, acquired: &'a Acquired) -> (Scene<'a>, Vec<usize>) {
    let (bodies, cell, patch) = template_bodies(template);
    let scene = Scene {
        bodies,
        patch,
        acquired,
    };
    (scene, cell)
}

/// Each body's depth: its centroid's distance to the template frame's surface (computed once,
/// on the template; thesis 6.2.7.1.3).
pub fn depths(
    skinned: &Skinned,
    cfg: &TrackConfig,
    bodies: &[CellBody],
) -> Result<Vec<f64>, AnimateError> {
    let mesh = skinned.surface(cfg.time(cfg.frames.0));
    let surface = TriSurface::new(mesh.vertices, mesh.triangles)?;
    bodies
        .iter()
        .map(|b| Ok(surface.closest(b.centroid)?.point.distance(b.centroid)))
        .collect()
}

/// The height of the ground along `up`: the lowest point of the true surface over the tracked
/// frames (the shape stands on it).
pub fn ground_height(skinned: &Skinned, cfg: &TrackConfig, up: DVec3) -> f64 {
    (cfg.frames.0..=cfg.frames.1)
        .flat_map(|k| skinned.surface(cfg.time(k)).vertices)
        .map(|v| v.dot(up))
        .fold(f64::INFINITY, f64::min)
}

/// The initial temperatures of the heat effect: 1 for the `fraction` of bodies highest along
/// `up` (at least one), 0 elsewhere (thesis Figure 6.7: the dancer's head top cells).
pub fn top_cells(bodies: &[CellBody], up: DVec3, fraction: f64) -> Vec<f64> {
    let mut order: Vec<usize> = (0..bodies.len()).collect();
    order.sort_by(|&a, &b| {
        bodies[b]
            .centroid
            .dot(up)
            .total_cmp(&bodies[a].centroid.dot(up))
    });
    let hot = ((bodies.len() as f64 * fraction).ceil() as usize).clamp(1, bodies.len().max(1));
    let mut f = vec![0.0; bodies.len()];
    for &i in order.iter().take(hot) {
        f[i] = 1.0;
    }
    f
}

/// The template's cell graph over the bodies (`cell[b]`: body `b`'s template cell; empty
/// cells, which have no body, drop out): cells that share a face inside the volume (the
/// Delaunay graph also joins cells across the outside, e.g. of two legs, and heat would jump
/// there).
pub fn body_adjacency(template: &TemplateCvt, cell: &[usize]) -> tessellation::Adjacency {
    let mut body_of = vec![u32::MAX; template.cvt.cells.len()];
    for (b, &c) in cell.iter().enumerate() {
        body_of[c] = b as u32;
    }
    let adj = &crate::decompose::symmetric_from_meshes(&template.cvt.meshes);
    tessellation::Adjacency::from_lists(cell.iter().map(|&c| {
        adj.of(c as u32)
            .iter()
            .map(|&n| body_of[n as usize])
            .filter(|&b| b != u32::MAX)
            .collect()
    }))
}

/// The rupture's pendulum for a shape of cells `bodies` (template coordinates): a ball whose
/// diameter is the shape's least extent, on a rod twice the shape's height from above its
/// centre, swinging along X through the centre a quarter period (0.5 s) in, 1 rad either side.
pub fn pendulum(bodies: &[CellBody], up: DVec3) -> Pendulum {
    let (lo, hi) = bodies.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), b| (lo.min(b.centroid), hi.max(b.centroid)),
    );
    let centre = (lo + hi) / 2.0;
    let height = (hi - lo).dot(up).abs().max(f64::MIN_POSITIVE);
    let least = (hi - lo).min_element().max(f64::MIN_POSITIVE);
    Pendulum {
        pivot: centre + up * 2.0 * height,
        length: 2.0 * height,
        radius: least / 2.0,
        swing: DVec3::X,
        amplitude: 1.0,
        period: 2.0,
    }
}

/// A shape with a separate, still object beside it (the thesis's cage, Figure 6.7: heat does
/// not cross between connected components).
pub struct Caged {
    /// The shape's bodies, then the cage's.
    pub bodies: Vec<CellBody>,
    /// Each body's patch: the cage's is one extra patch that never moves.
    pub patch: Vec<usize>,
    /// The cell graph: the shape's adjacency, and the cage's own among its cells.
    pub adjacency: tessellation::Adjacency,
    /// The tracked poses with the cage's still patch added.
    pub acquired: Acquired,
    /// The cage's bodies.
    pub cage: std::ops::Range<usize>,
}

/// The cage of [`Caged`]: copies of the `fraction` of `bodies` lowest along `up` (at least
/// one), moved beside the shape along X by 1.5 times its X extent, held still; `frames` the
/// tracked poses of the shape's patches, `adjacency` its cell graph.
pub fn with_cage(
    bodies: &[CellBody],
    patch: &[usize],
    adjacency: &tessellation::Adjacency,
    cfg: &TrackConfig,
    frames: &[Vec<Rigid>],
    fraction: f64,
    up: DVec3,
) -> Result<Caged, AnimateError> {
    let n = bodies.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        bodies[a]
            .centroid
            .dot(up)
            .total_cmp(&bodies[b].centroid.dot(up))
    });
    let chosen = &order[..((n as f64 * fraction).ceil() as usize).clamp(1, n.max(1))];
    let (lo, hi) = bodies
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), b| {
            (lo.min(b.centroid.x), hi.max(b.centroid.x))
        });
    let shift = DVec3::X * 1.5 * (hi - lo).max(f64::MIN_POSITIVE);
    let still = frames.first().map_or(0, Vec::len);
    let mut all = bodies.to_vec();
    let mut patches = patch.to_vec();
    let mut copy_of = vec![u32::MAX; n];
    for (k, &i) in chosen.iter().enumerate() {
        let mut b = bodies[i].clone();
        b.centroid += shift;
        b.hull.iter_mut().for_each(|v| *v += shift);
        all.push(b);
        patches.push(still);
        copy_of[i] = (n + k) as u32;
    }
    let shape_lists = (0..n).map(|i| adjacency.of(i as u32).to_vec());
    let cage_lists = chosen.iter().map(|&i| {
        let near = adjacency.of(i as u32).iter();
        near.map(|&m| copy_of[m as usize])
            .filter(|&c| c != u32::MAX)
            .collect()
    });
    let mut with_still = frames.to_vec();
    with_still.iter_mut().for_each(|f| f.push(Rigid::IDENTITY));
    Ok(Caged {
        bodies: all,
        patch: patches,
        adjacency: tessellation::Adjacency::from_lists(shape_lists.chain(cage_lists)),
        acquired: acquired(cfg, with_still)?,
        cage: n..n + chosen.len(),
    })
}

/// The horizontal direction (unit, across `up`) from the shape's centroid towards the mean
/// centroid of its `fraction` highest cells (the head of an animal standing on the ground);
/// `+Z` when they coincide.
pub fn forward(bodies: &[CellBody], up: DVec3, fraction: f64) -> DVec3 {
    let top = top_cells(bodies, up, fraction);
    let mean = |w: &dyn Fn(usize) -> bool| {
        let (sum, n) = (0..bodies.len())
            .filter(|&i| w(i))
            .fold((DVec3::ZERO, 0usize), |(s, n), i| {
                (s + bodies[i].centroid, n + 1)
            });
        sum / n.max(1) as f64
    };
    let d = mean(&|i| top[i] > 0.0) - mean(&|_| true);
    (d - up * d.dot(up)).try_normalize().unwrap_or(DVec3::Z)
}

/// Tracked poses `frames` (at `fps`) moved along as a whole at `velocity`: frame `k`
/// translated by `velocity k / fps` (root motion for a sequence captured in place).
pub fn advanced(frames: &[Vec<Rigid>], fps: f64, velocity: DVec3) -> Vec<Vec<Rigid>> {
    frames
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let shift = velocity * (k as f64 / fps);
            f.iter()
                .map(|p| Rigid::new(p.rot, p.trans + shift))
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;

    fn body(c: DVec3) -> CellBody {
        CellBody {
            mass: 1.0,
            centroid: c,
            inertia: DMat3::IDENTITY,
            hull: vec![c - DVec3::splat(0.5), c + DVec3::splat(0.5)],
        }
    }

    #[test]
    fn the_cage_is_a_still_separate_component_beside_the_shape() {
        // a column of three cells 0 - 1 - 2 (0 lowest), one patch moving up
        let bodies: Vec<CellBody> = (0..3).map(|k| body(DVec3::Y * k as f64)).collect();
        let adjacency = tessellation::Adjacency::from_lists(vec![vec![1], vec![0, 2], vec![1]]);
        let frames = vec![
            vec![Rigid::IDENTITY],
            vec![Rigid::new(glam::DQuat::IDENTITY, DVec3::Y)],
        ];
        let cfg = TrackConfig {
            frames: (0, 1),
            ..TrackConfig::default()
        };
        let c = with_cage(
            &bodies,
            &[0, 0, 0],
            &adjacency,
            &cfg,
            &frames,
            0.5,
            DVec3::Y,
        )
        .unwrap();
        // the two lowest cells copied, beside the shape, in a patch of their own
        assert_eq!(c.cage, 3..5);
        assert_eq!(c.patch, vec![0, 0, 0, 1, 1]);
        assert!(c.bodies[3].centroid.x > 0.0 && c.bodies[3].centroid.y == 0.0);
        // their edge is kept among themselves, none reaches the shape
        assert_eq!(c.adjacency.of(3), &[4]);
        assert_eq!(c.adjacency.of(4), &[3]);
        assert_eq!(c.adjacency.of(1), &[0, 2]);
        // the shape's patch moves, the cage's does not
        let t = cfg.time(1);
        let moved = c.acquired.target(0, DVec3::ZERO, t).position;
        let still = c.acquired.target(1, c.bodies[3].centroid, t).position;
        assert_eq!(moved, DVec3::Y);
        assert_eq!(still, c.bodies[3].centroid);
    }

    #[test]
    fn forward_points_to_the_head_and_advanced_moves_every_frame() {
        // a body along X, its highest cell at +X
        let mut bodies: Vec<CellBody> = (0..4).map(|k| body(DVec3::X * k as f64)).collect();
        bodies[3].centroid.y = 1.0;
        assert!((forward(&bodies, DVec3::Y, 0.25) - DVec3::X).length() < 1e-12);
        let frames = vec![vec![Rigid::IDENTITY]; 3];
        let moved = advanced(&frames, 10.0, DVec3::Z * 2.0);
        assert!((moved[2][0].trans - DVec3::Z * 0.4).length() < 1e-12);
    }
}
