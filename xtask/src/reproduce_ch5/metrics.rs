//! The measures of one surface or tessellation: topology, VQ/SQ, accuracy, G statistics,
//! distances.

use glam::DVec3;
use implicit_clip::{ImplicitClip, Support};
use regularity::surface::{Accuracy, Surface};

use crate::cgal_mesh3;
use crate::ch5_data::Prepared;
use crate::harness::Result;

/// `marching_cubes::Mesh::topology`.
pub(super) fn topology(v: &[DVec3], t: &[[u32; 3]]) -> (bool, i64) {
    let m = marching_cubes::Mesh {
        vertices: v.to_vec(),
        triangles: t.to_vec(),
    };
    let top = m.topology();
    (
        top.is_closed_oriented_manifold(),
        top.euler_characteristic(),
    )
}

/// VQ1-4 means of `tets` and SQ1-4 means of `tris` (`cgal_mesh3::mesh_quality`).
pub(super) fn quality(
    v: &[DVec3],
    tets: &[[u32; 4]],
    tris: &[[u32; 3]],
) -> Result<([f64; 4], [f64; 4])> {
    let q = cgal_mesh3::mesh_quality(v, tets, tris)?;
    Ok((q.vq, q.sq))
}

/// The accuracy of the surface `(v, t)` against `d`'s reference, with the reference's
/// evaluation points sampled once per data set ([`Prepared::reference_points`]).
pub(super) fn acc_of(
    v: &[DVec3],
    t: &[[u32; 3]],
    d: &Prepared,
    samples: usize,
) -> Result<Accuracy> {
    let on_ref = d.reference_points(samples)?;
    let s = regularity::surface::TriSurface::new(v.to_vec(), t.to_vec())?;
    Ok(regularity::surface::accuracy_with_reference_samples(
        &s,
        d.reference.as_ref(),
        on_ref,
        samples,
        0,
    )?)
}

/// The accuracy, or `None` and why (the method's other measures still count).
pub(super) fn acc_or_note(
    a: Result<Accuracy>,
    method: &str,
    d: &Prepared,
) -> (Option<Accuracy>, Option<String>) {
    match a {
        Ok(a) => (Some(a), None),
        Err(e) => {
            let msg = format!("{}, {method}: accuracy not measured: {e}", d.name);
            eprintln!("  {msg}");
            (None, Some(msg))
        }
    }
}

pub(super) fn g_stats(gs: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut max, mut sum, mut n) = (f64::NEG_INFINITY, 0.0, 0usize);
    for g in gs.filter(|g| g.is_finite()) {
        max = max.max(g);
        sum += g;
        n += 1;
    }
    (n > 0).then(|| (max, sum / n as f64))
}

/// The distance of each triangle's centroid to `reference`.
pub(super) fn distances(v: &[DVec3], t: &[[u32; 3]], reference: &dyn Surface) -> Vec<f64> {
    t.iter()
        .map(|&[a, b, c]| {
            let p = (v[a as usize] + v[b as usize] + v[c as usize]) / 3.0;
            reference
                .closest(p)
                .map_or(f64::NAN, |q| (q.point - p).length())
        })
        .collect()
}

/// The G of the cell of each triangle of [`ImplicitClip::boundary_surface`] (which walks the
/// cells' meshes in order, keeping the triangles on `S`).
pub(super) fn cell_g_per_surface_triangle(c: &ImplicitClip) -> Vec<f64> {
    let mut out = Vec::new();
    for (cell, m) in c.cells.iter().zip(&c.meshes) {
        out.extend(
            m.support
                .iter()
                .filter(|s| **s == Support::Surface)
                .map(|_| cell.g),
        );
    }
    out
}
