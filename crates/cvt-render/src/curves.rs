//! Line charts with labelled axes (convergence curves: Gmean and the CVT energy against the
//! L-BFGS iterations, thesis Figure 4.10), as PNG pictures.
//!
//! [`WIDTH`] x [`HEIGHT`] pixels, one coloured polyline per [`Series`] with a legend, optional
//! horizontal reference lines (an optimum such as `G_2`), and the x / y axis titles the caller
//! gives. The y range covers the data (and the reference lines) with a 4% margin; a y range
//! spanning more than three decades of positive values may be drawn logarithmically
//! ([`CurvePlot::log_y`]).

use crate::histogram::{register_font, FONT};
use crate::RenderError;
use plotters::backend::RGBPixel;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Width of the picture in pixels.
pub const WIDTH: u32 = 960;
/// Height of the picture in pixels.
pub const HEIGHT: u32 = 600;

/// Colours of successive series (colour-blind safe, Okabe–Ito); also the bars of
/// [`crate::bars`].
pub(crate) const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// One curve.
pub struct Series<'a> {
    /// Its name in the legend.
    pub name: &'a str,
    /// The points, in drawing order (non-finite points are skipped).
    pub points: &'a [(f64, f64)],
}

/// What the chart shows.
pub struct CurvePlot<'a> {
    /// The title above the chart.
    pub title: &'a str,
    /// The x axis title.
    pub x_desc: &'a str,
    /// The y axis title.
    pub y_desc: &'a str,
    /// The curves.
    pub series: &'a [Series<'a>],
    /// Horizontal reference lines: (label, y), drawn dashed in grey.
    pub references: &'a [(&'a str, f64)],
    /// Draw the y axis logarithmically (ignored unless every y value is positive).
    pub log_y: bool,
}

/// The data range of the finite points and the reference lines.
fn ranges(plot: &CurvePlot<'_>) -> Option<((f64, f64), (f64, f64))> {
    let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
    let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
    for s in plot.series {
        for &(x, y) in s
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
        {
            xr = (xr.0.min(x), xr.1.max(x));
            yr = (yr.0.min(y), yr.1.max(y));
        }
    }
    for &(_, y) in plot.references.iter().filter(|(_, y)| y.is_finite()) {
        yr = (yr.0.min(y), yr.1.max(y));
    }
    if !(xr.0 <= xr.1 && yr.0 <= yr.1) {
        return None;
    }
    let widen = |(a, b): (f64, f64), k: f64| {
        let w = if b > a {
            b - a
        } else {
            a.abs().max(1.0) * 1e-3
        };
        (a - k * w, b + k * w)
    };
    Some((widen(xr, 0.0), widen(yr, 0.04)))
}

