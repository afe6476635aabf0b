//! Figures 5.5, 5.6 (painted surfaces and cuts) and 5.7 (the accuracy ranking).

use std::fmt::Write as _;
use std::path::Path;

use super::rows::{Dataset, FigureSurfaces, Painted, METHODS};
use super::stats::{accuracy_values, quantile, ranks, sign_test};
use crate::harness::Result;

/// and the sign tests of CVT2 against MC and CGAL; returns the section's text.
pub(super) fn ranking(psb: &[Dataset], fig_dir: &Path, figure: &mut Vec<String>) -> Result<String> {
    let mut md = String::new();
    let crit = ["Dmean", "Drmse", "Nmean", "Nrmse"];
    let mut sum = [[0.0f64; 4]; 5];
    let mut sq = [[0.0f64; 4]; 5];
    let mut firsts = [[0usize; 4]; 5];
    let mut counted = 0usize;
    for d in psb {
        let vals: Vec<[f64; 4]> = METHODS
            .iter()
            .map(|m| {
                d.rows
                    .iter()
                    .find(|r| r.method == *m)
                    .map_or([f64::NAN; 4], accuracy_values)
            })
            .collect();
        counted += 1;
        for k in 0..4 {
            let col: Vec<f64> = vals.iter().map(|v| v[k]).collect();
            let r = ranks(&col);
            for m in 0..5 {
                sum[m][k] += r[m];
                sq[m][k] += r[m] * r[m];
                if r[m] < 1.5 {
                    firsts[m][k] += 1;
                }
            }
        }
    }
    if counted == 0 {
        return Ok(md);
    }
    let n = counted as f64;
    let mean: Vec<Vec<f64>> = sum
        .iter()
        .map(|s| s.iter().map(|x| x / n).collect())
        .collect();
    let std: Vec<Vec<f64>> = (0..5)
        .map(|m| {
            (0..4)
                .map(|k| (sq[m][k] / n - mean[m][k].powi(2)).max(0.0).sqrt())
                .collect()
        })
        .collect();
    writeln!(md, "Mean rank over the {counted} meshes (1 = most accurate of the five; ties share the mean rank; a method with no result ranks last), ± standard deviation, and in brackets the number of meshes on which it ranked first:\n")?;
    writeln!(md, "| method | Dmean | Drmse | Nmean | Nrmse |")?;
    writeln!(md, "|---|---|---|---|---|")?;
    for (m, name) in METHODS.iter().enumerate() {
        writeln!(
            md,
            "| {name} | {} |",
            (0..4)
                .map(|k| format!("{:.2} ± {:.2} ({})", mean[m][k], std[m][k], firsts[m][k]))
                .collect::<Vec<_>>()
                .join(" | ")
        )?;
    }
    // sign tests
    writeln!(
        md,
        "\nSign tests over the meshes (two-sided; CVT2 (10 it.) more accurate : less accurate):\n"
    )?;
    writeln!(
        md,
        "| CVT2 (10 it.) against | Dmean | Drmse | Nmean | Nrmse |"
    )?;
    writeln!(md, "|---|---|---|---|---|")?;
    let find = |d: &Dataset, m: &str| {
        d.rows
            .iter()
            .find(|r| r.method == m)
            .map_or([f64::NAN; 4], accuracy_values)
    };
    let mut significant = Vec::new();
    for other in ["MC", "CGAL (10 it.)", "CVT1 (10 it.)"] {
        let mut cells = Vec::new();
        for k in 0..4 {
            let (mut w, mut l) = (0, 0);
            for d in psb {
                let (a, b) = (find(d, "CVT2 (10 it.)")[k], find(d, other)[k]);
                if a.is_finite() && (!b.is_finite() || a < b) {
                    w += 1;
                } else if b.is_finite() && (!a.is_finite() || b < a) {
                    l += 1;
                }
            }
            let p = sign_test(w, l);
            if k == 0 {
                significant.push((other, w, l, p));
            }
            cells.push(format!("{w} : {l} (p = {p:.2e})"));
        }
        writeln!(md, "| {other} | {} |", cells.join(" | "))?;
    }
    // the picture
    let series: Vec<(&str, &[f64])> = METHODS
        .iter()
        .enumerate()
        .map(|(m, name)| (*name, mean[m].as_slice()))
        .collect();
    let errs: Vec<&[f64]> = std.iter().map(|s| s.as_slice()).collect();
    let title = format!("Accuracy ranking on {counted} Princeton benchmark meshes");
    let png = cvt_render::bars::render_bars(&cvt_render::bars::BarPlot {
        title: &title,
        y_desc: "mean rank (1 = most accurate)",
        groups: &crit,
        series: &series,
        errors: Some(&errs),
        y_range: Some((0.0, 5.5)),
    })?;
    let file = fig_dir.join("fig5_7-ranking.png");
    cvt_render::save_png(
        &file,
        &png,
        cvt_render::bars::WIDTH,
        cvt_render::bars::HEIGHT,
    )?;
    figure.push(format!(
        "![Figure 5.7](ch5/{})",
        file.file_name().unwrap_or_default().to_string_lossy()
    ));
    for (other, w, l, p) in significant {
        let verdict = if w > l && p < 0.05 {
            "held"
        } else if l > w && p < 0.05 {
            "not held: significantly less accurate"
        } else {
            "not held: no significant difference"
        };
        let subject = if other.starts_with("CVT1") {
            "CVT2 (10 it.) is"
        } else {
            "CVT is"
        };
        writeln!(md, "\n- {subject} statistically significantly more accurate than {other} (Figure 5.7; Dmean of CVT2 (10 it.), two-sided sign test at 5 %): **{verdict}** — CVT2 (10 it.) more accurate on {w} of {} meshes, p = {p:.2e}.", w + l)?;
    }
    Ok(md)
}

