//! `cargo xtask bench animate`: shape animation (issue 18, thesis 6.2.7) timed in-process on
//! the Fox of `../shared/models/animated/Fox.glb`, against the targets on this 2-core
//! machine and the thesis's seconds:
//!
//! - `decompose-frame`: each frame's own CVT as `vcvt animate track` computes it
//!   (`animate::pipeline::decompose_frame`: the exact mesh clipper and L-BFGS, for the posed
//!   Fox frames, which intersect themselves, with the winding number as multiplicity; 5000
//!   cells, 10 iterations, 2 threads): median seconds a frame, target 0.6 s (thesis 6.27 s);
//! - `decompose-template`: the template's CVT (50 iterations, with the cells' meshes);
//! - `track`: tracking the template through the frames (`animate::pipeline` on `Run`, `cells / 25`
//!   patches), seconds a frame of the tracker alone, target 1 s (thesis 45 s):
//!   [`track_seconds_per_frame`].
//!
//! The frames: [`fox_frames`], `animate::skin`'s linear blend skinning of `Run`, evenly spaced,
//! seed = frame index. Skips with a printed note when `../shared` is absent.

use std::path::{Path, PathBuf};

use animate::decompose::{DecomposeOptions, CELLS, FRAME_ITERATIONS, TEMPLATE_ITERATIONS};
use serde::Serialize;

use crate::harness::{self, format_targets, markdown_table, target, QuietWait, Result};

/// Options of `cargo xtask bench animate`.
#[derive(Debug, Clone, clap::Args)]
pub struct AnimateArgs {
    /// 1/5 the cells and 2 frames: checks the harness, not the targets.
    #[arg(long)]
    pub quick: bool,
    /// Frames of the sequence decomposed (the median over frames and runs is reported).
    #[arg(long, default_value_t = 5)]
    pub frames: usize,
    /// Timed runs per frame.
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// Threads (the machine has 2).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Scratch directory for animate.json.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Do not wait for an idle machine before each timing.
    #[arg(long)]
    pub no_wait: bool,
}

/// The decomposition target, seconds a frame.
const DECOMPOSE_TARGET_S: f64 = 0.6;
/// Thesis 6.2.7: decomposition seconds a frame.
const DECOMPOSE_THESIS_S: f64 = 6.27;
/// The tracking target, seconds a frame.
const TRACK_TARGET_S: f64 = 1.0;
/// Thesis 6.2.7: tracking seconds a frame.
const TRACK_THESIS_S: f64 = 45.0;
/// Issue 19's target: a simulation step of 5000 cells with contacts.
const SIMULATE_TARGET_S: f64 = 0.035;
/// Thesis 6.2.7.4: 350 ms a step (one thread).
const SIMULATE_THESIS_S: f64 = 0.35;
/// Issue 19's morphing target (5000 cells), and the thesis's time (6.2.7.4, several threads).
const MORPH_TARGET_S: f64 = 0.25;
const MORPH_THESIS_S: f64 = 2.35;
/// The Fox's animation of the benchmark.
const ANIMATION: &str = "Run";

/// One row's measurement.
#[derive(Debug, Clone, Serialize)]
struct RowOut {
    key: &'static str,
    frames: usize,
    cells: usize,
    iterations: usize,
    /// Median seconds a frame (over frames and runs).
    seconds_per_frame: Option<f64>,
    /// Per frame and run.
    runs_s: Vec<f64>,
    /// Median seconds of the phases: init, optimise, final clip.
    phases_s: [f64; 3],
    /// Median energy evaluations (clips) a frame.
    evaluations: usize,
    target_s: Option<f64>,
    /// The thesis's seconds a frame, where it gives them.
    thesis_s: Option<f64>,
    note: String,
}

/// `n` frames of the Fox's `Run`, evenly spaced over the animation (`animate::skin`, linear
/// blend skinning). They are not validated: posed frames intersect themselves (decision 0014),
/// and `animate::pipeline::decompose_frame` clips them with the winding number, as
/// `vcvt animate track` does.
fn fox_frames(path: &Path, n: usize) -> Result<(Vec<geometry::TriMesh>, String)> {
    let skinned = animate::skin::Skinned::from_gltf(path, Some(ANIMATION))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let d = skinned.duration();
    let frames: Vec<_> = (0..n)
        .map(|k| skinned.surface(d * k as f64 / n as f64))
        .collect();
    let note = format!(
        "`{ANIMATION}` frames at t = k {d:.4} s / {n} ({} triangles, not validated)",
        skinned.rest().triangles.len()
    );
    Ok((frames, note))
}

