//! `vcvt clip`: the clipped Voronoi cells of sites in a mesh, a polygon or an implicit shape.

use super::clip_outputs::{write_cells3, write_output, ClipOutputs, ClipSummary};
use super::sites::{check_sites, SitesFrom};
use super::{load_mesh, load_polygon_logged, one_shape, parse_shrink, with_threads};
use crate::progress::Progress;
use crate::report::{print_json, Failure, Log};
use crate::{implicit, io, memory, mesh_input};
use clap::{ArgGroup, Args};
use cvt_render::tessellation as render;
use glam::{DVec2, DVec3};
use mesh_io::write::{self as output, CellRow};
use std::path::{Path, PathBuf};
use std::time::Instant;
use voronoi_clip::clip2::{Clip2Error, Polygon};
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{ClipError, ClipOptions};

#[derive(Args, Debug)]
#[command(group(ArgGroup::new("shape").required(true).args(["mesh", "polygon", "implicit", "sdf_mesh", "points"])))]
#[command(after_help = "\
Example:
  vcvt sample --mesh fixtures/cube.obj --n 1000 -o sites.xyz
  vcvt clip --mesh fixtures/cube.obj --sites sites.xyz --out cells.csv --vtu cells.vtu
      the clipped Voronoi cells of those sites in the cube: one CSV row per cell (for
      `vcvt regularity cells.csv`) and the cells for ParaView")]
pub(crate) struct ClipArgs {
    /// Closed triangle mesh bounding the volume: .obj, .gltf, .glb, .off or .ply.
    #[arg(long, value_name = "FILE")]
    pub(crate) mesh: Option<PathBuf>,
    /// Simple polygon (2D): one `x y` vertex a line, either orientation; the sites are then
    /// `x y` lines too.
    #[arg(long, value_name = "FILE")]
    pub(crate) polygon: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) shape: implicit::ImplicitArgs,
    /// Sites: one `x y z` point a line (`x y` with --polygon), `#` comments.
    #[arg(long, value_name = "S.xyz")]
    pub(crate) sites: PathBuf,
    /// Per-cell CSV `index,volume,cx,cy,cz,boundary,g`, one row per site in input order.
    #[arg(long = "out", short = 'o', value_name = "cells.csv")]
    pub(crate) out: Option<PathBuf>,
    /// The cells as VTK polyhedra (polygons in 2D), ASCII VTK XML, for ParaView.
    #[arg(long, value_name = "F.vtu")]
    pub(crate) vtu: Option<PathBuf>,
    /// The cells as Wavefront OBJ, one group `cell_<site>` each, shrunk by --shrink.
    #[arg(long, value_name = "F.obj")]
    pub(crate) obj: Option<PathBuf>,
    /// Shrink factor of the OBJ cells towards their centroids, in (0, 1]; 1 = no shrink.
    #[arg(long, value_name = "f", default_value_t = 0.9, requires = "obj", value_parser = parse_shrink)]
    pub(crate) shrink: f64,
    /// Threads (default: all cores; 0 = all cores). The result does not depend on it (bitwise).
    #[arg(long, short = 'j', value_parser = clap::value_parser!(u32).range(0..=4096))]
    pub(crate) threads: Option<u32>,
}

pub(crate) fn clip(args: &ClipArgs, log: &Log) -> Result<(), Failure> {
    // Everything runs in the pool of the requested size (the parallel parse, the clipping).
    let summary = with_threads(args.threads, |threads| {
        let progress = Progress::new(log);
        if let Some(shape) = implicit::load(&args.shape, &progress, log)? {
            progress.phase(format!("reading {}", args.sites.display()));
            let sites = implicit::read_sites(&args.sites)?;
            memory::check("clip", sites.len(), memory::Work::Clip { dim: 3 })?;
            let outputs = ClipOutputs::create(&args.out, &args.vtu, &args.obj, &None)?;
            let opts = shape.options(&args.shape, sites.len(), threads);
            return implicit::clip_write(
                &shape,
                &opts,
                &sites,
                SitesFrom::File(&args.sites),
                outputs,
                args.shrink,
                &progress,
                log,
            );
        }
        match (&args.mesh, &args.polygon) {
            (Some(mesh), None) => {
                implicit::refuse_implicit_options(&args.shape, "--mesh")?;
                clip3(args, mesh, threads, &progress, log)
            }
            (None, Some(polygon)) => {
                implicit::refuse_implicit_options(&args.shape, "--polygon")?;
                clip2(args, polygon, &progress, log)
            }
            // clap's argument group makes this unreachable.
            _ => Err(one_shape()),
        }
    })?;
    print_json(&summary)
}

pub(crate) fn clip3(
    args: &ClipArgs,
    mesh_path: &Path,
    threads: usize,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let (mesh, report) = load_mesh(mesh_path, progress, log)?;
    progress.phase(format!("reading {}", args.sites.display()));
    let sites = io::read_points3(&args.sites).map_err(|e| Failure::Input(e.to_string()))?;
    check_sites(&args.sites, &sites, geom_predicates::check_point3)?;
    memory::check("clip", sites.len(), memory::Work::Clip { dim: 3 })?;
    let outputs = ClipOutputs::create(&args.out, &args.vtu, &args.obj, &None)?;
    let shape = MeshShape {
        path: mesh_path,
        mesh: &mesh,
        volume: report.volume,
    };
    clip3_write(
        &shape,
        &sites,
        SitesFrom::File(&args.sites),
        outputs,
        args.shrink,
        threads,
        progress,
        log,
    )
}

