//! `cargo xtask reproduce ch6`, part 2 (issue 19, thesis 6.2.6-6.2.7), from
//! `xtask/configs/ch6-sim.ron`: the Fox's `Run` tracked over its whole length
//! (`animate::pipeline`), every template cell a rigid body (`animate::simulate`), and each
//! effect run on it and checked by numbers: the recall alone (the cells follow their tracked
//! poses, none goes through the ground), erosion (outer cells first), rupture (only cells near
//! the pendulum's impact), heat (in order of graph distance from the heated cells, none in the
//! separate cage), time persistence (ghosts that slow down and erode) and the morph of the
//! `Run` into the `Walk` (every cell ends on its target). Every animation is written as a
//! `.glb` under `target/reproduce/ch6-sim/` and checked by the Khronos validator where node
//! has it; one contact sheet per effect goes with the page.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use animate::pipeline::{self, export, pictures, scene, TemplateCvt, TrackConfig};
use animate::simulate::{
    cell_scale, ghosts, match_cells, measure, morph_frames, morph_shapes, run, Acquired, CellBody,
    Effect, Erosion, Heat, MorphSchedule, MorphSide, Pendulum, Persistence, Recording, Scene,
    SimOptions,
};
use animate::skin::Skinned;
use animate::Rigid;
use glam::DVec3;
use mesh_io::write::RigidAnimation;
use serde::Deserialize;

use crate::harness::{median, workspace_root, Result};

/// One tracked sequence of the config.
#[derive(Debug, Deserialize)]
struct SeqCfg {
    path: String,
    animation: String,
    frames: (usize, usize),
    quick_frames: (usize, usize),
}

/// `xtask/configs/ch6-sim.ron`.
#[derive(Debug, Deserialize)]
struct SimConfig {
    source: SeqCfg,
    target: SeqCfg,
    cells: usize,
    patches: usize,
    quick_cells: usize,
    quick_patches: usize,
    gravity: f64,
    dt: f64,
    record_fps: f64,
    hold_seconds: f64,
    follow_after: f64,
    follow_max: f64,
    effect_seconds: f64,
    quick_effect_seconds: f64,
    rupture_threshold: f64,
    rupture_near: f64,
    diffusivity: f64,
    heat_threshold: f64,
    top_fraction: f64,
    cage_fraction: f64,
    advance_speed: f64,
    step_seconds_max: f64,
    morph_seconds_max: f64,
    thesis_step_seconds: f64,
    thesis_morph_seconds: f64,
}

/// A tracked sequence: its skinning, template, tracked poses.
struct Tracked {
    cfg: TrackConfig,
    skinned: Skinned,
    template: TemplateCvt,
    frames: Vec<Vec<Rigid>>,
    acquired: Acquired,
}

/// One row of the effects table.
struct Row {
    effect: &'static str,
    cells: usize,
    steps: usize,
    step_ms: Option<f64>,
    released: usize,
    checks: String,
    verdict: bool,
    validator: String,
    sheet: String,
}

/// Where the `.glb` files go (never into `docs/`: they are large).
fn glb_dir() -> PathBuf {
    workspace_root().join("target/reproduce/ch6-sim")
}

/// Runs part 2 and returns its Markdown section (pictures into `fig_dir`, linked relative to
/// the page's directory).
pub fn sim_section(quick: bool, fig_dir: &Path) -> Result<String> {
    let (_, cfg): (PathBuf, SimConfig) = crate::reproduce::load_config("ch6-sim.ron")?;
    let mut md = String::from(
        "\n## Rigid cells in a physics engine and the effects (thesis 6.2.6-6.2.7, issue 19)\n\n",
    );
    let Some(source) = track(&cfg, &cfg.source, quick)? else {
        let _ = writeln!(md, "Skipped: {} is absent.", cfg.source.path);
        return Ok(md);
    };
    std::fs::create_dir_all(glb_dir())?;
    let mut rows = vec![
        hold_row(&cfg, &source, fig_dir)?,
        erosion_row(&cfg, &source, quick, fig_dir)?,
        rupture_row(&cfg, &source, quick, fig_dir)?,
        heat_row(&cfg, &source, quick, fig_dir)?,
        persistence_row(&cfg, &source, quick, fig_dir)?,
    ];
    let mut morph_seconds = None;
    if let Some(target) = track(&cfg, &cfg.target, quick)? {
        let (row, secs) = morph_row(&cfg, &source, &target, quick, fig_dir)?;
        rows.push(row);
        morph_seconds = Some(secs);
    }
    write_page(&mut md, &cfg, &source, &rows, morph_seconds, quick);
    Ok(md)
}

