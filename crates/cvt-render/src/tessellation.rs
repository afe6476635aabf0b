//! Pictures of clipped Voronoi tessellations coloured by G (`vcvt cvt --png`, the reproduced
//! thesis figures): a small
//! software rasteriser, PNG through [`plot::write_png`].
//!
//! The picture is [`WIDTH`] x [`HEIGHT`] pixels: the tessellation in the upper
//! [`WIDTH`] x [`PICTURE`] square, fitted with a margin, and below it a legend strip (a caption
//! with the counts and the criteria of [`Criteria::of`], and the colour bar of the workspace's
//! colour map [`ColorScale::for_dim`] with a tick at `G_m`). Everything is drawn at
//! [`SUPERSAMPLE`]² samples per pixel and averaged down (antialiasing).
//!
//! - **2D** ([`png2`]): each cell's boundary loops ([`Cell2::loops`]) filled with the colour of
//!   its G, thin dark cell edges, and the polygon's outline drawn thicker.
//! - **3D** ([`png3`]): a cut. The cells whose centroid lies on or below the plane
//!   `z = z_c` (`z_c` the middle of the bounding box of all cells) are drawn from their closed
//!   boundary triangulations ([`CellMesh`]), seen along the fixed oblique direction [`VIEW`]
//!   from above (orthographic), so the upper half is removed and the cells along the cut
//!   show. Hidden surfaces by a z-buffer; back faces culled (the cell boundaries are closed and
//!   outward); flat shading, the colour of the cell's G times a Lambert factor
//!   `AMBIENT + (1 - AMBIENT) max(0, n · l)` for a light from the upper left; dark edges where
//!   two faces of a cell on different supports meet (the Voronoi faces and the surface, not
//!   the triangulation's diagonals).

use crate::colormap::ColorScale;
use crate::histogram as plot;
use crate::RenderError;
use glam::{DVec2, DVec3};
use plotters::backend::RGBPixel;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use regularity::criteria::{Criteria, Dim};
use std::collections::HashMap;
use std::io::{self, Write};
use tessellation::{Cell, Cell2, CellMesh};

/// Width of the picture in pixels.
pub const WIDTH: u32 = 900;
/// Height of the drawing area (above the legend) in pixels.
pub const PICTURE: u32 = 900;
/// Height of the legend strip below the drawing in pixels.
pub const LEGEND: u32 = 100;
/// Height of the picture in pixels.
pub const HEIGHT: u32 = PICTURE + LEGEND;
/// Samples per pixel along each axis.
pub const SUPERSAMPLE: usize = 3;
/// The direction towards the viewer of the 3D cut (unnormalised): from above (`+z`), in front
/// (`-y`) and a little to the right (`+x`), about 40 degrees above the horizon.
pub const VIEW: DVec3 = DVec3::new(0.4, -0.75, 0.7);
/// The share of the colour a face keeps when it faces away from the light.
pub const AMBIENT: f64 = 0.35;

/// Empty background.
const WHITE: [u8; 3] = [255, 255, 255];
/// Cell edges.
const EDGE: [u8; 3] = [30, 30, 30];
/// The polygon's outline.
const OUTLINE: [u8; 3] = [0, 0, 0];
/// Margin around the drawing, as a share of the drawing area.
const MARGIN: f64 = 0.04;

/// An RGB sample buffer with a depth buffer (larger depth = nearer the viewer); also the
/// rasteriser of [`crate::surface`].
pub(crate) struct Canvas {
    w: usize,
    h: usize,
    rgb: Vec<[u8; 3]>,
    depth: Vec<f64>,
}

/// The range of sample indices whose centres `k + 0.5` lie in `[lo, hi]`, clipped to
/// `0..n`; `None` when empty or not finite.
fn sample_range(lo: f64, hi: f64, n: usize) -> Option<(usize, usize)> {
    let a = (lo - 0.5).ceil().max(0.0);
    let b = (hi - 0.5).floor().min(n as f64 - 1.0);
    (a.is_finite() && b.is_finite() && a <= b).then_some((a as usize, b as usize))
}

