//! The histogram of G as a PNG picture (`vcvt regularity --png`, thesis Figures 3.7, 4.5, 4.6).
//!
//! The picture is [`WIDTH`] x [`HEIGHT`] pixels, drawn by `plotters` into an RGB buffer and
//! encoded by `png`: one bar per fixed bin of [`Histogram::fixed`], coloured by the G of the
//! bin's centre through the workspace's colour map ([`ColorScale::for_dim`]: blue is regular,
//! red far from it); axes "G" and "cells"; a solid vertical line at the optimum `G_m` and a
//! dashed one at Gmean (when inside the range); the cells below and above the range as bars
//! of their own, past a gap at either end of the axis and labelled `< lo` / `≥ hi` with their
//! counts (so that no cell is dropped from the picture: random sites put about 29 % of their
//! 3D cells above the fixed range), their counts also written in the bottom corners; the
//! title gives the counts and the criteria. The text is DejaVu Sans,
//! compiled in (crate `dejavu`): no font is looked up on the system.

use crate::colormap::ColorScale;
use crate::RenderError;
use plotters::backend::RGBPixel;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use regularity::criteria::{Criteria, Dim, Histogram};
use std::io::{self, BufWriter, Write};

/// Width of the picture in pixels.
pub const WIDTH: u32 = 960;
/// Height of the picture in pixels.
pub const HEIGHT: u32 = 600;

/// The font family the picture's text is drawn with (registered from bundled bytes).
pub const FONT: &str = "sans-serif";

/// What the picture shows.
pub struct HistogramPlot<'a> {
    /// The counts (fixed bins).
    pub hist: &'a Histogram,
    /// The dimension (fixes `G_m` and the colour scale).
    pub dim: Dim,
    /// All rows of the file, empty cells included.
    pub cells: usize,
    /// Rows with a non-finite G.
    pub empty_cells: usize,
    /// Rows of cells that meet the shape's boundary.
    pub boundary_cells: usize,
    /// The criteria over the non-empty cells (`None` when all are empty).
    pub all: Option<&'a Criteria>,
    /// The criteria over the non-empty interior cells (`None` when there are none).
    pub interior: Option<&'a Criteria>,
}

/// The subscript digit of `m` (2 or 3), for `G₂` / `G₃`.
fn subscript(dim: Dim) -> &'static str {
    match dim {
        Dim::Two => "\u{2082}",
        Dim::Three => "\u{2083}",
    }
}

/// One line of criteria: `Gmax … Gmean … Gmedian … Grmse … Gstd …`.
fn criteria_line(c: &Criteria) -> String {
    format!(
        "Gmax {:.5}   Gmean {:.5}   Gmedian {:.5}   Grmse {:.5}   Gstd {:.5}",
        c.g_max, c.g_mean, c.g_median, c.g_rmse, c.g_std
    )
}

/// Registers the bundled font (idempotent).
pub fn register_font() -> Result<(), RenderError> {
    plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| RenderError::Font)
}

/// Draws the picture into an RGB buffer of `WIDTH * HEIGHT * 3` bytes, row by row.
pub fn render(plot: &HistogramPlot<'_>) -> Result<Vec<u8>, RenderError> {
    register_font()?;
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    draw(plot, &mut rgb).map_err(|source| RenderError::Draw {
        what: "the histogram",
        source,
    })?;
    Ok(rgb)
}