pub(super) fn paint(
    p: &Painted,
    title: &str,
    label: &str,
    range: (f64, f64),
    file: &Path,
) -> Result<()> {
    let (rgb, w, h) = cvt_render::surface::render_surface(&cvt_render::surface::SurfacePlot {
        vertices: &p.vertices,
        triangles: &p.triangles,
        values: &p.values,
        range,
        label,
        title,
        view: cvt_render::surface::View::default(),
    })?;
    cvt_render::save_png(file, &rgb, w, h)?;
    Ok(())
}

pub(super) fn figures_of(name: &str, s: FigureSurfaces, dir: &Path) -> Result<Vec<String>> {
    let mut out = Vec::new();
    // Figure 5.6 as cuts: the cells behind the middle plane, coloured by G
    for (cut, m) in [(&s.mc_cells, "MC"), (&s.cvt1_cells, "CVT1 (10 it.)")] {
        let Some(cut) = cut else { continue };
        let (mut rgb, _) = cvt_render::tessellation::render3(&cut.cells, &cut.meshes)?;
        cvt_render::tessellation::draw_title(
            &mut rgb,
            &format!("{name}, {m}: cell regularity G, cut"),
        )?;
        let file = dir.join(format!(
            "fig5_6-{name}-{}-cut.png",
            m.split(' ').next().unwrap_or(m).to_lowercase()
        ));
        cvt_render::save_png(
            &file,
            &rgb,
            cvt_render::tessellation::WIDTH,
            cvt_render::tessellation::HEIGHT,
        )?;
        out.push(format!(
            "![Figure 5.6, {m}, cut](ch5/{})",
            file.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    let (Some((mc_d, mc_g)), Some(c1), Some(c2)) = (s.mc, s.cvt1_g, s.cvt2_d) else {
        return Ok(out);
    };
    // Figure 5.5: one distance scale for both, up to the 99th percentile of either
    let top = quantile(&mc_d.values, 0.99).max(quantile(&c2.values, 0.99));
    let range = (0.0, if top > 0.0 { top } else { 1e-6 });
    for (p, m) in [(&mc_d, "MC"), (&c2, "CVT2 (10 it.)")] {
        let file = dir.join(format!(
            "fig5_5-{name}-{}.png",
            m.split(' ').next().unwrap_or(m).to_lowercase()
        ));
        paint(
            p,
            &format!("{name}, {m}: distance to the implicit form"),
            "distance (shape units)",
            range,
            &file,
        )?;
        out.push(format!(
            "![Figure 5.5, {m}](ch5/{})",
            file.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    // Figure 5.6: the G colour scale of the other pictures
    let scale = cvt_render::colormap::ColorScale::for_dim(regularity::criteria::Dim::Three);
    let mc_gp = Painted {
        vertices: mc_d.vertices,
        triangles: mc_d.triangles,
        values: mc_g,
    };
    for (p, m) in [(&mc_gp, "MC"), (&c1, "CVT1 (10 it.)")] {
        let file = dir.join(format!(
            "fig5_6-{name}-{}.png",
            m.split(' ').next().unwrap_or(m).to_lowercase()
        ));
        paint(
            p,
            &format!("{name}, {m}: G of the cell under each surface triangle"),
            "G",
            (scale.lo, scale.hi),
            &file,
        )?;
        out.push(format!(
            "![Figure 5.6, {m}](ch5/{})",
            file.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    Ok(out)
}