/// The tracking and simulation rows: `animate::pipeline` on the Fox's `Run` (frames `0..n`,
/// 30 fps; the template frame 0 with `cells` cells and `cells / 25` patches, the thesis's
/// ratio): the median seconds a frame of `Tracker::track` (the frames' own CVTs and
/// observations excluded; those are clipped with the winding number, decision 0016), and the
/// median seconds a step of the erosion effect on the tracked cells (`SIM_SECONDS` simulated
/// at 1/120 s, every cell released by 90 % of it, so that most steps have the released cells
/// falling onto each other and the ground; gravity 981 units/s², the Fox's centimetres).
/// `None`s with the error printed when it fails.
fn track_and_simulate(
    fox: &Path,
    n: usize,
    cells: usize,
    threads: usize,
) -> (Option<f64>, Option<f64>, Option<f64>) {
    type Times = (Vec<f64>, Vec<f64>, Vec<f64>);
    let run = || -> std::result::Result<Times, Box<dyn std::error::Error>> {
        let skinned = animate::skin::Skinned::from_gltf(fox, Some(ANIMATION))?;
        let cfg = animate::pipeline::TrackConfig {
            frames: (0, n.saturating_sub(1)),
            cells,
            patches: (cells / 25).max(1),
            threads,
            ..animate::pipeline::TrackConfig::default()
        };
        let template = animate::pipeline::build_template(&skinned, &cfg)?;
        let frames = animate::pipeline::track_frames(&skinned, &template, &cfg, |r| {
            eprintln!("  track frame {}: {:.3} s", r.frame, r.track_seconds)
        })?;
        let steps = simulate_erosion(&skinned, &cfg, &template, &frames)?;
        let morphs = morph_times(fox, &skinned, &cfg, &template)?;
        Ok((
            frames.iter().map(|r| r.track_seconds).collect(),
            steps,
            morphs,
        ))
    };
    match run() {
        Ok((track, steps, morphs)) => (
            harness::median(&track),
            harness::median(&steps),
            harness::median(&morphs),
        ),
        Err(e) => {
            eprintln!("  track / simulate / morph: {e}");
            (None, None, None)
        }
    }
}

/// A row of one measured median `seconds` (`None`: the pipeline failed) against
/// `(target, thesis)`.
fn timed_row(
    key: &'static str,
    frames: usize,
    cells: usize,
    seconds: Option<f64>,
    (target, thesis): (f64, f64),
    note: &str,
) -> RowOut {
    RowOut {
        key,
        frames,
        cells,
        iterations: 0,
        seconds_per_frame: seconds,
        runs_s: seconds.into_iter().collect(),
        phases_s: [0.0; 3],
        evaluations: 0,
        target_s: Some(target),
        thesis_s: Some(thesis),
        note: if seconds.is_none() {
            "not measured: the pipeline failed (its error is printed above)".into()
        } else {
            note.into()
        },
    }
}

/// Runs of the morph row.
const MORPH_RUNS: usize = 3;

/// The morph of the `Run` template's cells into the `Walk` template's (frame 0 of each, the
/// same cell count): seconds of the matching and every cell's Minkowski morph, per run.
fn morph_times(
    fox: &Path,
    run: &animate::skin::Skinned,
    cfg: &animate::pipeline::TrackConfig,
    template: &animate::pipeline::TemplateCvt,
) -> std::result::Result<Vec<f64>, Box<dyn std::error::Error>> {
    use animate::pipeline::scene;
    use animate::simulate::{match_cells, morph_shapes};
    let walk = animate::skin::Skinned::from_gltf(fox, Some("Walk"))?;
    let walk_template = animate::pipeline::build_template(&walk, cfg)?;
    let (sb, _, _) = scene::template_bodies(template);
    let (tb, _, _) = scene::template_bodies(&walk_template);
    let sd = scene::depths(run, cfg, &sb)?;
    let td = scene::depths(&walk, cfg, &tb)?;
    eprintln!("  morph: {} cells into {} ...", sb.len(), tb.len());
    (0..MORPH_RUNS)
        .map(|_| {
            let clock = std::time::Instant::now();
            let pairs = match_cells(&sd, &td);
            morph_shapes(&sb, &tb, &pairs)?;
            Ok(clock.elapsed().as_secs_f64())
        })
        .collect()
}

