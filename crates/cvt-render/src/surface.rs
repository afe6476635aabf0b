//! A closed triangle surface coloured by one value per triangle, as a PNG picture: thesis
//! Figure 5.5 (the distance of the surface to the implicit form, blue low to red high) and
//! Figure 5.6 (the G of the cell each surface triangle belongs to, with the range
//! `crate::colormap::ColorScale::for_dim(Dim::Three)`).
//!
//! The picture is [`WIDTH`] x [`HEIGHT`] pixels: a title band on top (the title and a line with
//! the triangle count and the values' extent), the surface on the left, fitted with a margin
//! from the bounding box of its projected vertices, and on the right a vertical colour bar
//! with its label and ticks at the range's ends and middle (`≤` / `≥` when values fall
//! outside it and are clamped).
//!
//! The surface is seen orthographically from the direction of a [`View`] (azimuth and
//! elevation in degrees), hidden surfaces removed by a z-buffer, at
//! [`SUPERSAMPLE`]² samples per pixel averaged down (antialiasing). Each triangle is drawn
//! flat in the colour of its value through the workspace's map
//! [`colormap`]`((value - lo) / (hi - lo))` (blue at `lo`, through cyan, green and yellow, to
//! red at `hi`; clamped), non-finite values in grey, times a Lambert factor
//! `AMBIENT + (1 - AMBIENT) max(0, n · l)` for a light from the upper left of the viewer. Both
//! sides of a triangle are lit alike (`n` turned towards the viewer), so the orientation of the
//! triangles does not matter and nothing is culled. A million triangles take well under a
//! second in a release build.

use crate::colormap::colormap;
use crate::histogram::{register_font, FONT};
use crate::tessellation::{Canvas, SUPERSAMPLE};
use crate::RenderError;
use glam::{DVec2, DVec3};
use plotters::backend::RGBPixel;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// Width of the picture in pixels.
pub const WIDTH: u32 = 900;
/// Height of the picture in pixels.
pub const HEIGHT: u32 = 700;
/// Height of the title band on top of the picture in pixels.
pub const TITLE_BAND: u32 = 64;
/// Width of the drawing of the surface (left of the colour bar) in pixels.
pub const DRAWING_WIDTH: u32 = 730;
/// The share of its colour a triangle keeps when it faces away from the light.
pub const AMBIENT: f64 = 0.4;
/// The colour of a triangle whose value is not finite (before shading).
pub const NO_VALUE: [u8; 3] = [150, 150, 150];

/// Margin around the drawing, as a share of the drawing area.
const MARGIN: f64 = 0.05;
/// The colour bar: columns `BAR_X0..BAR_X1`, rows `BAR_Y0..BAR_Y1` (`hi` on top).
const BAR_X0: u32 = 772;
const BAR_X1: u32 = 794;
const BAR_Y0: u32 = 130;
const BAR_Y1: u32 = 630;

/// The direction the surface is seen from, orthographically, with `z` up on the screen.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct View {
    /// Degrees about `z`, counter-clockwise seen from above: 0 looks from `-y` (in front, `x`
    /// to the right), 90 from `+x`, 180 from `+y`.
    pub azimuth: f64,
    /// Degrees above the `xy` plane, in `[-90, 90]`: 0 level, 90 straight down from `+z`.
    pub elevation: f64,
}

impl Default for View {
    /// A three-quarter view: from in front and to the right (azimuth 35), 25 degrees above.
    fn default() -> View {
        View {
            azimuth: 35.0,
            elevation: 25.0,
        }
    }
}

/// The screen axes of a [`View`]: `u` right, `v` up, `w` towards the viewer (orthonormal).
struct Camera {
    u: DVec3,
    v: DVec3,
    w: DVec3,
}

