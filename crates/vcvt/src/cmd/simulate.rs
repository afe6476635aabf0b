//! `vcvt animate simulate TRACKDIR` (thesis 6.2.6-6.2.7, `animate::simulate`): the tracked
//! template's cells as rigid bodies, recalled towards their tracked poses (eq. 6.10) until an
//! effect releases them; an animated glTF of the result. `--effect persistence` adds the
//! ghosts of `animate::simulate::ghosts` to the recall-only run; `--effect morph` is
//! [`super::morph`] (no physics).
//!
//! TRACKDIR is what `vcvt animate track --out TRACKDIR` wrote. Its `track.json` names the glTF
//! and the parameters, from which the template (its cells' polyhedra and exact moments) is
//! rebuilt — the template's CVT is deterministic for its seed — and checked byte for byte
//! against `template.csv`; `poses.csv` gives the tracked poses.

use super::animate::failure;
use crate::report::{print_json, Failure, Log};
use animate::pipeline::{self, export, pictures, scene, TemplateCvt, TrackConfig};
use animate::simulate::{
    cell_scale, ghosts, run, Acquired, CellBody, Effect, Erosion, Ghost, Heat, Persistence,
    Recording, SimOptions,
};
use animate::skin::Skinned;
use animate::Rigid;
use clap::{Args, ValueEnum};
use glam::DVec3;
use mesh_io::write::{self, RigidAnimation};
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
    /// Time persistence: slowing, eroding ghost copies of the shape spawned at intervals.
    Persistence,
    /// Morphing: every cell turns into a cell of the `--target` sequence, outer cells first.
    Morph,
}

/// `vcvt animate simulate`'s arguments.
#[derive(Args, Debug)]
pub(crate) struct SimulateArgs {
    /// The directory `vcvt animate track --out` wrote.
    #[arg(value_name = "TRACKDIR")]
    pub(crate) dir: PathBuf,
    /// The effect.
    #[arg(long, value_enum)]
    pub(crate) effect: EffectName,
    /// Simulated seconds (default: the tracked frames' span).
    #[arg(long, value_name = "s")]
    pub(crate) duration: Option<f64>,
    /// The time step in seconds.
    #[arg(long, value_name = "s", default_value_t = 1.0 / 120.0)]
    pub(crate) dt: f64,
    /// Gravity in the glTF's length units per second² (along -Y, glTF's up).
    #[arg(long, default_value_t = 9.81)]
    pub(crate) gravity: f64,
    /// Seconds of delay per length unit of depth (erosion; default: the whole body eroded over
    /// the duration).
    #[arg(long, value_name = "s")]
    pub(crate) erosion_rate: Option<f64>,
    /// Rupture: the release threshold of the recall force, in the cell's weights.
    #[arg(long, default_value_t = 5.0)]
    pub(crate) rupture_threshold: f64,
    /// Heat: diffusivity (per second).
    #[arg(long, default_value_t = 20.0)]
    pub(crate) diffusivity: f64,
    /// Heat: the release temperature (the top 2 % of the cells start at 1: the mean at
    /// equilibrium is 0.02, and the default, half of it, is reached by every cell in turn).
    #[arg(long, default_value_t = 0.01)]
    pub(crate) heat_threshold: f64,
    /// The animated glTF 2.0 binary (default: TRACKDIR/simulation.glb).
    #[arg(long, value_name = "F.glb")]
    pub(crate) out: Option<PathBuf>,
    /// Also draw flat-shaded PNG frames (at most 24, evenly spaced; held cells blue, released
    /// red) and a contact sheet of 8 (`contact.png`) into this directory.
    #[arg(long, value_name = "DIR")]
    pub(crate) frames_png: Option<PathBuf>,
    /// Recorded frames per second of the glTF's animation.
    #[arg(long, default_value_t = 30.0)]
    pub(crate) record_fps: f64,
    /// Persistence: seconds between the ghosts' spawns (default: a quarter of the duration).
    #[arg(long, value_name = "s")]
    pub(crate) interval: Option<f64>,
    /// Persistence: seconds from a ghost's spawn until its last cell vanishes, outer cells
    /// first (default: half the duration).
    #[arg(long, value_name = "s")]
    pub(crate) lifetime: Option<f64>,
    /// Persistence: the time constant of a ghost's slowdown in seconds (default: a quarter of
    /// the duration).
    #[arg(long, value_name = "s")]
    pub(crate) slowdown: Option<f64>,
    /// Morph: the target sequence's TRACKDIR (`vcvt animate track --out`).
    #[arg(long, value_name = "TRACKDIR2")]
    pub(crate) target: Option<PathBuf>,
    /// Morph: seconds over which the cells' morphs begin, one after the other (default: half
    /// the duration).
    #[arg(long, value_name = "s")]
    pub(crate) morph_spread: Option<f64>,
    /// Morph: seconds one cell's morph takes (default: half the duration).
    #[arg(long, value_name = "s")]
    pub(crate) morph_duration: Option<f64>,
    /// The physics engine's solver substeps a step (more: stiffer piles, slower steps).
    #[arg(long, default_value_t = animate::simulate::SOLVER_ITERATIONS)]
    pub(crate) solver_iterations: usize,
    /// The colliders' rounding radius, a fraction of the cell size: each collider is its
    /// cell shrunk and rounded by it (0: the plain convex hull; larger: fewer, cheaper
    /// contacts and looser piles).
    #[arg(long, value_name = "FRACTION", default_value_t = animate::simulate::MARGIN)]
    pub(crate) collider_margin: f64,
}