fn draw(
    plot: &HistogramPlot<'_>,
    rgb: &mut [u8],
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(rgb, (WIDTH, HEIGHT))?;
    let root = backend.into_drawing_area();
    root.fill(&WHITE)?;
    let h = plot.hist;
    let gm = plot.dim.g_optimal();
    let sub = subscript(plot.dim);

    draw_titles(&root, plot)?;

    let top = h
        .counts
        .iter()
        .chain([&h.below, &h.above])
        .copied()
        .max()
        .unwrap_or(0)
        .max(1);
    let y_top = (top as f64 * 1.15).ceil() as u64;
    // the overflow bars: two bin widths past each end of the range that has some
    let w = h.bin_width();
    let x_lo = if h.below > 0 { h.lo - 3.0 * w } else { h.lo };
    let x_hi = if h.above > 0 { h.hi + 3.0 * w } else { h.hi };
    let mut chart = ChartBuilder::on(&root)
        .margin_top(86)
        .margin_left(12)
        .margin_right(28)
        .margin_bottom(8)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x_lo..x_hi, 0u64..y_top)?;
    let g_label = |x: &f64| format!("{x:.4}");
    let y_label = |y: &u64| y.to_string();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.12))
        .x_labels(7)
        .y_labels(8)
        .x_label_formatter(&g_label)
        .y_label_formatter(&y_label)
        .x_desc("G")
        .y_desc("cells")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 19))
        .draw()?;

    // Bars coloured by the G of the bin's centre.
    let scale = ColorScale::for_dim(plot.dim);
    let gap = 0.04 * h.bin_width();
    let bars = h.counts.iter().enumerate().filter(|(_, &c)| c > 0);
    chart.draw_series(bars.clone().map(|(k, &c)| {
        let (a, b) = h.bin(k);
        let [r, g, bl] = scale.color(0.5 * (a + b));
        Rectangle::new([(a + gap, 0), (b - gap, c)], RGBColor(r, g, bl).filled())
    }))?;
    chart.draw_series(bars.map(|(k, &c)| {
        let (a, b) = h.bin(k);
        Rectangle::new(
            [(a + gap, 0), (b - gap, c)],
            BLACK.mix(0.45).stroke_width(1),
        )
    }))?;

    // The cells outside the range: one bar each side, coloured as its end of the scale.
    let overflow = [
        (
            h.below,
            h.lo - 2.5 * w,
            h.lo - 0.5 * w,
            h.lo,
            format!("< {:.4}", h.lo),
        ),
        (
            h.above,
            h.hi + 0.5 * w,
            h.hi + 2.5 * w,
            h.hi,
            format!("\u{2265} {:.4}", h.hi),
        ),
    ];
    let bar_label = TextStyle::from((FONT, 14)).pos(Pos::new(HPos::Center, VPos::Bottom));
    for (c, a, b, g, text) in overflow.into_iter().filter(|o| o.0 > 0) {
        let [r, gr, bl] = scale.color(g);
        chart.draw_series([
            Rectangle::new([(a, 0), (b, c)], RGBColor(r, gr, bl).filled()),
            Rectangle::new([(a, 0), (b, c)], BLACK.mix(0.45).stroke_width(1)),
        ])?;
        chart.draw_series(std::iter::once(
            EmptyElement::at((0.5 * (a + b), c))
                + Text::new(format!("{text}: {c}"), (0, -3), bar_label.clone()),
        ))?;
    }

    // G_m (solid) and Gmean (dashed, when in range).
    let label = TextStyle::from((FONT, 15)).pos(Pos::new(HPos::Left, VPos::Top));
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(gm, 0), (gm, y_top)],
        BLACK.stroke_width(2),
    )))?;
    chart.draw_series(std::iter::once(
        EmptyElement::at((gm, y_top))
            + Text::new(format!("G{sub} = {gm:.5}"), (5, 4), label.clone()),
    ))?;
    if let Some(c) = plot.all.filter(|c| c.g_mean >= h.lo && c.g_mean < h.hi) {
        let grey = RGBColor(70, 70, 70);
        chart.draw_series(std::iter::once(DashedPathElement::new(
            vec![(c.g_mean, 0), (c.g_mean, y_top)],
            7,
            5,
            grey.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(
            EmptyElement::at((c.g_mean, y_top))
                + Text::new("Gmean".to_string(), (5, 24), label.color(&grey)),
        ))?;
    }

    let (px, py) = chart.plotting_area().get_pixel_range();
    draw_outside_counts(&root, h, px, py)?;
    root.present()?;
    Ok(())
}

/// Result of a drawing step.
type Drawn = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// The title lines: counts, then the criteria of all cells and of the interior ones.
fn draw_titles<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &HistogramPlot<'_>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let centre = Pos::new(HPos::Center, VPos::Top);
    let title = TextStyle::from((FONT, 22)).pos(centre);
    let small = TextStyle::from((FONT, 15)).pos(centre);
    let m = plot.dim.m();
    let nonempty = plot.cells - plot.empty_cells;
    root.draw_text(
        &format!(
            "G of {nonempty} cells ({m}D; {} empty, {} on the boundary)",
            plot.empty_cells, plot.boundary_cells
        ),
        &title,
        (WIDTH as i32 / 2, 8),
    )?;
    let line2 = match plot.all {
        Some(c) => format!("all: {}", criteria_line(c)),
        None => "no non-empty cell".to_string(),
    };
    root.draw_text(&line2, &small, (WIDTH as i32 / 2, 38))?;
    let line3 = match plot.interior {
        Some(c) => format!("interior ({}): {}", c.cells, criteria_line(c)),
        None => "no interior cell".to_string(),
    };
    root.draw_text(&line3, &small, (WIDTH as i32 / 2, 60))?;

    Ok(())
}

/// The counts of values outside the fixed range, in the bottom corners (beside the axis
/// title "G"); `px`, `py` the plotting area's pixel ranges.
fn draw_outside_counts<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    h: &Histogram,
    px: std::ops::Range<i32>,
    py: std::ops::Range<i32>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let corner = |hpos| TextStyle::from((FONT, 16)).pos(Pos::new(hpos, VPos::Top));
    if h.below > 0 {
        root.draw_text(
            &format!("\u{2190} {} below {:.4}", h.below, h.lo),
            &corner(HPos::Left),
            (px.start, py.end + 26),
        )?;
    }
    if h.above > 0 {
        root.draw_text(
            &format!("{} at or above {:.4} \u{2192}", h.above, h.hi),
            &corner(HPos::Right),
            (px.end, py.end + 26),
        )?;
    }
    Ok(())
}

