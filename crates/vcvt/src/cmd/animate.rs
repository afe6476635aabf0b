//! `vcvt animate track` (thesis 6.2.3-6.2.5, crate `animate`): each frame of a skinned,
//! animated glTF decomposed into its own CVT, a template (frame A's CVT in patches) tracked
//! through them, the result measured against the truth the skinning knows.

use super::parse_count;
use crate::report::{print_json, Failure, Log};
use animate::pipeline::{self, FrameResult, TemplateCvt, TrackConfig};
use animate::skin::Skinned;
use animate::AnimateError;
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mesh_io::write::{self, CellRow, PoseRow};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The animation commands.
#[derive(Subcommand, Debug)]
pub(crate) enum AnimateCommand {
    /// Track a template CVT through the per-frame CVTs of a skinned, animated glTF.
    ///
    /// Frames A to B inclusive (--frames A:B, default: every frame of the animation), frame k
    /// at time k/fps. Writes DIR/template.csv (index,volume,cx,cy,cz,boundary,g,patch),
    /// DIR/poses.csv (frame,patch,qw,qx,qy,qz,tx,ty,tz: template to frame k),
    /// DIR/frames/NNNN.obj (the template's boundary surface moved by its patches at frame k),
    /// DIR/errors.csv (per frame: the errors and times), DIR/track.json (the parameters, for
    /// `vcvt animate simulate`) and prints one JSON line {"frames",
    /// "cells", "patches", "surface_error_mean", "surface_error_max", "point_error_mean",
    /// "decompose_seconds_per_frame", "track_seconds_per_frame", ...}; errors in units of
    /// h = (V/N)^(1/3). Exit status 2 for bad input (no skin or animation, an unknown
    /// animation, an empty frame range, more patches than cells).
    Track(TrackArgs),
    /// Simulate the tracked cells of a TRACKDIR as rigid bodies under one effect.
    ///
    /// Every cell a rigid body (exact mass, centre and inertia; convex-hull collider) pulled
    /// towards its tracked pose by the recall force of eq. 6.10 until the effect releases it;
    /// gravity along -Y and a ground under the shape. Writes an animated glTF 2.0 binary (one
    /// node per cell) and prints one JSON line {"cells", "steps", "seconds_per_step",
    /// "released", ...}. Effects built so far: erosion, heat, rupture, hold (persistence and
    /// morph: not yet).
    Simulate(super::simulate::SimulateArgs),
}

/// `vcvt animate track`'s arguments.
#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  vcvt animate track --gltf ../shared/models/animated/Fox.glb --animation Run --frames 0:9 \\
      --cells 2000 --patches 80 --out run/")]