impl Camera {
    fn new(view: &View) -> Result<Camera, RenderError> {
        let ok =
            view.azimuth.is_finite() && view.elevation.is_finite() && view.elevation.abs() <= 90.0;
        if !ok {
            return Err(RenderError::Input(format!(
                "bad view: azimuth {} and elevation {} degrees (the elevation in [-90, 90])",
                view.azimuth, view.elevation
            )));
        }
        let (a, e) = (view.azimuth.to_radians(), view.elevation.to_radians());
        let w = DVec3::new(a.sin() * e.cos(), -a.cos() * e.cos(), e.sin());
        // Z x w, normalised, without the pole's 0 / 0
        let u = DVec3::new(a.cos(), a.sin(), 0.0);
        Ok(Camera {
            u,
            v: w.cross(u),
            w,
        })
    }

    /// `p` in screen coordinates (right, up, depth: larger is nearer).
    fn screen(&self, p: DVec3) -> DVec3 {
        DVec3::new(p.dot(self.u), p.dot(self.v), p.dot(self.w))
    }

    /// The light, from the upper left of the viewer.
    fn light(&self) -> DVec3 {
        (-0.4 * self.u + 0.55 * self.v + 0.75 * self.w).normalize()
    }
}

/// What the picture shows.
#[derive(Copy, Clone, Debug)]
pub struct SurfacePlot<'a> {
    /// The surface's vertices (all finite).
    pub vertices: &'a [DVec3],
    /// Its triangles, as indices into `vertices` (any orientation).
    pub triangles: &'a [[u32; 3]],
    /// One value per triangle; a non-finite value is drawn grey ([`NO_VALUE`]).
    pub values: &'a [f64],
    /// The colour scale `(lo, hi)`, `lo < hi`, both finite: `lo` blue, `hi` red, values
    /// outside clamped.
    pub range: (f64, f64),
    /// The colour bar's title, e.g. "distance to the implicit form".
    pub label: &'a str,
    /// The picture's title.
    pub title: &'a str,
    /// Where the surface is seen from.
    pub view: View,
}

/// A number in at most four significant digits, trailing zeros dropped, in exponent notation
/// below `1e-3` and from `1e5` (`0.0765`, `12.5`, `1.5e-5`, `-2e6`).
pub(crate) fn compact(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        trim(&format!("{x:.decimals$}"))
    } else {
        let s = format!("{x:.3e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim(m)),
            None => s,
        }
    }
}

/// Checks the plot's input: an error message for the first problem found.
fn check(plot: &SurfacePlot<'_>) -> Result<(), RenderError> {
    if plot.triangles.is_empty() || plot.vertices.is_empty() {
        return Err(RenderError::Input(format!(
            "nothing to draw: {} vertices, {} triangles",
            plot.vertices.len(),
            plot.triangles.len()
        )));
    }
    if plot.values.len() != plot.triangles.len() {
        return Err(RenderError::Input(format!(
            "{} values for {} triangles (one per triangle)",
            plot.values.len(),
            plot.triangles.len()
        )));
    }
    let (lo, hi) = plot.range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(RenderError::Input(format!(
            "bad colour range {lo} .. {hi} (finite, lo < hi)"
        )));
    }
    if let Some(k) = plot.vertices.iter().position(|p| !p.is_finite()) {
        return Err(RenderError::Input(format!(
            "vertex {k} is not finite: {}",
            plot.vertices[k]
        )));
    }
    let n = plot.vertices.len();
    for (t, tri) in plot.triangles.iter().enumerate() {
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(RenderError::Input(format!(
                "triangle {t} refers to vertex {i} but there are {n} vertices"
            )));
        }
    }
    Ok(())
}

/// The colour of `value` on the scale `(lo, hi)` (grey when not finite), times `shade`.
fn shaded(value: f64, (lo, hi): (f64, f64), shade: f64) -> [u8; 3] {
    let base = if value.is_finite() {
        colormap(((value - lo) / (hi - lo)).clamp(0.0, 1.0))
    } else {
        NO_VALUE
    };
    base.map(|c| (f64::from(c) * shade).round().clamp(0.0, 255.0) as u8)
}

