//! `cargo xtask reproduce ch6 [--quick] [--only NAME]`: thesis 6.1's Table 6.1 and clipped
//! cells (`--only clip`, [`crate::reproduce_ch6_clip`]), 6.2.6-6.2.7's simulation and effects
//! (`--only sim`, [`crate::reproduce_ch6_sim`]) and 6.2.3-6.2.5 (issue 18) from
//! `xtask/configs/ch6.ron`: each sequence's frames decomposed into their own CVTs, a template
//! tracked through them (`animate::pipeline`), the tracking measured against the truth the
//! skinning knows, written to `docs/results/ch6.md` and `docs/results/ch6/` (`--quick`:
//! `target/reproduce/ch6/`).
//!
//! Per sequence: a table of the per-frame errors and times, a plot of the errors
//! (`<name>-errors.png`), the template's patches (Figure 6.6, `<name>-patches.png`) and one
//! tracked frame beside the true shape (`<name>-tracked.png`, `<name>-truth.png`). The claims:
//! issue 18's quality targets on every frame, and the times beside the thesis's (the speed
//! targets themselves are checked by `cargo xtask bench animate`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use animate::pipeline::{self, FrameResult, TemplateCvt, TrackConfig};
use animate::skin::{BarSpec, Skinned};
use cvt_render::curves::{CurvePlot, Series};
use cvt_render::surface::{render_surface, SurfacePlot, View};
use geometry::surface::{Surface, TriSurface};
use glam::DVec3;
use serde::Deserialize;

use crate::figures;
use crate::harness::{median, workspace_root, Result};

/// Where a sequence comes from.
#[derive(Debug, Deserialize)]
enum Source {
    /// A skinned, animated glTF (path relative to the workspace root).
    Gltf { path: String, animation: String },
    /// `animate::skin::Skinned::procedural_bar`: a bar bending at its middle joint.
    Bar,
}

#[derive(Debug, Deserialize)]
struct Sequence {
    name: String,
    source: Source,
    frames: (usize, usize),
    quick_frames: (usize, usize),
    /// The model's up axis is `y` (glTF): turned to `z` up for the pictures.
    y_up: bool,
    #[serde(default)]
    points_noise: Option<f64>,
    /// Cells and patches of this sequence (default: the config's).
    #[serde(default)]
    cells: Option<usize>,
    #[serde(default)]
    patches: Option<usize>,
}

#[derive(Debug, Deserialize)]
struct Config {
    cells: usize,
    patches: usize,
    window: usize,
    iters: usize,
    template_iters: usize,
    surface_points: usize,
    fps: f64,
    seed: u64,
    quick_cells: usize,
    quick_patches: usize,
    sequences: Vec<Sequence>,
    surface_mean_max: f64,
    surface_max_max: f64,
    decompose_seconds_max: f64,
    track_seconds_max: f64,
    thesis_decompose_seconds: f64,
    thesis_template_seconds: f64,
    thesis_track_seconds: f64,
}

/// One sequence's outcome, for the summary.
struct Outcome {
    name: String,
    frames: usize,
    surface_mean_worst: f64,
    surface_max_worst: f64,
    /// The floor (best rigid fit of each patch to the truth): its worst mean and largest max.
    floor_mean_worst: f64,
    floor_max_worst: f64,
    point_mean: f64,
    decompose: f64,
    track: f64,
    template: f64,
}

/// Runs chapter 6's tracking experiments.
pub fn ch6(quick: bool, only: &[String]) -> Result<()> {
    let (cfg_path, cfg): (PathBuf, Config) = crate::reproduce::load_config("ch6.ron")?;
    let fig_dir = figures::figure_dir("ch6", quick);
    std::fs::create_dir_all(&fig_dir)?;
    let md_dir = fig_dir.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut md = String::new();
    let mut outcomes = Vec::new();
    let mut notes = Vec::new();
    for s in cfg.sequences.iter().filter(|s| selected(only, &s.name)) {
        match load(s)? {
            None => notes.push(format!(
                "{}: skipped, {} is absent",
                s.name,
                source_path(s).display()
            )),
            Some(skinned) => {
                let o = sequence(&cfg, s, &skinned, quick, &fig_dir, &md_dir, &mut md)?;
                outcomes.push(o);
            }
        }
    }
    if selected(only, "clip") {
        md.push_str(&crate::reproduce_ch6_clip::clip_section(quick, &fig_dir)?);
    }
    if selected(only, "sim") {
        md.push_str(&crate::reproduce_ch6_sim::sim_section(quick, &fig_dir)?);
    }
    let page = page(&cfg, &cfg_path, quick, &outcomes, &notes, &md);
    let name = if only.is_empty() {
        "ch6.md".to_string()
    } else {
        format!("ch6-{}.md", only.join("-"))
    };
    std::fs::write(md_dir.join(&name), &page)?;
    print!("{page}");
    println!("written: {}", md_dir.join(name).display());
    Ok(())
}