/// Tracks `seq` (`None`: its glTF is absent).
fn track(cfg: &SimConfig, seq: &SeqCfg, quick: bool) -> Result<Option<Tracked>> {
    let path = workspace_root().join(&seq.path);
    if !path.exists() {
        return Ok(None);
    }
    let skinned = Skinned::from_gltf(&path, Some(&seq.animation))?;
    let tc = TrackConfig {
        frames: if quick { seq.quick_frames } else { seq.frames },
        cells: if quick { cfg.quick_cells } else { cfg.cells },
        patches: if quick {
            cfg.quick_patches
        } else {
            cfg.patches
        },
        ..TrackConfig::default()
    };
    eprintln!("ch6 simulation: tracking {} {:?}", seq.animation, tc.frames);
    let template = pipeline::build_template(&skinned, &tc)?;
    let results = pipeline::track_frames(&skinned, &template, &tc, |_| {})?;
    let frames = scene::poses_of(&results);
    let acquired = scene::acquired(&tc, frames.clone())?;
    Ok(Some(Tracked {
        cfg: tc,
        skinned,
        template,
        frames,
        acquired,
    }))
}

/// The scene's options: gravity along -Y, the ground under the tracked frames, the engine's
/// length unit from the cells.
fn options(cfg: &SimConfig, t: &Tracked, bodies: &[animate::simulate::CellBody]) -> SimOptions {
    SimOptions {
        ground: Some(scene::ground_height(&t.skinned, &t.cfg, DVec3::Y)),
        ..SimOptions::new(cfg.dt, -DVec3::Y * cfg.gravity, cell_scale(bodies))
    }
}

/// Runs `effect` on the source's scene for `seconds`: the recording, the scene's bodies and
/// patches, and its mean cell size h.
fn simulate<'a>(
    cfg: &SimConfig,
    t: &Tracked,
    acquired: &'a Acquired,
    effect: impl FnOnce(&Scene<'_>) -> Result<Effect>,
    seconds: f64,
) -> Result<(Recording, Scene<'a>, f64)> {
    let (sc, _) = scene::scene(&t.template, acquired);
    let h = measure::mean_size(&sc.bodies, 1.0);
    let opts = options(cfg, t, &sc.bodies);
    let effect = effect(&sc)?;
    let keep = Scene {
        bodies: sc.bodies.clone(),
        patch: sc.patch.clone(),
        acquired,
    };
    let rec = run(sc, opts, effect, seconds, cfg.record_fps)?;
    Ok((rec, keep, h))
}

/// The median step in milliseconds.
fn step_ms(rec: &Recording) -> Option<f64> {
    median(&rec.step_times).map(|s| s * 1e3)
}

/// The released cells.
fn released(rec: &Recording) -> usize {
    rec.released_at.iter().filter(|r| r.is_some()).count()
}

/// The recall alone: the cells' mean deviation from their acquired poses after
/// `follow_after`, and the ground.
fn hold_row(cfg: &SimConfig, t: &Tracked, fig_dir: &Path) -> Result<Row> {
    let (rec, sc, h) = simulate(cfg, t, &t.acquired, |_| Ok(Effect::Hold), cfg.hold_seconds)?;
    let dev = measure::follow_deviation(&rec, &sc);
    let late: Vec<f64> = dev
        .iter()
        .enumerate()
        .filter(|(k, _)| *k as f64 / rec.fps >= cfg.follow_after)
        .map(|(_, d)| d / h)
        .collect();
    let mean = late.iter().sum::<f64>() / late.len().max(1) as f64;
    let worst = late.iter().copied().fold(0.0, f64::max);
    let ground = scene::ground_height(&t.skinned, &t.cfg, DVec3::Y);
    let (deepest, through) = measure::below_ground(&rec, &sc.bodies, ground, DVec3::Y);
    let checks = format!(
        "deviation after {} s: mean {mean:.4} h, worst frame {worst:.4} h (target < {} h); \
         deepest vertex {:.3} h under the ground; cells through it: {through}",
        cfg.follow_after,
        cfg.follow_max,
        deepest / h
    );
    let verdict = mean < cfg.follow_max && through == 0;
    finish_row("hold", &t.template, &sc, rec, checks, verdict, fig_dir)
}

