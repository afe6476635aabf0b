//! `vcvt animate simulate TRACKDIR` (thesis 6.2.6-6.2.7, `animate::simulate`): the tracked
//! template's cells as rigid bodies, recalled towards their tracked poses (eq. 6.10) until an
//! effect releases them; an animated glTF of the result.
//!
//! TRACKDIR is what `vcvt animate track --out TRACKDIR` wrote. Its `track.json` names the glTF
//! and the parameters, from which the template (its cells' polyhedra and exact moments) is
//! rebuilt — the template's CVT is deterministic for its seed — and checked byte for byte
//! against `template.csv`; `poses.csv` gives the tracked poses.

use super::animate::failure;
use crate::report::{print_json, Failure, Log};
use animate::pipeline::{self, scene, TemplateCvt, TrackConfig};
use animate::simulate::{
    cell_scale, run, CellBody, Effect, Erosion, Heat, Pendulum, Recording, SimOptions,
};
use animate::skin::Skinned;
use animate::Rigid;
use clap::{Args, ValueEnum};
use glam::DVec3;
use mesh_io::write::{self, RigidAnimation, RigidNode};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What `vcvt animate track` records of its run in `TRACKDIR/track.json`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub(crate) struct TrackMeta {
    pub(crate) gltf: PathBuf,
    pub(crate) animation: String,
    pub(crate) fps: f64,
    pub(crate) first_frame: usize,
    pub(crate) last_frame: usize,
    pub(crate) cells: usize,
    pub(crate) patches: usize,
    pub(crate) window: usize,
    pub(crate) iters: usize,
    pub(crate) template_iters: usize,
    pub(crate) points_noise: Option<f64>,
    pub(crate) surface_points: usize,
    pub(crate) seed: u64,
}

impl TrackMeta {
    /// The record of a run of `cfg` on `gltf`'s `animation`.
    pub(crate) fn new(gltf: &Path, animation: &str, cfg: &TrackConfig) -> TrackMeta {
        TrackMeta {
            gltf: std::fs::canonicalize(gltf).unwrap_or_else(|_| gltf.to_path_buf()),
            animation: animation.to_string(),
            fps: cfg.fps,
            first_frame: cfg.frames.0,
            last_frame: cfg.frames.1,
            cells: cfg.cells,
            patches: cfg.patches,
            window: cfg.window,
            iters: cfg.iters,
            template_iters: cfg.template_iters,
            points_noise: cfg.points_noise,
            surface_points: cfg.surface_points,
            seed: cfg.seed,
        }
    }

    fn config(&self) -> TrackConfig {
        TrackConfig {
            fps: self.fps,
            frames: (self.first_frame, self.last_frame),
            cells: self.cells,
            patches: self.patches,
            window: self.window,
            iters: self.iters,
            template_iters: self.template_iters,
            points_noise: self.points_noise,
            surface_points: self.surface_points,
            seed: self.seed,
            threads: 0,
        }
    }
}

/// The effects built so far (thesis 6.2.7.1).
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum EffectName {
    /// Morphological erosion: each cell released after a delay proportional to its depth.
    Erosion,
    /// Heat diffusion from the top cells on the cell graph; cells released when hot.
    Heat,
    /// Rupture: a heavy pendulum swings through the shape; a cell whose recall force exceeds
    /// the threshold is released.
    Rupture,
    /// No effect: every cell follows its tracked pose (a check of the recall).
    Hold,
}