fn selected(only: &[String], name: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o == name)
}

fn source_path(s: &Sequence) -> PathBuf {
    match &s.source {
        Source::Gltf { path, .. } => workspace_root().join(path),
        Source::Bar => PathBuf::from("(built in)"),
    }
}

/// The sequence, `None` when its file is absent.
fn load(s: &Sequence) -> Result<Option<Skinned>> {
    Ok(match &s.source {
        Source::Gltf { animation, .. } => {
            let path = source_path(s);
            if !path.exists() {
                return Ok(None);
            }
            Some(Skinned::from_gltf(&path, Some(animation))?)
        }
        Source::Bar => Some(Skinned::procedural_bar(BarSpec::default())?),
    })
}

fn config(cfg: &Config, s: &Sequence, quick: bool) -> TrackConfig {
    TrackConfig {
        fps: cfg.fps,
        frames: if quick { s.quick_frames } else { s.frames },
        cells: if quick {
            cfg.quick_cells
        } else {
            s.cells.unwrap_or(cfg.cells)
        },
        patches: if quick {
            cfg.quick_patches
        } else {
            s.patches.unwrap_or(cfg.patches)
        },
        window: cfg.window,
        iters: cfg.iters,
        template_iters: cfg.template_iters,
        points_noise: s.points_noise,
        surface_points: cfg.surface_points,
        seed: cfg.seed,
        threads: 0,
    }
}

/// Tracks one sequence, draws its figures and appends its section.
fn sequence(
    cfg: &Config,
    s: &Sequence,
    skinned: &Skinned,
    quick: bool,
    fig_dir: &Path,
    md_dir: &Path,
    md: &mut String,
) -> Result<Outcome> {
    let tc = config(cfg, s, quick);
    eprintln!("ch6: {} frames {}:{} ...", s.name, tc.frames.0, tc.frames.1);
    let template = pipeline::build_template(skinned, &tc)?;
    let results = pipeline::track_frames(skinned, &template, &tc, |r| {
        eprintln!(
            "ch6: {} frame {}: surface {:.3}/{:.3} h (floor {:.3}/{:.3}), point {:.3} h, {:.2}+{:.2}+{:.2} s",
            s.name,
            r.frame,
            r.surface_error_mean,
            r.surface_error_max,
            r.floor_surface_mean,
            r.floor_surface_max,
            r.point_error_mean,
            r.decompose_seconds,
            r.observe_seconds,
            r.track_seconds
        )
    })?;
    let figs = draw(s, skinned, &template, &results, &tc, fig_dir)?;
    section(s, &tc, &template, &results, &figs, md_dir, md);
    let col = |f: fn(&FrameResult) -> f64| results.iter().map(f).collect::<Vec<f64>>();
    let worst = |v: Vec<f64>| v.into_iter().fold(0.0, f64::max);
    let points = col(|r| r.point_error_mean);
    Ok(Outcome {
        name: s.name.clone(),
        frames: results.len(),
        surface_mean_worst: worst(col(|r| r.surface_error_mean)),
        surface_max_worst: worst(col(|r| r.surface_error_max)),
        floor_mean_worst: worst(col(|r| r.floor_surface_mean)),
        floor_max_worst: worst(col(|r| r.floor_surface_max)),
        point_mean: points.iter().sum::<f64>() / points.len().max(1) as f64,
        decompose: median(&col(|r| r.decompose_seconds)).unwrap_or(f64::NAN),
        track: median(&col(|r| r.track_seconds)).unwrap_or(f64::NAN),
        template: template.seconds,
    })
}

/// The figures' paths.
struct Figures {
    errors: PathBuf,
    patches: PathBuf,
    tracked: PathBuf,
    truth: PathBuf,
    shown_frame: usize,
}

/// `p` with `z` up for the pictures.
fn up(p: DVec3, y_up: bool) -> DVec3 {
    if y_up {
        DVec3::new(p.x, -p.z, p.y)
    } else {
        p
    }
}

/// A well-spread value in `[0, 1)` for patch `k` (neighbouring labels far apart in colour).
fn scramble(k: u32) -> f64 {
    ((k as f64) * 0.618_033_988_749_895).fract()
}

fn surface_png(plot: &SurfacePlot<'_>, png: &Path) -> Result<()> {
    let (rgb, w, h) = render_surface(plot)?;
    cvt_render::save_png(png, &rgb, w, h).map_err(|e| format!("{}: {e}", png.display()))?;
    Ok(())
}

