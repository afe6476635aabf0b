//! The outputs of a clip (`vcvt clip`, `vcvt cvt`'s final tessellation): the JSON summary and
//! the files (CSV, VTU, OBJ, PNG).

use crate::progress::Progress;
use crate::report::{write_failure, Failure, Log};
use cvt_render::tessellation as render;
use mesh_io::write::{self as output, CellRow};
use serde::Serialize;
use std::fs::File;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Serialize)]
pub(crate) struct ClipSummary {
    pub(crate) cells: usize,
    pub(crate) boundary_cells: usize,
    pub(crate) volume: f64,
    pub(crate) domain_volume: f64,
    pub(crate) g_mean: Option<f64>,
    pub(crate) seconds: f64,
    pub(crate) dimension: u8,
    pub(crate) empty_cells: usize,
    pub(crate) duplicate_sites: usize,
    pub(crate) g_max: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) exact_tests: Option<usize>,
    pub(crate) threads: usize,
    /// Seconds of the point cloud's reconstruction (`--points`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) reconstruct_seconds: Option<f64>,
}

impl ClipSummary {
    /// The cell counts and statistics of `rows`; the other fields are zero.
    pub(crate) fn of(rows: impl Iterator<Item = CellRow>, dimension: u8) -> ClipSummary {
        let (mut cells, mut boundary_cells, mut empty_cells) = (0, 0, 0);
        let mut volume = regularity::CompensatedSum::ZERO;
        let (mut g_sum, mut g_count, mut g_max) = (0.0, 0usize, f64::NEG_INFINITY);
        for r in rows {
            cells += 1;
            boundary_cells += usize::from(r.boundary);
            volume.add(r.volume);
            // Empty: volume 0 (the library's empty cells have G NaN).
            if r.volume > 0.0 {
                if r.g.is_finite() {
                    g_sum += r.g;
                    g_count += 1;
                    g_max = g_max.max(r.g);
                }
            } else {
                empty_cells += 1;
            }
        }
        ClipSummary {
            cells,
            boundary_cells,
            volume: volume.value(),
            domain_volume: 0.0,
            g_mean: (g_count > 0).then(|| g_sum / g_count as f64),
            seconds: 0.0,
            dimension,
            empty_cells,
            duplicate_sites: 0,
            g_max: (g_count > 0).then_some(g_max),
            exact_tests: None,
            threads: rayon::current_num_threads(),
            reconstruct_seconds: None,
        }
    }
}

/// The output files of `clip` (and of `cvt`'s final tessellation), created before the
/// clipping so that a bad path fails early.
pub(crate) struct ClipOutputs {
    pub(crate) csv: Option<(File, PathBuf)>,
    pub(crate) vtu: Option<(File, PathBuf)>,
    pub(crate) obj: Option<(File, PathBuf)>,
    pub(crate) png: Option<(File, PathBuf)>,
}

impl ClipOutputs {
    /// Creates the files given (per-cell CSV, VTU, OBJ, PNG picture).
    pub(crate) fn create(
        csv: &Option<PathBuf>,
        vtu: &Option<PathBuf>,
        obj: &Option<PathBuf>,
        png: &Option<PathBuf>,
    ) -> Result<ClipOutputs, Failure> {
        let open = |p: &Option<PathBuf>| -> Result<Option<(File, PathBuf)>, Failure> {
            match p {
                Some(path) => File::create(path)
                    .map(|f| Some((f, path.clone())))
                    .map_err(|e| write_failure(path, &e)),
                None => Ok(None),
            }
        };
        Ok(ClipOutputs {
            csv: open(csv)?,
            vtu: open(vtu)?,
            obj: open(obj)?,
            png: open(png)?,
        })
    }

    /// Do the outputs need the cells' boundaries?
    pub(crate) fn need_geometry(&self) -> bool {
        self.vtu.is_some() || self.obj.is_some() || self.png.is_some()
    }

    /// Is there any output at all?
    pub(crate) fn any(&self) -> bool {
        self.csv.is_some() || self.need_geometry()
    }
}

/// Writes one output file with `write`, showing the phase and logging the count it returns.
pub(crate) fn write_output(
    out: Option<(File, PathBuf)>,
    what: &str,
    progress: &Progress,
    log: &Log,
    write: impl FnOnce(File) -> std::io::Result<usize>,
) -> Result<(), Failure> {
    let Some((file, path)) = out else {
        return Ok(());
    };
    progress.phase(format!("writing {}", path.display()));
    let t = Instant::now();
    let n = write(file).map_err(|e| write_failure(&path, &e))?;
    progress.suspend(|| {
        log.info(&format!(
            "wrote {n} {what} to {} in {:.3} s",
            path.display(),
            t.elapsed().as_secs_f64()
        ))
    });
    Ok(())
}

/// Writes the 3D outputs (CSV, VTU, OBJ shrunk by `shrink`, PNG) of clipped cells: the mesh
/// clip's and the implicit clip's (`implicit::clip_write`).
pub(crate) fn write_cells3(
    outputs: ClipOutputs,
    cells: &[voronoi_clip::Cell],
    meshes: &[voronoi_clip::CellMesh],
    shrink: f64,
    progress: &Progress,
    log: &Log,
) -> Result<(), Failure> {
    let ClipOutputs { csv, vtu, obj, png } = outputs;
    write_output(csv, "cells", progress, log, |f| {
        output::write_csv(f, cells.iter().map(CellRow::from)).map(|()| cells.len())
    })?;
    write_output(vtu, "polyhedra", progress, log, |f| {
        output::write_vtu3(f, cells, meshes)
    })?;
    write_output(obj, "cells", progress, log, |f| {
        output::write_obj3(f, cells, meshes, shrink)
    })?;
    write_output(png, "cells in a picture", progress, log, |f| {
        render::png3(f, cells, meshes)
    })
}