/// Erosion: the release times against the depths.
fn erosion_row(cfg: &SimConfig, t: &Tracked, quick: bool, fig_dir: &Path) -> Result<Row> {
    let seconds = effect_seconds(cfg, quick);
    let mut depth = Vec::new();
    let (rec, sc, h) = simulate(
        cfg,
        t,
        &t.acquired,
        |sc| {
            depth = scene::depths(&t.skinned, &t.cfg, &sc.bodies)?;
            let deepest = depth.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
            Ok(Effect::Erosion(Erosion::new(
                &depth,
                0.0,
                0.9 * seconds / deepest,
            )))
        },
        seconds,
    )?;
    let (when, d) = measure::release_order(&rec, &depth);
    let rho = measure::rank_correlation(&when, &d);
    let (first, last) = tenths(&when, &d);
    let wrong = measure::order_violations(&d, &when);
    let ground = scene::ground_height(&t.skinned, &t.cfg, DVec3::Y);
    let (deepest, through) = measure::below_ground(&rec, &sc.bodies, ground, DVec3::Y);
    let checks = format!(
        "deeper cells released earlier than shallower ones: {wrong}; rank correlation of \
         release time and depth {rho:.4} (the steps tie); mean depth of the first / last \
         tenth released {:.2} / {:.2} h; the fallen cells on the ground: deepest vertex \
         {:.3} h under it, cells through it {through}",
        first / h,
        last / h,
        deepest / h
    );
    let verdict = wrong == 0 && first < last && through == 0;
    finish_row("erosion", &t.template, &sc, rec, checks, verdict, fig_dir)
}

/// The mean of `key` over the first and the last tenth of the cells ordered by `when`.
fn tenths(when: &[f64], key: &[f64]) -> (f64, f64) {
    let mut order: Vec<usize> = (0..when.len()).collect();
    order.sort_by(|&a, &b| when[a].total_cmp(&when[b]));
    let k = (order.len() / 10).max(1).min(order.len());
    let mean = |s: &[usize]| s.iter().map(|&i| key[i]).sum::<f64>() / s.len().max(1) as f64;
    (mean(&order[..k]), mean(&order[order.len() - k..]))
}

/// The effects' duration.
fn effect_seconds(cfg: &SimConfig, quick: bool) -> f64 {
    if quick {
        cfg.quick_effect_seconds
    } else {
        cfg.effect_seconds
    }
}

/// Rupture: how far from the ball each released cell was when released.
fn rupture_row(cfg: &SimConfig, t: &Tracked, quick: bool, fig_dir: &Path) -> Result<Row> {
    let mut ball = None;
    let (rec, sc, h) = simulate(
        cfg,
        t,
        &t.acquired,
        |sc| {
            let p = scene::pendulum(&sc.bodies, DVec3::Y);
            ball = Some(p);
            Ok(Effect::Rupture {
                threshold: cfg.rupture_threshold,
                pendulum: p,
            })
        },
        effect_seconds(cfg, quick).max(0.6),
    )?;
    let p = ball.ok_or("rupture: no pendulum")?;
    let gap: Vec<f64> = (0..sc.bodies.len())
        .filter_map(|i| {
            let r = rec.released_at[i]?;
            let k = ((r * rec.fps).round() as usize).min(rec.poses.len() - 1);
            let c = rec.poses[k][i].apply(sc.bodies[i].centroid);
            Some((c.distance(p.centre(r, DVec3::Y)) - p.radius).max(0.0) / h)
        })
        .collect();
    let near = gap.iter().filter(|&&g| g <= cfg.rupture_near).count();
    let farthest = gap.iter().copied().fold(0.0, f64::max);
    let chain = chain_gaps(&rec, &sc.bodies, &p, h);
    let chained = chain.iter().filter(|&&g| g <= cfg.rupture_near).count();
    let checks = format!(
        "released within {} h of the ball's surface: {near} of {}; farthest {farthest:.2} h; \
         within {} h of the ball or of a cell released before: {chained}; farthest {:.2} h",
        cfg.rupture_near,
        gap.len(),
        cfg.rupture_near,
        chain.iter().copied().fold(0.0, f64::max)
    );
    let verdict = !gap.is_empty() && near == gap.len() && gap.len() < sc.bodies.len();
    finish_row("rupture", &t.template, &sc, rec, checks, verdict, fig_dir)
}