/// Draws the chart into an RGB buffer of `WIDTH * HEIGHT * 3` bytes; an error when no series
/// has a finite point.
pub fn render(plot: &CurvePlot<'_>) -> Result<Vec<u8>, RenderError> {
    register_font()?;
    let ((x0, x1), (y0, y1)) =
        ranges(plot).ok_or_else(|| RenderError::Input("no finite point to draw".into()))?;
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    let positive = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .all(|&(_, y)| !y.is_finite() || y > 0.0);
    // a logarithmic axis spans the positive data with a margin of a factor 1.25 each side
    // (the linear range's 4% margin can go below zero)
    let log_range = || -> Option<(f64, f64)> {
        let ys = plot
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .map(|p| p.1)
            .chain(plot.references.iter().map(|r| r.1))
            .filter(|y| y.is_finite() && *y > 0.0);
        let (lo, hi) = ys.fold((f64::INFINITY, 0.0f64), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
        (lo <= hi).then_some((lo / 1.25, hi * 1.25))
    };
    let r = if let Some(yr) = log_range().filter(|_| plot.log_y && positive) {
        draw_log(plot, &mut rgb, (x0, x1), yr)
    } else {
        draw(plot, &mut rgb, (x0, x1), (y0, y1))
    };
    r.map_err(|source| RenderError::Draw {
        what: "the chart",
        source,
    })?;
    Ok(rgb)
}

macro_rules! draw_chart {
    ($plot:expr, $rgb:expr, $xr:expr, $yspec:expr) => {{
        let plot = $plot;
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format($rgb, (WIDTH, HEIGHT))?;
        let root = backend.into_drawing_area();
        root.fill(&WHITE)?;
        let title = TextStyle::from((FONT, 22)).pos(Pos::new(HPos::Center, VPos::Top));
        root.draw_text(plot.title, &title, (WIDTH as i32 / 2, 10))?;
        let mut chart = ChartBuilder::on(&root)
            .margin_top(44)
            .margin_left(12)
            .margin_right(28)
            .margin_bottom(8)
            .x_label_area_size(48)
            .y_label_area_size(96)
            .build_cartesian_2d($xr.0..$xr.1, $yspec)?;
        let x_label = |x: &f64| format!("{x}");
        let y_label = |y: &f64| format!("{y:.5e}");
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.12))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label)
            .x_desc(plot.x_desc)
            .y_desc(plot.y_desc)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 19))
            .draw()?;
        for &(label, y) in plot.references.iter().filter(|(_, y)| y.is_finite()) {
            let grey = RGBColor(90, 90, 90);
            chart.draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                vec![($xr.0, y), ($xr.1, y)],
                7,
                5,
                grey.stroke_width(2),
            )))?;
            let style = TextStyle::from((FONT, 15))
                .pos(Pos::new(HPos::Right, VPos::Bottom))
                .color(&grey);
            chart.draw_series(std::iter::once(
                EmptyElement::at(($xr.1, y)) + Text::new(label.to_string(), (-6, -4), style),
            ))?;
        }
        for (k, s) in plot.series.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    colour.stroke_width(2),
                )))?
                .label(s.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 16))
            .draw()?;
        root.present()?;
        Ok(())
    }};
}

fn draw(
    plot: &CurvePlot<'_>,
    rgb: &mut [u8],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    draw_chart!(plot, rgb, xr, yr.0..yr.1)
}

fn draw_log(
    plot: &CurvePlot<'_>,
    rgb: &mut [u8],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    draw_chart!(plot, rgb, xr, (yr.0..yr.1).log_scale())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_take_their_colours_and_empty_input_is_an_error() {
        let a: Vec<(f64, f64)> = (0..50)
            .map(|i| (i as f64, 1.0 / (1.0 + i as f64)))
            .collect();
        let b: Vec<(f64, f64)> = (0..50)
            .map(|i| (i as f64, 0.5 + 0.001 * i as f64))
            .collect();
        let series = [
            Series {
                name: "a",
                points: &a,
            },
            Series {
                name: "b",
                points: &b,
            },
        ];
        let plot = CurvePlot {
            title: "test",
            x_desc: "iteration",
            y_desc: "value",
            series: &series,
            references: &[("optimum", 0.2)],
            log_y: false,
        };
        let rgb = render(&plot).unwrap();
        assert_eq!(rgb.len(), (WIDTH * HEIGHT * 3) as usize);
        let count = |c: RGBColor| {
            rgb.chunks_exact(3)
                .filter(|p| p[0] == c.0 && p[1] == c.1 && p[2] == c.2)
                .count()
        };
        assert!(count(PALETTE[0]) > 300, "{}", count(PALETTE[0]));
        assert!(count(PALETTE[1]) > 300, "{}", count(PALETTE[1]));
        let log = CurvePlot {
            log_y: true,
            ..plot
        };
        assert!(render(&log).is_ok());
        let nan = [(f64::NAN, 1.0)];
        let none = [Series {
            name: "x",
            points: &nan,
        }];
        let empty = CurvePlot {
            series: &none,
            references: &[],
            ..log
        };
        assert!(render(&empty).is_err());
    }
}