/// The JSON line (every effect's, morph's too).
#[derive(Serialize)]
pub(crate) struct SimulateSummary {
    pub(crate) cells: usize,
    pub(crate) steps: usize,
    pub(crate) seconds_per_step: f64,
    pub(crate) released: usize,
    pub(crate) duration: f64,
    pub(crate) dt: f64,
    pub(crate) effect: String,
    pub(crate) out: String,
    /// Persistence: the ghosts spawned.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) ghosts: Option<usize>,
    /// Morph: cells of the source and of the target left out (unequal counts).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) unmatched: Option<usize>,
    /// Morph: seconds matching the cells and building their morphs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) morph_seconds: Option<f64>,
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

/// A tracked sequence read back from its TRACKDIR: the parameters, the glTF, the rebuilt
/// template (checked against `template.csv`) and the acquired poses.
pub(crate) struct Tracked {
    pub(crate) cfg: TrackConfig,
    pub(crate) skinned: Skinned,
    pub(crate) template: TemplateCvt,
    pub(crate) acquired: Acquired,
}

impl Tracked {
    /// Reads `dir` (see the module docs).
    pub(crate) fn load(dir: &Path, log: &Log) -> Result<Tracked, Failure> {
        let meta = read_meta(dir)?;
        let cfg = meta.config();
        let skinned =
            Skinned::from_gltf(&meta.gltf, Some(&meta.animation)).map_err(|e| failure(e.into()))?;
        log.info(&format!(
            "rebuilding the template of {} cells from {}",
            cfg.cells,
            meta.gltf.display()
        ));
        let template = pipeline::build_template(&skinned, &cfg).map_err(failure)?;
        check_template(dir, &template)?;
        let acquired = scene::acquired(&cfg, read_poses(dir, &cfg)?).map_err(failure)?;
        Ok(Tracked {
            cfg,
            skinned,
            template,
            acquired,
        })
    }

