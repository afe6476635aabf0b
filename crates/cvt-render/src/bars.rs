//! Grouped bar charts (method rankings over many meshes: thesis Figure 5.7, "accuracy
//! rankings" of the methods for Dmean, Drmse, Nmean and Nrmse), as PNG pictures.
//!
//! [`WIDTH`] x [`HEIGHT`] pixels: the title on top, below it a legend (a swatch and the name of
//! each series, in rows as wide as the picture allows), then the chart. Each group (a
//! criterion) has one bar per series (a method) side by side, coloured with the series colours
//! of [`crate::curves`] (Okabe–Ito), the value written above the bar when it fits, and an
//! optional error bar `value ± error` (e.g. the standard deviation of the rank). The groups are
//! named under the x axis; the y axis has the caller's title and a grid. Bars start at 0 (or
//! at the range's end nearer 0 when 0 is outside it) and are cut at the range's ends.

use crate::curves::PALETTE;
use crate::histogram::{register_font, FONT};
use crate::surface::compact;
use crate::RenderError;
use plotters::backend::RGBPixel;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Width of the picture in pixels.
pub const WIDTH: u32 = 960;
/// Height of the picture in pixels.
pub const HEIGHT: u32 = 600;

/// The share of a group's width taken by its bars.
const GROUP_FILL: f64 = 0.8;
/// The share of a bar's slot left empty on each side.
const BAR_GAP: f64 = 0.08;
/// Error bars and their caps.
const ERROR_BAR: RGBColor = RGBColor(40, 40, 40);
/// Height of one legend row in pixels.
const LEGEND_ROW: i32 = 24;
/// Top of the legend in pixels.
const LEGEND_TOP: i32 = 42;

/// What the chart shows.
#[derive(Copy, Clone, Debug)]
pub struct BarPlot<'a> {
    /// The title above the chart.
    pub title: &'a str,
    /// The y axis title (e.g. "mean rank").
    pub y_desc: &'a str,
    /// The groups' names, along the x axis (e.g. Dmean, Drmse, Nmean, Nrmse).
    pub groups: &'a [&'a str],
    /// The series: a name (in the legend) and one value per group; a non-finite value draws
    /// no bar.
    pub series: &'a [(&'a str, &'a [f64])],
    /// Optional `±` half-lengths of error bars, `errors[s][g]` for the value `series[s].1[g]`
    /// (a non-finite or negative one draws no error bar).
    pub errors: Option<&'a [&'a [f64]]>,
    /// The y range; `None`: from `min(0, values - errors)` to `max(0, values + errors)`, with
    /// an 8% margin on the sides away from 0.
    pub y_range: Option<(f64, f64)>,
}

/// A bar as drawn: the series, the group, and its corners in pixels (left-top, right-bottom).
#[derive(Copy, Clone, Debug, PartialEq)]
struct Drawn {
    series: usize,
    group: usize,
    rect: ((i32, i32), (i32, i32)),
}

/// The error `errors[s][g]` when drawable.
fn error_of(plot: &BarPlot<'_>, s: usize, g: usize) -> Option<f64> {
    let e = plot.errors?[s][g];
    (e.is_finite() && e >= 0.0).then_some(e)
}

