//! `vcvt animate simulate TRACKDIR --effect morph --target TRACKDIR2` (thesis 6.2.7.3,
//! `animate::simulate::morph`): the cells of one tracked sequence turn, outer cells first, into
//! the inner cells of another while both move; an animated glTF with one morph target a cell.

use super::animate::failure;
use super::simulate::{write_glb, SimulateArgs, SimulateSummary, Tracked};
use crate::report::{print_json, Failure, Log};
use animate::pipeline::export::morph_animation;
use animate::pipeline::pictures::{write_frames, Legend};
use animate::pipeline::scene;
use animate::simulate::{match_cells, morph_frames, morph_shapes, MorphSchedule, MorphSide};
use std::time::Instant;

/// One side's bodies, patches and depths.
struct Side {
    bodies: Vec<animate::simulate::CellBody>,
    patch: Vec<usize>,
    depth: Vec<f64>,
}

impl Side {
    fn of(t: &Tracked) -> Result<Side, Failure> {
        let (bodies, _, patch) = scene::template_bodies(&t.template);
        let depth = scene::depths(&t.skinned, &t.cfg, &bodies).map_err(failure)?;
        Ok(Side {
            bodies,
            patch,
            depth,
        })
    }
}

/// Runs the morph effect.
pub(crate) fn morph(args: &SimulateArgs, log: &Log) -> Result<(), Failure> {
    let Some(target_dir) = &args.target else {
        return Err(Failure::Input(
            "--effect morph needs --target TRACKDIR2 (the sequence to morph into)".into(),
        ));
    };
    let source = Tracked::load(&args.dir, log)?;
    let target = Tracked::load(target_dir, log)?;
    let duration = args.duration.unwrap_or(source.span().min(target.span()));
    let schedule = MorphSchedule {
        start: 0.0,
        spread: args.morph_spread.unwrap_or(duration / 2.0),
        duration: args
            .morph_duration
            .unwrap_or(duration / 2.0)
            .max(f64::MIN_POSITIVE),
    };
    schedule
        .check()
        .map_err(|e| Failure::Input(e.to_string()))?;
    let (s, t) = (Side::of(&source)?, Side::of(&target)?);
    let clock = Instant::now();
    let pairs = match_cells(&s.depth, &t.depth);
    let shapes =
        morph_shapes(&s.bodies, &t.bodies, &pairs).map_err(|e| Failure::Other(e.to_string()))?;
    let morph_seconds = clock.elapsed().as_secs_f64();
    log.info(&format!(
        "{} cell morphs built in {morph_seconds:.3} s",
        shapes.len()
    ));
    let (poses, weights) = morph_frames(
        MorphSide {
            bodies: &s.bodies,
            patch: &s.patch,
            acquired: &source.acquired,
        },
        MorphSide {
            bodies: &t.bodies,
            patch: &t.patch,
            acquired: &target.acquired,
        },
        &shapes,
        &schedule,
        duration,
        args.record_fps,
    );
    let anim = morph_animation(&shapes, poses, weights, args.record_fps);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("morph.glb"));
    write_glb(&out, &anim)?;
    if let Some(dir) = &args.frames_png {
        let legend = Legend {
            effect: "morph",
            label: "morphed",
        };
        let values = anim.weights.clone().unwrap_or_default();
        write_frames(dir, &legend, &anim, &values)
            .map_err(|e| crate::report::write_failure(dir, &e))?;
    }
    print_json(&SimulateSummary {
        cells: shapes.len(),
        steps: 0,
        seconds_per_step: 0.0,
        released: 0,
        duration,
        dt: args.dt,
        effect: "morph".into(),
        out: out.display().to_string(),
        ghosts: None,
        unmatched: Some(s.bodies.len().abs_diff(t.bodies.len())),
        morph_seconds: Some(morph_seconds),
    })
}
