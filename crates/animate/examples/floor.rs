//! The floor of tracking by rigid patches and by rigid cells (decision 0015): a template of
//! frame `T0` of a glTF animation, and for each frame `K` the surface error of each patch's
//! (and each cell's) least-squares rigid fit to the truth.
//!
//! `cargo run --release -p animate --example floor -- FILE.glb ANIMATION T0 K...`

use animate::pipeline::{build_template, measure, TrackConfig};
use animate::skin::Skinned;
use geometry::surface::{Surface, TriSurface};
use std::path::Path;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        return Err("usage: floor FILE.glb ANIMATION T0 K...".into());
    }
    let skinned = Skinned::from_gltf(Path::new(&args[0]), Some(&args[1]))?;
    let t0: usize = args[2].parse()?;
    let ks = args[3..]
        .iter()
        .map(|s| s.parse::<usize>())
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let last = ks.iter().copied().fold(t0, usize::max);
    let cfg = TrackConfig {
        frames: (t0, last),
        ..TrackConfig::default()
    };
    let template = build_template(&skinned, &cfg)?;
    let pieces = &template.pieces;
    let material = skinned.carry(cfg.time(t0), &pieces.vertices);
    let cells = template.cvt.cells.len();
    let each_cell: Vec<u32> = (0..cells as u32).collect();
    for k in ks {
        let truth = material.at(&skinned, cfg.time(k));
        let mesh = skinned.surface(cfg.time(k));
        let surface = TriSurface::new(mesh.vertices.clone(), mesh.triangles.clone())?;
        let inside = geometry::mesh::Inside::new(&mesh);
        let eps = 1e-3 * template.h;
        let points: Vec<_> = surface
            .sample(cfg.surface_points, cfg.seed)?
            .into_iter()
            .filter(|s| inside.bounds(s.point, s.normal, eps))
            .collect();
        let groups = [
            ("patch", &template.patches.of_cell, cfg.patches),
            ("cell", &each_cell, cells),
        ];
        for (name, of_cell, count) in groups {
            let poses = measure::floor_poses(pieces, of_cell, count, &truth);
            let moved = measure::moved_pieces(pieces, of_cell, &poses);
            let tracked = TriSurface::new(moved, pieces.triangles.clone())?;
            let gap = measure::surface_distance(
                &tracked,
                &surface,
                &points,
                cfg.surface_points,
                cfg.seed,
            )?;
            println!(
                "{} template {t0} frame {k}: per-{name} floor, surface mean {:.3} h, max {:.3} h",
                args[1],
                gap.mean / template.h,
                gap.max / template.h
            );
        }
    }
    Ok(())
}