/// Checks the input and finds the y range.
fn y_range(plot: &BarPlot<'_>) -> Result<(f64, f64), RenderError> {
    let n = plot.groups.len();
    if n == 0 || plot.series.is_empty() {
        return Err(RenderError::Input(format!(
            "nothing to draw: {n} groups, {} series",
            plot.series.len()
        )));
    }
    for (name, values) in plot.series {
        if values.len() != n {
            return Err(RenderError::Input(format!(
                "series {name:?} has {} values for {n} groups",
                values.len()
            )));
        }
    }
    if let Some(errors) = plot.errors {
        if errors.len() != plot.series.len() {
            return Err(RenderError::Input(format!(
                "{} error rows for {} series",
                errors.len(),
                plot.series.len()
            )));
        }
        if let Some((s, e)) = errors.iter().enumerate().find(|(_, e)| e.len() != n) {
            return Err(RenderError::Input(format!(
                "the errors of series {:?} have {} values for {n} groups",
                plot.series[s].0,
                e.len()
            )));
        }
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (s, (_, values)) in plot.series.iter().enumerate() {
        for (g, &v) in values.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            let e = error_of(plot, s, g).unwrap_or(0.0);
            lo = lo.min(v - e);
            hi = hi.max(v + e);
        }
    }
    if lo > hi {
        return Err(RenderError::Input("no finite value to draw".to_string()));
    }
    if let Some((a, b)) = plot.y_range {
        return if a.is_finite() && b.is_finite() && a < b {
            Ok((a, b))
        } else {
            Err(RenderError::Input(format!(
                "bad y range {a} .. {b} (finite, lo < hi)"
            )))
        };
    }
    let (mut lo, mut hi) = (lo.min(0.0), hi.max(0.0));
    if lo == hi {
        hi = lo + 1.0;
    }
    let span = hi - lo;
    if hi > 0.0 {
        hi += 0.08 * span;
    }
    if lo < 0.0 {
        lo -= 0.08 * span;
    }
    Ok((lo, hi))
}

/// The x extent of bar `s` of `n` in group `g` (group `g` centred at `g`).
fn bar_x(g: usize, s: usize, n: usize) -> (f64, f64) {
    let slot = GROUP_FILL / n as f64;
    let left = g as f64 - 0.5 * GROUP_FILL + slot * s as f64;
    (left + BAR_GAP * slot, left + (1.0 - BAR_GAP) * slot)
}

/// Draws the chart into an RGB buffer of `WIDTH * HEIGHT * 3` bytes, row by row. An error,
/// not a panic, when there is no group or no series, a series or an error row has not one
/// value per group, there are not as many error rows as series, no value is finite, or the
/// y range is not finite and increasing.
pub fn render_bars(plot: &BarPlot<'_>) -> Result<Vec<u8>, RenderError> {
    render_drawn(plot).map(|(rgb, _)| rgb)
}

/// [`render_bars`] with the bars drawn.
fn render_drawn(plot: &BarPlot<'_>) -> Result<(Vec<u8>, Vec<Drawn>), RenderError> {
    let yr = y_range(plot)?;
    register_font()?;
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    let drawn = draw(plot, &mut rgb, yr).map_err(|source| RenderError::Draw {
        what: "the bars",
        source,
    })?;
    Ok((rgb, drawn))
}