fn draw(
    s: &Sequence,
    skinned: &Skinned,
    template: &TemplateCvt,
    results: &[FrameResult],
    tc: &TrackConfig,
    dir: &Path,
) -> Result<Figures> {
    let f = Figures {
        errors: dir.join(format!("{}-errors.png", s.name)),
        patches: dir.join(format!("{}-patches.png", s.name)),
        tracked: dir.join(format!("{}-tracked.png", s.name)),
        truth: dir.join(format!("{}-truth.png", s.name)),
        shown_frame: results.last().map_or(tc.frames.0, |r| r.frame),
    };
    errors_png(s, results, &f.errors)?;
    let p = &template.pieces;
    let of_cell = &template.patches.of_cell;
    let verts: Vec<DVec3> = p.vertices.iter().map(|&v| up(v, s.y_up)).collect();
    let patch_values: Vec<f64> = p
        .cell
        .iter()
        .map(|&c| scramble(of_cell[c as usize]))
        .collect();
    let title = format!(
        "{}: template (frame {}), {} cells in {} patches",
        s.name,
        tc.frames.0,
        template.cvt.cells.len(),
        tc.patches
    );
    surface_png(
        &SurfacePlot {
            vertices: &verts,
            triangles: &p.triangles,
            values: &patch_values,
            range: (0.0, 1.0),
            label: "patch (colours scrambled)",
            title: &title,
            view: View::default(),
        },
        &f.patches,
    )?;
    if let Some(last) = results.last() {
        tracked_pngs(s, skinned, template, last, tc, &f)?;
    }
    Ok(f)
}

/// The tracked frame coloured by its distance to the true surface, and the true surface.
fn tracked_pngs(
    s: &Sequence,
    skinned: &Skinned,
    template: &TemplateCvt,
    r: &FrameResult,
    tc: &TrackConfig,
    f: &Figures,
) -> Result<()> {
    let p = &template.pieces;
    let moved = pipeline::measure::moved_pieces(p, &template.patches.of_cell, &r.poses);
    let truth = skinned.surface(tc.time(r.frame));
    let true_surface = TriSurface::new(truth.vertices.clone(), truth.triangles.clone())?;
    let mut dist = Vec::with_capacity(p.triangles.len());
    for t in &p.triangles {
        let c = t.iter().map(|&v| moved[v as usize]).sum::<DVec3>() / 3.0;
        dist.push(true_surface.closest(c)?.point.distance(c) / template.h);
    }
    let verts: Vec<DVec3> = moved.iter().map(|&v| up(v, s.y_up)).collect();
    let title = format!("{}: tracked frame {}", s.name, r.frame);
    surface_png(
        &SurfacePlot {
            vertices: &verts,
            triangles: &p.triangles,
            values: &dist,
            range: (0.0, 1.5),
            label: "distance to the true surface (h)",
            title: &title,
            view: View::default(),
        },
        &f.tracked,
    )?;
    let tv: Vec<DVec3> = truth.vertices.iter().map(|&v| up(v, s.y_up)).collect();
    let grey = vec![f64::NAN; truth.triangles.len()];
    let title = format!("{}: true shape, frame {}", s.name, r.frame);
    surface_png(
        &SurfacePlot {
            vertices: &tv,
            triangles: &truth.triangles,
            values: &grey,
            range: (0.0, 1.5),
            label: "",
            title: &title,
            view: View::default(),
        },
        &f.truth,
    )
}

fn errors_png(s: &Sequence, results: &[FrameResult], png: &Path) -> Result<()> {
    let pts = |f: fn(&FrameResult) -> f64| -> Vec<(f64, f64)> {
        results.iter().map(|r| (r.frame as f64, f(r))).collect()
    };
    let (a, b, c, d) = (
        pts(|r| r.surface_error_mean),
        pts(|r| r.surface_error_max),
        pts(|r| r.point_error_mean),
        pts(|r| r.floor_surface_max),
    );
    let title = format!("{}: tracking errors per frame", s.name);
    figures::curves_png(
        &CurvePlot {
            title: &title,
            x_desc: "frame",
            y_desc: "error (h)",
            series: &[
                Series {
                    name: "surface error, mean",
                    points: &a,
                },
                Series {
                    name: "surface error, max",
                    points: &b,
                },
                Series {
                    name: "point error, mean",
                    points: &c,
                },
                Series {
                    name: "floor of rigid patches, max",
                    points: &d,
                },
            ],
            references: &[("target mean 0.25 h", 0.25), ("target max 1.5 h", 1.5)],
            log_y: false,
        },
        png,
    )
}