/// Simulated seconds of the erosion row.
const SIM_SECONDS: f64 = 1.0;

/// The erosion effect on the tracked template: the seconds of every step.
fn simulate_erosion(
    skinned: &animate::skin::Skinned,
    cfg: &animate::pipeline::TrackConfig,
    template: &animate::pipeline::TemplateCvt,
    frames: &[animate::pipeline::FrameResult],
) -> std::result::Result<Vec<f64>, Box<dyn std::error::Error>> {
    use animate::pipeline::scene;
    use animate::simulate::{cell_scale, run, Effect, Erosion, SimOptions};
    let acquired = scene::acquired(cfg, scene::poses_of(frames))?;
    let (sc, _) = scene::scene(template, &acquired);
    let depth = scene::depths(skinned, cfg, &sc.bodies)?;
    let deepest = depth.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
    let dt = 1.0 / 120.0;
    let up = glam::DVec3::Y;
    let options = SimOptions {
        ground: Some(scene::ground_height(skinned, cfg, up)),
        ..SimOptions::new(dt, -up * 981.0, cell_scale(&sc.bodies))
    };
    let effect = Effect::Erosion(Erosion::new(&depth, 0.0, 0.9 * SIM_SECONDS / deepest));
    eprintln!(
        "  simulate: {} cells, erosion over {SIM_SECONDS} s ...",
        sc.bodies.len()
    );
    let rec = run(sc, options, effect, SIM_SECONDS, 30.0)?;
    eprintln!(
        "  simulate: the engine (medians) {}",
        animate::simulate::EngineTimes::median(&rec.engine_times)
    );
    Ok(rec.step_times)
}

/// The median of `v`, or 0.
fn med(v: &[f64]) -> f64 {
    harness::median(v).unwrap_or(0.0)
}

/// Decomposes every frame `runs` times (seed = frame index): the row.
fn decompose_row(
    key: &'static str,
    frames: &[geometry::TriMesh],
    opts: &DecomposeOptions,
    runs: usize,
    quiet: &QuietWait,
) -> Result<RowOut> {
    let mut all = Vec::new();
    let (mut init, mut optim, mut fin, mut evals) = (Vec::new(), Vec::new(), Vec::new(), vec![]);
    for (f, mesh) in frames.iter().enumerate() {
        for _ in 0..runs {
            quiet.wait(key);
            let o = DecomposeOptions {
                seed: f as u64,
                ..opts.clone()
            };
            let out = animate::pipeline::decompose_frame(mesh, &o)
                .map_err(|e| format!("{key}, frame {f}: {e}"))?;
            all.push(out.seconds);
            init.push(out.times.init);
            optim.push(out.times.optimise);
            fin.push(out.times.final_clip);
            evals.push(out.evaluations as f64);
        }
    }
    Ok(RowOut {
        key,
        frames: frames.len(),
        cells: opts.cells,
        iterations: opts.iterations,
        seconds_per_frame: harness::median(&all),
        runs_s: all,
        phases_s: [med(&init), med(&optim), med(&fin)],
        evaluations: med(&evals) as usize,
        target_s: None,
        thesis_s: None,
        note: String::new(),
    })
}

fn table_row(r: &RowOut) -> Vec<String> {
    let s = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    vec![
        r.key.to_string(),
        r.frames.to_string(),
        r.cells.to_string(),
        r.iterations.to_string(),
        s(r.seconds_per_frame),
        format!(
            "{:.3} / {:.3} / {:.3}",
            r.phases_s[0], r.phases_s[1], r.phases_s[2]
        ),
        r.evaluations.to_string(),
        r.target_s.map_or("—".into(), |t| format!("<= {t} s")),
        r.thesis_s.map_or("—".into(), |t| format!("{t} s")),
        match (r.thesis_s, r.seconds_per_frame) {
            (Some(t), Some(v)) => format!("{:.1}x", t / v),
            _ => "n/a".into(),
        },
        r.note.clone(),
    ]
}