/// `vcvt animate simulate`'s arguments.
#[derive(Args, Debug)]
pub(crate) struct SimulateArgs {
    /// The directory `vcvt animate track --out` wrote.
    #[arg(value_name = "TRACKDIR")]
    dir: PathBuf,
    /// The effect.
    #[arg(long, value_enum)]
    effect: EffectName,
    /// Simulated seconds (default: the tracked frames' span).
    #[arg(long, value_name = "s")]
    duration: Option<f64>,
    /// The time step in seconds.
    #[arg(long, value_name = "s", default_value_t = 1.0 / 120.0)]
    dt: f64,
    /// Gravity in the glTF's length units per second² (along -Y, glTF's up).
    #[arg(long, default_value_t = 9.81)]
    gravity: f64,
    /// Seconds of delay per length unit of depth (erosion; default: the whole body eroded over
    /// the duration).
    #[arg(long, value_name = "s")]
    erosion_rate: Option<f64>,
    /// Rupture: the release threshold of the recall force, in the cell's weights.
    #[arg(long, default_value_t = 5.0)]
    rupture_threshold: f64,
    /// Heat: diffusivity (per second).
    #[arg(long, default_value_t = 20.0)]
    diffusivity: f64,
    /// Heat: the release temperature (the top 2 % of the cells start at 1).
    #[arg(long, default_value_t = 1e-3)]
    heat_threshold: f64,
    /// The animated glTF 2.0 binary (default: TRACKDIR/simulation.glb).
    #[arg(long, value_name = "F.glb")]
    out: Option<PathBuf>,
    /// Also draw flat-shaded PNG frames (at most 24, evenly spaced; held cells blue, released
    /// red) and a contact sheet of 8 (`contact.png`) into this directory.
    #[arg(long, value_name = "DIR")]
    frames_png: Option<PathBuf>,
    /// Recorded frames per second of the glTF's animation.
    #[arg(long, default_value_t = 30.0)]
    record_fps: f64,
    /// The physics engine's solver substeps a step (more: stiffer piles, slower steps).
    #[arg(long, default_value_t = animate::simulate::SOLVER_ITERATIONS)]
    solver_iterations: usize,
}

/// The JSON line.
#[derive(Serialize)]
struct SimulateSummary {
    cells: usize,
    steps: usize,
    seconds_per_step: f64,
    released: usize,
    duration: f64,
    dt: f64,
    effect: String,
    out: String,
}

/// Reads `TRACKDIR/track.json`.
fn read_meta(dir: &Path) -> Result<TrackMeta, Failure> {
    let path = dir.join("track.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Failure::Input(format!(
            "{}: {} (is {} a directory written by vcvt animate track?)",
            path.display(),
            mesh_io::io_reason(&e),
            dir.display()
        ))
    })?;
    serde_json::from_str(&text).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

/// Checks that the rebuilt template is the tracked one: its `template.csv`, byte for byte.
fn check_template(dir: &Path, t: &TemplateCvt) -> Result<(), Failure> {
    let path = dir.join("template.csv");
    let file = std::fs::read(&path)
        .map_err(|e| Failure::Input(format!("{}: {}", path.display(), mesh_io::io_reason(&e))))?;
    let mut again = Vec::new();
    write::write_template_csv(&mut again, super::animate::template_rows(t))
        .map_err(|e| Failure::Other(format!("template: {e}")))?;
    if again != file {
        return Err(Failure::Input(format!(
            "{}: the template rebuilt from track.json differs (the glTF or vcvt changed since \
             the tracking): track again",
            path.display()
        )));
    }
    Ok(())
}

/// Reads `TRACKDIR/poses.csv` into one pose per patch for every tracked frame.
fn read_poses(dir: &Path, cfg: &TrackConfig) -> Result<Vec<Vec<Rigid>>, Failure> {
    let path = dir.join("poses.csv");
    let rows =
        mesh_io::poses_csv::read_poses_csv(&path).map_err(|e| Failure::Input(e.to_string()))?;
    let (a, b) = cfg.frames;
    let mut frames = vec![vec![None; cfg.patches]; b - a + 1];
    for r in rows {
        let slot = r
            .frame
            .checked_sub(a)
            .and_then(|k| frames.get_mut(k))
            .and_then(|f| f.get_mut(r.patch as usize));
        match slot {
            Some(s) => *s = Some(Rigid::new(r.rot, r.trans)),
            None => {
                return Err(Failure::Input(format!(
                    "{}: frame {} patch {} is outside frames {a}:{b} and patches 0..{}",
                    path.display(),
                    r.frame,
                    r.patch,
                    cfg.patches
                )))
            }
        }
    }
    frames
        .into_iter()
        .enumerate()
        .map(|(k, f)| {
            f.into_iter()
                .enumerate()
                .map(|(p, r)| {
                    r.ok_or_else(|| {
                        Failure::Input(format!(
                            "{}: no pose of patch {p} at frame {}",
                            path.display(),
                            a + k
                        ))
                    })
                })
                .collect()
        })
        .collect()
}