/// Twice the signed area of `(a, b, p)`: positive when `p` is left of `a -> b` (y up).
fn edge(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    (b - a).perp_dot(p - a)
}

impl Canvas {
    pub(crate) fn new(w: usize, h: usize) -> Canvas {
        Canvas {
            w,
            h,
            rgb: vec![WHITE; w * h],
            depth: vec![f64::NEG_INFINITY; w * h],
        }
    }

    /// Fills the triangle `a b c` (sample coordinates `x, y`, depth `z`) where it is nearer
    /// than what is drawn.
    pub(crate) fn triangle(&mut self, a: DVec3, b: DVec3, c: DVec3, color: [u8; 3]) {
        let (a2, b2, c2) = (a.truncate(), b.truncate(), c.truncate());
        let area = edge(a2, b2, c2);
        let finite = area.is_finite() && [a.z, b.z, c.z].iter().all(|z| z.is_finite());
        if !finite || area == 0.0 {
            return;
        }
        let (lo, hi) = (a2.min(b2).min(c2), a2.max(b2).max(c2));
        let (Some((x0, x1)), Some((y0, y1))) = (
            sample_range(lo.x, hi.x, self.w),
            sample_range(lo.y, hi.y, self.h),
        ) else {
            return;
        };
        for y in y0..=y1 {
            for x in x0..=x1 {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let (l0, l1, l2) = (
                    edge(b2, c2, p) / area,
                    edge(c2, a2, p) / area,
                    edge(a2, b2, p) / area,
                );
                if l0 < 0.0 || l1 < 0.0 || l2 < 0.0 {
                    continue;
                }
                let z = l0 * a.z + l1 * b.z + l2 * c.z;
                let k = y * self.w + x;
                if z > self.depth[k] {
                    self.depth[k] = z;
                    self.rgb[k] = color;
                }
            }
        }
    }

    /// Fills a closed polygon (sample coordinates; even-odd rule), ignoring depth.
    fn polygon(&mut self, pts: &[DVec2], color: [u8; 3]) {
        if pts.len() < 3 || !pts.iter().all(|p| p.is_finite()) {
            return;
        }
        let (lo, hi) = pts
            .iter()
            .fold((pts[0], pts[0]), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let Some((y0, y1)) = sample_range(lo.y, hi.y, self.h) else {
            return;
        };
        let mut xs = Vec::new();
        for y in y0..=y1 {
            let yc = y as f64 + 0.5;
            xs.clear();
            for (i, &p) in pts.iter().enumerate() {
                let q = pts[(i + 1) % pts.len()];
                if (p.y <= yc) != (q.y <= yc) {
                    xs.push(p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y));
                }
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                // sample centres in [pair[0], pair[1])
                if let Some((x0, x1)) = sample_range(pair[0], pair[1] - 1e-9, self.w) {
                    let row = y * self.w;
                    self.rgb[row + x0..=row + x1].fill(color);
                }
            }
        }
    }

    /// Draws the segment `a b` (sample coordinates, depth `z`) with half-width `r` samples;
    /// with `depth_slack = Some(s)` only where it is at most `s` behind what is drawn.
    fn segment(&mut self, a: DVec3, b: DVec3, r: f64, color: [u8; 3], depth_slack: Option<f64>) {
        let (a2, b2) = (a.truncate(), b.truncate());
        if !(a.is_finite() && b.is_finite()) {
            return;
        }
        let (lo, hi) = (a2.min(b2) - r, a2.max(b2) + r);
        let (Some((x0, x1)), Some((y0, y1))) = (
            sample_range(lo.x, hi.x, self.w),
            sample_range(lo.y, hi.y, self.h),
        ) else {
            return;
        };
        let d = b2 - a2;
        let len2 = d.length_squared();
        for y in y0..=y1 {
            for x in x0..=x1 {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 {
                    ((p - a2).dot(d) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if (p - (a2 + t * d)).length_squared() > r * r {
                    continue;
                }
                let k = y * self.w + x;
                if let Some(slack) = depth_slack {
                    if a.z + t * (b.z - a.z) + slack < self.depth[k] {
                        continue;
                    }
                }
                self.rgb[k] = color;
            }
        }
    }

    /// The picture: each pixel the mean of its `s x s` samples, as RGB bytes.
    pub(crate) fn downsample(&self, s: usize) -> Vec<u8> {
        let (w, h) = (self.w / s, self.h / s);
        let mut out = Vec::with_capacity(3 * w * h);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 3];
                for dy in 0..s {
                    for dx in 0..s {
                        let c = self.rgb[(s * y + dy) * self.w + s * x + dx];
                        for i in 0..3 {
                            sum[i] += u32::from(c[i]);
                        }
                    }
                }
                let n = (s * s) as u32;
                out.extend(sum.map(|v| ((v + n / 2) / n) as u8));
            }
        }
        out
    }
}