/// Writes an RGB buffer of `width * height` pixels as an 8-bit RGB PNG.
pub fn write_png(out: impl Write, rgb: &[u8], width: u32, height: u32) -> io::Result<()> {
    let mut w = BufWriter::new(out);
    let mut enc = png::Encoder::new(&mut w, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // flat-coloured pictures: the strongest deflate setting halves the files for a few ms
    enc.set_compression(png::Compression::High);
    let to_io = |e: png::EncodingError| match e {
        png::EncodingError::IoError(e) => e,
        e => io::Error::new(io::ErrorKind::InvalidInput, e.to_string()),
    };
    let mut writer = enc.write_header().map_err(to_io)?;
    writer.write_image_data(rgb).map_err(to_io)?;
    writer.finish().map_err(to_io)?;
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(rgb: &[u8], x: u32, y: u32) -> [u8; 3] {
        let k = 3 * (y * WIDTH + x) as usize;
        [rgb[k], rgb[k + 1], rgb[k + 2]]
    }

    /// Pixels of exactly `colour`.
    fn count(rgb: &[u8], colour: [u8; 3]) -> usize {
        rgb.chunks_exact(3).filter(|p| *p == colour).count()
    }

    #[test]
    fn bars_take_the_colour_of_their_bin() {
        let dim = Dim::Three;
        let hist = Histogram::fixed(dim);
        let scale = ColorScale::for_dim(dim);
        // 30 cells in bin 2, 10 in bin 20: a bluish and a reddish bar.
        let (a2, b2) = hist.bin(2);
        let (a20, b20) = hist.bin(20);
        let mut gs = vec![0.5 * (a2 + b2); 30];
        gs.extend(vec![0.5 * (a20 + b20); 10]);
        let hist = hist.filled(&gs);
        let c = Criteria::of(&gs, dim).unwrap();
        let plot = HistogramPlot {
            hist: &hist,
            dim,
            cells: 40,
            empty_cells: 0,
            boundary_cells: 0,
            all: Some(&c),
            interior: None,
        };
        let rgb = render(&plot).unwrap();
        assert_eq!(rgb.len(), (WIDTH * HEIGHT * 3) as usize);
        let blue = scale.color(0.5 * (a2 + b2));
        let red = scale.color(0.5 * (a20 + b20));
        let (nb, nr) = (count(&rgb, blue), count(&rgb, red));
        assert!(nb > 2000 && nr > 500, "{nb} {nr}");
        // bar areas in proportion to the counts (3 : 1), within the drawing's rounding
        let ratio = nb as f64 / nr as f64;
        assert!((ratio - 3.0).abs() < 0.3, "{ratio}");
        // the background stays white, and there is text (black pixels) in the title band
        assert_eq!(pixel(&rgb, 2, 2), [255, 255, 255]);
        let dark_in_title = (0..WIDTH)
            .flat_map(|x| (8..34).map(move |y| (x, y)))
            .filter(|&(x, y)| pixel(&rgb, x, y).iter().all(|&v| v < 100))
            .count();
        assert!(dark_in_title > 200, "{dark_in_title}");
    }

    /// Cells above the fixed range are drawn as a bar of their own (not only counted in a
    /// corner): 30 cells in bin 2 and 90 above the range give a bar three times the other.
    #[test]
    fn cells_above_the_range_get_a_bar() {
        let dim = Dim::Three;
        let hist = Histogram::fixed(dim);
        let scale = ColorScale::for_dim(dim);
        let (a2, b2) = hist.bin(2);
        let mut gs = vec![0.5 * (a2 + b2); 30];
        gs.extend(vec![0.2; 90]);
        let hist = hist.filled(&gs);
        assert_eq!(hist.above, 90);
        let c = Criteria::of(&gs, dim).unwrap();
        let plot = HistogramPlot {
            hist: &hist,
            dim,
            cells: gs.len(),
            empty_cells: 0,
            boundary_cells: 0,
            all: Some(&c),
            interior: None,
        };
        let rgb = render(&plot).unwrap();
        let (nb, nr) = (
            count(&rgb, scale.color(0.5 * (a2 + b2))),
            count(&rgb, scale.color(hist.hi)),
        );
        // the overflow bar is two bins wide and three times as tall: about 6 times the area
        let ratio = nr as f64 / nb as f64;
        assert!(nb > 200 && (ratio - 6.0).abs() < 1.0, "{nb} {nr} {ratio}");
    }

    #[test]
    fn png_round_trips() {
        let hist = Histogram::fixed(Dim::Two);
        let plot = HistogramPlot {
            hist: &hist,
            dim: Dim::Two,
            cells: 3,
            empty_cells: 3,
            boundary_cells: 1,
            all: None,
            interior: None,
        };
        let rgb = render(&plot).unwrap();
        let mut bytes = Vec::new();
        write_png(&mut bytes, &rgb, WIDTH, HEIGHT).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
            .read_info()
            .unwrap();
        let mut back = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut back).unwrap();
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        assert_eq!(&back[..info.buffer_size()], &rgb[..]);
        // a short buffer is an error, not a panic
        assert!(write_png(Vec::new(), &rgb[..10], WIDTH, HEIGHT).is_err());
    }
}