/// Per released cell, in units of `h`, at the recorded frame of its release: its centroid's
/// distance to the nearer of the ball's surface and the centroid of a cell released before it
/// (a release the impact reached through a chain of knocked cells has a small one).
fn chain_gaps(rec: &Recording, bodies: &[CellBody], p: &Pendulum, h: f64) -> Vec<f64> {
    let mut order: Vec<(f64, usize)> = (0..bodies.len())
        .filter_map(|i| Some((rec.released_at[i]?, i)))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let frame = |r: f64| ((r * rec.fps).round() as usize).min(rec.poses.len() - 1);
    let centre = |k: usize, i: usize| rec.poses[k][i].apply(bodies[i].centroid);
    order
        .iter()
        .enumerate()
        .map(|(n, &(r, i))| {
            let k = frame(r);
            let c = centre(k, i);
            let ball = (c.distance(p.centre(r, DVec3::Y)) - p.radius).max(0.0);
            let earlier = order[..n]
                .iter()
                .filter(|&&(r2, _)| r2 < r)
                .map(|&(_, j)| c.distance(centre(k, j)))
                .fold(f64::INFINITY, f64::min);
            ball.min(earlier) / h
        })
        .collect()
}

/// Heat: release order against the graph distance from the heated cells; the cage.
fn heat_row(cfg: &SimConfig, t: &Tracked, quick: bool, fig_dir: &Path) -> Result<Row> {
    let (bodies, cell, patch) = scene::template_bodies(&t.template);
    let adjacency = scene::body_adjacency(&t.template, &cell);
    let caged = scene::with_cage(
        &bodies,
        &patch,
        &adjacency,
        &t.cfg,
        &t.frames,
        cfg.cage_fraction,
        DVec3::Y,
    )?;
    let mut initial = scene::top_cells(&bodies, DVec3::Y, cfg.top_fraction);
    initial.resize(caged.bodies.len(), 0.0);
    let hot: Vec<usize> = (0..initial.len()).filter(|&i| initial[i] > 0.0).collect();
    let distance = measure::graph_distance(&caged.adjacency, &hot);
    let clock = Instant::now();
    let heat = Heat::new(&caged.adjacency, &initial, cfg.diffusivity)
        .ok_or("heat: the eigensolver failed")?;
    let eig = clock.elapsed().as_secs_f64();
    let acquired = &caged.acquired;
    let sc = Scene {
        bodies: caged.bodies.clone(),
        patch: caged.patch.clone(),
        acquired,
    };
    let opts = options(cfg, t, &sc.bodies);
    let keep = Scene {
        bodies: caged.bodies[..caged.cage.start].to_vec(),
        patch: caged.patch[..caged.cage.start].to_vec(),
        acquired,
    };
    let effect = Effect::Heat {
        heat,
        threshold: cfg.heat_threshold,
    };
    let rec = run(sc, opts, effect, effect_seconds(cfg, quick), cfg.record_fps)?;
    let key: Vec<f64> = distance
        .iter()
        .map(|d| d.map_or(f64::NAN, |d| d as f64))
        .collect();
    let (when, d) = measure::release_order(&rec, &key);
    let in_cage = caged
        .cage
        .clone()
        .filter(|&i| rec.released_at[i].is_some())
        .count();
    let rho = measure::rank_correlation(&when, &d);
    let first = first_release(&d, &when);
    let sooner = first.windows(2).filter(|w| w[1].1 < w[0].1).count();
    let checks = format!(
        "first release at graph distance 0, 1, ..., {} from the {} heated cells: {} times \
         sooner than at the distance before; rank correlation of release time and distance \
         {rho:.3}; released in the cage ({} cells): {in_cage}; spectral decomposition {eig:.1} s",
        first.last().map_or(0.0, |f| f.0),
        hot.len(),
        sooner,
        caged.cage.len()
    );
    let verdict = in_cage == 0 && sooner == 0 && d.iter().all(|x| x.is_finite());
    // the pictures and the glTF show the Fox, not the cage
    let shown = truncated(rec, caged.cage.start);
    finish_row("heat", &t.template, &keep, shown, checks, verdict, fig_dir)
}

