//! The whole of `vcvt animate track` (issue 18) as a library call: each frame of a skinned
//! sequence decomposed into its own CVT, a template (one frame's CVT, grouped into patches)
//! tracked through them, and the result measured against the truth the skinning knows.
//!
//! - Frame `k` is at time `k / fps`; frames `A..=B`; the template is frame `A`'s CVT with
//!   `template_iters` L-BFGS iterations (thesis 6.2.7: 50), every frame's own CVT from its own
//!   random start with `iters` iterations (thesis: 10), `cells` cells each (thesis: 5000).
//! - Observations: the mesh route uses the frame's true surface (its CVT of the posed mesh —
//!   through the winding number when skinning made the frame intersect itself — and
//!   `surface_points` blue-noise points of the posed mesh with their normals); with
//!   `points_noise = Some(s)` the frame is seen only as a noisy oriented point cloud
//!   (positions displaced by a Gaussian of standard deviation `s h` along the normal), whose
//!   implicit surface (IMLS) gives the CVT (the implicit route of chapter 5), and the cloud
//!   itself is the surface observation.
//! - Frames that intersect themselves (linear blend skinning): the parts of the surface buried
//!   inside another part bound nothing. The template's surface is its cells' pieces that bound
//!   the volume ([`observe::bounding`]), and a frame's observed surface points are those that
//!   bound its volume ([`measure::outer_points`]), as a capture would see it.
//! - Measures (in units of `h = (V / N)^(1/3)`, `V` the template's volume): the surface error,
//!   the symmetric distance between the template's boundary pieces moved by their patches
//!   (what `frames/NNNN.obj` holds) and the frame's true posed mesh (of a self-intersecting
//!   frame, only the parts that bound its volume: [`measure::outer_points`]); the point error, the
//!   distance between each template cell's tracked centroid and the true position of the same
//!   material point ([`crate::skin::Skinned::carry`]).

pub mod export;
pub mod measure;
pub mod observe;
pub mod pictures;
pub mod scene;

use crate::decompose::{
    decompose, decompose_overlapping, decompose_points, DecomposeOptions, FrameCvt,
};
use crate::patches::{k_medoids, Patches};
use crate::skin::Skinned;
use crate::track::{Observation, TrackOptions, Tracker};
use crate::{AnimateError, Rigid};
use geometry::mesh::Inside;
use geometry::surface::{Surface, SurfacePoint, TriSurface};
use geometry::TriMesh;
use glam::DVec3;
use observe::{Pieces, PointIndex};
use std::time::Instant;

/// What to run.
#[derive(Clone, Debug)]
pub struct TrackConfig {
    /// Frames per second: frame `k` is at time `k / fps`.
    pub fps: f64,
    /// The first and last frame (inclusive).
    pub frames: (usize, usize),
    /// Cells of every CVT.
    pub cells: usize,
    /// Patches of the template.
    pub patches: usize,
    /// The temporal window of the mean pose (eq. 6.7), in frames.
    pub window: usize,
    /// L-BFGS iterations of a frame's CVT.
    pub iters: usize,
    /// L-BFGS iterations of the template's CVT.
    pub template_iters: usize,
    /// Observe each frame as a noisy point cloud with this noise (in `h`), not its mesh.
    pub points_noise: Option<f64>,
    /// Surface points of each observation and of the template.
    pub surface_points: usize,
    /// The seed of every random choice (frame `k`'s CVT start uses `seed + k + 1`).
    pub seed: u64,
    /// Threads of the clipper (0: all cores).
    pub threads: usize,
}

impl Default for TrackConfig {
    /// The thesis's sizes (6.2.7): 5000 cells, 200 patches, a window of 10 frames, 10 L-BFGS
    /// iterations a frame and 50 for the template; 30 frames per second, frames 0 to 29.
    fn default() -> Self {
        TrackConfig {
            fps: 30.0,
            frames: (0, 29),
            cells: 5000,
            patches: 200,
            window: 10,
            iters: 10,
            template_iters: 50,
            points_noise: None,
            surface_points: 5000,
            seed: 0,
            threads: 0,
        }
    }
}

