//! Flat-shaded pictures of an animation as it is written to the glTF (`cvt-render`, no GPU;
//! `vcvt animate simulate --frames-png DIR`, `cargo xtask reproduce ch6`): its visible nodes
//! at their poses and morph weights, every picture framed alike, coloured by one value a node
//! and frame; and a contact sheet.

use cvt_render::sheet::{contact_sheet, Picture};
use cvt_render::surface::{render_surface_framed, SurfacePlot, View};
use glam::DVec3;
use mesh_io::write::RigidAnimation;
use std::io;
use std::path::{Path, PathBuf};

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

/// Every visible node of key `k` at its pose (and morph weight), as one triangle soup with
/// `values[k][node]` on each of its triangles.
fn soup(
    anim: &RigidAnimation<'_>,
    values: &[Vec<f64>],
    k: usize,
) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<f64>) {
    let (mut v, mut tri, mut val) = (Vec::new(), Vec::new(), Vec::new());
    for (i, node) in anim.nodes.iter().enumerate() {
        if anim.visible.as_ref().is_some_and(|vis| !vis[k][i]) {
            continue;
        }
        let (rot, trans) = anim.poses[k][i];
        let w = anim.weights.as_ref().map_or(0.0, |w| w[k][i]);
        let end = node.morph.unwrap_or(node.vertices);
        let base = v.len() as u32;
        v.extend(
            node.vertices
                .iter()
                .zip(end)
                .map(|(&p, &q)| up(rot * p.lerp(q, w) + trans)),
        );
        for tr in node.triangles {
            tri.push(tr.map(|i| base + i));
            val.push(values[k][i]);
        }
    }
    (v, tri, val)
}

/// What the pictures show: the title's effect and the colour's meaning.
#[derive(Copy, Clone, Debug)]
pub struct Legend<'a> {
    /// The effect's name.
    pub effect: &'a str,
    /// What the colour's value (0 to 1) means.
    pub label: &'a str,
}

/// Draws the pictures (`NNNN.png`, at most 24) and the contact sheet (`contact.png`, 8 of
/// them) of `anim` into `dir`, each node of key `k` coloured by `values[k][node]` in [0, 1];
/// the contact sheet's path.
pub fn write_frames(
    dir: &Path,
    legend: &Legend<'_>,
    anim: &RigidAnimation<'_>,
    values: &[Vec<f64>],
) -> io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let frames = spaced(anim.poses.len(), PICTURES);
    let soups: Vec<_> = frames.iter().map(|&k| soup(anim, values, k)).collect();
    let (lo, hi) = soups.iter().flat_map(|s| s.0.iter()).fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let mut pictures: Vec<Picture> = Vec::new();
    for (&k, (v, tri, val)) in frames.iter().zip(&soups) {
        let title = format!("{}: t = {:.2} s", legend.effect, anim.times[k]);
        let plot = SurfacePlot {
            vertices: v,
            triangles: tri,
            values: val,
            range: (0.0, 1.0),
            label: legend.label,
            title: &title,
            view: View::default(),
        };
        let (rgb, w, h) = render_surface_framed(&plot, Some((lo, hi))).map_err(io::Error::other)?;
        cvt_render::save_png(&dir.join(format!("{k:04}.png")), &rgb, w, h)?;
        pictures.push((rgb, w, h));
    }
    let picks: Vec<Picture> = spaced(pictures.len(), SHEET)
        .into_iter()
        .map(|i| pictures[i].clone())
        .collect();
    let (rgb, w, h) = contact_sheet(&picks, 4, 2).map_err(io::Error::other)?;
    let path = dir.join("contact.png");
    cvt_render::save_png(&path, &rgb, w, h)?;
    Ok(path)
}