/// A canvas of the whole picture (drawing and legend strip) at [`SUPERSAMPLE`].
fn picture_canvas() -> Canvas {
    Canvas::new(WIDTH as usize * SUPERSAMPLE, HEIGHT as usize * SUPERSAMPLE)
}

/// Scale and offset that fit the box `[lo, hi]` (screen units, y up) into the drawing area
/// with a margin, centred: screen point `p` goes to the sample `(ox + s p.x, oy - s p.y)`.
fn fit(lo: DVec2, hi: DVec2) -> (f64, DVec2) {
    let (w, h) = (
        (WIDTH as usize * SUPERSAMPLE) as f64,
        (PICTURE as usize * SUPERSAMPLE) as f64,
    );
    let size = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
    let s = ((1.0 - 2.0 * MARGIN) * w / size.x).min((1.0 - 2.0 * MARGIN) * h / size.y);
    let s = if s.is_finite() && s > 0.0 { s } else { 1.0 };
    let mid = 0.5 * (lo + hi);
    (s, DVec2::new(0.5 * w - s * mid.x, 0.5 * h + s * mid.y))
}

/// The caption of the legend: counts and criteria of the cells' G.
fn caption(gs: &[f64], dim: Dim, extra: &str) -> String {
    let empty = gs.iter().filter(|g| !g.is_finite()).count();
    let head = format!("{} cells ({}D, {empty} empty)", gs.len(), dim.m());
    match Criteria::of(gs, dim) {
        Some(c) => format!(
            "{head}{extra}   Gmean {:.5}   Gmedian {:.5}   Gmax {:.5}",
            c.g_mean, c.g_median, c.g_max
        ),
        None => format!("{head}{extra}"),
    }
}

/// Draws the legend strip below the drawing into the picture `rgb` (`WIDTH x HEIGHT` RGB
/// bytes): the caption, and the colour bar from `lo` to `hi` of the dimension's scale with a
/// tick at `G_m`.
fn draw_legend(rgb: &mut [u8], dim: Dim, caption: &str) -> Result<(), RenderError> {
    let scale = ColorScale::for_dim(dim);
    let (bx0, bx1) = (150u32, WIDTH - 150);
    let (by0, by1) = (PICTURE + 54, PICTURE + 72);
    for x in bx0..bx1 {
        let t = (f64::from(x - bx0) + 0.5) / f64::from(bx1 - bx0);
        let c = scale.color(scale.lo + t * (scale.hi - scale.lo));
        for y in by0..by1 {
            let k = 3 * (y * WIDTH + x) as usize;
            rgb[k..k + 3].copy_from_slice(&c);
        }
    }
    plot::register_font()?;
    let gm = dim.g_optimal();
    let x_of = |g: f64| {
        let t = ((g - scale.lo) / (scale.hi - scale.lo)).clamp(0.0, 1.0);
        bx0 as i32 + (t * f64::from(bx1 - bx0)).round() as i32
    };
    let draw = |rgb: &mut [u8]| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(rgb, (WIDTH, HEIGHT))?;
        let root = backend.into_drawing_area();
        let at = |h, v| Pos::new(h, v);
        let text = |size| TextStyle::from((plot::FONT, size));
        root.draw_text(
            caption,
            &text(17).pos(at(HPos::Center, VPos::Top)),
            (WIDTH as i32 / 2, PICTURE as i32 + 8),
        )?;
        let (y0, y1) = (by0 as i32, by1 as i32);
        root.draw(&Rectangle::new(
            [(bx0 as i32 - 1, y0 - 1), (bx1 as i32, y1)],
            BLACK.mix(0.6).stroke_width(1),
        ))?;
        let xg = x_of(gm);
        root.draw(&PathElement::new(
            vec![(xg, y0 - 5), (xg, y1 + 2)],
            BLACK.stroke_width(2),
        ))?;
        let sub = if dim == Dim::Two {
            "\u{2082}"
        } else {
            "\u{2083}"
        };
        root.draw_text(
            &format!("G{sub} = {gm:.5}"),
            &text(15).pos(at(HPos::Left, VPos::Bottom)),
            (xg + 4, y0 - 3),
        )?;
        root.draw_text(
            &format!("\u{2264} {:.4}", scale.lo),
            &text(15).pos(at(HPos::Left, VPos::Top)),
            (bx0 as i32, y1 + 4),
        )?;
        root.draw_text(
            &format!("\u{2265} {:.4}", scale.hi),
            &text(15).pos(at(HPos::Right, VPos::Top)),
            (bx1 as i32, y1 + 4),
        )?;
        root.draw_text(
            "G",
            &text(19).pos(at(HPos::Right, VPos::Center)),
            (bx0 as i32 - 12, (y0 + y1) / 2),
        )?;
        root.present()?;
        Ok(())
    };
    draw(rgb).map_err(|source| RenderError::Draw {
        what: "the legend",
        source,
    })
}