pub(crate) struct TrackArgs {
    /// A skinned, animated glTF 2.0 (.glb or .gltf).
    #[arg(long, value_name = "F.glb")]
    gltf: PathBuf,
    /// The animation (default: the file's first).
    #[arg(long, value_name = "NAME")]
    animation: Option<String>,
    /// Frames per second: frame k is at time k/fps.
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// The frames A:B (inclusive; default 0 to the animation's last frame).
    #[arg(long, value_name = "A:B", value_parser = parse_frames)]
    frames: Option<(usize, usize)>,
    /// Cells of every CVT.
    #[arg(long, default_value_t = 5000, value_parser = parse_count)]
    cells: usize,
    /// Patches of the template (k-medoids on its cell graph).
    #[arg(long, default_value_t = 200, value_parser = parse_count)]
    patches: usize,
    /// Frames of the mean pose's window (eq. 6.7).
    #[arg(long, default_value_t = 10, value_parser = parse_count)]
    window: usize,
    /// L-BFGS iterations of each frame's CVT.
    #[arg(long, default_value_t = 10, value_parser = parse_count)]
    iters: usize,
    /// L-BFGS iterations of the template's CVT.
    #[arg(long, default_value_t = 50, value_parser = parse_count)]
    template_iters: usize,
    /// Observe each frame as an oriented point cloud of its surface with this Gaussian noise
    /// (standard deviation, in units of h, along the normals), through its implicit surface.
    #[arg(long, value_name = "s")]
    points_noise: Option<f64>,
    /// Surface points of each observation.
    #[arg(long, default_value_t = 5000, value_parser = parse_count)]
    surface_points: usize,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Threads of the clipper (default: all cores).
    #[arg(long)]
    threads: Option<u32>,
    /// Output directory (created).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// `A:B` with `A` and `B` frame numbers.
fn parse_frames(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("'{s}' is not a frame range A:B"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<usize>()
            .map_err(|_| format!("'{t}' in '{s}' is not a frame number"))
    };
    Ok((num(a)?, num(b)?))
}

/// The JSON line.
#[derive(Serialize)]
struct TrackSummary {
    frames: usize,
    cells: usize,
    patches: usize,
    surface_error_mean: f64,
    surface_error_max: f64,
    point_error_mean: f64,
    decompose_seconds_per_frame: f64,
    track_seconds_per_frame: f64,
    observe_seconds_per_frame: f64,
    template_seconds: f64,
    h: f64,
    animation: String,
    first_frame: usize,
    last_frame: usize,
    boundary_cells: usize,
    seed: u64,
}

/// An animation error as a failure: exit 2 for the input's.
pub(super) fn failure(e: AnimateError) -> Failure {
    if e.is_input() {
        Failure::Input(e.to_string())
    } else {
        Failure::Other(e.to_string())
    }
}

/// Runs an `animate` subcommand.
pub(crate) fn animate(cmd: &AnimateCommand, log: &Log) -> Result<(), Failure> {
    match cmd {
        AnimateCommand::Track(args) => track(args, log),
        AnimateCommand::Simulate(args) => super::simulate::simulate(args, log),
    }
}

/// The configuration of `args` for `skinned`.
fn config(args: &TrackArgs, skinned: &Skinned) -> TrackConfig {
    let last = (skinned.duration() * args.fps).floor().max(0.0) as usize;
    TrackConfig {
        fps: args.fps,
        frames: args.frames.unwrap_or((0, last)),
        cells: args.cells,
        patches: args.patches,
        window: args.window,
        iters: args.iters,
        template_iters: args.template_iters,
        points_noise: args.points_noise,
        surface_points: args.surface_points,
        seed: args.seed,
        threads: args.threads.unwrap_or(0) as usize,
    }
}

fn track(args: &TrackArgs, log: &Log) -> Result<(), Failure> {
    let skinned =
        Skinned::from_gltf(&args.gltf, args.animation.as_deref()).map_err(|e| failure(e.into()))?;
    let cfg = config(args, &skinned);
    cfg.check().map_err(failure)?;
    let frames_dir = args.out.join("frames");
    std::fs::create_dir_all(&frames_dir)
        .map_err(|e| crate::report::write_failure(&frames_dir, &e))?;
    log.info(&format!(
        "{}: animation '{}' ({:.3} s), frames {}:{}, template of {} cells",
        args.gltf.display(),
        skinned.animation(),
        skinned.duration(),
        cfg.frames.0,
        cfg.frames.1,
        cfg.cells
    ));
    let template = pipeline::build_template(&skinned, &cfg).map_err(failure)?;
    write_template(&args.out.join("template.csv"), &template)?;
    write_meta(
        &args.out.join("track.json"),
        &args.gltf,
        skinned.animation(),
        &cfg,
    )?;
    let bar = bar(&cfg, log);
    let mut written: Result<(), Failure> = Ok(());
    let results = pipeline::track_frames(&skinned, &template, &cfg, |r| {
        bar.inc(1);
        if written.is_ok() {
            written = write_frame(&frames_dir, &template, r);
        }
        if bar.is_hidden() {
            log.info(&format!(
                "frame {}: surface error {:.3} h mean, {:.3} h max; point error {:.3} h",
                r.frame, r.surface_error_mean, r.surface_error_max, r.point_error_mean
            ));
        }
    })
    .map_err(failure)?;
    bar.finish_and_clear();
    written?;
    write_poses(&args.out.join("poses.csv"), &results)?;
    write_errors(&args.out.join("errors.csv"), &results)?;
    print_json(&summary(&skinned, &cfg, &template, &results))
}

/// The progress bar over the frames (hidden when stderr is no terminal or with --quiet).
fn bar(cfg: &TrackConfig, log: &Log) -> ProgressBar {
    let n = (cfg.frames.1 - cfg.frames.0 + 1) as u64;
    let target = if log.quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(n), target);
    if let Ok(style) =
        ProgressStyle::with_template("vcvt animate track {bar:40} {pos}/{len} frames {elapsed}")
    {
        bar.set_style(style);
    }
    bar
}