/// Runs the benchmark; prints the table and the targets and writes `OUT/animate.json`.
pub fn animate(args: &AnimateArgs) -> Result<()> {
    if args.runs == 0 || args.frames == 0 {
        return Err("--runs and --frames must be at least 1".into());
    }
    let root = harness::workspace_root();
    let fox = root.join("../shared/models/animated/Fox.glb");
    if !fox.exists() {
        println!(
            "note: skipped bench animate: {} is absent (../shared is not beside the workspace)",
            fox.display()
        );
        return Ok(());
    }
    if cfg!(debug_assertions) {
        return harness::rerun_in_release(&root);
    }
    let (cells, n_frames) = if args.quick {
        (CELLS / 5, args.frames.min(2))
    } else {
        (CELLS, args.frames)
    };
    let (frames, source) = fox_frames(&fox, n_frames)?;
    let quiet = QuietWait::new(&root, !args.no_wait);
    let frame_opts = DecomposeOptions {
        cells,
        iterations: FRAME_ITERATIONS,
        seed: 0,
        threads: args.threads,
        meshes: false,
    };
    eprintln!("decompose-frame: {n_frames} frames, {cells} cells ...");
    let mut frame = decompose_row("decompose-frame", &frames, &frame_opts, args.runs, &quiet)?;
    frame.target_s = Some(DECOMPOSE_TARGET_S);
    frame.thesis_s = Some(DECOMPOSE_THESIS_S);
    frame.note = source;
    let template_opts = DecomposeOptions {
        iterations: TEMPLATE_ITERATIONS,
        meshes: true,
        ..frame_opts.clone()
    };
    eprintln!("decompose-template: {cells} cells, {TEMPLATE_ITERATIONS} iterations ...");
    let mut template = decompose_row(
        "decompose-template",
        &frames[..1],
        &template_opts,
        args.runs,
        &quiet,
    )?;
    template.note = "once per sequence, with the cells' meshes".into();
    eprintln!("track: {n_frames} frames, {cells} cells ...");
    let (track_s, step_s, morph_s) = track_and_simulate(&fox, n_frames, cells, args.threads);
    let track = timed_row(
        "track",
        n_frames,
        cells,
        track_s,
        (TRACK_TARGET_S, TRACK_THESIS_S),
        "",
    );

    let simulate = timed_row(
        "simulate-erosion",
        (SIM_SECONDS * 120.0) as usize,
        cells,
        step_s,
        (SIMULATE_TARGET_S, SIMULATE_THESIS_S),
        "seconds a simulation step (frames: steps), rapier3d-f64",
    );

    let morph = timed_row(
        "morph",
        1,
        cells,
        morph_s,
        (MORPH_TARGET_S, MORPH_THESIS_S),
        "seconds to match the Run template's cells to the Walk's and build every cell's Minkowski morph",
    );

    let rows = [frame, template, track, simulate, morph];
    let targets: Vec<_> = rows
        .iter()
        .filter_map(|r| {
            let t = r.target_s?;
            Some(target(
                format!(
                    "{}: <= {t} s a frame, {} threads (thesis {} s)",
                    r.key,
                    args.threads,
                    r.thesis_s.unwrap_or(f64::NAN)
                ),
                if args.quick {
                    None
                } else {
                    r.seconds_per_frame
                },
                t,
            ))
        })
        .collect();
    let header: Vec<String> = [
        "row",
        "frames",
        "cells",
        "iters",
        "s / frame (median)",
        "init / optimise / final s",
        "clips",
        "target",
        "thesis",
        "vs thesis",
        "note",
    ]
    .map(String::from)
    .to_vec();
    println!(
        "\nshape animation, Fox `{ANIMATION}`, {} thread(s), {} run(s) a frame:\n",
        args.threads, args.runs
    );
    print!(
        "{}",
        markdown_table(&header, &rows.iter().map(table_row).collect::<Vec<_>>())
    );
    print!("{}", format_targets(&targets));
    for b in quiet.take_busy() {
        println!("note: {b}");
    }
    let out = harness::under_root(&root, &args.out);
    std::fs::create_dir_all(&out)?;
    let json = serde_json::json!({ "rows": rows, "targets": targets });
    std::fs::write(
        out.join("animate.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    eprintln!("wrote {}", out.join("animate.json").display());
    Ok(())
}