/// The Lambert factor of a triangle with normal `n` (any orientation, any length) for the
/// camera's light; `None` for a degenerate triangle.
fn lambert(cam: &Camera, n: DVec3) -> Option<f64> {
    let len = n.length();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let mut n = n / len;
    if n.dot(cam.w) < 0.0 {
        n = -n;
    }
    Some(AMBIENT + (1.0 - AMBIENT) * n.dot(cam.light()).max(0.0))
}

/// Draws the surface into the drawing area's `DRAWING_WIDTH x (HEIGHT - TITLE_BAND)` pixels,
/// fitted to the vertices the triangles use and to the corners of `frame` (a world-space box),
/// if given.
fn draw_surface(plot: &SurfacePlot<'_>, cam: &Camera, frame: Option<(DVec3, DVec3)>) -> Vec<u8> {
    let ss = SUPERSAMPLE;
    let (w, h) = (
        (DRAWING_WIDTH as usize * ss) as f64,
        ((HEIGHT - TITLE_BAND) as usize * ss) as f64,
    );
    let screen: Vec<DVec3> = plot.vertices.iter().map(|&p| cam.screen(p)).collect();
    // fit the bounding box of the vertices the triangles use
    let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
    for tri in plot.triangles {
        for &i in tri {
            let q = screen[i as usize].truncate();
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    if let Some((a, b)) = frame {
        for k in 0..8 {
            let corner = DVec3::new(
                if k & 1 == 0 { a.x } else { b.x },
                if k & 2 == 0 { a.y } else { b.y },
                if k & 4 == 0 { a.z } else { b.z },
            );
            let q = cam.screen(corner).truncate();
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    let size = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
    let s = ((1.0 - 2.0 * MARGIN) * w / size.x).min((1.0 - 2.0 * MARGIN) * h / size.y);
    let s = if s.is_finite() && s > 0.0 { s } else { 1.0 };
    let mid = 0.5 * (lo + hi);
    let o = DVec2::new(0.5 * w - s * mid.x, 0.5 * h + s * mid.y);
    let pts: Vec<DVec3> = screen
        .iter()
        .map(|q| DVec3::new(o.x + s * q.x, o.y - s * q.y, q.z))
        .collect();
    let mut canvas = Canvas::new(w as usize, h as usize);
    for (tri, &value) in plot.triangles.iter().zip(plot.values) {
        let [a, b, c] = tri.map(|i| plot.vertices[i as usize]);
        let Some(shade) = lambert(cam, (b - a).cross(c - a)) else {
            continue;
        };
        let [pa, pb, pc] = tri.map(|i| pts[i as usize]);
        canvas.triangle(pa, pb, pc, shaded(value, plot.range, shade));
    }
    canvas.downsample(ss)
}

/// The picture of the surface (see the module documentation): `WIDTH * HEIGHT` RGB bytes, row
/// by row, with the width and the height. An error, not a panic, for an empty surface, a
/// vertex index out of range, a non-finite vertex, `values` not one per triangle, a bad
/// colour range or a bad view.
pub fn render_surface(plot: &SurfacePlot<'_>) -> Result<(Vec<u8>, u32, u32), RenderError> {
    render_surface_framed(plot, None)
}

/// [`render_surface`] with the picture fitted to the box `frame` (its corners) as well as to
/// the surface: the same framing for every frame of an animation.
pub fn render_surface_framed(
    plot: &SurfacePlot<'_>,
    frame: Option<(DVec3, DVec3)>,
) -> Result<(Vec<u8>, u32, u32), RenderError> {
    if frame.is_some_and(|(a, b)| !(a.is_finite() && b.is_finite())) {
        return Err(RenderError::Input("the frame box is not finite".into()));
    }
    check(plot)?;
    let cam = Camera::new(&plot.view)?;
    register_font()?;
    let mut rgb = vec![255u8; (3 * WIDTH * HEIGHT) as usize];
    // the drawing, below the title band, left of the colour bar
    let drawing = draw_surface(plot, &cam, frame);
    let dw = DRAWING_WIDTH as usize;
    for (y, row) in drawing.chunks_exact(3 * dw).enumerate() {
        let k = 3 * (y + TITLE_BAND as usize) * WIDTH as usize;
        rgb[k..k + 3 * dw].copy_from_slice(row);
    }
    // the colour bar, `hi` on top
    for y in BAR_Y0..BAR_Y1 {
        let t = (f64::from(BAR_Y1 - 1 - y) + 0.5) / f64::from(BAR_Y1 - BAR_Y0);
        let c = colormap(t);
        for x in BAR_X0..BAR_X1 {
            let k = 3 * (y * WIDTH + x) as usize;
            rgb[k..k + 3].copy_from_slice(&c);
        }
    }
    draw_text(plot, &mut rgb).map_err(|source| RenderError::Draw {
        what: "the surface's text",
        source,
    })?;
    Ok((rgb, WIDTH, HEIGHT))
}

/// The title band, the colour bar's frame, ticks and label.
fn draw_text(
    plot: &SurfacePlot<'_>,
    rgb: &mut [u8],
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(rgb, (WIDTH, HEIGHT))?;
    let root = backend.into_drawing_area();
    let text = |size, h, v| TextStyle::from((FONT, size)).pos(Pos::new(h, v));
    root.draw_text(
        plot.title,
        &text(22, HPos::Center, VPos::Top),
        (WIDTH as i32 / 2, 8),
    )?;
    let (lo, hi) = plot.range;
    let finite = plot.values.iter().copied().filter(|v| v.is_finite());
    let (vmin, vmax) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let missing = plot.values.iter().filter(|v| !v.is_finite()).count();
    let mut line = format!("{} triangles", plot.triangles.len());
    if vmin <= vmax {
        line += &format!(", values {} to {}", compact(vmin), compact(vmax));
    }
    if missing > 0 {
        line += &format!(", {missing} without a value (grey)");
    }
    root.draw_text(
        &line,
        &text(15, HPos::Center, VPos::Top),
        (WIDTH as i32 / 2, 38),
    )?;
    let (x0, x1, y0, y1) = (BAR_X0 as i32, BAR_X1 as i32, BAR_Y0 as i32, BAR_Y1 as i32);
    root.draw(&Rectangle::new(
        [(x0 - 1, y0 - 1), (x1, y1)],
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    let ticks = [
        (y1 - 1, lo, if vmin < lo { "\u{2264} " } else { "" }),
        ((y0 + y1) / 2, 0.5 * (lo + hi), ""),
        (y0, hi, if vmax > hi { "\u{2265} " } else { "" }),
    ];
    for (y, v, prefix) in ticks {
        root.draw(&PathElement::new(
            vec![(x1, y), (x1 + 5, y)],
            BLACK.stroke_width(1),
        ))?;
        root.draw_text(
            &format!("{prefix}{}", compact(v)),
            &text(15, HPos::Left, VPos::Center),
            (x1 + 8, y),
        )?;
    }
    let label = text(17, HPos::Center, VPos::Bottom).transform(FontTransform::Rotate270);
    root.draw_text(plot.label, &label, (x0 - 8, (y0 + y1) / 2))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Empty background.
    const WHITE_RGB: [u8; 3] = [255, 255, 255];

    fn pixel(rgb: &[u8], x: u32, y: u32) -> [u8; 3] {
        let k = 3 * (y * WIDTH + x) as usize;
        [rgb[k], rgb[k + 1], rgb[k + 2]]
    }

    /// The view from straight above: `x` right, `y` up on the screen.
    const TOP: View = View {
        azimuth: 0.0,
        elevation: 90.0,
    };

    /// Two unit squares side by side in the plane `z`: the left one `[0, 1] x [0, 1]`
    /// (triangles 0, 1), the right one `[1, 2] x [0, 1]` (triangles 2, 3).
    fn squares(z: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let v = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)]
            .map(|(x, y)| DVec3::new(f64::from(x), f64::from(y), z))
            .to_vec();
        let t = vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]];
        (v, t)
    }

    fn plot<'a>(v: &'a [DVec3], t: &'a [[u32; 3]], values: &'a [f64]) -> SurfacePlot<'a> {
        SurfacePlot {
            vertices: v,
            triangles: t,
            values,
            range: (0.0, 1.0),
            label: "value",
            title: "test",
            view: TOP,
        }
    }

    #[test]
    fn triangles_take_the_shaded_colour_of_their_value() {
        let (v, t) = squares(0.0);
        let values = [0.0, 0.0, 1.0, f64::NAN];
        let (rgb, w, h) = render_surface(&plot(&v, &t, &values)).unwrap();
        assert_eq!((w, h), (WIDTH, HEIGHT));
        assert_eq!(rgb.len(), (3 * w * h) as usize);
        let cam = Camera::new(&TOP).unwrap();
        let shade = lambert(&cam, DVec3::Z).unwrap();
        assert!(shade > AMBIENT && shade < 1.0, "{shade}");
        // the 2 x 1 rectangle fills 90% of the drawing's width: x in [36.5, 693.5], centred
        // at y = 64 + 318 = 382 with a height of 328.5
        let blue = shaded(0.0, (0.0, 1.0), shade);
        assert_eq!(blue[..2], [0, 0]);
        assert_eq!(pixel(&rgb, 200, 382), blue, "left square, value lo");
        // the right square: its lower triangle (value hi) red, its upper one (NaN) grey
        assert_eq!(pixel(&rgb, 600, 500), shaded(1.0, (0.0, 1.0), shade));
        let grey = pixel(&rgb, 430, 260);
        assert_eq!(grey, shaded(f64::NAN, (0.0, 1.0), shade));
        assert!(grey[0] == grey[1] && grey[1] == grey[2] && grey[0] < 150);
        // around the rectangle the drawing stays white
        assert_eq!(pixel(&rgb, 20, 382), WHITE_RGB);
        assert_eq!(pixel(&rgb, 365, 150), WHITE_RGB);
        assert_eq!(pixel(&rgb, 365, 650), WHITE_RGB);
    }

    #[test]
    fn values_are_clamped_to_the_range() {
        let (v, t) = squares(0.0);
        let values = [-5.0, -5.0, 7.0, 7.0];
        let p = SurfacePlot {
            range: (-1.0, 1.0),
            ..plot(&v, &t, &values)
        };
        let (rgb, ..) = render_surface(&p).unwrap();
        let cam = Camera::new(&TOP).unwrap();
        let shade = lambert(&cam, DVec3::Z).unwrap();
        assert_eq!(pixel(&rgb, 200, 382), shaded(-1.0, (-1.0, 1.0), shade));
        assert_eq!(pixel(&rgb, 600, 382), shaded(1.0, (-1.0, 1.0), shade));
    }

    #[test]
    fn the_nearer_surface_hides_the_farther_in_either_order() {
        // the same two squares at z = 0 (value lo) and z = 1 (value hi), seen from above
        let (mut v, mut t) = squares(0.0);
        let (v1, t1) = squares(1.0);
        v.extend(v1);
        t.extend(t1.iter().map(|tri| tri.map(|i| i + 6)));
        let (cam, range) = (Camera::new(&TOP).unwrap(), (0.0, 1.0));
        let shade = lambert(&cam, DVec3::Z).unwrap();
        let mut values = vec![0.0; 4];
        values.extend([1.0; 4]);
        let (rgb, ..) = render_surface(&plot(&v, &t, &values)).unwrap();
        assert_eq!(pixel(&rgb, 200, 382), shaded(1.0, range, shade));
        // drawn the other way round (the near squares first)
        let (mut t2, mut values2) = (t[4..].to_vec(), values[4..].to_vec());
        t2.extend_from_slice(&t[..4]);
        values2.extend_from_slice(&values[..4]);
        let (rgb, ..) = render_surface(&plot(&v, &t2, &values2)).unwrap();
        assert_eq!(pixel(&rgb, 200, 382), shaded(1.0, range, shade));
        assert_eq!(pixel(&rgb, 600, 382), shaded(1.0, range, shade));
    }

    #[test]
    fn colour_bar_runs_from_blue_to_red_with_ticks_and_text() {
        let (v, t) = squares(0.0);
        let (rgb, ..) = render_surface(&plot(&v, &t, &[0.5; 4])).unwrap();
        let x = (BAR_X0 + BAR_X1) / 2;
        let bottom = pixel(&rgb, x, BAR_Y1 - 1);
        let top = pixel(&rgb, x, BAR_Y0);
        let middle = pixel(&rgb, x, (BAR_Y0 + BAR_Y1) / 2);
        assert!(bottom[0] == 0 && bottom[2] > 250, "{bottom:?}");
        assert!(top[0] > 250 && top[2] == 0, "{top:?}");
        assert!(
            middle[1] > 250 && middle[0] < 10 && middle[2] < 10,
            "{middle:?}"
        );
        // tick labels right of the bar, the label left of it, the title on top: dark pixels
        let dark = |xs: std::ops::Range<u32>, ys: std::ops::Range<u32>| {
            xs.flat_map(|x| ys.clone().map(move |y| (x, y)))
                .filter(|&(x, y)| pixel(&rgb, x, y).iter().all(|&c| c < 110))
                .count()
        };
        // "0" and "1" (few pixels) beside the ends, "0.5" beside the middle
        let mid = (BAR_Y0 + BAR_Y1) / 2;
        assert!(dark(BAR_X1 + 8..WIDTH, BAR_Y1 - 12..BAR_Y1 + 10) > 8, "lo");
        assert!(dark(BAR_X1 + 8..WIDTH, BAR_Y0 - 10..BAR_Y0 + 10) > 5, "hi");
        assert!(dark(BAR_X1 + 8..WIDTH, mid - 10..mid + 10) > 10, "mid");
        assert_eq!(
            dark(BAR_X1 + 8..WIDTH, mid + 20..BAR_Y1 - 20),
            0,
            "no other tick"
        );
        assert!(dark(BAR_X0 - 30..BAR_X0 - 2, BAR_Y0..BAR_Y1) > 50, "label");
        assert!(dark(0..WIDTH, 8..34) > 100, "title");
    }

    #[test]
    fn a_sphere_is_fitted_and_centred() {
        // a UV sphere of radius 3 about (10, 0, 0), values = z
        let (n, m) = (24u32, 48u32);
        let mut v = Vec::new();
        for i in 0..=n {
            let th = std::f64::consts::PI * f64::from(i) / f64::from(n);
            for j in 0..m {
                let ph = std::f64::consts::TAU * f64::from(j) / f64::from(m);
                v.push(
                    DVec3::new(10.0, 0.0, 0.0)
                        + 3.0 * DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()),
                );
            }
        }
        let mut t = Vec::new();
        for i in 0..n {
            for j in 0..m {
                let (a, b) = (i * m + j, i * m + (j + 1) % m);
                t.push([a, a + m, b + m]);
                t.push([a, b + m, b]);
            }
        }
        let values: Vec<f64> = t
            .iter()
            .map(|tri| tri.iter().map(|&i| v[i as usize].z).sum::<f64>() / 3.0)
            .collect();
        let p = SurfacePlot {
            range: (-3.0, 3.0),
            view: View::default(),
            ..plot(&v, &t, &values)
        };
        let (rgb, ..) = render_surface(&p).unwrap();
        // the drawn (non-white) pixels of the drawing area: a disc of diameter 0.9 * 636
        let (mut lo, mut hi) = ((u32::MAX, u32::MAX), (0, 0));
        for y in TITLE_BAND..HEIGHT {
            for x in 0..DRAWING_WIDTH {
                if pixel(&rgb, x, y) != WHITE_RGB {
                    lo = (lo.0.min(x), lo.1.min(y));
                    hi = (hi.0.max(x), hi.1.max(y));
                }
            }
        }
        let (dx, dy) = (hi.0 - lo.0, hi.1 - lo.1);
        assert!(
            (560..=580).contains(&dx) && (560..=580).contains(&dy),
            "{dx} {dy}"
        );
        let centre = ((lo.0 + hi.0) / 2, (lo.1 + hi.1) / 2);
        assert!(
            centre.0.abs_diff(365) <= 2 && centre.1.abs_diff(382) <= 2,
            "{centre:?}"
        );
        // high values (red) on top, low (blue) at the bottom
        let [r, _, b] = pixel(&rgb, centre.0, lo.1 + 15);
        assert!(r > 100 && b == 0, "top {r} {b}");
        let [r, _, b] = pixel(&rgb, centre.0, hi.1 - 15);
        assert!(b > 100 && r == 0, "bottom {r} {b}");
    }

    #[test]
    fn default_view_is_three_quarters_from_above() {
        let cam = Camera::new(&View::default()).unwrap();
        for (a, b) in [(cam.u, cam.v), (cam.v, cam.w), (cam.w, cam.u)] {
            assert!(a.dot(b).abs() < 1e-12);
        }
        assert!(
            (cam.u.cross(cam.v) - cam.w).length() < 1e-12,
            "right-handed"
        );
        // seen from in front (-y), the right (+x) and above (+z); z up on the screen
        assert!(cam.w.y < 0.0 && cam.w.x > 0.0 && cam.w.z > 0.0, "{}", cam.w);
        assert!(cam.v.z > 0.0 && cam.u.z == 0.0);
        // straight down: x right, y up
        let top = Camera::new(&TOP).unwrap();
        assert!((top.u - DVec3::X).length() < 1e-12 && (top.v - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn bad_input_is_an_error() {
        let (v, t) = squares(0.0);
        let ok = [0.0; 4];
        assert!(render_surface(&plot(&v, &t, &ok)).is_ok());
        assert!(render_surface(&plot(&v, &t, &ok[..3])).is_err(), "values");
        assert!(render_surface(&plot(&v, &[], &[])).is_err(), "no triangle");
        assert!(render_surface(&plot(&[], &t, &ok)).is_err(), "no vertex");
        let mut bad = t.clone();
        bad[2][1] = 6;
        let e = render_surface(&plot(&v, &bad, &ok))
            .unwrap_err()
            .to_string();
        assert!(e.contains("triangle 2") && e.contains("vertex 6"), "{e}");
        let mut nan = v.clone();
        nan[3].y = f64::NAN;
        assert!(render_surface(&plot(&nan, &t, &ok)).is_err(), "vertex");
        for range in [
            (1.0, 1.0),
            (2.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::INFINITY),
        ] {
            let p = SurfacePlot {
                range,
                ..plot(&v, &t, &ok)
            };
            assert!(render_surface(&p).is_err(), "{range:?}");
        }
        for (azimuth, elevation) in [(f64::NAN, 0.0), (0.0, 91.0)] {
            let p = SurfacePlot {
                view: View { azimuth, elevation },
                ..plot(&v, &t, &ok)
            };
            assert!(render_surface(&p).is_err(), "{azimuth} {elevation}");
        }
    }

    #[test]
    fn compact_numbers() {
        let cases = [
            (0.0, "0"),
            (0.0765, "0.0765"),
            (0.08, "0.08"),
            (0.001, "0.001"),
            (1.5e-5, "1.5e-5"),
            (-2.0e6, "-2e6"),
            (12.5, "12.5"),
            (9.99996, "10"),
            (12345.678, "12346"),
            (-0.5, "-0.5"),
            (1.0 / 3.0, "0.3333"),
        ];
        for (x, s) in cases {
            assert_eq!(compact(x), s, "{x}");
        }
    }
}