fn draw(
    plot: &BarPlot<'_>,
    rgb: &mut [u8],
    (y0, y1): (f64, f64),
) -> Result<Vec<Drawn>, Box<dyn std::error::Error + Send + Sync>> {
    let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(rgb, (WIDTH, HEIGHT))?;
    let root = backend.into_drawing_area();
    root.fill(&WHITE)?;
    let text = |size, h, v| TextStyle::from((FONT, size)).pos(Pos::new(h, v));
    root.draw_text(
        plot.title,
        &text(22, HPos::Center, VPos::Top),
        (WIDTH as i32 / 2, 10),
    )?;

    // The legend: rows of (swatch, name), centred.
    let name_style = text(16, HPos::Left, VPos::Center);
    let (swatch, gap, spacing) = (22, 6, 26);
    let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut row_width = 0;
    for (s, (name, _)) in plot.series.iter().enumerate() {
        let w = swatch + gap + root.estimate_text_size(name, &name_style)?.0 as i32;
        let last = rows.last_mut().expect("a row");
        if !last.is_empty() && row_width + spacing + w > WIDTH as i32 - 40 {
            rows.push(vec![(s, w)]);
            row_width = w;
        } else {
            row_width += if last.is_empty() { w } else { spacing + w };
            last.push((s, w));
        }
    }
    for (r, row) in rows.iter().enumerate() {
        let total: i32 =
            row.iter().map(|&(_, w)| w).sum::<i32>() + spacing * (row.len() as i32 - 1);
        let mut x = (WIDTH as i32 - total) / 2;
        let y = LEGEND_TOP + LEGEND_ROW * r as i32 + LEGEND_ROW / 2;
        for &(s, w) in row {
            let colour = PALETTE[s % PALETTE.len()];
            root.draw(&Rectangle::new(
                [(x, y - 7), (x + swatch, y + 7)],
                colour.filled(),
            ))?;
            root.draw_text(plot.series[s].0, &name_style, (x + swatch + gap, y))?;
            x += w + spacing;
        }
    }

    let n = plot.groups.len();
    let top = LEGEND_TOP + LEGEND_ROW * rows.len() as i32 + 6;
    let mut chart = ChartBuilder::on(&root)
        .margin_top(top as u32)
        .margin_left(12)
        .margin_right(28)
        .margin_bottom(8)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, y0..y1)?;
    let y_label = |y: &f64| compact(*y);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.12))
        .y_labels(8)
        .y_label_formatter(&y_label)
        .y_desc(plot.y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 19))
        .draw()?;

    let clamp = |y: f64| y.clamp(y0, y1);
    let base = clamp(0.0);
    let ns = plot.series.len();
    let mut drawn = Vec::new();
    for (s, (_, values)) in plot.series.iter().enumerate() {
        let colour = PALETTE[s % PALETTE.len()];
        for (g, &v) in values.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            let (xa, xb) = bar_x(g, s, ns);
            let corners = [(xa, clamp(v)), (xb, base)];
            chart.draw_series(std::iter::once(Rectangle::new(corners, colour.filled())))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                corners,
                BLACK.mix(0.45).stroke_width(1),
            )))?;
            let (p, q) = (
                chart.backend_coord(&corners[0]),
                chart.backend_coord(&corners[1]),
            );
            drawn.push(Drawn {
                series: s,
                group: g,
                rect: ((p.0, p.1.min(q.1)), (q.0, p.1.max(q.1))),
            });
            let xm = 0.5 * (xa + xb);
            let mut label_at = v;
            if let Some(e) = error_of(plot, s, g) {
                let (lo, hi) = (clamp(v - e), clamp(v + e));
                label_at = v + e;
                let cap = 0.3 * (xb - xa);
                let style = ERROR_BAR.stroke_width(2);
                chart.draw_series([
                    PathElement::new(vec![(xm, lo), (xm, hi)], style),
                    PathElement::new(vec![(xm - cap, hi), (xm + cap, hi)], style),
                    PathElement::new(vec![(xm - cap, lo), (xm + cap, lo)], style),
                ])?;
            }
            // the value above the bar (or its error bar), when it fits
            let label = compact(v);
            let style = text(13, HPos::Center, VPos::Bottom);
            let (tw, th) = root.estimate_text_size(&label, &style)?;
            let (left, right) = (
                chart.backend_coord(&(xa, y0)),
                chart.backend_coord(&(xb, y0)),
            );
            let at = chart.backend_coord(&(xm, clamp(label_at.max(v).max(0.0))));
            let plot_top = chart.backend_coord(&(xm, y1)).1;
            if tw as i32 <= right.0 - left.0 + 4 && at.1 - 3 - th as i32 >= plot_top {
                root.draw_text(&label, &style, (at.0, at.1 - 3))?;
            }
        }
    }

    // The groups' names under the x axis.
    for (g, name) in plot.groups.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(g as f64, y0));
        root.draw_text(name, &text(17, HPos::Center, VPos::Top), (x, y + 10))?;
    }
    root.present()?;
    Ok(drawn)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(rgb: &[u8], x: i32, y: i32) -> [u8; 3] {
        let k = 3 * (y as usize * WIDTH as usize + x as usize);
        [rgb[k], rgb[k + 1], rgb[k + 2]]
    }

    fn colour(s: usize) -> [u8; 3] {
        let c = PALETTE[s];
        [c.0, c.1, c.2]
    }

    const GROUPS: [&str; 4] = ["Dmean", "Drmse", "Nmean", "Nrmse"];

    #[test]
    fn bars_have_their_colour_and_proportional_heights() {
        let (a, b, c) = ([1.0, 2.0, 3.0, 4.0], [4.0, 3.0, 2.0, 1.0], [2.5; 4]);
        let series = [("A", &a[..]), ("B", &b[..]), ("C", &c[..])];
        let plot = BarPlot {
            title: "accuracy rankings",
            y_desc: "mean rank",
            groups: &GROUPS,
            series: &series,
            errors: None,
            y_range: None,
        };
        let (rgb, drawn) = render_drawn(&plot).unwrap();
        assert_eq!(rgb.len(), (3 * WIDTH * HEIGHT) as usize);
        assert_eq!(drawn.len(), 12);
        let unit = {
            let d = drawn
                .iter()
                .find(|d| d.series == 0 && d.group == 0)
                .unwrap();
            f64::from(d.rect.1 .1 - d.rect.0 .1)
        };
        assert!(unit > 80.0, "{unit}");
        for d in &drawn {
            let ((x0, y0), (x1, y1)) = d.rect;
            let v = series[d.series].1[d.group];
            let h = f64::from(y1 - y0);
            assert!(
                (h / unit - v).abs() < 0.02 * v,
                "{d:?}: {h} vs {unit} x {v}"
            );
            let (xm, ym) = ((x0 + x1) / 2, (y0 + y1) / 2);
            assert_eq!(pixel(&rgb, xm, ym), colour(d.series), "{d:?}");
            assert!(x1 - x0 > 20, "{d:?}");
            // all bars stand on the same baseline
            assert_eq!(y1, drawn[0].rect.1 .1);
            assert_ne!(pixel(&rgb, xm, y0 - 2), colour(d.series), "above {d:?}");
        }
        // series grouped: in each group A, B, C left to right without overlap; groups in order
        let rect = |s: usize, g: usize| {
            drawn
                .iter()
                .find(|d| d.series == s && d.group == g)
                .unwrap()
                .rect
        };
        let x = |s, g| rect(s, g).0 .0;
        for g in 0..4 {
            assert!(
                rect(0, g).1 .0 < x(1, g) && rect(1, g).1 .0 < x(2, g),
                "{g}"
            );
            if g > 0 {
                assert!(rect(2, g - 1).1 .0 + 20 < x(0, g), "a gap between groups");
            }
        }
        // the legend swatches: a row of the three colours below the title
        let legend = LEGEND_TOP + LEGEND_ROW / 2;
        for s in 0..3 {
            let n = (0..WIDTH as i32)
                .filter(|&x| pixel(&rgb, x, legend) == colour(s))
                .count();
            assert!((18..=26).contains(&n), "swatch {s}: {n}");
        }
        // text: title, group names under the axis (dark pixels)
        let dark = |x0: i32, x1: i32, y0: i32, y1: i32| {
            (x0..x1)
                .flat_map(|x| (y0..y1).map(move |y| (x, y)))
                .filter(|&(x, y)| pixel(&rgb, x, y).iter().all(|&c| c < 110))
                .count()
        };
        assert!(dark(0, WIDTH as i32, 10, 34) > 100, "title");
        let base = drawn[0].rect.1 .1;
        let group0 = (x(0, 0) + rect(2, 0).1 .0) / 2;
        assert!(
            dark(group0 - 40, group0 + 40, base + 8, base + 32) > 40,
            "Dmean"
        );
    }

    #[test]
    fn error_bars_and_the_y_range() {
        let (a, b) = ([2.0, 1.0], [f64::NAN, 3.0]);
        let (ea, eb) = ([0.5, -1.0], [0.5, 0.25]);
        let series = [("A", &a[..]), ("B", &b[..])];
        let errors = [&ea[..], &eb[..]];
        let plot = BarPlot {
            title: "t",
            y_desc: "rank",
            groups: &GROUPS[..2],
            series: &series,
            errors: Some(&errors),
            y_range: None,
        };
        // from 0 to (3 + 0.25) * 1.08
        let (lo, hi) = y_range(&plot).unwrap();
        assert!(lo == 0.0 && (hi - 3.25 * 1.08).abs() < 1e-12, "{lo} {hi}");
        let (rgb, drawn) = render_drawn(&plot).unwrap();
        assert_eq!(drawn.len(), 3, "the NaN value draws no bar");
        // A in group 0: 2 ± 0.5, the error bar dark above the bar's top up to 2.5
        let d = drawn[0];
        assert_eq!((d.series, d.group), (0, 0));
        let ((x0, top), (x1, base)) = d.rect;
        let unit = f64::from(base - top) / 2.0;
        let xm = (x0 + x1) / 2;
        let whisker = (top - (0.5 * unit) as i32 + 3..top - 2)
            .filter(|&y| (xm - 1..=xm + 1).any(|x| pixel(&rgb, x, y).iter().all(|&c| c <= 60)))
            .count();
        assert!(whisker as f64 > 0.5 * unit - 8.0, "{whisker} {unit}");
        // A in group 1 has a negative error: no error bar, the same picture as with NaN or
        // no errors at all for it; 0.5 draws one
        let picture = |e: f64| {
            let ea = [0.5, e];
            let errors = [&ea[..], &eb[..]];
            render_bars(&BarPlot {
                errors: Some(&errors),
                y_range: Some((0.0, 3.51)),
                ..plot
            })
            .unwrap()
        };
        assert!(picture(-1.0) == picture(f64::NAN));
        assert!(picture(-1.0) != picture(0.5));
        assert!(rgb == picture(-1.0), "the same range as found");
        // a given range cuts the bars: B in group 1 (3) stops at the top of 0 .. 2
        let cut = BarPlot {
            y_range: Some((0.0, 2.0)),
            ..plot
        };
        let (_, drawn2) = render_drawn(&cut).unwrap();
        let h = |d: &Drawn| d.rect.1 .1 - d.rect.0 .1;
        assert_eq!(h(&drawn2[0]), h(&drawn2[2]), "2 and 3 both reach the top");
        assert!(h(&drawn2[1]) * 2 - h(&drawn2[0]) <= 2, "1 is half of 2");
    }

    #[test]
    fn negative_values_hang_below_zero() {
        let a = [-1.0, 2.0];
        let series = [("A", &a[..])];
        let plot = BarPlot {
            title: "t",
            y_desc: "y",
            groups: &GROUPS[..2],
            series: &series,
            errors: None,
            y_range: None,
        };
        let (lo, hi) = y_range(&plot).unwrap();
        assert!(
            (lo + 1.24).abs() < 1e-12 && (hi - 2.24).abs() < 1e-12,
            "{lo} {hi}"
        );
        let (_, drawn) = render_drawn(&plot).unwrap();
        // the negative bar's top is the positive bar's bottom (the zero line)
        assert!(
            (drawn[0].rect.0 .1 - drawn[1].rect.1 .1).abs() <= 1,
            "{drawn:?}"
        );
        let h = |d: &Drawn| d.rect.1 .1 - d.rect.0 .1;
        assert!((h(&drawn[1]) - 2 * h(&drawn[0])).abs() <= 2, "{drawn:?}");
    }

    #[test]
    fn bad_input_is_an_error() {
        let (a, short) = ([1.0, 2.0], [1.0]);
        let good = [("A", &a[..])];
        let plot = BarPlot {
            title: "t",
            y_desc: "y",
            groups: &GROUPS[..2],
            series: &good,
            errors: None,
            y_range: None,
        };
        assert!(render_bars(&plot).is_ok());
        let bad = [("A", &a[..]), ("B", &short[..])];
        let e = render_bars(&BarPlot {
            series: &bad,
            ..plot
        })
        .unwrap_err();
        assert!(e.to_string().contains("\"B\""), "{e}");
        assert!(render_bars(&BarPlot {
            series: &[],
            ..plot
        })
        .is_err());
        assert!(render_bars(&BarPlot {
            groups: &[],
            series: &[("A", &[])],
            ..plot
        })
        .is_err());
        let nan = [f64::NAN, f64::INFINITY];
        assert!(render_bars(&BarPlot {
            series: &[("A", &nan[..])],
            ..plot
        })
        .is_err());
        for errors in [&[][..], &[&short[..]][..], &[&a[..], &a[..]][..]] {
            let p = BarPlot {
                errors: Some(errors),
                ..plot
            };
            assert!(render_bars(&p).is_err(), "{errors:?}");
        }
        for r in [(1.0, 1.0), (2.0, 0.0), (0.0, f64::NAN)] {
            let p = BarPlot {
                y_range: Some(r),
                ..plot
            };
            assert!(render_bars(&p).is_err(), "{r:?}");
        }
    }
}