impl TrackConfig {
    /// Checks the numbers before any work (bad input, named).
    pub fn check(&self) -> Result<(), AnimateError> {
        let bad = |what: String| Err(AnimateError::Config(what));
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return bad(format!("--fps {} is not a positive number", self.fps));
        }
        if self.frames.1 < self.frames.0 {
            return bad(format!(
                "the frame range {}:{} is empty (the last frame is before the first)",
                self.frames.0, self.frames.1
            ));
        }
        if self.cells < 4 {
            return bad(format!("--cells {} is too few (at least 4)", self.cells));
        }
        if self.patches == 0 || self.patches > self.cells {
            return bad(format!(
                "--patches {}: more patches than cells ({}) or none",
                self.patches, self.cells
            ));
        }
        if self.window == 0 {
            return bad("--window 0: the window holds at least one frame".into());
        }
        if let Some(s) = self.points_noise {
            if !(s.is_finite() && s >= 0.0) {
                return bad(format!("--points-noise {s} is not a non-negative number"));
            }
        }
        Ok(())
    }

    /// The time of frame `k`.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 / self.fps
    }
}

/// The template: its CVT (with its cells' meshes), its patches, its boundary pieces.
pub struct TemplateCvt {
    /// Frame `A`'s CVT.
    pub cvt: FrameCvt,
    /// Its cells' patches.
    pub patches: Patches,
    /// The cells' boundary pieces (the template's surface).
    pub pieces: Pieces,
    /// The cell size `h = (V / N)^(1/3)`.
    pub h: f64,
    /// Seconds of the template's CVT.
    pub seconds: f64,
}

/// One tracked frame.
#[derive(Clone, Debug)]
pub struct FrameResult {
    /// The frame number `k`.
    pub frame: usize,
    /// The pose, template to frame, of each patch.
    pub poses: Vec<Rigid>,
    /// Mean surface error, in `h`.
    pub surface_error_mean: f64,
    /// Largest surface error, in `h`.
    pub surface_error_max: f64,
    /// Mean point error, in `h`.
    pub point_error_mean: f64,
    /// The floor of the surface error, mean and max in `h`: that of each patch's best rigid
    /// fit to the truth ([`measure::floor_poses`]), what no tracker of these patches beats.
    pub floor_surface_mean: f64,
    /// See [`FrameResult::floor_surface_mean`].
    pub floor_surface_max: f64,
    /// Seconds of the frame's CVT.
    pub decompose_seconds: f64,
    /// Seconds of the observation: the posed surface's index and self-intersection test, its
    /// surface points, the depths of the sites.
    pub observe_seconds: f64,
    /// Seconds of the tracking.
    pub track_seconds: f64,
}

/// The posed surface of frame `k`.
fn posed(skinned: &Skinned, cfg: &TrackConfig, k: usize) -> TriMesh {
    skinned.surface(cfg.time(k))
}

/// A frame's (or the template's) CVT: of the mesh, or (`cloud`) of the implicit surface of
/// an oriented point cloud.
fn frame_cvt(
    posed: &Posed,
    cloud: Option<&[SurfacePoint]>,
    opts: &DecomposeOptions,
) -> Result<FrameCvt, AnimateError> {
    match cloud {
        None => decompose_by_route(&posed.mesh, posed.overlapping, opts),
        Some(points) => {
            let (p, n): (Vec<DVec3>, Vec<DVec3>) =
                points.iter().map(|s| (s.point, s.normal)).unzip();
            Ok(decompose_points(&p, &n, opts)?)
        }
    }
}

/// A posed mesh's CVT by the exact mesh clipper; when linear blend skinning made the frame
/// intersect itself (every posed frame of the Fox, decision 0014), with the winding number as
/// the volume's multiplicity ([`decompose_overlapping`]: an overlap counts twice, decision
/// 0016).
pub fn decompose_frame(mesh: &TriMesh, opts: &DecomposeOptions) -> Result<FrameCvt, AnimateError> {
    decompose_by_route(mesh, overlapping(mesh), opts)
}

/// Whether linear blend skinning made `mesh` intersect itself.
fn overlapping(mesh: &TriMesh) -> bool {
    !geometry::mesh::self_intersections(mesh, 1).is_empty()
}

/// [`decompose_frame`] with the self-intersection test's answer already known.
fn decompose_by_route(
    mesh: &TriMesh,
    overlapping: bool,
    opts: &DecomposeOptions,
) -> Result<FrameCvt, AnimateError> {
    if overlapping {
        Ok(decompose_overlapping(mesh, opts)?)
    } else {
        Ok(decompose(mesh, opts)?)
    }
}