/// Per distinct `key` (increasing), the earliest `when` among its cells.
fn first_release(key: &[f64], when: &[f64]) -> Vec<(f64, f64)> {
    let mut order: Vec<usize> = (0..key.len()).collect();
    order.sort_by(|&a, &b| key[a].total_cmp(&key[b]).then(when[a].total_cmp(&when[b])));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for i in order {
        if out.last().is_none_or(|l| l.0 != key[i]) {
            out.push((key[i], when[i]));
        }
    }
    out
}

/// Persistence: the ghosts slow down and erode from the outside.
fn persistence_row(cfg: &SimConfig, t: &Tracked, quick: bool, fig_dir: &Path) -> Result<Row> {
    let seconds = effect_seconds(cfg, quick);
    // the Fox runs in place: moved forward at `advance_speed`, its slower ghosts fall behind
    let (bodies, _, _) = scene::template_bodies(&t.template);
    let forward = scene::forward(&bodies, DVec3::Y, cfg.top_fraction);
    let moving = scene::advanced(&t.frames, t.cfg.fps, forward * cfg.advance_speed);
    let acquired = scene::acquired(&t.cfg, moving)?;
    let (rec, sc, h) = simulate(cfg, t, &acquired, |_| Ok(Effect::Hold), seconds)?;
    let depth = scene::depths(&t.skinned, &t.cfg, &sc.bodies)?;
    let p = Persistence {
        interval: seconds / 4.0,
        lifetime: seconds / 2.0,
        slowdown: seconds / 4.0,
    };
    let g = ghosts(
        &sc.bodies,
        &sc.patch,
        &depth,
        sc.acquired,
        &p,
        rec.poses.len(),
        rec.fps,
    )?;
    let first = g.first().ok_or("persistence: no ghost")?;
    let speed = |k: usize| {
        let moved: f64 = (0..sc.bodies.len())
            .map(|i| {
                let c = sc.bodies[i].centroid;
                first.poses[k + 1][i]
                    .apply(c)
                    .distance(first.poses[k][i].apply(c))
            })
            .sum();
        moved / sc.bodies.len() as f64 * rec.fps / h
    };
    let born = (first.spawned * rec.fps).round() as usize;
    let end = rec.poses.len() - 2;
    let vanish: Vec<f64> = (0..sc.bodies.len())
        .map(|i| {
            let k = (born..rec.poses.len()).find(|&k| !first.visible[k][i]);
            k.map_or(f64::INFINITY, |k| k as f64 / rec.fps)
        })
        .collect();
    let wrong = measure::order_violations(&depth, &vanish);
    let checks = format!(
        "{} ghosts; the first's mean cell speed {:.2} h/s at its spawn, {:.2} h/s at the end; \
         its deeper cells vanished before shallower ones: {wrong}",
        g.len(),
        speed(born.min(end)),
        speed(end)
    );
    let verdict = speed(end) < speed(born.min(end)) && wrong == 0;
    let (anim, values) = export::animation(&t.template, &template_cells(&t.template), &rec, &g);
    let rec_len = rec.steps;
    let mut row = write_row("persistence", &anim, &values, fig_dir)?;
    row.cells = sc.bodies.len();
    row.steps = rec_len;
    row.step_ms = step_ms(&rec);
    row.checks = checks;
    row.verdict = verdict;
    Ok(row)
}

/// The template cells that have bodies, in body order.
fn template_cells(t: &TemplateCvt) -> Vec<usize> {
    scene::template_bodies(t).1
}