    /// Seconds of the tracked frames.
    pub(crate) fn span(&self) -> f64 {
        self.acquired.end() - self.acquired.start()
    }
}

/// Runs `vcvt animate simulate`.
pub(crate) fn simulate(args: &SimulateArgs, log: &Log) -> Result<(), Failure> {
    let up = DVec3::Y;
    let mut options = SimOptions {
        solver_iterations: args.solver_iterations,
        margin: args.collider_margin,
        ..SimOptions::new(args.dt, -up * args.gravity, 1.0)
    };
    options.check().map_err(|e| Failure::Input(e.to_string()))?;
    if args.effect == EffectName::Morph {
        return super::morph::morph(args, log);
    }
    let tracked = Tracked::load(&args.dir, log)?;
    let duration = args.duration.unwrap_or(tracked.span());
    options.ground = Some(scene::ground_height(&tracked.skinned, &tracked.cfg, up));
    let (sc, cell) = scene::scene(&tracked.template, &tracked.acquired);
    options.length_unit = cell_scale(&sc.bodies);
    let effect = effect(args, &tracked, &sc.bodies, &cell, duration)?;
    let ghost_input =
        (args.effect == EffectName::Persistence).then(|| (sc.bodies.clone(), sc.patch.clone()));
    let cells = sc.bodies.len();
    log.info(&format!(
        "simulating {cells} cells for {duration} s at dt {} s",
        args.dt
    ));
    let rec = run(sc, options, effect, duration, args.record_fps)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let ghosts = match ghost_input {
        Some((bodies, patch)) => persistence(args, &tracked, &bodies, &patch, &rec)?,
        None => Vec::new(),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("simulation.glb"));
    let (anim, values) = export::animation(&tracked.template, &cell, &rec, &ghosts);
    write_glb(&out, &anim)?;
    let name = format!("{:?}", args.effect).to_lowercase();
    if let Some(dir) = &args.frames_png {
        let legend = pictures::Legend {
            effect: &name,
            label: "released",
        };
        pictures::write_frames(dir, &legend, &anim, &values)
            .map_err(|e| crate::report::write_failure(dir, &e))?;
    }
    print_json(&SimulateSummary {
        cells,
        steps: rec.steps,
        seconds_per_step: rec.step_times.iter().sum::<f64>() / rec.steps.max(1) as f64,
        released: rec.released_at.iter().filter(|r| r.is_some()).count(),
        duration,
        dt: args.dt,
        effect: name,
        out: out.display().to_string(),
        ghosts: (!ghosts.is_empty()).then_some(ghosts.len()),
        unmatched: None,
        morph_seconds: None,
    })
}

/// The ghosts of time persistence over the recorded frames of `rec`.
fn persistence(
    args: &SimulateArgs,
    tracked: &Tracked,
    bodies: &[CellBody],
    patch: &[usize],
    rec: &Recording,
) -> Result<Vec<Ghost>, Failure> {
    let depth = scene::depths(&tracked.skinned, &tracked.cfg, bodies).map_err(failure)?;
    let duration = rec.poses.len().saturating_sub(1) as f64 / rec.fps;
    let p = Persistence {
        interval: args.interval.unwrap_or(duration / 4.0),
        lifetime: args.lifetime.unwrap_or(duration / 2.0),
        slowdown: args.slowdown.unwrap_or(duration / 4.0),
    };
    ghosts(
        bodies,
        patch,
        &depth,
        &tracked.acquired,
        &p,
        rec.poses.len(),
        rec.fps,
    )
    .map_err(Failure::Input)
}

/// The effect of `args`.
fn effect(
    args: &SimulateArgs,
    tracked: &Tracked,
    bodies: &[CellBody],
    cell: &[usize],
    duration: f64,
) -> Result<Effect, Failure> {
    Ok(match args.effect {
        EffectName::Hold | EffectName::Persistence | EffectName::Morph => Effect::Hold,
        EffectName::Erosion => {
            let depth = scene::depths(&tracked.skinned, &tracked.cfg, bodies).map_err(failure)?;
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
            pendulum: scene::pendulum(bodies, DVec3::Y),
        },
        EffectName::Heat => {
            let adjacency = scene::body_adjacency(&tracked.template, cell);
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

/// Writes `anim` to `path` as a `.glb`.
pub(crate) fn write_glb(path: &Path, anim: &RigidAnimation<'_>) -> Result<(), Failure> {
    write::write_file(path, |f| write::write_animated_glb(f, anim))
        .map_err(|e| Failure::Other(e.to_string()))
}