/// One posed frame and what every step reads of it, computed once: its surface (closest
/// points, samples) and whether it intersects itself.
struct Posed {
    mesh: TriMesh,
    surface: TriSurface,
    overlapping: bool,
    /// The exact inside test of an overlapping frame (which parts of the surface bound it),
    /// built once for the observation and the measure.
    inside: Option<Inside>,
}

impl Posed {
    fn new(mesh: TriMesh) -> Result<Posed, AnimateError> {
        let overlapping = overlapping(&mesh);
        Ok(Posed {
            surface: TriSurface::new(mesh.vertices.clone(), mesh.triangles.clone())?,
            overlapping,
            inside: overlapping.then(|| Inside::new(&mesh)),
            mesh,
        })
    }

    /// `points` of the surface less those buried in the volume (of an overlapping frame).
    fn outer(&self, points: Vec<SurfacePoint>, eps: f64) -> Vec<SurfacePoint> {
        match &self.inside {
            Some(inside) => measure::outer_points(inside, points, eps),
            None => points,
        }
    }
}

/// The noisy oriented cloud of a surface: `n` blue-noise points displaced along their normal
/// by a Gaussian of standard deviation `sigma` (Box-Muller on the seed's SplitMix64).
pub fn noisy_cloud(
    surface: &TriSurface,
    n: usize,
    sigma: f64,
    seed: u64,
) -> Result<Vec<SurfacePoint>, AnimateError> {
    let mut rng = geometry::rng::SplitMix64::new(seed ^ 0x006e_6f69_7379);
    let mut points = surface.sample(n, seed)?;
    for s in &mut points {
        let u1 = rng.f64().max(f64::MIN_POSITIVE);
        let u2 = rng.f64();
        let g = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        s.point += s.normal * (g * sigma);
    }
    Ok(points)
}

/// The cell size of a CVT: `(V / N)^(1/3)` over its cells.
fn cell_size(cvt: &FrameCvt, n: usize) -> f64 {
    let v: f64 = cvt.cells.iter().map(|c| c.volume).sum();
    (v / n as f64).cbrt()
}

/// The template's patches: k-medoids over its non-empty cells (an empty cell, a site whose
/// cell the implicit clip lost, has no neighbour and would take a patch of its own); each
/// empty cell then joins the patch of the nearest non-empty cell's site.
fn solid_patches(cvt: &FrameCvt, k: usize, seed: u64) -> Result<Patches, AnimateError> {
    let keep: Vec<u32> = (0..cvt.cells.len() as u32)
        .filter(|&i| cvt.cells[i as usize].volume > 0.0)
        .collect();
    // cells that share a face inside the volume: the Delaunay graph also joins cells across
    // the outside (two legs, a leg and the belly), and a patch over both could not follow
    let faces =
        (!cvt.meshes.is_empty()).then(|| crate::decompose::symmetric_from_meshes(&cvt.meshes));
    let graph = faces.as_ref().unwrap_or(&cvt.adjacency);
    let mut new_index = vec![u32::MAX; cvt.cells.len()];
    for (n, &i) in keep.iter().enumerate() {
        new_index[i as usize] = n as u32;
    }
    let lists = keep.iter().map(|&i| {
        let of = graph.of(i).iter();
        of.map(|&j| new_index[j as usize])
            .filter(|&j| j != u32::MAX)
            .collect()
    });
    let adjacency = tessellation::Adjacency::from_lists(lists);
    let centroids: Vec<DVec3> = keep
        .iter()
        .map(|&i| cvt.cells[i as usize].centroid)
        .collect();
    let sub = k_medoids(&centroids, &adjacency, k, seed)?;
    let solid = PointIndex::new(keep.iter().map(|&i| cvt.sites[i as usize]).collect());
    let of_cell = (0..cvt.cells.len())
        .map(|i| match new_index[i] {
            u32::MAX => solid
                .nearest(cvt.sites[i])
                .map_or(0, |(n, _)| sub.of_cell[n as usize]),
            n => sub.of_cell[n as usize],
        })
        .collect();
    Ok(Patches {
        of_cell,
        medoids: sub.medoids.iter().map(|&m| keep[m as usize]).collect(),
        neighbours: sub.neighbours,
        iterations: sub.iterations,
    })
}