/// Runs `vcvt animate simulate`.
pub(crate) fn simulate(args: &SimulateArgs, log: &Log) -> Result<(), Failure> {
    let up = DVec3::Y;
    let mut options = SimOptions {
        solver_iterations: args.solver_iterations,
        ..SimOptions::new(args.dt, -up * args.gravity, 1.0)
    };
    options.check().map_err(|e| Failure::Input(e.to_string()))?;
    let meta = read_meta(&args.dir)?;
    let cfg = meta.config();
    let skinned =
        Skinned::from_gltf(&meta.gltf, Some(&meta.animation)).map_err(|e| failure(e.into()))?;
    log.info(&format!(
        "rebuilding the template of {} cells from {}",
        cfg.cells,
        meta.gltf.display()
    ));
    let template = pipeline::build_template(&skinned, &cfg).map_err(failure)?;
    check_template(&args.dir, &template)?;
    let acquired = scene::acquired(&cfg, read_poses(&args.dir, &cfg)?).map_err(failure)?;
    let span = acquired.end() - acquired.start();
    let duration = args.duration.unwrap_or(span);
    options.ground = Some(scene::ground_height(&skinned, &cfg, up));
    let (sc, cell) = scene::scene(&template, &acquired);
    options.length_unit = cell_scale(&sc.bodies);
    let effect = effect(args, &skinned, &cfg, &template, &sc.bodies, &cell, duration)?;
    let cells = sc.bodies.len();
    log.info(&format!(
        "simulating {cells} cells for {duration} s at dt {} s",
        args.dt
    ));
    let rec = run(sc, options, effect, duration, args.record_fps)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("simulation.glb"));
    write_glb(&out, &template, &cell, &rec)?;
    if let Some(dir) = &args.frames_png {
        let name = format!("{:?}", args.effect).to_lowercase();
        super::simulate_png::write_frames(dir, &name, &template, &cell, &rec)?;
    }
    print_json(&SimulateSummary {
        cells,
        steps: rec.steps,
        seconds_per_step: rec.step_times.iter().sum::<f64>() / rec.steps.max(1) as f64,
        released: rec.released_at.iter().filter(|r| r.is_some()).count(),
        duration,
        dt: args.dt,
        effect: format!("{:?}", args.effect).to_lowercase(),
        out: out.display().to_string(),
    })
}

/// The effect of `args`.
fn effect(
    args: &SimulateArgs,
    skinned: &Skinned,
    cfg: &TrackConfig,
    template: &TemplateCvt,
    bodies: &[CellBody],
    cell: &[usize],
    duration: f64,
) -> Result<Effect, Failure> {
    Ok(match args.effect {
        EffectName::Hold => Effect::Hold,
        EffectName::Erosion => {
            let depth = scene::depths(skinned, cfg, bodies).map_err(failure)?;
            let deepest = depth
                .iter()
                .copied()
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
            let rate = args.erosion_rate.unwrap_or(0.9 * duration / deepest);
            Effect::Erosion(Erosion::new(&depth, 0.0, rate))
        }
        EffectName::Rupture => Effect::Rupture {
            threshold: args.rupture_threshold,
            pendulum: pendulum(bodies, DVec3::Y),
        },
        EffectName::Heat => {
            let adjacency = scene::body_adjacency(template, cell);
            let initial = scene::top_cells(bodies, DVec3::Y, 0.02);
            let heat = Heat::new(&adjacency, &initial, args.diffusivity)
                .ok_or_else(|| Failure::Other("heat: the eigensolver failed".into()))?;
            Effect::Heat {
                heat,
                threshold: args.heat_threshold,
            }
        }
    })
}

/// The rupture's pendulum for a shape of cells `bodies` (template coordinates): a ball whose
/// diameter is the shape's least extent, on a rod twice the shape's height from above its
/// centre, swinging along X through the centre a quarter period (0.5 s) in, 1 rad either side.
fn pendulum(bodies: &[CellBody], up: DVec3) -> Pendulum {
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

/// The recording as an animated glTF: one node per cell, its polyhedron in template
/// coordinates, its recorded poses.
fn write_glb(path: &Path, t: &TemplateCvt, cell: &[usize], rec: &Recording) -> Result<(), Failure> {
    let nodes = cell
        .iter()
        .map(|&c| RigidNode {
            name: format!("cell_{c}"),
            vertices: &t.cvt.meshes[c].vertices,
            triangles: &t.cvt.meshes[c].triangles,
            morph: None,
        })
        .collect();
    let anim = RigidAnimation {
        nodes,
        times: (0..rec.poses.len()).map(|k| k as f64 / rec.fps).collect(),
        poses: rec
            .poses
            .iter()
            .map(|f| f.iter().map(|p| (p.rot, p.trans)).collect())
            .collect(),
        visible: None,
        weights: None,
    };
    write::write_file(path, |f| write::write_animated_glb(f, &anim))
        .map_err(|e| Failure::Other(e.to_string()))
}