fn summary(
    skinned: &Skinned,
    cfg: &TrackConfig,
    template: &TemplateCvt,
    results: &[FrameResult],
) -> TrackSummary {
    let n = results.len().max(1) as f64;
    let mean = |f: fn(&FrameResult) -> f64| results.iter().map(f).sum::<f64>() / n;
    TrackSummary {
        frames: results.len(),
        cells: cfg.cells,
        patches: cfg.patches,
        surface_error_mean: mean(|r| r.surface_error_mean),
        surface_error_max: results
            .iter()
            .map(|r| r.surface_error_max)
            .fold(0.0, f64::max),
        point_error_mean: mean(|r| r.point_error_mean),
        decompose_seconds_per_frame: mean(|r| r.decompose_seconds),
        track_seconds_per_frame: mean(|r| r.track_seconds),
        observe_seconds_per_frame: mean(|r| r.observe_seconds),
        template_seconds: template.seconds,
        h: template.h,
        animation: skinned.animation().to_string(),
        first_frame: cfg.frames.0,
        last_frame: cfg.frames.1,
        boundary_cells: template.cvt.cells.iter().filter(|c| c.boundary).count(),
        seed: cfg.seed,
    }
}

/// `DIR/track.json`: the run's parameters, what `vcvt animate simulate` rebuilds from.
fn write_meta(path: &Path, gltf: &Path, animation: &str, cfg: &TrackConfig) -> Result<(), Failure> {
    let meta = super::simulate::TrackMeta::new(gltf, animation, cfg);
    let text = serde_json::to_string_pretty(&meta)
        .map_err(|e| Failure::Other(format!("cannot encode: {e}")))?;
    std::fs::write(path, text + "\n").map_err(|e| crate::report::write_failure(path, &e))
}

fn write_failure(e: mesh_io::write::WriteError) -> Failure {
    Failure::Other(e.to_string())
}

/// `template.csv`'s rows: each cell's row and patch (also what `vcvt animate simulate`
/// compares its rebuilt template with).
pub(super) fn template_rows(t: &TemplateCvt) -> impl Iterator<Item = (CellRow, u32)> + '_ {
    t.cvt
        .cells
        .iter()
        .zip(&t.patches.of_cell)
        .map(|(c, &p)| (CellRow::from(c), p))
}

fn write_template(path: &Path, t: &TemplateCvt) -> Result<(), Failure> {
    write::write_file(path, |f| write::write_template_csv(f, template_rows(t)))
        .map_err(write_failure)
}

fn write_frame(dir: &Path, t: &TemplateCvt, r: &FrameResult) -> Result<(), Failure> {
    let path = dir.join(format!("{:04}.obj", r.frame));
    let moved = pipeline::measure::moved_pieces(&t.pieces, &t.patches.of_cell, &r.poses);
    let comment = format!(
        "vcvt animate track: frame {}, the template's boundary pieces moved by their patches",
        r.frame
    );
    write::write_file(&path, |f| {
        write::write_obj_mesh(f, &comment, &moved, &t.pieces.triangles)
    })
    .map_err(write_failure)
}

fn write_poses(path: &Path, results: &[FrameResult]) -> Result<(), Failure> {
    let rows = results.iter().flat_map(|r| {
        r.poses.iter().enumerate().map(move |(k, p)| PoseRow {
            frame: r.frame,
            patch: k as u32,
            rot: p.rot,
            trans: p.trans,
        })
    });
    write::write_file(path, |f| write::write_poses_csv(f, rows)).map_err(write_failure)
}

fn write_errors(path: &Path, results: &[FrameResult]) -> Result<(), Failure> {
    use std::io::Write;
    write::write_file(path, |f| {
        let mut w = std::io::BufWriter::new(f);
        writeln!(
            w,
            "frame,surface_error_mean,surface_error_max,point_error_mean,decompose_seconds,observe_seconds,track_seconds"
        )?;
        for r in results {
            writeln!(
                w,
                "{},{},{},{},{},{},{}",
                r.frame,
                write::Num(r.surface_error_mean),
                write::Num(r.surface_error_max),
                write::Num(r.point_error_mean),
                write::Num(r.decompose_seconds),
                write::Num(r.observe_seconds),
                write::Num(r.track_seconds)
            )?;
        }
        w.flush()
    })
    .map_err(write_failure)
}