/// Frame `A`'s CVT, its patches and pieces.
pub fn build_template(skinned: &Skinned, cfg: &TrackConfig) -> Result<TemplateCvt, AnimateError> {
    cfg.check()?;
    let t0 = Instant::now();
    let frame = Posed::new(posed(skinned, cfg, cfg.frames.0))?;
    let opts = DecomposeOptions {
        cells: cfg.cells,
        iterations: cfg.template_iters,
        seed: cfg.seed,
        threads: cfg.threads,
        meshes: true,
    };
    let cloud = match cfg.points_noise {
        None => None,
        Some(s) => {
            let h = (frame.mesh.volume() / cfg.cells as f64).cbrt();
            Some(noisy_cloud(
                &frame.surface,
                cfg.surface_points,
                s * h,
                cfg.seed,
            )?)
        }
    };
    let cvt = frame_cvt(&frame, cloud.as_deref(), &opts)?;
    let seconds = t0.elapsed().as_secs_f64();
    let patches = solid_patches(&cvt, cfg.patches, cfg.seed)?;
    let h = cell_size(&cvt, cfg.cells);
    // the template's surface: its cells' pieces that bound the volume (of a frame that
    // intersects itself, the pieces of buried triangles are dropped, as from the observations
    // and the truth)
    let mut pieces = observe::pieces(&cvt);
    if let (None, Some(inside)) = (&cloud, &frame.inside) {
        pieces = observe::bounding(pieces, inside, 1e-3 * h);
    }
    if pieces.triangles.is_empty() {
        return Err(AnimateError::Config(
            "the template's CVT has no boundary pieces (its cells' meshes are missing)".into(),
        ));
    }
    Ok(TemplateCvt {
        cvt,
        patches,
        pieces,
        h,
        seconds,
    })
}

/// Frame `k`'s observation and the seconds of its CVT and of the rest.
fn observe_frame(
    posed: &Posed,
    cfg: &TrackConfig,
    k: usize,
    h: f64,
) -> Result<(Observation, f64, f64), AnimateError> {
    let (mesh, surface) = (&posed.mesh, &posed.surface);
    let seed = cfg.seed.wrapping_add(k as u64 + 1);
    let opts = DecomposeOptions {
        cells: cfg.cells,
        iterations: cfg.iters,
        seed,
        threads: cfg.threads,
        meshes: false,
    };
    let t0 = Instant::now();
    let (cloud, cvt) = match cfg.points_noise {
        None => (None, decompose_by_route(mesh, posed.overlapping, &opts)?),
        Some(s) => {
            let cloud = noisy_cloud(surface, cfg.surface_points, s * h, seed)?;
            let cvt = frame_cvt(posed, Some(&cloud), &opts)?;
            (Some(cloud), cvt)
        }
    };
    let decompose_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let obs = match cloud {
        None => {
            // what a capture would see: the parts of the surface that bound the volume
            let points = posed.outer(surface.sample(cfg.surface_points, seed)?, 1e-3 * h);
            observe::observation(&cvt, |x| Ok(surface.closest(x)?.point.distance(x)), &points)?
        }
        Some(cloud) => {
            let index = PointIndex::new(cloud.iter().map(|s| s.point).collect());
            let depth = |x: DVec3| Ok(index.nearest(x).map_or(0.0, |(_, d)| d));
            observe::observation(&cvt, depth, &cloud)?
        }
    };
    Ok((obs, decompose_seconds, t1.elapsed().as_secs_f64()))
}

/// The tracker of a template.
pub fn tracker(template: &TemplateCvt, cfg: &TrackConfig) -> Result<Tracker, AnimateError> {
    let t = observe::template(
        &template.cvt,
        &template.pieces,
        &template.patches.of_cell,
        cfg.patches,
        template.patches.neighbours.clone(),
        cfg.surface_points,
        cfg.seed,
    )?;
    let options = TrackOptions {
        window: cfg.window,
        ..TrackOptions::for_cell_size(template.h)
    };
    Ok(Tracker::new(t, options)?)
}

/// What frame `k` is measured against: the true posed mesh and the true material positions
/// of the template's centroids.
struct Truth<'a> {
    skinned: &'a Skinned,
    material: crate::skin::Material,
    /// The non-empty template cells' centroids and patches.
    centroids: Vec<DVec3>,
    patch: Vec<u32>,
    /// The template's piece vertices as material points (for the floor).
    pieces: crate::skin::Material,
}