/// The morph of the source into the target: its time, and every cell at its target at the
/// end.
fn morph_row(
    cfg: &SimConfig,
    s: &Tracked,
    t: &Tracked,
    quick: bool,
    fig_dir: &Path,
) -> Result<(Row, f64)> {
    let (sb, _, sp) = scene::template_bodies(&s.template);
    let (tb, _, tp) = scene::template_bodies(&t.template);
    let sd = scene::depths(&s.skinned, &s.cfg, &sb)?;
    let td = scene::depths(&t.skinned, &t.cfg, &tb)?;
    let mut times = Vec::new();
    let mut shapes = Vec::new();
    for _ in 0..if quick { 1 } else { 3 } {
        let clock = Instant::now();
        let pairs = match_cells(&sd, &td);
        shapes = morph_shapes(&sb, &tb, &pairs)?;
        times.push(clock.elapsed().as_secs_f64());
    }
    let secs = median(&times).unwrap_or(0.0);
    let duration = effect_seconds(cfg, quick);
    let schedule = MorphSchedule {
        start: 0.0,
        spread: duration / 2.0,
        duration: duration / 2.0,
    };
    let side = |bodies, patch, acquired| MorphSide {
        bodies,
        patch,
        acquired,
    };
    let (poses, weights) = morph_frames(
        side(&sb, &sp, &s.acquired),
        side(&tb, &tp, &t.acquired),
        &shapes,
        &schedule,
        duration,
        cfg.record_fps,
    );
    let h = measure::mean_size(&sb, 1.0);
    let last = poses.len() - 1;
    let off = shapes
        .iter()
        .zip(&poses[last])
        .map(|(m, p)| {
            let want = t.acquired.target(
                tp[m.target],
                tb[m.target].centroid,
                t.acquired.start() + duration,
            );
            p.trans.distance(want.position) / h
        })
        .fold(0.0, f64::max);
    let done = weights[last].iter().all(|&w| w == 1.0);
    let checks = format!(
        "{} cell pairs (source outer first onto target inner first); morphs built in {:.3} s \
         (median of {}; target <= {} s, thesis {} s); at the end every weight 1: {done}, \
         farthest cell from its target {off:.2e} h",
        shapes.len(),
        secs,
        times.len(),
        cfg.morph_seconds_max,
        cfg.thesis_morph_seconds
    );
    let anim = export::morph_animation(&shapes, poses, weights.clone(), cfg.record_fps);
    let mut row = write_row("morph", &anim, &weights, fig_dir)?;
    row.cells = shapes.len();
    row.checks = checks;
    row.verdict = done && off < 1e-9;
    Ok((row, secs))
}

/// `rec` of its first `n` cells only.
fn truncated(mut rec: Recording, n: usize) -> Recording {
    rec.poses.iter_mut().for_each(|f| f.truncate(n));
    rec.released_at.truncate(n);
    rec
}

/// The row of a simulated effect: its animation written and checked, its contact sheet.
fn finish_row(
    effect: &'static str,
    template: &TemplateCvt,
    sc: &Scene<'_>,
    rec: Recording,
    checks: String,
    verdict: bool,
    fig_dir: &Path,
) -> Result<Row> {
    let cell = template_cells(template);
    let (anim, values) = export::animation(template, &cell, &rec, &[]);
    let mut row = write_row(effect, &anim, &values, fig_dir)?;
    row.cells = rec.released_at.len().max(sc.bodies.len());
    row.steps = rec.steps;
    row.step_ms = step_ms(&rec);
    row.released = released(&rec);
    row.checks = checks;
    row.verdict = verdict;
    Ok(row)
}