fn section(
    s: &Sequence,
    tc: &TrackConfig,
    template: &TemplateCvt,
    results: &[FrameResult],
    f: &Figures,
    md_dir: &Path,
    md: &mut String,
) {
    let link = |p: &Path| figures::link(md_dir, p);
    let _ = writeln!(md, "\n## {}\n", s.name);
    let _ = writeln!(
        md,
        "Source: {}; frames {}:{} at {} fps; {} cells (h = {:.4}), {} patches, window {}, \
         {} {} iterations a frame, {} for the template{}; template CVT {:.2} s.\n",
        source_path(s).display(),
        tc.frames.0,
        tc.frames.1,
        tc.fps,
        tc.cells,
        template.h,
        tc.patches,
        tc.window,
        tc.iters,
        // the exact clipper (also of self-intersecting frames, with the winding number) runs
        // L-BFGS; the points route's implicit clipper runs Lloyd (decision 0016)
        if tc.points_noise.is_some() {
            "Lloyd"
        } else {
            "L-BFGS"
        },
        tc.template_iters,
        match tc.points_noise {
            Some(n) => format!("; observed as oriented point clouds with noise {n} h"),
            None => String::new(),
        },
        template.seconds
    );
    let _ = writeln!(
        md,
        "| template patches (Figure 6.6) | tracked frame {} | true shape |\n|---|---|---|\n| ![]({}) | ![]({}) | ![]({}) |\n",
        f.shown_frame,
        link(&f.patches),
        link(&f.tracked),
        link(&f.truth)
    );
    let _ = writeln!(md, "![errors]({})\n", link(&f.errors));
    let _ = writeln!(
        md,
        "| frame | surface error mean (h) | surface error max (h) | floor mean (h) | floor max (h) | point error mean (h) | decompose s | observe s | track s |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in results {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r.frame,
            r.surface_error_mean,
            r.surface_error_max,
            r.floor_surface_mean,
            r.floor_surface_max,
            r.point_error_mean,
            r.decompose_seconds,
            r.observe_seconds,
            r.track_seconds
        );
    }
}

fn held(ok: bool) -> &'static str {
    if ok {
        "held"
    } else {
        "**not held**"
    }
}

/// Held, or not held and whether the floor of rigid patches already misses the target.
fn verdict(value: f64, floor: f64, target: f64) -> String {
    if value <= target {
        held(true).to_string()
    } else if floor > target {
        format!("{} (floor {floor:.3} misses it too)", held(false))
    } else {
        format!("{} (floor {floor:.3} holds it)", held(false))
    }
}

fn page(
    cfg: &Config,
    cfg_path: &Path,
    quick: bool,
    outcomes: &[Outcome],
    notes: &[String],
    sections: &str,
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Thesis chapter 6.2, reproduced: volumetric tracking (issue 18)\n\n\
         Generated by `cargo xtask reproduce ch6{}` from `{}`. Errors in units of the cell \
         size h = (V/N)^(1/3). Surface error: the symmetric distance between the template's \
         boundary pieces moved by their patches and the frame's true surface (blue-noise \
         points of each, exact closest points on the other); point error: the distance of each \
         template cell's tracked centroid to the true position of the same material point. \
         Floor: the surface error of each patch's best rigid motion, fitted in least squares to \
         the true positions of its piece vertices (`animate::pipeline::measure::floor_poses`, an \
         oracle that reads the truth): an estimate of the least error any tracker of these \
         patches can reach. Where a target is not held, the verdict says whether the floor \
         already misses it.\n",
        if quick { " --quick" } else { "" },
        cfg_path
            .strip_prefix(workspace_root())
            .unwrap_or(cfg_path)
            .display()
    );
    let _ = writeln!(
        md,
        "| sequence | frames | worst frame's mean surface error (h) | largest surface error (h) | floor: worst mean / largest max (h) | mean point error (h) | decompose s/frame (median) | track s/frame (median) | template s | mean <= {} h | max <= {} h |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|",
        cfg.surface_mean_max, cfg.surface_max_max
    );
    for o in outcomes {
        let _ =
            writeln!(
            md,
            "| {} | {} | {:.3} | {:.3} | {:.3} / {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {} | {} |",
            o.name,
            o.frames,
            o.surface_mean_worst,
            o.surface_max_worst,
            o.floor_mean_worst,
            o.floor_max_worst,
            o.point_mean,
            o.decompose,
            o.track,
            o.template,
            verdict(o.surface_mean_worst, o.floor_mean_worst, cfg.surface_mean_max),
            verdict(o.surface_max_worst, o.floor_max_worst, cfg.surface_max_max)
        );
    }
    let _ = writeln!(
        md,
        "\nTimes beside the thesis's (6.2.7.4, dual Xeon E5-2665; ours: this run's machine, \
         the bench `cargo xtask bench animate` checks the targets of {} s and {} s): \
         decomposition {} s a frame, template {} s, tracking {} s a frame.\n",
        cfg.decompose_seconds_max,
        cfg.track_seconds_max,
        cfg.thesis_decompose_seconds,
        cfg.thesis_template_seconds,
        cfg.thesis_track_seconds
    );
    for n in notes {
        let _ = writeln!(md, "- {n}");
    }
    md.push_str(sections);
    md
}