/// One frame's errors against the truth, in `h`.
struct FrameErrors {
    surface: measure::SurfaceGap,
    floor: measure::SurfaceGap,
    point: f64,
}

/// Measures frame `k`'s tracked poses against the truth, and the floor of any poses.
fn measure_frame(
    template: &TemplateCvt,
    truth: &Truth<'_>,
    posed: &Posed,
    poses: &[Rigid],
    cfg: &TrackConfig,
    k: usize,
) -> Result<FrameErrors, AnimateError> {
    let of_cell = &template.patches.of_cell;
    let true_surface = &posed.surface;
    let samples = true_surface.sample(cfg.surface_points, cfg.seed)?;
    let truth_points = posed.outer(samples, 1e-3 * template.h);
    let gap_of = |poses: &[Rigid]| -> Result<measure::SurfaceGap, AnimateError> {
        let moved = measure::moved_pieces(&template.pieces, of_cell, poses);
        let tracked = TriSurface::new(moved, template.pieces.triangles.clone())?;
        let gap = measure::surface_distance(
            &tracked,
            true_surface,
            &truth_points,
            cfg.surface_points,
            cfg.seed,
        )?;
        let h = template.h;
        Ok(measure::SurfaceGap {
            mean: gap.mean / h,
            max: gap.max / h,
        })
    };
    let t = cfg.time(k);
    let true_vertices = truth.pieces.at(truth.skinned, t);
    let floor = measure::floor_poses(&template.pieces, of_cell, poses.len(), &true_vertices);
    let true_points = truth.material.at(truth.skinned, t);
    let tracked_points: Vec<DVec3> = truth
        .centroids
        .iter()
        .zip(&truth.patch)
        .map(|(&c, &p)| poses[p as usize].apply(c))
        .collect();
    Ok(FrameErrors {
        surface: gap_of(poses)?,
        floor: gap_of(&floor)?,
        point: measure::mean_distance(&tracked_points, &true_points) / template.h,
    })
}

/// Tracks the template through frames `A..=B`, calling `on_frame` after each.
pub fn track_frames(
    skinned: &Skinned,
    template: &TemplateCvt,
    cfg: &TrackConfig,
    mut on_frame: impl FnMut(&FrameResult),
) -> Result<Vec<FrameResult>, AnimateError> {
    let mut tracker = tracker(template, cfg)?;
    let solid: Vec<usize> = (0..template.cvt.cells.len())
        .filter(|&i| template.cvt.cells[i].volume > 0.0)
        .collect();
    let centroids: Vec<DVec3> = solid
        .iter()
        .map(|&i| template.cvt.cells[i].centroid)
        .collect();
    let truth = Truth {
        skinned,
        material: skinned.carry(cfg.time(cfg.frames.0), &centroids),
        patch: solid.iter().map(|&i| template.patches.of_cell[i]).collect(),
        centroids,
        pieces: skinned.carry(cfg.time(cfg.frames.0), &template.pieces.vertices),
    };
    let mut out = Vec::new();
    for k in cfg.frames.0..=cfg.frames.1 {
        let t_posed = Instant::now();
        let frame = Posed::new(posed(skinned, cfg, k))?;
        let posed_seconds = t_posed.elapsed().as_secs_f64();
        let (obs, decompose_seconds, observe_seconds) = observe_frame(&frame, cfg, k, template.h)?;
        // the frame's surface index and self-intersection test count as observing it
        let observe_seconds = observe_seconds + posed_seconds;
        let t0 = Instant::now();
        let poses = tracker.track(&obs)?;
        let track_seconds = t0.elapsed().as_secs_f64();
        let errors = measure_frame(template, &truth, &frame, &poses, cfg, k)?;
        let r = FrameResult {
            frame: k,
            poses,
            surface_error_mean: errors.surface.mean,
            surface_error_max: errors.surface.max,
            point_error_mean: errors.point,
            floor_surface_mean: errors.floor.mean,
            floor_surface_max: errors.floor.max,
            decompose_seconds,
            observe_seconds,
            track_seconds,
        };
        on_frame(&r);
        out.push(r);
    }
    Ok(out)
}