/// The colour of G in dimension `dim`, times `shade`.
fn shaded(scale: &ColorScale, g: f64, shade: f64) -> [u8; 3] {
    scale
        .color(g)
        .map(|c| (f64::from(c) * shade).round().clamp(0.0, 255.0) as u8)
}

/// The picture of 2D cells in `outline` (see the module documentation), as `WIDTH x HEIGHT`
/// RGB bytes, and the number of cells drawn.
pub fn render2(
    cells: &[Cell2],
    outline: &(impl AsRef<[DVec2]> + ?Sized),
) -> Result<(Vec<u8>, usize), RenderError> {
    let dim = Dim::Two;
    let scale = ColorScale::for_dim(dim);
    let v = outline.as_ref();
    let (lo, hi) = v
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let (s, o) = fit(lo, hi);
    let to = |p: DVec2| DVec2::new(o.x + s * p.x, o.y - s * p.y);
    let ss = SUPERSAMPLE as f64;
    let mut canvas = picture_canvas();
    let mut drawn = 0;
    for c in cells {
        let loops: Vec<Vec<DVec2>> = c
            .loops
            .iter()
            .filter(|l| l.len() >= 3)
            .map(|l| l.iter().map(|&p| to(p)).collect())
            .collect();
        drawn += usize::from(!loops.is_empty());
        for l in &loops {
            canvas.polygon(l, scale.color(c.g));
        }
    }
    let flat = |p: DVec2| p.extend(0.0);
    for c in cells {
        for l in c.loops.iter().filter(|l| l.len() >= 3) {
            for (i, &p) in l.iter().enumerate() {
                let q = l[(i + 1) % l.len()];
                canvas.segment(flat(to(p)), flat(to(q)), 0.5 * ss, EDGE, None);
            }
        }
    }
    for (i, &p) in v.iter().enumerate() {
        let q = v[(i + 1) % v.len()];
        canvas.segment(flat(to(p)), flat(to(q)), 1.1 * ss, OUTLINE, None);
    }
    let mut rgb = canvas.downsample(SUPERSAMPLE);
    let gs: Vec<f64> = cells.iter().map(|c| c.g).collect();
    draw_legend(&mut rgb, dim, &caption(&gs, dim, ""))?;
    Ok((rgb, drawn))
}

/// The orthographic view of the 3D cut: screen axes `u` (right), `v` (up), `w` (towards the
/// viewer).
struct View {
    u: DVec3,
    v: DVec3,
    w: DVec3,
}

impl View {
    /// Looking along `-towards` with `z` up on the screen.
    fn new(towards: DVec3) -> View {
        let w = towards.normalize();
        let u = DVec3::Z.cross(w).normalize();
        View {
            u,
            v: w.cross(u),
            w,
        }
    }