/// Writes `anim` as `<effect>.glb`, validates it, draws its contact sheet into `fig_dir`.
fn write_row(
    effect: &'static str,
    anim: &RigidAnimation<'_>,
    values: &[Vec<f64>],
    fig_dir: &Path,
) -> Result<Row> {
    let glb = glb_dir().join(format!("{effect}.glb"));
    mesh_io::write::write_file(&glb, |f| mesh_io::write::write_animated_glb(f, anim))?;
    let validator = validate(&glb);
    let frames = glb_dir().join(format!("{effect}-frames"));
    let legend = pictures::Legend {
        effect,
        label: if effect == "morph" {
            "morphed"
        } else {
            "released"
        },
    };
    let contact = pictures::write_frames(&frames, &legend, anim, values)?;
    let sheet = format!("sim-{effect}.png");
    std::fs::copy(&contact, fig_dir.join(&sheet))?;
    eprintln!("ch6 simulation: {effect} written, validator: {validator}");
    Ok(Row {
        effect,
        cells: 0,
        steps: 0,
        step_ms: None,
        released: 0,
        checks: String::new(),
        verdict: false,
        validator,
        sheet,
    })
}

/// The Khronos validator's verdict on `glb` (its errors and warnings), or why it did not run.
fn validate(glb: &Path) -> String {
    let dir = std::env::var_os("VCVT_GLTF_VALIDATOR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target/node/node_modules"));
    if !dir.join("gltf-validator").is_dir() {
        return format!("not run: no gltf-validator in {}", dir.display());
    }
    let script = "const v = require('gltf-validator'); const fs = require('fs');\
        v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[1])), {maxIssues: 0})\
        .then(r => console.log(r.issues.numErrors + ' errors, ' + r.issues.numWarnings + ' warnings'))\
        .catch(e => { console.error(e); process.exit(1); });";
    match std::process::Command::new("node")
        .env("NODE_PATH", &dir)
        .args(["-e", script])
        .arg(glb)
        .output()
    {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).trim().to_string(),
        Ok(o) => format!("failed: {}", String::from_utf8_lossy(&o.stderr).trim()),
        Err(e) => format!("not run: node: {e}"),
    }
}

/// The section's text: the table, the times beside the thesis's, the contact sheets.
fn write_page(
    md: &mut String,
    cfg: &SimConfig,
    s: &Tracked,
    rows: &[Row],
    morph_seconds: Option<f64>,
    quick: bool,
) {
    let _ = writeln!(
        md,
        "The Fox's `{}` tracked over frames {}-{} ({} cells, {} patches; `--quick`: {}), every \
         template cell a rigid body of `rapier3d-f64` with its exact moments, recalled towards \
         its tracked pose (eq. 6.10, damped form, decision 0017); dt = {:.4} s, gravity {} \
         units/s² (the Fox's centimetres), a ground under the tracked frames. h = (V/N)^(1/3). \
         The `.glb` files are written to `target/reproduce/ch6-sim/` (not kept here: they are \
         large) and checked by the Khronos glTF validator.\n",
        cfg.source.animation,
        s.cfg.frames.0,
        s.cfg.frames.1,
        s.cfg.cells,
        s.cfg.patches,
        quick,
        cfg.dt,
        cfg.gravity
    );
    md.push_str("| effect | cells | steps | ms a step (median) | released | checked by numbers | verdict | validator |\n|---|---:|---:|---:|---:|---|---|---|\n");
    for r in rows {
        let ms = r.step_ms.map_or("-".into(), |m| format!("{m:.1}"));
        let v = if r.verdict { "held" } else { "**not held**" };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {ms} | {} | {} | {v} | {} |",
            r.effect, r.cells, r.steps, r.released, r.checks, r.validator
        );
    }
    let steps: Vec<f64> = rows.iter().filter_map(|r| r.step_ms).collect();
    let worst = steps.iter().copied().fold(0.0, f64::max);
    let _ = writeln!(
        md,
        "\nRun times beside the thesis's (6.2.7.4; ours on this run's machine, the targets are \
         checked by `cargo xtask bench animate`): a simulation step, thesis {} ms (one thread), \
         ours up to {worst:.1} ms (median of the slowest effect; target {} ms); morphing, thesis \
         {} s, ours {} (target {} s).\n",
        cfg.thesis_step_seconds * 1e3,
        cfg.step_seconds_max * 1e3,
        cfg.thesis_morph_seconds,
        morph_seconds.map_or("-".into(), |m| format!("{m:.3} s")),
        cfg.morph_seconds_max
    );
    for r in rows {
        let _ = writeln!(md, "### {}\n\n![](ch6/{})\n", r.effect, r.sheet);
    }
}