/// The closed mesh of a 3D clip.
pub(crate) struct MeshShape<'a> {
    /// Its file (for messages).
    pub(crate) path: &'a Path,
    /// The validated mesh.
    pub(crate) mesh: &'a TriMesh,
    /// Its volume.
    pub(crate) volume: f64,
}

/// Clips the Voronoi cells of `sites` to a mesh and writes `outputs` (OBJ cells shrunk by
/// `shrink`): the common part of `vcvt clip` and of `vcvt cvt`'s final tessellation.
pub(crate) fn clip3_write(
    shape: &MeshShape<'_>,
    sites: &[DVec3],
    from: SitesFrom<'_>,
    outputs: ClipOutputs,
    shrink: f64,
    threads: usize,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let info = |msg: String| progress.suspend(|| log.info(&msg));
    let opts = ClipOptions {
        threads,
        meshes: outputs.need_geometry(),
        winding: false,
    };
    progress.phase(format!("clipping {} cells", sites.len()));
    let t0 = Instant::now();
    let clipped = voronoi_clip::clip(shape.mesh, sites, &opts).map_err(|e| {
        let msg = e.to_string();
        match e {
            ClipError::InvalidSite { index, message } => from.site(index, &message),
            ClipError::NoSites => from.all(&msg),
            ClipError::InvalidMesh { .. } | ClipError::NotClosed { .. } => {
                Failure::Input(format!("{}: {msg}", shape.path.display()))
            }
        }
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    mesh_input::check_cells(&clipped.cells, shape.volume)
        .map_err(|m| Failure::Input(format!("{}: {m}", shape.path.display())))?;
    let mut summary = ClipSummary::of(clipped.cells.iter().map(CellRow::from), 3);
    summary.domain_volume = shape.volume;
    summary.seconds = seconds;
    summary.duplicate_sites = clipped.stats.duplicate_sites;
    summary.exact_tests = Some(clipped.stats.exact_tests);
    info(format!(
        "{} cells ({} on the boundary, {} empty) in {seconds:.3} s on {} threads",
        summary.cells, summary.boundary_cells, summary.empty_cells, summary.threads
    ));
    write_cells3(
        outputs,
        &clipped.cells,
        &clipped.meshes,
        shrink,
        progress,
        log,
    )?;
    Ok(summary)
}

/// Sites equal to an earlier one (`-0.0 == 0.0`).
pub(crate) fn duplicates2(sites: &[DVec2]) -> usize {
    let mut keys: Vec<(u64, u64)> = sites
        .iter()
        .map(|p| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits()))
        .collect();
    keys.sort_unstable();
    keys.windows(2).filter(|w| w[0] == w[1]).count()
}

pub(crate) fn clip2(
    args: &ClipArgs,
    polygon_path: &Path,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let polygon = load_polygon_logged(polygon_path, progress, log)?;
    progress.phase(format!("reading {}", args.sites.display()));
    let sites = io::read_points2(&args.sites).map_err(|e| Failure::Input(e.to_string()))?;
    check_sites(&args.sites, &sites, geom_predicates::check_point2)?;
    memory::check("clip", sites.len(), memory::Work::Clip { dim: 2 })?;
    let outputs = ClipOutputs::create(&args.out, &args.vtu, &args.obj, &None)?;
    clip2_write(
        polygon_path,
        &polygon,
        &sites,
        SitesFrom::File(&args.sites),
        outputs,
        args.shrink,
        progress,
        log,
    )
}

/// Clips the Voronoi cells of `sites` to a polygon (read from `polygon_path`) and writes
/// `outputs` (OBJ cells shrunk by `shrink`): the common part of `vcvt clip --polygon` and of
/// `vcvt cvt --polygon`'s final tessellation.
pub(crate) fn clip2_write(
    polygon_path: &Path,
    polygon: &Polygon,
    sites: &[DVec2],
    from: SitesFrom<'_>,
    outputs: ClipOutputs,
    shrink: f64,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let info = |msg: String| progress.suspend(|| log.info(&msg));
    progress.phase(format!("clipping {} cells", sites.len()));
    let t0 = Instant::now();
    let cells = voronoi_clip::clip2::clip_voronoi_2d(polygon, sites).map_err(|e| match e {
        Clip2Error::BadSite {
            index,
            axis,
            problem,
        } => from.site(
            index,
            &format!("{} {problem}", ["x", "y"].get(axis).copied().unwrap_or("a")),
        ),
        Clip2Error::Internal { .. } => Failure::Other(e.to_string()),
        Clip2Error::BadParameter { .. } => from.all(&e.to_string()),
        e => Failure::Input(format!("{}: {e}", polygon_path.display())),
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    let mut summary = ClipSummary::of(cells.iter().map(CellRow::from), 2);
    summary.domain_volume = polygon.area();
    summary.seconds = seconds;
    summary.duplicate_sites = duplicates2(sites);
    info(format!(
        "{} cells ({} on the boundary, {} empty) in {seconds:.3} s on {} threads",
        summary.cells, summary.boundary_cells, summary.empty_cells, summary.threads
    ));
    let ClipOutputs { csv, vtu, obj, png } = outputs;
    let cells = &cells;
    write_output(csv, "cells", progress, log, |f| {
        output::write_csv(f, cells.iter().map(CellRow::from)).map(|()| cells.len())
    })?;
    write_output(vtu, "polygons", progress, log, |f| {
        output::write_vtu2(f, cells)
    })?;
    write_output(obj, "cells", progress, log, |f| {
        output::write_obj2(f, cells, shrink)
    })?;
    write_output(png, "cells in a picture", progress, log, |f| {
        render::png2(f, cells, polygon)
    })?;
    Ok(summary)
}