    /// `p` in screen coordinates (right, up, depth).
    fn screen(&self, p: DVec3) -> DVec3 {
        DVec3::new(p.dot(self.u), p.dot(self.v), p.dot(self.w))
    }
}

/// The edges of a closed cell boundary where faces on different supports meet (each once,
/// as vertex pairs), with whether each of the two triangles beside it is front-facing.
fn feature_edges(m: &CellMesh, front: &[bool]) -> Vec<(u32, u32)> {
    let mut by_edge: HashMap<(u32, u32), usize> = HashMap::with_capacity(3 * m.triangles.len());
    for (t, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            by_edge.insert((tri[k], tri[(k + 1) % 3]), t);
        }
    }
    let mut out = Vec::new();
    for (t, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            match by_edge.get(&(b, a)) {
                // each interior edge once (from its lower-numbered direction)
                Some(&t2) if a < b => {
                    let differ = m.support.get(t) != m.support.get(t2);
                    if differ && (front[t] || front[t2]) {
                        out.push((a, b));
                    }
                }
                Some(_) => {}
                // an open edge (not in a closed boundary): draw it when its face shows
                None => {
                    if front[t] {
                        out.push((a, b));
                    }
                }
            }
        }
    }
    out
}

/// The picture of the 3D cut of `cells` (see the module documentation), as `WIDTH x HEIGHT`
/// RGB bytes, and the number of cells drawn. `meshes[i]` is the boundary of `cells[i]`.
pub fn render3(cells: &[Cell], meshes: &[CellMesh]) -> Result<(Vec<u8>, usize), RenderError> {
    if cells.len() != meshes.len() {
        return Err(RenderError::Input(format!(
            "{} cells but {} cell meshes",
            cells.len(),
            meshes.len()
        )));
    }
    let dim = Dim::Three;
    let scale = ColorScale::for_dim(dim);
    let finite = |m: &CellMesh| m.vertices.iter().all(|p| p.is_finite());
    // the cut plane: the middle of the bounding box of all cells
    let (mut zlo, mut zhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for m in meshes.iter().filter(|m| finite(m)) {
        for p in &m.vertices {
            zlo = zlo.min(p.z);
            zhi = zhi.max(p.z);
        }
    }
    let zc = 0.5 * (zlo + zhi);
    let kept: Vec<(&Cell, &CellMesh)> = cells
        .iter()
        .zip(meshes)
        .filter(|(c, m)| !m.triangles.is_empty() && finite(m) && c.centroid.z <= zc)
        .collect();
    let view = View::new(VIEW);
    let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
    for (_, m) in &kept {
        for &p in &m.vertices {
            let q = view.screen(p).truncate();
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    let (s, o) = fit(lo, hi);
    let to = |p: DVec3| {
        let q = view.screen(p);
        DVec3::new(o.x + s * q.x, o.y - s * q.y, q.z)
    };
    let light = (-0.45 * view.u + 0.65 * view.v + 0.6 * view.w).normalize();
    let ss = SUPERSAMPLE as f64;
    let r = 0.4 * ss;
    // an edge may lie this far (scene units) behind the faces beside it and still show
    let slack = 3.0 * r / s;
    let mut canvas = picture_canvas();
    let mut edges = Vec::new();
    for (c, m) in &kept {
        let pts: Vec<DVec3> = m.vertices.iter().map(|&p| to(p)).collect();
        let mut front = vec![false; m.triangles.len()];
        for (t, tri) in m.triangles.iter().enumerate() {
            let [a, b, d] = tri.map(|i| m.vertices.get(i as usize).copied());
            let (Some(a), Some(b), Some(d)) = (a, b, d) else {
                continue;
            };
            let n = (b - a).cross(d - a);
            let len = n.length();
            if len.is_nan() || len <= 0.0 || n.dot(view.w) <= 0.0 {
                continue;
            }
            front[t] = true;
            let shade = AMBIENT + (1.0 - AMBIENT) * (n / len).dot(light).max(0.0);
            let [pa, pb, pd] = tri.map(|i| pts[i as usize]);
            canvas.triangle(pa, pb, pd, shaded(&scale, c.g, shade));
        }
        for (a, b) in feature_edges(m, &front) {
            if let (Some(&pa), Some(&pb)) = (pts.get(a as usize), pts.get(b as usize)) {
                edges.push((pa, pb));
            }
        }
    }
    for (a, b) in edges {
        canvas.segment(a, b, r, EDGE, Some(slack));
    }
    let mut rgb = canvas.downsample(SUPERSAMPLE);
    let gs: Vec<f64> = cells.iter().map(|c| c.g).collect();
    let cut = format!(", cut at z = {zc:.4}: {} shown", kept.len());
    draw_legend(&mut rgb, dim, &caption(&gs, dim, &cut))?;
    Ok((rgb, kept.len()))
}

/// Writes `title` in the upper left corner of a rendered picture (`WIDTH x HEIGHT` RGB bytes
/// from [`render2`] or [`render3`]), on a white band so that it stays readable over cells.
pub fn draw_title(rgb: &mut [u8], title: &str) -> Result<(), RenderError> {
    if rgb.len() != (WIDTH * HEIGHT * 3) as usize {
        return Err(RenderError::Input(format!(
            "a picture of {} bytes is not {WIDTH} x {HEIGHT} RGB",
            rgb.len()
        )));
    }
    plot::register_font()?;
    let draw = |rgb: &mut [u8]| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(rgb, (WIDTH, HEIGHT))?;
        let root = backend.into_drawing_area();
        let style = TextStyle::from((plot::FONT, 24)).pos(Pos::new(HPos::Left, VPos::Top));
        let (w, _) = root.estimate_text_size(title, &style)?;
        root.draw(&Rectangle::new(
            [(0, 0), (w as i32 + 20, 36)],
            RGBColor(255, 255, 255).mix(0.85).filled(),
        ))?;
        root.draw_text(title, &style, (10, 6))?;
        root.present()?;
        Ok(())
    };
    draw(rgb).map_err(|source| RenderError::Draw {
        what: "the title",
        source,
    })
}

/// Encodes a rendered picture.
fn write(out: impl Write, picture: Result<(Vec<u8>, usize), RenderError>) -> io::Result<usize> {
    let (rgb, n) = picture.map_err(io::Error::other)?;
    plot::write_png(out, &rgb, WIDTH, HEIGHT)?;
    Ok(n)
}

/// Writes the PNG picture of 2D cells in `outline` ([`render2`]); returns the cells drawn.
pub fn png2(
    out: impl Write,
    cells: &[Cell2],
    outline: &(impl AsRef<[DVec2]> + ?Sized),
) -> io::Result<usize> {
    write(out, render2(cells, outline))
}

/// Writes the PNG picture of the 3D cut of `cells` ([`render3`]); returns the cells drawn.
pub fn png3(out: impl Write, cells: &[Cell], meshes: &[CellMesh]) -> io::Result<usize> {
    write(out, render3(cells, meshes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;
    use tessellation::Support;

    fn pixel(rgb: &[u8], x: u32, y: u32) -> [u8; 3] {
        let k = 3 * (y * WIDTH + x) as usize;
        [rgb[k], rgb[k + 1], rgb[k + 2]]
    }

    #[test]
    fn nearer_triangle_wins_in_either_order() {
        let (red, blue) = ([255, 0, 0], [0, 0, 255]);
        let near = [(0.0, 0.0), (20.0, 0.0), (0.0, 20.0)].map(|(x, y)| DVec3::new(x, y, 1.0));
        let far = [(0.0, 0.0), (20.0, 20.0), (20.0, 0.0)].map(|(x, y)| DVec3::new(x, y, -1.0));
        for near_first in [false, true] {
            let mut c = Canvas::new(20, 20);
            let draws = if near_first {
                [(near, red), (far, blue)]
            } else {
                [(far, blue), (near, red)]
            };
            for ([a, b, d], color) in draws {
                c.triangle(a, b, d, color);
            }
            // sample (2, 1) is in both: the near one wins; (18, 10) only in the far one
            assert_eq!(c.rgb[20 + 2], red, "near first: {near_first}");
            assert_eq!(c.rgb[10 * 20 + 18], blue, "near first: {near_first}");
            assert_eq!(c.rgb[19 * 20 + 1], WHITE, "in neither");
        }
    }

    #[test]
    fn polygon_fill_covers_its_area() {
        let mut c = Canvas::new(100, 100);
        // an L of area 3 * 20^2 = 1200 samples, clockwise on purpose
        let l: Vec<DVec2> = [(10, 10), (10, 50), (30, 50), (30, 30), (50, 30), (50, 10)]
            .iter()
            .map(|&(x, y)| DVec2::new(x as f64, y as f64))
            .collect();
        c.polygon(&l, [1, 2, 3]);
        let n = c.rgb.iter().filter(|p| **p == [1, 2, 3]).count();
        assert_eq!(n, 1200);
        assert_eq!(c.rgb[40 * 100 + 40], WHITE, "the notch stays empty");
        // degenerate and non-finite input draws nothing and does not panic
        c.polygon(&l[..2], [9, 9, 9]);
        c.polygon(&[DVec2::NAN, DVec2::ONE, DVec2::X], [9, 9, 9]);
        c.triangle(DVec3::ZERO, DVec3::X, DVec3::INFINITY, [9, 9, 9]);
        c.segment(DVec3::ZERO, DVec3::NAN, 2.0, [9, 9, 9], None);
        assert!(c.rgb.iter().all(|p| *p != [9, 9, 9]));
    }

    fn square_cell(site: u32, x0: f64, g: f64) -> Cell2 {
        let loops = vec![vec![
            DVec2::new(x0, 0.0),
            DVec2::new(x0 + 1.0, 0.0),
            DVec2::new(x0 + 1.0, 1.0),
            DVec2::new(x0, 1.0),
        ]];
        Cell2 {
            site,
            area: 1.0,
            centroid: DVec2::new(x0 + 0.5, 0.5),
            second: glam::DMat2::ZERO,
            boundary: true,
            g,
            loops,
        }
    }

    #[test]
    fn cells_2d_take_the_colour_of_their_g() {
        let scale = ColorScale::for_dim(Dim::Two);
        let outline = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let (g0, g1) = (0.081, 0.089);
        let cells = [square_cell(0, 0.0, g0), square_cell(1, 1.0, g1)];
        let (rgb, n) = render2(&cells, &outline).unwrap();
        assert_eq!(n, 2);
        assert_eq!(rgb.len(), (3 * WIDTH * HEIGHT) as usize);
        // the 2 x 1 outline fills the width: x in [36, 864], y in [243, 657]
        assert_eq!(pixel(&rgb, 250, 450), scale.color(g0));
        assert_eq!(pixel(&rgb, 650, 450), scale.color(g1));
        assert_eq!(pixel(&rgb, 450, 100), WHITE, "above the polygon");
        // the shared edge (x = 450) and the outline (x = 36) are dark, about 1 and 2 pixels
        let darkest = |xs: std::ops::RangeInclusive<u32>| {
            xs.map(|x| {
                pixel(&rgb, x, 450)
                    .iter()
                    .map(|&v| u32::from(v))
                    .sum::<u32>()
            })
            .min()
            .unwrap()
        };
        assert!(darkest(447..=453) < 250, "{}", darkest(447..=453));
        assert!(darkest(33..=39) < 100, "{}", darkest(33..=39));
        assert!(darkest(440..=446) > 250, "no edge inside the cell");
        // the legend's colour bar runs from blue to red
        let bar = PICTURE + 63;
        let (left, right) = (pixel(&rgb, 151, bar), pixel(&rgb, WIDTH - 152, bar));
        assert!(left[0] == 0 && left[2] == 255, "{left:?}");
        assert!(right[0] == 255 && right[2] == 0, "{right:?}");
    }

    /// The cube `lo + [0, 1]^3` as a closed outward cell mesh, each face on its own support.
    fn cube(lo: DVec3, g: f64, site: u32) -> (Cell, CellMesh) {
        // the box's 12 outward triangles, two per face (regularity owns the construction)
        let box_ = regularity::polytopes::cuboid(lo, lo + DVec3::ONE);
        let (vertices, triangles) = (box_.vertices, box_.triangles);
        let support = (0..12)
            .map(|t| {
                if t < 2 {
                    Support::Surface
                } else {
                    Support::Bisector(t / 2)
                }
            })
            .collect();
        let cell = Cell {
            site,
            volume: 1.0,
            centroid: lo + DVec3::splat(0.5),
            second: DMat3::ZERO,
            surface_area: 0.0,
            faces: 6,
            boundary: false,
            g,
        };
        let mesh = CellMesh {
            vertices,
            triangles,
            support,
        };
        assert!(mesh.check_closed().is_ok());
        (cell, mesh)
    }

    #[test]
    fn cut_3d_shows_the_lower_cells_shaded() {
        let scale = ColorScale::for_dim(Dim::Three);
        // a blue cell below the cut plane z = 1.5, a red one above it, and an empty cell
        let (c0, m0) = cube(DVec3::ZERO, scale.lo - 0.01, 0);
        let (c1, m1) = cube(DVec3::new(0.0, 0.0, 2.0), scale.hi + 0.01, 1);
        let mut empty = c0.clone();
        empty.volume = 0.0;
        empty.g = f64::NAN;
        let cells = [c0, c1, empty];
        let meshes = [m0, m1, CellMesh::default()];
        let (rgb, n) = render3(&cells, &meshes).unwrap();
        assert_eq!(n, 1);
        let drawing = &rgb[..(3 * WIDTH * PICTURE) as usize];
        let px: Vec<[u8; 3]> = drawing
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        let blue = px
            .iter()
            .filter(|p| p[0] == 0 && p[1] == 0 && p[2] > 60)
            .count();
        let red = px
            .iter()
            .filter(|p| p[0] > 60 && p[1] == 0 && p[2] == 0)
            .count();
        assert!(blue > 100_000, "{blue}");
        assert_eq!(red, 0, "the cell above the cut is not drawn");
        // three faces show, with three different Lambert factors
        let mut shades: Vec<u8> = px
            .iter()
            .filter(|p| p[0] == 0 && p[1] == 0 && p[2] > 60)
            .map(|p| p[2])
            .collect();
        shades.sort_unstable();
        shades.dedup();
        let big: Vec<u8> = shades
            .iter()
            .copied()
            .filter(|&v| px.iter().filter(|p| **p == [0, 0, v]).count() > 20_000)
            .collect();
        assert_eq!(big.len(), 3, "{big:?}");
        // and the cube's visible edges are drawn dark (the darkest face is 0.35 x 255 blue)
        let dark = px.iter().filter(|p| p.iter().all(|&v| v < 60)).count();
        assert!(dark > 500, "{dark}");
    }

    #[test]
    fn feature_edges_skip_diagonals_and_hidden_edges() {
        let (_, m) = cube(DVec3::ZERO, 0.08, 0);
        // 12 cube edges, not the 6 face diagonals
        assert_eq!(feature_edges(&m, &[true; 12]).len(), 12);
        // faces 1 (+x), 2 (-y), 5 (+z) in front: the 9 edges beside them
        let front: Vec<bool> = (0..12).map(|t| [1, 2, 5].contains(&(t / 2))).collect();
        assert_eq!(feature_edges(&m, &front).len(), 9);
        assert!(feature_edges(&m, &[false; 12]).is_empty());
    }

    #[test]
    fn mismatched_or_empty_input_is_not_a_panic() {
        let (c, m) = cube(DVec3::ZERO, 0.08, 0);
        assert!(render3(std::slice::from_ref(&c), &[]).is_err());
        assert!(png3(Vec::new(), &[c], &[m, CellMesh::default()]).is_err());
        let (rgb, n) = render3(&[], &[]).unwrap();
        assert_eq!(n, 0);
        assert!(rgb[..(3 * WIDTH * PICTURE) as usize]
            .iter()
            .all(|&v| v == 255));
        let mut bytes = Vec::new();
        let outline = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        assert_eq!(png2(&mut bytes, &[], &outline).unwrap(), 0);
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
}
