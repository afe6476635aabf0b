//! The mesh input of `--mesh` / `--sdf-mesh` and the safety net on what the mesh clip returns.
//!
//! - [`load_mesh_with`]: load and validate a closed triangle mesh, with the library's checks
//!   (`voronoi_clip::mesh::Checks`: a self-intersecting surface is refused for `--mesh`, with
//!   the route `--sdf-mesh` named in the message; `--sdf-mesh` itself accepts one, its inside
//!   being defined by the winding number).
//! - [`check_cells`]: the regularity numbers of a mesh clip must be sane (no negative or
//!   non-finite volume, no G below the ball's, volumes summing to the mesh's volume); a clip
//!   that fails is refused (bad input, exit 2) rather than written.

use crate::{Failure, Log, Progress};
use std::path::Path;
use std::time::Instant;
use voronoi_clip::mesh::{Checks, MeshError, MeshReport, TriMesh};

/// How far below zero a cell volume may be, relative to the mesh volume (rounding).
const NEGATIVE_VOLUME: f64 = 1e-12;

/// How far the cell volumes' sum may miss the mesh volume, relative to it.
const VOLUME_SUM: f64 = 1e-9;

/// Cells below this fraction of the mesh volume are not held to the ball's G (their second
/// moment is a difference of near-equal terms).
const G_CHECKED_FROM: f64 = 1e-12;

/// Loads and validates a closed triangle mesh with `checks` (an inward mesh is flipped),
/// showing the phase and logging its size and the validation's warnings. Errors name the file
/// and, for a self-intersecting surface, the route `--sdf-mesh FILE` (bad input).
pub(crate) fn load_mesh_with(
    path: &Path,
    checks: Checks,
    progress: &Progress,
    log: &Log,
) -> Result<(TriMesh, MeshReport), Failure> {
    progress.phase(format!("loading {}", path.display()));
    let t_load = Instant::now();
    let (mesh, report) =
        voronoi_clip::mesh::load_validated_with(path, checks).map_err(mesh_failure)?;
    progress.suspend(|| {
        log.info(&format!(
            "read {}: {} vertices, {} triangles, {} component{}, volume {:e} in {:.3} s",
            path.display(),
            mesh.vertices.len(),
            mesh.triangles.len(),
            report.components,
            if report.components == 1 { "" } else { "s" },
            report.volume,
            t_load.elapsed().as_secs_f64()
        ))
    });
    for w in &report.warnings {
        progress.suspend(|| log.warn(&format!("{}: {w}", path.display())));
    }
    Ok((mesh, report))
}

/// A mesh error as a failure (bad input); a self-intersection names the route that accepts it.
fn mesh_failure(e: MeshError) -> Failure {
    match &e {
        MeshError::SelfIntersection { .. } => Failure::Input(format!(
            "{e}; a self-intersecting surface does not bound a volume the exact clip can use: \
             give it as --sdf-mesh FILE instead (inside where its winding number exceeds 1/2)"
        )),
        _ => Failure::Input(e.to_string()),
    }
}

/// Checks the cells of a mesh clip against the mesh volume `volume`: every volume finite and
/// `>= -1e-12 volume`, every G finite and at least the ball's (up to `1e-6` relative; cells
/// above `1e-12 volume`), and the volumes summing to `volume` within `1e-9` relative.
/// `Err` says which cell or which sum is wrong (a clip that breaks these is not a
/// tessellation of the mesh; it must not be written as one).
pub(crate) fn check_cells(cells: &[voronoi_clip::Cell], volume: f64) -> Result<(), String> {
    let g_ball =
        (4.0 * std::f64::consts::PI / 15.0) / (4.0 * std::f64::consts::PI / 3.0).powf(5.0 / 3.0);
    let mut sum = regularity::CompensatedSum::ZERO;
    for c in cells {
        if !c.volume.is_finite() || c.volume < -NEGATIVE_VOLUME * volume {
            return Err(format!(
                "the clip is inconsistent: the cell of site {} has volume {:e} (mesh volume {volume:e})",
                c.site, c.volume
            ));
        }
        if c.volume > G_CHECKED_FROM * volume && (c.g.is_nan() || c.g < g_ball * (1.0 - 1e-6)) {
            return Err(format!(
                "the clip is inconsistent: the cell of site {} has G = {:e}, below the ball's {g_ball:.6} (no solid has less)",
                c.site, c.g
            ));
        }
        sum.add(c.volume);
    }
    let total = sum.value();
    let off = (total - volume).abs();
    if off.is_nan() || off > VOLUME_SUM * volume {
        return Err(format!(
            "the clip is inconsistent: the cell volumes sum to {total:e}, the mesh encloses {volume:e} (relative difference {:.1e}, allowed {VOLUME_SUM:e})",
            off / volume
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DVec3};

    /// A cell of `volume` with the second moment of a cube of that volume (G = 1/12).
    fn cube_cell(site: u32, volume: f64) -> voronoi_clip::Cell {
        let s = volume.cbrt();
        voronoi_clip::Cell {
            site,
            volume,
            centroid: DVec3::ZERO,
            second: DMat3::from_diagonal(DVec3::splat(volume * s * s / 12.0)),
            surface_area: 0.0,
            faces: 6,
            boundary: false,
            g: 1.0 / 12.0,
        }
    }

    #[test]
    fn sane_cells_pass_and_each_kind_of_nonsense_is_named() {
        let cells: Vec<_> = (0..4).map(|i| cube_cell(i, 0.25)).collect();
        assert_eq!(check_cells(&cells, 1.0), Ok(()));
        let mut bad = cells.clone();
        bad[2].volume = -0.25;
        bad[3].volume = 0.75;
        let e = check_cells(&bad, 1.0).unwrap_err();
        assert!(e.contains("cell of site 2 has volume -2.5e-1"), "{e}");
        let mut bad = cells.clone();
        bad[1].g = 0.0647;
        let e = check_cells(&bad, 1.0).unwrap_err();
        assert!(
            e.contains("cell of site 1 has G = 6.47e-2, below the ball's 0.07696"),
            "{e}"
        );
        bad[1].g = f64::NAN;
        assert!(check_cells(&bad, 1.0).unwrap_err().contains("G = NaN"));
        let mut bad = cells;
        bad[0].volume = 0.2;
        let e = check_cells(&bad, 1.0).unwrap_err();
        assert!(
            e.contains("the cell volumes sum to 9.5e-1, the mesh encloses 1e0"),
            "{e}"
        );
        // an empty cell (G NaN) and rounding below zero are fine
        bad[0].volume = 0.25;
        bad.push(voronoi_clip::Cell {
            volume: -1e-17,
            g: f64::NAN,
            ..cube_cell(4, 0.0)
        });
        assert_eq!(check_cells(&bad, 1.0), Ok(()));
    }
}
