//! `vcvt animate simulate --frames-png DIR`: flat-shaded pictures of the simulated cells
//! (`cvt-render`, no GPU), every picture framed alike, and a contact sheet.

use crate::report::Failure;
use animate::pipeline::TemplateCvt;
use animate::simulate::Recording;
use cvt_render::sheet::{contact_sheet, Picture};
use cvt_render::surface::{render_surface_framed, SurfacePlot, View};
use glam::DVec3;
use std::path::Path;

/// Pictures drawn at most, and in the contact sheet.
const PICTURES: usize = 24;
const SHEET: usize = 8;

/// glTF's `y` up to the renderer's `z` up.
fn up(p: DVec3) -> DVec3 {
    DVec3::new(p.x, -p.z, p.y)
}

/// `count` recorded frames evenly spaced over `n` (the first and the last among them).
fn spaced(n: usize, count: usize) -> Vec<usize> {
    if n <= count {
        return (0..n).collect();
    }
    (0..count).map(|k| k * (n - 1) / (count - 1)).collect()
}

/// Every cell of recorded frame `k` moved by its pose, as one triangle soup with one value
/// per triangle (1 released by then, 0 held).
fn soup(
    t: &TemplateCvt,
    cell: &[usize],
    rec: &Recording,
    k: usize,
) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<f64>) {
    let time = k as f64 / rec.fps;
    let (mut v, mut tri, mut val) = (Vec::new(), Vec::new(), Vec::new());
    for (b, &c) in cell.iter().enumerate() {
        let pose = rec.poses[k][b];
        let mesh = &t.cvt.meshes[c];
        let base = v.len() as u32;
        v.extend(mesh.vertices.iter().map(|&p| up(pose.apply(p))));
        let released = rec.released_at[b].is_some_and(|r| r <= time);
        for tr in &mesh.triangles {
            tri.push(tr.map(|i| base + i));
            val.push(if released { 1.0 } else { 0.0 });
        }
    }
    (v, tri, val)
}

/// Draws the pictures and the contact sheet of `rec` into `dir`.
pub(crate) fn write_frames(
    dir: &Path,
    effect: &str,
    t: &TemplateCvt,
    cell: &[usize],
    rec: &Recording,
) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| crate::report::write_failure(dir, &e))?;
    let frames = spaced(rec.poses.len(), PICTURES);
    let soups: Vec<_> = frames.iter().map(|&k| soup(t, cell, rec, k)).collect();
    let (lo, hi) = soups.iter().flat_map(|s| s.0.iter()).fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let mut pictures: Vec<Picture> = Vec::new();
    for (&k, (v, tri, val)) in frames.iter().zip(&soups) {
        let title = format!("{effect}: t = {:.2} s", k as f64 / rec.fps);
        let plot = SurfacePlot {
            vertices: v,
            triangles: tri,
            values: val,
            range: (0.0, 1.0),
            label: "released",
            title: &title,
            view: View::default(),
        };
        let (rgb, w, h) = render_surface_framed(&plot, Some((lo, hi)))
            .map_err(|e| Failure::Other(e.to_string()))?;
        let path = dir.join(format!("{k:04}.png"));
        cvt_render::save_png(&path, &rgb, w, h)
            .map_err(|e| crate::report::write_failure(&path, &e))?;
        pictures.push((rgb, w, h));
    }
    let picks: Vec<Picture> = spaced(pictures.len(), SHEET)
        .into_iter()
        .map(|i| pictures[i].clone())
        .collect();
    let (rgb, w, h) = contact_sheet(&picks, 4, 2).map_err(|e| Failure::Other(e.to_string()))?;
    let path = dir.join("contact.png");
    cvt_render::save_png(&path, &rgb, w, h).map_err(|e| crate::report::write_failure(&path, &e))
}
